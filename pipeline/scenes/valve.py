"""``valve``: a dark water valve on a bright back-lit table (paper sections 3–4, Figs. 3–4).

The valve is built from convex primitives — a globe body, two pipe stubs with hexagonal
nuts, a bonnet and stem, and a hand wheel (hub, spokes and a rim made of short cylinder
segments) — plus a drain plug that breaks the left/right symmetry. Each primitive is a 3-D
point set; its image is the convex hull of its projected points, so the silhouette is the
exact perspective projection of a 3-D object (the wheel, 140 mm above the table, moves
against the pipes when the camera turns), not a flat cut-out. Parts are drawn far to near,
each in its own dark shade, on a ``coverage_supersample``× supersampled grid (see
:func:`pipeline.render.rasterize_convex_parts`; 16 by default: an edge's coverage moves in
steps of 1/16 pixel, so the image is piecewise constant in the pose only below that scale;
with 4, below a quarter pixel, which the networks' estimates show as a fixed pattern):
parts are ordered by the depth of their centre, and parts about the same centre by how near
they reach.

The table is a plane ``distance_mm`` in front of the reference pose, lit from below:
``table_grey`` at its centre, falling off by ``backlight_falloff`` at 300 mm, with a faint
diffuser grain. Dimensions are in the params; ``scale`` resizes the whole valve.

Object frame: x along the pipes, y across, h up from the table toward the camera; the valve
is turned by ``yaw_deg`` about the table normal.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from pydantic import Field
from scipy.spatial import ConvexHull

from pipeline import portable_math
from pipeline.camera import PinholeCamera
from pipeline.errors import NoViewError, ParamsError
from pipeline.geometry import Pose
from pipeline.perturbations.defects import DefectsConfig
from pipeline.perturbations.lighting import Light
from pipeline.render import (
    convex_entry_depth_mm,
    halfspaces_in_camera,
    pixel_rays,
    plane_depth_mm,
    project,
    projection_matrix,
    rasterize_convex_parts,
    smooth_noise,
    warp_plane,
)
from pipeline.scenes import SCENES
from pipeline.settings import MAX_SEED, Section

TABLE_HALF_MM = 700.0
TABLE_MM_PER_PX = 3.0
DEFECT_KINDS = ("missing_spoke", "scratch", "chipped_rim", "stain")  # pipeline.perturbations.defects
SCRATCH_POLAR_DEG = 45.0  # the scratch runs along this parallel of the body, clear of the bonnet and pipes


def _circle(n: int) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def cylinder(p0: np.ndarray, p1: np.ndarray, radius: float, n: int = 20) -> np.ndarray:
    """Points (2n, 3) on the two end circles of a cylinder from ``p0`` to ``p1``."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = (p1 - p0) / np.linalg.norm(p1 - p0)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(axis, e1)
    ring = radius * (_circle(n)[:, :1] * e1 + _circle(n)[:, 1:] * e2)
    return np.concatenate([p0 + ring, p1 + ring])


def sphere(center: np.ndarray, radius: float, n: int = 12) -> np.ndarray:
    """Points on a sphere: ``n`` meridians × ``n // 2`` parallels."""
    lat = np.linspace(-np.pi / 2, np.pi / 2, n // 2 + 1)
    lon = np.linspace(0, 2 * np.pi, n, endpoint=False)
    la, lo = np.meshgrid(lat, lon)
    pts = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=-1).reshape(-1, 3)
    return np.asarray(center, float) + radius * pts


def _without_arc(arcs: list[tuple[float, float]], start: float, length: float) -> list[tuple[float, float]]:
    """The arcs (rad, increasing) of a circle with the arc from ``start`` of ``length`` (rad) removed."""
    two_pi = 2 * np.pi
    cut = [(start, start + length)] if start + length <= two_pi else [(start, two_pi), (0.0, start + length - two_pi)]
    out = arcs
    for c0, c1 in cut:
        kept = []
        for a0, a1 in out:
            if a1 <= c0 or a0 >= c1:
                kept.append((a0, a1))
                continue
            if a0 < c0:
                kept.append((a0, c0))
            if a1 > c1:
                kept.append((c1, a1))
        out = kept
    return [(a0, a1) for a0, a1 in out if a1 - a0 > 1e-6]


