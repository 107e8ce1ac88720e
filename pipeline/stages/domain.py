"""domain: the convergence domain of each controller (``convergence_domains.<name>``).

The paper's central claim against analytic servoing is where its method converges *from*.
This stage runs each listed experiment's trials again — its own models, servo settings,
robot and sensor, the evaluate stage's loop (:mod:`pipeline.runner`) — from the same start
poses for every controller: ``trials`` starts at each of ``ratios`` × the training ranges,
drawn from the entry's ``seed``, and every controller's last stage allowed the same number
of moves, the largest of ``budgets``. The figures are given at each budget and at
convergence (:func:`pipeline.metrics.stopped_at`: one run, replayed as if each trial had
stopped there). Writes ``data/metrics/domain/<name>.json``::

    {"name", "scene", "ratios": [...], "trials", "seed", "budgets": [...], "best",
     "experiments": {<experiment>: {"positioner": "points" | "ibvs" | "moments → correlation" …,
                                    "peer": true when a single analytic law,
                                    "ratios": {<ratio>: {<figures at the largest budget>,
                                        "budgets": {<budget> | "convergence": {
                                            "trials", "started", "converged_fraction",
                                            "converged_fraction_of_started", "arrived_fraction",
                                            "gate", "outcomes", "T_rms_mm", "R_rms_deg",
                                            "rms": {tx…rz}, "moves"}}}}}}}

``python -m pipeline figures`` draws it (docs/images/convergence_domain_<name>.png). The
trials are not recorded to Rerun: each is one of its experiment's trials at another ratio,
which ``evaluate`` records (a params edit of the experiment's ``ratios`` replays one).
"""

from __future__ import annotations

from typing import Any

import polars as pl
from tqdm import tqdm

from pipeline import paths, runner
from pipeline.config import Params
from pipeline.controllers import stage_label
from pipeline.errors import ParamsError
from pipeline.geometry import AXES
from pipeline.io import Outputs, outputs
from pipeline.metrics import stopped_at, summarise_trials
from pipeline.parallel import default_workers
from pipeline.stages.setups import experiment_setup
from pipeline.trials import ratio_key


def _with_starts(
    params: Params, experiment: str, ratios: list[float], trials: int, seed: int, max_moves: int | None = None
) -> Params:
    """``params`` with the experiment's trials replaced by the domain's (and its last stage's
    ``max_moves`` by ``max_moves``)."""
    exp = params.experiment(experiment)
    update: dict[str, Any] = {"ratios": list(ratios), "trials": trials, "seed": seed}
    if max_moves is not None:
        last = "fine_servo" if experiment in params.two_stage_experiments else "servo"
        update[last] = getattr(exp, last).model_copy(update={"max_moves": max_moves})
    exp = exp.model_copy(update=update)
    if experiment in params.two_stage_experiments:
        return params.replace(two_stage_experiments={**params.two_stage_experiments, experiment: exp})
    return params.replace(experiments={**params.experiments, experiment: exp})


def _figures(stats: dict[str, Any]) -> dict[str, Any]:
    return {
        "trials": stats["trials"],
        "started": stats["started"],
        "converged_fraction": stats["converged_fraction"],
        "converged_fraction_of_started": stats["converged_fraction_of_started"],
        "arrived_fraction": stats["arrived_fraction"],
        "gate": stats["gate"],
        "outcomes": stats["outcomes"],
        "T_rms_mm": stats["translation_norm_mm"]["rms"],
        "R_rms_deg": stats["rotation_angle_deg"]["rms"],
        "rms": {a: stats["final_error"][a]["rms"] for a in AXES},
        "moves": stats["movements"]["mean"],
    }


def budget_figures(table: pl.DataFrame, budgets: list[int]) -> dict[str, Any]:
    """The figures of one ratio's trials (run to the largest budget): at the largest budget,
    and under ``budgets`` at each budget and at convergence."""
    out = {}
    for budget in budgets:
        stopped = stopped_at(table, budget)
        assert stopped is not None  # every last stage was allowed max(budgets) moves
        out[str(budget)] = _figures(summarise_trials(stopped))
    converged = stopped_at(table, max(budgets), at_convergence=True)
    assert converged is not None  # as at max(budgets): stopping earlier needs no move beyond it
    out["convergence"] = _figures(summarise_trials(converged))
    return {**out[str(max(budgets))], "budgets": out}


def domain(
    params: Params, name: str, progress: bool = True, workers: int | None = None, out: Outputs | None = None
) -> dict[str, Any]:
    """Run ``convergence_domains.<name>``; its JSON goes into ``out`` (a caller's transaction) or on its own."""
    cfg = params.convergence_domain(name)
    result: dict[str, Any] = {
        "name": name,
        "scene": params.experiment(cfg.experiments[0]).scene,
        "ratios": [float(r) for r in cfg.ratios],
        "trials": cfg.trials,
        "seed": cfg.seed,
        "budgets": list(cfg.budgets),
        "best": cfg.best,
        "experiments": {},
    }
    ranges = None
    with tqdm(
        total=len(cfg.experiments) * len(cfg.ratios) * cfg.trials,
        desc=f"domain {name}",
        unit="trial",
        disable=not progress,
        mininterval=0.5,
    ) as bar:
        for experiment in cfg.experiments:
            p = _with_starts(params, experiment, cfg.ratios, cfg.trials, cfg.seed, max(cfg.budgets))
            s = experiment_setup(p, experiment)
            if ranges is None:
                ranges = s.models[0].ranges
            elif s.models[0].ranges != ranges:  # else "the same start poses" would not hold
                raise ParamsError(
                    f"convergence_domains.{name}: {experiment}'s model {s.models[0].name} has pose "
                    f"ranges {s.models[0].ranges}, the first experiment's {ranges}"
                )
            rows: list[dict] = []
            for trial_rows in runner.run_trials(s, workers or default_workers(), None):
                rows += trial_rows
                bar.update(1)
            table = pl.DataFrame(rows, infer_schema_length=None)
            stages = runner.stage_summaries(s)
            result["experiments"][experiment] = {
                "positioner": " → ".join(stage_label(st) for st in stages),
                "peer": len(stages) == 1 and stages[0]["controller"] != "neural",
                "ratios": {
                    ratio_key(r): budget_figures(table.filter(pl.col("ratio") == float(r)), list(cfg.budgets))
                    for r in cfg.ratios
                },
            }
    with outputs(out) as out:
        out.write_json(paths.domain_metrics(name), result)
    return result
