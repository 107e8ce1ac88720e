"""Geometric-moment descriptors of the gradient image (paper sections 4.3, 4.4 and 4.8).

Preprocessing (4.3): the Prewitt derivatives ``Gx``, ``Gy`` (``cv2.filter2D``) give the
gradient magnitude ``G = sqrt(Gx² + Gy²)``, which is divided by its mean, so that a global
change of lighting gain (and, through the derivative, of offset) leaves it unchanged:
``f = G / mean(G)``.

Moments (4.4), on ``f`` with pixel coordinates ``(x, y)``:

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
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from pydantic import Field

from pipeline.descriptors.base import DESCRIPTORS
from pipeline.errors import DescriptorError
from pipeline.marks import Circles, Dots, Mark, Polyline
from pipeline.settings import Section

PREWITT_X = np.array([[-1, 0, 1], [-1, 0, 1], [-1, 0, 1]], dtype=np.float32)
PREWITT_Y = PREWITT_X.T.copy()
MAX_ORDER = 5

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
    nothing: "only the feature boundaries are visible" (section 4.3).
    """
    if image.ndim != 2:
        raise DescriptorError(f"moments: expected a grey image (H, W), got shape {image.shape}")
    img = image.astype(np.float32)
    g = cv2.filter2D(img, cv2.CV_32F, PREWITT_X, borderType=cv2.BORDER_REPLICATE)
    gy = cv2.filter2D(img, cv2.CV_32F, PREWITT_Y, borderType=cv2.BORDER_REPLICATE)
    # g = sqrt(gx² + gy²), in place in the fresh filter outputs: the same float32 operations as
    # the plain expression, so the same bits. Not cv2.magnitude: it is not correctly rounded,
    # and its SIMD path is alignment-dependent.
    np.multiply(g, g, out=g)
    if image.dtype == np.uint8:  # integer derivatives: gx² + gy² is exact whatever the order
        cv2.accumulateSquare(gy, g)
    else:
        np.multiply(gy, gy, out=gy)
        np.add(g, gy, out=g)
    floor = np.float32(noise_floor * _median_of_sqrt(g[::2, ::2])) if noise_floor > 0 else None
    np.sqrt(g, out=g)
    if floor is not None:  # max(g - floor, 0)
        np.subtract(g, floor, out=g)
        np.maximum(g, np.float32(0.0), out=g)
    # g.mean() without its wrapper: numpy's float32 pairwise sum, then float64 division
    mean = float(np.float32(float(np.add.reduce(g.reshape(-1))) / g.size))
    if not math.isfinite(mean) or mean <= 1e-6:
        raise DescriptorError("moments: the gradient image is empty (zero moment mass; object lost)")
    np.divide(g, np.float32(mean), out=g)
    return g


def _median_of_sqrt(squares: np.ndarray) -> float:
    """``np.median(np.sqrt(squares))`` for float32 ``squares``, bit for bit, at half the cost.

    The square root is monotonic, so the middle values of the roots are the roots of the
    middle values: one partial sort (``np.partition``) of the squares finds them, and only two
    roots are taken. Their mean is formed in float32, as ``np.median`` forms it.
    """
    flat = np.array(squares, dtype=np.float32).reshape(-1)  # our own copy, sorted in place
    n = flat.size
    k = n // 2
    flat.partition(k)  # flat[k] is the k-th smallest; flat[:k] holds the k smaller ones
    upper = np.sqrt(flat[k])
    if n % 2:
        return float(upper)
    lower = np.sqrt(flat[:k].max())
    return float((lower + upper) / np.float32(2.0))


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
    h, w = f.shape
    pyt, px = _power_tables(h, w, max_order)
    m = pyt @ f.astype(np.float64) @ px  # m[q, p] = Σ_y Σ_x y'^q x'^p f
    m00 = float(m[0, 0])
    if m00 <= 0:
        raise DescriptorError("moments: zero moment mass (object lost)")
    return (m / m00).T, m00


@functools.lru_cache(maxsize=None)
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


@DESCRIPTORS.register("moments_raw", settings=MomentsDescriptorConfig, settings_key="moments")
@DESCRIPTORS.register("moments_hi", settings=MomentsDescriptorConfig, settings_key="moments")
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
        axis = shape_of(self._gradient(image))[2]
        return {"axis": axis.tolist()}

    def _gradient(self, image: np.ndarray) -> np.ndarray:
        try:
            return gradient_image(image, self.noise_floor)
        except DescriptorError as err:  # name the variant the user configured
            raise DescriptorError(str(err).replace("moments:", f"{self.name}:", 1)) from None

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        f = self._gradient(image)
        physical, orders = self._variant
        centroid, radii, axis, m = shape_of(f, reference.get("axis"))
        vals = centroid.tolist()
        if physical:
            vals += axis.tolist() + radii.tolist()
        rows = m.tolist()
        for k in orders:
            vals += [rows[p][k - p] for p in range(k, -1, -1)]
        out = np.array(vals, dtype=np.float64)
        if not np.isfinite(out).all():
            raise DescriptorError(f"{self.name}: non-finite descriptor values")
        return out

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
    h, w = f.shape
    half = w / 2.0
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    # centroid and central second moments, from the scaled raw ones (back to pixels)
    (_, ym, m02, *_), (xm, m11, *_), (m20, *_) = m[:3].tolist()
    centroid = np.array([cx + half * xm, cy + half * ym])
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
    radii = np.array([math.sqrt(max(lam1, 0.0)), math.sqrt(max(lam2, 0.0))])  # r1 (major), r2 (minor)
    if radius > 0:
        angle = 0.5 * math.atan2(2.0 * b, mu20 - mu02)
        v1, v2 = math.cos(angle), math.sin(angle)
    else:  # isotropic (e.g. a single pixel): no main axis; LAPACK's eigh answers (0, 1)
        v1, v2 = 0.0, 1.0
    if reference_axis is None:
        flip = v1 < 0
    else:
        ref1, ref2 = np.asarray(reference_axis, dtype=np.float64).reshape(2).tolist()
        flip = v1 * ref1 + v2 * ref2 < 0
    if flip:
        v1, v2 = -v1, -v2
    return centroid, radii, np.array([v1, v2]), m
