"""The two commands: ``ablations run`` (queue, run, then report) and ``ablations report``."""

from __future__ import annotations

from pathlib import Path

from pipeline import images, paths
from pipeline.ablations.definitions import BASELINE, DEFAULT_DEFINITIONS, Plan, load_plan, paper_axis_table
from pipeline.ablations.exps import Dvc, Echo, collect, failure_report, parse_exp_show, run_queue
from pipeline.ablations.report import IMAGES_DIR, render_markdown, write_markdown, write_plots
from pipeline.ablations.rules import judge
from pipeline.config import Params
from pipeline.errors import AblationError

PARAMS = Path("params.yaml")  # DVC's params file: the experiments can only edit this one


def _only(plan: Plan, only: list[str] | None) -> set[str] | None:
    if not only:
        return None
    unknown = [a for a in only if a not in plan.definitions.ablations]
    if unknown:
        raise AblationError(
            f"--only: no ablation {', '.join(unknown)} (known: {', '.join(plan.definitions.ablations)})"
        )
    return set(only)


def dry_run(definitions: Path = DEFAULT_DEFINITIONS, only: list[str] | None = None, echo: Echo = print) -> None:
    """Print the ``dvc exp run --queue`` command of every variant; run nothing."""
    plan, _ = load_plan(definitions, PARAMS)
    keep = _only(plan, only)
    for v in plan.variants:
        if keep is None or v.ablation in keep:
            echo(
                f"dvc exp run --queue -n {v.exp_name} "
                + " ".join(f"-S '{o.arg}'" for o in v.overrides)
                + f" {v.target}"
            )


def run(
    definitions: Path = DEFAULT_DEFINITIONS,
    jobs: int = 1,
    rerun: bool = False,
    only: list[str] | None = None,
    echo: Echo = print,
    dvc: Dvc | None = None,
    scheduler: str | None = None,
    remote: str | None = None,
    repo: str | None = None,
) -> list[Path]:
    """Run every variant not yet stored for HEAD, then report: through DVC's local queue
    (``dvc repro``, then ``dvc queue start -j jobs``), or with ``scheduler`` (``local[:N]`` or a
    Dask scheduler's address) as Dask tasks sharing stage outputs through the DVC ``remote``
    (pipeline/ablations/cluster.py)."""
    plan, params = load_plan(definitions, PARAMS)
    keep = _only(plan, only)
    dvc = dvc or Dvc()
    if scheduler is None:
        run_queue(plan, dvc, jobs, rerun, echo, keep)
        return report(definitions, echo, dvc, expected=keep, plan_params=(plan, params), after_repro=True)
    from pipeline.ablations import cluster

    swept = cluster.run_sweep(plan, dvc, scheduler, rerun=rerun, echo=echo, only=keep, remote=remote, repo=repo)
    return report(
        definitions,
        echo,
        dvc,
        expected=keep,
        plan_params=(plan, params),
        baseline_metrics=swept.baseline_metrics,
        logs=swept.logs,
    )


def _missing_baselines(plan: Plan, results: dict, expected: set[str] | None) -> list[str]:
    """The experiments of the ``expected`` ablations (default: all) without baseline metrics."""
    return sorted(
        {
            ab.experiment
            for a, ab in plan.definitions.ablations.items()
            if (expected is None or a in expected) and ((m := results[a][BASELINE]) is None or m.evaluate is None)
        }
    )


def report(
    definitions: Path = DEFAULT_DEFINITIONS,
    echo: Echo = print,
    dvc: Dvc | None = None,
    expected: set[str] | None = None,
    plan_params: tuple[Plan, Params] | None = None,
    images_dir: Path = IMAGES_DIR,
    rev: str | None = None,
    baseline_metrics: dict[str, dict | None] | None = None,
    logs: dict[str, str] | None = None,
    after_repro: bool = False,
) -> list[Path]:
    """Write ``data/tables/ablations.md`` and the plots from the experiments stored for HEAD
    (or for the baseline commit ``rev``: experiments belong to the commit they ran from).

    The baseline is ``baseline_metrics`` (a Dask sweep's own baseline run), over the
    workspace's own metrics at HEAD with its sources unchanged (its ``dvc repro``: on another
    CPU or library build its bytes differ from the commit's ``dvc.lock``, and so would the
    variants'), over the commit's. Variants without a successful experiment are "not measured"; if any of
    the ``expected`` ablations (default: all) has one, the command fails after writing, naming
    them with the end of their logs (``logs``: a Dask sweep's, by experiment).
    """
    plan, params = plan_params or load_plan(definitions, PARAMS)
    dvc = dvc or Dvc()
    head = dvc.head(rev or "HEAD")
    shown = parse_exp_show(dvc.exp_show(head if rev else None), head, dvc.cache_dir())
    base = dict(shown.baseline_metrics)  # the commit's, where this cache has them
    if rev is None and shown.workspace_metrics is not None and not dvc.dirty():
        base.update({p: m for p, m in shown.workspace_metrics.items() if m is not None})  # made here
    if baseline_metrics is not None:
        base.update({p: m for p, m in baseline_metrics.items() if m is not None})  # this sweep's
    shown = shown.with_baseline(base)
    results, failed = collect(plan, shown)
    missing_base = _missing_baselines(plan, results, expected)
    if missing_base:
        where = "this sweep's baseline run" if baseline_metrics is not None else f"commit {head[:7]} or this workspace"
        todo = (
            "its `dvc repro` ended, yet they are not in the DVC cache: see `dvc status`"
            if after_repro or baseline_metrics is not None
            else "run `dvc repro` (it makes them), then this command again"
        )
        raise AblationError(f"no readable metrics for {', '.join(missing_base)} in {where}: {todo}")
    verdicts = {
        a: judge(ab, results[a], paper_axis_table(params, ab.experiment))
        for a, ab in plan.definitions.ablations.items()
    }
    scenes = {e: params.experiment(e).scene for e in {ab.experiment for ab in plan.definitions.ablations.values()}}
    out = write_markdown(paths.table("ablations"), render_markdown(plan, results, verdicts, head, scenes))
    plots = write_plots(plan, results, scenes, images_dir)
    for plot_path in plots:
        name = plot_path.stem.removeprefix("ablations_")
        compared = {plan.definitions.ablations[a].experiment for a in plan.definitions.plots[name].series}
        stages = sorted(
            f"{'evaluate_two_stage' if e in params.two_stage_experiments else 'evaluate'}@{e}" for e in compared
        )
        images.record(
            plot_path,
            "python -m pipeline ablations run",
            stages,
            [str(definitions), "pipeline/ablations/report.py"],
            manifest=Path(images_dir) / "manifest.json",
            basis=images.INPUTS,  # the variants ran the stages' code: a code change reruns them
        )
    written = [out, *plots]
    for p in written:
        echo(f"wrote {p}")
    for a, v in verdicts.items():
        echo(f"  {a}: {v.verdict}")
    problems = [v for v in failed if expected is None or v.ablation in expected]
    if problems:
        raise AblationError(f"{len(problems)} variant(s) not measured:\n" + failure_report(problems, shown, logs=logs))
    return written
