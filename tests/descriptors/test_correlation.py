"""The correlation descriptor (section 5) against known shifts and eq. 15."""

import cv2
import numpy as np
import pytest

from pipeline.descriptors.correlation import CorrelationDescriptor
from pipeline.errors import DescriptorError
from pipeline.render import smooth_noise

CD = CorrelationDescriptor()


def texture(seed=0, size=128) -> np.ndarray:
    field = smooth_noise(np.random.default_rng(seed), (size, size), (1.5, 4.0), (1.0, 0.6))
    return np.clip(128 + 40 * field, 0, 255).astype(np.float32)


def shifted(img: np.ndarray, du: float, dv: float) -> np.ndarray:
    m = np.float32([[1, 0, du], [0, 1, dv]])
    out = cv2.warpAffine(img, m, img.shape[::-1], flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)


def test_one_textured_unique_window_per_quadrant():
    ref = shifted(texture(), 0, 0)
    state = CD.reference(ref)
    corners = np.array(state["windows_px"]) + 8
    quadrants = {(int(u >= 64), int(v >= 64)) for u, v in corners}
    assert quadrants == {(0, 0), (1, 0), (0, 1), (1, 1)}
    assert all(np.asarray(t).std() >= CD.settings.min_texture_grey for t in state["templates"])
    assert min(state["uniqueness"]) > 0.2  # the best match elsewhere is clearly weaker


@pytest.mark.parametrize(
    "du,dv,tol", [(0.0, 0.0, 1e-9), (3.0, -2.0, 0.02), (0.3, -0.2, 0.15), (2.6, 1.4, 0.15), (-5.25, 3.5, 0.15)]
)
def test_offsets_follow_a_known_sub_pixel_shift(du, dv, tol):
    """Whole-pixel shifts come back exactly; fractional ones to the parabola fit's bias.

    A parabola through a correlation peak and its neighbours pulls the estimate toward the
    nearest whole pixel by up to about a tenth of a pixel ("pixel locking"); the servo works
    near zero offset, where the bias vanishes.
    """
    base = texture(1)
    ref = shifted(base, 0, 0)
    state = CD.reference(ref)
    offsets = (CD.compute(shifted(base, du, dv), state) - CD.compute(ref, state)).reshape(-1, 2)
    np.testing.assert_allclose(offsets, np.tile([du, dv], (4, 1)), atol=tol)


def test_matches_eq15_by_hand():
    """TM_CCOEFF_NORMED and eq. 15 (normalised by the current window only) peak at the same place."""
    rng = np.random.default_rng(3)
    area = rng.integers(0, 255, (32, 32)).astype(np.float64)
    w = area[9:25, 6:22].copy() + rng.normal(0, 5, (16, 16))
    r_cv = cv2.matchTemplate(area.astype(np.float32), w.astype(np.float32), cv2.TM_CCOEFF_NORMED)
    r15 = np.empty_like(r_cv)
    wc = w - w.mean()
    for m in range(r15.shape[0]):
        for n in range(r15.shape[1]):
            p = area[m : m + 16, n : n + 16]
            pc = p - p.mean()
            r15[m, n] = (pc * wc).sum() / np.sqrt((pc**2).sum())
    assert np.unravel_index(r_cv.argmax(), r_cv.shape) == np.unravel_index(r15.argmax(), r15.shape) == (9, 6)


def test_a_window_that_leaves_its_search_area_is_lost():
    base = texture(2)
    state = CD.reference(shifted(base, 0, 0))
    with pytest.raises(DescriptorError, match="edge of its search area"):
        CD.compute(shifted(base, 9.0, 0.0), state)


def test_a_featureless_image_has_no_windows():
    with pytest.raises(DescriptorError, match="correlation: found textured windows in 0 of 4"):
        CD.reference(np.full((128, 128), 90, np.uint8))
