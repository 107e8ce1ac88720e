"""Quickprop (pipeline/optim.py): the update rule by hand, fitting, determinism, training."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import default_params_dict

from pipeline.config import parse_params
from pipeline.errors import ParamsError
from pipeline.model import NeuralModelConfig as ModelConfig
from pipeline.optim import Quickprop
from pipeline.training import train_network


def _quadratic_steps(w0: float, lr: float, n: int, mu: float = 1.75) -> list[float]:
    """Weights of E = (w − 3)² after each of n Quickprop steps."""
    w = torch.nn.Parameter(torch.tensor([w0]))
    opt = Quickprop([w], lr=lr, max_growth=mu)

    def closure() -> torch.Tensor:
        opt.zero_grad()
        loss = ((w - 3.0) ** 2).sum()
        loss.backward()
        return loss

    out = []
    for _ in range(n):
        opt.step(closure)
        out.append(float(w.detach()))
    return out


def test_first_step_is_gradient_descent_then_secant_plus_gradient_term():
    # E = (w − 3)², g = 2(w − 3). From 0 with ε 0.4: g = −6, Δw = 2.4 → w = 2.4, g = −1.2.
    # Secant factor −1.2 / (−6 + 1.2) = 0.25 (≤ μ): 0.25 · 2.4 = 0.6; the slope still points
    # the way of the last step, so −ε·g = 0.48 is added: w = 2.4 + 0.6 + 0.48 = 3.48.
    w1, w2 = _quadratic_steps(0.0, 0.4, 2)
    assert w1 == pytest.approx(2.4)
    assert w2 == pytest.approx(3.48)


def test_growth_is_limited_to_mu():
    # From 0 with ε 0.1: Δw = 0.6, g goes −6 → −4.8; the secant would be ×4 > μ = 1.75, so the
    # step is 1.75 · 0.6 = 1.05, plus the gradient term 0.48.
    w1, w2 = _quadratic_steps(0.0, 0.1, 2)
    assert w1 == pytest.approx(0.6)
    assert w2 == pytest.approx(0.6 + 1.05 + 0.48)


def test_converges_on_a_quadratic_and_weight_decay_shrinks():
    assert _quadratic_steps(0.0, 0.1, 30)[-1] == pytest.approx(3.0, abs=1e-4)
    w = torch.nn.Parameter(torch.tensor([2.0]))
    opt = Quickprop([w], lr=0.5, weight_decay=0.1)

    def zero_loss() -> torch.Tensor:  # no data term: only the decay pulls
        opt.zero_grad()
        loss = (w * 0.0).sum()
        loss.backward()
        return loss

    opt.step(zero_loss)
    assert float(w.detach()) == pytest.approx(2.0 - 0.5 * 0.1 * 2.0)


def _fit(optimizer: str, steps: int = 300) -> tuple[float, float, list[torch.Tensor]]:
    g = torch.Generator().manual_seed(0)
    x = torch.randn(300, 4, generator=g)
    y = torch.stack([torch.sin(x[:, 0]) + x[:, 1] * x[:, 2], torch.tanh(x[:, 3] - x[:, 0])], 1)
    torch.manual_seed(1)
    net = torch.nn.Sequential(torch.nn.Linear(4, 16), torch.nn.Tanh(), torch.nn.Linear(16, 2))
    opt = Quickprop(net.parameters(), lr=0.1) if optimizer == "quickprop" else torch.optim.SGD(net.parameters(), lr=0.1)
    loss_fn = torch.nn.MSELoss()

    def closure() -> torch.Tensor:
        opt.zero_grad()
        loss = loss_fn(net(x), y)
        loss.backward()
        return loss

    with torch.no_grad():
        start = float(loss_fn(net(x), y))
    for _ in range(steps):
        opt.step(closure)
    with torch.no_grad():
        end = float(loss_fn(net(x), y))
    return start, end, [p.detach().clone() for p in net.parameters()]


def test_fits_a_small_regression_far_better_than_gradient_descent():
    start, end, _ = _fit("quickprop")
    _, end_gd, _ = _fit("sgd")
    assert end < 0.02 * start
    assert end < 0.2 * end_gd  # same ε, same passes: the secant steps do the work


def test_deterministic():
    a, b = _fit("quickprop", 100), _fit("quickprop", 100)
    assert a[1] == b[1]
    assert all(torch.equal(p, q) for p, q in zip(a[2], b[2]))


def test_needs_a_closure_and_valid_settings():
    w = torch.nn.Parameter(torch.zeros(1))
    with pytest.raises(ValueError, match="closure"):
        Quickprop([w]).step()
    with pytest.raises(ValueError, match="max_growth"):
        Quickprop([w], max_growth=1.0)
    with pytest.raises(ValueError, match="lr"):
        Quickprop([w], lr=0.0)


def test_train_network_with_quickprop_is_deterministic():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(200, 5))
    y = np.tanh(x[:, :3]) @ rng.normal(size=(3, 6))
    cfg = ModelConfig(
        dataset="d", descriptor="points", optimizer="quickprop", learning_rate=0.03, epochs=150, hidden=[8], seed=3
    )
    r1 = train_network(cfg, cfg.seed, x[:160], y[:160], x[160:], y[160:], progress=False)
    r2 = train_network(cfg, cfg.seed, x[:160], y[:160], x[160:], y[160:], progress=False)
    assert r1.curve == r2.curve
    assert r1.curve[-1]["train_rms"] < 0.5 * r1.curve[0]["train_rms"]


def test_params_accept_quickprop_and_check_mu():
    d = default_params_dict()
    d["models"]["valve_moments"].update(optimizer="quickprop", max_growth_factor=1.75)
    assert parse_params(d).model("valve_moments").optimizer == "quickprop"
    d["models"]["valve_moments"]["max_growth_factor"] = 1.0
    with pytest.raises(ParamsError, match="models.valve_moments.max_growth_factor"):
        parse_params(d)
