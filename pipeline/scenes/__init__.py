"""Simulated scenes, one module a scene, built by ``kind`` from ``params.yaml``.

A scene knows its geometry in the *reference rig frame* (mm) and renders an ideal radiance
image for a camera at a given pose; the sensor model (``pipeline.camera.SensorModel``) makes
it a camera frame. Scenes with identifiable points also give their 3-D keypoints, so the
simulator can record their exact projections (the paper's section 2 simulator used those).

To add one: write ``pipeline/scenes/<kind>.py`` (settings with ``kind: Literal["<kind>"]``,
the scene, ``@SCENES.register``) and import it below.
"""

from __future__ import annotations

from typing import Annotated, Any, Union

from pydantic import Field

from pipeline.scenes import cylinder_head, points4, valve  # noqa: F401,I001  (registration)
from pipeline.scenes.base import SCENES, Scene


def build_scene(cfg: Any) -> Scene:
    """The scene described by one ``scenes.<name>`` params entry."""
    return SCENES[cfg.kind].target.from_config(cfg)


def scene_settings(data: dict[str, Any]) -> Any:
    """A ``scenes.<name>`` entry (e.g. as a recording's metadata holds it) as its settings object."""
    return SCENES[data["kind"]].meta["settings"].model_validate(data)


def settings_union() -> Any:
    """The type of one ``scenes.<name>`` entry: any registered scene's settings, told apart by ``kind``."""
    classes = tuple(e.meta["settings"] for e in SCENES.entries())
    return Annotated[Union[classes], Field(discriminator="kind")]  # type: ignore[valid-type]


__all__ = ["SCENES", "Scene", "build_scene", "scene_settings", "settings_union"]
