"""A controller's marks as Rerun archetypes (pipeline/viz/overlay.py)."""

import numpy as np
import pytest
import rerun as rr

from pipeline.marks import Circles, Crosses, Dots, Polyline
from pipeline.viz.overlay import archetype, overlay
from pipeline.viz.style import CURRENT_COLOR, REFERENCE_COLOR


def _strips(a):
    return [np.asarray(s) for s in a.strips.as_arrow_array().to_pylist()]


def test_crosses_are_two_strokes_a_point():
    strips = _strips(archetype(Crosses(np.array([[10.0, 20.0]]), diagonal=True, size_px=3.0), (1, 2, 3)))
    assert [s.tolist() for s in strips] == [[[7, 17], [13, 23]], [[7, 23], [13, 17]]]
    plus = _strips(archetype(Crosses(np.array([[10.0, 20.0]]), diagonal=False, size_px=3.0), (1, 2, 3)))
    assert [s.tolist() for s in plus] == [[[7, 20], [13, 20]], [[10, 17], [10, 23]]]


def test_circles_are_open_rings_and_dots_filled():
    (ring,) = _strips(archetype(Circles(np.array([[5.0, 5.0]]), radius_px=2.0), (1, 2, 3)))
    assert np.allclose(np.linalg.norm(ring - 5.0, axis=1), 2.0) and np.allclose(ring[0], ring[-1])
    assert isinstance(archetype(Dots(np.array([[5.0, 5.0]]), radius_px=2.0), (1, 2, 3)), rr.Points2D)


def test_a_closed_polyline_returns_to_its_start_and_colours_say_whose():
    (line,) = _strips(archetype(Polyline(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]), closed=True), (1, 2, 3)))
    assert line.tolist() == [[0, 0], [1, 0], [1, 1], [0, 0]]
    ((_, ref),) = overlay([("p", Dots(np.zeros((1, 2)), 1.0))], reference=True)
    ((_, cur),) = overlay([("p", Dots(np.zeros((1, 2)), 1.0))], reference=False)
    rgba = lambda a: a.colors.as_arrow_array().to_pylist()[0]  # noqa: E731
    assert rgba(ref) == int.from_bytes(bytes((*REFERENCE_COLOR, 255)), "big")
    assert rgba(cur) == int.from_bytes(bytes((*CURRENT_COLOR, 255)), "big")


def test_an_unknown_mark_is_refused():
    with pytest.raises(TypeError, match="no Rerun drawing for str"):
        archetype("x", (0, 0, 0))
