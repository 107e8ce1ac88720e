"""``fourier``: Fourier descriptors of the object's outer contour (paper section 3.2).

Steps, as in the paper (``contour: pixels``, ``upsample: 1``):

1. binarise with an adaptive threshold (``cv2.adaptiveThreshold``: the mean over a
   ``block_px`` square, minus ``offset_grey``; the object is darker than its surround) —
   optionally on a bilinear ``upsample``× enlargement of the image, which places the
   contour to ``1/upsample`` px;
2. keep the largest connected component (``cv2.connectedComponentsWithStats``);
3. take its outer contour (``cv2.findContours``, ``RETR_EXTERNAL``, every boundary pixel);

   or, with ``contour: isoline`` (our addition, the default), steps 1–3 become one: the
   outer iso-line where the image crosses the same threshold (marching squares,
   ``skimage.measure.find_contours``), placed between pixel centres by linear
   interpolation, so that it moves continuously as the image does; a whole- or half-pixel
   contour moves in steps, which a network reads as a fixed pattern near the reference;
4. sample ``n_samples`` = 512 points equidistant in arc length along the closed contour;
5. ``D_n = 1/N Σ_m U_m e^{-j2πnm/N}`` for ``n = -16 … 16`` with ``U_m = x_m + j·y_m``
   (eq. 1, one FFT);
6. start-point normalisation ``D_n ← D_n · e^{-j·n·Φ₁}``, ``Φ₁`` the phase of ``D₁`` (eq. 5).

The vector is ``(Re D₋₁₆, Im D₋₁₆, …, Re D₁₆, Im D₁₆)``: 66 reals, in pixels. Step 6 needs
``D₁`` to be the dominant coefficient, so the contour is always traversed counter-clockwise
on screen (``|D₁| > |D₋₁|``); then the phase of ``D₁`` is well defined and shifting the start
point leaves the vector unchanged, while translation, rotation and scale still move it
(variance preserved, as the servo needs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np
from pydantic import Field

from pipeline.descriptors import DESCRIPTORS
from pipeline.errors import DescriptorError
from pipeline.marks import Mark, Polyline
from pipeline.settings import Section


class FourierDescriptorConfig(Section):
    """``descriptors.fourier``: Fourier descriptors of the outer contour (section 3.2)."""

    harmonics: int = Field(16, ge=1, le=128)  # D_-16 … D_16: 66 reals a camera
    samples: int = Field(512, ge=16, le=8192)  # equidistant contour points
    block_px: int = Field(63, ge=3, le=1023)  # adaptive-threshold neighbourhood (made odd)
    offset_grey: float = Field(10.0, ge=0, le=255)  # how much darker than its surround
    min_area_px: int = Field(30, ge=1, le=16_777_216)
    upsample: int = Field(1, ge=1, le=8)  # trace a k× enlargement: the pixels contour to 1/k px (1: the paper)
    # pixels: the boundary pixels of the thresholded object (the paper); isoline: where the
    # image crosses the threshold, interpolated between pixels (continuous in the image)
    contour: Literal["pixels", "isoline"] = "isoline"


@DESCRIPTORS.register("fourier", settings=FourierDescriptorConfig)
@dataclass(frozen=True)
class FourierDescriptor:
    settings: FourierDescriptorConfig = FourierDescriptorConfig()
    name: str = "fourier"

    @property
    def n_harmonics(self) -> int:
        return self.settings.harmonics

    @property
    def orders(self) -> np.ndarray:
        return np.arange(-self.n_harmonics, self.n_harmonics + 1)

    @property
    def columns(self) -> tuple[str, ...]:
        cols = []
        for n in self.orders:
            tag = f"m{-n}" if n < 0 else f"{n}"
            cols += [f"re_d{tag}", f"im_d{tag}"]
        return tuple(cols)

    def reference(self, image: np.ndarray) -> dict[str, Any]:
        self.compute(image, {})  # the reference must have a contour; no other state needed
        return {}

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        cfg = self.settings
        contour = outer_contour(image, cfg.block_px, cfg.offset_grey, cfg.min_area_px, cfg.upsample, cfg.contour)
        return self.from_contour(contour)

    def from_contour(self, contour_px: np.ndarray) -> np.ndarray:
        """The descriptor of a closed contour (K, 2) (px), in any start point and direction."""
        d = normalised_coefficients(resample_closed(contour_px, self.settings.samples), self.n_harmonics)
        return np.stack([d.real, d.imag], axis=1).reshape(-1)

    def image_error_px(self, values: np.ndarray, reference_values: np.ndarray) -> float:
        """Distance (px) between the contours' centroids, D₀ of the two vectors."""
        k = 2 * self.n_harmonics
        dv = np.asarray(values)[k : k + 2] - np.asarray(reference_values)[k : k + 2]
        return float(np.hypot(*dv))

    def contour_from_values(self, values: np.ndarray, n_points: int = 128) -> np.ndarray:
        """The closed curve (n_points, 2) that the vector's 33 coefficients describe (for drawing)."""
        v = np.asarray(values, dtype=np.float64).reshape(-1, 2)
        d = v[:, 0] + 1j * v[:, 1]
        t = np.arange(n_points) / n_points
        z = (d[None, :] * np.exp(2j * np.pi * self.orders[None, :] * t[:, None])).sum(axis=1)
        return np.stack([z.real, z.imag], axis=1)

    def marks(self, values: np.ndarray, reference: bool) -> list[tuple[str, Mark]]:
        """The closed curve the coefficients describe (Fig. 4 d–g)."""
        return [("contour", Polyline(self.contour_from_values(values), closed=True))]


