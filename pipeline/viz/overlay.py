"""A controller's marks (:mod:`pipeline.marks`) as Rerun archetypes, drawn on its image."""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from pipeline.marks import Circles, Crosses, Dots, Mark, Polyline
from pipeline.viz.style import CURRENT_COLOR, REFERENCE_COLOR


def crosses(points_px: np.ndarray, size_px: float, diagonal: bool) -> list[np.ndarray]:
    """Line strips drawing an ``X`` (diagonal) or ``+`` marker at each point (N, 2)."""
    s = size_px
    arms = ([(-s, -s), (s, s)], [(-s, s), (s, -s)]) if diagonal else ([(-s, 0), (s, 0)], [(0, -s), (0, s)])
    return [np.asarray(p) + np.asarray(a, dtype=np.float64) for p in points_px for a in arms]


def archetype(mark: Mark, color: tuple[int, int, int]) -> Any:
    """The Rerun archetype that draws one descriptor mark."""
    if isinstance(mark, Crosses):
        return rr.LineStrips2D(crosses(mark.points_px, mark.size_px, mark.diagonal), colors=color, radii=0.3)
    if isinstance(mark, Polyline):
        pts = np.vstack([mark.points_px, mark.points_px[:1]]) if mark.closed else mark.points_px
        return rr.LineStrips2D([pts], colors=color, radii=0.4)
    if isinstance(mark, Circles):  # open: a closed 32-gon around each centre
        angles = np.linspace(0.0, 2.0 * np.pi, 33)
        ring = mark.radius_px * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return rr.LineStrips2D([np.asarray(c, dtype=np.float64) + ring for c in mark.centers_px], colors=color,
                               radii=0.3)
    if isinstance(mark, Dots):
        return rr.Points2D(mark.centers_px, colors=color, radii=mark.radius_px)
    raise TypeError(f"no Rerun drawing for {type(mark).__name__}")


def overlay(marks: list[tuple[str, Mark]], reference: bool) -> list[tuple[str, Any]]:
    """Rerun archetypes that draw a controller's marks on its image, as ``(name, archetype)``:
    red for the reference, green for the current image."""
    color = REFERENCE_COLOR if reference else CURRENT_COLOR
    return [(name, archetype(mark, color)) for name, mark in marks]
