"""pipeline/fitting.py: a network model fitted to its descriptor table (the train stage's work)."""

import numpy as np
import pytest
from conftest import default_params_dict

from pipeline.config import parse_params


def test_a_reference_weight_without_captures_about_the_reference_is_refused(monkeypatch):
    from types import SimpleNamespace

    from pipeline import fitting
    from pipeline.errors import PipelineError
    from pipeline.io import Outputs

    data = default_params_dict()
    data["models"]["points4_points"]["reference_weight"] = 1.0
    params = parse_params(data)
    empty = SimpleNamespace(x_about=np.zeros((0, 8)), y_about=np.zeros((0, 6)))
    monkeypatch.setattr(fitting._TrainingData, "of", staticmethod(lambda *a: empty))
    with pytest.raises(PipelineError, match=r"models\.points4_points\.reference_weight is 1.*no usable captures"):
        fitting.fit(
            "points4_points", params.network("points4_points"), params.dataset("points4"), Outputs(), progress=False
        )


def test_every_fourth_mirrored_pair_is_held_out_both_halves_together():
    from pipeline.fitting import held_out_pairs

    samples = np.arange(1, 17)  # the reference is sample 0; pairs (1, 2), (3, 4), …
    held = held_out_pairs(samples)
    assert samples[held].tolist() == [7, 8, 15, 16]
    # a capture that failed its descriptor leaves a gap: the pairing is by sample number
    assert held_out_pairs(np.array([1, 2, 3, 7, 8, 9])).tolist() == [False, False, False, True, True, False]


def test_with_reference_weight_the_networks_fit_three_quarters_and_the_spread_is_the_held_out_quarter(monkeypatch):
    from types import SimpleNamespace

    from pipeline import fitting
    from pipeline.io import Outputs

    rng = np.random.default_rng(0)
    x_about, y_about = rng.normal(size=(16, 8)), rng.normal(size=(16, 6))
    data = SimpleNamespace(x_about=x_about, y_about=y_about, about_samples=np.arange(1, 17))
    seen = {}

    class Stop(Exception):
        pass

    def train(cfg, seeds, fitted, *args):
        seen["fitted"] = fitted.x_about
        raise Stop

    monkeypatch.setattr(fitting._TrainingData, "of", staticmethod(lambda *a: data))
    monkeypatch.setattr(fitting, "replace", lambda d, **kw: SimpleNamespace(**{**vars(d), **kw}))
    monkeypatch.setattr(fitting, "_train_networks", train)
    params_data = default_params_dict()
    params_data["models"]["points4_points"]["reference_weight"] = 1.0
    params = parse_params(params_data)
    with pytest.raises(Stop):
        fitting.fit(
            "points4_points", params.network("points4_points"), params.dataset("points4"), Outputs(), progress=False
        )
    np.testing.assert_array_equal(seen["fitted"], x_about[~fitting.held_out_pairs(data.about_samples)])
    assert len(seen["fitted"]) == 12

    # the spread scale comes from the held-out rows alone, the biases from every capture
    reg = SimpleNamespace(predict_members=lambda x: np.stack([x[:, :6], x[:, :6] + 0.1 * x[:, 1:7]]), networks=[0, 1])
    held = fitting.held_out_pairs(data.about_samples)
    about = fitting._about_reference(reg, data, held)
    errors = reg.predict_members(x_about) - y_about[None]
    np.testing.assert_allclose(about["biases"], errors.mean(axis=1))
    want = np.quantile((errors[:, held] - errors.mean(axis=1)[:, None]).std(axis=0, ddof=1), 0.99, axis=0)
    np.testing.assert_allclose(about["spread_q99"], want, atol=1e-9)
    assert about["spread_captures"] == 4 and about["captures"] == 16


def test_the_error_at_the_reference_is_the_quadratic_intercept_not_the_curved_mean():
    from pipeline.fitting import error_at_reference

    rng = np.random.default_rng(1)
    half = rng.uniform(-1, 1, size=(64, 6)) * [0.5, 0.5, 0.5, 0.3, 0.3, 0.3]  # mm, deg
    y = np.concatenate([half, -half])  # mirrored pairs, as acquire records them
    e0 = np.array([[0.02, -0.01, 0.0, 0.005, 0.0, -0.003], [0.0, 0.01, 0.01, 0.0, 0.002, 0.0]])
    slope = np.diag([-0.2, -0.1, -0.3, -0.2, -0.25, -0.1])
    curved = 0.8 * y[:, [0]] * y[:, [4]] + 0.5 * y[:, [1]] ** 2  # the same curvature on every axis
    errors = np.stack([e + y @ slope + curved for e in e0])  # (2, 128, 6)
    np.testing.assert_allclose(error_at_reference(errors, y), e0, atol=1e-12)
    assert np.abs(errors.mean(axis=1) - e0).max() > 0.01  # the mean is off by the curvature

    still = np.zeros((16, 6))  # captures without jitter: the mean
    noisy = rng.normal(size=(2, 16, 6))
    np.testing.assert_allclose(error_at_reference(noisy, still), noisy.mean(axis=1), atol=1e-12)


def test_reference_bias_intercept_is_what_the_model_subtracts():
    from types import SimpleNamespace

    from pipeline import fitting

    rng = np.random.default_rng(2)
    y = rng.uniform(-0.5, 0.5, size=(40, 6))
    data = SimpleNamespace(x_about=np.hstack([y, y**2]), y_about=y)
    reg = SimpleNamespace(predict_members=lambda x: np.stack([0.9 * x[:, :6] + 0.3 * x[:, 6:] + 0.01]), networks=[0])
    mean = fitting._about_reference(reg, data, None, "mean")["biases"]
    intercept = fitting._about_reference(reg, data, None, "intercept")["biases"]
    np.testing.assert_allclose(intercept, np.full((1, 6), 0.01), atol=1e-12)
    np.testing.assert_allclose(mean, 0.01 + (0.3 * y**2 - 0.1 * y).mean(axis=0)[None], atol=1e-12)
