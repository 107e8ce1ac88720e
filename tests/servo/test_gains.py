"""The gain schedule alone."""

import pytest

from pipeline.servo.gains import gain_at
from pipeline.servo.settings import ServoConfig


def test_the_gain_holds_until_the_trial_settles():
    cfg = ServoConfig(gain=0.8, settle_gain=0.5)
    assert [gain_at(cfg, m, None) for m in range(4)] == [0.8] * 4


def test_a_constant_settle_gain_after_settling():
    cfg = ServoConfig(gain=1.0, settle_gain=0.5, settle_schedule="constant")
    assert [gain_at(cfg, m, 3) for m in (3, 4, 9)] == [0.5, 0.5, 0.5]


def test_the_harmonic_schedule_averages_the_estimates():
    cfg = ServoConfig(settle_gain=1.0, settle_schedule="harmonic")
    assert [gain_at(cfg, m, 2) for m in (2, 3, 4, 5)] == pytest.approx([1.0, 1 / 2, 1 / 3, 1 / 4])
    # with gains 1/(j+1), x_{k+1} = x_k − g_k (x_k − e_k) makes x the running mean of the estimates e
    x, estimates = 0.0, [3.0, 1.0, 2.0, 6.0]
    for j, e in enumerate(estimates):
        x -= gain_at(cfg, 2 + j, 2) * (x - e)
    assert x == pytest.approx(sum(estimates) / len(estimates))
