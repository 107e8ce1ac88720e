"""Geometric-moment descriptors of the gradient image (paper sections 4.3, 4.4 and 4.8).

Preprocessing (4.3): the Prewitt derivatives ``Gx``, ``Gy`` (``cv2.filter2D``) give the
gradient magnitude ``G = sqrt(Gx² + Gy²)``, which the paper divides by its mean, so that a
global change of lighting gain (and, through the derivative, of offset) leaves it unchanged:
``f = G / mean(G)``. Every value below is a ratio of moments (to ``m00``), in which that
division cancels, so the descriptor takes the moments of ``G`` (:func:`gradient_magnitudes`)
and :func:`gradient_image` gives ``f``, the image to look at.

Moments (4.4), on ``f`` (or ``G``: the same values) with pixel coordinates ``(x, y)``:

- centroid ``x̄ = m10/m00``, ``ȳ = m01/m00`` (px, eqs. 7–8);
- the eigenvector ``v = (v1, v2)`` of the largest eigenvalue ``λ1`` of
  ``[[μ20, -μ11], [-μ11, μ02]]`` (eq. 9, central moments eq. 10), with its sign chosen to
  point the way the reference image's axis points (an eigenvector has no sign of its own);
- radii ``r1 = sqrt(λ1/m00)``, ``r2 = sqrt(λ2/m00)`` (px, eqs. 13–14);
- the raw moments of order ``p + q = k``: ``m_pq = Σ x'^p y'^q f / m00``.

**Scaling of the raw moments.** Raw moments about the image corner grow like ``W^k`` and are
dominated by the centroid; the network would see inputs spanning many orders of magnitude.
We take them about the image centre in units of half the image width,
``x' = (x - cx) / (W/2)``, ``y' = (y - cy) / (W/2)`` (so ``|x'|, |y'| ≤ 1``), and divide by the
mass ``m00``: every raw moment is then an average of ``x'^p y'^q`` over the gradient mass,
bounded by 1 and of order 0.01–0.3 for the scenes here. The paper's eq. 9 uses ``-μ11``, i.e.
a y axis pointing up; ``v`` follows it (see :func:`axis_in_image` to draw it).

Variants:

- ``moments``: x̄, ȳ, v1, v2, r1, r2, m30, m21, m12, m03 — 10 per camera;
- ``moments_hi``: the same plus the 2nd, 4th and 5th orders — 24 per camera (4.8);
- ``moments_raw``: x̄, ȳ and the raw orders 2 to 5 — 20 per camera (the 4.8 ablation without
  the physically formulated descriptors).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from pydantic import Field

from pipeline.descriptors import DESCRIPTORS
from pipeline.errors import DescriptorError
from pipeline.marks import Circles, Dots, Mark, Polyline
from pipeline.settings import Section

PREWITT_X = np.array([[-1, 0, 1], [-1, 0, 1], [-1, 0, 1]], dtype=np.float32)
PREWITT_Y = PREWITT_X.T.copy()
DIFFERENCE = np.array([[-1, 0, 1]], dtype=np.float32)  # PREWITT_X = BOX_SUM · DIFFERENCE
BOX_SUM = np.ones((3, 1), dtype=np.float32)
MAX_ORDER = 5
EMPTY_MEAN = 1e-6  # a gradient image of mean magnitude at most this is empty: the object is lost

VARIANTS: dict[str, tuple[bool, tuple[int, ...]]] = {
    # name: (with centroid axis radii, raw moment orders)
    "moments": (True, (3,)),
    "moments_hi": (True, (2, 3, 4, 5)),
    "moments_raw": (False, (2, 3, 4, 5)),
}


def gradient_image(image: np.ndarray, noise_floor: float = 0.0) -> np.ndarray:
    """Prewitt gradient magnitude divided by its mean, float32 (H, W); mean 1.

    ``noise_floor > 0`` first subtracts ``noise_floor`` × the median gradient magnitude
    (clipping at zero), so that flat regions, whose gradient is only sensor noise, weigh
    nothing: "only the feature boundaries are visible" (section 4.3). The batch of one of
    :func:`gradient_images`.
    """
    return gradient_images([image], noise_floor)[0]


def gradient_images(images: Sequence[np.ndarray], noise_floor: float = 0.0) -> np.ndarray:
    """:func:`gradient_image` of each of ``n`` images of one shape, stacked: float32 (n, H, W).

    :func:`gradient_magnitudes`, each image divided by its mean (numpy's float32 pairwise sum,
    then a float64 division, to float32).
    """
    g = gradient_magnitudes(images, noise_floor)
    n, h, w = g.shape
    means = [float(np.float32(total / (h * w))) for total in np.add.reduce(g.reshape(n, h * w), axis=1).tolist()]
    for mean in means:
        if not math.isfinite(mean) or mean <= EMPTY_MEAN:
            raise DescriptorError("moments: the gradient image is empty (zero moment mass; object lost)")
    np.divide(g, np.array(means, np.float32).reshape(n, 1, 1), out=g)
    return g


def gradient_magnitudes(images: Sequence[np.ndarray], noise_floor: float = 0.0) -> np.ndarray:
    """The Prewitt gradient magnitude ``G`` of each of ``n`` images of one shape, less its noise
    floor, not normalised: float32 (n, H, W).

    What the descriptor takes its moments of. The paper divides ``G`` by its mean (4.3); every
    value of the descriptor is a ratio of moments (to ``m00``), in which that division cancels,
    so it is left to :func:`gradient_images`, the image to look at.

    The filters run image by image (into one stack); every later step is one call over the
    stack (the cameras of a stereo frame), where numpy's per-call cost would otherwise be paid
    per image. Each image gets the bits it gets alone: the arithmetic is elementwise and the
    medians are order statistics.
    """
    n = len(images)
    if n == 0:
        raise DescriptorError("moments: no images")
    shape = images[0].shape
    exact = True  # uint8 images: integer derivatives, every value finite
    for image in images:
        if image.ndim != 2:
            raise DescriptorError(f"moments: expected a grey image (H, W), got shape {image.shape}")
        if image.shape != shape:
            raise DescriptorError(f"moments: images of one stack differ in shape: {shape} and {image.shape}")
        exact = exact and image.dtype == np.uint8
    h, w = shape
    g, gy = derivatives = np.empty((2, n, h, w), np.float32)
    for i, image in enumerate(images):
        if exact:  # Prewitt = [1, 1, 1]ᵀ [-1, 0, 1]: integer sums, exact in either form, and
            # separable straight from uint8, without a float32 copy first
            cv2.sepFilter2D(image, cv2.CV_32F, DIFFERENCE, BOX_SUM, dst=g[i], borderType=cv2.BORDER_REPLICATE)
            cv2.sepFilter2D(image, cv2.CV_32F, BOX_SUM, DIFFERENCE, dst=gy[i], borderType=cv2.BORDER_REPLICATE)
        else:
            img = image.astype(np.float32)
            cv2.filter2D(img, cv2.CV_32F, PREWITT_X, dst=g[i], borderType=cv2.BORDER_REPLICATE)
            cv2.filter2D(img, cv2.CV_32F, PREWITT_Y, dst=gy[i], borderType=cv2.BORDER_REPLICATE)
    g2, gy2 = derivatives.reshape(2, n * h, w)  # OpenCV's view: one tall image each
    # g = sqrt(gx² + gy²), in place in the filter outputs: the same float32 operations as the
    # plain expression, so the same bits. Not cv2.magnitude: it is not correctly rounded, and
    # its SIMD path is alignment-dependent.
    np.multiply(g, g, out=g)
    if exact:  # gx² + gy² is exact whatever the order
        cv2.accumulateSquare(gy2, g2)
    else:
        np.multiply(gy, gy, out=gy)
        np.add(g, gy, out=g)
    floors = (noise_floor * _medians_of_sqrt(g)).astype(np.float32) if noise_floor > 0 else None
    np.sqrt(g, out=g)
    if floors is not None:  # max(g - floor, 0), each image its own floor
        np.subtract(g, floors.reshape(n, 1, 1), out=g)
        if exact:  # a selection, x if x > 0 else 0: max(x, 0) for the finite values here, at half the cost
            cv2.threshold(g2, 0.0, 0.0, cv2.THRESH_TOZERO, dst=g2)
        else:  # NaN stays NaN (and fails the mass's check)
            np.maximum(g, np.float32(0.0), out=g)
    return g


def _medians_of_sqrt(squares: np.ndarray) -> np.ndarray:
    """``np.median(np.sqrt(s[::2, ::2]))`` of each ``s`` of float32 ``squares (n, H, W)``, bit for
    bit; float64 (n,).

    The median of every other pixel's magnitude, at a third of ``np.median``'s cost: the square
    root is monotonic, so the middle values of the roots are the roots of the middle values; one
    partial sort (``np.partition``) of the squares finds them, and only two roots are taken.
    Their mean is formed in float32, as ``np.median`` forms it. Order statistics do not depend
    on how they are found: each image gets the value it gets alone.
    """
    flat = np.array(squares[:, ::2, ::2]).reshape(len(squares), -1)  # our own copy, sorted in place
    m = flat.shape[1]
    k = m // 2
    # Squares are ≥ +0, whose float32 bit patterns order as int32 do: integer comparisons find
    # the same order statistics at three quarters of the cost. (A NaN sorts as the largest
    # value here; the image's mass check then fails, as it fails for a NaN median.)
    ranked = flat.view(np.int32)
    ranked.partition(k, axis=1)  # flat[:, k] is the k-th smallest; flat[:, :k] holds the k smaller ones
    upper = np.sqrt(flat[:, k])
    if m % 2:
        return upper.astype(np.float64)
    return ((np.sqrt(ranked[:, :k].max(axis=1).view(np.float32)) + upper) / np.float32(2.0)).astype(np.float64)


@functools.lru_cache(maxsize=16)
def _power_tables(h: int, w: int, max_order: int) -> tuple[np.ndarray, np.ndarray]:
    """``(py.T, px)``: ``y'^q`` (k+1, H) and ``x'^p`` (W, k+1) of the scaled coordinates, read-only."""
    half = w / 2.0
    xs = (np.arange(w, dtype=np.float64) - (w - 1) / 2.0) / half
    ys = (np.arange(h, dtype=np.float64) - (h - 1) / 2.0) / half
    px = np.vander(xs, max_order + 1, increasing=True)  # (W, k+1): x'^p
    py = np.vander(ys, max_order + 1, increasing=True)  # (H, k+1): y'^q
    px.setflags(write=False)
    py.setflags(write=False)
    return py.T, px


def raw_moments(f: np.ndarray, max_order: int = MAX_ORDER) -> tuple[np.ndarray, float]:
    """``M[p, q] = Σ x'^p y'^q f / m00`` for ``p, q ≤ max_order`` (scaled coordinates), and ``m00``."""
    m, m00 = raw_moments_stack(f[None], max_order)
    return m[0], float(m00[0])


def raw_moments_stack(f: np.ndarray, max_order: int = MAX_ORDER) -> tuple[np.ndarray, np.ndarray]:
    """:func:`raw_moments` of each image of ``f (n, H, W)``: ``M (n, k+1, k+1)`` and ``m00 (n,)``."""
    m = moment_sums(f, max_order)
    m00 = m[:, 0, 0].copy()
    if not (m00 > 0).all():
        raise DescriptorError("moments: zero moment mass (object lost)")
    return (m / m00[:, None, None]).transpose(0, 2, 1), m00


def moment_sums(f: np.ndarray, max_order: int = MAX_ORDER) -> np.ndarray:
    """``m[i, q, p] = Σ_y Σ_x y'^q x'^p f_i`` (n, k+1, k+1), float64, of the images ``f (n, H, W)``.

    Two matrix products per image, the sums over x first (``f_i · x'^p``, then ``y'^q ·``):
    numpy hands each image of the stack to the BLAS product it would use for the image alone.
    """
    h, w = f.shape[1:]
    pyt, px = _power_tables(h, w, max_order)
    return pyt @ (f.astype(np.float64, copy=False) @ px)


@functools.cache
def _columns(name: str) -> tuple[str, ...]:
    physical, orders = VARIANTS[name]
    cols = ["xc", "yc"] + (["v1", "v2", "r1", "r2"] if physical else [])
    for k in orders:
        cols += [f"m{p}{k - p}" for p in range(k, -1, -1)]
    return tuple(cols)


def axis_in_image(v: np.ndarray) -> np.ndarray:
    """Direction on screen (x right, y down) of the paper's axis vector ``(v1, v2)`` (eq. 9)."""
    return np.array([v[0], -v[1]])


