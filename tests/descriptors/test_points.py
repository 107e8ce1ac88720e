import numpy as np
import pytest

from pipeline.descriptors.points import PointsDescriptor, detect_dots
from pipeline.errors import DescriptorError
from pipeline.render import draw_disc

CENTRES = np.array([[40.3, 30.7], [90.25, 35.5], [85.8, 95.1], [35.6, 88.45]])


def synthetic(centres: np.ndarray, radius: float = 2.5, noise: float = 0.0, seed: int = 0) -> np.ndarray:
    img = np.full((128, 128), 30.0, dtype=np.float32)
    for c in centres:
        draw_disc(img, tuple(c), radius, 220.0)
    img += np.random.default_rng(seed).normal(0, noise, img.shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def test_sub_pixel_centres_of_a_synthetic_image():
    found = detect_dots(synthetic(CENTRES), 4)
    order = [np.argmin(np.linalg.norm(CENTRES - f, axis=1)) for f in found]
    assert sorted(order) == [0, 1, 2, 3]
    np.testing.assert_allclose(found, CENTRES[order], atol=0.03)


def test_centres_under_noise_stay_sub_pixel():
    found = detect_dots(synthetic(CENTRES, noise=2.0), 4)
    err = [np.min(np.linalg.norm(CENTRES - f, axis=1)) for f in found]
    assert max(err) < 0.08


def test_offsets_are_matched_to_the_reference_numbering():
    d = PointsDescriptor()
    ref_img = synthetic(CENTRES)
    state = d.reference(ref_img)
    ref = d.compute(ref_img, state)
    shift = np.array([7.2, -4.6])  # a shift of the whole pattern, smaller than the point spacing
    cur = d.compute(synthetic(CENTRES + shift), state)
    np.testing.assert_allclose((cur - ref).reshape(-1, 2), np.tile(shift, (4, 1)), atol=0.05)
    assert d.image_error_px(cur, ref) == pytest.approx(np.hypot(*shift), abs=0.05)


def test_matching_survives_a_shift_larger_than_the_point_spacing():
    d = PointsDescriptor()
    state = d.reference_from_points(CENTRES)
    shifted = CENTRES + np.array([-30.0, 25.0])  # nearest-neighbour matching would swap points
    vals = d.compute_from_points(shifted[::-1], state)  # in any order
    np.testing.assert_allclose(vals.reshape(-1, 2) - np.array(state["points_px"]), np.tile([-30.0, 25.0], (4, 1)))


def test_a_missing_dot_is_a_clear_error():
    d = PointsDescriptor()
    state = d.reference(synthetic(CENTRES))
    with pytest.raises(DescriptorError, match="found 3 of 4 dots"):
        d.compute(synthetic(CENTRES[:3]), state)


def test_an_empty_image_is_a_clear_error():
    with pytest.raises(DescriptorError, match="object lost"):
        detect_dots(np.full((128, 128), 30, np.uint8), 4)
