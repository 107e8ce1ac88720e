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
) -> list[Path]:
    """``dvc repro``, queue every variant not yet stored for HEAD, run the queue, report."""
    plan, params = load_plan(definitions, PARAMS)
    keep = _only(plan, only)
    dvc = dvc or Dvc()
    run_queue(plan, dvc, jobs, rerun, echo, keep)
    return report(definitions, echo, dvc, expected=keep, plan_params=(plan, params))


def report(
    definitions: Path = DEFAULT_DEFINITIONS,
    echo: Echo = print,
    dvc: Dvc | None = None,
    expected: set[str] | None = None,
    plan_params: tuple[Plan, Params] | None = None,
    images_dir: Path = IMAGES_DIR,
    rev: str | None = None,
) -> list[Path]:
    """Write ``data/tables/ablations.md`` and the plots from the experiments stored for HEAD
    (or for the baseline commit ``rev``: experiments belong to the commit they ran from).

    Variants without a successful experiment are "not measured"; if any of the ``expected``
    ablations (default: all) has one, the command fails after writing, naming them with the end
    of their logs.
    """
    plan, params = plan_params or load_plan(definitions, PARAMS)
    dvc = dvc or Dvc()
    head = dvc.head(rev or "HEAD")
    shown = parse_exp_show(dvc.exp_show(head if rev else None), head, dvc.cache_dir())
    results, failed = collect(plan, shown)
    missing_base = sorted(
        {
            ab.experiment
            for a, ab in plan.definitions.ablations.items()
            if (m := results[a][BASELINE]) is None or m.evaluate is None
        }
    )
    if missing_base:
        raise AblationError(
            f"commit {head[:7]} has no readable metrics for {', '.join(missing_base)} in "
            "the cache: run `dvc repro` first (or `python -m pipeline ablations run`)"
        )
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
        )
    written = [out, *plots]
    for p in written:
        echo(f"wrote {p}")
    for a, v in verdicts.items():
        echo(f"  {a}: {v.verdict}")
    problems = [v for v in failed if expected is None or v.ablation in expected]
    if problems:
        raise AblationError(f"{len(problems)} variant(s) not measured:\n" + failure_report(problems, shown))
    return written
