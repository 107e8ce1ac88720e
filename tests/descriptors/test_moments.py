"""Geometric moments (sections 4.3–4.4) against analytic truth."""

import cv2
import numpy as np
import pytest
from conftest import ROOT

from pipeline.descriptors.moments import (
    MomentsDescriptor,
    MomentsDescriptorConfig,
    _medians_of_sqrt,
    axis_in_image,
    gradient_image,
    gradient_images,
    raw_moments,
)
from pipeline.errors import DescriptorError
from pipeline.recording.reader import read_recording
from pipeline.render import fill_convex

RAW = MomentsDescriptorConfig(noise_floor=0.0)  # the raw Prewitt image, for analytic checks
MD = MomentsDescriptor(RAW, "moments")


def ellipse_image(center, axes, angle_deg, inside=40.0, outside=210.0, size=128) -> np.ndarray:
    """A filled ellipse with exact anti-aliased coverage (``pipeline.render.fill_convex``)."""
    img = np.full((size, size), outside, np.float32)
    t = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    a = np.radians(angle_deg)
    x, y = axes[0] * np.cos(t), axes[1] * np.sin(t)
    pts = np.stack([center[0] + x * np.cos(a) - y * np.sin(a), center[1] + x * np.sin(a) + y * np.cos(a)], axis=1)
    fill_convex(img, [pts], inside, convex=True)
    return np.rint(img).astype(np.uint8)


def test_ellipse_gives_its_centroid_axis_and_radii():
    img = ellipse_image((70.0, 55.0), (30.0, 12.0), 25.0)
    vals = MD.compute(img, {"axis": [1.0, 0.0]})
    xc, yc, v1, v2, r1, r2 = vals[:6]
    assert (xc, yc) == pytest.approx((70.0, 55.0), abs=0.05)
    # the gradient lies on the rim: its main axis is the ellipse's major axis
    direction = axis_in_image(np.array([v1, v2]))
    assert np.degrees(np.arctan2(direction[1], direction[0])) == pytest.approx(25.0, abs=0.5)
    assert np.hypot(v1, v2) == pytest.approx(1.0)
    # radii of gyration of a uniform ring along the rim: mean of the squared distance along each axis
    t = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    pts = np.stack([30 * np.cos(t), 12 * np.sin(t)], axis=1)
    ds = np.hypot(*np.gradient(pts, axis=0).T)
    expect = np.sqrt([(pts[:, 0] ** 2 * ds).sum() / ds.sum(), (pts[:, 1] ** 2 * ds).sum() / ds.sum()])
    assert r1 == pytest.approx(expect[0], rel=0.02) and r2 == pytest.approx(expect[1], rel=0.05)


def test_circle_ring_radii_are_equal():
    img = ellipse_image((64.0, 64.0), (20.0, 20.0), 0.0)
    r1, r2 = MD.compute(img, {})[4:6]
    assert r1 == pytest.approx(20 / np.sqrt(2), rel=0.03) and r2 == pytest.approx(r1, rel=0.02)


def test_axis_sign_follows_the_reference():
    img = ellipse_image((64.0, 64.0), (30.0, 10.0), 0.0)
    a = MD.compute(img, {"axis": [1.0, 0.0]})[2:4]
    b = MD.compute(img, {"axis": [-1.0, 0.0]})[2:4]
    np.testing.assert_allclose(a, -b)


@pytest.mark.parametrize("name", ["moments", "moments_hi", "moments_raw"])
def test_a_global_gain_leaves_the_normalised_moments_unchanged(name):
    rng = np.random.default_rng(0)
    base = cv2.GaussianBlur(rng.uniform(0, 150, (128, 128)).astype(np.float32), (0, 0), 3)
    d = MomentsDescriptor(RAW, name)
    vals = [
        d.compute(np.clip(np.rint(base * g + off), 0, 255).astype(np.uint8), {})
        for g, off in ((1.0, 0.0), (1.6, 0.0), (1.6, 25.0))
    ]
    np.testing.assert_allclose(vals[1], vals[0], rtol=2e-3, atol=2e-3)
    np.testing.assert_allclose(vals[2], vals[0], rtol=2e-3, atol=2e-3)  # offsets vanish in the derivative


def test_variant_lengths_and_raw_moment_scaling():
    img = ellipse_image((50.0, 70.0), (25.0, 15.0), 10.0)
    assert len(MomentsDescriptor(RAW, "moments").compute(img, {})) == 10
    assert len(MomentsDescriptor(RAW, "moments_hi").compute(img, {})) == 24
    assert len(MomentsDescriptor(RAW, "moments_raw").compute(img, {})) == 20
    m, m00 = raw_moments(gradient_image(img))
    assert m[0, 0] == pytest.approx(1.0) and m00 == pytest.approx(128 * 128, rel=1e-6)
    assert np.abs(m).max() <= 1.0  # scaled coordinates are within ±1
    # the scaled centroid maps back to pixels
    assert 63.5 + 64 * m[1, 0] == pytest.approx(MD.compute(img, {})[0])


