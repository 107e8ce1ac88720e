"""The scene the simulated robot sees under a perturbation: the scene's own renderer with its
defects and light, and the occluder drawn in front of it.

:func:`perturbed_scene` returns the plain scene when there is nothing to perturb, so the
default params render exactly as before. A :class:`PerturbedScene` gives each robot a
:class:`Conditions` stream (:meth:`PerturbedScene.conditions`): the robot asks it for every
capture's conditions (its clock, for a moving occluder; the capture's light) and renders
both cameras under them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pipeline.camera import PinholeCamera, StereoRig
from pipeline.geometry import Pose
from pipeline.perturbations import PerturbationConfig
from pipeline.perturbations.lighting import Light, LightStream, nominal_light
from pipeline.perturbations.occluder import Occluder, place_occluder


@dataclass(frozen=True)
class Conditions:
    """What one capture is taken under: the robot's clock (s) and the light (None: the scene's own)."""

    time_s: float | None
    light: Light | None


class ConditionStream:
    """One robot's captures: their clock times, and lights drawn from its own stream."""

    def __init__(self, scene: PerturbedScene, robot_seed: int) -> None:
        cfg = scene.perturbation.lighting
        self._lights = LightStream(cfg, robot_seed) if cfg is not None else None

    def at(self, time_s: float) -> Conditions:
        return Conditions(time_s, self._lights.next() if self._lights is not None else None)


class PerturbedScene:
    """A scene under a perturbation: the same protocol as a scene, plus :meth:`conditions`.

    Without conditions (``render(camera, pose)``), the occluder is at its place and the light
    is the nominal one: what a model's reference would have seen.
    """

    def __init__(self, base: Any, perturbation: PerturbationConfig, occluder: Occluder | None) -> None:
        self.base = base
        self.perturbation = perturbation
        self.occluder = occluder
        self._nominal = nominal_light(perturbation.lighting) if perturbation.lighting is not None else None

    def conditions(self, robot_seed: int) -> ConditionStream:
        return ConditionStream(self, robot_seed)

    def _light(self, conditions: Conditions | None) -> Light | None:
        return self._nominal if conditions is None else conditions.light

    def keypoints_mm(self) -> np.ndarray | None:
        return self.base.keypoints_mm()

    def render(self, camera: PinholeCamera, camera_pose: Pose, conditions: Conditions | None = None) -> np.ndarray:
        light = self._light(conditions)
        img = self.base.render(camera, camera_pose) if light is None else self.base.render(camera, camera_pose, light)
        if self.occluder is not None:
            self.occluder.draw(img, camera, camera_pose, None if conditions is None else conditions.time_s)
        return img

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose, conditions: Conditions | None = None) -> np.ndarray:
        depth = self.base.depth_mm(camera, camera_pose)
        if self.occluder is not None:
            plate = self.occluder.depth_mm(camera, camera_pose, None if conditions is None else conditions.time_s)
            depth = np.where(np.isfinite(plate), plate, depth).astype(np.float32)
        return depth

    def object_mask(self, camera: PinholeCamera, camera_pose: Pose, conditions: Conditions | None = None) -> np.ndarray:
        """The object's pixels still seen past the occluder."""
        mask = self.base.object_mask(camera, camera_pose)
        if self.occluder is not None:
            mask &= ~np.isfinite(
                self.occluder.depth_mm(camera, camera_pose, None if conditions is None else conditions.time_s)
            )
        return mask


def perturbed_scene(scene_cfg: Any, perturbation: PerturbationConfig | None, rig: StereoRig, where: str) -> Any:
    """The scene of ``scene_cfg`` under ``perturbation`` (``where``: its params key, for errors).

    The plain scene when there is nothing to perturb, or when only the start poses are (the
    caller moves those, :mod:`pipeline.perturbations.starts`).
    """
    from pipeline.scenes import build_scene

    if perturbation is None or (
        perturbation.occluder is None and perturbation.defects is None and perturbation.lighting is None
    ):
        return build_scene(scene_cfg)
    base = build_scene(scene_cfg, defects=perturbation.defects)
    occluder = (
        place_occluder(perturbation.occluder, base, rig, f"{where}.occluder")
        if perturbation.occluder is not None
        else None
    )
    return PerturbedScene(base, perturbation, occluder)


def scene_for(scene_settings: Any, perturbation: str, cfg: PerturbationConfig, rig: StereoRig, where: str) -> Any:
    """The simulator's scene of ``scene_settings`` under ``perturbations.<perturbation>`` (``cfg``;
    ``where``: the key naming it, for errors)."""
    return perturbed_scene(scene_settings, cfg, rig, f"perturbations.{perturbation} ({where})")


def pushed_starts(
    cfg: PerturbationConfig, scene: Any, rig: StereoRig, displacements: list[np.ndarray], center_mm: float
) -> list[np.ndarray]:
    """``displacements`` with part of the object pushed out of view, if the perturbation ``cfg`` moves starts."""
    from pipeline.perturbations.starts import push_out_all

    if cfg.start is None or not displacements:
        return displacements
    base = scene.base if isinstance(scene, PerturbedScene) else scene
    return push_out_all(cfg.start, base, rig, displacements, center_mm)


def summary(scene: Any, perturbation: str) -> dict[str, Any]:
    """What the trials' or samples' metrics say about their perturbation (its name; the share of
    the object's image the occluder covers at the reference, where it was placed)."""
    out: dict[str, Any] = {"name": perturbation}
    if isinstance(scene, PerturbedScene) and scene.occluder is not None:
        out["occluded_fraction"] = round(scene.occluder.covered_fraction, 6)
    return out