class MomentsDescriptorConfig(Section):
    """``descriptors.moments``: geometric moments of the gradient image (sections 4.3–4.4), every variant."""

    # × the median gradient, subtracted before normalising so that flat regions weigh
    # nothing; 0 is the raw Prewitt image, the paper literally
    noise_floor: float = Field(3.0, ge=0, le=20)


@DESCRIPTORS.register("moments_raw", settings=MomentsDescriptorConfig)
@DESCRIPTORS.register("moments_hi", settings=MomentsDescriptorConfig)
@DESCRIPTORS.register("moments", settings=MomentsDescriptorConfig)
@dataclass(frozen=True)
class MomentsDescriptor:
    settings: MomentsDescriptorConfig = MomentsDescriptorConfig()
    name: str = "moments"

    @property
    def noise_floor(self) -> float:
        return self.settings.noise_floor

    @property
    def _variant(self) -> tuple[bool, tuple[int, ...]]:
        return VARIANTS[self.name]

    @property
    def columns(self) -> tuple[str, ...]:
        return _columns(self.name)  # the servo asks for them at every image

    def reference(self, image: np.ndarray) -> dict[str, Any]:
        return {"axis": self._rows([image], [None])[0][2:4]}

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        return self.compute_many([image], [reference])[0]

    def compute_many(self, images: Sequence[np.ndarray], references: Sequence[dict[str, Any]]) -> np.ndarray:
        """The descriptor vectors ``float64 (n, len(columns))`` of ``n`` images of one shape.

        Each row has the bits :meth:`compute` gives for its image alone (that is the batch of
        one); a stereo servo computes both cameras in one call of each primitive. The values
        are finite: the gradient image's mean is checked (``checked_values`` checks again).
        """
        rows = self._rows(images, [r.get("axis") for r in references])
        if not self._variant[0]:  # moments_raw: no axis, no radii
            rows = [r[:2] + r[6:] for r in rows]
        return np.array(rows, dtype=np.float64)

    def _rows(self, images: Sequence[np.ndarray], axes: Sequence[Any]) -> list[list[float]]:
        """Per image ``[x̄, ȳ, v1, v2, r1, r2]`` and the variant's raw moments, as floats."""
        orders = self._variant[1]
        try:
            g = gradient_magnitudes(images, self.noise_floor)
        except DescriptorError as err:  # name the variant the user configured
            raise DescriptorError(str(err).replace("moments:", f"{self.name}:", 1)) from None
        h, w = g.shape[1:]
        empty = EMPTY_MEAN * h * w
        rows = []
        # only the orders the variant has (≤ 3 for `moments`): a third less product
        for s, axis in zip(moment_sums(g, max(orders)).tolist(), axes):
            m00 = s[0][0]
            if not (m00 > empty and math.isfinite(m00)):
                raise DescriptorError(f"{self.name}: the gradient image is empty (zero moment mass; object lost)")
            vals = _shape(s, m00, h, w, axis)
            for k in orders:  # m_pq = s[q][p] / m00, for p = k … 0
                vals += [s[k - p][p] / m00 for p in range(k, -1, -1)]
            rows.append(vals)
        return rows

    def inertia_axes_px(self, values: np.ndarray) -> np.ndarray | None:
        """End points (4, 2) (px) of the major and minor inertia axes, as drawn in Fig. 5.

        Rows: major axis ``centroid ± r1·v``, then minor axis ``centroid ± r2·v⊥``, in image
        coordinates; None for ``moments_raw``, which has no axes.
        """
        if not self._variant[0]:
            return None
        v = np.asarray(values, dtype=np.float64)
        c, axis, (r1, r2) = v[:2], axis_in_image(v[2:4]), v[4:6]
        normal = np.array([-axis[1], axis[0]])
        return np.array([c + r1 * axis, c - r1 * axis, c + r2 * normal, c - r2 * normal])

    def marks(self, values: np.ndarray, reference: bool) -> list[tuple[str, Mark]]:
        """The centroid, and the major and minor inertia axes through it (Fig. 5): as lines in the
        current image, as circles at the reference axes' end points."""
        v = np.asarray(values, dtype=np.float64)
        out: list[tuple[str, Mark]] = [("centroid", Dots(v[None, :2], radius_px=1.0))]
        ends = self.inertia_axes_px(v)
        if ends is not None and reference:
            out.append(("axis_ends", Circles(ends, radius_px=2.0)))
        elif ends is not None:
            out += [("major_axis", Polyline(ends[:2])), ("minor_axis", Polyline(ends[2:]))]
        return out

    def image_error_px(self, values: np.ndarray, reference_values: np.ndarray) -> float:
        """Distance (px) between the two gradient centroids."""
        (x, y), (x_ref, y_ref) = values[:2].tolist(), reference_values[:2].tolist()
        return math.hypot(x - x_ref, y - y_ref)


