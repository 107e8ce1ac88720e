"""The stopping rule alone: the paper's threshold and the stall rule."""

import math

from pipeline.servo.settings import ServoConfig
from pipeline.servo.stopping import StoppingRule


def feed(rule, means):
    return [rule.update(m) for m in means]


def test_the_papers_threshold_fires_on_a_small_change():
    rule = StoppingRule(ServoConfig(stall_moves=0, stop_threshold=0.001))
    out = feed(rule, [5.0, 1.0, 0.2, 0.2005])
    assert out[:3] == [None, None, None]
    assert out[3].startswith("mean offset changed by 0.0005 < 0.001")


def test_nothing_fires_at_the_first_image():
    assert StoppingRule(ServoConfig()).update(0.0) is None


def test_the_stall_rule_fires_when_the_change_stops_decreasing():
    rule = StoppingRule(ServoConfig(stall_moves=1, stop_threshold=1e-9))
    # changes: 4, 0.5, 0.01, 0.02 → the fourth change is not smaller than the third
    out = feed(rule, [5.0, 1.0, 0.5, 0.49, 0.51])
    assert out[:4] == [None, None, None, None]
    assert out[4].startswith("mean offset change stopped decreasing (0.02 after 0.01)")


def test_stall_moves_counts_consecutive_stalls():
    rule = StoppingRule(ServoConfig(stall_moves=2, stop_threshold=1e-9))
    out = feed(rule, [5.0, 1.0, 0.5, 0.49, 0.51, 0.48])  # changes 4, .5, .01, .02, .03
    assert out[4] is None and out[5] is not None


def test_the_paper_rule_alone_never_stalls():
    rule = StoppingRule(ServoConfig(stall_moves=0, stop_threshold=1e-9))
    assert all(r is None for r in feed(rule, [5.0, 1.0, 1.1, 0.9, 1.2, 0.8]))


def test_max_moves_rule_never_settles():
    rule = StoppingRule(ServoConfig(stop_rule="max_moves"))
    assert all(r is None for r in feed(rule, [1.0, 1.0, 1.0]))


def test_change_is_the_difference_to_the_previous_image():
    rule = StoppingRule(ServoConfig())
    assert math.isnan(rule.change(3.0))
    rule.update(3.0)
    assert rule.change(2.5) == 0.5


def test_the_cost_rule_fires_when_the_cost_stops_falling_by_its_threshold():
    """``cost_change``: settled once the law's cost fell by less than the threshold of itself
    (a rise too); the mean offset, which a capture's lighting moves, plays no part."""
    rule = StoppingRule(ServoConfig(stop_rule="cost_change", cost_change_threshold=0.05))
    out = [rule.update(mean, cost) for mean, cost in [(9.0, 100.0), (-7.0, 50.0), (8.0, 30.0), (-6.0, 29.0)]]
    assert out[:3] == [None, None, None]
    assert out[3].startswith("the cost fell by 3.33% < 5.00%")
    rising = StoppingRule(ServoConfig(stop_rule="cost_change"))
    assert rising.update(0.0, 10.0) is None and rising.update(0.0, 10.5) is not None


def test_the_cost_rule_refuses_a_positioner_without_a_cost():
    import pytest

    from pipeline.errors import ControllerError

    with pytest.raises(ControllerError, match="no finite cost"):
        StoppingRule(ServoConfig(stop_rule="cost_change")).update(1.0, None)
