"""Geometric moments (sections 4.3–4.4) against analytic truth."""

import cv2
import numpy as np
import pytest

from pipeline.descriptors.moments import MomentsDescriptor, MomentsDescriptorConfig, axis_in_image, gradient_image, raw_moments
from pipeline.errors import DescriptorError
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
    vals = [d.compute(np.clip(np.rint(base * g + off), 0, 255).astype(np.uint8), {})
            for g, off in ((1.0, 0.0), (1.6, 0.0), (1.6, 25.0))]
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
    plain, floored = MomentsDescriptor(RAW, "moments"), MomentsDescriptor(MomentsDescriptorConfig(noise_floor=3.0), "moments")
    # flat-region noise pulls the centroid toward the image centre unless it is removed
    assert abs(plain.compute(noisy, {})[0] - 80.0) > 1.0
    assert floored.compute(noisy, {})[0] == pytest.approx(80.0, abs=0.2)


def test_flat_image_is_zero_moment_mass():
    with pytest.raises(DescriptorError, match="zero moment mass"):
        MD.compute(np.full((128, 128), 90, np.uint8), {})
