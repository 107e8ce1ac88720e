"""The training loop (pipeline/training.py): extra samples fitted with the training part."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.model import NeuralModelConfig as ModelConfig
from pipeline.training import train_network


def _task(seed: int = 0):
    """A smooth map on a wide range, and extra samples near 0 where it has a sharp local feature."""
    rng = np.random.default_rng(seed)
    f = lambda x: np.tanh(x[:, :3]) @ np.ones((3, 6)) + 0.4 * np.sin(12.0 * x[:, :1])  # noqa: E731
    x = rng.uniform(-2.0, 2.0, size=(260, 4))
    near = rng.uniform(-0.15, 0.15, size=(80, 4))
    return x, f(x), near, f(near)


def _rms(network, x, y) -> float:
    return float(np.sqrt(np.mean((network.predict(x) - y) ** 2)))


@pytest.mark.parametrize("optimizer", ["lbfgsb", "adam"])
def test_extra_samples_of_weight_zero_leave_the_training_bit_for_bit(optimizer):
    x, y, xe, ye = _task()
    cfg = ModelConfig(dataset="d", descriptor="points", optimizer=optimizer, epochs=12, hidden=[10], seed=3)
    plain = train_network(cfg, 3, x[:200], y[:200], x[200:], y[200:], progress=False)
    zero = train_network(
        cfg, 3, x[:200], y[:200], x[200:], y[200:], progress=False, x_extra=xe, y_extra=ye, extra_weight=0.0
    )
    assert plain.curve == zero.curve and plain.best_epoch == zero.best_epoch
    for (w1, b1), (w2, b2) in zip(plain.network.weights, zero.network.weights):
        assert w1.tobytes() == w2.tobytes() and b1.tobytes() == b2.tobytes()


@pytest.mark.parametrize("optimizer,epochs,at_most", [("lbfgsb", 40, 0.7), ("lbfgs", 40, 0.7), ("adam", 150, 0.95)])
def test_weighted_extra_samples_are_fitted_with_the_training_part_s_normalisation(optimizer, epochs, at_most):
    # the full-batch optimisers fit the extra samples' local feature; Adam's minibatches, drawn
    # over the weighted rows, at least come closer to it
    x, y, xe, ye = _task(1)
    cfg = ModelConfig(
        dataset="d",
        descriptor="points",
        optimizer=optimizer,
        epochs=epochs,
        hidden=[16],
        seed=2,
        learning_rate=1e-2 if optimizer == "adam" else 1.0,
    )
    plain = train_network(cfg, 2, x[:200], y[:200], x[200:], y[200:], progress=False)
    weighted = train_network(
        cfg, 2, x[:200], y[:200], x[200:], y[200:], progress=False, x_extra=xe, y_extra=ye, extra_weight=2.0
    )
    assert _rms(weighted.network, xe, ye) < at_most * _rms(plain.network, xe, ye)
    # the normalisation is the training part's either way
    np.testing.assert_array_equal(weighted.network.input_mean, plain.network.input_mean)
    np.testing.assert_array_equal(weighted.network.output_std, plain.network.output_std)
