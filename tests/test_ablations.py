"""Ablations: definitions and their errors, the rules on synthetic metrics, the DVC plumbing
against a fake ``dvc``, and the table and plot writers. Nothing here runs an experiment."""

from __future__ import annotations

import copy

import pytest
import yaml
from conftest import ROOT, default_params_dict

from pipeline.ablations import command
from pipeline.ablations.definitions import (
    BASELINE,
    Condition,
    build_plan,
    load_definitions,
    parse_definitions,
    parse_override,
)
from pipeline.ablations.exps import (
    Dvc,
    collect,
    matches,
    parse_exp_show,
    parse_queue_status,
    round_robin,
    run_queue,
)
from pipeline.ablations.report import describe, render_markdown, write_plots
from pipeline.ablations.rules import Measurement, evaluate_condition, judge
from pipeline.config import parse_params
from pipeline.errors import AblationError
from pipeline.geometry import AXES

HEAD = "a" * 40


def _plan(ablations: dict, plots: dict | None = None):
    data = default_params_dict()
    defs = parse_definitions({"ablations": ablations, **({"plots": plots} if plots else {})})
    return build_plan(defs, data, parse_params(data))


def _ablation(**kw) -> dict:
    ab = {
        "section": "4.6",
        "claim": "more nodes help little",
        "experiment": "table3_valve",
        "variants": {"h10": ["models.valve_moments.hidden=[10]"]},
        "agree_if": [{"metric": "test_rms", "of": "h10", "over": "baseline", "at_least": 1.0}],
    }
    ab.update(kw)
    return ab


def _eval(
    stds: dict[str, float] | float = 1.0, converged: float = 1.0, t: float = 1.0, ratios: tuple[str, ...] = ("1",)
) -> dict:
    stds = stds if isinstance(stds, dict) else dict.fromkeys(AXES, stds)
    block = {
        "converged_fraction": converged,
        "trials": 100,
        "outcomes": {
            "converged": int(100 * converged),
            "extrapolated": 0,
            "max_moves": 0,
            "diverged": 100 - int(100 * converged),
        },
        "final_error": {a: {"mean": 0.0, "std": stds[a], "abs_mean": stds[a]} for a in AXES},
        "translation_error_mm": {"mean": t, "std": 0.1},
        "rotation_error_deg": {"mean": t / 10, "std": 0.01},
        "image_error_px": {"mean": 0.05, "std": 0.01},
        "movements": {"mean": 4.0, "std": 1.0},
    }
    return {"experiment": "x", "ratios": {r: copy.deepcopy(block) for r in ratios}}


def _m(stds=1.0, test_rms=0.1, **kw) -> Measurement:
    return Measurement(evaluate=_eval(stds, **kw), train={"test_rms_normalised": test_rms})


# ------------------------------------------------------------------------------ definitions


def test_the_projects_definitions_are_valid_against_params():
    defs = load_definitions(ROOT / "ablations.yaml")
    data = yaml.safe_load((ROOT / "params.yaml").read_text())
    plan = build_plan(defs, data, parse_params(data))
    names = [v.exp_name for v in plan.variants]
    assert len(names) == len(set(names)) >= 20
    assert "hidden_valve-h10" in names and "training_set_cylinder_head-n10000" in names
    assert set(defs.plots) == {"training_set", "hidden_units", "occlusion"}
    assert "occlusion_table4-occ30" in names  # a two-stage experiment


def test_override_syntax():
    o = parse_override("models.valve_moments.hidden=[10, 20]")
    assert (o.prefix, o.key, o.value, o.arg) == (
        "",
        "models.valve_moments.hidden",
        [10, 20],
        "models.valve_moments.hidden=[10, 20]",
    )
    assert parse_override("+models.m.train_samples=500").prefix == "+"
    assert parse_override("scenes.points4.planar=true").value is True
    with pytest.raises(ValueError, match="not a `-S` override"):
        parse_override("hidden 10")


@pytest.mark.parametrize(
    "ablation, message",
    [
        (_ablation(claimm="x"), "ablations.a.claimm: unknown key"),
        (
            _ablation(agree_if=[{"metric": "test_rms", "of": "h10", "over": "baseline"}]),
            "agree_if: needs at least one condition with at_least or at_most",
        ),
        (_ablation(agree_if=[{"metric": "axis_std", "of": "h10", "at_most": 1}]), "is per axis"),
        (_ablation(agree_if=[{"metric": "speed", "of": "h10", "at_most": 1}]), "ablations.a.agree_if.0.metric"),
    ],
)
def test_schema_errors_name_the_key(ablation, message):
    with pytest.raises(AblationError, match=message):
        parse_definitions({"ablations": {"a": ablation}}, "abl.yaml")


