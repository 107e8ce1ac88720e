"""An experiment's servo trials, run on every core: the same rows whatever the number of workers.

Each trial is independent (its own start pose and robot seed, :mod:`pipeline.trials`), so
trials are spread over a process pool and their results put back in trial order; each
trial's Rerun recording is a file of its own in the parts directory, merged in trial order
afterwards. A plugin robot (a real one) is a single device: its trials run one after
another in this process, as do live-streamed ones (one viewer connection).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeline.arrival import arrived
from pipeline.camera import StereoRig
from pipeline.controllers.loading import LoadedModel
from pipeline.errors import RobotError
from pipeline.parallel import process_pool
from pipeline.perturbations.scene import pushed_starts
from pipeline.robots.backends import RobotSettings, build_robot
from pipeline.servo.loop import place_robot, run_stages, step_row
from pipeline.trials import TrialStart, ratio_key, trial_starts

if TYPE_CHECKING:
    from pipeline.arrival import ArrivalConfig
    from pipeline.config import ExperimentConfig
    from pipeline.perturbations import PerturbationConfig
    from pipeline.servo.settings import ServoConfig


@dataclass
class Setup:
    """What every trial of an experiment shares (built once per process, by
    :func:`pipeline.stages.setups.experiment_setup` from params)."""

    experiment: str
    config: ExperimentConfig  # experiments.<name> or two_stage_experiments.<name>
    models: list[LoadedModel]
    configs: list[ServoConfig]  # each stage's servo settings
    scene: Any  # the simulator's scene, built once (None for a plugin robot)
    rig: StereoRig
    scene_points_mm: np.ndarray | None
    robot: RobotSettings
    arrival: ArrivalConfig
    perturbation: PerturbationConfig
    hand_over: str = "converged"  # two stages: where the fine stage takes over (run_stages)
    # two stages: the coarse stage also hands over once the fine stage sees this share of its
    # reference features agree (run_stages; None: only where the coarse stage settles)
    hand_over_agreement: float | None = None
    # How a worker process builds its own (picklable, e.g. a partial of experiment_setup); None: no workers.
    rebuild: Callable[[], Setup] | None = None

    @property
    def center_mm(self) -> float:
        return self.models[0].rotation_center_mm


def stage_summaries(s: Setup) -> list[dict[str, Any]]:
    """Each servo stage's model as its file says: what ran, whatever params.models says now
    (evaluate's metrics ``stages``; the report reads them)."""
    return [
        {
            "stage": m.controller.stage,
            "model": m.name,
            "controller": m.info.controller,
            "descriptor": m.info.descriptor,
            "cameras": list(m.info.cameras),
        }
        for m in s.models
    ]


def starts(s: Setup) -> list[TrialStart]:
    """The trials' start poses, with part of the object pushed out of view if the perturbation says so."""
    exp = s.config
    out = trial_starts(exp.seed, exp.trials, exp.ratios, *s.models[0].ranges)
    if s.scene is None:
        return out
    moved = pushed_starts(s.perturbation, s.scene, s.rig, [t.displacement for t in out], s.center_mm)
    return [replace(t, displacement=d) for t, d in zip(out, moved)]


def run_one(s: Setup, start: TrialStart, recorder: Any, robot: Any = None) -> list[dict]:
    """One trial from its start pose: the trials-table rows of its moves (and its recording)."""
    if robot is None:
        robot = build_robot(s.robot, start.robot_seed, s.scene)
    if robot.pose() is None:
        raise RobotError(
            f"robot backend {s.robot.robot.backend!r} does not report its pose (pose() is None); "
            f"evaluate needs it to place the trials of experiments.{s.experiment}"
        )
    place_robot(robot, start.displacement, s.center_mm)
    if recorder is not None:
        recorder.start_trial(
            index=start.index,
            recording_id=f"{s.experiment}-ratio{ratio_key(start.ratio)}-trial{start.trial:03d}",
            ratio=start.ratio,
            ratio_label=ratio_key(start.ratio),
            trial=start.trial,
            positioners=[m.controller for m in s.models],
            reference_images={m.controller.stage: m.reference_images for m in s.models},
            rotation_center_mm=s.center_mm,
            scene_points_mm=s.scene_points_mm,
        )
    result = run_stages(
        robot,
        [m.controller for m in s.models],
        s.configs,
        s.center_mm,
        on_step=recorder.log_step if recorder is not None else None,
        hand_over=s.hand_over,
        hand_over_agreement=s.hand_over_agreement,
    )
    if recorder is not None:
        recorder.end_trial(result)
    inside = arrived(np.array([step.true_displacement for step in result.steps]), s.arrival)
    return [
        {
            "experiment": s.experiment,
            "ratio": start.ratio,
            "trial": start.trial,
            **step_row(step),
            "arrived": bool(at),  # the true displacement at this image is within params' arrival box
            "status": result.status,
            "reason": result.reason,
            "settled_move": result.settled_move,
            "switch_move": result.switch_move,
            "move_limit": result.move_limit,
        }
        for step, at in zip(result.steps, inside)
    ]


# --------------------------------------------------------------------------- worker processes

_WORKER: dict[str, Any] = {}


# What a worker records its trials with, made in the worker from the experiment's name, its
# controllers and the rig (the stage recorder's in_workers()); None records nothing.
WorkerRecorder = Callable[[str, list[Any], StereoRig], Any]


def _init_worker(rebuild: Callable[[], Setup], make_recorder: WorkerRecorder | None) -> None:
    s = rebuild()
    _WORKER["setup"] = s
    _WORKER["recorder"] = (
        make_recorder(s.experiment, [m.controller for m in s.models], s.rig) if make_recorder is not None else None
    )


def _run_in_worker(start: TrialStart) -> list[dict]:
    return run_one(_WORKER["setup"], start, _WORKER["recorder"])


def run_trials(s: Setup, workers: int, recorder: Any = None) -> Iterator[list[dict]]:
    """Each trial's rows, in trial order, from ``workers`` processes (or this one).

    ``recorder`` is the stage's recorder (e.g. :class:`pipeline.viz.trials.TrialRecorder`): live,
    or writing one file a trial, which the workers then write with the recorders its
    ``in_workers()`` makes; None records nothing.
    """
    tasks = starts(s)
    backend = s.robot.robot.backend
    sequential = workers <= 1 or backend != "sim" or (recorder is not None and recorder.live) or s.rebuild is None
    if sequential:
        robot = None
        if backend != "sim":  # one device: created once, moved from trial to trial
            robot = build_robot(s.robot, 0)
        try:
            for start in tasks:
                yield run_one(s, start, recorder, robot)
        finally:
            if robot is not None and hasattr(robot, "close"):
                robot.close()
        return
    make_recorder = recorder.in_workers() if recorder is not None else None
    with process_pool(min(workers, len(tasks)), ["pipeline.runner"], _init_worker, (s.rebuild, make_recorder)) as pool:
        yield from pool.map(_run_in_worker, tasks, chunksize=max(1, len(tasks) // (8 * workers)))
