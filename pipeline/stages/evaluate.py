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

from contextlib import closing

import numpy as np
import polars as pl
from tqdm import tqdm

from pipeline.camera import StereoRig
from pipeline.config import Params
from pipeline.dataset import feature_columns
from pipeline.descriptors import DESCRIPTOR_NAMES, build_descriptor
from pipeline.errors import ModelError, RobotError
from pipeline.geometry import random_displacements
from pipeline.io import atomic_path, write_json
from pipeline.metrics import summarise_trials
from pipeline.model import PoseRegressor
from pipeline.robots import robot_from_params
from pipeline.scenes import build_scene
from pipeline.servo import Positioner, place_robot, run_trial, run_two_stage, step_row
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


def load_positioner(params: Params, model: str) -> tuple[PoseRegressor, Positioner]:
    """The model ``data/models/<model>.*`` with its descriptor, checked against each other.

    A model file whose input columns are not the descriptor's columns for its cameras (a
    descriptor changed since training, a file edited by hand) is a ModelError naming the file.
    """
    prefix = paths.model_prefix(model)
    meta = prefix.with_suffix(".json")
    reg = PoseRegressor.load(prefix)
    info = reg.info
    if info.get("model") != model:
        raise ModelError(f"{meta}: model file is for {info.get('model')!r}, not {model!r}")
    try:
        name = str(info["descriptor"])
        cameras = [str(c) for c in info["cameras"]]
        float(info["rotation_center_mm"]), float(info["ranges"]["translation_mm"])
        float(info["ranges"]["rotation_deg"])
        for c in cameras:
            info["reference"][c]["state"], info["reference"][c]["values"]
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"{meta}: incomplete model file ({type(err).__name__}: {err})") from None
    if name not in DESCRIPTOR_NAMES:
        raise ModelError(f"{meta}: descriptor {name!r} is not one of {', '.join(DESCRIPTOR_NAMES)}")
    descriptor = build_descriptor(name, params)
    expected = feature_columns(descriptor.columns, cameras)
    if reg.input_columns != expected:
        raise ModelError(
            f"{meta}: input columns {reg.input_columns} do not match the {name} features of "
            f"cameras {cameras} ({expected}); retrain the model (dvc repro train@{model})")
    for c in cameras:
        if len(info["reference"][c]["values"]) != len(descriptor.columns):
            raise ModelError(f"{meta}: reference values of camera {c} have "
                             f"{len(info['reference'][c]['values'])} entries, the {name} "
                             f"descriptor {len(descriptor.columns)}")
    return reg, Positioner.from_regressor(reg, descriptor)


def evaluate(params: Params, experiment: str, live: bool = False, progress: bool = True,
             connect_url: str | None = None) -> dict:
    exp = params.experiment(experiment)
    reg, positioner = load_positioner(params, exp.model)
    stages = [positioner]
    fine_model = getattr(exp, "fine_model", None)
    if fine_model is not None:  # a two-stage experiment (section 5)
        fine_reg, fine = load_positioner(params, fine_model)
        fine.stage = "fine"
        if float(fine_reg.info["rotation_center_mm"]) != float(reg.info["rotation_center_mm"]):
            raise ModelError(f"two_stage_experiments.{experiment}: the coarse and fine models turn about "
                             f"different centres ({reg.info['rotation_center_mm']} and "
                             f"{fine_reg.info['rotation_center_mm']} mm)")
        stages.append(fine)
    center = float(reg.info["rotation_center_mm"])
    rig = StereoRig.from_config(params.camera)
    # The scene's 3-D points are drawn in the viewer; only the simulator is known to show them.
    scene_points = build_scene(params.scene(exp.scene)).keypoints_mm() if params.robot.backend == "sim" else None

    all_starts, robot_seed = initial_displacements(exp, reg)
    with closing(robot_from_params(params, exp.scene, seed=robot_seed)) as robot:
        if robot.pose() is None:
            raise RobotError(f"robot backend {params.robot.backend!r} does not report its pose (pose() "
                             f"is None); evaluate needs it to place the trials of experiments.{experiment}")
        live = live or connect_url is not None
        recorder = TrialRecorder(None if live else paths.trials_rrd(experiment), experiment, rig, live=live,
                                 connect_url=connect_url)
        try:
            rows: list[dict] = []
            bar = tqdm(total=exp.trials * len(exp.ratios), desc=f"evaluate {experiment}", unit="trial",
                       disable=not progress, mininterval=0.5)
            with bar:
                for ratio, starts in all_starts:
                    for trial, start in enumerate(starts):
                        place_robot(robot, start, center)
                        recorder.start_trial(
                            name=f"{experiment} · ratio {ratio_key(ratio)} · trial {trial:03d}",
                            recording_id=f"{experiment}-ratio{ratio_key(ratio)}-trial{trial:03d}",
                            positioners=stages,
                            reference_images=reg.reference_images,
                            rotation_center_mm=center,
                            scene_points_mm=scene_points,
                        )
                        if len(stages) == 2:
                            result = run_two_stage(robot, stages[0], stages[1], exp.servo, exp.fine_servo, center,
                                                   on_step=recorder.log_step)
                        else:
                            result = run_trial(robot, positioner, exp.servo, center, on_step=recorder.log_step)
                        recorder.end_trial(result)
                        rows += [{"experiment": experiment, "ratio": float(ratio), "trial": trial,
                                  **step_row(step), "status": result.status, "reason": result.reason,
                                  "settled_move": result.settled_move, "switch_move": result.switch_move}
                                 for step in result.steps]
                        bar.update(1)
            timing = [{"ratio": r["ratio"], "trial": r["trial"], "move": r["move"], "stage": r["stage"],
                       "compute_ms": round(r.pop("compute_ms"), 4)} for r in rows]
            table = pl.DataFrame(rows, infer_schema_length=None)
            metrics = {
                "experiment": experiment,
                "model": exp.model,
                "scene": exp.scene,
                "robot": params.robot.backend,
                "ratios": {ratio_key(r): summarise_trials(table.filter(pl.col("ratio") == float(r)))
                           for r in exp.ratios},
                "servo": exp.servo.model_dump(mode="json"),
                **({"fine_model": fine_model, "fine_servo": exp.fine_servo.model_dump(mode="json")}
                   if fine_model is not None else {}),
                "sensor": params.sensor.model_dump(mode="json"),
                "robot_repeatability": {"mm": params.robot.repeatability_mm,
                                        "deg": params.robot.repeatability_deg},
            }
        except BaseException:
            recorder.discard()  # a failed stage leaves no partial .rrd
            raise
    # Everything is computed: only now is anything written.
    recorder.close()
    with atomic_path(paths.trials(experiment)) as tmp:
        table.write_parquet(tmp, compression="zstd")
    with atomic_path(paths.timing(experiment)) as tmp:
        pl.DataFrame(timing).write_csv(tmp)
    write_json(paths.evaluate_metrics(experiment), metrics)
    return metrics