@pytest.mark.parametrize(
    "ablation, message",
    [
        (
            _ablation(variants={"h10": ["models.valve_moments.hiddn=[10]"]}),
            r"ablations.a.variants.h10: models.valve_moments.hiddn=\[10\]: "
            r"params.yaml has no models.valve_moments.hiddn",
        ),
        (_ablation(variants={"n5": ["+models.valve_moments.hidden=[10]"]}), "already has models.valve_moments.hidden"),
        (
            _ablation(variants={"g": ["+experiments.table3_valve.servo.gain=5"]}),
            r"variants.g: with its overrides, params.yaml: experiments.table3_valve.servo.gain: Input should be less",
        ),
        (
            _ablation(variants={"d": ["models.valve_moments.descriptor=moments_hi"] * 2}),
            "sets models.valve_moments.descriptor twice",
        ),
        (_ablation(variants={"same": ["models.valve_moments.hidden=[30]"]}), "leave params.yaml unchanged"),
        (_ablation(variants={"Bad-Name": ["models.valve_moments.hidden=[10]"]}), "name must match"),
        (_ablation(experiment="table9"), "ablations.a.experiment: no experiments.table9"),
        (
            _ablation(agree_if=[{"metric": "test_rms", "of": "h11", "over": "baseline", "at_least": 1}]),
            "agree_if.0: 'h11' is not a variant",
        ),
        (
            _ablation(
                experiment="table1",
                variants={"p": ["scenes.points4.planar=true"]},
                agree_if=[{"metric": "paper_ratio", "of": "p", "at_most": 1}],
            ),
            "the paper gives no per-axis std",
        ),
    ],
)
def test_plan_errors_name_ablation_variant_and_key(ablation, message):
    with pytest.raises(AblationError, match=message):
        _plan({"a": ablation})


def test_a_reference_has_figures_and_no_verdict():
    ref = {
        "section": "–",
        "experiment": "table3_valve",
        "why": "retrained",
        "variants": {"s1": ["models.valve_moments.seed=101"]},
        "also_show": [{"metric": "test_rms", "of": "s1", "over": "baseline"}],
    }
    plan = _plan({"r": ref})
    ab = plan.definitions.ablations["r"]
    assert ab.is_reference
    v = judge(ab, {BASELINE: _m(test_rms=0.1), "s1": _m(test_rms=0.12)})
    assert v.verdict == "reference" and v.shown[0].pairs[0].value == pytest.approx(1.2)
    md = render_markdown(plan, {"r": {BASELINE: _m(), "s1": _m()}}, {"r": v}, HEAD, {"table3_valve": "valve"})
    assert "0 agree, 0 disagree; `r` are references, not claims" in md
    assert next(s for s in md.splitlines() if s.startswith("| `r`")).endswith("| – |")
    with pytest.raises(AblationError, match="a reference \\(no claim\\) has no verdict"):
        _plan({"r": {**ref, "agree_if": [{"metric": "test_rms", "of": "s1", "at_most": 1}]}})
    with pytest.raises(AblationError, match="needs also_show and why"):
        _plan({"r": {**ref, "why": None}})


def test_plot_must_name_variants():
    with pytest.raises(AblationError, match="plots.p.series.a.h99: not a variant of a"):
        _plan({"a": _ablation()}, {"p": {"title": "t", "x_label": "x", "series": {"a": {"h99": 1}}}})


def test_variant_knows_its_model_and_target():
    plan = _plan({"a": _ablation(variants={"h10": ["models.valve_moments.hidden=[10]"]})})
    (v,) = plan.variants
    assert (v.exp_name, v.target, v.model) == ("a-h10", "evaluate@table3_valve", "valve_moments")


def test_a_two_stage_experiment_is_reproduced_by_its_own_stage():
    plan = _plan(
        {
            "a": _ablation(
                experiment="table4",
                variants={"n8": ["sensor.noise_std_grey=8.0"]},
                agree_if=[{"metric": "converged", "of": "n8", "at_least": 0.9}],
            )
        }
    )
    (v,) = plan.variants
    assert (v.target, v.model) == ("evaluate_two_stage@table4", "cylinder_head_moments")
    with pytest.raises(AblationError, match="no experiments.table9 or two_stage_experiments.table9"):
        _plan({"a": _ablation(experiment="table9")})


