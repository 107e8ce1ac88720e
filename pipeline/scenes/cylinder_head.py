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
included, and only a few pixels wide, so they are painted dark into the surface they open in.
Every planar surface is a texture warped by its own homography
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

from pipeline import portable_math
from pipeline.camera import PinholeCamera
from pipeline.errors import NoViewError, ParamsError
from pipeline.geometry import Pose
from pipeline.perturbations.defects import DefectsConfig
from pipeline.perturbations.lighting import Light
from pipeline.render import (
    composite_plane,
    convex_entry_depth_mm,
    fill_convex,
    fill_convex_fixed,
    halfspaces_in_camera,
    pixel_rays,
    plane_depth_mm,
    project,
    projection_matrix,
    shifted_homographies,
    smooth_noise,
    warp_plane,
)
from pipeline.scenes import SCENES
from pipeline.settings import MAX_SEED, Section

MM_PER_PX = 2.0  # texture sampling: about half the image's 3.7 mm pixel at 550 mm
MARGIN_PX = 8
PIECE_MARGIN_TEXELS = 3  # a rib-top piece's border: its anti-aliased rim and the bilinear footprint
CIRCLE_POINTS = 24

WALL_SHADE = 0.35  # side walls get much less of the ceiling light than faces turned up
FLOOR_SHADE = 0.45  # recessed floors are in the shadow of their walls
TOP_SHADE = 1.25  # raised, machined faces catch the most light
DEEP_GREY = 16.0
DEFECT_KINDS = ("missing_bolt_hole", "scratch", "chipped_rim", "stain")  # pipeline.perturbations.defects
DEFECT_AREA_MM = 150.0  # scratches and stains lie within ±this of the part's centre (the reference view)
SCRATCH_BRIGHTNESS = 1.6  # × the surface grey: bare metal in a scratch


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
    bolts = [
        Hole((float(x), s * bolt_y), cfg.bolt_hole_diameter_mm / 2, d, DEEP_GREY - 4)
        for x in (np.arange(n + 1) - n / 2) * cfg.chamber_pitch_mm
        for s in (-1, 1)
    ]
    port_r = cfg.port_diameter_mm / 2
    # Water ports and ribs sit around the chambers, inside the view of the reference pose
    # (±235 mm at 550 mm), so that every depth of the relief is seen; positions in units of
    # the chamber pitch p, asymmetric about both axes.
    p = cfg.chamber_pitch_mm
    port_xy = [
        (-2.9, -1.9),
        (-2.0, 1.95),
        (-1.05, -2.0),
        (0.1, 2.05),
        (0.95, -1.95),
        (1.9, 1.9),
        (2.75, -1.8),
        (-0.45, -2.35),
    ]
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
    distance_mm: float = Field(550.0, gt=0, le=10_000)  # deck face, from the reference pose
    yaw_deg: float = Field(0.0, ge=-180, le=180)
    length_mm: float = Field(900.0, gt=0, le=10_000)
    width_mm: float = Field(760.0, gt=0, le=10_000)
    chambers: int = Field(4, ge=1, le=8)
    chamber_pitch_mm: float = Field(100.0, gt=0, le=10_000)
    chamber_diameter_mm: float = Field(80.0, gt=0, le=10_000)
    chamber_depth_mm: float = Field(22.0, gt=0, le=10_000)
    valve_seat_diameter_mm: float = Field(28.0, gt=0, le=10_000)
    bolt_hole_diameter_mm: float = Field(14.0, gt=0, le=10_000)
    port_diameter_mm: float = Field(20.0, gt=0, le=10_000)
    rib_heights_mm: list[Annotated[float, Field(gt=0, le=200)]] = Field(
        default_factory=lambda: [16.0, 28.0, 40.0], max_length=64
    )
    surface_grey: float = Field(135.0, ge=0, le=255)
    background_grey: float = Field(25.0, ge=0, le=255)
    texture_seed: int = Field(7, ge=0, le=MAX_SEED)
    texture_contrast: float = Field(0.2, ge=0, le=1)  # relative std of the surface albedo
    texture_scale_mm: float = Field(25.0, gt=0, le=10_000)  # size of the coarse texture blobs


