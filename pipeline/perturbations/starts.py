"""``perturbations.<name>.start``: start poses with part of the object outside the image.

Each start pose (a trial's, or an acquired sample's) is moved sideways, in the reference
camera's x-y plane along a direction drawn from ``seed`` (one per pose), by the smallest
distance that puts ``outside_fraction`` of the object's image in the reference view of the
left camera outside the left image at that pose: the object's pixels are back-projected at
their depth and projected into the moved camera. (For the cylinder head, whose part is larger
than the view, that is the share of the reference view's content that has left the view.)
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from pipeline.camera import StereoRig
from pipeline.geometry import displacement_to_pose
from pipeline.render import pixel_rays
from pipeline.settings import MAX_SEED, Section

SEARCH_STEP_MM = 2.0
SEARCH_LIMIT_MM = 1000.0


class StartConfig(Section):
    """Starts with part of the object outside the image (see the module's docstring)."""

    seed: int = Field(ge=0, le=MAX_SEED)
    outside_fraction: float = Field(gt=0, le=0.95)


class ObjectPoints:
    """The object's surface points seen at the reference view of the left camera (N, 3), reference frame."""

    def __init__(self, scene, rig: StereoRig) -> None:
        left = rig.camera_in_rig("left")
        mask = scene.object_mask(rig.camera, left)
        depth = scene.depth_mm(rig.camera, left).astype(np.float64)
        rays = pixel_rays(rig.camera)[mask]
        self.points_mm = left.translation_mm + (rays * depth[mask][:, None]) @ left.rotation_matrix.T
        self.rig = rig

    def outside_fraction(self, displacement: np.ndarray, center_mm: float) -> float:
        """The share of the points outside the left image (or behind it) with the rig at ``displacement``."""
        if not len(self.points_mm):
            return 0.0
        pose = displacement_to_pose(displacement, center_mm) @ self.rig.camera_in_rig("left")
        p = (self.points_mm - pose.translation_mm) @ pose.rotation_matrix
        cam = self.rig.camera
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = cam.project(p)
        inside = (p[:, 2] > 0) & np.isfinite(uv[:, 0]) & cam.in_view(np.nan_to_num(uv, nan=-1e9))
        return float(1.0 - inside.mean())


def pushed_out(
    points: ObjectPoints, displacement: np.ndarray, direction_rad: float, fraction: float, center_mm: float
) -> np.ndarray:
    """``displacement`` moved sideways along ``direction_rad`` until ``fraction`` of the object is out of view.

    The first distance on a 2 mm grid that reaches it, refined by bisection to 0.01 mm; the
    displacement unchanged if it already has that much out of view, or the farthest tried (1 m)
    if no distance reaches it.
    """
    step = np.array([np.cos(direction_rad), np.sin(direction_rad), 0.0, 0.0, 0.0, 0.0])
    d = np.asarray(displacement, dtype=np.float64)

    def out(s: float) -> float:
        return points.outside_fraction(d + s * step, center_mm)

    if out(0.0) >= fraction:
        return d
    lo = 0.0
    for s in np.arange(SEARCH_STEP_MM, SEARCH_LIMIT_MM + SEARCH_STEP_MM / 2, SEARCH_STEP_MM):
        if out(float(s)) >= fraction:
            hi = float(s)
            break
        lo = float(s)
    else:
        return d + SEARCH_LIMIT_MM * step
    while hi - lo > 0.01:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if out(mid) >= fraction else (mid, hi)
    return d + hi * step


def push_out_all(
    cfg: StartConfig, scene, rig: StereoRig, displacements: list[np.ndarray], center_mm: float
) -> list[np.ndarray]:
    """Every displacement pushed out (:func:`pushed_out`), each along its own direction from ``cfg.seed``."""
    points = ObjectPoints(scene, rig)
    angles = np.random.default_rng(cfg.seed).uniform(0.0, 2.0 * np.pi, len(displacements))
    return [pushed_out(points, d, float(a), cfg.outside_fraction, center_mm) for d, a in zip(displacements, angles)]
