"""``ablations.yaml``: what each ablation changes, what the paper claims, how we judge it.

Each ablation names one experiment of ``params.yaml`` (its ``evaluate@<experiment>`` stage is
what every variant reproduces, with what it depends on), quotes the paper's claim, lists its
variants as ``dvc exp run -S`` overrides, and gives the rule: conditions on figures of the
variants (and of ``baseline``, the metrics at HEAD) that must all hold for "agree".

Overrides use DVC's (Hydra's) syntax: ``key=value`` changes a key that must exist in
``params.yaml``, ``+key=value`` adds one that must not (``models.m.train_samples`` exists only
where params set it), ``++key=value`` sets it either way. Values are YAML (``[10]``, ``true``,
``[left]``). Every variant's params are validated like ``params.yaml`` before anything runs.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from pipeline.config import Params, parse_params
from pipeline.errors import AblationError, ParamsError
from pipeline.files import check_tree

DEFAULT_DEFINITIONS = Path("ablations.yaml")
BASELINE = "baseline"  # the metrics at HEAD, the reference every ablation may compare with
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")  # also a valid part of a git ref (DVC experiment name)
_OVERRIDE = re.compile(r"^(\+{0,2})([A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z0-9_]+)*)=(.*)$")

# Figures a condition can use (pipeline/ablations/rules.py computes them).
Metric = Literal[
    "axis_std",  # final error std per axis (mm, deg): the paper's tables 2-4 measure
    "axis_rms",  # final error RMS per axis, sqrt(mean² + std²) (mm, deg): what a robot is off by
    "paper_ratio",  # max over axes of our std / the paper's std (≤ 1: every axis within the paper's)
    "paper_rms",  # per axis our RMS / the paper's √(mean² + std²), reduced by `axes` (no `over`)
    "translation_mm",  # mean |final error| over tx, ty, tz (table 1's 3D T error)
    "rotation_deg",  # the same over rx, ry, rz (table 1's 3D R error)
    "image_px",  # final image error (table 1's 2D error)
    "converged",  # fraction of trials converged, of all
    "arrived",  # fraction of trials whose final pose is within the arrival tolerance (ground truth)
    "converged_started",  # fraction converged of the trials that could start (no_start left out)
    "no_start",  # fraction of trials that could not start (no view, no measurement at the start pose)
    "final_t_mm",  # RMS over the converged trials of the final translation's length (mm): offset and spread
    "final_r_deg",  # the same of the final rotation's angle (deg)
    "moves",  # mean moves of the converged trials
    "test_rms",  # the network's test-set RMS (standardised outputs, train metrics)
]
PER_AXIS: frozenset[str] = frozenset({"axis_std", "axis_rms"})  # compared with `over`, axis by axis
PAPER_AXES: frozenset[str] = frozenset({"paper_ratio", "paper_rms"})  # need the paper's per-axis table
REDUCED_OVER_AXES: frozenset[str] = PER_AXIS | {"paper_rms"}  # per-axis values that `axes` reduces to one


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Condition(_Strict):
    """``figure(of) / figure(over)`` (or ``figure(of)`` without ``over``) within bounds.

    With several names in ``of`` or ``over`` the condition must hold for every pair. A per-axis
    figure's ratio is taken axis by axis and then reduced by ``axes`` (mean, min, max, or the
    upper median, as the tables quote it); ``paper_rms`` is such a ratio already, over the
    paper's table, and takes no ``over``.
    Without bounds the condition is only shown, not judged.
    """

    metric: Metric
    of: list[str] = Field(min_length=1)
    over: list[str] | None = None
    axes: Literal["mean", "min", "max", "median"] = "mean"
    at_ratio: str = "1"  # the generalisation ratio whose figures are used
    over_at_ratio: str | None = None  # the ratio of the `over` figures, if not at_ratio (e.g. far / near)
    at_least: float | None = None
    at_most: float | None = None

    @field_validator("of", "over", mode="before")
    @classmethod
    def _one_or_many(cls, v: Any) -> Any:
        return [v] if isinstance(v, str) else v

    @field_validator("at_ratio", "over_at_ratio", mode="before")
    @classmethod
    def _ratio_key(cls, v: Any) -> Any:
        return f"{v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool) else v

    @property
    def over_ratio(self) -> str:
        return self.over_at_ratio or self.at_ratio

    @model_validator(mode="after")
    def _consistent(self) -> Condition:
        if self.metric in PER_AXIS and self.over is None:
            raise ValueError(f"metric {self.metric} is per axis: give `over` (a ratio), or use paper_ratio")
        if self.metric == "paper_rms" and self.over is not None:
            raise ValueError("metric paper_rms is already a ratio (ours over the paper's): no `over`")
        if self.axes != "mean" and self.metric not in REDUCED_OVER_AXES:
            raise ValueError(f"axes: only for a per-axis metric ({', '.join(sorted(REDUCED_OVER_AXES))})")
        if self.at_least is not None and self.at_most is not None and self.at_least > self.at_most:
            raise ValueError(f"at_least ({self.at_least}) > at_most ({self.at_most})")
        if self.over_at_ratio is not None and self.over is None:
            raise ValueError("over_at_ratio: only with `over`")
        return self

    @property
    def bounded(self) -> bool:
        return self.at_least is not None or self.at_most is not None


class Ablation(_Strict):
    """One ablation; without a claim, a *reference*: figures shown to calibrate the others
    (e.g. how much retraining with another seed moves them), with no verdict."""

    section: str = Field(min_length=1)  # of the paper
    claim: str | None = Field(None, min_length=1)  # the paper's words, briefly
    experiment: str = Field(min_length=1)  # params experiments.<name>: what is compared
    variants: dict[str, list[str]] = Field(min_length=1)  # name -> `-S` overrides
    agree_if: list[Condition] = Field(default_factory=list)  # every bounded one must hold
    also_show: list[Condition] = Field(default_factory=list)  # figures shown, not judged
    why: str | None = None  # how the rule reads the claim (a reference: what it measures)

    @model_validator(mode="after")
    def _judged(self) -> Ablation:
        if self.claim is None:
            if self.agree_if:
                raise ValueError("agree_if: a reference (no claim) has no verdict to judge")
            if not self.also_show or not self.why:
                raise ValueError("a reference (no claim) needs also_show and why")
        elif not any(c.bounded for c in self.agree_if):
            raise ValueError("agree_if: needs at least one condition with at_least or at_most")
        return self

    @property
    def is_reference(self) -> bool:
        return self.claim is None


PlotPanel = Literal["axis_std_t", "axis_std_r", "test_rms", "final_t_mm", "final_r_deg", "converged"]
DEFAULT_PANELS: tuple[PlotPanel, ...] = ("axis_std_t", "axis_std_r", "test_rms")


class Plot(_Strict):
    """One README plot: figures against a variable, one line per ablation.

    ``panels``: what each panel shows — ``axis_std_t`` / ``axis_std_r`` (the mean of the
    translation / rotation axes' final-error std), ``test_rms`` (the network's), ``final_t_mm``
    / ``final_r_deg`` (RMS of the final translation length / rotation angle over the converged
    trials, offset included), ``converged`` (of all the trials, solid, and of those that could
    start, dashed). ``x_from`` ``occluded_fraction``: each point at the share of the object's
    image its occluder covers (the metrics' ``perturbation.occluded_fraction``; 0 without one)
    instead of the x written in ``series``.
    """

    title: str
    x_label: str
    log_x: bool = False
    panels: list[PlotPanel] = Field(default_factory=lambda: list(DEFAULT_PANELS), min_length=1)
    x_from: Literal["series", "occluded_fraction"] = "series"
    series: dict[str, dict[str, float]] = Field(min_length=1)  # ablation -> variant -> x


class Definitions(_Strict):
    ablations: dict[str, Ablation] = Field(min_length=1)
    plots: dict[str, Plot] = Field(default_factory=dict)


@dataclass(frozen=True)
class Override:
    """One ``-S`` override: ``prefix`` '' (change), '+' (add) or '++' (add or change)."""

    prefix: str
    key: str
    text: str  # the value as written (what DVC receives)
    value: Any  # parsed as YAML (what the params will hold)

    @property
    def arg(self) -> str:
        return f"{self.prefix}{self.key}={self.text}"


@dataclass(frozen=True)
class Variant:
    """One DVC experiment: an ablation's variant, its overrides and its params."""

    ablation: str
    name: str
    experiment: str  # params experiment whose evaluate stage is reproduced
    model: str  # that experiment's model under the variant's params
    overrides: tuple[Override, ...]

    two_stage: bool = False  # a two_stage_experiments entry (its stage: evaluate_two_stage@)

    @property
    def exp_name(self) -> str:
        return f"{self.ablation}-{self.name}"

    @property
    def target(self) -> str:
        return f"{'evaluate_two_stage' if self.two_stage else 'evaluate'}@{self.experiment}"


@dataclass(frozen=True)
class Plan:
    definitions: Definitions
    variants: tuple[Variant, ...]
    models: dict[str, str]  # ablation -> model of its experiment at HEAD (the baseline's)

    def of(self, ablation: str) -> list[Variant]:
        return [v for v in self.variants if v.ablation == ablation]


def load_definitions(path: Path | str = DEFAULT_DEFINITIONS) -> Definitions:
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise AblationError(f"{path}: ablation definitions not found") from None
    except yaml.YAMLError as err:
        raise AblationError(f"{path}: not valid YAML: {err}") from None
    check_tree(data, path, AblationError)  # an alias that refers to itself, say
    return parse_definitions(data, path)


def parse_definitions(data: Any, path: Path | str = DEFAULT_DEFINITIONS) -> Definitions:
    if not isinstance(data, dict):
        raise AblationError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    try:
        return Definitions.model_validate(data)
    except ValidationError as err:
        raise AblationError("\n".join(f"{path}: {_loc(e['loc'])}: {_msg(e)}" for e in err.errors())) from None


def _loc(loc: tuple) -> str:
    return ".".join(str(p) for p in loc) or "<top level>"


def _msg(e: Mapping[str, Any]) -> str:
    if e["type"] == "extra_forbidden":
        return "unknown key"
    if e["type"] == "missing":
        return "required key is missing"
    msg = e["msg"].removeprefix("Value error, ")
    if "input" in e and e["type"] not in ("value_error",) and not isinstance(e["input"], dict):
        msg += f" (got {e['input']!r})"
    return msg


def parse_override(text: str) -> Override:
    m = _OVERRIDE.match(text.strip())
    if not m:
        raise ValueError(f"{text!r} is not a `-S` override (key=value, +key=value or ++key=value)")
    prefix, key, raw = m.groups()
    if not raw:
        raise ValueError(f"{text!r}: no value")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as err:
        raise ValueError(f"{text!r}: value is not valid YAML ({err})") from None
    return Override(prefix, key, raw, value)


def apply_overrides(params: dict, overrides: list[Override]) -> dict:
    """``params`` with the overrides applied, as ``dvc exp run -S`` would; errors name the key."""
    out = copy.deepcopy(params)
    for o in overrides:
        *parents, leaf = o.key.split(".")
        node: Any = out
        for i, part in enumerate(parents):
            if not isinstance(node, dict) or part not in node:
                raise ValueError(f"{o.arg}: params.yaml has no {'.'.join(parents[: i + 1])}")
            node = node[part]
        if not isinstance(node, dict):
            raise ValueError(f"{o.arg}: params.yaml's {'.'.join(parents)} is not a mapping")
        if o.prefix == "" and leaf not in node:
            raise ValueError(
                f"{o.arg}: params.yaml has no {o.key} (dvc exp run -S can only change an "
                f"existing key; write +{o.key}=… to add it)"
            )
        if o.prefix == "+" and leaf in node:
            raise ValueError(f"{o.arg}: params.yaml already has {o.key} (write {o.key}=… to change it)")
        node[leaf] = copy.deepcopy(o.value)
    return out


def build_plan(defs: Definitions, params_data: dict, params: Params, path: Path | str = DEFAULT_DEFINITIONS) -> Plan:
    """Check the definitions against params and expand them into variants (DVC experiments).

    Every problem is collected and raised together, each naming the ablation, variant and key.
    """
    problems: list[str] = []
    variants: list[Variant] = []
    models: dict[str, str] = {}
    for a_name, ab in defs.ablations.items():
        where = f"{path}: ablations.{a_name}"
        if not _NAME.match(a_name):
            problems.append(f"{where}: name must match {_NAME.pattern} (it names DVC experiments)")
        every = params.all_experiments()
        if ab.experiment not in every:
            known = ", ".join(sorted(every)) or "none"
            problems.append(
                f"{where}.experiment: no experiments.{ab.experiment} or two_stage_experiments."
                f"{ab.experiment} in params (known: {known})"
            )
            continue
        two_stage = ab.experiment in params.two_stage_experiments
        models[a_name] = every[ab.experiment].model
        exp_cfg = every[ab.experiment]
        for v_name, texts in ab.variants.items():
            vwhere = f"{where}.variants.{v_name}"
            if not _NAME.match(v_name) or v_name == BASELINE:
                problems.append(f"{vwhere}: name must match {_NAME.pattern} and not be {BASELINE!r}")
                continue
            try:
                overrides = [parse_override(t) for t in texts]
                if not overrides:
                    raise ValueError("no overrides (a variant is a params edit)")
                keys = [o.key for o in overrides]
                dup = sorted({k for k in keys if keys.count(k) > 1})
                if dup:
                    raise ValueError(f"sets {', '.join(dup)} twice")
                data = apply_overrides(params_data, overrides)
                if data == params_data:
                    raise ValueError("its overrides leave params.yaml unchanged")
                v_params = parse_params(data, Path("params.yaml"))
            except ValueError as err:
                problems.append(f"{vwhere}: {err}")
                continue
            except ParamsError as err:
                problems += [f"{vwhere}: with its overrides, {line}" for line in str(err).splitlines()]
                continue
            if ab.experiment not in v_params.all_experiments():
                problems.append(f"{vwhere}: removes the experiment {ab.experiment}")
                continue
            variants.append(
                Variant(
                    a_name,
                    v_name,
                    ab.experiment,
                    v_params.all_experiments()[ab.experiment].model,
                    tuple(overrides),
                    two_stage,
                )
            )
        names = set(ab.variants) | {BASELINE}
        for kind, conds in (("agree_if", ab.agree_if), ("also_show", ab.also_show)):
            for i, c in enumerate(conds):
                for n in [*c.of, *(c.over or [])]:
                    if n not in names:
                        problems.append(f"{where}.{kind}.{i}: {n!r} is not a variant ({', '.join(sorted(names))})")
                if c.metric in PAPER_AXES and not _paper_axis_table(exp_cfg.paper_table, exp_cfg.scene):
                    problems.append(
                        f"{where}.{kind}.{i}: {c.metric}: the paper gives no per-axis std "
                        f"for experiment {ab.experiment} ({exp_cfg.paper_table}, {exp_cfg.scene})"
                    )
    for p_name, plot in defs.plots.items():
        if not _NAME.match(p_name):
            problems.append(f"{path}: plots.{p_name}: name must match {_NAME.pattern} (it names a file)")
        for a_name, xs in plot.series.items():
            if a_name not in defs.ablations:
                problems.append(f"{path}: plots.{p_name}.series.{a_name}: no such ablation")
                continue
            names = set(defs.ablations[a_name].variants) | {BASELINE}
            for v in xs:
                if v not in names:
                    problems.append(f"{path}: plots.{p_name}.series.{a_name}.{v}: not a variant of {a_name}")
    if problems:
        raise AblationError("\n".join(problems))
    return Plan(defs, tuple(variants), models)


def _paper_axis_table(paper_table: str | None, scene: str) -> dict[str, tuple[float, float]] | None:
    from pipeline import paper

    table = paper.AXIS_TABLES.get(paper_table or "", {}).get(scene)
    return {a: (mean, std) for a, (mean, std) in table.items()} if table else None


def paper_axis_table(params: Params, experiment: str) -> dict[str, tuple[float, float]] | None:
    """The paper's (mean, std) per axis for an experiment (tables 2-4), or None (table 1, others)."""
    e = params.experiment(experiment)
    return _paper_axis_table(e.paper_table, e.scene)


def load_plan(
    definitions: Path | str = DEFAULT_DEFINITIONS, params_path: Path | str = "params.yaml"
) -> tuple[Plan, Params]:
    from pipeline.config import load_params

    params = load_params(params_path)
    params_data = yaml.safe_load(Path(params_path).read_text())
    return build_plan(load_definitions(definitions), params_data, params, definitions), params