def _scratch_strips(
    center: np.ndarray, radius: float, azimuth: float, length_mm: float, width_mm: float
) -> list[np.ndarray]:
    """Thin solids (each (8, 3), object frame) along the body's parallel at SCRATCH_POLAR_DEG from
    its top, from ``azimuth``: ``length_mm`` of a ``width_mm`` wide scratch, a piece per 4 mm."""
    polar = np.radians(SCRATCH_POLAR_DEG)
    ring = radius * np.sin(polar)
    pieces = max(1, int(np.ceil(length_mm / 4.0)))
    half_w = 0.5 * width_mm / radius  # rad of latitude

    def at(phi, theta, r):
        return center + r * np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])

    strips = []
    for k in range(pieces):
        a0 = azimuth + k * length_mm / pieces / ring
        a1 = azimuth + (k + 1) * length_mm / pieces / ring
        # just proud of the sphere's facets (its hull lies within 1.5 mm inside it), a solid 0.3 mm thick
        corners = [
            at(a, polar + d, r) for r in (radius + 0.2, radius + 0.5) for a in (a0, a1) for d in (-half_w, half_w)
        ]
        strips.append(np.array(corners))
    return strips


@dataclass(frozen=True)
class Part:
    points_mm: np.ndarray  # (N, 3) in the reference frame
    shade_grey: float


class ValveScene(Section):
    """Sections 3–4: a dark water valve on a bright back-lit table (dimensions at scale 1)."""

    kind: Literal["valve"]
    distance_mm: float = Field(550.0, gt=0, le=10_000)  # table surface, from the reference pose
    scale: float = Field(1.0, gt=0.1, le=5)  # resizes the whole valve
    yaw_deg: float = Field(0.0, ge=-180, le=180)  # the valve's turn on the table
    body_diameter_mm: float = Field(70.0, gt=0, le=10_000)
    pipe_diameter_mm: float = Field(36.0, gt=0, le=10_000)
    pipe_length_mm: float = Field(230.0, gt=0, le=10_000)  # tip to tip
    pipe_height_mm: float = Field(40.0, gt=0, le=10_000)  # pipe axis above the table
    nut_diameter_mm: float = Field(54.0, gt=0, le=10_000)  # hexagon across corners
    nut_length_mm: float = Field(22.0, gt=0, le=10_000)
    stem_diameter_mm: float = Field(16.0, gt=0, le=10_000)
    wheel_height_mm: float = Field(140.0, gt=0, le=10_000)
    wheel_diameter_mm: float = Field(120.0, gt=0, le=10_000)
    wheel_rim_mm: float = Field(10.0, gt=0, le=10_000)
    spokes: int = Field(4, ge=0, le=12)
    drain_plug: bool = True
    object_grey: float = Field(40.0, ge=0, le=255)
    table_grey: float = Field(225.0, ge=0, le=255)
    backlight_falloff: float = Field(0.12, ge=0, lt=1)  # relative drop at 300 mm from the centre
    table_seed: int = Field(0, ge=0, le=MAX_SEED)
    # sub-pixel samples per pixel side of the parts' coverage (16: exact to 1/256 of a pixel's
    # area); more is closer to a real sensor's continuous integration, and slower to render
    coverage_supersample: int = Field(16, ge=1, le=32)