# ------------------------------------------------------------------------------ rules


def test_over_at_ratio_compares_a_far_start_with_the_near_baseline():
    far = Measurement(evaluate=_eval(ratios=("1", "2")), train=None)
    far.evaluate["ratios"]["2"]["translation_norm_mm"] = {"rms": 3.0}
    base = Measurement(evaluate=_eval(), train=None)
    base.evaluate["ratios"]["1"]["translation_norm_mm"] = {"rms": 1.0}
    c = Condition(metric="final_t_mm", of=["w"], over=[BASELINE], at_ratio=2, over_at_ratio=1, at_most=2.0)
    (pair,) = evaluate_condition(c, {"w": far, BASELINE: base}).pairs
    assert pair.value == pytest.approx(3.0) and pair.holds is False
    with pytest.raises(ValueError, match="over_at_ratio: only with `over`"):
        Condition(metric="converged", of=["w"], over_at_ratio=1, at_least=0.5)


def test_converged_of_those_that_started_and_no_start():
    m = Measurement(evaluate=_eval(converged=0.6), train=None)
    m.evaluate["ratios"]["1"].update(converged_fraction_of_started=0.75, arrived_fraction=0.55)
    m.evaluate["ratios"]["1"]["outcomes"]["no_start"] = 20
    got = {
        k: evaluate_condition(Condition(metric=k, of=["v"]), {"v": m}).pairs[0].value
        for k in ("converged", "arrived", "converged_started", "no_start")
    }
    assert got == {"converged": 0.6, "arrived": 0.55, "converged_started": 0.75, "no_start": 0.2}
    # metrics from before ground truth was kept: not measured, not a guess
    del m.evaluate["ratios"]["1"]["arrived_fraction"]
    assert evaluate_condition(Condition(metric="arrived", of=["v"]), {"v": m}).pairs[0].value is None


def test_ratio_rule_agrees_and_disagrees_from_the_figures():
    ab = parse_definitions({"ablations": {"a": _ablation()}}).ablations["a"]
    assert judge(ab, {BASELINE: _m(test_rms=0.10), "h10": _m(test_rms=0.12)}).verdict == "agree"
    assert judge(ab, {BASELINE: _m(test_rms=0.10), "h10": _m(test_rms=0.09)}).verdict == "disagree"
    assert judge(ab, {BASELINE: _m(test_rms=0.10), "h10": None}).verdict == "not measured"


def test_per_axis_ratios_reduce_by_mean_min_max():
    base = _m({"tx": 1, "ty": 1, "tz": 1, "rx": 1, "ry": 1, "rz": 1})
    var = _m({"tx": 0.5, "ty": 1, "tz": 1, "rx": 1, "ry": 1, "rz": 2.5})
    res = {BASELINE: base, "v": var}
    for axes, expected in (("mean", 7.0 / 6), ("min", 0.5), ("max", 2.5)):
        c = Condition(metric="axis_std", of=["v"], over=[BASELINE], axes=axes, at_most=1.0)
        (pair,) = evaluate_condition(c, res).pairs
        assert pair.value == pytest.approx(expected)
        assert pair.holds == (expected <= 1.0)


def test_every_pair_must_hold_and_absolute_bounds():
    res = {BASELINE: _m(t=1.0), "a": _m(t=1.1), "b": _m(t=0.5)}
    c = Condition(metric="translation_mm", of=[BASELINE], over=["a", "b"], at_most=1.15)
    r = evaluate_condition(c, res)
    assert [p.holds for p in r.pairs] == [True, False] and r.holds is False
    conv = Condition(metric="converged", of=["a"], at_least=0.95)
    assert evaluate_condition(conv, {"a": _m(converged=0.96)}).holds is True
    assert evaluate_condition(conv, {"a": _m(converged=0.90)}).holds is False


def test_at_ratio_and_paper_ratio():
    far = _m(converged=0.9, ratios=("2", "3"))
    c = Condition(metric="converged", of=["f"], at_ratio=3, at_least=0.95)
    assert c.at_ratio == "3" and evaluate_condition(c, {"f": far}).holds is False
    paper = dict.fromkeys(AXES, (0.0, 2.0))  # the paper's (mean, std) per axis
    pr = Condition(metric="paper_ratio", of=["v"], at_most=1.0)
    assert evaluate_condition(pr, {"v": _m({**dict.fromkeys(AXES, 1.0), "rz": 2.2})}, paper).pairs[
        0
    ].value == pytest.approx(1.1)


