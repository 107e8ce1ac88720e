"""Quickprop, the optimiser the paper trained its geometric-moment networks with (section 4.6).

S. E. Fahlman, *An empirical study of learning speed in back-propagation networks*,
Technical Report CMU-CS-88-162, Carnegie Mellon University, 1988 (and "Faster-learning
variations on back-propagation", Proc. 1988 Connectionist Models Summer School).

Full batch: one step is one pass over the training set (the paper's "10,200 passes"). For each
weight, with the gradient ``g(t) = ∂E/∂w + λ·w`` (λ the weight decay):

- the *secant step* jumps to the minimum of the parabola through the last two slopes,
  ``Δw(t) = g(t) / (g(t−1) − g(t)) · Δw(t−1)``;
- it grows at most by the *maximum growth factor* μ (1.75 in Fahlman's report): where the slope
  is still on the same side and more than ``μ/(1+μ)`` of the last one, the parabola's minimum
  is further than ``μ·Δw(t−1)`` (or it has none), and the step is ``μ·Δw(t−1)``;
- a gradient-descent term ``−ε·g(t)`` is added while the slope still points the way of the
  last step, and is the whole step where the secant step does not apply: at the first step,
  for a weight whose last step was zero, and where the slope did not change (no curvature).

Deterministic: no random draws, the same gradients give the same steps.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import torch
from torch.optim import Optimizer


class Quickprop(Optimizer):
    """Fahlman's Quickprop as a ``torch.optim.Optimizer``; ``step`` needs a closure (full batch).

    ``lr`` is ε of the gradient-descent term, ``max_growth`` is μ, ``weight_decay`` is λ
    (added to the gradient, per parameter group, as torch's SGD does).
    """

    def __init__(self, params: Iterable, lr: float = 0.5, max_growth: float = 1.75, weight_decay: float = 0.0) -> None:
        if not lr > 0:
            raise ValueError(f"Quickprop: lr must be > 0 (got {lr})")
        if not max_growth > 1:
            raise ValueError(f"Quickprop: max_growth must be > 1 (got {max_growth})")
        if not weight_decay >= 0:
            raise ValueError(f"Quickprop: weight_decay must be >= 0 (got {weight_decay})")
        super().__init__(params, {"lr": lr, "max_growth": max_growth, "weight_decay": weight_decay})

    @torch.no_grad()
    def step(self, closure: Callable[[], torch.Tensor] | None = None) -> torch.Tensor:  # type: ignore[override]
        if closure is None:
            raise ValueError(
                "Quickprop is a full-batch method: step() needs a closure that computes the loss and its gradients"
            )
        with torch.enable_grad():
            loss = closure()
        for group in self.param_groups:
            eps, mu, decay = group["lr"], group["max_growth"], group["weight_decay"]
            shrink = mu / (1.0 + mu)
            for p in group["params"]:
                if p.grad is None:
                    continue
                g = p.grad.add(p, alpha=decay) if decay else p.grad.clone()
                state = self.state[p]
                if not state:
                    step = -eps * g
                else:
                    step = _quickprop_step(g, state["prev_grad"], state["prev_step"], eps, mu, shrink)
                p.add_(step)
                state["prev_grad"], state["prev_step"] = g, step
        return loss


def _quickprop_step(
    g: torch.Tensor, g_prev: torch.Tensor, prev_step: torch.Tensor, eps: float, mu: float, shrink: float
) -> torch.Tensor:
    """One Quickprop step per weight from this and the last gradient and the last step."""
    moved = prev_step != 0
    # Fahlman's test, in gradient terms: the slope is still beyond shrink × the last one on the
    # side the last step went down, so the secant would exceed μ·Δw(t−1) (or points uphill).
    max_growth = moved & ((g - shrink * g_prev) * prev_step < 0)
    denom = g_prev - g
    curved = denom != 0
    factor = torch.where(curved, g / torch.where(curved, denom, torch.ones_like(denom)), torch.zeros_like(g))
    factor = torch.where(max_growth, torch.full_like(g, mu), factor).clamp(-mu, mu)
    downhill = g * prev_step < 0  # the slope still points the way of the last step
    step = factor * prev_step + torch.where(downhill, -eps * g, torch.zeros_like(g))
    # No secant step without a last step or without curvature: plain gradient descent.
    plain = ~moved | (~curved & ~max_growth)
    return torch.where(plain, -eps * g, step)
