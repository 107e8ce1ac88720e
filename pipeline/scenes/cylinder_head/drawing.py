"""Drawing operations of the cylinder head: each draws one kind of thing.

Textures and their coverage masks live on one texel grid, :class:`TextureFrame` (the part's
rectangle plus a margin, ``MM_PER_TEXEL`` a texel, rows along the object plane's y). A
texture is ``float (H, W)`` grey levels 0…255, a coverage ``float32 (H, W)`` in 0…1. Edges are
anti-aliased by OpenCV's ``LINE_AA`` fills at 1/16 texel (``shift=4``). Wall faces, depths and
pixel boxes are in the reference frame (mm) and the image (px).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from pipeline import portable_math
from pipeline.geometry import Pose
from pipeline.render import smooth_noise
from pipeline.scenes.cylinder_head.layout import CIRCLE_POINTS, Hole, ObjectPlane, Rib, Scratch, Stain

MM_PER_TEXEL = 2.0  # texture sampling: about half the image's 3.7 mm pixel at 550 mm
MARGIN_TEXELS = 8
PIECE_MARGIN_TEXELS = 3  # a rib-top piece's border: its anti-aliased rim and the bilinear footprint
SCRATCH_BRIGHTNESS = 1.6  # × the surface grey: bare metal in a scratch


@dataclass(frozen=True)
class TextureFrame:
    """The texel grid every layer shares."""

    origin_mm: np.ndarray  # (2,) object-plane position where texel (0, 0) is sampled (the warp's texel centre)
    shape_texels: tuple[int, int]  # (H, W)

    @staticmethod
    def around(length_mm: float, width_mm: float) -> TextureFrame:
        """The grid over a ``length_mm`` × ``width_mm`` part centred on the origin, plus a margin."""
        w = int(np.ceil(length_mm / MM_PER_TEXEL)) + 2 * MARGIN_TEXELS
        h = int(np.ceil(width_mm / MM_PER_TEXEL)) + 2 * MARGIN_TEXELS
        origin = np.array([-length_mm / 2, -width_mm / 2]) - MARGIN_TEXELS * MM_PER_TEXEL
        return TextureFrame(origin, (h, w))

    def fixed_point(self, xy_mm: np.ndarray | Sequence[float] | Sequence[Sequence[float]]) -> np.ndarray:
        """Object-plane points (..., 2) mm → texel coordinates (..., 2) in 1/16 texel, int32."""
        return np.round((np.asarray(xy_mm, float) - self.origin_mm) / MM_PER_TEXEL * 16).astype(np.int32)

    def texel_centres_mm(self) -> tuple[np.ndarray, np.ndarray]:
        """Object-plane x (W,) and y (H,) mm, ``origin + (i + ½) texel``: the grid the stain's blot is
        evaluated on. It lies half a texel (1 mm) past where the warp samples the texels
        (:meth:`fixed_point`); kept, so the stained renders stay byte-identical."""
        xs = self.origin_mm[0] + (np.arange(self.shape_texels[1]) + 0.5) * MM_PER_TEXEL
        ys = self.origin_mm[1] + (np.arange(self.shape_texels[0]) + 0.5) * MM_PER_TEXEL
        return xs, ys


@dataclass(frozen=True)
class Layer:
    """A textured plane parallel to the deck at ``depth_mm`` (premultiplied value and alpha)."""

    depth_mm: float
    premult: np.ndarray  # float32 (H, W): grey × alpha
    alpha: np.ndarray  # float32 (H, W) coverage
    origin_mm: np.ndarray | None = None  # (3,) reference-frame position of texel (0, 0)


@dataclass(frozen=True)
class Piece:
    """One rib's part of a rib-top layer: a small layer and where it sits in the big one."""

    layer: Layer
    offset_texels: tuple[int, int]  # (column, row) of its texel (0, 0) in the big layer


@dataclass(frozen=True)
class WallFace:
    """One planar face of a wall, for shading under a directional light."""

    corners_mm: np.ndarray  # (4, 3) reference frame
    normal: np.ndarray  # (3,) unit, out of the solid (into a chamber for its wall)
    albedo_grey: float


# --------------------------------------------------------------------------- coverage masks


def coverage(frame: TextureFrame, draw: Callable[[np.ndarray], None]) -> np.ndarray:
    """What ``draw`` fills (255) in an empty ``uint8`` texel grid, as a ``float32 (H, W)`` coverage."""
    m = np.zeros(frame.shape_texels, np.uint8)
    draw(m)
    return m.astype(np.float32) / 255.0