@dataclass(frozen=True)
class _Flaws:
    """Where the defects are (object-plane mm), drawn from their seed in a fixed order (each kind
    always draws, so one kind's flaw does not move when another is added or removed)."""

    bolt: int  # index of the bolt hole never drilled
    corner: tuple[int, int]  # (rib, corner) broken off
    scratch: tuple[np.ndarray, np.ndarray]  # its two ends
    stain: np.ndarray  # its centre

    @staticmethod
    def draw(defects: DefectsConfig, bolts: list[Hole], ribs: list[Rib]) -> "_Flaws":
        rng = np.random.default_rng(defects.seed)
        bolt = int(rng.integers(len(bolts)))
        # a corner of a straight rib (a 4-sided outline) near the view: within 250 × 200 mm of the centre
        corners = [
            (i, k)
            for i, r in enumerate(ribs)
            if len(r.outline_mm) == 4
            for k, (x, y) in enumerate(r.outline_mm)
            if abs(x) < 250.0 and abs(y) < 200.0
        ]
        corner = corners[int(rng.integers(len(corners)))] if corners else (-1, -1)
        middle = rng.uniform(-DEFECT_AREA_MM, DEFECT_AREA_MM, 2)
        angle = rng.uniform(0.0, np.pi)
        half = 0.5 * defects.scratch_length_mm * np.array([np.cos(angle), np.sin(angle)])
        stain = rng.uniform(-DEFECT_AREA_MM, DEFECT_AREA_MM, 2)
        return _Flaws(bolt, corner, (middle - half, middle + half), stain)


def _chipped(outline: np.ndarray, corner: int, chip_mm: float) -> np.ndarray:
    """A convex outline (N, 2) with corner ``corner`` cut off ``chip_mm`` along both its edges
    (at most 0.45 of the shorter, so the outline stays convex with all its edges)."""
    n = len(outline)
    p, before, after = outline[corner], outline[(corner - 1) % n], outline[(corner + 1) % n]
    cut = min(chip_mm, 0.45 * np.linalg.norm(before - p), 0.45 * np.linalg.norm(after - p))
    a = p + cut * (before - p) / np.linalg.norm(before - p)
    b = p + cut * (after - p) / np.linalg.norm(after - p)
    return np.concatenate([outline[:corner], [a, b], outline[corner + 1 :]])


def _pixel_box(points_px: np.ndarray, shape: tuple[int, int]) -> tuple[slice, slice] | None:
    """The pixels (rows, cols) whose centres can lie in the hull of ``points_px`` (N, 2); None if none."""
    h, w = shape
    u0, v0 = max(math.floor(points_px[:, 0].min()), 0), max(math.floor(points_px[:, 1].min()), 0)
    u1, v1 = min(math.ceil(points_px[:, 0].max()) + 1, w), min(math.ceil(points_px[:, 1].max()) + 1, h)
    return None if u0 >= u1 or v0 >= v1 else (slice(v0, v1), slice(u0, u1))


