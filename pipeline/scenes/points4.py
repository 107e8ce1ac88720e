"""``points4``: four bright dots on a dark background (paper section 2, Fig. 1).

The dots mark the corners of a ``side_mm`` square centred on the optical axis
``distance_mm`` in front of the reference pose. Unless ``planar``, dot 0 is moved
``depth_offset_mm`` further back, the paper's fix for the Tx/Ry, Ty/Rx ambiguity of four
coplanar points. Each dot is a disc of radius ``dot_radius_mm`` facing the camera.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from pipeline.camera import PinholeCamera
from pipeline.geometry import Pose
from pipeline.render import draw_disc
from pipeline.scenes import SCENES
from pipeline.settings import Section


class Points4Scene(Section):
    """The paper's section 2 scene: four bright dots, a square in front of the camera."""

    kind: Literal["points4"]
    distance_mm: float = Field(750.0, gt=0, le=10_000)
    side_mm: float = Field(100.0, gt=0, le=10_000)
    depth_offset_mm: float = Field(100.0, ge=0, le=10_000)
    planar: bool = False
    dot_radius_mm: float = Field(10.0, gt=0, le=10_000)
    background_grey: float = Field(30.0, ge=0, le=255)
    dot_grey: float = Field(220.0, ge=0, le=255)


@SCENES.register("points4", settings=Points4Scene)
@dataclass(frozen=True)
class Points4:
    points_mm: np.ndarray  # (4, 3) in the reference frame
    dot_radius_mm: float
    background_grey: float
    dot_grey: float

    @staticmethod
    def from_config(cfg: Points4Scene) -> Points4:
        h = cfg.side_mm / 2.0
        z = cfg.distance_mm
        pts = np.array([[-h, -h, z], [h, -h, z], [h, h, z], [-h, h, z]], dtype=np.float64)
        if not cfg.planar:
            pts[0, 2] += cfg.depth_offset_mm
        return Points4(pts, cfg.dot_radius_mm, cfg.background_grey, cfg.dot_grey)

    def keypoints_mm(self) -> np.ndarray:
        return self.points_mm

    def _discs(self, camera: PinholeCamera, camera_pose: Pose) -> list[tuple[float, float, float, float]]:
        """The dots in view as ``(u, v, radius_px, depth_mm)``, far first (nearer dots drawn over farther)."""
        in_cam = camera_pose.inverse().apply(self.points_mm)
        uv = camera.project(in_cam)
        discs = [
            (float(u), float(v), camera.fx_px * self.dot_radius_mm / z, float(z))
            for (u, v), z in zip(uv, in_cam[:, 2])
            if z > 0 and np.isfinite(u)
        ]
        return sorted(discs, key=lambda d: -d[3])

    def render(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        img = np.full(camera.shape, self.background_grey, dtype=np.float32)
        for u, v, radius_px, _ in self._discs(camera, camera_pose):
            draw_disc(img, (u, v), radius_px, self.dot_grey)
        return img

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Depth (mm along the optical axis) of what each pixel centre shows, float32 (H, W).

        A dot faces the camera: its depth is its centre's, over the pixels whose centre it
        covers (``draw_disc``'s coverage ≥ ½, distance ≤ radius); ``inf`` on the background.
        """
        depth = np.full(camera.shape, np.inf, dtype=np.float32)
        v_px, u_px = np.mgrid[0 : camera.height_px, 0 : camera.width_px]
        for u, v, radius_px, z in self._discs(camera, camera_pose):
            depth[(u_px - u) ** 2 + (v_px - v) ** 2 <= radius_px**2] = z
        return depth

    def object_mask(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Pixels (bool (H, W)) whose centre shows a dot: the object's image."""
        return np.isfinite(self.depth_mm(camera, camera_pose))
