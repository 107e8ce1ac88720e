"""Rasterisation primitives: exact coverage and shading of painter-ordered convex parts."""

import numpy as np
import pytest

from pipeline.render import _block_sums, rasterize_convex_parts


def square(u0, v0, u1, v1):
    return np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]], dtype=np.float64)


def test_parts_that_tile_a_square_cover_it_without_seams():
    whole = rasterize_convex_parts(square(30.3, 40.7, 80.6, 90.2), [(0, 4)], [60], (128, 128), 60.0)
    split = np.vstack([square(30.3, 40.7, 50.45, 90.2), square(50.45, 40.7, 80.6, 90.2)])
    parts = rasterize_convex_parts(split, [(0, 4), (4, 8)], [40, 80], (128, 128), 60.0)
    assert whole[2] == parts[2]  # the same box
    np.testing.assert_array_equal(parts[0], whole[0])  # coverage: no seam along the cut
    cover, shade = parts[0], parts[1]
    # each pixel's shade is the mean grey of its covered sub-pixels: a multiple of 40/16 between
    # the two greys, one or the other away from the cut, and the mix on it
    inside = cover > 0
    assert shade[inside].min() >= 40.0 and shade[inside].max() <= 80.0
    steps = (shade[inside] - 40.0) * (cover[inside] * 16) / 40.0
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-4)
    cols = np.arange(parts[2][1].start, parts[2][1].stop)
    row = shade[25]
    assert np.all(row[(cols < 49) & (cover[25] > 0)] == 40.0) and np.all(row[(cols > 51) & (cover[25] > 0)] == 80.0)
    mixed = row[(cols >= 49) & (cols <= 51)]
    assert np.any((mixed > 40.0) & (mixed < 80.0))
    # coverage is a whole number of sixteenths
    np.testing.assert_array_equal(cover * 16, np.round(cover * 16))


def test_nearer_parts_cover_farther_ones():
    far, near = square(20, 20, 60, 60), square(30, 30, 50, 50)
    _cover, shade, box = rasterize_convex_parts(np.vstack([far, near]), [(0, 4), (4, 8)], [100, 30], (128, 128), 0.0)
    full = np.zeros((128, 128))
    full[box] = shade
    assert full[40, 40] == 30.0 and full[25, 25] == 100.0
    # drawn the other way round, the far square hides the near one
    _cover, shade, box = rasterize_convex_parts(np.vstack([near, far]), [(0, 4), (4, 8)], [30, 100], (128, 128), 0.0)
    full[box] = shade
    assert full[40, 40] == 100.0


def test_a_part_of_grey_zero_still_counts_as_covering():
    cover, shade, box = rasterize_convex_parts(
        np.vstack([square(20, 20, 60, 60), square(30, 30, 50, 50)]), [(0, 4), (4, 8)], [0, 200], (128, 128), 99.0
    )
    full_cover, full_shade = np.zeros((128, 128)), np.full((128, 128), 99.0)
    full_cover[box], full_shade[box] = cover, shade
    assert full_cover[25, 25] == 1.0 and full_shade[25, 25] == 0.0 and full_shade[40, 40] == 200.0
    assert box[0].start <= 19 and box[1].start <= 19  # pixel (19, 19) is in the box, outside the parts
    assert full_cover[19, 19] == 0.0 and full_shade[19, 19] == 99.0  # no part: the background shade


@pytest.mark.parametrize("k", [1, 4, 16, 32])
def test_block_sums_are_exact_up_to_the_largest_supersample(k):
    rng = np.random.default_rng(k)
    grid = rng.integers(0, 256, size=(3 * k, 5 * k), dtype=np.uint8)
    grid[:k, :k] = 255  # the largest block sum: 255 k²
    expected = grid.reshape(3, k, 5, k).sum(axis=(1, 3), dtype=np.int64)
    sums = _block_sums(grid, k)
    assert sums.dtype == np.float32 and sums.shape == (3, 5)
    np.testing.assert_array_equal(sums, expected)