@SCENES.register("valve", settings=ValveScene)
@dataclass(frozen=True)
class Valve:
    parts: tuple[Part, ...]
    table: np.ndarray  # radiance texture of the table, TABLE_MM_PER_PX per texel
    table_origin_mm: np.ndarray
    supersample: int = 16  # ValveScene.coverage_supersample
    # derived from the parts in __post_init__
    points_mm: np.ndarray = field(init=False, repr=False, compare=False)
    spans: list[tuple[int, int]] = field(init=False, repr=False, compare=False)
    greys: list[int] = field(init=False, repr=False, compare=False)
    starts: np.ndarray = field(init=False, repr=False, compare=False)
    centers_mm: np.ndarray = field(init=False, repr=False, compare=False)
    hulls: list[np.ndarray] = field(init=False, repr=False, compare=False)
    table_basis: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # All parts' points in one array, so a render projects them with one product.
        object.__setattr__(self, "points_mm", np.concatenate([p.points_mm for p in self.parts]))
        ends = np.cumsum([len(p.points_mm) for p in self.parts])
        object.__setattr__(self, "spans", list(zip(np.r_[0, ends[:-1]].tolist(), ends.tolist())))  # ints slice faster
        object.__setattr__(self, "greys", [min(max(round(p.shade_grey), 0), 255) for p in self.parts])
        object.__setattr__(self, "starts", np.r_[0, ends[:-1]])
        # Each part's centre, the point whose depth orders the parts. Rounded to 1e-9 mm, so
        # that parts designed about one centre (the body and the pipe) tie exactly at every
        # pose, rather than in the order rounding noise gives them.
        object.__setattr__(self, "centers_mm", np.round(np.stack([p.points_mm.mean(axis=0) for p in self.parts]), 9))
        # Each part's solid, the convex hull of its points, as half-spaces n·p + b ≤ 0 (its image
        # is the hull of its projected points, so a pixel centre is inside the drawn part exactly
        # when its ray meets this solid): the depth map and the shading take it from there.
        object.__setattr__(self, "hulls", [ConvexHull(p.points_mm).equations for p in self.parts])
        # plane_homography's basis of the table (columns u · mm, v · mm, origin), once
        basis = np.empty((3, 3))
        basis[:, 0], basis[:, 1], basis[:, 2] = (TABLE_MM_PER_PX, 0, 0), (0, TABLE_MM_PER_PX, 0), self.table_origin_mm
        object.__setattr__(self, "table_basis", basis)

    @staticmethod
    def from_config(cfg: ValveScene, defects: DefectsConfig | None = None) -> Valve:
        """The valve of ``cfg``, with the flaws of ``defects`` (:mod:`pipeline.perturbations.defects`)."""
        kinds = set(defects.items) if defects is not None else set()
        unknown = kinds - set(DEFECT_KINDS)
        if unknown:
            raise ParamsError(
                f"defects.items: the valve has no {', '.join(sorted(unknown))} (its defects: {', '.join(DEFECT_KINDS)})"
            )
        flaws = _FlawDraws.drawn(defects, cfg.spokes)
        parts = _body_parts(cfg) + _wheel_parts(cfg, kinds, flaws, defects)
        if "scratch" in kinds:  # bright metal through the paint, along a parallel of the body's upper half
            assert defects is not None  # kinds come from defects
            body_r, pipe_h = cfg.scale * cfg.body_diameter_mm / 2, cfg.scale * cfg.pipe_height_mm
            parts += [
                (strip, min(cfg.object_grey + 90, 255.0))
                for strip in _scratch_strips(
                    np.array([0, 0, pipe_h], float),
                    body_r,
                    flaws.scratch_azimuth,
                    defects.scratch_length_mm,
                    defects.scratch_width_mm,
                )
            ]
        # Place on the table: turn by yaw, then height h above the table → depth distance - h.
        c, s_ = np.cos(np.radians(cfg.yaw_deg)), np.sin(np.radians(cfg.yaw_deg))
        yaw = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])

        def place(pts: np.ndarray) -> np.ndarray:
            q = pts @ yaw.T
            return np.stack([q[:, 0], q[:, 1], cfg.distance_mm - q[:, 2]], axis=1)

        placed = tuple(Part(place(pts), float(np.clip(shade, 0, 255))) for pts, shade in parts)
        stain = (yaw[:2, :2] @ flaws.stain_xy, defects) if "stain" in kinds and defects is not None else None
        origin = np.array([-TABLE_HALF_MM, -TABLE_HALF_MM, cfg.distance_mm])
        return Valve(placed, _table(cfg, stain), origin, cfg.coverage_supersample)

    def keypoints_mm(self) -> None:
        return None

    def _projected(
        self, camera: PinholeCamera, camera_pose: Pose
    ) -> tuple[np.ndarray, np.ndarray, list[int], np.ndarray]:
        """Every part's points in pixels (N, 2) and depths (N,), the parts' draw order (far
        first), and the projection matrix."""
        if camera_pose.translation_mm[2] >= self.table_origin_mm[2]:
            raise NoViewError("valve: the camera is at or below the table surface")
        P = projection_matrix(camera, camera_pose)
        uv, z = project(camera, camera_pose, self.points_mm, P=P)  # every part at once
        if not np.isfinite(uv).all():
            raise NoViewError("valve: part of the valve is behind the camera")
        # Far first by the depth of the part's centre; parts about one centre are drawn by how
        # near they reach, so the body (a sphere) covers the pipe that runs through it.
        depths = self.centers_mm @ P[2, :3] + P[2, 3]
        nearest = np.minimum.reduceat(z, self.starts)
        return uv, z, np.lexsort((-nearest, -depths)).tolist(), P

    def render(self, camera: PinholeCamera, camera_pose: Pose, light: Light | None = None) -> np.ndarray:
        """Radiance (float32 (H, W)): the back-lit table, the valve's parts over it.

        Under a directional ``light`` (:mod:`pipeline.perturbations.lighting`) each part's shade is
        its albedo times the light on the face of it that each pixel centre sees (the faces of its
        hull); the back-lit table is left as it is (its light from below outshines the front
        light's reflection, and so the shadow of the valve on it).
        """
        uv, _z, order, P = self._projected(camera, camera_pose)
        H = P[:, :3] @ self.table_basis  # plane_homography of the table
        H[:, 2] += P[:, 3]
        img = warp_plane(self.table, H, camera.shape)  # the table fills the view
        drawn = rasterize_convex_parts(
            uv,
            [self.spans[i] for i in order],
            [self.greys[i] for i in order],
            camera.shape,
            background_shade=self.parts[0].shade_grey,
            supersample=self.supersample,
        )
        if drawn is not None:
            cover, shade, box = drawn
            if light is not None:
                shade *= self._light_factor(camera, camera_pose, light, box).astype(np.float32)
            roi = img[box]
            shade -= roi
            shade *= cover
            roi += shade
        return img

    def _light_factor(
        self, camera: PinholeCamera, camera_pose: Pose, light: Light, box: tuple[slice, slice]
    ) -> np.ndarray:
        """``ambient + diffuse · max(0, n · l)`` (box-sized) with ``n`` the normal of the face each
        pixel centre sees; a rim pixel whose centre misses the valve takes an upward face's."""
        _, _, normals = self.parts_depth_mm(camera, camera_pose, normals=True)
        n = normals[box]
        missed = ~np.isfinite(n[..., 0])
        n[missed] = (0.0, 0.0, -1.0)  # up, toward the camera
        return light.shade(n)

    def parts_depth_mm(self, camera: PinholeCamera, camera_pose: Pose, normals: bool = False):
        """Depth (mm, float64 (H, W); ``inf`` off the valve) of the part each pixel centre shows,
        and that part's index (int (H, W); -1 off the valve), in the render's draw order; with
        ``normals``, also the outward normal (reference frame, (H, W, 3); NaN off the valve) of
        the face of the part's hull that the pixel's ray enters.

        The render draws each part as the hull of its projected points, nearer parts (by their
        centre) over farther ones; a pixel centre inside a drawn part is a ray that meets the
        part's solid (the hull of its 3-D points), which gives the depth where it enters it.
        """
        uv, _, order, _ = self._projected(camera, camera_pose)
        rays = pixel_rays(camera)
        depth = np.full(camera.shape, np.inf)
        part = np.full(camera.shape, -1, dtype=np.int64)
        normal = np.full((*camera.shape, 3), np.nan) if normals else None
        h, w = camera.shape
        for i in order:  # far first: nearer parts overwrite
            a, b = self.spans[i]
            pts = uv[a:b]
            u0, v0 = max(int(np.floor(pts[:, 0].min())), 0), max(int(np.floor(pts[:, 1].min())), 0)
            u1, v1 = min(int(np.ceil(pts[:, 0].max())) + 1, w), min(int(np.ceil(pts[:, 1].max())) + 1, h)
            if u0 >= u1 or v0 >= v1:
                continue
            box = (slice(v0, v1), slice(u0, u1))
            s_in, face = convex_entry_depth_mm(
                halfspaces_in_camera(self.hulls[i], camera_pose), rays[box].reshape(-1, 3)
            )
            s_in, face = s_in.reshape(v1 - v0, u1 - u0), face.reshape(v1 - v0, u1 - u0)
            hit = np.isfinite(s_in)
            depth[box][hit] = s_in[hit]
            part[box][hit] = i
            if normal is not None:
                normal[box][hit] = self.hulls[i][face[hit], :3]
        return (depth, part, normal) if normals else (depth, part)

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Depth (mm along the optical axis, float32 (H, W)) of what each pixel centre shows:
        the valve's part (:meth:`parts_depth_mm`), else the table; ``inf`` past the table's edge."""
        parts, _ = self.parts_depth_mm(camera, camera_pose)
        table = plane_depth_mm(camera, camera_pose, float(self.table_origin_mm[2]))
        # the table is a square of 2·TABLE_HALF_MM: beyond it nothing is (the render shows 0 there)
        hit = camera_pose.translation_mm + table[..., None] * (pixel_rays(camera) @ camera_pose.rotation_matrix.T)
        with np.errstate(invalid="ignore"):
            off = (np.abs(hit[..., 0]) > TABLE_HALF_MM) | (np.abs(hit[..., 1]) > TABLE_HALF_MM)
        table[off] = np.inf
        return np.where(np.isfinite(parts), parts, table).astype(np.float32)

    def object_mask(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Pixels (bool (H, W)) whose centre shows the valve, not the table: the object's image."""
        return np.isfinite(self.parts_depth_mm(camera, camera_pose)[0])


