"""A tracking experiment's trials, run on every core: the same rows whatever the number of workers.

A trial is one positioner with one compensation following the object at one speed, from
trial ``i``'s start offset along trial ``i``'s path (:mod:`.target`), with a robot seeded for
that speed and trial: every positioner and compensation meets the same starts, paths and
sensor noise. Trials are independent, so they are spread over a process pool
(:mod:`pipeline.parallel`) and put back in task order; each trial's Rerun recording is a file
of its own, merged in order at the end (:mod:`pipeline.viz.tracking`). A plugin robot is one
device: its trials run one after another in this process.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeline.camera import StereoRig
from pipeline.controllers.loading import LoadedModel
from pipeline.errors import ModelError, RobotError
from pipeline.geometry import AXES, Pose, pose_to_displacement
from pipeline.parallel import process_pool
from pipeline.robots.backends import RobotSettings
from pipeline.robots.velocity import VelocityRobotConfig, velocity_robot
from pipeline.servo.loop import place_robot
from pipeline.tracking.law import Compensation, ContinuousLaw
from pipeline.tracking.loop import TrackFrame, TrackingResult, run_tracking_trial
from pipeline.tracking.metrics import lag_s, speed_key
from pipeline.tracking.target import trajectory

if TYPE_CHECKING:
    from pipeline.tracking.settings import TrackingExperimentConfig


@dataclass(frozen=True)
class TrackingTask:
    """One trial: which positioner and compensation, at which speed, from where, with which robot seed."""

    index: int  # place in the experiment (positioner, compensation, speed, trial order)
    positioner: str
    compensation: Compensation
    speed_mm_s: float
    trial: int
    start: np.ndarray  # the start offset from the reference (mm, deg)
    robot_seed: int

    @property
    def run(self) -> str:
        return run_name(self.positioner, self.compensation)

    @property
    def recording_id(self) -> str:
        return f"{self.positioner}-{self.compensation}-v{speed_key(self.speed_mm_s)}-trial{self.trial:03d}"


def run_name(positioner: str, compensation: str) -> str:
    """A positioner with a compensation, as the metrics name it (``cylinder_head_moments/kalman``)."""
    return f"{positioner}/{compensation}"


@dataclass
class TrackingSetup:
    """What every trial of an experiment shares (built once per process, by
    :func:`pipeline.stages.track.tracking_setup` from params)."""

    experiment: str
    config: TrackingExperimentConfig  # tracking_experiments.<name>
    target: Any  # targets.<config.target>: the object's motion
    models: dict[str, LoadedModel]
    scene: Any  # the simulator's scene (None for a plugin robot)
    rig: StereoRig
    center_mm: float
    scene_points_mm: np.ndarray | None
    robot: RobotSettings
    velocity: VelocityRobotConfig  # velocity_robot
    # How a worker process builds its own (picklable, e.g. a partial of tracking_setup); None: no workers.
    rebuild: Callable[[], TrackingSetup] | None = None


def check_centres(experiment: str, models: dict[str, LoadedModel]) -> float:
    """The one rotation centre (mm) the experiment's positioners turn about."""
    centers = {m.rotation_center_mm for m in models.values()}
    if len(centers) > 1:
        raise ModelError(
            f"tracking_experiments.{experiment}.positioners: they turn about different centres "
            f"({', '.join(f'{n} {m.rotation_center_mm:g} mm' for n, m in models.items())}); the "
            f"target's path and the errors need one"
        )
    return centers.pop()


def tasks(s: TrackingSetup) -> list[TrackingTask]:
    """Every trial of the experiment, in order: positioner, compensation, speed, trial."""
    exp = s.config
    start_seq, robot_seq = np.random.SeedSequence(exp.seed).spawn(2)
    limits = np.array([exp.start_mm] * 3 + [exp.start_deg] * 3)
    starts = np.random.default_rng(start_seq).uniform(-1.0, 1.0, size=(exp.trials, 6)) * limits
    seeds = robot_seq.generate_state(exp.trials * len(exp.speeds_mm_s)).reshape(len(exp.speeds_mm_s), exp.trials)
    out: list[TrackingTask] = []
    for positioner in exp.positioners:
        for compensation in exp.compensations:
            for v, speed in enumerate(exp.speeds_mm_s):
                for trial in range(exp.trials):
                    out.append(
                        TrackingTask(
                            len(out), positioner, compensation, float(speed), trial, starts[trial], int(seeds[v, trial])
                        )
                    )
    return out


