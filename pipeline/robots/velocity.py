"""The velocity-controlled robot: a tool twist each camera period (tracking experiments).

Beside the look-and-move protocol (:class:`pipeline.robots.base.Robot`: a relative move, a
capture, a pose), a tracking experiment drives the rig by its velocity, as ViSP's
``vpRobot::setVelocity(vpRobot::CAMERA_FRAME, v)`` or a UR's ``speedL`` do. A backend offers

- ``frame_period_s``: the camera's period (s): one image, and one command, a period;
- ``latency_frames``: the frames between an image and the command computed from it taking
  effect (the camera's, the computation's and the controller's delays, rounded to frames);
- ``start_velocity_control()``: switch to velocity control, at rest; the next capture is the
  trial's first frame (t = 0);
- ``set_velocity(twist)``: the rig's twist ``(vx, vy, vz, ωx, ωy, ωz)`` in its own frame, mm/s
  and deg/s, held until the next command; the backend applies its speed and acceleration
  limits;
- ``capture()``: waits for the next frame (the rig moves meanwhile) and returns it;
- ``pose()``: the rig's pose at the instant the last frame was exposed (a driver interpolates
  its joint states at the frame's stamp);
- ``stop_velocity_control()``: brake to rest and return to position control.

and, for a simulated world only, ``set_target_motion(trajectory)`` (the object's path from the
next start of velocity control: a cell's driver commands its conveyor from
``trajectory.describe()``) and ``true_target_pose`` (ground truth). A tracking experiment
refuses a backend without the interface in one line (:func:`require_velocity_interface`).

``velocity_robot`` in params configures the simulator's interface (:class:`VelocityRobotConfig`;
:mod:`pipeline.robots.sim_velocity`).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from pydantic import Field

from pipeline.errors import RobotError
from pipeline.geometry import Pose
from pipeline.robots.base import Robot
from pipeline.robots.checked import CheckedRobot
from pipeline.settings import Section

VELOCITY_METHODS = ("start_velocity_control", "set_velocity", "stop_velocity_control")
VELOCITY_ATTRIBUTES = ("frame_period_s", "latency_frames")


class VelocityRobotConfig(Section):
    """``velocity_robot``: the simulator's velocity interface (camera rate, latency, limits)."""

    rate_hz: float = Field(25.0, gt=0, le=1000)  # camera frames (and commands) a second
    latency_frames: int = Field(2, ge=0, le=100)  # frames from an image to its command taking effect
    max_speed_mm_s: float = Field(500.0, gt=0, le=10_000)  # the twist is scaled down to keep both norms within these
    max_speed_deg_s: float = Field(90.0, gt=0, le=3600)
    max_accel_mm_s2: float = Field(2000.0, gt=0, le=1e12)  # and its change a second, scaled likewise (1e12: no limit)
    max_accel_deg_s2: float = Field(360.0, gt=0, le=1e12)
    substeps: int = Field(4, ge=1, le=1000)  # integration steps a frame period


@runtime_checkable
class VelocityRobot(Robot, Protocol):
    """A Robot that also takes a tool twist each camera period."""

    frame_period_s: float
    latency_frames: int

    def start_velocity_control(self) -> None: ...

    def set_velocity(self, twist_mm_deg_s: np.ndarray) -> None: ...

    def stop_velocity_control(self) -> None: ...


def missing_velocity_interface(robot: Any) -> list[str]:
    """What of the velocity interface ``robot`` lacks (empty: it has it all)."""
    missing = [m for m in VELOCITY_METHODS if not callable(getattr(robot, m, None))]
    return missing + [a for a in VELOCITY_ATTRIBUTES if getattr(robot, a, None) is None]


def require_velocity_interface(robot: Any, backend: str, what: str) -> None:
    """Refuse, in one line, a backend that cannot be driven by velocity (``what``: who asks)."""
    missing = missing_velocity_interface(robot)
    if missing:
        raise RobotError(
            f"robot backend {backend!r} has no velocity interface (lacks {', '.join(missing)}); "
            f"{what} drives the rig by a twist each camera period: see docs/robots.md, 'Velocity control'"
        )