def test_paper_rms_counts_both_offsets_and_reduces_over_axes():
    # ours: RMS per axis; the paper's RMS is √(mean² + std²) of its table: (3, 4) → 5
    m = _m()
    for a, rms in zip(AXES, (1.0, 2.0, 3.0, 4.0, 5.0, 10.0)):
        m.evaluate["ratios"]["1"]["final_error"][a]["rms"] = rms
    paper = dict.fromkeys(AXES, (3.0, 4.0))
    for axes, expected in (("max", 2.0), ("min", 0.2), ("median", 0.8), ("mean", 25.0 / 30)):
        c = Condition(metric="paper_rms", of=["v"], axes=axes, at_most=0.75)
        (pair,) = evaluate_condition(c, {"v": m}, paper).pairs
        assert pair.value == pytest.approx(expected) and pair.holds == (expected <= 0.75)
    c = Condition(metric="paper_rms", of=["v"], axes="max")
    assert evaluate_condition(c, {"v": m}, None).pairs[0].value is None  # no paper table: not measured
    assert "(worst axis)" in describe(c)
    with pytest.raises(ValueError, match="no `over`"):
        Condition(metric="paper_rms", of=["v"], over=[BASELINE])


def test_no_converged_trial_is_not_measured():
    m = _m()
    for a in AXES:
        m.evaluate["ratios"]["1"]["final_error"][a]["std"] = None
    c = Condition(metric="axis_std", of=["v"], over=[BASELINE], at_most=1.0)
    assert evaluate_condition(c, {BASELINE: _m(), "v": m}).holds is None


# ------------------------------------------------------------------------------ DVC plumbing


def _exp_show(exps: dict[str, tuple[str, dict, dict]], base_metrics: dict) -> list[dict]:
    """A ``dvc exp show --json`` answer: exps name -> (state, params, metrics)."""

    def data(params, metrics):
        return {"params": {"params.yaml": {"data": params}}, "metrics": {k: {"data": v} for k, v in metrics.items()}}

    return [
        {"rev": "workspace", "name": None, "data": data({}, base_metrics), "error": None, "experiments": None},
        {
            "rev": HEAD,
            "name": "main",
            "data": data({}, base_metrics),
            "error": None,
            "experiments": [
                {
                    "name": n,
                    "executor": {"state": st, "local": {"log": None}},
                    "revs": [
                        {
                            "rev": n,
                            "name": n,
                            "data": data(p, m),
                            "error": {"msg": "Experiment run failed"} if st == "failed" else None,
                        }
                    ],
                }
                for n, (st, p, m) in exps.items()
            ],
        },
    ]


def _metrics(m: Measurement, exp: str = "table3_valve", model: str = "valve_moments") -> dict:
    return {f"data/metrics/evaluate/{exp}.json": m.evaluate, f"data/metrics/train/{model}.json": m.train}


def test_collect_reads_experiments_and_baseline_from_exp_show():
    plan = _plan(
        {
            "a": _ablation(
                variants={"h10": ["models.valve_moments.hidden=[10]"], "h20": ["models.valve_moments.hidden=[20]"]}
            )
        }
    )
    params10 = {"models": {"valve_moments": {"hidden": [10]}}}
    shown = parse_exp_show(
        _exp_show(
            {
                "a-h10": ("success", params10, _metrics(_m(test_rms=0.2))),
                "a-h20": ("failed", {"models": {"valve_moments": {"hidden": [20]}}}, {}),
            },
            _metrics(_m(test_rms=0.1)),
        ),
        HEAD,
    )
    results, failed = collect(plan, shown)
    assert results["a"][BASELINE].train == {"test_rms_normalised": 0.1}
    assert results["a"]["h10"].train == {"test_rms_normalised": 0.2}
    assert results["a"]["h20"] is None and [v.exp_name for v in failed] == ["a-h20"]
    h10 = plan.variants[0]
    assert matches(shown.exps["a-h10"], h10)
    other = parse_exp_show(
        _exp_show({"a-h10": ("success", {"models": {"valve_moments": {"hidden": [11]}}}, {})}, {}), HEAD
    )
    assert not matches(other.exps["a-h10"], h10)  # ablations.yaml changed since it ran
    with pytest.raises(AblationError, match="no entry for HEAD"):
        parse_exp_show(_exp_show({}, {}), "b" * 40)