@dataclass(frozen=True)
class _FlawDraws:
    """What the defects draw from their seed, in a fixed order: each kind always draws, so one
    kind's flaw does not move when another is added or removed."""

    missing_spoke: int = -1
    chip_start: float = 0.0
    scratch_azimuth: float = 0.0
    stain_xy: np.ndarray = field(default_factory=lambda: np.zeros(2))  # mm, on the table before the yaw

    @staticmethod
    def drawn(defects: DefectsConfig | None, spokes: int) -> _FlawDraws:
        if defects is None:
            return _FlawDraws()
        rng = np.random.default_rng(defects.seed)
        return _FlawDraws(
            missing_spoke=int(rng.integers(max(spokes, 1))),
            chip_start=float(rng.uniform(0.0, 2 * np.pi)),
            scratch_azimuth=float(rng.uniform(0.0, 2 * np.pi)),
            stain_xy=rng.uniform(-1.0, 1.0, 2) * 150.0,
        )


def _p(x: float, y: float, h: float) -> np.ndarray:
    """A point of the object frame (x, y, height), mm."""
    return np.array([x, y, h], float)


def _body_parts(cfg: ValveScene) -> list[tuple[np.ndarray, float]]:
    """The globe body, the pipe and its nuts, the bonnet, the stem and the hub (and the drain
    plug): each part's points (object frame, mm) and grey."""
    s = cfg.scale
    body_r, pipe_r = s * cfg.body_diameter_mm / 2, s * cfg.pipe_diameter_mm / 2
    pipe_h, half_len = s * cfg.pipe_height_mm, s * cfg.pipe_length_mm / 2
    nut_r, nut_len = s * cfg.nut_diameter_mm / 2, s * cfg.nut_length_mm
    stem_r, wheel_h = s * cfg.stem_diameter_mm / 2, s * cfg.wheel_height_mm
    bonnet_r = 0.55 * body_r
    bonnet_top = pipe_h + 1.6 * body_r
    g = cfg.object_grey
    parts: list[tuple[np.ndarray, float]] = [
        (sphere(_p(0, 0, pipe_h), body_r), g),
        (cylinder(_p(-half_len + nut_len, 0, pipe_h), _p(half_len - nut_len, 0, pipe_h), pipe_r), g + 8),
        (cylinder(_p(-half_len, 0, pipe_h), _p(-half_len + nut_len, 0, pipe_h), nut_r, n=6), g + 16),
        (cylinder(_p(half_len - nut_len, 0, pipe_h), _p(half_len, 0, pipe_h), nut_r, n=6), g + 16),
        (cylinder(_p(0, 0, pipe_h), _p(0, 0, bonnet_top), bonnet_r), g - 4),
        (cylinder(_p(0, 0, bonnet_top), _p(0, 0, wheel_h + 6 * s), stem_r), g + 20),
        (cylinder(_p(0, 0, wheel_h - 6 * s), _p(0, 0, wheel_h + 6 * s), 2.0 * stem_r), g + 24),
    ]
    if cfg.drain_plug:
        parts.append((cylinder(_p(0, 0, 0.6 * pipe_h), _p(0, body_r + 18 * s, 0.6 * pipe_h), 9 * s, n=6), g + 12))
    return parts