def shape_of(f: np.ndarray, reference_axis: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Centroid (px), radii (px), main axis (v1, v2) and the scaled raw moments of ``f``."""
    m, m00 = raw_moments(f)
    sums = moment_sums(f[None])[0]
    h, w = f.shape
    xc, yc, v1, v2, r1, r2 = _shape(sums.tolist(), m00, h, w, reference_axis)
    return np.array([xc, yc]), np.array([r1, r2]), np.array([v1, v2]), m


def _shape(s: list[list[float]], m00: float, h: int, w: int, reference_axis: Any) -> list[float]:
    """``[x̄, ȳ, v1, v2, r1, r2]`` (px, unit vector, px) from the moment sums ``s[q][p]`` (see
    :func:`moment_sums`) of an (H, W) image, of mass ``m00``: plain floats, a few dozen
    operations, where numpy's per-call cost would be ten times the arithmetic."""
    half = w / 2.0
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    # centroid and central second moments, from the scaled raw ones (back to pixels)
    (_, xm, m20, *_), (ym, m11, *_), (m02, *_) = s[:3]
    xm, ym, m20, m11, m02 = xm / m00, ym / m00, m20 / m00, m11 / m00, m02 / m00
    mu20 = (m20 - xm * xm) * half**2
    mu02 = (m02 - ym * ym) * half**2
    mu11 = (m11 - xm * ym) * half**2
    # eq. 9 with the paper's sign, [[mu20, -mu11], [-mu11, mu02]]; values are per unit mass, so
    # λ/m00 of eqs. 13-14 is λ here. The symmetric 2 × 2 eigenproblem in closed form, not
    # np.linalg.eigh (5 µs of LAPACK call for what takes 1): λ = mean ± hypot(half-difference,
    # off-diagonal), the smaller one as det / larger (no cancellation), and the main axis at
    # the angle atan2(2b, a - c) / 2.
    b = -mu11
    mean, radius = 0.5 * (mu20 + mu02), math.hypot(0.5 * (mu20 - mu02), b)
    lam1 = mean + radius
    lam2 = (mu20 * mu02 - b * b) / lam1 if lam1 > 0 else mean - radius
    if radius > 0:
        angle = 0.5 * math.atan2(2.0 * b, mu20 - mu02)
        v1, v2 = math.cos(angle), math.sin(angle)
    else:  # isotropic (e.g. a single pixel): no main axis; LAPACK's eigh answers (0, 1)
        v1, v2 = 0.0, 1.0
    if reference_axis is None:
        flip = v1 < 0
    else:  # the reference state's [v1, v2] (JSON), or any array of two values
        ref1, ref2 = (
            reference_axis
            if len(reference_axis) == 2
            else np.asarray(reference_axis, dtype=np.float64).reshape(2).tolist()
        )
        flip = v1 * float(ref1) + v2 * float(ref2) < 0
    if flip:
        v1, v2 = -v1, -v2
    # r1 (major), r2 (minor)
    return [cx + half * xm, cy + half * ym, v1, v2, math.sqrt(max(lam1, 0.0)), math.sqrt(max(lam2, 0.0))]