def fill_circle(
    mask: np.ndarray, frame: TextureFrame, center_mm: Sequence[float], radius_mm: float, value: int
) -> None:
    """Fill a circle (object-plane centre and radius, mm) in ``mask`` (uint8 (H, W)) with ``value``."""
    c = frame.fixed_point(center_mm)
    cv2.circle(mask, (int(c[0]), int(c[1])), int(round(radius_mm / MM_PER_TEXEL * 16)), value, -1, cv2.LINE_AA, shift=4)


def discs_coverage(frame: TextureFrame, centers_mm: Iterable[Sequence[float]], radius_mm: float) -> np.ndarray:
    """Coverage (H, W) of circles of ``radius_mm`` about ``centers_mm``: the chambers' floors."""

    def draw(m: np.ndarray) -> None:
        for c in centers_mm:
            fill_circle(m, frame, c, radius_mm, 255)

    return coverage(frame, draw)


def deck_coverage(
    frame: TextureFrame, length_mm: float, width_mm: float, openings_mm: Sequence[Sequence[float]], radius_mm: float
) -> np.ndarray:
    """Coverage (H, W) of the deck: the part's rectangle without the chambers' openings."""

    def draw(m: np.ndarray) -> None:
        lo, hi = frame.fixed_point([-length_mm / 2, -width_mm / 2]), frame.fixed_point([length_mm / 2, width_mm / 2])
        cv2.rectangle(m, (int(lo[0]), int(lo[1])), (int(hi[0]), int(hi[1])), 255, -1, cv2.LINE_AA, shift=4)
        for c in openings_mm:
            fill_circle(m, frame, c, radius_mm, 0)

    return coverage(frame, draw)


def outlines_coverage(frame: TextureFrame, outlines_mm: Iterable[np.ndarray]) -> np.ndarray:
    """Coverage (H, W) of convex object-plane outlines (each (N, 2) mm): rib tops."""

    def draw(m: np.ndarray) -> None:
        for outline in outlines_mm:
            cv2.fillConvexPoly(m, frame.fixed_point(outline), 255, cv2.LINE_AA, shift=4)

    return coverage(frame, draw)


def shadow_coverage(
    frame: TextureFrame, casters: Iterable[tuple[np.ndarray, float]], shift_mm_per_mm: np.ndarray
) -> np.ndarray:
    """Coverage (H, W) of the shadows that prisms cast on a plane: each caster an outline (N, 2)
    mm and its rise (mm) above the plane, its shadow the hull of the outline and of the outline
    moved ``rise · shift_mm_per_mm`` (2,) (:meth:`pipeline.perturbations.lighting.Light.shadow_shift`)."""

    def draw(m: np.ndarray) -> None:
        for outline, rise in casters:
            hull = cv2.convexHull(frame.fixed_point(np.concatenate([outline, outline + rise * shift_mm_per_mm])))
            cv2.fillConvexPoly(m, hull, 255, cv2.LINE_AA, shift=4)

    return coverage(frame, draw)


# --------------------------------------------------------------------------- textures


def albedo_fields(
    rng: np.random.Generator, frame: TextureFrame, texture_scale_mm: float, count: int
) -> list[np.ndarray]:
    """``count`` zero-mean unit-std random fields (H, W), blobs of about ``texture_scale_mm``, one a
    surface, drawn from ``rng`` one after the other."""
    sigma = texture_scale_mm / MM_PER_TEXEL
    return [
        smooth_noise(rng, frame.shape_texels, (0.6 * sigma, sigma, 3 * sigma), (0.5, 1.0, 0.7)) for _ in range(count)
    ]


def baked_texture(field: np.ndarray, surface_grey: float, shade: float, contrast: float) -> np.ndarray:
    """The texture (H, W) of a surface under the baked ceiling light: its grey, times its
    ``shade``, varied by ``contrast`` × the albedo ``field`` (H, W)."""
    return np.clip(surface_grey * shade * (1.0 + contrast * field), 0, 255)


def paint_holes(texture: np.ndarray, frame: TextureFrame, holes: Iterable[Hole]) -> np.ndarray:
    """``texture`` (H, W) with each hole painted in its grey over its anti-aliased disc, in place.

    Narrow deep holes are dark all the way down (walls included), so they are painted into
    their surface rather than drawn as separate depths: they are a few pixels wide.
    """
    for hole in holes:
        m = np.zeros(frame.shape_texels, np.uint8)
        fill_circle(m, frame, hole.center_mm, hole.radius_mm, 255)
        a = m.astype(np.float32) / 255.0
        texture += a * (hole.grey - texture)
    return texture


