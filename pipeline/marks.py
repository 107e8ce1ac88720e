"""What a descriptor draws on its image: marks that Rerun (:mod:`pipeline.viz`) and the README
figures (:mod:`pipeline.figures`) both render, so a descriptor says once how it looks.

Coordinates are pixels of the image the descriptor was computed on (OpenCV convention: the
centre of the top-left pixel at (0, 0), u right, v down). Whether a mark is the reference's
(red) or the current image's (green) is the renderer's choice of colour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Crosses:
    """``X`` (``diagonal``) or ``+`` markers at points (N, 2), arms ``size_px`` long."""

    points_px: np.ndarray
    diagonal: bool
    size_px: float = 3.0


@dataclass(frozen=True)
class Polyline:
    """A line through points (N, 2), closed back to its first point if ``closed``."""

    points_px: np.ndarray
    closed: bool = False


@dataclass(frozen=True)
class Circles:
    """Open circles of ``radius_px`` around points (N, 2)."""

    centers_px: np.ndarray
    radius_px: float


@dataclass(frozen=True)
class Dots:
    """Filled dots of ``radius_px`` at points (N, 2)."""

    centers_px: np.ndarray
    radius_px: float


Mark = Crosses | Polyline | Circles | Dots
