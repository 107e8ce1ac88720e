"""A controller's marks (:mod:`pipeline.marks`) as Rerun archetypes, drawn on its image."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
import rerun as rr

from pipeline.marks import Circles, Crosses, Dots, Mark, Polyline
from pipeline.viz.style import CURRENT_COLOR, REFERENCE_COLOR


def crosses(points_px: np.ndarray, size_px: float, diagonal: bool) -> list[np.ndarray]:
    """Line strips drawing an ``X`` (diagonal) or ``+`` marker at each point (N, 2)."""
    s = size_px
    arms = ([(-s, -s), (s, s)], [(-s, s), (s, -s)]) if diagonal else ([(-s, 0), (s, 0)], [(0, -s), (0, s)])
    return [np.asarray(p) + np.asarray(a, dtype=np.float64) for p in points_px for a in arms]


def _strips(mark: Mark) -> tuple[list[np.ndarray], float]:
    """The 2-D line strips (px) that draw a line mark, and their radius (px)."""
    if isinstance(mark, Crosses):
        return crosses(mark.points_px, mark.size_px, mark.diagonal), 0.3
    if isinstance(mark, Polyline):
        pts = np.vstack([mark.points_px, mark.points_px[:1]]) if mark.closed else mark.points_px
        return [pts], 0.4
    if isinstance(mark, Circles):  # open: a closed 32-gon around each centre
        angles = np.linspace(0.0, 2.0 * np.pi, 33)
        ring = mark.radius_px * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return [np.asarray(c, dtype=np.float64) + ring for c in mark.centers_px], 0.3
    raise TypeError(f"no Rerun drawing for {type(mark).__name__}")


def archetype(mark: Mark, color: tuple[int, int, int]) -> Any:
    """The Rerun archetype that draws one descriptor mark."""
    if isinstance(mark, Dots):
        return rr.Points2D(mark.centers_px, colors=color, radii=mark.radius_px)
    strips, radius = _strips(mark)
    return rr.LineStrips2D(strips, colors=color, radii=radius)


def marks_columns(marks: Sequence[Mark], color: tuple[int, int, int]) -> list[Any]:
    """The component columns of :func:`archetype` of each of ``marks`` (one type), a row each,
    for ``rr.send_columns``: the rows that logging each archetype gives."""
    n = len(marks)
    if isinstance(marks[0], Dots):
        dots = cast(Sequence[Dots], marks)  # one type
        positions = [np.asarray(m.centers_px, dtype=np.float64).reshape(-1, 2) for m in dots]
        return [
            *rr.Points2D.columns(positions=np.concatenate(positions)).partition([len(p) for p in positions]),
            *rr.Points2D.columns(colors=[color] * n, radii=[m.radius_px for m in dots]),
        ]
    drawn = [_strips(m) for m in marks]
    strips = [strip for row, _ in drawn for strip in row]
    return [
        *rr.LineStrips2D.columns(strips=strips).partition([len(row) for row, _ in drawn]),
        *rr.LineStrips2D.columns(colors=[color] * n, radii=[radius for _, radius in drawn]),
    ]


def overlay(marks: list[tuple[str, Mark]], reference: bool) -> list[tuple[str, Any]]:
    """Rerun archetypes that draw a controller's marks on its image, as ``(name, archetype)``:
    red for the reference, green for the current image."""
    color = REFERENCE_COLOR if reference else CURRENT_COLOR
    return [(name, archetype(mark, color)) for name, mark in marks]
