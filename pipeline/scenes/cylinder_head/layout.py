"""The cylinder head as a description: its settings, where its holes, ribs and flaws are.

Everything here is in the *object plane*: (x, y) mm on the deck face, x along the chamber
row, turned by ``yaw_deg`` about the reference frame's z axis (:class:`ObjectPlane`); depths
are mm along z from the reference pose (the deck at ``distance_mm``, a rib's top nearer, a
chamber's floor farther). Nothing here draws: :mod:`.drawing` does.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from pipeline.errors import ParamsError
from pipeline.perturbations.defects import DefectsConfig
from pipeline.settings import MAX_SEED, Section

CIRCLE_POINTS = 24  # a circle's outline (a chamber's opening, a boss) as a polygon
DEEP_GREY = 16.0  # the bottom of a narrow deep hole
DEFECT_KINDS = ("missing_bolt_hole", "scratch", "chipped_rim", "stain")  # pipeline.perturbations.defects
DEFECT_AREA_MM = 150.0  # scratches and stains lie within ±this of the part's centre (the reference view)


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
class Hole:
    """A narrow round hole, dark down to its bottom: a valve seat, bolt hole or water port."""

    center_mm: tuple[float, float]  # object plane
    radius_mm: float
    rim_depth_mm: float  # of the surface it opens in
    grey: float  # what it shows


@dataclass(frozen=True)
class Rib:
    """A raised rib or boss: a convex prism standing on the deck."""

    outline_mm: np.ndarray  # (N, 2) convex outline in the object plane
    height_mm: float  # above the deck
    grey: float  # its albedo


@dataclass(frozen=True)
class Scratch:
    """Bare metal in the deck: a straight line between two object-plane points."""

    ends_mm: tuple[np.ndarray, np.ndarray]  # each (2,)
    width_mm: float


@dataclass(frozen=True)
class Stain:
    """A dark Gaussian blot on the deck: the albedo times ``1 − contrast · exp(−r² / 2σ²)``."""

    center_mm: np.ndarray  # (2,)
    diameter_mm: float  # 4 σ
    contrast: float


@dataclass(frozen=True)
class PartLayout:
    """The part's geometry and markings, object-plane mm; ribs in the order :func:`part_layout`
    lists them (the flaws' seed picks among them in that order)."""

    deck_mm: float  # the deck's depth from the reference pose
    chamber_depth_mm: float  # of the chambers' floors below the deck
    length_mm: float
    width_mm: float
    chamber_centers_mm: tuple[tuple[float, float], ...]
    chamber_radius_mm: float
    valve_seats: tuple[Hole, ...]  # and spark-plug holes, in the chamber floors
    bolt_holes: tuple[Hole, ...]  # through the deck
    water_ports: tuple[Hole, ...]  # through the deck
    ribs: tuple[Rib, ...]
    scratch: Scratch | None = None
    stain: Stain | None = None

    @property
    def floor_mm(self) -> float:
        """The chambers' floors' depth from the reference pose."""
        return self.deck_mm + self.chamber_depth_mm

    @property
    def deck_holes(self) -> tuple[Hole, ...]:
        """The holes painted into the deck, in drawing order: bolts, then ports."""
        return self.bolt_holes + self.water_ports

    def ribs_by_height(self) -> list[Rib]:
        """The ribs, lowest first (a stable sort: ribs of one height keep their order)."""
        return sorted(self.ribs, key=lambda r: r.height_mm)

    def rib_heights_mm(self) -> list[float]:
        """The distinct rib heights, lowest first."""
        return sorted({r.height_mm for r in self.ribs})


@dataclass(frozen=True)
class ObjectPlane:
    """The object plane's axes in the reference frame: the part turned by its yaw."""

    u_axis: np.ndarray  # (3,) the object plane's x
    v_axis: np.ndarray  # (3,) its y

    @staticmethod
    def turned(yaw_deg: float) -> ObjectPlane:
        yaw = np.radians(yaw_deg)
        return ObjectPlane(np.array([np.cos(yaw), np.sin(yaw), 0.0]), np.array([-np.sin(yaw), np.cos(yaw), 0.0]))

    def to_ref(self, xy_mm: np.ndarray, depth_mm: float) -> np.ndarray:
        """Object-plane points (N, 2) mm at ``depth_mm`` → reference-frame points (N, 3) mm."""
        xy = np.atleast_2d(xy_mm)
        p = xy[:, :1] * self.u_axis + xy[:, 1:] * self.v_axis
        p[:, 2] = depth_mm
        return p

    def direction(self, xy: np.ndarray) -> np.ndarray:
        """An object-plane direction (2,) → the reference-frame direction (3,)."""
        return xy[0] * self.u_axis + xy[1] * self.v_axis


def rect_outline_mm(x0_mm: float, x1_mm: float, y0_mm: float, y1_mm: float) -> np.ndarray:
    """The rectangle's corners (4, 2), counter-clockwise from (x0, y0)."""
    return np.array([[x0_mm, y0_mm], [x1_mm, y0_mm], [x1_mm, y1_mm], [x0_mm, y1_mm]], float)


def disc_outline_mm(x_mm: float, y_mm: float, radius_mm: float) -> np.ndarray:
    """A circle's outline (CIRCLE_POINTS, 2), from angle 0."""
    a = np.linspace(0, 2 * np.pi, CIRCLE_POINTS, endpoint=False)
    return np.stack([x_mm + radius_mm * np.cos(a), y_mm + radius_mm * np.sin(a)], axis=1)


def part_layout(cfg: CylinderHeadScene) -> PartLayout:
    """The part of ``cfg`` without flaws: chambers, holes and raised ribs, object-plane mm."""
    d = cfg.distance_mm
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
    rect, disc = rect_outline_mm, disc_outline_mm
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
    return PartLayout(
        deck_mm=d,
        chamber_depth_mm=cfg.chamber_depth_mm,
        length_mm=cfg.length_mm,
        width_mm=cfg.width_mm,
        chamber_centers_mm=tuple(chambers),
        chamber_radius_mm=rc,
        valve_seats=tuple(seats),
        bolt_holes=tuple(bolts),
        water_ports=tuple(ports),
        ribs=tuple(ribs),
    )


@dataclass(frozen=True)
class Flaws:
    """Where the defects are (object-plane mm), drawn from their seed in a fixed order (each kind
    always draws, so one kind's flaw does not move when another is added or removed)."""

    missing_bolt: int  # index of the bolt hole never drilled
    chipped_rib: int  # index of the rib with a corner broken off (-1: no straight rib near the view)
    chipped_corner: int  # index of that corner in the rib's outline
    scratch_ends_mm: tuple[np.ndarray, np.ndarray]  # each (2,)
    stain_center_mm: np.ndarray  # (2,)

    @staticmethod
    def drawn(defects: DefectsConfig, bolts: tuple[Hole, ...], ribs: tuple[Rib, ...]) -> Flaws:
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
        rib, corner = corners[int(rng.integers(len(corners)))] if corners else (-1, -1)
        middle = rng.uniform(-DEFECT_AREA_MM, DEFECT_AREA_MM, 2)
        angle = rng.uniform(0.0, np.pi)
        half = 0.5 * defects.scratch_length_mm * np.array([np.cos(angle), np.sin(angle)])
        stain = rng.uniform(-DEFECT_AREA_MM, DEFECT_AREA_MM, 2)
        return Flaws(bolt, rib, corner, (middle - half, middle + half), stain)


def chipped_outline_mm(outline_mm: np.ndarray, corner: int, chip_mm: float) -> np.ndarray:
    """A convex outline (N, 2) with corner ``corner`` cut off ``chip_mm`` along both its edges
    (at most 0.45 of the shorter, so the outline stays convex with all its edges): (N + 1, 2)."""
    n = len(outline_mm)
    p, before, after = outline_mm[corner], outline_mm[(corner - 1) % n], outline_mm[(corner + 1) % n]
    cut = min(chip_mm, 0.45 * np.linalg.norm(before - p), 0.45 * np.linalg.norm(after - p))
    a = p + cut * (before - p) / np.linalg.norm(before - p)
    b = p + cut * (after - p) / np.linalg.norm(after - p)
    return np.concatenate([outline_mm[:corner], [a, b], outline_mm[corner + 1 :]])


def with_defects(layout: PartLayout, defects: DefectsConfig) -> PartLayout:
    """``layout`` with the flaws ``defects.items`` names, where ``defects.seed`` puts them."""
    kinds = set(defects.items)
    unknown = kinds - set(DEFECT_KINDS)
    if unknown:
        raise ParamsError(
            f"defects.items: the cylinder head has no {', '.join(sorted(unknown))} "
            f"(its defects: {', '.join(DEFECT_KINDS)})"
        )
    flaws = Flaws.drawn(defects, layout.bolt_holes, layout.ribs)
    bolts, ribs = layout.bolt_holes, layout.ribs
    if "missing_bolt_hole" in kinds:
        bolts = tuple(b for i, b in enumerate(bolts) if i != flaws.missing_bolt)
    if "chipped_rim" in kinds:
        ribs = tuple(
            Rib(chipped_outline_mm(r.outline_mm, flaws.chipped_corner, defects.chip_mm), r.height_mm, r.grey)
            if i == flaws.chipped_rib
            else r
            for i, r in enumerate(ribs)
        )
    scratch = Scratch(flaws.scratch_ends_mm, defects.scratch_width_mm) if "scratch" in kinds else None
    stain = (
        Stain(flaws.stain_center_mm, defects.stain_diameter_mm, defects.stain_contrast) if "stain" in kinds else None
    )
    return replace(layout, bolt_holes=bolts, ribs=ribs, scratch=scratch, stain=stain)
