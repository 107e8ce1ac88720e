"""The Robot protocol, and loading a backend by name.

acquire and evaluate talk to a robot only through :class:`Robot`: a relative cartesian move
of the tool, the capture of a stereo pair with its timestamp, and the tool pose if the robot
knows it. ``sim`` (:mod:`pipeline.robots.sim`) is the built-in backend; other backends are
separate packages that register a factory in the ``pipeline.robots`` entry-point group.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.metadata import entry_points
from typing import Any, Protocol, Sequence, runtime_checkable

import numpy as np

from pipeline.errors import RobotError
from pipeline.geometry import Pose

ENTRY_POINT_GROUP = "pipeline.robots"


@dataclass(frozen=True)
class StereoFrame:
    """One capture: 8-bit grey images by camera name, and when they were taken.

    ``keypoints_px`` holds, for simulated scenes with identifiable points, the exact
    projections ``(N, 2)`` of those points per camera (ground truth; never used by the servo).
    """

    images: dict[str, np.ndarray]
    stamp_ns: int
    keypoints_px: dict[str, np.ndarray] = field(default_factory=dict)


@runtime_checkable
class Robot(Protocol):
    """What the pipeline needs of a robot with a wrist-mounted stereo rig."""

    def move_relative(self, motion: Pose) -> None:
        """Execute a relative cartesian motion of the tool, expressed in the current tool frame."""
        ...

    def capture(self, cameras: Sequence[str] = ("left", "right")) -> StereoFrame:
        """Capture images from the named cameras, with one timestamp."""
        ...

    def pose(self) -> Pose | None:
        """The tool pose relative to the reference pose as the robot reports it, or None."""
        ...


def load_robot(name: str, **kwargs: Any) -> Robot:
    """Build the backend ``name``: ``sim`` or a factory from the ``pipeline.robots`` entry points."""
    if name == "sim":
        from pipeline.robots.sim import SimRobot

        return SimRobot(**kwargs)
    found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        known = sorted({"sim", *(ep.name for ep in entry_points(group=ENTRY_POINT_GROUP))})
        raise RobotError(
            f"robot.backend: no robot backend {name!r} (known: {', '.join(known)}); a backend "
            f"registers a factory in the {ENTRY_POINT_GROUP!r} entry-point group"
        )
    try:
        factory = found[0].load()
    except Exception as err:  # a broken plugin must not look like our bug
        raise RobotError(f"robot.backend: loading backend {name!r} failed: {err}") from err
    robot = factory(**kwargs)
    missing = [m for m in ("move_relative", "capture", "pose") if not callable(getattr(robot, m, None))]
    if missing:
        raise RobotError(f"robot.backend: backend {name!r} lacks {', '.join(missing)}")
    return robot


def robot_from_params(params: Any, scene_name: str, seed: int) -> Robot:
    """The robot ``params.robot`` asks for; the simulator is set in ``scene_name``."""
    cfg = params.robot
    if cfg.backend == "sim":
        from pipeline.camera import SensorModel, StereoRig
        from pipeline.scenes import build_scene

        if cfg.options:
            raise RobotError(f"robot.options: the sim backend takes no options, got {sorted(cfg.options)}")
        return load_robot(
            "sim",
            scene=build_scene(params.scene(scene_name)),
            rig=StereoRig.from_config(params.camera),
            sensor=SensorModel.from_config(params.sensor),
            repeatability_mm=cfg.repeatability_mm,
            repeatability_deg=cfg.repeatability_deg,
            seed=seed,
        )
    return load_robot(cfg.backend, **cfg.options)
