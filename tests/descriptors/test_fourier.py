"""Fourier descriptors (section 3.2) against analytic truth."""

import cv2
import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipeinc

from pipeline.descriptors.fourier import (
    FourierDescriptor,
    FourierDescriptorConfig,
    normalised_coefficients,
    resample_closed,
)
from pipeline.errors import DescriptorError
from pipeline.render import fill_convex

FD = FourierDescriptor(FourierDescriptorConfig(upsample=1, contour="pixels"))  # the paper's


def circle(cx, cy, r, n=2000, start=0.0):
    t = start + np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.stack([cx + r * np.cos(t), cy + r * np.sin(t)], axis=1)


def coefficients(values):
    v = np.asarray(values).reshape(-1, 2)
    return v[:, 0] + 1j * v[:, 1]  # D_-16 … D_16


def test_circle_has_only_the_centroid_and_the_radius():
    d = coefficients(FD.from_contour(circle(40.0, 25.0, 12.0)))
    assert d[16] == pytest.approx(40.0 + 25.0j, abs=1e-6)  # D0: the centroid
    assert d[17] == pytest.approx(12.0, abs=1e-4)  # D1 after start-point normalisation: real, = radius
    others = np.delete(d, [16, 17])
    assert np.abs(others).max() < 1e-4


def test_ellipse_matches_eq1_summed_directly():
    """Equidistant arc-length samples of an ellipse from its elliptic integral, then eq. 1 and eq. 5."""
    a, b, n = 30.0, 12.0, 512
    m = 1 - (b / a) ** 2
    # arc length of x = a sin φ, y = b cos φ from φ = 0 is a · E(φ | m)
    total = 4 * a * ellipeinc(np.pi / 2, m)
    phis = np.array([brentq(lambda p, s=s: a * ellipeinc(p, m) - s, 0, 2 * np.pi) for s in np.arange(n) * total / n])
    u = (50 + a * np.sin(phis)) + 1j * (60 - b * np.cos(phis))
    # eq. 1 by direct summation, then eq. 5 by hand
    orders = np.arange(-16, 17)
    d = np.array([(u * np.exp(-2j * np.pi * k * np.arange(n) / n)).mean() for k in orders])
    if abs(d[17]) < abs(d[15]):
        d = np.array([(u[::-1] * np.exp(-2j * np.pi * k * np.arange(n) / n)).mean() for k in orders])
    d = d * np.exp(-1j * orders * np.angle(d[17]))
    # the descriptor gets the ellipse as a dense polyline and resamples it itself
    dense = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    got = coefficients(FD.from_contour(np.stack([50 + a * np.sin(dense), 60 - b * np.cos(dense)], axis=1)))
    np.testing.assert_allclose(got, d, atol=1e-4)
    # point symmetry about the centre, U(s + L/2) = 2c − U(s), zeroes every even harmonic but D0
    even = orders[(orders % 2 == 0) & (orders != 0)]
    assert np.abs(got[even + 16]).max() < 1e-6
    assert got[16] == pytest.approx(50 + 60j, abs=1e-9)


@pytest.mark.parametrize("shift", [1, 37, 255, 400])
def test_shifting_the_start_point_leaves_the_descriptor_unchanged(shift):
    t = np.linspace(0, 2 * np.pi, 512, endpoint=False)
    pts = np.stack([20 + 15 * np.cos(t) + 4 * np.cos(3 * t), 30 + 9 * np.sin(t) + 2 * np.sin(2 * t)], axis=1)
    samples = resample_closed(pts, 512)
    base = normalised_coefficients(samples, 16)
    # eqs. 2-5: shifting the 512 samples by k leaves the normalised D_n unchanged
    np.testing.assert_allclose(normalised_coefficients(np.roll(samples, shift, axis=0), 16), base, atol=1e-9)
    # so does starting the contour anywhere (between samples) or running it the other way
    start = FD.from_contour(pts)
    np.testing.assert_allclose(FD.from_contour(np.roll(pts, shift, axis=0)), start, atol=5e-3)
    np.testing.assert_allclose(FD.from_contour(pts[::-1]), start, atol=5e-3)


