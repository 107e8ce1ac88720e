"""The Robot protocol, and loading a backend by name.

acquire and evaluate talk to a robot only through :class:`Robot`: a relative cartesian move
of the tool, the capture of a stereo pair with its timestamp, and the tool pose if the robot
knows it. ``sim`` (:mod:`pipeline.robots.sim`) is the built-in backend; other backends are
separate packages that register a factory in the ``pipeline.robots`` entry-point group
(``robot.backend: <name>`` in params; the factory is called with ``robot.options``). The
README's "Using a real robot" and ``docs/examples/pipeline_robot_example`` show one.

The *tool* is the stereo rig: its frame is midway between the cameras with OpenCV axes
(x right, y down, z forward); a driver whose controller moves a flange applies its hand-eye
transform itself. A stage creates the robot once, with the robot at the reference pose.

Optional, beyond the protocol: ``true_pose`` (ground truth, the executed pose, which only a
simulator knows; evaluate scores against it, else against ``pose()``) and ``close()``
(called when the stage ends, to release the hardware).
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any

from pydantic import Field

from pipeline.errors import RobotError
from pipeline.robots.base import Robot, StereoFrame
from pipeline.settings import Section

__all__ = ["ENTRY_POINT_GROUP", "Robot", "RobotConfig", "StereoFrame", "load_robot", "robot_from_params"]

ENTRY_POINT_GROUP = "pipeline.robots"


class RobotConfig(Section):
    """``robot``: the backend, and for the simulator its repeatability noise on every move."""

    backend: str = Field("sim", min_length=1)
    options: dict[str, Any] = Field(default_factory=dict)
    repeatability_mm: float = Field(0.02, ge=0, le=10)
    repeatability_deg: float = Field(0.005, ge=0, le=5)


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
    try:
        robot = factory(**kwargs)
    except RobotError:
        raise
    except Exception as err:  # e.g. an option the factory does not take, a robot not reachable
        raise RobotError(
            f"robot.options: backend {name!r} could not start with options "
            f"{sorted(kwargs)}: {type(err).__name__}: {err}"
        ) from err
    missing = [m for m in ("move_relative", "capture", "pose") if not callable(getattr(robot, m, None))]
    if missing:
        raise RobotError(f"robot.backend: backend {name!r} lacks {', '.join(missing)}")
    return robot


def robot_from_params(params: Any, scene_name: str, seed: int, scene: Any = None) -> Robot:
    """The robot ``params.robot`` asks for, behind :class:`~pipeline.robots.checked.CheckedRobot`.

    The simulator is set in ``scene_name`` (or the already built ``scene`` of it, which can
    take a while to build) and seeded with ``seed``; a plugin backend gets ``robot.options``
    and nothing else.
    """
    from pipeline.robots.checked import CheckedRobot

    shape = (params.camera.height_px, params.camera.width_px)
    return CheckedRobot(_backend_from_params(params, scene_name, seed, scene), params.robot.backend, shape)


def _backend_from_params(params: Any, scene_name: str, seed: int, scene: Any = None) -> Robot:
    cfg = params.robot
    if cfg.backend == "sim":
        from pipeline.camera import SensorModel, StereoRig
        from pipeline.scenes import build_scene

        if cfg.options:
            raise RobotError(f"robot.options: the sim backend takes no options, got {sorted(cfg.options)}")
        return load_robot(
            "sim",
            scene=scene if scene is not None else build_scene(params.scene(scene_name)),
            rig=StereoRig.from_config(params.camera),
            sensor=SensorModel.from_config(params.sensor),
            repeatability_mm=cfg.repeatability_mm,
            repeatability_deg=cfg.repeatability_deg,
            seed=seed,
        )
    return load_robot(cfg.backend, **cfg.options)
