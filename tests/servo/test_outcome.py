"""The outcome decisions alone, and the safety limits."""

import numpy as np

from pipeline.servo.loop import outcome
from pipeline.servo.safety import step_limit_reason
from pipeline.servo.settings import ServoConfig


def test_growth_counts_from_the_second_move():
    cfg = ServoConfig(divergence_factor=4.0)
    assert outcome.growth_reason(cfg, 1, 100.0, 2.0) is None  # the first move may overshoot
    assert outcome.growth_reason(cfg, 2, 7.9, 2.0) is None
    assert outcome.growth_reason(cfg, 2, 8.1, 2.0) == "image error grew to 8.1 px from 2.0 px"
    # an initial error under 1 px counts as 1 px, so noise at the reference is not divergence
    assert outcome.growth_reason(cfg, 3, 3.9, 0.01) is None


def test_a_settled_trial_off_the_training_data_is_extrapolated():
    cfg = ServoConfig(max_input_distance_q99=1.0)
    assert outcome.settled_outcome(cfg, 0.9, "r") == (outcome.CONVERGED, "r")
    status, reason = outcome.settled_outcome(cfg, 1.5, "r")
    assert status == outcome.EXTRAPOLATED and "1.50 ×" in reason and reason.endswith("; r")


def test_no_check_without_a_limit_or_a_domain():
    assert outcome.settled_outcome(ServoConfig(max_input_distance_q99=None), 50.0, "r")[0] == outcome.CONVERGED
    assert outcome.settled_outcome(ServoConfig(), None, "r")[0] == outcome.CONVERGED


def test_the_safety_limits_refuse_a_large_step():
    cfg = ServoConfig(max_step_mm=100.0, max_step_deg=10.0)
    assert step_limit_reason(cfg, np.array([99.0, -99, 0, 9.9, 0, -9.9])) is None
    assert "exceeds the safety limits" in step_limit_reason(cfg, np.array([0, -101.0, 0, 0, 0, 0]))
    assert "exceeds the safety limits" in step_limit_reason(cfg, np.array([0, 0, 0, 0, 10.5, 0]))


def test_a_settled_trial_whose_features_no_longer_agree_is_changed():
    cfg = ServoConfig(min_agreement=0.4)
    assert outcome.settled_outcome(cfg, None, "r", agreement=0.41) == (outcome.CONVERGED, "r")
    status, reason = outcome.settled_outcome(cfg, None, "r", agreement=0.15)
    assert status == outcome.CHANGED and "15%" in reason and reason.endswith("; r")
    # off by default, and for a positioner that counts no features
    assert outcome.settled_outcome(ServoConfig(), None, "r", agreement=0.0)[0] == outcome.CONVERGED
    assert outcome.settled_outcome(cfg, None, "r", agreement=None)[0] == outcome.CONVERGED


def test_a_settled_trial_whose_agreeing_features_match_elsewhere_over_the_image_is_aliased():
    cfg = ServoConfig(min_agreement=0.4, min_global_match=0.85)
    assert outcome.settled_outcome(cfg, None, "r", agreement=0.6, global_match=0.9) == (outcome.CONVERGED, "r")
    status, reason = outcome.settled_outcome(cfg, None, "r", agreement=0.6, global_match=0.62)
    assert status == outcome.ALIASED and "62%" in reason and reason.endswith("; r")
    # too few agree: changed comes first
    assert outcome.settled_outcome(cfg, None, "r", agreement=0.2, global_match=0.1)[0] == outcome.CHANGED
    assert outcome.settled_outcome(ServoConfig(), None, "r", agreement=0.6, global_match=0.0)[0] == outcome.CONVERGED


def test_estimates_that_keep_pointing_one_way_since_the_rule_fired_leave_a_trial_unsettled():
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 0.1, (25, 6))
    drifting = noise.copy()
    drifting[:, 4] += 0.15  # a steady 0.15 on ry under noise of 0.1: t ≈ 0.15 / (0.1 / √25) = 7.5
    t, axis = outcome.drift_t(drifting)
    assert axis == 4 and t > 5
    cfg = ServoConfig(max_drift_t=4.0)
    status, reason = outcome.settled_outcome(cfg, None, "r", drift=(t, axis))
    assert status == outcome.UNSETTLED and "on ry" in reason and reason.endswith("; r")
    # zero-mean noise passes; off by default; fewer than MIN_DRIFT_ESTIMATES say nothing
    assert outcome.settled_outcome(cfg, None, "r", drift=outcome.drift_t(noise))[0] == outcome.CONVERGED
    assert outcome.settled_outcome(ServoConfig(), None, "r", drift=(50.0, 0))[0] == outcome.CONVERGED
    assert outcome.drift_t(drifting[: outcome.MIN_DRIFT_ESTIMATES - 1]) is None


def test_a_trial_judged_far_from_its_laws_fixed_point_is_unsettled():
    cfg = ServoConfig(max_end_image_error=0.5)
    status, reason = outcome.settled_outcome(cfg, None, "r", image_error=(2.33, "px"))
    assert status == outcome.UNSETTLED and "2.33 px (at most 0.5)" in reason and reason.endswith("; r")
    assert outcome.settled_outcome(cfg, None, "r", image_error=(0.12, "px"))[0] == outcome.CONVERGED
    assert outcome.settled_outcome(ServoConfig(), None, "r", image_error=(50.0, "px"))[0] == outcome.CONVERGED


def test_estimates_that_do_not_vary_drift_only_if_they_are_not_zero():
    assert outcome.drift_t(np.zeros((6, 6))) == (0.0, 0)
    steady = np.zeros((6, 6))
    steady[:, 2] = 0.3
    assert outcome.drift_t(steady) == (float("inf"), 2)
