"""``perturbations.<name>.occluder``: an opaque plate between the camera and the object.

The plate is a disc (or a square) parallel to the reference image plane, ``distance_mm`` in
front of the reference pose: a real object in the world, so it moves across the image with
parallax when the camera moves, and it is nearer than every surface of the scene (checked),
so it is drawn over everything, anti-aliased, in grey ``grey``. Where it stands is drawn from
``seed``: its centre lies on the ray of one pixel of the object's image in the reference view
of the left camera, and its size is the smallest that covers ``fraction`` of that image (the
pixels whose centre shows the object). ``fixed`` keeps it there. ``entering`` slides it in from
outside the view along a direction drawn from the same seed: out of view until
``move_start_s`` on the robot's clock (a trial's clock starts at its robot's creation; a move
takes 0.5 s, a capture 0.04 s), at its place ``move_duration_s`` later. ``leaving`` is the
way back: at its place until ``move_start_s``, out of view ``move_duration_s`` later (a start
with a large part of the object hidden, the paper's §6 case).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field

from pipeline.camera import PinholeCamera, StereoRig
from pipeline.errors import ParamsError
from pipeline.geometry import Pose
from pipeline.render import fill_convex, pixel_rays, project
from pipeline.settings import MAX_SEED, Section

OUTLINE_POINTS = 48  # a disc's outline


class OccluderConfig(Section):
    """An opaque plate in front of the object (see the module's docstring)."""

    seed: int = Field(ge=0, le=MAX_SEED)
    fraction: float = Field(gt=0, le=0.95)  # of the object's image (left camera, reference pose)
    shape: Literal["disc", "square"]
    distance_mm: float = Field(gt=10, le=10_000)  # from the reference pose, along its optical axis
    grey: float = Field(ge=0, le=255)
    motion: Literal["fixed", "entering", "leaving"]
    move_start_s: float = Field(ge=0, le=3600)  # entering or leaving: when it starts to move (robot clock)
    move_duration_s: float = Field(gt=0, le=3600)  # and how long it takes


@dataclass(frozen=True)
class Occluder:
    """The placed plate: centre (reference frame, mm), half-size (mm), and its way in or out."""

    cfg: OccluderConfig
    center_mm: np.ndarray  # (3,), on the plane z = distance_mm
    half_size_mm: float  # a disc's radius, a square's half side
    enter_from_mm: np.ndarray  # (3,) offset at which it is out of the reference view (entering, leaving)
    covered_fraction: float  # of the object's image it covers at the reference (what was reached)

    def outline_mm(self, time_s: float | None = None) -> np.ndarray:
        """The plate's outline (N, 3) in the reference frame at ``time_s`` (None: at its place)."""
        if self.cfg.shape == "disc":
            a = np.linspace(0.0, 2.0 * np.pi, OUTLINE_POINTS, endpoint=False)
            xy = self.half_size_mm * np.stack([np.cos(a), np.sin(a)], axis=1)
        else:
            xy = self.half_size_mm * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        pts = np.column_stack([xy, np.zeros(len(xy))]) + self.center_mm
        return pts + self.offset_mm(time_s)

    def offset_mm(self, time_s: float | None) -> np.ndarray:
        """Where the plate is on its way in or out (reference frame, mm): zero at its place."""
        if time_s is None or self.cfg.motion == "fixed":
            return np.zeros(3)
        progress = float(np.clip((time_s - self.cfg.move_start_s) / self.cfg.move_duration_s, 0.0, 1.0))
        return (1.0 - progress if self.cfg.motion == "entering" else progress) * self.enter_from_mm

    def draw(self, image: np.ndarray, camera: PinholeCamera, camera_pose: Pose, time_s: float | None = None) -> None:
        """Draw the plate over ``image`` (radiance, float32 (H, W)) in place: it is in front of everything."""
        uv, z = project(camera, camera_pose, self.outline_mm(time_s))
        if np.all(z > 0):
            fill_convex(image, [uv], self.cfg.grey, convex=True)

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose, time_s: float | None = None) -> np.ndarray:
        """The plate's depth (mm, float64 (H, W)) at the pixel centres it covers (coverage ≥ ½), inf elsewhere."""
        cover = np.zeros(camera.shape, np.float32)
        uv, z = project(camera, camera_pose, self.outline_mm(time_s))
        if np.any(z <= 0):
            return np.full(camera.shape, np.inf)
        fill_convex(cover, [uv], 1.0, convex=True)
        rays = pixel_rays(camera)
        toward = rays @ camera_pose.rotation_matrix[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            depth = (self.center_mm[2] + self.offset_mm(time_s)[2] - camera_pose.translation_mm[2]) / toward
        return np.where((cover >= 0.5) & (depth > 0), depth, np.inf)


def _covered(
    cfg: OccluderConfig,
    camera: PinholeCamera,
    center_px: np.ndarray,
    half_size_px: float,
    v_px: np.ndarray,
    u_px: np.ndarray,
) -> np.ndarray:
    """Pixel centres inside the plate's image in the reference view (the plate faces the camera there)."""
    du, dv = u_px - center_px[0], v_px - center_px[1]
    if cfg.shape == "disc":
        return du * du + dv * dv <= half_size_px * half_size_px
    return (np.abs(du) <= half_size_px) & (np.abs(dv) <= half_size_px)


@dataclass(frozen=True)
class ReferenceView:
    """What placing a plate needs of a scene: its nearest surface (mm, both cameras' reference
    views) and its object's image in the left camera's (bool (H, W))."""

    nearest_mm: float
    mask: np.ndarray

    @staticmethod
    def of(scene, rig: StereoRig) -> ReferenceView:
        camera = rig.camera
        nearest = min(float(np.min(scene.depth_mm(camera, rig.camera_in_rig(c)))) for c in ("left", "right"))
        return ReferenceView(nearest, scene.object_mask(camera, rig.camera_in_rig("left")))


def place_occluder(
    cfg: OccluderConfig, scene, rig: StereoRig, where: str, view: ReferenceView | None = None
) -> Occluder:
    """Place the plate of ``cfg`` for ``scene`` (its object's image and depth at the reference view).

    ``where`` names the params key in errors. The plate must be nearer than the scene's nearest
    surface in both cameras' reference views, so that drawing it last is what the camera sees.
    ``view``: the scene's :class:`ReferenceView`, if already taken (many plates in one scene).
    """
    camera = rig.camera
    view = view if view is not None else ReferenceView.of(scene, rig)
    nearest = view.nearest_mm
    if cfg.distance_mm >= nearest:
        raise ParamsError(
            f"{where}.distance_mm: {cfg.distance_mm:g} mm is not in front of the scene (its nearest "
            f"surface is {nearest:.0f} mm from the reference pose); the plate must be nearer"
        )
    left = rig.camera_in_rig("left")
    mask = view.mask
    total = int(mask.sum())
    if total == 0:
        raise ParamsError(f"{where}: the scene shows no object at the reference pose to occlude")
    rng = np.random.default_rng(cfg.seed)
    vs, us = np.nonzero(mask)
    k = int(rng.integers(total))
    center_px = np.array([us[k], vs[k]], dtype=np.float64)
    # the plate's centre: that pixel's ray at the plate's depth (the left camera sits at x = −b/2)
    ray = pixel_rays(camera)[vs[k], us[k]]
    center_mm = left.translation_mm + cfg.distance_mm * ray
    center_mm[2] = cfg.distance_mm
    v_px, u_px = np.nonzero(mask)
    # the smallest size (px at the reference view) that covers the fraction: bisection on the
    # covered count, which grows with the size
    need = int(np.ceil(cfg.fraction * total))
    lo, hi = 0.0, float(np.hypot(*camera.shape))
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if _covered(cfg, camera, center_px, mid, v_px, u_px).sum() >= need:
            hi = mid
        else:
            lo = mid
    half_px = hi
    reached = float(_covered(cfg, camera, center_px, half_px, v_px, u_px).sum()) / total
    half_mm = half_px * cfg.distance_mm / camera.fx_px
    # entering: from beyond the image border along a direction drawn from the seed, by the
    # image's diagonal plus the plate's size (px at its depth), so it starts out of view
    angle = rng.uniform(0.0, 2.0 * np.pi)
    out_px = float(np.hypot(*camera.shape)) + 2.0 * half_px * np.sqrt(2.0)
    enter_from = np.array([np.cos(angle), np.sin(angle), 0.0]) * out_px * cfg.distance_mm / camera.fx_px
    return Occluder(cfg, center_mm, half_mm, enter_from, reached)
