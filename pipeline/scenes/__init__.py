"""Simulated scenes, one module a scene, built by ``kind`` from ``params.yaml``.

A scene knows its geometry in the *reference rig frame* (mm) and renders an ideal radiance
image for a camera at a given pose; the sensor model (``pipeline.camera.SensorModel``) makes
it a camera frame. Scenes with identifiable points also give their 3-D keypoints, so the
simulator can record their exact projections (the paper's section 2 simulator used those).
:mod:`.base` says what a scene is. A scene's module is imported when its kind is first asked
for (:mod:`pipeline.registry`): a stage imports the scenes it renders and no other.

To add one: write ``pipeline/scenes/<kind>.py`` (settings with ``kind: Literal["<kind>"]``,
the scene, ``@SCENES.register``) and add its kind to the table below.
"""

from __future__ import annotations

import inspect
import sys
from typing import TYPE_CHECKING, Any

from pipeline.errors import ParamsError
from pipeline.registry import Registry

if TYPE_CHECKING:
    from pipeline.perturbations.defects import DefectsConfig
    from pipeline.scenes.base import Scene
    from pipeline.settings import Section

# kind → the module that registers it
SCENES: Registry[type] = Registry(
    "scene",
    {
        "cylinder_head": "pipeline.scenes.cylinder_head",
        "points4": "pipeline.scenes.points4",
        "valve": "pipeline.scenes.valve",
    },
)


def build_scene(cfg: Any, defects: DefectsConfig | None = None) -> Scene:
    """The scene described by one ``scenes.<name>`` params entry, with the flaws ``defects``
    (for a scene whose module lists ``DEFECT_KINDS``)."""
    target = SCENES[cfg.kind].target
    if defects is None:
        scene: Scene = target.from_config(cfg)  # type: ignore[attr-defined]
        return scene
    if not defect_kinds(cfg.kind):
        raise ParamsError(f"defects: the {cfg.kind} scene has no defects to draw")
    return target.from_config(cfg, defects=defects)  # type: ignore[attr-defined]


def defect_kinds(kind: str) -> tuple[str, ...]:
    """The defects the scene ``kind`` can draw (its module's ``DEFECT_KINDS``)."""
    return tuple(getattr(sys.modules[SCENES[kind].target.__module__], "DEFECT_KINDS", ()))


def lit(kind: str) -> bool:
    """Whether the scene ``kind`` renders under a directional light (its ``render`` takes one)."""
    return "light" in inspect.signature(SCENES[kind].target.render).parameters  # type: ignore[attr-defined]


def settings_class(kind: str) -> type[Section]:
    """The settings class of a ``scenes.<name>`` entry of ``kind`` (imports its module)."""
    cls: type[Section] = SCENES[kind].meta["settings"]
    return cls


def scene_settings(data: dict[str, Any]) -> Any:
    """A ``scenes.<name>`` entry (e.g. as a recording's metadata holds it) as its settings object."""
    return settings_class(data["kind"]).model_validate(data)


__all__ = ["SCENES", "build_scene", "defect_kinds", "lit", "scene_settings", "settings_class"]