@SCENES.register("cylinder_head", settings=CylinderHeadScene)
class CylinderHead:
    def __init__(self, cfg: CylinderHeadScene, defects: DefectsConfig | None = None) -> None:
        self.cfg = cfg
        d = cfg.distance_mm
        chambers, rc, seats, bolts, ports, ribs = _layout(cfg)
        kinds = set(defects.items) if defects is not None else set()
        unknown = kinds - set(DEFECT_KINDS)
        if unknown:
            raise ParamsError(
                f"defects.items: the cylinder head has no {', '.join(sorted(unknown))} "
                f"(its defects: {', '.join(DEFECT_KINDS)})"
            )
        flaws = _Flaws.draw(defects, bolts, ribs) if defects is not None else None
        if flaws is not None and "missing_bolt_hole" in kinds:
            bolts = [b for i, b in enumerate(bolts) if i != flaws.bolt]
        if flaws is not None and "chipped_rim" in kinds:
            ribs = [
                Rib(_chipped(r.outline_mm, flaws.corner[1], defects.chip_mm), r.height_mm, r.grey)
                if i == flaws.corner[0]
                else r
                for i, r in enumerate(ribs)
            ]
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

        self._fields: list[np.ndarray] = []  # each layer's albedo field, for the lit textures

        def albedo(shade: float) -> np.ndarray:
            field = smooth_noise(rng, self.shape_px, (0.6 * sigma, sigma, 3 * sigma), (0.5, 1.0, 0.7))
            self._fields.append(field)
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

        def deck_flaws(tex):  # a scratch and a stain are in the deck's surface, under the light
            if flaws is not None and "scratch" in kinds:
                m = np.zeros(self.shape_px, np.uint8)
                a, b = px(flaws.scratch[0]), px(flaws.scratch[1])
                width = max(1, int(round(defects.scratch_width_mm / MM_PER_PX)))
                cv2.line(m, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), 255, width, cv2.LINE_AA, shift=4)
                a_m = m.astype(np.float32) / 255.0
                tex = tex + a_m * (min(SCRATCH_BRIGHTNESS * cfg.surface_grey, 255.0) - tex)
            if flaws is not None and "stain" in kinds:
                xs = self.origin_xy[0] + (np.arange(self.shape_px[1]) + 0.5) * MM_PER_PX
                ys = self.origin_xy[1] + (np.arange(self.shape_px[0]) + 0.5) * MM_PER_PX
                sig = defects.stain_diameter_mm / 4.0
                blot = portable_math.exp(
                    -((xs[None, :] - flaws.stain[0]) ** 2 + (ys[:, None] - flaws.stain[1]) ** 2) / (2.0 * sig * sig)
                )
                tex = tex * (1.0 - defects.stain_contrast * blot)
            return tex

        # what the lit textures are made with (_lit_layers): the texture-space drawers, the flaws
        self._texture_tools = (px, circle, holes, mask, deck_flaws)
        layers = [
            Layer(d + cfg.chamber_depth_mm, *self._premult(holes(albedo(FLOOR_SHADE), seats), mask(chamber_floor))),
            Layer(d, *self._premult(holes(deck_flaws(albedo(1.0)), self.through), mask(deck))),
        ]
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
    def from_config(cfg: CylinderHeadScene, defects: DefectsConfig | None = None) -> "CylinderHead":
        """The part of ``cfg``, with the flaws of ``defects`` (:mod:`pipeline.perturbations.defects`)."""
        return CylinderHead(cfg, defects)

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
        # Under a directional light each fill's walls are also drawn face by face (quads: four
        # reference-frame corners, the face's normal, its albedo), over the fill.
        quads: list[list[tuple[np.ndarray, np.ndarray, float]]] = []
        sources: list[tuple] = []  # what each plane op draws: ("floor",), ("deck",), ("top", group, piece)
        depth = cfg.chamber_depth_mm
        fill([self._circle(c, self.rc, d) for c in self.chambers], WALL_SHADE * cfg.surface_grey, True)
        quads.append([q for c in self.chambers for q in self._chamber_wall_faces(c, d, depth)])
        ops.append(("plane", self.below_deck, span_of_last_fill(), (0, 0)))
        sources.append(("floor",))
        ops.append(("plane", self.deck, None, (0, 0)))
        sources.append(("deck",))
        for k, ((height, group, layer), pieces) in enumerate(zip(self.tops, self._top_pieces)):
            walls = [
                np.concatenate([self._to_ref(r.outline_mm, d), self._to_ref(r.outline_mm, d - height)]) for r in group
            ]
            fill(walls, WALL_SHADE * float(np.mean([r.grey for r in group])), False)
            quads.append([q for r in group for q in self._rib_wall_faces(r, d, height)])
            if pieces is None:
                ops.append(("plane", layer, span_of_last_fill(), (0, 0)))
                sources.append(("top", k, None))
            else:  # each rib's piece within the box of its top outline (the second half of its wall)
                for j, ((a, b), (piece, offset)) in enumerate(zip(ops[-1][1], pieces)):
                    ops.append(("plane", piece, ((a + b) // 2, b), offset))
                    sources.append(("top", k, j))
        self._points = np.concatenate(points)
        self._plane_sources = sources
        flat = [q for group in quads for q in group]
        self._quad_points = np.concatenate([q[0] for q in flat])  # (4 Q, 3)
        self._quad_normals = np.stack([q[1] for q in flat])
        self._quad_albedo = np.array([q[2] for q in flat])
        ends = np.cumsum([len(group) for group in quads])
        self._quads_of_fill = list(zip(np.r_[0, ends[:-1]].tolist(), ends.tolist()))
        self._lit_cache: tuple | None = None
        self._fill_solids = solids  # the chamber openings' fill has none: its walls are the holes' insides
        # texel (0, 0) of every layer (a piece: its texel offset in the layer), in the reference frame, once
        self._ops = [
            op
            if op[0] == "fill"
            else (
                "plane",
                Layer(
                    op[1].depth_mm,
                    op[1].premult,
                    op[1].alpha,
                    self._to_ref(self.origin_xy + MM_PER_PX * np.asarray(op[3]), op[1].depth_mm)[0],
                ),
                op[2],
            )
            for op in ops
        ]
        # The point spans that bound the planes, as np.minimum.reduceat takes them: a, b, a, b, …
        # (entry 2k reduces span k; a last b at the end of the points is left out, as reduceat wants).
        planes = [op for op in self._ops if op[0] == "plane"]
        bounded = [op[2] for op in planes if op[2] is not None]
        starts = [i for span in bounded for i in span]
        self._box_starts = np.array(starts[:-1] if starts[-1] == len(self._points) else starts)
        index = iter(range(0, 2 * len(bounded), 2))
        self._plane_bounds = [None if op[2] is None else next(index) for op in planes]  # each plane's reduceat entry
        # columns u · mm, v · mm, then each plane's origin, in draw order
        self._plane_basis = np.stack(
            [
                self.u_axis * MM_PER_PX,
                self.v_axis * MM_PER_PX,
                *[op[1].origin_mm for op in self._ops if op[0] == "plane"],
            ],
            axis=1,
        )

    def _chamber_wall_faces(self, center, deck_mm: float, depth_mm: float):
        """The chamber's wall as CIRCLE_POINTS faces: corners (4, 3), the normal into the chamber, albedo."""
        a = np.linspace(0, 2 * np.pi, CIRCLE_POINTS + 1)
        ring = np.stack([center[0] + self.rc * np.cos(a), center[1] + self.rc * np.sin(a)], axis=1)
        faces = []
        for k in range(CIRCLE_POINTS):
            xy = ring[[k, k + 1, k + 1, k]]
            corners = np.concatenate([self._to_ref(xy[:2], deck_mm), self._to_ref(xy[2:], deck_mm + depth_mm)])
            mid = 0.5 * (a[k] + a[k + 1])
            inward = -(np.cos(mid) * self.u_axis + np.sin(mid) * self.v_axis)
            faces.append((corners, inward, self.cfg.surface_grey))
        return faces

    def _rib_wall_faces(self, rib: Rib, deck_mm: float, height_mm: float):
        """A rib's side walls, an outline edge each: corners (4, 3), the outward normal, albedo."""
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
                [self._to_ref(np.stack([p0, p1]), deck_mm), self._to_ref(np.stack([p1, p0]), deck_mm - height_mm)]
            )
            faces.append((corners, normal[0] * self.u_axis + normal[1] * self.v_axis, rib.grey))
        return faces

    def _lit(self, light: Light) -> tuple[list[Layer], list[float], np.ndarray]:
        """Under ``light``: every plane op's layer, every fill's grey and every wall face's grey.

        Faces turned up get ``ambient + diffuse · (l · up)`` except where the relief shadows
        them (ribs onto the deck and onto lower rib tops, chamber rims onto their floors); walls
        ``ambient + diffuse · max(0, n · l)`` (their own shadows left out). The albedos are the
        default textures' fields with the baked shades taken out (the floor's shadow, the walls'
        dimness), except the rib tops' machined brightness (TOP_SHADE). Cached for the last light.
        """
        if self._lit_cache is not None and self._lit_cache[0] == light.key:
            return self._lit_cache[1]
        px, circle, holes, mask, deck_flaws = self._texture_tools
        cfg = self.cfg
        g, c = cfg.surface_grey, cfg.texture_contrast
        direct = light.diffuse * max(-float(light.direction[2]), 0.0)  # on a face turned up (−z)
        ref_shift = light.shadow_shift()
        shift = np.array([ref_shift @ self.u_axis[:2], ref_shift @ self.v_axis[:2]])  # object plane, mm per mm up

        def lit_texture(field: np.ndarray, albedo_factor: float, shadow: np.ndarray) -> np.ndarray:
            return g * albedo_factor * (1.0 + c * field), light.ambient + direct * (1.0 - shadow)

        def shadow_of(casters: list[tuple[np.ndarray, float]]) -> np.ndarray:
            def draw(m):
                for outline, rise in casters:
                    hull = cv2.convexHull(px(np.concatenate([outline, outline + rise * shift])))
                    cv2.fillConvexPoly(m, hull, 255, cv2.LINE_AA, shift=4)

            return mask(draw)

        # the floor is lit where the way to the light leaves through the opening above it
        opening = mask(
            lambda m: [circle(m, np.asarray(ch) + cfg.chamber_depth_mm * shift, self.rc, 255) for ch in self.chambers]
        )
        albedo, light_map = lit_texture(self._fields[0], 1.0, 1.0 - opening)
        floor = holes(np.clip(albedo * light_map, 0, 255), self.seats)
        albedo, light_map = lit_texture(
            self._fields[1], 1.0, shadow_of([(r.outline_mm, r.height_mm) for r in self.ribs])
        )
        deck = holes(np.clip(deck_flaws(albedo) * light_map, 0, 255), self.through)
        tops = []
        for k, (height, _group, _layer) in enumerate(self.tops):
            casters = [(r.outline_mm, r.height_mm - height) for r in self.ribs if r.height_mm > height]
            albedo, light_map = lit_texture(self._fields[2 + k], TOP_SHADE, shadow_of(casters))
            tops.append(np.clip(albedo * light_map, 0, 255))
        layers = []
        planes = [op for op in self._ops if op[0] == "plane"]
        for op, source in zip(planes, self._plane_sources):
            layer = op[1]
            if source[0] == "floor":
                tex, alpha = floor, self.below_deck.alpha
            elif source[0] == "deck":
                tex, alpha = deck, self.deck.alpha
            else:
                tex, alpha = tops[source[1]], self.tops[source[1]][2].alpha
                if source[2] is not None:  # a piece: the same texels as the default piece's
                    (_, (s0, t0)) = self._top_pieces[source[1]][source[2]]
                    h, w = layer.alpha.shape
                    tex, alpha = tex[t0 : t0 + h, s0 : s0 + w], alpha[t0 : t0 + h, s0 : s0 + w]
            premult, alpha = self._premult(tex, alpha)
            layers.append(Layer(layer.depth_mm, premult, alpha, layer.origin_mm))
        fills = [light.ambient * float(op[2]) / WALL_SHADE for op in self._ops if op[0] == "fill"]
        faces = self._quad_albedo * light.shade(self._quad_normals)
        self._lit_cache = (light.key, (layers, fills, faces))
        return layers, fills, faces

    def _projected(self, camera: PinholeCamera, camera_pose: Pose):
        """The outline points in pixels (N, 2), and each plane's box (``(u0, v0, u1, v1)`` within
        the image, None where it is out of view) with its homography shifted to the box's corner
        ((planes, 3, 3), :func:`pipeline.render.shifted_homographies`).

        A plane bounded by outline points (``_plane_bounds``) is drawn within their box, 2 px
        wider; the others over the whole image.
        """
        P = projection_matrix(camera, camera_pose)
        uv, _ = project(camera, camera_pose, self._points, P=P)
        if not np.isfinite(uv).all():
            raise NoViewError("cylinder_head: part of the scene is behind the camera")
        # Every plane's homography (see plane_homography) in one product: the planes share
        # their in-plane axes, so the first two columns are common and only the origin differs.
        columns = P[:, :3] @ self._plane_basis
        columns[:, 2:] += P[:, 3:]
        # ... and every bounded plane's box in two reductions (reduceat's even entries are the spans)
        lo, hi = np.minimum.reduceat(uv, self._box_starts).tolist(), np.maximum.reduceat(uv, self._box_starts).tolist()
        h, w = camera.shape
        boxes, u0s, v0s = [], [], []
        for i in self._plane_bounds:
            if i is None:
                u0, v0, u1, v1 = 0, 0, w, h
            else:
                u0, v0 = max(math.floor(lo[i][0]) - 2, 0), max(math.floor(lo[i][1]) - 2, 0)
                u1, v1 = min(math.ceil(hi[i][0]) + 3, w), min(math.ceil(hi[i][1]) + 3, h)
            boxes.append((u0, v0, u1, v1) if u0 < u1 and v0 < v1 else None)
            u0s.append(u0)
            v0s.append(v0)
        homographies = shifted_homographies(columns, u0s, v0s)
        return uv, boxes, homographies

    def render(self, camera: PinholeCamera, camera_pose: Pose, light: Light | None = None) -> np.ndarray:
        """Radiance (float32 (H, W)) under the part's baked ceiling light, or under a directional
        ``light`` (:meth:`_lit`, :mod:`pipeline.perturbations.lighting`)."""
        img = np.full(camera.shape, self.cfg.background_grey, np.float32)
        uv, boxes, homographies = self._projected(camera, camera_pose)
        fixed = np.rint(uv * 16.0).astype(np.int32)  # 1/16 px, what OpenCV's shift=4 takes
        if light is not None:
            lit_layers, lit_fills, face_greys = self._lit(light)
            face_uv, _ = project(camera, camera_pose, self._quad_points)
            centres = self._quad_points.reshape(-1, 4, 3).mean(axis=1)
            facing = ((camera_pose.translation_mm - centres) * self._quad_normals).sum(axis=1) > 0
        plane = fill = 0
        for op in self._ops:
            if op[0] == "fill":
                grey = op[2] if light is None else lit_fills[fill]
                fill_convex_fixed(img, fixed, op[1], grey, op[3])
                if light is not None:  # then each wall face seen from the front, in its own light
                    a, b = self._quads_of_fill[fill]
                    for q in range(a, b):
                        if facing[q]:
                            fill_convex(img, [face_uv[4 * q : 4 * q + 4]], float(face_greys[q]))
                fill += 1
            else:
                box = boxes[plane]
                if box is not None:
                    layer = op[1] if light is None else lit_layers[plane]
                    composite_plane(img, layer.premult, layer.alpha, homographies[plane], box)
                plane += 1
        return img

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Depth (mm along the optical axis, float32 (H, W)) of what each pixel centre shows; ``inf``
        past the part's edges.

        The render's painter's sequence, pixel centre by pixel centre: a chamber's opening shows
        the far side of its wall (where the ray leaves the chamber's cylinder), a rib's wall fill
        the face where the ray enters the rib's prism, a plane its own depth wherever its drawn
        coverage is at least ½ (the narrow holes painted into a surface have its depth).
        """
        uv, boxes, homographies = self._projected(camera, camera_pose)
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
                box, homography = boxes[plane], homographies[plane]
                plane += 1
                if box is None:
                    continue
                u0, v0, u1, v1 = box
                alpha = warp_plane(op[1].alpha, homography, (v1 - v0, u1 - u0))  # the coverage composite_plane draws
                inside = (slice(v0, v1), slice(u0, u1))
                level = plane_depth_mm(camera, camera_pose, op[1].depth_mm, rays[inside])
                np.copyto(depth[inside], level, where=alpha >= 0.5)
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
