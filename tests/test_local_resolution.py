"""benchmarks/local_resolution.py: what a linear map and the networks resolve about the reference."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "local_resolution.py"


@pytest.fixture(scope="module")
def local_resolution():
    spec = importlib.util.spec_from_file_location("local_resolution", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _captures(n: int, informative: bool, noise: float, seed: int = 0):
    rng = np.random.default_rng(seed)
    y = rng.uniform(-1.0, 1.0, size=(n, 6))
    mixing = rng.normal(size=(6, 10))
    x = (y @ mixing if informative else rng.normal(size=(n, 10))) + noise * rng.normal(size=(n, 10))
    return x, y


def test_a_descriptor_that_sees_the_displacement_is_resolved_to_its_noise(local_resolution):
    x, y = _captures(400, informative=True, noise=0.01)
    got = local_resolution.linear_cv_rms(x, y)
    label = local_resolution.rms(y)
    assert np.all(got < 0.05 * label)
    assert np.all(got > 0.0)


def test_a_descriptor_blind_to_the_displacement_resolves_nothing(local_resolution):
    # cross-validated, so the fit's freedom does not pass for skill: no better than answering 0
    x, y = _captures(400, informative=False, noise=0.0)
    got = local_resolution.linear_cv_rms(x, y)
    assert np.all(got > 0.95 * local_resolution.rms(y))


def test_too_few_captures_for_the_inputs_give_no_figure(local_resolution):
    x, y = _captures(40, informative=True, noise=0.01)
    assert local_resolution.linear_cv_rms(x, y) is None


def test_own_axis_slopes_are_the_estimate_s_gain(local_resolution):
    rng = np.random.default_rng(1)
    y = rng.uniform(-1.0, 1.0, size=(500, 6))
    gains = np.array([1.0, 0.5, 2.0, -1.0, 0.0, 1.5])
    estimate = y * gains + 0.3  # an offset does not change the slope
    assert np.allclose(local_resolution.own_axis_slopes(estimate, y), gains)
