"""The interaction matrix of image points, and the pixel → normalised coordinate map.

For a point of normalised image coordinates ``(x, y) = ((u − cx)/fx, (v − cy)/fy)`` at depth
``Z`` (mm, along the optical axis) in a camera moving with the body screw ``(v, ω)``
(mm and rad per unit time, camera frame), ``(ẋ, ẏ) = L_x (v, ω)`` with (Chaumette &
Hutchinson, "Visual servo control, Part I", IEEE RAM 2006, eq. 11; ViSP's
``vpFeaturePoint::interaction``)

    L_x = [[−1/Z,    0, x/Z,     x y, −(1 + x²),  y],
           [   0, −1/Z, y/Z, 1 + y²,     −x y,   −x]]
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from pipeline.errors import ControllerError


def normalised_coordinates(points_px: ArrayLike, intrinsic_matrix: ArrayLike) -> np.ndarray:
    """Normalised coordinates ``(N, 2)`` of pixel positions ``(N, 2)`` under K (no distortion)."""
    uv = np.asarray(points_px, dtype=np.float64)
    k = np.asarray(intrinsic_matrix, dtype=np.float64)
    if uv.ndim != 2 or uv.shape[1] != 2:
        raise ControllerError(f"pixel positions must have shape (N, 2), got {uv.shape}")
    if k.shape != (3, 3):
        raise ControllerError(f"the intrinsic matrix K must be 3 × 3, got shape {k.shape}")
    fx, fy, cx, cy, skew = k[0, 0], k[1, 1], k[0, 2], k[1, 2], k[0, 1]
    y = (uv[:, 1] - cy) / fy
    x = (uv[:, 0] - cx - skew * y) / fx
    return np.stack([x, y], axis=1)


def point_interaction_matrix(points_xy: ArrayLike, depths_mm: ArrayLike) -> np.ndarray:
    """The stacked interaction matrix ``(2N, 6)`` of N points.

    ``points_xy``: normalised coordinates ``(N, 2)``; ``depths_mm``: ``(N,)``, each positive.
    Rows alternate x, y per point, matching the feature vector ``(x0, y0, x1, y1, …)``;
    translation columns are per mm, rotation columns per rad.
    """
    xy = np.asarray(points_xy, dtype=np.float64)
    z = np.asarray(depths_mm, dtype=np.float64).reshape(-1)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ControllerError(f"normalised point coordinates must have shape (N, 2), got {xy.shape}")
    if z.shape != (xy.shape[0],):
        raise ControllerError(f"{xy.shape[0]} points need {xy.shape[0]} depths, got {z.size}")
    if not (np.all(np.isfinite(xy)) and np.all(np.isfinite(z)) and np.all(z > 0)):
        raise ControllerError(
            f"point interaction matrix: points must be finite and in front of the camera (depths {z.tolist()} mm)"
        )
    x, y, zi = xy[:, 0], xy[:, 1], 1.0 / z
    n = xy.shape[0]
    lx = np.stack([-zi, np.zeros(n), x * zi, x * y, -(1.0 + x * x), y], axis=1)
    ly = np.stack([np.zeros(n), -zi, y * zi, 1.0 + y * y, -x * y, -x], axis=1)
    out = np.empty((2 * n, 6))
    out[0::2] = lx
    out[1::2] = ly
    return out
