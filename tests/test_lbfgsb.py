"""L-BFGS-B training in numpy (pipeline/lbfgsb.py): the gradient, the fit, the training loop."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.optimize
from conftest import default_params_dict

from pipeline import lbfgsb
from pipeline.config import parse_params
from pipeline.model import NeuralModelConfig as ModelConfig
from pipeline.training import build_mlp, layer_weights, train_network


def _layers(rng: np.random.Generator, sizes: list[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(rng.normal(size=(o, i)), rng.normal(size=o)) for i, o in itertools.pairwise(sizes)]


@pytest.mark.parametrize("activation", sorted(lbfgsb.DERIVATIVES))
def test_gradient_matches_finite_differences(activation):
    rng = np.random.default_rng(1)
    layers = _layers(rng, [4, 7, 5, 3])  # two hidden layers: every backpropagation step is used
    mlp = lbfgsb.FlatMLP(layers, activation)
    theta = mlp.pack(layers)
    x, y = rng.normal(size=(30, 4)), rng.normal(size=(30, 3))
    loss = lambda t: mlp.loss_and_gradient(t, x, y, 0.01)[0]  # noqa: E731
    analytic = mlp.loss_and_gradient(theta, x, y, 0.01)[1]
    numeric = scipy.optimize.approx_fprime(theta, loss, 1e-7)
    np.testing.assert_allclose(analytic, numeric, rtol=1e-4, atol=1e-5)


def test_pack_and_unpack_are_inverse_and_forward_is_the_network():
    rng = np.random.default_rng(2)
    layers = _layers(rng, [3, 6, 2])
    mlp = lbfgsb.FlatMLP(layers, "tanh")
    back = mlp.unpack(mlp.pack(layers))
    for (w, b), (w2, b2) in zip(layers, back):
        np.testing.assert_array_equal(w, w2)
        np.testing.assert_array_equal(b, b2)
    x = rng.normal(size=(5, 3))
    expected = np.tanh(x @ layers[0][0].T + layers[0][1]) @ layers[1][0].T + layers[1][1]
    np.testing.assert_allclose(mlp.forward(mlp.pack(layers), x), expected, rtol=1e-12)


def test_the_penalty_is_on_the_weights_only():
    rng = np.random.default_rng(3)
    layers = _layers(rng, [2, 3, 1])
    mlp = lbfgsb.FlatMLP(layers, "tanh")
    theta = mlp.pack(layers)
    x, y = rng.normal(size=(10, 2)), rng.normal(size=(10, 1))
    plain, g0 = mlp.loss_and_gradient(theta, x, y, 0.0)
    penalised, g1 = mlp.loss_and_gradient(theta, x, y, 0.5)
    assert penalised - plain == pytest.approx(0.5 * sum(float((w**2).sum()) for w, _ in layers))
    diff = mlp.unpack(g1 - g0)
    for (w, _), (dw, db) in zip(layers, diff):
        np.testing.assert_allclose(dw, w, rtol=1e-12)  # d(0.5 Σ w²)/dw = w
        np.testing.assert_array_equal(db, 0.0)


def _regression(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(240, 5))
    y = np.tanh(x[:, :3]) @ rng.normal(size=(3, 6)) + 0.3 * x[:, 3:4]
    return x, y


def test_train_network_with_lbfgsb_fits_and_keeps_the_best_validation_epoch():
    x, y = _regression()
    cfg = ModelConfig(
        dataset="d", descriptor="points", optimizer="lbfgsb", epochs=40, hidden=[12], seed=4, weight_decay=1e-4
    )
    r = train_network(cfg, cfg.seed, x[:200], y[:200], x[200:], y[200:], progress=False)
    val = [row["validation_rms"] for row in r.curve]
    assert r.curve[r.best_epoch - 1]["validation_rms"] == min(val)
    assert r.curve[-1]["train_rms"] < 0.1 * r.curve[0]["train_rms"] or r.curve[-1]["train_rms"] < 0.05
    pred = r.network.predict(x[200:])
    assert np.sqrt(np.mean((pred - y[200:]) ** 2)) < 0.2 * y.std()
    assert all(w.dtype == np.float32 for layer in r.network.weights for w in layer)


def test_train_network_with_lbfgsb_is_deterministic_and_starts_from_torchs_initial_weights(monkeypatch):
    x, y = _regression(1)
    cfg = ModelConfig(dataset="d", descriptor="points", optimizer="lbfgsb", epochs=15, hidden=[8], seed=5)
    starts = []
    minimise = lbfgsb.minimise

    def recording(mlp, theta0, *args):
        starts.append(theta0.copy())
        return minimise(mlp, theta0, *args)

    monkeypatch.setattr(lbfgsb, "minimise", recording)
    r1 = train_network(cfg, cfg.seed, x[:200], y[:200], x[200:], y[200:], progress=False)
    r2 = train_network(cfg, cfg.seed, x[:200], y[:200], x[200:], y[200:], progress=False)
    assert r1.curve == r2.curve
    for (w1, b1), (w2, b2) in zip(r1.network.weights, r2.network.weights):
        assert w1.tobytes() == w2.tobytes() and b1.tobytes() == b2.tobytes()
    # the starting point is torch's layer initialisation under the seed, as for lbfgs
    import torch

    torch.manual_seed(5)
    init = layer_weights(build_mlp(5, [8], 6, "tanh"))
    np.testing.assert_array_equal(
        starts[0], np.concatenate([a.astype(np.float64).ravel() for w, b in init for a in (w, b)])
    )


def test_params_accept_lbfgsb():
    d = default_params_dict()
    d["models"]["valve_moments"].update(optimizer="lbfgsb")
    assert parse_params(d).model("valve_moments").optimizer == "lbfgsb"


def test_an_ensemble_trained_with_lbfgsb_has_the_same_bytes_whatever_the_number_of_workers():
    from types import SimpleNamespace

    from pipeline.fitting import _train_networks

    x, y = _regression(2)
    # with captures about the reference fitted too (reference_weight): the weighted path as well
    data = SimpleNamespace(
        x_train=x[:200], y_train=y[:200], x_test=x[200:], y_test=y[200:], x_about=0.1 * x[:40], y_about=0.1 * y[:40]
    )
    cfg = ModelConfig(
        dataset="d", descriptor="points", optimizer="lbfgsb", epochs=10, hidden=[8], seed=6, reference_weight=1.0
    )
    one, two = (_train_networks(cfg, [6, 7, 8], data, workers, False, "t") for workers in (1, 2))
    for a, b in zip(one, two):
        assert a.curve == b.curve and a.best_epoch == b.best_epoch
        for (w1, b1), (w2, b2) in zip(a.network.weights, b.network.weights):
            assert w1.tobytes() == w2.tobytes() and b1.tobytes() == b2.tobytes()


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_the_weighted_loss_s_gradient_matches_finite_differences(activation):
    rng = np.random.default_rng(6)
    layers = _layers(rng, [4, 7, 3])
    mlp = lbfgsb.FlatMLP(layers, activation)
    theta = mlp.pack(layers)
    x, y, w = rng.normal(size=(30, 4)), rng.normal(size=(30, 3)), rng.uniform(0.1, 5.0, size=30)
    loss = lambda t: mlp.loss_and_gradient(t, x, y, 0.01, w)[0]  # noqa: E731
    numeric = scipy.optimize.approx_fprime(theta, loss, 1e-7)
    np.testing.assert_allclose(mlp.loss_and_gradient(theta, x, y, 0.01, w)[1], numeric, rtol=1e-4, atol=1e-5)


def test_a_sample_of_weight_k_counts_as_k_copies_of_it():
    rng = np.random.default_rng(7)
    layers = _layers(rng, [3, 5, 2])
    mlp = lbfgsb.FlatMLP(layers, "tanh")
    theta = mlp.pack(layers)
    x, y = rng.normal(size=(12, 3)), rng.normal(size=(12, 2))
    w = np.ones(12)
    w[[2, 7]] = [3.0, 2.0]
    copies = np.r_[np.arange(12), [2, 2, 7]]
    loss_w, grad_w = mlp.loss_and_gradient(theta, x, y, 0.1, w)
    loss_c, grad_c = mlp.loss_and_gradient(theta, x[copies], y[copies], 0.1)
    assert loss_w == pytest.approx(loss_c, rel=1e-12)
    np.testing.assert_allclose(grad_w, grad_c, rtol=1e-10, atol=1e-14)
    # only the weights' ratios matter, and equal weights are the plain mean
    np.testing.assert_allclose(mlp.loss_and_gradient(theta, x, y, 0.1, 5.0 * w)[1], grad_w, rtol=1e-12)
    assert mlp.loss_and_gradient(theta, x, y, 0.1, np.ones(12))[0] == pytest.approx(
        mlp.loss_and_gradient(theta, x, y, 0.1)[0], rel=1e-12
    )
