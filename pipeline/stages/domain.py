"""domain: the convergence domain of each controller (``convergence_domains.<name>``).

The paper's central claim against analytic servoing is where its method converges *from*.
This stage runs each listed experiment's trials again — its own models, servo settings,
robot and sensor, the evaluate stage's loop (:mod:`pipeline.runner`) — from the same start
poses for every controller: ``trials`` starts at each of ``ratios`` × the training ranges,
drawn from the entry's ``seed``. Writes ``data/metrics/domain/<name>.json``::

    {"name", "scene", "ratios": [...], "trials", "seed",
     "experiments": {<experiment>: {"positioner": "points" | "ibvs" | "moments → correlation" …,
                                    "ratios": {<ratio>: {"trials", "started", "converged_fraction",
                                                          "converged_fraction_of_started", "outcomes",
                                                          "T_rms_mm", "R_rms_deg", "moves"}}}}}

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
from pipeline.io import Outputs, outputs
from pipeline.metrics import summarise_trials
from pipeline.parallel import default_workers
from pipeline.trials import ratio_key


def _with_starts(params: Params, experiment: str, ratios: list[float], trials: int, seed: int) -> Params:
    """``params`` with the experiment's trials replaced by the domain's."""
    exp = params.experiment(experiment).model_copy(update={"ratios": list(ratios), "trials": trials, "seed": seed})
    if experiment in params.two_stage_experiments:
        return params.replace(two_stage_experiments={**params.two_stage_experiments, experiment: exp})
    return params.replace(experiments={**params.experiments, experiment: exp})


def _figures(stats: dict[str, Any]) -> dict[str, Any]:
    return {
        "trials": stats["trials"],
        "started": stats["started"],
        "converged_fraction": stats["converged_fraction"],
        "converged_fraction_of_started": stats["converged_fraction_of_started"],
        "outcomes": stats["outcomes"],
        "T_rms_mm": stats["translation_norm_mm"]["rms"],
        "R_rms_deg": stats["rotation_angle_deg"]["rms"],
        "moves": stats["movements"]["mean"],
    }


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
            p = _with_starts(params, experiment, cfg.ratios, cfg.trials, cfg.seed)
            s = runner.setup(p, experiment)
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
            result["experiments"][experiment] = {
                "positioner": " → ".join(stage_label(st) for st in runner.stage_summaries(s)),
                "ratios": {
                    ratio_key(r): _figures(summarise_trials(table.filter(pl.col("ratio") == float(r))))
                    for r in cfg.ratios
                },
            }
    with outputs(out) as out:
        out.write_json(paths.domain_metrics(name), result)
    return result
