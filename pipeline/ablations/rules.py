"""Figures of a variant's metrics, and the agree/disagree rule: pure functions, no I/O.

A variant's measurement is the evaluate metrics of the ablation's experiment (DESIGN.md shape)
and the train metrics of its model. A condition compares figures; the verdict is ``agree``
when every bounded condition holds, ``disagree`` when one fails, and ``not measured`` when a
figure is missing (a failed experiment, or no converged trial to take a std over). An ablation
without a claim is a ``reference``: its figures calibrate the others, it has no verdict.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from pipeline.ablations.definitions import PER_AXIS, Ablation, Condition
from pipeline.geometry import AXES

Figure = float | dict[str, float]
PaperTable = dict[str, tuple[float, float]]  # the paper's (mean, std) per axis, tables 2-4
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


def figure(metric: str, m: Measurement | None, at_ratio: str = "1", paper: PaperTable | None = None) -> Figure | None:
    """One figure of a measurement; None when it was not measured (or needs ``paper`` and has none)."""
    if m is None:
        return None
    if metric == "test_rms":
        return None if m.train is None else _num(m.train.get("test_rms_normalised"))
    r = _ratio_block(m, at_ratio)
    if r is None:
        return None
    if metric in ("axis_rms", "axis_std", "paper_rms", "paper_ratio"):
        per_axis = _final_error(r, "std" if metric in ("axis_std", "paper_ratio") else "rms")
        if per_axis is None or metric in PER_AXIS:
            return per_axis  # type: ignore[return-value]
        if paper is None:
            return None
        if metric == "paper_rms":  # against the paper's own √(mean² + std²)
            return {a: _ratio(per_axis[a], math.hypot(*paper[a])) for a in AXES}
        return max(per_axis[a] / paper[a][1] for a in AXES)
    if metric == "translation_mm":
        return _num(r["translation_error_mm"]["mean"])
    if metric == "rotation_deg":
        return _num(r["rotation_error_deg"]["mean"])
    if metric == "image_px":
        return _num(r["image_error_px"]["mean"])
    if metric == "converged":
        return _num(r["converged_fraction"])
    if metric == "arrived":  # ground truth beside the outcome label
        return _num(r.get("arrived_fraction"))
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


def scalar_figure(metric: str, m: Measurement | None, at_ratio: str = "1") -> float | None:
    """:func:`figure` of a metric that is one number."""
    value = figure(metric, m, at_ratio)
    assert not isinstance(value, dict), f"{metric} is per axis"
    return value


def axes_figure(metric: str, m: Measurement | None, at_ratio: str = "1") -> dict[str, float] | None:
    """:func:`figure` of a metric per axis (:data:`PER_AXIS`)."""
    value = figure(metric, m, at_ratio)
    assert not isinstance(value, float), f"{metric} is one number"
    return value


def _final_error(r: dict, key: str) -> dict[str, float] | None:
    """The final error's ``key`` (``std`` or ``rms``) per axis, or None if an axis has none."""
    values = {a: _num(r["final_error"][a].get(key)) for a in AXES}
    return None if any(v is None for v in values.values()) else values  # type: ignore[return-value]


def _num(x: object) -> float | None:
    if x is None:
        return None
    x = float(x)  # type: ignore[arg-type]
    return x if math.isfinite(x) else None


def _ratio(a: float, b: float) -> float:
    if b == 0:
        return 1.0 if a == 0 else math.inf
    return a / b


def reduce_axes(values: list[float], axes: str) -> float:
    """Per-axis values to one: mean, min, max, or the upper median (the tables' "median axis")."""
    if axes == "median":
        return sorted(values)[len(values) // 2]
    return {"mean": sum(values) / len(values), "min": min(values), "max": max(values)}[axes]


def pair_value(c: Condition, a: Figure | None, b: Figure | None, has_over: bool) -> float | None:
    """The number a condition judges: a figure, or the ratio of two (per axis, then reduced)."""
    if a is None or (has_over and b is None):
        return None
    if not has_over:
        if isinstance(a, dict):  # paper_rms: already per-axis ratios
            return reduce_axes([a[ax] for ax in AXES], c.axes)
        return a
    if c.metric in PER_AXIS:
        assert isinstance(a, dict) and isinstance(b, dict)
        return reduce_axes([_ratio(a[ax], b[ax]) for ax in AXES], c.axes)
    assert isinstance(a, float) and isinstance(b, float)
    return _ratio(a, b)


def within(c: Condition, value: float) -> bool:
    return (c.at_least is None or value >= c.at_least) and (c.at_most is None or value <= c.at_most)


def evaluate_condition(
    c: Condition, results: dict[str, Measurement | None], paper: PaperTable | None = None
) -> ConditionResult:
    def fig(name: str, at: str) -> Figure | None:
        return figure(c.metric, results.get(name), at, paper)

    pairs = []
    for a in c.of:
        over: Sequence[str | None] = c.over or [None]
        for b in over:
            v = pair_value(c, fig(a, c.at_ratio), fig(b, c.over_ratio) if b else None, b is not None)
            holds = None if (v is None or not c.bounded) else within(c, v)
            pairs.append(PairValue(a, b, v, holds))
    return ConditionResult(c, pairs)


def judge(ablation: Ablation, results: dict[str, Measurement | None], paper: PaperTable | None = None) -> Verdict:
    """The verdict of one ablation from its variants' measurements (``baseline`` included)."""
    judged = [evaluate_condition(c, results, paper) for c in ablation.agree_if if c.bounded]
    shown = [
        evaluate_condition(c, results, paper)
        for c in [*(c for c in ablation.agree_if if not c.bounded), *ablation.also_show]
    ]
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
