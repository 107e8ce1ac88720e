"""evaluate: servo trials of a trained model from random initial poses (``experiments.<name>``).

For each generalisation ratio, ``trials`` initial displacements are drawn uniformly within
``ratio ×`` the model's training ranges; the robot is placed there and the look-and-move
servo (:mod:`pipeline.servo`) runs. Writes

- ``data/trials/<experiment>.parquet``: one row per trial per move (true displacement,
  estimate, commanded move, image error, stopping-rule value, outcome);
- ``data/timing/<experiment>.csv``: the compute time of each move (descriptor + network),
  kept apart because wall-clock times cannot be byte-reproducible;
- ``data/metrics/evaluate/<experiment>.json`` (shape in DESIGN.md, see :mod:`pipeline.metrics`);
- ``recordings/trials/<experiment>.rrd`` (or a live viewer with ``--live``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import polars as pl
from tqdm import tqdm

from pipeline.camera import StereoRig
from pipeline.config import Params
from pipeline.descriptors import build_descriptor
from pipeline.errors import PipelineError
from pipeline.geometry import random_displacements
from pipeline.io import atomic_path, write_json
from pipeline.metrics import summarise_trials
from pipeline.model import PoseRegressor
from pipeline.robots import robot_from_params
from pipeline.scenes import build_scene
from pipeline.servo import Positioner, place_robot, run_trial, step_row
from pipeline.stages import paths
from pipeline.viz import TrialRecorder


def ratio_key(ratio: float) -> str:
    return f"{ratio:g}"


def initial_displacements(exp, reg: PoseRegressor) -> tuple[list[tuple[float, np.ndarray]], int]:
    """The trials' start poses per ratio (uniform in ratio × the training ranges) and the robot seed."""
    t_range, r_range = reg.info["ranges"]["translation_mm"], reg.info["ranges"]["rotation_deg"]
    pose_seq, robot_seq = np.random.SeedSequence(exp.seed).spawn(2)
    rng = np.random.default_rng(pose_seq)
    starts = [(float(r), random_displacements(rng, exp.trials, r * t_range, r * r_range)) for r in exp.ratios]
    return starts, int(robot_seq.generate_state(1)[0])


def evaluate(params: Params, experiment: str, live: bool = False, progress: bool = True) -> dict:
    exp = params.experiment(experiment)
    reg = PoseRegressor.load(paths.model_prefix(exp.model))
    if reg.info.get("model") != exp.model:
        raise PipelineError(f"{paths.model_prefix(exp.model)}: model file is for {reg.info.get('model')!r}")
    descriptor = build_descriptor(reg.info["descriptor"], params)
    positioner = Positioner.from_regressor(reg, descriptor)
    center = float(reg.info["rotation_center_mm"])
    rig = StereoRig.from_config(params.camera)
    scene_points = build_scene(params.scene(exp.scene)).keypoints_mm()

    all_starts, robot_seed = initial_displacements(exp, reg)
    robot = robot_from_params(params, exp.scene, seed=robot_seed)
    recorder = TrialRecorder(None if live else paths.trials_rrd(experiment), experiment, rig, live=live)

    rows: list[dict] = []
    timing: list[dict] = []
    total = exp.trials * len(exp.ratios)
    bar = tqdm(total=total, desc=f"evaluate {experiment}", unit="trial", disable=not progress, mininterval=0.5)
    try:
        for ratio, starts in all_starts:
            for trial, start in enumerate(starts):
                place_robot(robot, start, center)
                recorder.start_trial(
                    name=f"{experiment} · ratio {ratio_key(ratio)} · trial {trial:03d}",
                    recording_id=f"{experiment}-ratio{ratio_key(ratio)}-trial{trial:03d}",
                    descriptor=descriptor,
                    cameras=positioner.cameras,
                    reference_images=reg.reference_images,
                    reference_values=positioner.reference_values,
                    rotation_center_mm=center,
                    scene_points_mm=scene_points,
                )
                result = run_trial(robot, positioner, exp.servo, center, on_step=recorder.log_step)
                recorder.end_trial(result)
                for step in result.steps:
                    row = {"experiment": experiment, "ratio": float(ratio), "trial": trial, **step_row(step),
                           "status": result.status, "reason": result.reason,
                           "settled_move": result.settled_move}
                    timing.append({"ratio": float(ratio), "trial": trial, "move": step.move,
                                   "compute_ms": round(row.pop("compute_ms"), 4)})
                    rows.append(row)
                bar.update(1)
        bar.close()
        recorder.close()
    except BaseException:
        recorder.close()
        raise

    table = pl.DataFrame(rows, infer_schema_length=None)
    metrics = {
        "experiment": experiment,
        "model": exp.model,
        "scene": exp.scene,
        "ratios": {ratio_key(r): summarise_trials(table.filter(pl.col("ratio") == float(r))) for r in exp.ratios},
        "servo": exp.servo.model_dump(mode="json"),
        "sensor": params.sensor.model_dump(mode="json"),
        "robot_repeatability": {"mm": params.robot.repeatability_mm, "deg": params.robot.repeatability_deg},
    }
    with atomic_path(paths.trials(experiment)) as tmp:
        table.write_parquet(tmp, compression="zstd")
    with atomic_path(paths.timing(experiment)) as tmp:
        pl.DataFrame(timing).write_csv(tmp)
    write_json(paths.evaluate_metrics(experiment), metrics)
    return metrics
