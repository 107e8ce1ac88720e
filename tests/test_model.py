"""PoseRegressor: its numpy forward pass is the network's, in float64."""

import copy

import numpy as np
import pytest
import torch
from torch import nn

from pipeline.errors import ModelError
from pipeline.model import ACTIVATIONS, PoseRegressor, build_mlp


def regressor(n_in: int, hidden: list[int], activation: str, seed: int = 0) -> PoseRegressor:
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    return PoseRegressor(build_mlp(n_in, hidden, 6, activation), rng.normal(size=n_in), rng.uniform(0.2, 3, n_in),
                         rng.normal(size=6) * 10, rng.uniform(0.5, 20, 6), input_columns=[f"c{i}" for i in range(n_in)])


def float64_torch(reg: PoseRegressor, x: np.ndarray) -> np.ndarray:
    """The same network run by torch in float64: the exact answer the float32 one approximates."""
    net = copy.deepcopy(reg.network).double()
    with torch.no_grad():
        z = net(torch.from_numpy((np.atleast_2d(x) - reg.input_mean) / reg.input_std)).numpy()
    return z * reg.output_std + reg.output_mean


@pytest.mark.parametrize("activation", sorted(ACTIVATIONS))
@pytest.mark.parametrize("hidden", [[30], [20, 10]])
def test_numpy_forward_is_the_network_in_float64(activation, hidden):
    reg = regressor(12, hidden, activation)
    assert reg._numpy_layers is not None  # the numpy path is the one under test
    x = reg.input_mean + reg.input_std * np.random.default_rng(1).normal(size=(500, 12))
    want = float64_torch(reg, x)
    scale = np.abs(want).max()
    np.testing.assert_allclose(reg.predict(x), want, atol=1e-13 * scale, rtol=0)
    single = reg.predict(x[3])
    assert single.shape == (6,)
    np.testing.assert_allclose(single, want[3], atol=1e-13 * scale, rtol=0)
    # torch in float32, what predict ran before, is within float32 rounding of both
    reg_torch = regressor(12, hidden, activation)
    reg_torch._numpy_layers = None
    np.testing.assert_allclose(reg_torch.predict(x), want, atol=1e-5 * scale, rtol=0)


def test_a_network_numpy_does_not_know_runs_through_torch():
    class Odd(nn.Module):
        def forward(self, x):
            return x * 2.0

    reg = regressor(5, [8], "tanh")
    reg.network = nn.Sequential(nn.Linear(5, 8), Odd(), nn.Linear(8, 6))
    reg.__post_init__()
    assert reg._numpy_layers is None
    x = np.random.default_rng(2).normal(size=(4, 5))
    with torch.no_grad():
        want = reg.network(torch.from_numpy(((x - reg.input_mean) / reg.input_std).astype(np.float32))).numpy()
    np.testing.assert_allclose(reg.predict(x), want * reg.output_std + reg.output_mean, rtol=1e-5, atol=1e-4)


def test_wrong_input_width_is_a_model_error():
    reg = regressor(5, [8], "tanh")
    for bad in (np.zeros(4), np.zeros((3, 6)), np.float64(1.0)):
        with pytest.raises(ModelError, match="model expects 5 inputs"):
            reg.predict(bad)