def outer_contour(
    image: np.ndarray, block_px: int, offset_grey: float, min_area_px: int, upsample: int = 1, contour: str = "pixels"
) -> np.ndarray:
    """Outer contour (K, 2) (px) of the largest dark object of a uint8 grey image.

    ``upsample > 1`` thresholds a bilinear ``upsample``× enlargement of the image, which
    places the contour to ``1/upsample`` px instead of whole pixels; coordinates are returned
    in the original image's pixels either way. ``contour="isoline"`` returns instead the line
    where the image crosses its threshold (:func:`threshold_isoline`).
    """
    if image.ndim != 2 or image.dtype != np.uint8:
        raise DescriptorError(f"fourier: expected a uint8 grey image (H, W), got {image.dtype} {image.shape}")
    if contour == "isoline":
        return threshold_isoline(image, block_px, offset_grey, min_area_px, upsample)
    if upsample > 1:
        image = cv2.resize(image, None, fx=upsample, fy=upsample, interpolation=cv2.INTER_LINEAR)
    block = (block_px * upsample) | 1  # odd, as OpenCV wants
    binary = cv2.adaptiveThreshold(image, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, block, offset_grey)
    count, labels, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
    if count < 2:
        raise DescriptorError("fourier: no object in the image (empty contour)")
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[largest, cv2.CC_STAT_AREA] < min_area_px * upsample**2:
        raise DescriptorError(
            f"fourier: the largest object has {stats[largest, cv2.CC_STAT_AREA]} px (< {min_area_px}); object lost"
        )
    mask = (labels == largest).astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return _in_image_px(max(contours, key=len).reshape(-1, 2).astype(np.float64), upsample)


def _in_image_px(contour: np.ndarray, upsample: int) -> np.ndarray:
    """A contour (K, 2) traced on the ``upsample``× enlargement, in the image's own pixels;
    too short a contour is an object lost."""
    if upsample > 1:  # enlarged pixel centres sit at (u + 0.5) · k - 0.5
        contour = (contour + 0.5) / upsample - 0.5
    if len(contour) < 8:
        raise DescriptorError(f"fourier: contour of {len(contour)} points is too short (object lost)")
    return contour