def run_one(s: TrackingSetup, task: TrackingTask, recorder: Any, robot: Any = None) -> list[dict]:
    """One trial: its rows, one a frame (and its recording)."""
    exp = s.config
    cfg = exp.tracking
    if robot is None:
        robot = make_robot(s, task.robot_seed)
    model = s.models[task.positioner]
    path = trajectory(s.target, task.speed_mm_s, task.trial, s.center_mm, cfg.duration_s)
    robot.set_target_motion(path)  # the part at its start, moving from the next start of velocity control
    if robot.pose() is None:
        raise RobotError(
            f"robot backend {s.robot.robot.backend!r} does not report its pose (pose() is None); "
            f"tracking_experiments.{s.experiment} needs it to place its trials and to compose the target's pose"
        )
    place_robot(robot, task.start, s.center_mm)
    law = ContinuousLaw(
        task.compensation, cfg.gain, cfg.filter, robot.frame_period_s, robot.latency_frames, s.center_mm
    )
    if recorder is not None:
        recorder.start_trial(task, model, path, s.scene_points_mm, cfg.lock.transient_s, robot.frame_period_s)
    result = run_tracking_trial(
        robot,
        model.controller,
        law,
        cfg.lock,
        model.ranges,
        cfg.duration_s,
        s.center_mm,
        on_frame=recorder.log_frame if recorder is not None else None,
    )
    lag = (
        None
        if result.lost
        else lag_s(
            np.array([f.time_s for f in result.frames]),
            np.array([_rig_pose(f).translation_mm for f in result.frames]),
            path,
            cfg.lock.transient_s,
        )
    )
    if recorder is not None:
        recorder.end_trial(result, lag)
    clock = {"frame_period_s": float(robot.frame_period_s), "latency_frames": int(robot.latency_frames)}
    return [{**frame_row(s, task, model, path, f, result, lag), **clock} for f in result.frames]


def _rig_pose(frame: TrackFrame) -> Pose:
    assert frame.rig is not None, "run_one checked that the robot reports its pose"
    return frame.rig


def make_robot(s: TrackingSetup, seed: int) -> Any:
    r = s.robot
    return velocity_robot(
        r.robot, r.camera, r.sensor, s.velocity, s.scene, seed, f"tracking_experiments.{s.experiment}"
    )


def _axes(prefix: str, values: np.ndarray | None) -> dict[str, float | None]:
    if values is None:
        return {f"{prefix}_{a}": None for a in AXES}
    return {f"{prefix}_{a}": float(v) for a, v in zip(AXES, values)}


def frame_row(
    s: TrackingSetup,
    task: TrackingTask,
    model: LoadedModel,
    path: Any,
    f: TrackFrame,
    result: TrackingResult,
    lag: float | None,
) -> dict[str, Any]:
    """A frame's record for the trials table (no wall-clock time: the table is byte-stable)."""
    law = f.law
    row: dict[str, Any] = {
        "experiment": s.experiment,
        "positioner": task.positioner,
        "controller": model.info.controller,
        "compensation": task.compensation,
        "speed_mm_s": task.speed_mm_s,
        "trial": task.trial,
        "frame": f.frame,
        "time_s": round(f.time_s, 9),
        **_axes("error", f.error if np.all(np.isfinite(f.error)) else None),
        **_axes("estimate", f.estimate),
        **_axes("target", None if f.target is None else pose_to_displacement(f.target, s.center_mm)),
        **_axes("target_rate", path.rate_at(f.time_s)),
        **_axes("target_filtered", None if law is None else law.target_estimate),
        **_axes("target_rate_filtered", None if law is None else law.target_rate),
        **_axes("twist", None if law is None else law.twist),
        **_axes("feedforward", None if law is None else law.feedforward),
        "gain_per_s": None if law is None else float(law.gain_per_s),
        f.image_error_name: None if not np.isfinite(f.image_error) else float(f.image_error),
        "status": result.status,
        "reason": result.reason,
        "lock_time_s": result.lock_time_s,
        "lag_s": lag,
        "scored_against": result.scored_against,
    }
    return row


# --------------------------------------------------------------------------- worker processes

_WORKER: dict[str, Any] = {}


def _init_worker(rebuild: Callable[[], TrackingSetup], parts_dir: Path | None) -> None:
    from pipeline.viz.tracking import TrackingRecorder, tracking_layout

    s = rebuild()
    _WORKER["setup"] = s
    _WORKER["recorder"] = (
        TrackingRecorder(None, tracking_layout(s), s.rig, parts=parts_dir) if parts_dir is not None else None
    )


def _run_in_worker(task: TrackingTask) -> list[dict]:
    return run_one(_WORKER["setup"], task, _WORKER["recorder"])


def run_tasks(s: TrackingSetup, workers: int, recorder: Any) -> Iterator[list[dict]]:
    """Each trial's rows, in task order, from ``workers`` processes (or this one)."""
    todo = tasks(s)
    sim = s.robot.robot.backend == "sim"
    if workers <= 1 or not sim or s.rebuild is None:
        robot = None if sim else make_robot(s, 0)  # one device: created once, moved from trial to trial
        try:
            for task in todo:
                yield run_one(s, task, recorder, robot)
        finally:
            if robot is not None:
                robot.close()
        return
    parts_dir = recorder.parts if recorder is not None else None
    with process_pool(
        min(workers, len(todo)), ["pipeline.tracking.runner"], _init_worker, (s.rebuild, parts_dir)
    ) as pool:
        yield from pool.map(_run_in_worker, todo, chunksize=max(1, len(todo) // (8 * workers)))
