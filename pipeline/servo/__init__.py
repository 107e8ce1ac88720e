"""The look-and-move servo, in small parts (as ViSP's vpServo and robotics-toolbox's p_servo):

- :mod:`.settings`: ``ServoConfig``, the loop's params;
- :mod:`.stopping`: the stopping rule (the paper's mean-offset change, and the stall rule);
- :mod:`.gains`: the gain schedule;
- :mod:`.outcome`: the outcome vocabulary and the decisions that end a trial;
- :mod:`.safety`: limits on a commanded step;
- :mod:`.loop`: one trial (:func:`run_trial`) and chained stages (:func:`run_stages`); the caller
  owns the loop over trials.

The positioners the loop drives (a trained network, IBVS, ...) are in :mod:`pipeline.controllers`.

Import the parts from their modules (``from pipeline.servo.loop import run_trial``): the
package itself imports nothing, so that reading params (which needs only
:mod:`.settings`) does not load the loop.
"""
