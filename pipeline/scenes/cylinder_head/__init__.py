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

:mod:`.layout` describes the part (its settings, holes, ribs and flaws), :mod:`.drawing`
holds the operations that draw one kind of thing; this module puts them in the painter's
order (:class:`DrawList`) and renders it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.spatial import ConvexHull

from pipeline.camera import PinholeCamera
from pipeline.errors import NoViewError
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
    warp_plane,
)
from pipeline.scenes import SCENES
from pipeline.scenes.cylinder_head.drawing import (
    MM_PER_TEXEL,
    Layer,
    Piece,
    TextureFrame,
    WallFace,
    albedo_fields,
    baked_texture,
    chamber_wall_depth_mm,
    chamber_wall_faces,
    deck_coverage,
    discs_coverage,
    light_map,
    lit_albedo,
    outlines_coverage,
    paint_deck_marks,
    paint_holes,
    pixel_box,
    premultiplied,
    rib_top_pieces,
    rib_wall_faces,
    shadow_coverage,
)
from pipeline.scenes.cylinder_head.layout import (
    DEFECT_KINDS,
    CylinderHeadScene,
    ObjectPlane,
    PartLayout,
    Rib,
    disc_outline_mm,
    part_layout,
    with_defects,
)

WALL_SHADE = 0.35  # side walls get much less of the ceiling light than faces turned up
FLOOR_SHADE = 0.45  # recessed floors are in the shadow of their walls
TOP_SHADE = 1.25  # raised, machined faces catch the most light


@dataclass(frozen=True)
class RibTops:
    """The tops of the ribs of one height: one layer, or one piece of it a rib."""

    height_mm: float
    ribs: tuple[Rib, ...]
    layer: Layer
    pieces: list[Piece] | None  # :func:`.drawing.rib_top_pieces`


@dataclass(frozen=True)
class Surface:
    """Which textured surface a plane shows (its lit texture is made per light)."""

    kind: Literal["floor", "deck", "top"]
    top: int = 0  # the rib height, an index into CylinderHead.tops
    piece: int | None = None  # the rib of that height whose piece it is; None: the whole layer


@dataclass(frozen=True)
class WallFill:
    """Walls filled in one grey: the chambers' openings, or the side walls of one rib height."""

    spans: tuple[tuple[int, int], ...]  # each outline's rows (a, b) in DrawList.points_mm
    grey: float  # under the baked light
    convex: bool  # outlines drawn as they are (the openings), not as their points' convex hull
    solids: tuple[np.ndarray, ...]  # each outline's prism as half-spaces (ConvexHull.equations); none for openings
    faces: tuple[int, int]  # its wall faces (a, b) in DrawList.face_*, for a directional light


@dataclass(frozen=True)
class PlaneDraw:
    """A textured plane, drawn within the box of the outline points that bound it on screen."""

    layer: Layer  # with its origin_mm
    bound_span: tuple[int, int] | None  # rows (a, b) of DrawList.points_mm; None: the whole image
    surface: Surface


@dataclass(frozen=True)
class DrawList:
    """The painter's sequence, far to near, and what a render projects at once."""

    ops: tuple[WallFill | PlaneDraw, ...]
    points_mm: np.ndarray  # (N, 3) every fill's outline points, reference frame
    box_starts: np.ndarray  # (S,) the bound spans a, b, a, b, … as np.minimum.reduceat takes them
    box_entries: tuple[int | None, ...]  # each plane's entry in that reduceat; None: unbounded
    plane_basis: np.ndarray  # (3, 2 + P): u · MM_PER_TEXEL, v · MM_PER_TEXEL, then each plane's origin_mm
    face_points_mm: np.ndarray  # (4 Q, 3) every wall face's corners
    face_normals: np.ndarray  # (Q, 3)
    face_albedo: np.ndarray  # (Q,) grey

    @property
    def planes(self) -> list[PlaneDraw]:
        return [op for op in self.ops if isinstance(op, PlaneDraw)]


@dataclass(frozen=True)
class LitDraw:
    """The draw list's greys under one directional light: each plane's layer, each fill's grey
    (the first pass, under the ambient share) and each wall face's grey."""

    layers: list[Layer]
    fill_greys: list[float]
    face_greys: np.ndarray  # (Q,)