def _wheel_parts(
    cfg: ValveScene, kinds: Collection[str], flaws: _FlawDraws, defects: DefectsConfig | None
) -> list[tuple[np.ndarray, float]]:
    """The hand wheel's spokes and rim segments (a missing spoke, a chipped rim if flawed)."""
    s = cfg.scale
    wheel_h, wheel_r, rim_r = s * cfg.wheel_height_mm, s * cfg.wheel_diameter_mm / 2, s * cfg.wheel_rim_mm / 2
    parts: list[tuple[np.ndarray, float]] = []
    for k in range(cfg.spokes):
        if "missing_spoke" in kinds and k == flaws.missing_spoke:
            continue
        a = 2 * np.pi * k / cfg.spokes + np.pi / 4
        spoke = cylinder(_p(0, 0, wheel_h), _p(wheel_r * np.cos(a), wheel_r * np.sin(a), wheel_h), 0.7 * rim_r, n=8)
        parts.append((spoke, cfg.object_grey + 4))
    segments = 18
    arcs = [(2 * np.pi * k / segments, 2 * np.pi * (k + 1) / segments) for k in range(segments)]
    if "chipped_rim" in kinds:  # the rim's arc from chip_start, chip_mm long, is gone
        assert defects is not None  # kinds come from defects
        arcs = _without_arc(arcs, flaws.chip_start, defects.chip_mm / wheel_r)
    for a0, a1 in arcs:
        a, b = wheel_r * np.array([np.cos(a0), np.sin(a0)]), wheel_r * np.array([np.cos(a1), np.sin(a1)])
        parts.append((cylinder(_p(a[0], a[1], wheel_h), _p(b[0], b[1], wheel_h), rim_r, n=8), cfg.object_grey - 8))
    return parts


