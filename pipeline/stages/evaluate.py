"""evaluate: servo trials of a positioner from random start poses (``experiments.<name>``).

For each generalisation ratio, ``trials`` start displacements uniform within ``ratio ×`` the
model's training ranges (:mod:`pipeline.trials`); the robot is placed there and the
look-and-move servo (:mod:`pipeline.servo`) runs one stage, or a coarse stage then a fine one
(``two_stage_experiments``). Writes

- ``data/trials/<experiment>.parquet``: one row per trial per move (true displacement,
  estimate, commanded move, image error, stopping-rule value, outcome);
- ``data/metrics/evaluate/<experiment>.json`` (shape in DESIGN.md, see :mod:`pipeline.metrics`);
- ``recordings/trials/<experiment>.rrd`` (or a live viewer with ``--live``).
"""

from __future__ import annotations

from contextlib import closing

import polars as pl
from tqdm import tqdm

from pipeline import paths
from pipeline.camera import StereoRig
from pipeline.config import Params
from pipeline.controllers import load_positioner
from pipeline.errors import ModelError, RobotError
from pipeline.io import outputs, parquet_bytes
from pipeline.metrics import summarise_trials
from pipeline.robots import robot_from_params
from pipeline.scenes import build_scene
from pipeline.servo.loop import place_robot, run_stages, step_row
from pipeline.trials import ratio_key, start_displacements
from pipeline.viz.trials import TrialLayout, TrialRecorder


def evaluate(params: Params, experiment: str, live: bool = False, progress: bool = True,
             connect_url: str | None = None) -> dict:
    exp = params.experiment(experiment)
    fine_model = getattr(exp, "fine_model", None)
    models = [exp.model] + ([fine_model] if fine_model else [])
    configs = [exp.servo] + ([exp.fine_servo] if fine_model else [])
    stage_names = ["coarse", "fine"] if fine_model else ["coarse"]
    loaded = [load_positioner(params, m, exp.scene, stage=s, subtract_reference=c.subtract_reference_estimate)
              for m, s, c in zip(models, stage_names, configs)]
    positioners = [m.controller for m in loaded]
    center = loaded[0].rotation_center_mm
    for m in loaded[1:]:
        if m.rotation_center_mm != center:
            raise ModelError(f"two_stage_experiments.{experiment}: models {models[0]} and {m.name} turn about "
                             f"different centres ({center} and {m.rotation_center_mm} mm)")
    rig = StereoRig.from_config(params.camera)
    # The scene's 3-D points are drawn in the viewer; only the simulator is known to show them.
    scene_points = build_scene(params.scene(exp.scene)).keypoints_mm() if params.robot.backend == "sim" else None

    all_starts, robot_seed = start_displacements(exp.seed, exp.trials, exp.ratios, *loaded[0].ranges)
    with closing(robot_from_params(params, exp.scene, seed=robot_seed)) as robot:
        if robot.pose() is None:
            raise RobotError(f"robot backend {params.robot.backend!r} does not report its pose (pose() "
                             f"is None); evaluate needs it to place the trials of experiments.{experiment}")
        live = live or connect_url is not None
        recorder = TrialRecorder(None if live else paths.trials_rrd(experiment),
                                 TrialLayout.of(experiment, positioners, rig), rig, live=live, connect_url=connect_url)
        reference_images = {p.stage: m.reference_images for p, m in zip(positioners, loaded)}
        try:
            rows: list[dict] = []
            bar = tqdm(total=exp.trials * len(exp.ratios), desc=f"evaluate {experiment}", unit="trial",
                       disable=not progress, mininterval=0.5)
            with bar:
                for r, (ratio, starts) in enumerate(all_starts):
                    for trial, start in enumerate(starts):
                        place_robot(robot, start, center)
                        recorder.start_trial(
                            index=r * exp.trials + trial,
                            recording_id=f"{experiment}-ratio{ratio_key(ratio)}-trial{trial:03d}",
                            ratio=float(ratio), ratio_label=ratio_key(ratio), trial=trial,
                            positioners=positioners,
                            reference_images=reference_images,
                            rotation_center_mm=center,
                            scene_points_mm=scene_points,
                        )
                        result = run_stages(robot, positioners, configs, center, on_step=recorder.log_step)
                        recorder.end_trial(result)
                        rows += [{"experiment": experiment, "ratio": float(ratio), "trial": trial,
                                  **step_row(step), "status": result.status, "reason": result.reason,
                                  "settled_move": result.settled_move, "switch_move": result.switch_move}
                                 for step in result.steps]
                        bar.update(1)
            table = pl.DataFrame(rows, infer_schema_length=None)
            metrics = {
                "experiment": experiment,
                "ratios": {ratio_key(r): summarise_trials(table.filter(pl.col("ratio") == float(r)))
                           for r in exp.ratios},
            }
        except BaseException:
            recorder.discard()  # a failed stage leaves no partial .rrd
            raise
    # Everything is computed: only now is anything written, all of it or nothing.
    with outputs() as out:
        if not live:
            recorder.close(out.path(paths.trials_rrd(experiment)))
        out.write_bytes(paths.trials(experiment), parquet_bytes(table))
        out.write_json(paths.evaluate_metrics(experiment), metrics)
    return metrics