def painter_sequence(
    layout: PartLayout,
    plane: ObjectPlane,
    frame: TextureFrame,
    surface_grey: float,
    floor: Layer,
    deck: Layer,
    tops: list[RibTops],
) -> DrawList:
    """The draw list: chamber openings' walls, floors, deck, then each rib height's walls and tops.

    A plane is drawn only within the box of what bounds it on screen: the chamber floors show
    only through the openings, rib tops only within the ribs' outlines. Under a directional
    light each fill's walls are also drawn face by face over the fill. All outline points are
    kept in one array so that a render projects them at once.
    """
    d = layout.deck_mm
    points: list[np.ndarray] = []
    faces: list[WallFace] = []
    ops: list[WallFill | PlaneDraw] = []
    origins: list[np.ndarray] = []  # each plane's, in draw order

    def fill(outlines: list[np.ndarray], grey: float, convex: bool, walls: list[WallFace]) -> list[tuple[int, int]]:
        start = sum(len(p) for p in points)
        spans = []
        for o in outlines:
            spans.append((start, start + len(o)))
            start += len(o)
            points.append(o)
        solids = tuple(ConvexHull(o).equations for o in outlines) if not convex else ()
        ops.append(WallFill(tuple(spans), grey, convex, solids, (len(faces), len(faces) + len(walls))))
        faces.extend(walls)
        return spans

    def draw_plane(layer: Layer, bound: tuple[int, int] | None, offset: tuple[int, int], surface: Surface) -> None:
        # texel (0, 0) of the layer (a piece: its texel offset in the layer), in the reference frame
        origin = plane.to_ref(frame.origin_mm + MM_PER_TEXEL * np.asarray(offset), layer.depth_mm)[0]
        origins.append(origin)
        ops.append(PlaneDraw(Layer(layer.depth_mm, layer.premult, layer.alpha, origin), bound, surface))

    centers, rc = layout.chamber_centers_mm, layout.chamber_radius_mm
    openings = [plane.to_ref(disc_outline_mm(x, y, rc), d) for x, y in centers]
    walls = [f for c in centers for f in chamber_wall_faces(plane, c, rc, d, layout.chamber_depth_mm, surface_grey)]
    spans = fill(openings, WALL_SHADE * surface_grey, True, walls)
    draw_plane(floor, (spans[0][0], spans[-1][1]), (0, 0), Surface("floor"))
    draw_plane(deck, None, (0, 0), Surface("deck"))
    for k, top in enumerate(tops):
        prisms = [
            np.concatenate([plane.to_ref(r.outline_mm, d), plane.to_ref(r.outline_mm, d - top.height_mm)])
            for r in top.ribs
        ]
        walls = [f for r in top.ribs for f in rib_wall_faces(plane, r, d)]
        spans = fill(prisms, WALL_SHADE * float(np.mean([r.grey for r in top.ribs])), False, walls)
        if top.pieces is None:
            draw_plane(top.layer, (spans[0][0], spans[-1][1]), (0, 0), Surface("top", k))
        else:  # each rib's piece within the box of its top outline (the second half of its prism)
            for j, ((a, b), piece) in enumerate(zip(spans, top.pieces)):
                draw_plane(piece.layer, ((a + b) // 2, b), piece.offset_texels, Surface("top", k, j))
    points_mm = np.concatenate(points)
    planes = [op for op in ops if isinstance(op, PlaneDraw)]
    # The spans that bound the planes, as np.minimum.reduceat takes them: a, b, a, b, … (entry 2k
    # reduces span k; a last b at the end of the points is left out, as reduceat wants).
    starts = [i for p in planes if p.bound_span is not None for i in p.bound_span]
    entries = iter(range(0, len(starts), 2))
    return DrawList(
        ops=tuple(ops),
        points_mm=points_mm,
        box_starts=np.array(starts[:-1] if starts[-1] == len(points_mm) else starts),
        box_entries=tuple(None if p.bound_span is None else next(entries) for p in planes),
        plane_basis=np.stack([plane.u_axis * MM_PER_TEXEL, plane.v_axis * MM_PER_TEXEL, *origins], axis=1),
        face_points_mm=np.concatenate([f.corners_mm for f in faces]),
        face_normals=np.stack([f.normal for f in faces]),
        face_albedo=np.array([f.albedo_grey for f in faces]),
    )


@SCENES.register("cylinder_head", settings=CylinderHeadScene)
class CylinderHead:
    """The part of a :class:`CylinderHeadScene`, its textures made and its draw list built once."""

    def __init__(self, cfg: CylinderHeadScene, defects: DefectsConfig | None = None) -> None:
        self.cfg = cfg
        layout = part_layout(cfg)
        self.layout = layout if defects is None else with_defects(layout, defects)
        self.plane = ObjectPlane.turned(cfg.yaw_deg)
        self.frame = TextureFrame.around(cfg.length_mm, cfg.width_mm)  # one texel grid for every layer
        self.ribs = self.layout.ribs_by_height()
        heights = self.layout.rib_heights_mm()
        # one albedo field a surface, in this order: the chamber floors, the deck, each rib height's tops
        fields = albedo_fields(
            np.random.default_rng(cfg.texture_seed), self.frame, cfg.texture_scale_mm, 2 + len(heights)
        )
        self._fields = fields
        self.floor, self.deck = self._floor_layer(fields[0]), self._deck_layer(fields[1])
        self.tops = [self._rib_tops(height, field) for height, field in zip(heights, fields[2:])]
        self.draw_list = painter_sequence(
            self.layout, self.plane, self.frame, cfg.surface_grey, self.floor, self.deck, self.tops
        )
        self._lit_cache: tuple[tuple[float, ...], LitDraw] | None = None

    def _floor_layer(self, field: np.ndarray) -> Layer:
        """The chamber floors under the baked light, their valve seats painted in."""
        cfg, lay = self.cfg, self.layout
        texture = paint_holes(
            baked_texture(field, cfg.surface_grey, FLOOR_SHADE, cfg.texture_contrast), self.frame, lay.valve_seats
        )
        alpha = discs_coverage(self.frame, lay.chamber_centers_mm, lay.chamber_radius_mm)
        return Layer(lay.floor_mm, *premultiplied(texture, alpha))

    def _deck_layer(self, field: np.ndarray) -> Layer:
        """The deck under the baked light, its marks and through holes painted in."""
        cfg, lay = self.cfg, self.layout
        albedo = baked_texture(field, cfg.surface_grey, 1.0, cfg.texture_contrast)
        marked = paint_deck_marks(albedo, self.frame, lay.scratch, lay.stain, cfg.surface_grey)
        texture = paint_holes(marked, self.frame, lay.deck_holes)
        alpha = deck_coverage(self.frame, lay.length_mm, lay.width_mm, lay.chamber_centers_mm, lay.chamber_radius_mm)
        return Layer(lay.deck_mm, *premultiplied(texture, alpha))

    def _rib_tops(self, height_mm: float, field: np.ndarray) -> RibTops:
        """The tops of the ribs ``height_mm`` high under the baked light (machined: TOP_SHADE)."""
        cfg = self.cfg
        ribs = tuple(r for r in self.ribs if r.height_mm == height_mm)
        texture = baked_texture(field, cfg.surface_grey, TOP_SHADE, cfg.texture_contrast)
        alpha = outlines_coverage(self.frame, [r.outline_mm for r in ribs])
        layer = Layer(self.layout.deck_mm - height_mm, *premultiplied(texture, alpha))
        return RibTops(height_mm, ribs, layer, rib_top_pieces(self.frame, ribs, layer))

    @staticmethod
    def from_config(cfg: CylinderHeadScene, defects: DefectsConfig | None = None) -> CylinderHead:
        """The part of ``cfg``, with the flaws of ``defects`` (:mod:`pipeline.perturbations.defects`)."""
        return CylinderHead(cfg, defects)

    def keypoints_mm(self) -> None:
        return None

    # -- lighting ------------------------------------------------------------------------

    def _lit(self, light: Light) -> LitDraw:
        """The draw list's greys under ``light``.

        Faces turned up get ``ambient + diffuse · (l · up)`` except where the relief shadows
        them (ribs onto the deck and onto lower rib tops, chamber rims onto their floors); walls
        ``ambient + diffuse · max(0, n · l)`` (their own shadows left out). The albedos are the
        default textures' fields with the baked shades taken out (the floor's shadow, the walls'
        dimness), except the rib tops' machined brightness (TOP_SHADE). Cached for the last light.
        """
        if self._lit_cache is not None and self._lit_cache[0] == light.key:
            return self._lit_cache[1]
        cfg, lay, frame = self.cfg, self.layout, self.frame
        g, c = cfg.surface_grey, cfg.texture_contrast
        direct = light.diffuse * max(-float(light.direction[2]), 0.0)  # on a face turned up (−z)
        ref_shift = light.shadow_shift()
        # object plane, mm per mm up
        shift = np.array([ref_shift @ self.plane.u_axis[:2], ref_shift @ self.plane.v_axis[:2]])

        # the floor is lit where the way to the light leaves through the opening above it
        opening = discs_coverage(
            frame,
            [np.asarray(ch) + lay.chamber_depth_mm * shift for ch in lay.chamber_centers_mm],
            lay.chamber_radius_mm,
        )
        floor_light = light_map(light.ambient, direct, 1.0 - opening)
        floor = paint_holes(
            np.clip(lit_albedo(self._fields[0], g * 1.0, c) * floor_light, 0, 255), frame, lay.valve_seats
        )
        deck_shadow = shadow_coverage(frame, [(r.outline_mm, r.height_mm) for r in self.ribs], shift)
        deck_albedo = paint_deck_marks(lit_albedo(self._fields[1], g * 1.0, c), frame, lay.scratch, lay.stain, g)
        deck_light = light_map(light.ambient, direct, deck_shadow)
        deck = paint_holes(np.clip(deck_albedo * deck_light, 0, 255), frame, lay.deck_holes)
        tops = []
        for k, top in enumerate(self.tops):
            casters = [(r.outline_mm, r.height_mm - top.height_mm) for r in self.ribs if r.height_mm > top.height_mm]
            top_light = light_map(light.ambient, direct, shadow_coverage(frame, casters, shift))
            tops.append(np.clip(lit_albedo(self._fields[2 + k], g * TOP_SHADE, c) * top_light, 0, 255))
        layers = []
        for op in self.draw_list.planes:
            surface = op.surface
            if surface.kind == "floor":
                texture, alpha = floor, self.floor.alpha
            elif surface.kind == "deck":
                texture, alpha = deck, self.deck.alpha
            else:
                texture, alpha = tops[surface.top], self.tops[surface.top].layer.alpha
                pieces = self.tops[surface.top].pieces
                if surface.piece is not None and pieces is not None:  # the same texels as the default piece's
                    s0, t0 = pieces[surface.piece].offset_texels
                    h, w = op.layer.alpha.shape
                    texture, alpha = texture[t0 : t0 + h, s0 : s0 + w], alpha[t0 : t0 + h, s0 : s0 + w]
            premult, alpha = premultiplied(texture, alpha)
            layers.append(Layer(op.layer.depth_mm, premult, alpha, op.layer.origin_mm))
        fills = [light.ambient * float(op.grey) / WALL_SHADE for op in self.draw_list.ops if isinstance(op, WallFill)]
        faces = self.draw_list.face_albedo * light.shade(self.draw_list.face_normals)
        lit = LitDraw(layers, fills, faces)
        self._lit_cache = (light.key, lit)
        return lit

    # -- rendering -----------------------------------------------------------------------

    def _projected(
        self, camera: PinholeCamera, camera_pose: Pose
    ) -> tuple[np.ndarray, list[tuple[int, int, int, int] | None], np.ndarray]:
        """The outline points in pixels (N, 2), and each plane's box (``(u0, v0, u1, v1)`` within
        the image, None where it is out of view) with its homography shifted to the box's corner
        ((planes, 3, 3), :func:`pipeline.render.shifted_homographies`).

        A plane bounded by outline points (``PlaneDraw.bound_span``) is drawn within their box,
        2 px wider; the others over the whole image.
        """
        draw = self.draw_list
        P = projection_matrix(camera, camera_pose)
        uv, _ = project(camera, camera_pose, draw.points_mm, P=P)
        if not np.isfinite(uv).all():
            raise NoViewError("cylinder_head: part of the scene is behind the camera")
        # Every plane's homography (see plane_homography) in one product: the planes share
        # their in-plane axes, so the first two columns are common and only the origin differs.
        columns = P[:, :3] @ draw.plane_basis
        columns[:, 2:] += P[:, 3:]
        # ... and every bounded plane's box in two reductions (reduceat's even entries are the spans)
        lo, hi = np.minimum.reduceat(uv, draw.box_starts).tolist(), np.maximum.reduceat(uv, draw.box_starts).tolist()
        h, w = camera.shape
        boxes: list[tuple[int, int, int, int] | None] = []
        u0s, v0s = [], []
        for i in draw.box_entries:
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
        draw = self.draw_list
        img = np.full(camera.shape, self.cfg.background_grey, np.float32)
        uv, boxes, homographies = self._projected(camera, camera_pose)
        fixed = np.rint(uv * 16.0).astype(np.int32)  # 1/16 px, what OpenCV's shift=4 takes
        lit = self._lit(light) if light is not None else None
        if lit is not None:
            face_uv, _ = project(camera, camera_pose, draw.face_points_mm)
            centres = draw.face_points_mm.reshape(-1, 4, 3).mean(axis=1)
            facing = ((camera_pose.translation_mm - centres) * draw.face_normals).sum(axis=1) > 0
        plane = fill = 0
        for op in draw.ops:
            if isinstance(op, WallFill):
                grey = op.grey if lit is None else lit.fill_greys[fill]
                fill_convex_fixed(img, fixed, list(op.spans), grey, op.convex)
                if lit is not None:  # then each wall face seen from the front, in its own light
                    for q in range(*op.faces):
                        if facing[q]:
                            fill_convex(img, [face_uv[4 * q : 4 * q + 4]], float(lit.face_greys[q]))
                fill += 1
            else:
                box = boxes[plane]
                if box is not None:
                    layer = op.layer if lit is None else lit.layers[plane]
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
        lay = self.layout
        uv, boxes, homographies = self._projected(camera, camera_pose)
        rays = pixel_rays(camera)
        depth = np.full(camera.shape, np.inf)
        plane = 0
        for op in self.draw_list.ops:
            if isinstance(op, WallFill):
                if op.solids:  # rib walls: each rib a convex prism, far apart from the others of its height
                    for eq, (a, b) in zip(op.solids, op.spans):
                        pixels = pixel_box(uv[a:b], camera.shape)
                        if pixels is None:
                            continue
                        s_in, _ = convex_entry_depth_mm(
                            halfspaces_in_camera(eq, camera_pose), rays[pixels].reshape(-1, 3)
                        )
                        s_in = s_in.reshape(rays[pixels].shape[:2])
                        np.copyto(depth[pixels], s_in, where=np.isfinite(s_in))
                else:  # the chambers' openings: their walls are the holes' insides
                    wall = chamber_wall_depth_mm(
                        camera_pose,
                        rays,
                        self.plane,
                        lay.chamber_centers_mm,
                        lay.chamber_radius_mm,
                        lay.deck_mm,
                        lay.floor_mm,
                    )
                    np.copyto(depth, wall, where=np.isfinite(wall))
            else:
                box, homography = boxes[plane], homographies[plane]
                plane += 1
                if box is None:
                    continue
                u0, v0, u1, v1 = box
                alpha = warp_plane(op.layer.alpha, homography, (v1 - v0, u1 - u0))  # the coverage composite_plane draws
                inside = (slice(v0, v1), slice(u0, u1))
                level = plane_depth_mm(camera, camera_pose, op.layer.depth_mm, rays[inside])
                np.copyto(depth[inside], level, where=alpha >= 0.5)
        return depth.astype(np.float32)

    def object_mask(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Pixels (bool (H, W)) whose centre shows the part, any of its surfaces: the object's image."""
        return np.isfinite(self.depth_mm(camera, camera_pose))


__all__ = ["DEFECT_KINDS", "CylinderHead", "CylinderHeadScene"]
