"""The cylinder head's description (layout.py) and drawing operations (drawing.py), each alone."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from pipeline.errors import ParamsError
from pipeline.perturbations.defects import DefectsConfig
from pipeline.scenes.cylinder_head.drawing import (
    MM_PER_TEXEL,
    Layer,
    TextureFrame,
    discs_coverage,
    outlines_coverage,
    paint_holes,
    premultiplied,
    rib_top_pieces,
)
from pipeline.scenes.cylinder_head.layout import (
    CylinderHeadScene,
    Hole,
    Rib,
    chipped_outline_mm,
    part_layout,
    rect_outline_mm,
    with_defects,
)

CFG = CylinderHeadScene(kind="cylinder_head")
FLAWS = {"scratch_length_mm": 60.0, "scratch_width_mm": 3.0, "chip_mm": 12.0, "stain_diameter_mm": 50.0}


def defects(*items: str, seed: int = 3) -> DefectsConfig:
    return DefectsConfig(seed=seed, items=list(items), stain_contrast=0.4, **FLAWS)


def test_the_layout_has_the_settings_chambers_and_holes():
    layout = part_layout(CFG)
    assert len(layout.chamber_centers_mm) == CFG.chambers and layout.chamber_radius_mm == 40.0
    assert len(layout.valve_seats) == 5 * CFG.chambers and len(layout.bolt_holes) == 2 * (CFG.chambers + 1)
    assert layout.floor_mm == CFG.distance_mm + CFG.chamber_depth_mm
    assert layout.rib_heights_mm() == sorted(CFG.rib_heights_mm)
    assert [r.height_mm for r in layout.ribs_by_height()] == sorted(r.height_mm for r in layout.ribs)


def test_defects_take_a_bolt_out_chip_one_rib_and_mark_the_deck_where_their_seed_says():
    plain = part_layout(CFG)
    flawed = with_defects(plain, defects("missing_bolt_hole", "chipped_rim", "scratch", "stain"))
    assert len(flawed.bolt_holes) == len(plain.bolt_holes) - 1
    grown = [i for i, (a, b) in enumerate(zip(plain.ribs, flawed.ribs)) if len(b.outline_mm) != len(a.outline_mm)]
    assert len(grown) == 1 and len(flawed.ribs[grown[0]].outline_mm) == 5
    assert flawed.scratch is not None and flawed.stain is not None and plain.scratch is None
    # a kind drawn alone lies where it lies with the others
    alone = with_defects(plain, defects("stain"))
    assert alone.stain is not None and np.array_equal(alone.stain.center_mm, flawed.stain.center_mm)
    assert alone.bolt_holes == plain.bolt_holes
    with pytest.raises(ParamsError, match="the cylinder head has no missing_spoke"):
        with_defects(plain, defects("missing_spoke"))


def test_a_chipped_corner_keeps_the_outline_convex():
    square = rect_outline_mm(0.0, 40.0, 0.0, 20.0)
    chipped = chipped_outline_mm(square, 2, 100.0)  # more than the edges allow: 0.45 of the shorter
    assert len(chipped) == 5 and len(ConvexHull(chipped).vertices) == 5
    np.testing.assert_allclose(chipped[2], [40.0, 20.0 - 0.45 * 20.0])


def test_a_hole_is_painted_into_its_surface_at_its_place():
    frame = TextureFrame.around(100.0, 60.0)
    texture = np.full(frame.shape_texels, 100.0)
    paint_holes(texture, frame, [Hole((10.0, -5.0), 6.0, 550.0, 20.0)])
    # texel (i, j) is sampled at origin + (i, j) texels (fixed_point's convention, the warp's)
    xs = frame.origin_mm[0] + np.arange(frame.shape_texels[1]) * MM_PER_TEXEL
    ys = frame.origin_mm[1] + np.arange(frame.shape_texels[0]) * MM_PER_TEXEL
    col, row = int(np.argmin(np.abs(xs - 10.0))), int(np.argmin(np.abs(ys + 5.0)))
    assert texture[row, col] == pytest.approx(20.0) and texture[0, 0] == 100.0
    # half covered or more only within a texel of the circle (what depth_mm assumes of OpenCV's
    # anti-aliased rim), touched only within two; fully inside, the hole's grey
    r_mm = np.hypot(*np.meshgrid(xs - 10.0, ys + 5.0))
    assert np.all(texture[r_mm > 6.0 + MM_PER_TEXEL] > 60.0)
    assert np.all(texture[r_mm > 6.0 + 2 * MM_PER_TEXEL] == 100.0)
    assert np.all(texture[r_mm < 6.0 - MM_PER_TEXEL] < 25.0)


def test_rib_top_pieces_hold_the_layers_texels_or_none_when_ribs_are_close():
    frame = TextureFrame.around(200.0, 100.0)
    far = [rect_outline_mm(-80.0, -60.0, -10.0, 10.0), rect_outline_mm(50.0, 70.0, -10.0, 10.0)]
    ribs = [Rib(o, 20.0, 135.0) for o in far]
    texture = np.random.default_rng(0).uniform(0, 255, frame.shape_texels)
    layer = Layer(530.0, *premultiplied(texture, outlines_coverage(frame, far)))
    pieces = rib_top_pieces(frame, ribs, layer)
    assert pieces is not None and len(pieces) == 2
    for piece in pieces:
        s0, t0 = piece.offset_texels
        h, w = piece.layer.alpha.shape
        assert np.array_equal(piece.layer.premult, layer.premult[t0 : t0 + h, s0 : s0 + w])
    close = [
        Rib(rect_outline_mm(0.0, 20.0, -10.0, 10.0), 20.0, 135.0),
        Rib(rect_outline_mm(22.0, 40.0, -10.0, 10.0), 20.0, 135.0),
    ]
    both = Layer(530.0, *premultiplied(texture, outlines_coverage(frame, [r.outline_mm for r in close])))
    assert rib_top_pieces(frame, close, both) is None


def test_discs_cover_their_area():
    frame = TextureFrame.around(200.0, 200.0)
    alpha = discs_coverage(frame, [(0.0, 0.0), (50.0, 50.0)], 20.0)
    area_mm2 = alpha.sum() * MM_PER_TEXEL**2  # the anti-aliased rim grows each disc, by less than a texel
    assert 2 * np.pi * 20.0**2 < area_mm2 < 2 * np.pi * (20.0 + MM_PER_TEXEL) ** 2