def test_noise_floor_removes_flat_region_noise():
    rng = np.random.default_rng(1)
    img = ellipse_image((80.0, 50.0), (20.0, 10.0), 0.0).astype(np.float32)
    noisy = np.clip(img + rng.normal(0, 2, img.shape), 0, 255).astype(np.uint8)
    plain, floored = (
        MomentsDescriptor(RAW, "moments"),
        MomentsDescriptor(MomentsDescriptorConfig(noise_floor=3.0), "moments"),
    )
    # flat-region noise pulls the centroid toward the image centre unless it is removed
    assert abs(plain.compute(noisy, {})[0] - 80.0) > 1.0
    assert floored.compute(noisy, {})[0] == pytest.approx(80.0, abs=0.2)


def test_flat_image_is_zero_moment_mass():
    with pytest.raises(DescriptorError, match="zero moment mass"):
        MD.compute(np.full((128, 128), 90, np.uint8), {})


# -- one stack of images, each image's own bits ------------------------------------------------


def stereo_pairs(recording: str) -> list[list[np.ndarray]]:
    """The (left, right) images of every sample of a committed fixture recording."""
    rec = read_recording(ROOT / "recordings" / "fixtures" / f"{recording}.mcap")
    return [[s.images[c] for c in rec.cameras] for s in rec.samples]


@pytest.mark.parametrize("name", ["moments", "moments_hi", "moments_raw"])
@pytest.mark.parametrize("recording", ["valve_fixture", "cylinder_head_fixture"])
def test_a_stereo_pair_in_one_call_gives_each_image_its_own_bits(name, recording):
    d = MomentsDescriptor(MomentsDescriptorConfig(), name)  # the default noise floor
    pairs = stereo_pairs(recording)
    states = [d.reference(image) for image in pairs[0]]
    for pair in pairs:
        together = d.compute_many(pair, states)
        alone = [d.compute(image, state) for image, state in zip(pair, states)]
        assert [row.tobytes() for row in together] == [v.tobytes() for v in alone]
    everything = [image for pair in pairs for image in pair]
    stacked = gradient_images(everything, 3.0)
    assert all(stacked[i].tobytes() == gradient_image(image, 3.0).tobytes() for i, image in enumerate(everything))


@pytest.mark.parametrize("noise_floor", [0.0, 3.0])
def test_uint8_images_take_a_shortcut_to_the_same_bits(noise_floor):
    """uint8 images go a faster way (separable filter from uint8, cv2.accumulateSquare, a
    threshold for the clipping) that must give what the general float path gives them."""
    for image in [im for pair in stereo_pairs("cylinder_head_fixture")[:3] for im in pair]:
        fast = gradient_image(image, noise_floor)
        general = gradient_image(image.astype(np.float32), noise_floor)
        assert fast.tobytes() == general.tobytes()


def test_median_of_the_roots_is_numpys_median_bit_for_bit():
    rng = np.random.default_rng(3)
    for shape in [(2, 128, 128), (1, 37, 53), (3, 9, 4), (1, 1, 7)]:
        squares = (rng.uniform(0, 40, shape) ** 2).astype(np.float32)
        squares[0, :3] = 0.0  # ties, as the flat regions of an image give
        if shape[0] > 1:  # every exponent, subnormals and inf: the partial sort ranks bit patterns
            wide = 10.0 ** rng.uniform(-44, 38, squares[1].shape)
            squares[1] = np.where(rng.random(wide.shape) < 0.01, np.inf, wide).astype(np.float32)
        got = _medians_of_sqrt(squares)
        want = [np.median(np.sqrt(s[::2, ::2])) for s in squares]
        assert [float(x) for x in got] == [float(x) for x in want]
        assert squares.flags.writeable and (squares[0, :3] == 0).all()  # the input is not reordered


def test_raw_moments_are_exact_to_a_few_ulps():
    """Against the same sums in extended precision: the matrix products lose nothing that
    matters (cv2.moments, about image corner, would be ~100 times farther off)."""
    f = gradient_image(stereo_pairs("valve_fixture")[1][0], 3.0)
    m, _m00 = raw_moments(f)
    h, w = f.shape
    xs = (np.arange(w, dtype=np.longdouble) - (w - 1) / 2) / (w / 2)
    ys = (np.arange(h, dtype=np.longdouble) - (h - 1) / 2) / (w / 2)
    fl = f.astype(np.longdouble)
    exact_m00 = fl.sum()
    for p in range(6):
        for q in range(6 - p):
            exact = (ys[:, None] ** q * xs[None, :] ** p * fl).sum() / exact_m00
            assert abs(m[p, q] - float(exact)) <= 2e-16, (p, q)
