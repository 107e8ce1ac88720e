"""Simulated scenes, one module a scene, built by name from ``params.yaml``.

A scene knows its geometry in the *reference rig frame* (mm) and renders an ideal radiance
image for a camera at a given pose; the sensor model (``pipeline.camera.SensorModel``) makes
it a camera frame. Scenes with identifiable points also give their 3-D keypoints, so the
simulator can record their exact projections (the paper's section 2 simulator used those).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pipeline.camera import PinholeCamera
from pipeline.geometry import Pose


class Scene(Protocol):
    """What the simulator needs of a scene."""

    def render(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Ideal radiance ``float32 (H, W)`` seen by ``camera`` at ``camera_pose`` (T_ref_cam)."""
        ...

    def keypoints_mm(self) -> np.ndarray | None:
        """3-D points (N, 3) in the reference frame whose projections are ground truth, or None."""
        ...


def build_scene(cfg) -> Scene:
    """The scene described by one ``scenes.<name>`` params entry."""
    kind = cfg.kind
    if kind == "points4":
        from pipeline.scenes.points4 import Points4

        return Points4.from_config(cfg)
    if kind == "valve":
        from pipeline.scenes.valve import Valve

        return Valve.from_config(cfg)
    if kind == "cylinder_head":
        from pipeline.scenes.cylinder_head import CylinderHead

        return CylinderHead.from_config(cfg)
    raise ValueError(f"no scene of kind {kind!r}")
