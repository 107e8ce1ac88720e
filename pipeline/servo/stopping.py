"""The stopping rule: when has a trial settled?

The paper's rule (section 2.3) stops when the mean of the image offsets changes by less than
``stop_threshold`` (0.001 px) between two looks. Under sensor noise that change never gets
so small, so a trial also counts as settled once the change has not decreased for
``stall_moves`` consecutive moves ("no further convergence could be observed", §3.4).

An analytic peer's law minimises a cost of its own (the mean square of its feature error),
and its users stop it when that cost stops falling: ``stop_rule: cost_change`` settles once
the cost fell by less than ``cost_change_threshold`` of itself since the previous image (a
rise too). For photometric servoing the paper's signal, the mean grey-level offset, is the
capture's lighting more than the motion.
"""

from __future__ import annotations

import math

from pipeline.errors import ControllerError
from pipeline.servo.settings import ServoConfig


class StoppingRule:
    """Fed the mean offset of every image in turn; says when (and why) the trial has settled."""

    def __init__(self, cfg: ServoConfig) -> None:
        self.cfg = cfg
        self.previous_mean: float | None = None
        self.last_change = math.inf  # the change seen at the previous image
        self.stalled = 0  # consecutive looks whose change did not decrease
        self.previous_cost: float | None = None

    def change(self, mean_offset: float) -> float:
        """The change of the mean offset since the previous image (NaN at the first)."""
        return math.nan if self.previous_mean is None else abs(mean_offset - self.previous_mean)

    def update(self, mean_offset: float, cost: float | None = None) -> str | None:
        """Take the next image's mean offset (and the law's cost); the reason the trial settled, or None."""
        cfg = self.cfg
        previous, self.previous_mean = self.previous_mean, mean_offset
        if cfg.stop_rule == "cost_change":
            return self._cost_update(cost)
        if previous is None or cfg.stop_rule != "mean_offset_change":
            return None
        change = abs(mean_offset - previous)
        before = self.last_change
        self.stalled = self.stalled + 1 if change >= before else 0
        self.last_change = change
        if change < cfg.stop_threshold:
            return f"mean offset changed by {change:.2g} < {cfg.stop_threshold:g}"
        if cfg.stall_moves and self.stalled >= cfg.stall_moves:
            return f"mean offset change stopped decreasing ({change:.2g} after {before:.2g})"
        return None

    def _cost_update(self, cost: float | None) -> str | None:
        if cost is None or not math.isfinite(cost):
            raise ControllerError(
                f"servo.stop_rule cost_change: the positioner gives no finite cost ({cost}); "
                f"use mean_offset_change for a network"
            )
        previous, self.previous_cost = self.previous_cost, cost
        if previous is None:
            return None
        if previous <= 0.0:
            return "the cost is zero"
        drop = (previous - cost) / previous
        if drop < self.cfg.cost_change_threshold:
            return f"the cost fell by {drop:.2%} < {self.cfg.cost_change_threshold:.2%} of itself"
        return None
