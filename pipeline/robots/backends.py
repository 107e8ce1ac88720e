"""Loading a robot backend by name: ``sim`` or a plugin's factory (``pipeline.robots`` entry points)."""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import TYPE_CHECKING, Any

from pipeline.errors import RobotError
from pipeline.robots import ENTRY_POINT_GROUP, Robot, RobotConfig

if TYPE_CHECKING:
    from pipeline.camera import CameraConfig, SensorConfig
    from pipeline.robots.checked import CheckedRobot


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


@dataclass(frozen=True)
class RobotSettings:
    """The params sections a robot is built from: ``robot``, ``camera`` and ``sensor``."""

    robot: RobotConfig
    camera: CameraConfig
    sensor: SensorConfig


def build_robot(settings: RobotSettings, seed: int, scene: Any = None, scene_settings: Any = None) -> CheckedRobot:
    """The robot ``settings.robot`` asks for, behind :class:`~pipeline.robots.checked.CheckedRobot`.

    The simulator is set in the already built ``scene`` (which can take a while to build) or
    in one built from ``scene_settings`` (a ``scenes.<name>`` entry), and seeded with ``seed``;
    a plugin backend gets ``robot.options`` and nothing else.
    """
    from pipeline.robots.checked import CheckedRobot

    shape = (settings.camera.height_px, settings.camera.width_px)
    return CheckedRobot(_backend(settings, seed, scene, scene_settings), settings.robot.backend, shape)


def _backend(settings: RobotSettings, seed: int, scene: Any, scene_settings: Any) -> Robot:
    cfg = settings.robot
    if cfg.backend == "sim":
        from pipeline.camera import SensorModel, StereoRig
        from pipeline.scenes import build_scene

        if cfg.options:
            raise RobotError(f"robot.options: the sim backend takes no options, got {sorted(cfg.options)}")
        if scene is None and scene_settings is None:
            raise RobotError("robot.backend: the sim backend needs a scene to show (a built scene or its settings)")
        return load_robot(
            "sim",
            scene=scene if scene is not None else build_scene(scene_settings),
            rig=StereoRig.from_config(settings.camera),
            sensor=SensorModel.from_config(settings.sensor),
            repeatability_mm=cfg.repeatability_mm,
            repeatability_deg=cfg.repeatability_deg,
            seed=seed,
        )
    return load_robot(cfg.backend, **cfg.options)
