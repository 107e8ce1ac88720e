"""Dynamic tracking: following a moving object with a velocity command at camera rate.

The paper's look-and-move servo (:mod:`pipeline.servo`) moves, stops, looks and moves again
toward a still object; its closing words ask for "continuous motion of the end-effector for
applications requiring dynamic tracking". This package is that loop, in small parts (as
ViSP's ``vpServo``, ``vpAdaptiveGain`` and ``vpLinearKalmanFilterInstantiation``):

- :mod:`.target`: how the object moves (a conveyor, a sinusoid in translation and rotation,
  stop-and-go), each trajectory seeded; the reference pose moves with the object;
- :mod:`.screw`: the SE(3) logarithm and the displacement's body Jacobian the law needs;
- :mod:`.gain`: the gain λ (constant, or ViSP's adaptive one);
- :mod:`.filter`: a constant-velocity Kalman filter of the target's pose;
- :mod:`.law`: the continuous law from any positioner's estimate, with target-motion
  compensation (the filter, a prediction over the latency, a feed-forward twist) or without;
- :mod:`.lock`: when a trial has locked on, and when it has lost the object;
- :mod:`.settings`: the ``tracking`` defaults and ``tracking_experiments`` entries;
- :mod:`.loop`: one trial at camera rate; :mod:`.runner`: an experiment's trials on every core;
- :mod:`.metrics`: per trial and per target speed (steady RMS, lag, lock time, converged fraction);
- :mod:`.figure`: tracking error against target speed (``python -m pipeline figures``).

The robot side is :mod:`pipeline.robots.velocity` (the interface) and
:mod:`pipeline.robots.sim_velocity` (the simulator's). Import the parts from their modules:
the package itself imports nothing, so that reading params does not load the loop.
"""