class CheckedVelocityRobot(CheckedRobot):
    """:class:`CheckedRobot` with the velocity interface: twists checked, driver errors named."""

    def __init__(self, robot: Any, backend: str, image_shape: tuple[int, int]) -> None:
        super().__init__(robot, backend, image_shape)
        period = getattr(robot, "frame_period_s", None)
        latency = getattr(robot, "latency_frames", None)
        if not (isinstance(period, (int, float)) and np.isfinite(period) and period > 0):
            raise RobotError(f"robot backend {backend!r}: frame_period_s is {period!r}, expected seconds > 0")
        if isinstance(latency, bool) or not isinstance(latency, (int, np.integer)) or latency < 0:
            raise RobotError(f"robot backend {backend!r}: latency_frames is {latency!r}, expected an integer ≥ 0")
        self.frame_period_s = float(period)
        self.latency_frames = int(latency)

    def start_velocity_control(self) -> None:
        self._call("start_velocity_control", self.robot.start_velocity_control)

    def set_velocity(self, twist_mm_deg_s: np.ndarray) -> None:
        twist = np.asarray(twist_mm_deg_s, dtype=np.float64).reshape(-1)
        if twist.shape != (6,) or not np.all(np.isfinite(twist)):
            raise RobotError(
                f"robot backend {self.backend!r}: set_velocity takes 6 finite numbers (mm/s, deg/s), "
                f"got {twist.tolist()}"
            )
        self._call("set_velocity", self.robot.set_velocity, twist)

    def stop_velocity_control(self) -> None:
        self._call("stop_velocity_control", self.robot.stop_velocity_control)

    def set_target_motion(self, trajectory: Any) -> None:
        """Give a simulated world the object's path (a backend without one refuses, :func:`require_target_motion`)."""
        self._call("set_target_motion", self.robot.set_target_motion, trajectory)

    @property
    def true_target_pose(self) -> Pose | None:
        """The object's pose in the world frame, if the backend knows it (a simulator does)."""
        return getattr(self.robot, "true_target_pose", None)


def require_target_motion(robot: Any, backend: str, what: str) -> None:
    """Refuse a backend that cannot move the object along a trajectory (``what``: who asks)."""
    if not callable(getattr(robot, "set_target_motion", None)):
        raise RobotError(
            f"robot backend {backend!r} cannot move the object (no set_target_motion); {what} sweeps "
            f"the target's speed: a cell's driver commands its conveyor there (docs/robots.md, 'Velocity control')"
        )


def velocity_robot(
    robot: Any,
    camera: Any,
    sensor: Any,
    velocity: VelocityRobotConfig,
    scene: Any,
    seed: int,
    what: str = "a tracking experiment",
) -> CheckedVelocityRobot:
    """The robot the ``robot`` section asks for, with its velocity interface, behind the checks.

    ``camera``, ``sensor``: the params sections; ``velocity``: ``velocity_robot``. The simulator
    (:class:`pipeline.robots.sim_velocity.SimVelocityRobot`) is set in ``scene`` (built) and seeded
    with ``seed``; a plugin gets ``robot.options`` and must have the interface, or it is refused
    naming what it lacks (``what``: who asks).
    """
    from pipeline.robots.backends import load_robot

    shape = (camera.height_px, camera.width_px)
    if robot.backend == "sim":
        from pipeline.camera import SensorModel, StereoRig
        from pipeline.robots.sim_velocity import SimVelocityRobot

        if robot.options:
            raise RobotError(f"robot.options: the sim backend takes no options, got {sorted(robot.options)}")
        backend: Any = SimVelocityRobot(
            scene=scene,
            rig=StereoRig.from_config(camera),
            sensor=SensorModel.from_config(sensor),
            repeatability_mm=robot.repeatability_mm,
            repeatability_deg=robot.repeatability_deg,
            seed=seed,
            velocity=velocity,
        )
    else:
        backend = load_robot(robot.backend, **robot.options)
    require_velocity_interface(backend, robot.backend, what)
    require_target_motion(backend, robot.backend, what)
    return CheckedVelocityRobot(backend, robot.backend, shape)