def test_translation_rotation_and_scale_still_move_the_descriptor():
    pts = (
        np.stack(
            [np.cos(t := np.linspace(0, 2 * np.pi, 300, endpoint=False)) * 20 + 5 * np.cos(2 * t), np.sin(t) * 12],
            axis=1,
        )
        + 60
    )
    base = coefficients(FD.from_contour(pts))
    moved = coefficients(FD.from_contour(pts + [3.0, -2.0]))
    assert moved[16] - base[16] == pytest.approx(3.0 - 2.0j, abs=1e-6)
    rot = np.radians(10)
    c = pts.mean(axis=0)
    turned = (pts - c) @ np.array([[np.cos(rot), np.sin(rot)], [-np.sin(rot), np.cos(rot)]]) + c
    d = coefficients(FD.from_contour(turned))
    # after eq. 5, D_n turns by (1 - n)·θ: D2 by -θ, D_-1 by 2θ
    assert np.angle(d[18] / base[18]) == pytest.approx(-rot, abs=1e-3)
    assert np.angle(d[15] / base[15]) == pytest.approx(2 * rot, abs=1e-3)
    bigger = coefficients(FD.from_contour((pts - c) * 1.1 + c))
    assert abs(bigger[17]) / abs(base[17]) == pytest.approx(1.1, rel=1e-6)


def test_rendered_disc_gives_its_centre_and_radius():
    img = np.full((128, 128), 220.0, np.float32)
    fill_convex(img, [circle(70.3, 58.6, 20.0, n=200)], 40.0, convex=True)
    for up in (1, 2):
        d = coefficients(
            FourierDescriptor(FourierDescriptorConfig(upsample=up, contour="pixels")).compute(img.astype(np.uint8), {})
        )
        assert d[16] == pytest.approx(70.3 + 58.6j, abs=0.2 / up)  # whole- or half-pixel contour
        # the adaptive threshold follows the local mean, mostly background: the contour sits
        # a fraction of a pixel outside the rim, the same at every pose
        assert abs(d[17]) == pytest.approx(20.0, abs=0.8)


def test_empty_image_is_a_clear_error():
    with pytest.raises(DescriptorError, match="fourier"):
        FD.compute(np.full((128, 128), 200, np.uint8), {})


ISOLINE = FourierDescriptor(FourierDescriptorConfig(upsample=1, contour="isoline"))


def disc_image(cx, cy, r=20.0):
    img = np.full((128, 128), 220.0, np.float32)
    fill_convex(img, [circle(cx, cy, r, n=200)], 40.0, convex=True)
    return np.rint(img).astype(np.uint8)


def test_isoline_contour_gives_the_discs_centre_and_radius():
    d = coefficients(ISOLINE.compute(disc_image(70.3, 58.6), {}))
    assert d[16] == pytest.approx(70.3 + 58.6j, abs=0.06)
    # the threshold (local mean − 10) is crossed where a rim pixel is about a sixth covered
    assert abs(d[17]) == pytest.approx(20.0, abs=0.5)


def test_isoline_contour_follows_a_sub_pixel_shift_where_the_pixel_contour_steps():
    """A disc moved in twentieths of a pixel: the iso-line's centroid follows it smoothly (what
    is left is the render's own 1/4-pixel coverage grid), the half-pixel contour in steps."""
    shifts = np.linspace(0.0, 1.0, 21)
    wobble = {}
    for name, fd in (
        ("isoline", ISOLINE),
        ("pixels", FourierDescriptor(FourierDescriptorConfig(upsample=2, contour="pixels"))),
    ):
        x = np.array([coefficients(fd.compute(disc_image(70.3 + s, 58.6), {}))[16].real for s in shifts])
        wobble[name] = float(np.std(x - shifts))
    assert wobble["isoline"] < 0.03  # px
    assert wobble["isoline"] < 0.5 * wobble["pixels"]


