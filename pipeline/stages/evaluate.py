"""evaluate: servo trials of a positioner from random start poses (``experiments.<name>``).

For each generalisation ratio, ``trials`` start displacements uniform within ``ratio ×`` the
model's training ranges (:mod:`pipeline.trials`); each trial places the robot there and runs
the look-and-move servo (:mod:`pipeline.servo`) — one stage, or a coarse stage then a fine
one (``two_stage_experiments``) — on every core (:mod:`pipeline.runner`). Writes

- ``data/trials/<experiment>.parquet``: one row per trial per move (true displacement,
  estimate, commanded move, image error, stopping-rule value, outcome);
- ``data/metrics/evaluate/<experiment>.json`` (shape in DESIGN.md, see :mod:`pipeline.metrics`);
- ``recordings/trials/<experiment>.rrd`` (or a live viewer with ``--live``).
"""

from __future__ import annotations

import polars as pl
from tqdm import tqdm

from pipeline import paths, runner
from pipeline.config import Params
from pipeline.io import outputs, parquet_bytes
from pipeline.metrics import summarise_trials, summary
from pipeline.parallel import default_workers
from pipeline.perturbations.scene import summary as perturbation_summary
from pipeline.stages.setups import experiment_setup
from pipeline.trials import ratio_key
from pipeline.viz.trials import TrialLayout, TrialRecorder


def evaluate(
    params: Params,
    experiment: str,
    live: bool = False,
    progress: bool = True,
    connect_url: str | None = None,
    workers: int | None = None,
) -> dict:
    exp = params.experiment(experiment)
    live = live or connect_url is not None
    s = experiment_setup(params, experiment)
    layout = TrialLayout.of(experiment, [m.controller for m in s.models], s.rig)
    recorder = TrialRecorder(
        None if live else paths.trials_rrd(experiment), layout, s.rig, live=live, connect_url=connect_url
    )
    try:
        rows: list[dict] = []
        with tqdm(
            total=exp.trials * len(exp.ratios),
            desc=f"evaluate {experiment}",
            unit="trial",
            disable=not progress,
            mininterval=0.5,
        ) as bar:
            for trial_rows in runner.run_trials(s, workers or default_workers(), recorder):
                rows += trial_rows
                bar.update(1)
        table = pl.DataFrame(rows, infer_schema_length=None)
        ratios = {ratio_key(r): summarise_trials(table.filter(pl.col("ratio") == float(r))) for r in exp.ratios}
        metrics = {
            "experiment": experiment,
            "stages": runner.stage_summaries(s),
            # the networks behind the figure: each neural model's training seeds
            "training_seeds": {
                m.name: [n.seed for n in m.info.members or ()] for m in s.models if m.info.controller == "neural"
            },
            "perturbation": perturbation_summary(s.scene, exp.perturbation)
            | ({"reference": "scene"} if exp.reference == "scene" else {}),
            "ratios": ratios,
        }
        # Everything is computed: only now is anything written, all of it or nothing.
        with outputs() as out:
            if not live:
                recorder.close(out.path(paths.trials_rrd(experiment)))
            out.write_bytes(paths.trials(experiment), parquet_bytes(table))
            out.write_json(paths.evaluate_metrics(experiment), metrics)
            for r, stats in ratios.items():
                out.write_json(paths.evaluate_summary(experiment) / f"r{r}.json", summary(stats))
    except BaseException:
        recorder.discard()  # a failed stage leaves no partial .rrd
        raise
    return metrics
