"""Rasterisation primitives shared by the scenes: pure functions on float images.

Images are ``float32`` arrays ``(H, W)`` of radiance in grey levels (0–255 before the sensor
model); pixel ``(u, v)`` has its centre at integer coordinates (OpenCV convention).
"""

from __future__ import annotations

import numpy as np


def draw_disc(image: np.ndarray, center_px: tuple[float, float], radius_px: float, value: float) -> None:
    """Blend an anti-aliased disc of grey ``value`` into ``image`` in place.

    Pixel coverage is approximated by ``clip(radius + 0.5 - distance, 0, 1)`` from the pixel
    centre to the disc centre: symmetric about the centre, so the disc's intensity centroid is
    its true sub-pixel centre (what a centroid detector should recover), and exact to within a
    few percent of a pixel's area on the rim. Parts outside the image are clipped.
    """
    h, w = image.shape
    cu, cv = center_px
    reach = radius_px + 1.0
    u0, u1 = int(np.floor(cu - reach)), int(np.ceil(cu + reach)) + 1
    v0, v1 = int(np.floor(cv - reach)), int(np.ceil(cv + reach)) + 1
    u0, v0 = max(u0, 0), max(v0, 0)
    u1, v1 = min(u1, w), min(v1, h)
    if u0 >= u1 or v0 >= v1:
        return
    us = np.arange(u0, u1, dtype=np.float32) - np.float32(cu)
    vs = np.arange(v0, v1, dtype=np.float32) - np.float32(cv)
    dist = np.sqrt(vs[:, None] ** 2 + us[None, :] ** 2)
    cover = np.clip(np.float32(radius_px + 0.5) - dist, 0.0, 1.0)
    patch = image[v0:v1, u0:u1]
    patch += cover * (np.float32(value) - patch)
