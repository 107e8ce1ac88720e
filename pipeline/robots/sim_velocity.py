"""``sim``'s velocity interface: the simulated robot taking a tool twist each camera period,
and a world whose object moves.

:class:`SimVelocityRobot` is a :class:`~pipeline.robots.sim.SimRobot` (in position control it
is that robot, the same moves and the same draws) with the interface of
:mod:`pipeline.robots.velocity`:

- **time** runs in camera periods ``Δ = 1 / rate_hz`` from the start of velocity control: the
  first frame one period after it (t = 0), then one every ``Δ``;
- **latency**: a twist sent after frame ``k`` takes effect at frame ``k + latency_frames``
  and holds until the next one does (0: at once, for the period after the image);
- **limits**: the setpoint is scaled down until its translational norm is within
  ``max_speed_mm_s`` and its angular one within ``max_speed_deg_s``; the rig's twist moves
  toward it at ``max_accel_*`` (the change's translational and angular norms), the whole change
  scaled by one factor so the screw's axis is kept (a robot controller's synchronised limits);
- **motion**: ``substeps`` steps a period, each the SE(3) exponential of the step's mean twist,
  the twist changing linearly until it reaches the setpoint (exact for a twist that changes
  along one screw: a start from rest, a brake);
- **pose**: ``pose()`` is the integrated motion, what the encoders report, at the last frame;
  the executed pose (``true_pose``) differs from it by a fresh repeatability error at every
  frame, as the look-and-move simulator's at every move;
- **the object** moves along ``set_target_motion(trajectory)`` from the start of velocity
  control (:mod:`pipeline.tracking.target`; before, and with none, it stands at the reference):
  a capture renders the scene, which is drawn in the object's frame, from the rig's pose in
  that frame, ``T_W_o(t)⁻¹ · T_W_rig``. ``true_target_pose`` is ``T_W_o`` at the last frame.

Not simulated: motion blur and a rolling shutter (an image is exposed at one instant), the
lights staying put while the object moves (the scene's shading moves with it), and the
robot's joint limits and dynamics beyond the twist's limits.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeline.errors import RobotError
from pipeline.geometry import Pose
from pipeline.robots.base import StereoFrame
from pipeline.robots.sim import SimRobot
from pipeline.tracking.screw import exp_screw

if TYPE_CHECKING:  # the settings' module builds this robot: no import cycle
    from pipeline.robots.velocity import VelocityRobotConfig


def _limited(twist: np.ndarray, linear: float, angular: float, scale: float = 1.0) -> np.ndarray:
    """``twist`` (mm, rad per s or per step) scaled by one factor so that ``|v| ≤ linear·scale``
    and ``|ω| ≤ angular·scale``."""
    lin, ang = float(np.linalg.norm(twist[:3])), float(np.linalg.norm(twist[3:]))
    f = 1.0
    if lin > linear * scale:
        f = min(f, linear * scale / lin)
    if ang > angular * scale:
        f = min(f, angular * scale / ang)
    return twist * f if f < 1.0 else twist


class SimVelocityRobot(SimRobot):
    """The simulated robot with a velocity interface and a moving object; starts at the reference."""

    def __init__(self, *args: Any, velocity: VelocityRobotConfig, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.velocity_config = velocity
        self.frame_period_s = 1.0 / velocity.rate_hz
        self.latency_frames = int(velocity.latency_frames)
        self._period_ns = int(round(1e9 / velocity.rate_hz))
        self._max_deg_rad = (np.radians(velocity.max_speed_deg_s), np.radians(velocity.max_accel_deg_s2))
        self._velocity_mode = False
        self._twist = np.zeros(6)  # the rig's own twist now (mm/s, rad/s), in its frame
        self._setpoint = np.zeros(6)
        self._pending: deque[tuple[int, np.ndarray]] = deque()  # (frame it takes effect at, twist)
        self._frame = -1  # the last frame captured in velocity control
        self._start_ns = 0  # the clock at t = 0 (the first frame)
        self._trajectory: Any = None
        self._target = Pose.identity()

    # -- the velocity interface ------------------------------------------------------------

    def start_velocity_control(self) -> None:
        if self._velocity_mode:
            raise RobotError("sim: velocity control is already on")
        self._velocity_mode = True
        self._twist, self._setpoint = np.zeros(6), np.zeros(6)
        self._pending.clear()
        self._frame = -1
        self._start_ns = self._clock_ns + self._period_ns

    def set_velocity(self, twist_mm_deg_s: np.ndarray) -> None:
        if not self._velocity_mode:
            raise RobotError("sim: set_velocity before start_velocity_control")
        twist = np.asarray(twist_mm_deg_s, dtype=np.float64).reshape(6).copy()
        twist[3:] = np.radians(twist[3:])
        cfg = self.velocity_config
        limited = _limited(twist, cfg.max_speed_mm_s, self._max_deg_rad[0])
        self._pending.append((max(self._frame, 0) + self.latency_frames, limited))

    def stop_velocity_control(self) -> None:
        """Brake to rest within the acceleration limits (the clock runs on), then position control."""
        if not self._velocity_mode:
            return
        self._pending.clear()
        self._setpoint = np.zeros(6)
        while np.any(self._twist != 0.0):
            self._integrate(self._period_ns)
        self._velocity_mode = False

    def set_target_motion(self, trajectory: Any) -> None:
        """The object's path from the next start of velocity control; it stands at its start until then."""
        if self._velocity_mode:
            raise RobotError("sim: set_target_motion during velocity control")
        self._trajectory = trajectory
        self._target = Pose.identity()

    @property
    def true_target_pose(self) -> Pose:
        """The object's pose in the world (reference) frame at the last frame (ground truth)."""
        return self._target

    # -- the Robot protocol ----------------------------------------------------------------

    def move_relative(self, motion: Pose) -> None:
        if self._velocity_mode:
            raise RobotError("sim: move_relative during velocity control (stop_velocity_control first)")
        super().move_relative(motion)

    def capture(self, cameras: Sequence[str] = ("left", "right")) -> StereoFrame:
        if not self._velocity_mode:
            return super().capture(cameras)
        if self._frame < 0:  # the first frame: the rig has stood still since the start
            self._clock_ns = self._start_ns
        else:
            self._integrate(self._period_ns)
        self._frame += 1
        self._true = self._commanded @ self._repeatability_error()
        t_s = (self._clock_ns - self._start_ns) * 1e-9
        self._target = self._trajectory.pose_at(t_s) if self._trajectory is not None else Pose.identity()
        images, keypoints = self._exposed(cameras, self._target.inverse() @ self._true)
        return StereoFrame(images=images, stamp_ns=self._clock_ns, keypoints_px=keypoints)

    # -- motion ------------------------------------------------------------------------------

    def _integrate(self, duration_ns: int) -> None:
        """Move the rig for ``duration_ns`` from frame ``self._frame`` on, under its setpoint."""
        while self._pending and self._pending[0][0] <= self._frame:
            self._setpoint = self._pending.popleft()[1]
        cfg = self.velocity_config
        steps = cfg.substeps
        dt = duration_ns * 1e-9 / steps
        for _ in range(steps):
            wanted = self._setpoint - self._twist
            # the share of the step the change takes at the limits (≥ 1: all of it, and more)
            share = max(
                float(np.linalg.norm(wanted[:3])) / (cfg.max_accel_mm_s2 * dt),
                float(np.linalg.norm(wanted[3:])) / (self._max_deg_rad[1] * dt),
            )
            if share >= 1.0:
                after = self._twist + wanted / share
                mean = 0.5 * (self._twist + after)
            else:  # at the setpoint within the step: the ramp's mean, then the setpoint
                after = self._setpoint.copy()  # exactly, so that a brake ends at rest
                mean = 0.5 * share * self._twist + (1.0 - 0.5 * share) * after
            if np.any(mean != 0.0):
                self._commanded = self._commanded @ exp_screw(mean * dt)
            self._twist = after
        self._clock_ns += duration_ns