def test_queue_status_parsing_and_round_robin():
    rows, workers = parse_queue_status(
        "Task     Name      Created    Status\n7563a36  a-h10  06:13 AM   Success\n"
        "fcc8b5c  a-h20  06:13 AM   Running\n8b6bfab           06:22 AM   Queued\n\nWorker status: 1 active, 0 idle\n"
    )
    assert rows == [("7563a36", "a-h10", "Success"), ("fcc8b5c", "a-h20", "Running"), ("8b6bfab", "06:22", "Queued")]
    assert workers == 1
    plan = _plan(
        {
            "a": _ablation(
                variants={"h10": ["models.valve_moments.hidden=[10]"], "h20": ["models.valve_moments.hidden=[20]"]}
            ),
            "b": _ablation(
                variants={"h40": ["models.valve_moments.hidden=[40]"]},
                agree_if=[{"metric": "test_rms", "of": "h40", "at_most": 1}],
            ),
        }
    )
    assert [v.exp_name for v in round_robin(list(plan.variants))] == ["a-h10", "b-h40", "a-h20"]


class FakeDvc(Dvc):
    """Records the commands; the queue runs each experiment after two polls."""

    def __init__(self, stored: dict | None = None, dirty: list[str] | None = None):
        self.calls: list[tuple] = []
        self.stored = stored or {}
        self._dirty = dirty or []
        self.queued: list[str] = []
        self.polls = 0

    def head(self, rev="HEAD"):
        return HEAD

    def dirty(self, sources=()):
        return self._dirty

    def repro(self, targets=()):
        self.calls.append(("repro", *targets))

    def exp_show(self, rev=None):
        return _exp_show(self.stored, _metrics(_m(test_rms=0.1)))

    def cache_dir(self):
        return None  # the synthetic exp show holds the statistics as metrics

    def remove(self, names):
        self.calls.append(("remove", *names))

    def queue(self, v):
        self.calls.append(("queue", v.exp_name, *[o.arg for o in v.overrides], v.target))
        self.queued.append(v.exp_name)

    def start(self, jobs):
        self.calls.append(("start", jobs))

    def status(self):
        self.polls += 1
        st = "Queued" if self.polls < 3 else "Success"
        return [(f"t{i}", n, st) for i, n in enumerate(self.queued)], 1


def test_run_queue_reuses_stored_runs_missing_and_waits():
    plan = _plan(
        {
            "a": _ablation(
                variants={"h10": ["models.valve_moments.hidden=[10]"], "h20": ["models.valve_moments.hidden=[20]"]}
            )
        }
    )
    dvc = FakeDvc(
        stored={
            "a-h10": ("success", {"models": {"valve_moments": {"hidden": [10]}}}, {}),
            "a-h20": ("failed", {"models": {"valve_moments": {"hidden": [20]}}}, {}),
        }
    )
    lines: list[str] = []
    run_queue(plan, dvc, jobs=2, rerun=False, echo=lines.append, poll_s=0)
    assert dvc.calls == [
        ("repro", "evaluate@table3_valve"),
        ("remove", "a-h20"),
        ("queue", "a-h20", "models.valve_moments.hidden=[20]", "evaluate@table3_valve"),
        ("start", 2),
    ]
    assert any("1 already stored, 1 to run" in s for s in lines)
    assert any("1/1 done" in s for s in lines) and lines[-1].startswith("ablations: queue finished")


def test_run_queue_refuses_uncommitted_sources():
    plan = _plan({"a": _ablation()})
    with pytest.raises(AblationError, match="uncommitted changes in params.yaml"):
        run_queue(plan, FakeDvc(dirty=["params.yaml"]), 1, False, print, poll_s=0)


# ------------------------------------------------------------------------------ writers


def _synthetic():
    ablations = {
        "hid": _ablation(
            variants={"h10": ["models.valve_moments.hidden=[10]"], "h20": ["models.valve_moments.hidden=[20]"]},
            also_show=[{"metric": "axis_std", "of": ["h10", "h20"], "over": "baseline"}],
        ),
        "far": _ablation(
            variants={"f": ["experiments.table3_valve.ratios=[3]"]},
            agree_if=[{"metric": "converged", "of": "f", "at_ratio": 3, "at_least": 0.95}],
        ),
    }
    plots = {
        "hidden_units": {
            "title": "Final error against hidden units",
            "x_label": "hidden units",
            "series": {"hid": {"h10": 10, "h20": 20, "baseline": 30}},
        }
    }
    plan = _plan(ablations, plots)
    results = {
        "hid": {BASELINE: _m(1.0, 0.10), "h10": _m(1.5, 0.13), "h20": _m(1.2, 0.11)},
        "far": {BASELINE: _m(), "f": _m(converged=0.8, ratios=("3",))},
    }
    return plan, results