def paint_scratch(texture: np.ndarray, frame: TextureFrame, scratch: Scratch, surface_grey: float) -> np.ndarray:
    """``texture`` (H, W) with a scratch's line of bare metal (SCRATCH_BRIGHTNESS × the surface grey)."""
    m = np.zeros(frame.shape_texels, np.uint8)
    a, b = frame.fixed_point(scratch.ends_mm[0]), frame.fixed_point(scratch.ends_mm[1])
    width = max(1, int(round(scratch.width_mm / MM_PER_TEXEL)))
    cv2.line(m, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), 255, width, cv2.LINE_AA, shift=4)
    a_m = m.astype(np.float32) / 255.0
    return texture + a_m * (min(SCRATCH_BRIGHTNESS * surface_grey, 255.0) - texture)


def paint_stain(texture: np.ndarray, frame: TextureFrame, stain: Stain) -> np.ndarray:
    """``texture`` (H, W) darkened by a stain's Gaussian blot (σ = a quarter of its diameter)."""
    xs, ys = frame.texel_centres_mm()
    sig = stain.diameter_mm / 4.0
    blot = portable_math.exp(
        -((xs[None, :] - stain.center_mm[0]) ** 2 + (ys[:, None] - stain.center_mm[1]) ** 2) / (2.0 * sig * sig)
    )
    return texture * (1.0 - stain.contrast * blot)


def paint_deck_marks(
    texture: np.ndarray, frame: TextureFrame, scratch: Scratch | None, stain: Stain | None, surface_grey: float
) -> np.ndarray:
    """The deck's albedo (H, W) with its scratch and stain (either may be None): they are in the
    deck's surface, under whatever light falls on it."""
    if scratch is not None:
        texture = paint_scratch(texture, frame, scratch, surface_grey)
    if stain is not None:
        texture = paint_stain(texture, frame, stain)
    return texture


