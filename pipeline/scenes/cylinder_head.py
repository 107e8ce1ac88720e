"""``cylinder_head``: the deck face of an automobile cylinder head at close range (section 4).

A coarsely textured 3-D relief that fills the view: the deck face (``distance_mm`` from the
reference pose) with combustion chambers sunk ``chamber_depth_mm`` into it (valve seats and
a spark-plug hole deeper still), bolt holes and water ports through it, and raised rails,
ribs and bosses at the heights ``rib_heights_mm``. The layout is deliberately asymmetric
about both axes, as a real part is.

Rendering is exact painter's-algorithm compositing of planar layers, far to near:
background → chamber walls → chamber floors → deck → for each rib height, the ribs' side
walls (the convex hull of their projected bottom and top outlines) and then their tops.
Narrow deep holes (valve seats, bolt holes, water ports) are dark down to their bottom, walls
included, and only a few pixels wide, so they are painted dark into the surface they open in. Every planar surface is a texture warped by its own homography
(:func:`pipeline.render.plane_homography`), so surfaces at different depths move against
each other with true parallax and the nearer ones occlude the farther ones; holes and
edges are anti-aliased through the layers' alpha masks and OpenCV's anti-aliased fills.

The albedo is a coarse random field (blobs of ``texture_scale_mm``) drawn from
``texture_seed``: a new seed is a new part for scenes nobody tuned for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import cv2
import numpy as np
from pydantic import Field
from scipy.spatial import ConvexHull

from pipeline.camera import PinholeCamera
from pipeline.errors import NoViewError
from pipeline.geometry import Pose
from pipeline.render import (
    composite_plane,
    convex_entry_depth_mm,
    fill_convex_fixed,
    halfspaces_in_camera,
    pixel_rays,
    plane_coverage,
    plane_depth_mm,
    project,
    projection_matrix,
    smooth_noise,
)
from pipeline.scenes.base import SCENES
from pipeline.settings import Section

MM_PER_PX = 2.0  # texture sampling: about half the image's 3.7 mm pixel at 550 mm
MARGIN_PX = 8
PIECE_MARGIN_TEXELS = 3  # a rib-top piece's border: its anti-aliased rim and the bilinear footprint
CIRCLE_POINTS = 24

WALL_SHADE = 0.35  # side walls get much less of the ceiling light than faces turned up
FLOOR_SHADE = 0.45  # recessed floors are in the shadow of their walls
TOP_SHADE = 1.25  # raised, machined faces catch the most light
DEEP_GREY = 16.0


@dataclass(frozen=True)
class Layer:
    """A textured plane parallel to the deck at ``depth_mm`` (premultiplied value and alpha)."""

    depth_mm: float
    premult: np.ndarray
    alpha: np.ndarray
    origin_mm: np.ndarray | None = None  # reference-frame position of texel (0, 0)


@dataclass(frozen=True)
class Hole:
    center_mm: tuple[float, float]
    radius_mm: float
    rim_depth_mm: float
    grey: float


@dataclass(frozen=True)
class Rib:
    outline_mm: np.ndarray  # (N, 2) convex outline in the object plane
    height_mm: float
    grey: float


def _layout(cfg: CylinderHeadScene):
    """Holes (with their fill) and raised ribs of the part, in object-plane mm (x, y)."""
    d = cfg.distance_mm
    _half_l, _half_w = cfg.length_mm / 2, cfg.width_mm / 2
    n = cfg.chambers
    xs = (np.arange(n) - (n - 1) / 2) * cfg.chamber_pitch_mm
    rc = cfg.chamber_diameter_mm / 2
    chambers = [(float(x), 0.0) for x in xs]
    deep_floor = d + cfg.chamber_depth_mm
    seats: list[Hole] = []
    for x, y in chambers:
        # two larger intake and two smaller exhaust seats, and the spark-plug hole
        for sx, sy, r in ((-0.28, -0.27, 0.5), (0.28, -0.27, 0.5), (-0.3, 0.3, 0.42), (0.3, 0.3, 0.42)):
            seats.append(Hole((x + sx * rc, y + sy * rc), r * cfg.valve_seat_diameter_mm, deep_floor, DEEP_GREY))
        seats.append(Hole((x + 0.05 * rc, y + 0.02 * rc), 6.0, deep_floor, DEEP_GREY))
    bolt_y = rc + 26.0
    bolts = [Hole((float(x), s * bolt_y), cfg.bolt_hole_diameter_mm / 2, d, DEEP_GREY - 4)
             for x in (np.arange(n + 1) - n / 2) * cfg.chamber_pitch_mm for s in (-1, 1)]
    port_r = cfg.port_diameter_mm / 2
    # Water ports and ribs sit around the chambers, inside the view of the reference pose
    # (±235 mm at 550 mm), so that every depth of the relief is seen; positions in units of
    # the chamber pitch p, asymmetric about both axes.
    p = cfg.chamber_pitch_mm
    port_xy = [(-2.9, -1.9), (-2.0, 1.95), (-1.05, -2.0), (0.1, 2.05), (0.95, -1.95), (1.9, 1.9),
               (2.75, -1.8), (-0.45, -2.35)]
    ports = [Hole((fx * p, fy * p), port_r * (1.0 + 0.15 * (i % 3)), d, 34.0) for i, (fx, fy) in enumerate(port_xy)]

    def rect(x0, x1, y0, y1):
        return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)

    def disc(x, y, r):
        a = np.linspace(0, 2 * np.pi, CIRCLE_POINTS, endpoint=False)
        return np.stack([x + r * np.cos(a), y + r * np.sin(a)], axis=1)

    h = list(cfg.rib_heights_mm) + [cfg.rib_heights_mm[-1]] * 3
    g = cfg.surface_grey
    ribs = [
        # long ribs on both sides of the chamber row, one wider than the other
        Rib(rect(-3.4 * p, 3.3 * p, 1.4 * p, 1.64 * p), h[0], g),
        Rib(rect(-3.0 * p, 3.5 * p, -1.58 * p, -1.4 * p), h[0], g * 0.95),
        # a cross rib past the last chamber, and a shorter one past the first
        Rib(rect(2.05 * p, 2.25 * p, -1.25 * p, 1.2 * p), h[1], g * 1.05),
        Rib(rect(-2.4 * p, -2.22 * p, -0.6 * p, 1.1 * p), h[1], g),
        # bosses at three corners of the chamber block, and one on the rib line
        Rib(disc(-2.1 * p, 1.05 * p, 19.0), h[2], g * 1.1),
        Rib(disc(1.75 * p, -1.05 * p, 22.0), h[2], g),
        Rib(disc(-2.2 * p, -1.05 * p, 16.0), h[1], g * 1.05),
        Rib(disc(0.5 * p, 2.0 * p, 15.0), h[2], g * 0.95),
    ]
    return chambers, rc, seats, bolts, ports, ribs


class CylinderHeadScene(Section):
    """Section 4: the deck face of a cylinder head seen from close range, coarsely textured."""

    kind: Literal["cylinder_head"]
    distance_mm: float = Field(550.0, gt=0)  # deck face, from the reference pose
    yaw_deg: float = Field(0.0, ge=-180, le=180)
    length_mm: float = Field(900.0, gt=0)
    width_mm: float = Field(760.0, gt=0)
    chambers: int = Field(4, ge=1, le=8)
    chamber_pitch_mm: float = Field(100.0, gt=0)
    chamber_diameter_mm: float = Field(80.0, gt=0)
    chamber_depth_mm: float = Field(22.0, gt=0)
    valve_seat_diameter_mm: float = Field(28.0, gt=0)
    bolt_hole_diameter_mm: float = Field(14.0, gt=0)
    port_diameter_mm: float = Field(20.0, gt=0)
    rib_heights_mm: list[Annotated[float, Field(gt=0, le=200)]] = Field(default_factory=lambda: [16.0, 28.0, 40.0])
    surface_grey: float = Field(135.0, ge=0, le=255)
    background_grey: float = Field(25.0, ge=0, le=255)
    texture_seed: int = Field(7, ge=0)
    texture_contrast: float = Field(0.2, ge=0, le=1)  # relative std of the surface albedo
    texture_scale_mm: float = Field(25.0, gt=0)  # size of the coarse texture blobs


def _pixel_box(points_px: np.ndarray, shape: tuple[int, int]) -> tuple[slice, slice] | None:
    """The pixels (rows, cols) whose centres can lie in the hull of ``points_px`` (N, 2); None if none."""
    h, w = shape
    u0, v0 = max(math.floor(points_px[:, 0].min()), 0), max(math.floor(points_px[:, 1].min()), 0)
    u1, v1 = min(math.ceil(points_px[:, 0].max()) + 1, w), min(math.ceil(points_px[:, 1].max()) + 1, h)
    return None if u0 >= u1 or v0 >= v1 else (slice(v0, v1), slice(u0, u1))


@SCENES.register("cylinder_head", settings=CylinderHeadScene)
class CylinderHead:
    def __init__(self, cfg: CylinderHeadScene) -> None:
        self.cfg = cfg
        d = cfg.distance_mm
        chambers, rc, seats, bolts, ports, ribs = _layout(cfg)
        self.rc = rc
        self.chambers = chambers
        self.seats, self.through = seats, bolts + ports
        self.ribs = sorted(ribs, key=lambda r: r.height_mm)
        yaw = np.radians(cfg.yaw_deg)
        self.u_axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        self.v_axis = np.array([-np.sin(yaw), np.cos(yaw), 0.0])

        # One texture frame for every layer: the part's rectangle plus a margin.
        w_px = int(np.ceil(cfg.length_mm / MM_PER_PX)) + 2 * MARGIN_PX
        h_px = int(np.ceil(cfg.width_mm / MM_PER_PX)) + 2 * MARGIN_PX
        self.origin_xy = np.array([-cfg.length_mm / 2, -cfg.width_mm / 2]) - MARGIN_PX * MM_PER_PX
        self.shape_px = (h_px, w_px)
        rng = np.random.default_rng(cfg.texture_seed)
        sigma = cfg.texture_scale_mm / MM_PER_PX

        def albedo(shade: float) -> np.ndarray:
            field = smooth_noise(rng, self.shape_px, (0.6 * sigma, sigma, 3 * sigma), (0.5, 1.0, 0.7))
            return np.clip(cfg.surface_grey * shade * (1.0 + cfg.texture_contrast * field), 0, 255)

        def mask(draw) -> np.ndarray:
            m = np.zeros(self.shape_px, np.uint8)
            draw(m)
            return m.astype(np.float32) / 255.0

        def px(xy):
            return np.round((np.asarray(xy, float) - self.origin_xy) / MM_PER_PX * 16).astype(np.int32)

        def circle(m, center, r, value):
            c = px(center)
            cv2.circle(m, (int(c[0]), int(c[1])), int(round(r / MM_PER_PX * 16)), value, -1, cv2.LINE_AA, shift=4)

        def chamber_floor(m):
            for c in chambers:
                circle(m, c, rc, 255)

        def deck(m):
            lo, hi = px([-cfg.length_mm / 2, -cfg.width_mm / 2]), px([cfg.length_mm / 2, cfg.width_mm / 2])
            cv2.rectangle(m, (int(lo[0]), int(lo[1])), (int(hi[0]), int(hi[1])), 255, -1, cv2.LINE_AA, shift=4)
            for c in chambers:
                circle(m, c, rc, 0)

        def holes(tex, group):
            # Narrow deep holes are dark all the way down (walls included), so they are painted
            # into their surface rather than drawn as separate depths: they are a few pixels wide.
            for hole in group:
                m = np.zeros(self.shape_px, np.uint8)
                circle(m, hole.center_mm, hole.radius_mm, 255)
                a = m.astype(np.float32) / 255.0
                tex += a * (hole.grey - tex)
            return tex

        layers = [Layer(d + cfg.chamber_depth_mm, *self._premult(holes(albedo(FLOOR_SHADE), seats),
                                                                 mask(chamber_floor))),
                  Layer(d, *self._premult(holes(albedo(1.0), self.through), mask(deck)))]
        self.below_deck, self.deck = layers
        self.tops: list[tuple[float, list[Rib], Layer]] = []
        self._top_pieces: list[list[tuple[Layer, tuple[int, int]]] | None] = []
        for height in sorted({r.height_mm for r in self.ribs}):
            group = [r for r in self.ribs if r.height_mm == height]

            def tops(m, group=group):
                for r in group:
                    cv2.fillConvexPoly(m, px(r.outline_mm), 255, cv2.LINE_AA, shift=4)

            tex = albedo(TOP_SHADE)
            self.tops.append((height, group, Layer(d - height, *self._premult(tex, mask(tops)))))
            self._top_pieces.append(self._pieces(group, self.tops[-1][2], px))

        self._build_draw_list()

    def _pieces(self, group: list[Rib], layer: Layer, px) -> list[tuple[Layer, tuple[int, int]]] | None:
        """The rib-top layer cut into one small layer per rib, with its texel offset, or None.

        A group's ribs lie far apart on the part, so the group's layer box spans most of the
        view; each rib's own piece, drawn within the box of its own top, warps a fraction of
        it. The cut changes nothing: each piece holds exactly the layer's texels around one
        rib, with ``PIECE_MARGIN_TEXELS`` of nothing else around them (else: None, one layer).
        """
        pieces = []
        h, w = layer.alpha.shape
        for r in group:
            alone = np.zeros(layer.alpha.shape, np.uint8)
            cv2.fillConvexPoly(alone, px(r.outline_mm), 255, cv2.LINE_AA, shift=4)
            ts, ss = np.nonzero(alone)
            t0, s0 = max(int(ts.min()) - PIECE_MARGIN_TEXELS, 0), max(int(ss.min()) - PIECE_MARGIN_TEXELS, 0)
            t1, s1 = min(int(ts.max()) + PIECE_MARGIN_TEXELS + 1, h), min(int(ss.max()) + PIECE_MARGIN_TEXELS + 1, w)
            alpha = layer.alpha[t0:t1, s0:s1]
            if not np.array_equal(alpha, alone[t0:t1, s0:s1].astype(np.float32) / 255.0):
                return None  # another rib of the group comes within the margin
            pieces.append((Layer(layer.depth_mm, layer.premult[t0:t1, s0:s1].copy(), alpha.copy()), (s0, t0)))
        return pieces

    @staticmethod
    def _premult(albedo: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (albedo * alpha).astype(np.float32), alpha.astype(np.float32)

    @staticmethod
    def from_config(cfg: CylinderHeadScene) -> "CylinderHead":
        return CylinderHead(cfg)

    def keypoints_mm(self) -> None:
        return None

    # -- rendering -----------------------------------------------------------------------

    def _to_ref(self, xy: np.ndarray, depth_mm: float) -> np.ndarray:
        """Object-plane points (N, 2) at a depth → reference-frame points (N, 3)."""
        xy = np.atleast_2d(xy)
        p = xy[:, :1] * self.u_axis + xy[:, 1:] * self.v_axis
        p[:, 2] = depth_mm
        return p

    def _circle(self, center, r, depth) -> np.ndarray:
        a = np.linspace(0, 2 * np.pi, CIRCLE_POINTS, endpoint=False)
        return self._to_ref(np.stack([center[0] + r * np.cos(a), center[1] + r * np.sin(a)], axis=1), depth)

    def _build_draw_list(self) -> None:
        """The painter's sequence, far to near: fills of convex outlines and textured planes.

        All outline points are kept in one array so that a render projects them at once.
        """
        cfg = self.cfg
        d = cfg.distance_mm
        points: list[np.ndarray] = []
        ops: list[tuple] = []

        solids: list[list[np.ndarray]] = []  # per fill: each outline's solid (half-spaces), for the depth map

        def fill(outlines: list[np.ndarray], grey: float, convex: bool) -> None:
            start = sum(len(p) for p in points)
            spans = []
            for o in outlines:
                spans.append((start, start + len(o)))
                start += len(o)
                points.append(o)
            ops.append(("fill", spans, grey, convex))
            solids.append([ConvexHull(o).equations for o in outlines] if not convex else [])

        def span_of_last_fill() -> tuple[int, int]:
            spans = ops[-1][1]
            return spans[0][0], spans[-1][1]

        # A plane is drawn only within the box of what bounds it on screen: the chamber floors
        # show only through the openings, rib tops only within the ribs' outlines.
        fill([self._circle(c, self.rc, d) for c in self.chambers], WALL_SHADE * cfg.surface_grey, True)
        ops.append(("plane", self.below_deck, span_of_last_fill(), (0, 0)))
        ops.append(("plane", self.deck, None, (0, 0)))
        for (height, group, layer), pieces in zip(self.tops, self._top_pieces):
            walls = [np.concatenate([self._to_ref(r.outline_mm, d), self._to_ref(r.outline_mm, d - height)])
                     for r in group]
            fill(walls, WALL_SHADE * float(np.mean([r.grey for r in group])), False)
            if pieces is None:
                ops.append(("plane", layer, span_of_last_fill(), (0, 0)))
            else:  # each rib's piece within the box of its top outline (the second half of its wall)
                for (a, b), (piece, offset) in zip(ops[-1][1], pieces):
                    ops.append(("plane", piece, ((a + b) // 2, b), offset))
        self._points = np.concatenate(points)
        self._fill_solids = solids  # the chamber openings' fill has none: its walls are the holes' insides
        # texel (0, 0) of every layer (a piece: its texel offset in the layer), in the reference frame, once
        self._ops = [op if op[0] == "fill" else
                     ("plane", Layer(op[1].depth_mm, op[1].premult, op[1].alpha,
                                     self._to_ref(self.origin_xy + MM_PER_PX * np.asarray(op[3]), op[1].depth_mm)[0]),
                      op[2])
                     for op in ops]
        # The point spans that bound the planes, as np.minimum.reduceat takes them: a, b, a, b, …
        # (entry 2k reduces span k; a last b at the end of the points is left out, as reduceat wants).
        planes = [op for op in self._ops if op[0] == "plane"]
        bounded = [op[2] for op in planes if op[2] is not None]
        starts = [i for span in bounded for i in span]
        self._box_starts = np.array(starts[:-1] if starts[-1] == len(self._points) else starts)
        index = iter(range(len(bounded)))
        self._box_of_plane = [None if op[2] is None else next(index) for op in planes]
        # columns u · mm, v · mm, then each plane's origin, in draw order
        self._plane_basis = np.stack([self.u_axis * MM_PER_PX, self.v_axis * MM_PER_PX,
                                      *[op[1].origin_mm for op in self._ops if op[0] == "plane"]], axis=1)

    def _projected(self, camera: PinholeCamera, camera_pose: Pose):
        """The outline points in pixels (N, 2), every plane's homography (3, 2 + planes) and box
        corners (lo_u, lo_v, hi_u, hi_v lists; see :meth:`_plane_box`)."""
        P = projection_matrix(camera, camera_pose)
        uv, _ = project(camera, camera_pose, self._points, P=P)
        if not np.all(np.isfinite(uv)):
            raise NoViewError("cylinder_head: part of the scene is behind the camera")
        # Every plane's homography (see plane_homography) in one product: the planes share
        # their in-plane axes, so the first two columns are common and only the origin differs.
        columns = P[:, :3] @ self._plane_basis
        columns[:, 2:] += P[:, 3:]
        # ... and every bounded plane's box (bounding_box, margin 2) in four reductions
        starts = self._box_starts
        lo_u, lo_v = np.minimum.reduceat(uv[:, 0], starts).tolist(), np.minimum.reduceat(uv[:, 1], starts).tolist()
        hi_u, hi_v = np.maximum.reduceat(uv[:, 0], starts).tolist(), np.maximum.reduceat(uv[:, 1], starts).tolist()
        return uv, columns, (lo_u, lo_v, hi_u, hi_v)

    def _plane_box(self, plane: int, corners) -> tuple[int, int, int, int] | None:
        """The image box ``(u0, v0, u1, v1)`` that plane number ``plane`` is drawn in (None: the whole image)."""
        if self._box_of_plane[plane] is None:
            return None
        lo_u, lo_v, hi_u, hi_v = corners
        i = 2 * self._box_of_plane[plane]  # reduceat's even entries are the spans
        return (math.floor(lo_u[i]) - 2, math.floor(lo_v[i]) - 2, math.ceil(hi_u[i]) + 3, math.ceil(hi_v[i]) + 3)

    def render(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        img = np.full(camera.shape, self.cfg.background_grey, np.float32)
        uv, columns, corners = self._projected(camera, camera_pose)
        fixed = np.round(uv * 16.0).astype(np.int32)  # 1/16 px, what OpenCV's shift=4 takes
        plane = 0
        for op in self._ops:
            if op[0] == "fill":
                fill_convex_fixed(img, [fixed[a:b] for a, b in op[1]], op[2], convex=op[3])
            else:
                box = self._plane_box(plane, corners)
                plane += 1
                layer = op[1]
                composite_plane(img, layer.premult, layer.alpha, columns[:, (0, 1, plane + 1)], box)
        return img

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Depth (mm along the optical axis, float32 (H, W)) of what each pixel centre shows; ``inf``
        past the part's edges.

        The render's painter's sequence, pixel centre by pixel centre: a chamber's opening shows
        the far side of its wall (where the ray leaves the chamber's cylinder), a rib's wall fill
        the face where the ray enters the rib's prism, a plane its own depth wherever its drawn
        coverage is at least ½ (the narrow holes painted into a surface have its depth).
        """
        uv, columns, corners = self._projected(camera, camera_pose)
        rays = pixel_rays(camera)
        depth = np.full(camera.shape, np.inf)
        fills = iter(self._fill_solids)
        plane = 0
        for op in self._ops:
            if op[0] == "fill":
                solids = next(fills)
                if solids:  # rib walls: each rib a convex prism, far apart from the others of its height
                    for eq, (a, b) in zip(solids, op[1]):
                        box = _pixel_box(uv[a:b], camera.shape)
                        if box is None:
                            continue
                        s_in, _ = convex_entry_depth_mm(halfspaces_in_camera(eq, camera_pose), rays[box].reshape(-1, 3))
                        s_in = s_in.reshape(rays[box].shape[:2])
                        np.copyto(depth[box], s_in, where=np.isfinite(s_in))
                else:
                    wall = self._chamber_wall_depth_mm(camera_pose, rays)
                    np.copyto(depth, wall, where=np.isfinite(wall))
            else:
                layer = op[1]
                covered = plane_coverage(layer.alpha, columns[:, (0, 1, plane + 2)], camera.shape,
                                         self._plane_box(plane, corners))
                plane += 1
                if covered is None:
                    continue
                alpha, box = covered
                level = plane_depth_mm(camera, camera_pose, layer.depth_mm, rays[box])
                np.copyto(depth[box], level, where=alpha >= 0.5)
        return depth.astype(np.float32)

    def object_mask(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Pixels (bool (H, W)) whose centre shows the part, any of its surfaces: the object's image."""
        return np.isfinite(self.depth_mm(camera, camera_pose))

    def _chamber_wall_depth_mm(self, camera_pose: Pose, rays: np.ndarray) -> np.ndarray:
        """Depth (H, W) of the chamber wall seen through each opening (a circle in the deck):
        where the ray leaves the chamber's cylinder, at most the floor's depth; inf elsewhere."""
        d = self.cfg.distance_mm
        r, c = camera_pose.rotation_matrix, camera_pose.translation_mm
        world = rays @ r.T  # ray directions in the reference frame, per mm of depth
        with np.errstate(divide="ignore", invalid="ignore"):
            s_deck = (d - c[2]) / world[..., 2]
            s_floor = (d + self.cfg.chamber_depth_mm - c[2]) / world[..., 2]
        out = np.full(rays.shape[:2], np.inf)
        # object-plane (x, y) of each ray's point at the deck, and of its direction
        to_obj = np.stack([self.u_axis[:2], self.v_axis[:2]])  # rows: the object plane's axes
        deck_xy = (c[:2] + s_deck[..., None] * world[..., :2]) @ to_obj.T
        dir_xy = world[..., :2] @ to_obj.T
        for cx, cy in self.chambers:
            rel = deck_xy - (cx, cy)
            # the hole in the deck's texture: the circle, grown by OpenCV's anti-aliased rim (a texel)
            inside = (s_deck > 0) & ((rel**2).sum(axis=-1) <= (self.rc + MM_PER_PX) ** 2)
            if not inside.any():
                continue
            # |rel + t · dir| = rc for t ≥ 0 (t in mm of depth past the deck): the far root
            qa = (dir_xy[inside] ** 2).sum(axis=1)
            qb = 2.0 * (rel[inside] * dir_xy[inside]).sum(axis=1)
            qc = (rel[inside] ** 2).sum(axis=1) - self.rc**2
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (-qb + np.sqrt(np.maximum(qb * qb - 4 * qa * qc, 0.0))) / (2 * qa)
            t = np.where(qa > 0, t, np.inf)  # a ray straight down the axis meets the floor
            out[inside] = np.minimum(s_deck[inside] + t, s_floor[inside])
        return out