def test_isoline_contour_closes_along_the_image_border():
    """An object cut by the image's edge is closed along it, as the pixel contour is."""
    from pipeline.descriptors.fourier import outer_contour

    line = outer_contour(disc_image(5.0, 60.0), 63, 10.0, 30, 1, "isoline")
    x, y = line[:, 0], line[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    visible = 400.0 * (np.pi - np.arccos(5.5 / 20.0)) + 5.5 * np.sqrt(400.0 - 5.5**2)  # the disc right of x = -0.5
    assert area == pytest.approx(visible, rel=0.02)
    assert -1.0 < x.min() < 0.0


@pytest.mark.parametrize("contour", ["pixels", "isoline"])
def test_no_object_is_a_clear_error_for_either_contour(contour):
    fd = FourierDescriptor(FourierDescriptorConfig(upsample=1, contour=contour))
    with pytest.raises(DescriptorError, match="fourier: no object"):
        fd.compute(np.full((128, 128), 200, np.uint8), {})
    tiny = np.full((128, 128), 200, np.uint8)
    tiny[60:62, 60:62] = 20
    with pytest.raises(DescriptorError, match="object lost"):
        fd.compute(tiny, {})


@pytest.mark.parametrize("seed", range(4))
def test_isoline_is_the_largest_dark_loop_among_the_noise_loops(seed):
    """The small loops that noise draws around the threshold are skipped by their length alone:
    the line chosen is the one of largest enclosed area over every line marching squares finds."""
    from skimage.measure import find_contours

    from pipeline.descriptors.fourier import threshold_isoline

    rng = np.random.default_rng(seed)
    img = disc_image(64.0 + rng.uniform(-5, 5), 64.0 + rng.uniform(-5, 5), r=rng.uniform(6, 25)).astype(np.float32)
    img += rng.normal(0.0, 6.0, img.shape).astype(np.float32)  # loops all over the background
    img[rng.integers(0, 128, 40), rng.integers(0, 128, 40)] = 0.0  # and dark specks
    image = np.clip(np.rint(img), 0, 255).astype(np.uint8)
    chosen = threshold_isoline(image, 63, 10.0, 30)

    grey = image.astype(np.float32)
    field = np.pad(
        grey - cv2.blur(grey, (63, 63), borderType=cv2.BORDER_REPLICATE) + np.float32(10.0),
        1,
        constant_values=np.float32(255.0),
    )
    lines = find_contours(field, 0.0, fully_connected="low", positive_orientation="low")
    assert len(lines) > 10  # the noise's loops are there to be skipped
    areas = [
        0.5 * (np.dot(l[:-1, 0], np.roll(l[:-1, 1], -1)) - np.dot(l[:-1, 1], np.roll(l[:-1, 0], -1))) for l in lines
    ]
    np.testing.assert_array_equal(chosen, lines[int(np.argmax(areas))][:-1, ::-1] - 1.0)


@pytest.mark.parametrize("small_first", [True, False])
def test_isoline_is_the_larger_of_two_objects_whichever_is_found_first(small_first):
    from pipeline.descriptors.fourier import threshold_isoline

    img = np.full((128, 128), 220.0, np.float32)
    small, large = ((30.0, 28.0), (80.0, 90.0)) if small_first else ((80.0, 90.0), (30.0, 28.0))
    fill_convex(img, [circle(*small, 13.0, n=200)], 40.0, convex=True)
    fill_convex(img, [circle(*large, 18.0, n=200)], 40.0, convex=True)
    line = threshold_isoline(np.rint(img).astype(np.uint8), 63, 10.0, 30)
    assert line.mean(axis=0) == pytest.approx(large, abs=0.1)