def _table(cfg: ValveScene, stain: tuple[np.ndarray, DefectsConfig] | None) -> np.ndarray:
    """The back-lit table's radiance (float32 (n, n), TABLE_MM_PER_PX a texel): bright centre,
    smooth fall-off, faint diffuser grain; ``stain``: a blot's centre (mm, table frame) and its
    defects, dirt on the diffuser that lets less of the back light through."""
    n = int(2 * TABLE_HALF_MM / TABLE_MM_PER_PX)
    xy = (np.arange(n) + 0.5) * TABLE_MM_PER_PX - TABLE_HALF_MM
    r2 = (xy[None, :] ** 2 + xy[:, None] ** 2) / 300.0**2
    grain = smooth_noise(np.random.default_rng(cfg.table_seed), (n, n), (1.5, 6.0), (0.5, 1.0))
    table = cfg.table_grey * (1.0 - cfg.backlight_falloff * r2) * (1.0 + 0.01 * grain)
    if stain is not None:
        (x0, y0), defects = stain[0].tolist(), stain[1]
        sigma = defects.stain_diameter_mm / 4.0  # the blot's half-darkening diameter is about its size
        blot = portable_math.exp(-((xy[None, :] - x0) ** 2 + (xy[:, None] - y0) ** 2) / (2.0 * sigma**2))
        table = table * (1.0 - defects.stain_contrast * blot)
    return np.clip(table, 0, 255).astype(np.float32)
