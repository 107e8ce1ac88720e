"""Simulated scenes, one module a scene, built by ``kind`` from ``params.yaml``.

A scene knows its geometry in the *reference rig frame* (mm) and renders an ideal radiance
image for a camera at a given pose; the sensor model (``pipeline.camera.SensorModel``) makes
it a camera frame. Scenes with identifiable points also give their 3-D keypoints, so the
simulator can record their exact projections (the paper's section 2 simulator used those).

To add one: write ``pipeline/scenes/<kind>.py`` (settings with ``kind: Literal["<kind>"]``,
the scene, ``@SCENES.register``) and import it below.
"""

from __future__ import annotations

import inspect
import sys
from typing import Annotated, Any, Union

from pydantic import Field

from pipeline.errors import ParamsError
from pipeline.scenes import cylinder_head, points4, valve  # noqa: F401,I001  (registration)
from pipeline.scenes.base import SCENES, Scene


def build_scene(cfg: Any, defects: Any = None) -> Scene:
    """The scene described by one ``scenes.<name>`` params entry, with the flaws ``defects``
    (a :class:`pipeline.perturbations.DefectsConfig`, for a scene whose module lists ``DEFECT_KINDS``)."""
    target = SCENES[cfg.kind].target
    if defects is None:
        return target.from_config(cfg)
    if not defect_kinds(cfg.kind):
        raise ParamsError(f"defects: the {cfg.kind} scene has no defects to draw")
    return target.from_config(cfg, defects=defects)


def defect_kinds(kind: str) -> tuple[str, ...]:
    """The defects the scene ``kind`` can draw (its module's ``DEFECT_KINDS``)."""
    return tuple(getattr(sys.modules[SCENES[kind].target.__module__], "DEFECT_KINDS", ()))


def lit(kind: str) -> bool:
    """Whether the scene ``kind`` renders under a directional light (its ``render`` takes one)."""
    return "light" in inspect.signature(SCENES[kind].target.render).parameters


def scene_settings(data: dict[str, Any]) -> Any:
    """A ``scenes.<name>`` entry (e.g. as a recording's metadata holds it) as its settings object."""
    return SCENES[data["kind"]].meta["settings"].model_validate(data)


def settings_union() -> Any:
    """The type of one ``scenes.<name>`` entry: any registered scene's settings, told apart by ``kind``."""
    classes = tuple(e.meta["settings"] for e in SCENES.entries())
    return Annotated[Union[classes], Field(discriminator="kind")]  # type: ignore[valid-type]


__all__ = ["SCENES", "Scene", "build_scene", "defect_kinds", "lit", "scene_settings", "settings_union"]