def test_markdown_states_claim_figure_and_verdict():
    plan, results = _synthetic()
    verdicts = {a: judge(ab, results[a]) for a, ab in plan.definitions.ablations.items()}
    assert verdicts["hid"].verdict == "agree" and verdicts["far"].verdict == "disagree"
    md = render_markdown(plan, results, verdicts, HEAD, {"table3_valve": "valve"})
    assert "1 agree, 1 disagree." in md
    summary = next(line for line in md.splitlines() if line.startswith("| `hid`"))
    assert "more nodes help little" in summary and "test RMS h10 / baseline: 1.30 (≥ 1 ✓)" in summary
    assert "std h10 / baseline: 1.50" in summary and summary.endswith("| **agree** |")
    far = next(line for line in md.splitlines() if line.startswith("| `far`"))
    assert "converged f at ×3: 80% (≥ 0.95 ✗)" in far and far.endswith("| **disagree** |")
    assert "| `h10` | `models.valve_moments.hidden=[10]` | 1.50 | 1.50 | 1.50 | 1.500 |" in md
    assert "| `f` (start range ×3) |" in md
    assert describe(plan.definitions.ablations["far"].agree_if[0]) == "converged f, start range ×3 ≥ 0.95"


def test_plots_are_written(tmp_path):
    plan, results = _synthetic()
    (out,) = write_plots(plan, results, {"table3_valve": "valve"}, tmp_path)
    assert out.name == "ablations_hidden_units.png"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_robustness_plot_takes_its_x_from_the_occluded_fraction(tmp_path):
    from pipeline.ablations.report import _series_points

    ab = _ablation(
        variants={"occ20": ["experiments.table3_valve.perturbation=occluded"]},
        agree_if=[{"metric": "converged", "of": "occ20", "at_least": 0.9}],
    )
    plot = {
        "title": "t",
        "x_label": "x",
        "panels": ["final_t_mm", "converged"],
        "x_from": "occluded_fraction",
        "series": {"a": {"baseline": 0.0, "occ20": 0.2}},
    }
    plan = _plan({"a": ab}, {"occ": plot})
    occ = Measurement(
        evaluate={**_eval(converged=0.5), "perturbation": {"name": "occluded", "occluded_fraction": 0.21}}, train=None
    )
    for m in (occ,):
        m.evaluate["ratios"]["1"].update(translation_norm_mm={"rms": 2.0}, converged_fraction_of_started=0.8)
    base = Measurement(evaluate=_eval(), train=None)
    base.evaluate["ratios"]["1"].update(translation_norm_mm={"rms": 1.0})
    results = {"a": {BASELINE: base, "occ20": occ}}
    pts = _series_points(plan.definitions.plots["occ"], {"baseline": 0.0, "occ20": 0.2}, results["a"])
    assert pts == [
        (0.0, {"final_t_mm": 1.0, "converged": (1.0, 1.0, None)}),
        (0.21, {"final_t_mm": 2.0, "converged": (0.5, 0.8, None)}),
    ]
    (out,) = write_plots(plan, results, {"table3_valve": "valve"}, tmp_path)
    assert out.name == "ablations_occ.png"
    results["a"]["occ20"] = None  # a point missing: the plot is not drawn over the old one
    assert write_plots(plan, results, {"table3_valve": "valve"}, tmp_path / "none") == []


def test_report_writes_then_fails_on_unmeasured_variants(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    plan, _ = _synthetic()
    stored = {"hid-h10": ("success", {"models": {"valve_moments": {"hidden": [10]}}}, _metrics(_m(1.5, 0.13)))}
    params = parse_params(default_params_dict())
    with pytest.raises(AblationError, match="2 variant\\(s\\) not measured:\nhid-h20 .*no experiment stored"):
        command.report(echo=lambda s: None, dvc=FakeDvc(stored), plan_params=(plan, params), images_dir=tmp_path)
    text = (tmp_path / "data/tables/ablations.md").read_text()
    # a plot with points missing is not drawn: a committed image is never replaced by an emptier one
    assert "not measured" in text and not (tmp_path / "ablations_hidden_units.png").exists()