def threshold_isoline(
    image: np.ndarray, block_px: int, offset_grey: float, min_area_px: int, upsample: int = 1
) -> np.ndarray:
    """The outer iso-line (K, 2) (px) of the largest dark object: where ``image`` crosses
    ``mean − offset_grey`` (the mean over a ``block_px`` square, as ``cv2.adaptiveThreshold``
    takes it, but unrounded), by marching squares with linear interpolation between pixel
    centres (``skimage.measure.find_contours``; dark pixels 8-connected, as the pixel contour's
    components are). The image's border counts as background, so an object cut by it is
    closed along it. Of the closed lines around dark regions, the one enclosing the largest
    area is returned.
    """
    from skimage.measure import find_contours  # only this option needs scikit-image

    grey: np.ndarray = image.astype(np.float32)
    if upsample > 1:
        grey = cv2.resize(grey, None, fx=upsample, fy=upsample, interpolation=cv2.INTER_LINEAR)
    block = (block_px * upsample) | 1
    field = grey - cv2.blur(grey, (block, block), borderType=cv2.BORDER_REPLICATE)
    field += np.float32(offset_grey)  # ≤ 0 on the object, as THRESH_BINARY_INV takes it
    field = np.pad(field, 1, constant_values=np.float32(255.0))  # background beyond the border
    lines = find_contours(field, 0.0, fully_connected="low", positive_orientation="low")
    best, best_area = None, 0.0
    for line in lines:  # (row, col), closed: the last point repeats the first
        steps = len(line) - 1
        # Each step crosses one pixel cell (≤ √2 px), so the line encloses at most
        # (steps √2)² / 4π (the isoperimetric inequality): the sensor noise's small loops are
        # skipped unmeasured, the same line is chosen.
        if steps * steps / (2.0 * math.pi) <= best_area:
            continue
        r, c = line[:-1, 0], line[:-1, 1]
        area = 0.5 * float(np.dot(r, np.roll(c, -1)) - np.dot(c, np.roll(r, -1)))  # > 0: around a dark region
        if area > best_area:
            best, best_area = line, area
    if best is None:
        raise DescriptorError("fourier: no object in the image (empty contour)")
    if best_area < min_area_px * upsample**2:
        raise DescriptorError(
            f"fourier: the largest object has {best_area / upsample**2:.0f} px (< {min_area_px}); object lost"
        )
    return _in_image_px(best[:-1, ::-1] - 1.0, upsample)  # (x, y) without the padding


def resample_closed(contour_px: np.ndarray, n: int) -> np.ndarray:
    """``n`` points (n, 2) equidistant in arc length along a closed polyline (K, 2)."""
    pts = np.asarray(contour_px, dtype=np.float64)
    closed = np.vstack([pts, pts[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] <= 0:
        raise DescriptorError("fourier: degenerate contour (zero length)")
    s = np.arange(n) * (arc[-1] / n)
    return np.stack([np.interp(s, arc, closed[:, 0]), np.interp(s, arc, closed[:, 1])], axis=1)


def normalised_coefficients(samples_px: np.ndarray, n_harmonics: int) -> np.ndarray:
    """``D_n``, ``n = -H … H``, of eq. 1 with the start-point normalisation of eq. 5 (complex)."""
    u = samples_px[:, 0] + 1j * samples_px[:, 1]
    N = len(u)
    spectrum = np.fft.fft(u) / N  # spectrum[n] = 1/N Σ U_m e^{-j2πnm/N}; negative n wrap around
    orders = np.arange(-n_harmonics, n_harmonics + 1)
    d = spectrum[orders % N]
    if abs(d[n_harmonics + 1]) < abs(d[n_harmonics - 1]):
        # Clockwise on screen: reverse so that D₁ dominates and its phase is meaningful.
        return normalised_coefficients(samples_px[::-1], n_harmonics)
    d1 = complex(d[n_harmonics + 1])
    phi1 = math.atan2(
        d1.imag, d1.real
    )  # np.angle's value, but the C library's on every CPU (pipeline/portable_math.py)
    return d * np.exp(-1j * orders * phi1)