def premultiplied(texture: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(texture · alpha, alpha)`` as float32 (H, W) each, what :class:`Layer` holds."""
    return (texture * alpha).astype(np.float32), alpha.astype(np.float32)


def rib_top_pieces(frame: TextureFrame, ribs: Sequence[Rib], layer: Layer) -> list[Piece] | None:
    """The rib-top layer of ``ribs`` (one height) cut into one small layer per rib, or None.

    A group's ribs lie far apart on the part, so the group's layer box spans most of the
    view; each rib's own piece, drawn within the box of its own top, warps a fraction of
    it. The cut changes nothing: each piece holds exactly the layer's texels around one
    rib, with ``PIECE_MARGIN_TEXELS`` of nothing else around them (else: None, one layer).
    """
    pieces = []
    h, w = layer.alpha.shape
    for r in ribs:
        alone = np.zeros(layer.alpha.shape, np.uint8)
        cv2.fillConvexPoly(alone, frame.fixed_point(r.outline_mm), 255, cv2.LINE_AA, shift=4)
        ts, ss = np.nonzero(alone)
        t0, s0 = max(int(ts.min()) - PIECE_MARGIN_TEXELS, 0), max(int(ss.min()) - PIECE_MARGIN_TEXELS, 0)
        t1, s1 = min(int(ts.max()) + PIECE_MARGIN_TEXELS + 1, h), min(int(ss.max()) + PIECE_MARGIN_TEXELS + 1, w)
        alpha = layer.alpha[t0:t1, s0:s1]
        if not np.array_equal(alpha, alone[t0:t1, s0:s1].astype(np.float32) / 255.0):
            return None  # another rib of the group comes within the margin
        pieces.append(Piece(Layer(layer.depth_mm, layer.premult[t0:t1, s0:s1].copy(), alpha.copy()), (s0, t0)))
    return pieces


def lit_albedo(field: np.ndarray, albedo_grey: float, contrast: float) -> np.ndarray:
    """A surface's albedo (H, W) with the baked shades taken out: ``albedo_grey`` varied by
    ``contrast`` × the albedo ``field`` (H, W)."""
    return albedo_grey * (1.0 + contrast * field)


def light_map(ambient: float, direct: float, shadow: np.ndarray) -> np.ndarray:
    """What a face turned up gets of a directional light: ``ambient + direct · (1 − shadow)``,
    with ``direct`` the light's diffuse share on it and ``shadow`` its coverage (H, W)."""
    return ambient + direct * (1.0 - shadow)


# --------------------------------------------------------------------------- walls


def chamber_wall_faces(
    plane: ObjectPlane, center_mm: Sequence[float], radius_mm: float, deck_mm: float, depth_mm: float, grey: float
) -> list[WallFace]:
    """A chamber's wall as CIRCLE_POINTS faces from the deck down ``depth_mm``, normals inward."""
    a = np.linspace(0, 2 * np.pi, CIRCLE_POINTS + 1)
    ring = np.stack([center_mm[0] + radius_mm * np.cos(a), center_mm[1] + radius_mm * np.sin(a)], axis=1)
    faces = []
    for k in range(CIRCLE_POINTS):
        xy = ring[[k, k + 1, k + 1, k]]
        corners = np.concatenate([plane.to_ref(xy[:2], deck_mm), plane.to_ref(xy[2:], deck_mm + depth_mm)])
        mid = 0.5 * (a[k] + a[k + 1])
        inward = -(np.cos(mid) * plane.u_axis + np.sin(mid) * plane.v_axis)
        faces.append(WallFace(corners, inward, grey))
    return faces


def rib_wall_faces(plane: ObjectPlane, rib: Rib, deck_mm: float) -> list[WallFace]:
    """A rib's side walls from the deck up to its top, an outline edge each, normals outward."""
    o = rib.outline_mm
    centre = o.mean(axis=0)
    faces = []
    for k in range(len(o)):
        p0, p1 = o[k], o[(k + 1) % len(o)]
        edge = p1 - p0
        normal = np.array([edge[1], -edge[0]]) / np.linalg.norm(edge)
        if normal @ (0.5 * (p0 + p1) - centre) < 0:
            normal = -normal
        corners = np.concatenate(
            [plane.to_ref(np.stack([p0, p1]), deck_mm), plane.to_ref(np.stack([p1, p0]), deck_mm - rib.height_mm)]
        )
        faces.append(WallFace(corners, plane.direction(normal), rib.grey))
    return faces


def chamber_wall_depth_mm(
    camera_pose: Pose,
    rays: np.ndarray,
    plane: ObjectPlane,
    centers_mm: Sequence[Sequence[float]],
    radius_mm: float,
    deck_mm: float,
    floor_mm: float,
) -> np.ndarray:
    """Depth (H, W) mm of the chamber wall seen through each opening (a circle in the deck):
    where the ray (``rays`` (H, W, 3), camera frame, per mm of depth) leaves the chamber's
    cylinder, at most the floor's depth; inf elsewhere."""
    r, c = camera_pose.rotation_matrix, camera_pose.translation_mm
    world = rays @ r.T  # ray directions in the reference frame, per mm of depth
    with np.errstate(divide="ignore", invalid="ignore"):
        s_deck = (deck_mm - c[2]) / world[..., 2]
        s_floor = (floor_mm - c[2]) / world[..., 2]
    out = np.full(rays.shape[:2], np.inf)
    # object-plane (x, y) of each ray's point at the deck, and of its direction
    to_obj = np.stack([plane.u_axis[:2], plane.v_axis[:2]])  # rows: the object plane's axes
    deck_xy = (c[:2] + s_deck[..., None] * world[..., :2]) @ to_obj.T
    dir_xy = world[..., :2] @ to_obj.T
    for cx, cy in centers_mm:
        rel = deck_xy - (cx, cy)
        # the hole in the deck's texture: the circle, grown by OpenCV's anti-aliased rim (a texel)
        inside = (s_deck > 0) & ((rel**2).sum(axis=-1) <= (radius_mm + MM_PER_TEXEL) ** 2)
        if not inside.any():
            continue
        # |rel + t · dir| = rc for t ≥ 0 (t in mm of depth past the deck): the far root
        qa = (dir_xy[inside] ** 2).sum(axis=1)
        qb = 2.0 * (rel[inside] * dir_xy[inside]).sum(axis=1)
        qc = (rel[inside] ** 2).sum(axis=1) - radius_mm**2
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (-qb + np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
        t = np.where(qa > 0, t, np.inf)  # a ray straight down the axis meets the floor
        out[inside] = np.minimum(s_deck[inside] + t, s_floor[inside])
    return out


def pixel_box(points_px: np.ndarray, shape: tuple[int, int]) -> tuple[slice, slice] | None:
    """The pixels (rows, cols) whose centres can lie in the hull of ``points_px`` (N, 2); None if none."""
    h, w = shape
    u0, v0 = max(math.floor(points_px[:, 0].min()), 0), max(math.floor(points_px[:, 1].min()), 0)
    u1, v1 = min(math.ceil(points_px[:, 0].max()) + 1, w), min(math.ceil(points_px[:, 1].max()) + 1, h)
    return None if u0 >= u1 or v0 >= v1 else (slice(v0, v1), slice(u0, u1))
