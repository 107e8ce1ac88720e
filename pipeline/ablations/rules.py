"""Figures of a variant's metrics, and the agree/disagree rule: pure functions, no I/O.

A variant's measurement is the evaluate metrics of the ablation's experiment (DESIGN.md shape)
and the train metrics of its model. A condition compares figures; the verdict is ``agree``
when every bounded condition holds, ``disagree`` when one fails, and ``not measured`` when a
figure is missing (a failed experiment, or no converged trial to take a std over). An ablation
without a claim is a ``reference``: its figures calibrate the others, it has no verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from pipeline.ablations.definitions import PER_AXIS, Ablation, Condition
from pipeline.geometry import AXES

Figure = float | dict[str, float]
VerdictName = Literal["agree", "disagree", "not measured", "reference"]


@dataclass(frozen=True)
class Measurement:
    """What one variant (or the baseline) measured; None where its experiment gave nothing."""

    evaluate: dict | None  # data/metrics/evaluate/<experiment>.json
    train: dict | None  # data/metrics/train/<model>.json


@dataclass(frozen=True)
class PairValue:
    of: str
    over: str | None
    value: float | None  # None: not measured
    holds: bool | None  # None: not measured, or the condition has no bounds


@dataclass(frozen=True)
class ConditionResult:
    condition: Condition
    pairs: list[PairValue]

    @property
    def holds(self) -> bool | None:
        if not self.condition.bounded:
            return None
        if any(p.holds is None for p in self.pairs):
            return None
        return all(p.holds for p in self.pairs)


@dataclass(frozen=True)
class Verdict:
    verdict: VerdictName
    judged: list[ConditionResult]
    shown: list[ConditionResult] = field(default_factory=list)


def _ratio_block(m: Measurement, at_ratio: str) -> dict | None:
    if m.evaluate is None:
        return None
    return m.evaluate.get("ratios", {}).get(at_ratio)


def figure(metric: str, m: Measurement | None, at_ratio: str = "1",
           paper_std: dict[str, float] | None = None) -> Figure | None:
    """One figure of a measurement; None when it was not measured."""
    if m is None:
        return None
    if metric == "test_rms":
        return None if m.train is None else _num(m.train.get("test_rms_normalised"))
    r = _ratio_block(m, at_ratio)
    if r is None:
        return None
    if metric == "axis_rms":
        rms = {a: _num(r["final_error"][a].get("rms")) for a in AXES}
        return None if any(v is None for v in rms.values()) else rms  # type: ignore[return-value]
    if metric in ("axis_std", "paper_ratio"):
        stds = {a: _num(r["final_error"][a]["std"]) for a in AXES}
        if any(v is None for v in stds.values()):
            return None
        if metric == "axis_std":
            return stds  # type: ignore[return-value]
        if paper_std is None:
            return None
        return max(stds[a] / paper_std[a] for a in AXES)  # type: ignore[operator]
    if metric == "translation_mm":
        return _num(r["translation_error_mm"]["mean"])
    if metric == "rotation_deg":
        return _num(r["rotation_error_deg"]["mean"])
    if metric == "image_px":
        return _num(r["image_error_px"]["mean"])
    if metric == "converged":
        return _num(r["converged_fraction"])
    if metric == "converged_started":
        return _num(r.get("converged_fraction_of_started", r["converged_fraction"]))
    if metric == "no_start":
        return _num(r.get("outcomes", {}).get("no_start", 0) / r["trials"]) if r.get("trials") else None
    if metric == "final_t_mm":
        return _num(r["translation_norm_mm"].get("rms"))
    if metric == "final_r_deg":
        return _num(r["rotation_angle_deg"].get("rms"))
    if metric == "moves":
        return _num(r["movements"]["mean"])
    raise ValueError(f"unknown metric {metric!r}")


def _num(x: object) -> float | None:
    if x is None:
        return None
    x = float(x)  # type: ignore[arg-type]
    return x if math.isfinite(x) else None


def _ratio(a: float, b: float) -> float:
    if b == 0:
        return 1.0 if a == 0 else math.inf
    return a / b


def pair_value(c: Condition, a: Figure | None, b: Figure | None, has_over: bool) -> float | None:
    """The number a condition judges: a figure, or the ratio of two (per axis, then reduced)."""
    if a is None or (has_over and b is None):
        return None
    if not has_over:
        assert isinstance(a, float)
        return a
    if c.metric in PER_AXIS:
        assert isinstance(a, dict) and isinstance(b, dict)
        ratios = [_ratio(a[ax], b[ax]) for ax in AXES]
        return {"mean": sum(ratios) / len(ratios), "min": min(ratios), "max": max(ratios)}[c.axes]
    assert isinstance(a, float) and isinstance(b, float)
    return _ratio(a, b)


def within(c: Condition, value: float) -> bool:
    return (c.at_least is None or value >= c.at_least) and (c.at_most is None or value <= c.at_most)


def evaluate_condition(c: Condition, results: dict[str, Measurement | None],
                       paper_std: dict[str, float] | None = None) -> ConditionResult:
    def fig(name: str, at: str) -> Figure | None:
        return figure(c.metric, results.get(name), at, paper_std)

    pairs = []
    for a in c.of:
        for b in (c.over or [None]):
            v = pair_value(c, fig(a, c.at_ratio), fig(b, c.over_ratio) if b else None, b is not None)
            holds = None if (v is None or not c.bounded) else within(c, v)
            pairs.append(PairValue(a, b, v, holds))
    return ConditionResult(c, pairs)


def judge(ablation: Ablation, results: dict[str, Measurement | None],
          paper_std: dict[str, float] | None = None) -> Verdict:
    """The verdict of one ablation from its variants' measurements (``baseline`` included)."""
    judged = [evaluate_condition(c, results, paper_std) for c in ablation.agree_if if c.bounded]
    shown = [evaluate_condition(c, results, paper_std) for c in
             [*(c for c in ablation.agree_if if not c.bounded), *ablation.also_show]]
    states = [r.holds for r in judged]
    if ablation.is_reference:
        verdict: VerdictName = "reference"
    elif any(s is False for s in states):
        verdict = "disagree"
    elif any(s is None for s in states):
        verdict = "not measured"
    else:
        verdict = "agree"
    return Verdict(verdict, judged, shown)
