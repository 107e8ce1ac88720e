"""track: tracking trials of positioners following a moving object (``tracking_experiments.<name>``).

Each positioner, with and without target-motion compensation, follows the object along the
experiment's target path at each speed, from the same start offsets (:mod:`pipeline.tracking`),
on every core. Writes

- ``data/tracking/<experiment>.parquet``: one row a trial a frame (true error, estimate, the
  object's pose and velocity and the filter's estimates of them, the twist sent, its
  feed-forward part, the outcome);
- ``data/metrics/tracking/<experiment>.json``: per positioner and compensation, per speed:
  ``converged_fraction``, ``steady_rms`` per axis, ``lag_s``, ``lock_time_s``; and the speed at
  which tracking is lost (:mod:`pipeline.tracking.metrics`) — per speed too many figures for
  ``dvc metrics show``'s one table, so not a DVC metric;
- ``data/plots/tracking/<experiment>.png``: the figure (:mod:`pipeline.tracking.figure`);
- ``recordings/tracking/<experiment>.rrd``: a Rerun recording a trial (:mod:`pipeline.viz.tracking`).
"""

from __future__ import annotations

from functools import partial
from typing import Any

import polars as pl
from tqdm import tqdm

from pipeline import paths
from pipeline.camera import StereoRig
from pipeline.config import Params
from pipeline.controllers import stage_label
from pipeline.io import outputs, parquet_bytes
from pipeline.parallel import default_workers
from pipeline.robots.backends import RobotSettings
from pipeline.stages.positioners import checked_positioner
from pipeline.tracking import metrics as tracking_metrics
from pipeline.tracking import runner
from pipeline.tracking.figure import tracking_figure
from pipeline.tracking.runner import TrackingSetup, check_centres
from pipeline.viz.tracking import TrackingRecorder, tracking_layout


def tracking_setup(params: Params, experiment: str) -> TrackingSetup:
    """Load the tracking experiment's positioners (each checked against params) and build its scene."""
    from pipeline.scenes import build_scene

    exp = params.tracking_experiment(experiment)
    models = {
        name: checked_positioner(params, name, exp.scene, subtract_reference=exp.tracking.subtract_reference_estimate)
        for name in exp.positioners
    }
    center_mm = check_centres(experiment, models)
    sim = params.robot.backend == "sim"
    scene = build_scene(params.scene(exp.scene)) if sim else None
    return TrackingSetup(
        experiment,
        exp,
        params.targets[exp.target],
        models,
        scene,
        StereoRig.from_config(params.camera),
        center_mm,
        scene.keypoints_mm() if scene is not None else None,
        RobotSettings(params.robot, params.camera, params.sensor),
        params.velocity_robot,
        partial(tracking_setup, params, experiment),
    )


def track(params: Params, experiment: str, progress: bool = True, workers: int | None = None) -> dict[str, Any]:
    exp = params.tracking_experiment(experiment)
    s = tracking_setup(params, experiment)
    recorder = TrackingRecorder(paths.tracking_rrd(experiment), tracking_layout(s), s.rig)
    try:
        todo = len(exp.positioners) * len(exp.compensations) * len(exp.speeds_mm_s) * exp.trials
        rows: list[dict] = []
        with tqdm(total=todo, desc=f"track {experiment}", unit="trial", disable=not progress, mininterval=0.5) as bar:
            for trial_rows in runner.run_tasks(s, workers or default_workers(), recorder):
                rows += trial_rows
                bar.update(1)
        table = pl.DataFrame(rows, infer_schema_length=None)
        result = experiment_metrics(params, s, table)
        figure = tracking_figure([result])
        with outputs() as out:
            recorder.close(out.path(paths.tracking_rrd(experiment)))
            out.write_bytes(paths.tracking_trials(experiment), parquet_bytes(table))
            out.write_json(paths.tracking_metrics(experiment), result)
            out.write_bytes(paths.tracking_plot(experiment), figure)
    except BaseException:
        recorder.discard()  # a failed stage leaves no partial .rrd
        raise
    return result


def experiment_metrics(params: Params, s: runner.TrackingSetup, table: pl.DataFrame) -> dict[str, Any]:
    """The metrics JSON of an experiment's trials table (:mod:`pipeline.tracking.metrics`)."""
    exp = s.config
    cfg = exp.tracking
    trials = table.group_by(["positioner", "compensation", "speed_mm_s", "trial"], maintain_order=True).agg(
        pl.col("status").last(), pl.col("lock_time_s").last(), pl.col("lag_s").last()
    )
    runs: dict[str, Any] = {}
    for positioner in exp.positioners:
        info = s.models[positioner].info
        law = {"controller": info.controller, "descriptor": info.descriptor}
        for compensation in exp.compensations:
            speeds = {}
            for speed in exp.speeds_mm_s:
                pick = (
                    (pl.col("positioner") == positioner)
                    & (pl.col("compensation") == compensation)
                    & (pl.col("speed_mm_s") == float(speed))
                )
                speeds[tracking_metrics.speed_key(speed)] = tracking_metrics.summarise_speed(
                    table.filter(pick), trials.filter(pick), cfg.lock
                )
            runs[runner.run_name(positioner, compensation)] = {
                "positioner": positioner,
                **law,
                "label": stage_label(law),
                "cameras": list(info.cameras),
                "compensation": compensation,
                "lost_at_mm_s": tracking_metrics.lost_at(speeds),
                "speeds": speeds,
            }
    target = params.targets[exp.target]
    return {
        "experiment": s.experiment,
        "scene": exp.scene,
        "target": {"name": exp.target, **target.model_dump(mode="json")},
        "robot": {  # as the backend reported them
            "backend": params.robot.backend,
            "rate_hz": round(1.0 / float(table["frame_period_s"][0]), 6),
            "latency_frames": int(table["latency_frames"][0]),
        },
        "trials": exp.trials,
        "duration_s": cfg.duration_s,
        "transient_s": cfg.lock.transient_s,
        "lock_band": {"mm": cfg.lock.lock_mm, "deg": cfg.lock.lock_deg},
        "scored_against": sorted(set(table["scored_against"].to_list())) if table.height else [],
        "runs": runs,
    }
