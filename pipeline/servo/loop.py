"""The static look-and-move loop of section 2.3; the caller owns the loop over trials.

Each iteration: capture a frame (or ``frames_per_move`` frames, their commands averaged), let
the positioner measure it and command a move, feed the mean offset to the stopping rule
(:mod:`.stopping`), decide the outcome (:mod:`.outcome`), scale the command by the gain
schedule (:mod:`.gains`), check the safety limits (:mod:`.safety`), and move.
:func:`run_stages` chains positioners (section 5: a coarse network until its moves settle,
then the fine one).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pipeline.controllers.interface import Command, Controller, Measurement
from pipeline.errors import ControllerError, DescriptorError, NoViewError, RobotError
from pipeline.geometry import AXES, displacement_to_pose, move_between, pose_to_displacement
from pipeline.robots.base import Robot, StereoFrame
from pipeline.servo import outcome
from pipeline.servo.gains import gain_at
from pipeline.servo.safety import step_limit_reason
from pipeline.servo.settings import ServoConfig
from pipeline.servo.stopping import StoppingRule


@dataclass
class Step:
    """One iteration of a trial: the image after ``move`` moves, and what was done about it."""

    move: int
    stage: str
    true_displacement: np.ndarray  # ground truth at this image (mm, deg)
    estimate: np.ndarray | None  # the command's value: p̂ (mm, deg) or a velocity screw
    commanded: np.ndarray | None  # the move sent: −gain·p̂ as a change of displacement, or gain·screw
    image_error: float  # in the controller's unit: px (points, descriptors) or grey levels (photometric)
    mean_offset: float
    mean_offset_change: float
    compute_ms: float  # measure + command for this image (wall clock; not written to the tables)
    frame: StereoFrame | None = None
    measurement: Measurement | None = None
    spread: np.ndarray | None = None  # the positioner's own uncertainty per axis, if it has one
    image_error_name: str = "image_error_px"  # the trials table's column for image_error
    cost: float | None = None  # the law's own cost (Measurement.cost), if it has one
    # the outcome the settled checks give at this image (converged, extrapolated, uncertain, stalled,
    # changed, aliased, unsettled), whether or not the rule fired: what the trial would end as, were it stopped here
    verdict: str | None = None


@dataclass
class TrialResult:
    steps: list[Step] = field(default_factory=list)
    status: str = outcome.MAX_MOVES
    reason: str = ""
    settled_move: int | None = None  # first move at which the stopping rule fired
    switch_move: int | None = None  # multi-stage trials: the move at which the last stage took over
    move_limit: bool = False  # the last stage ended because it reached its max_moves

    @property
    def converged(self) -> bool:
        return self.status == outcome.CONVERGED

    @property
    def movements(self) -> int:
        return self.steps[-1].move if self.steps else 0

    @property
    def final_error(self) -> np.ndarray:
        return self.steps[-1].true_displacement


def true_displacement(robot: Robot, center_mm: float) -> np.ndarray:
    """Ground truth if the robot has it (a simulator), else its reported pose, else NaN."""
    pose = getattr(robot, "true_pose", None)
    if pose is None:
        pose = robot.pose()
    if pose is None:
        return np.full(6, np.nan)
    return pose_to_displacement(pose, center_mm)


def place_robot(robot: Robot, displacement: np.ndarray, center_mm: float) -> None:
    """Move the robot to an absolute displacement from the reference (it must report its pose)."""
    current = robot.pose()
    if current is None:
        raise RobotError(
            "the robot does not report its pose (pose() is None); evaluate needs it "
            "to place each trial at its initial displacement"
        )
    robot.move_relative(move_between(current, displacement_to_pose(displacement, center_mm)))


def run_trial(
    robot: Robot,
    positioner: Controller,
    cfg: ServoConfig,
    rotation_center_mm: float,
    on_step: Callable[[Step], None] | None = None,
    first_move: int = 0,
    ready: Callable[[StereoFrame], str | None] | None = None,
) -> TrialResult:
    """Servo from wherever the robot is until the stopping rule, the move limit or divergence;
    ``ready``: at each image, a reason to end the stage there (the next stage can take over)
    or None."""
    result = TrialResult()
    rule = StoppingRule(cfg)
    error_name = positioner.image_error_name
    initial_error: float | None = None
    move = first_move
    while True:
        truth = true_displacement(robot, rotation_center_mm)
        # failing at the trial's very first image (no move made yet) is not divergence: it never started
        at_start = move == 0
        frame, compute_ms = None, 0.0
        looks: list[tuple[Measurement, Command]] = []
        for _ in range(cfg.frames_per_move):
            try:
                frame = robot.capture()  # the stereo pair: Rerun shows both cameras even for mono models
            except NoViewError as err:  # e.g. the last move put part of the scene behind the camera
                return _ended_without_command(
                    result,
                    Step(
                        move,
                        positioner.stage,
                        truth,
                        None,
                        None,
                        np.nan,
                        np.nan,
                        np.nan,
                        compute_ms,
                        image_error_name=error_name,
                    ),
                    f"no view: {err}",
                    on_step,
                    at_start,
                )
            t0 = time.perf_counter()
            try:
                meas = positioner.measure(frame)
                looks.append((meas, positioner.command(meas)))
            except DescriptorError as err:
                step = Step(
                    move,
                    positioner.stage,
                    truth,
                    None,
                    None,
                    np.nan,
                    np.nan,
                    np.nan,
                    compute_ms + (time.perf_counter() - t0) * 1e3,
                    frame,
                    image_error_name=error_name,
                )
                return _ended_without_command(result, step, f"descriptor failed: {err}", on_step, at_start)
            compute_ms += (time.perf_counter() - t0) * 1e3
        meas, command = averaged(looks)
        handed = ready(frame) if ready is not None and frame is not None else None
        change = rule.change(meas.mean_offset)
        settled = rule.update(meas.mean_offset, meas.cost)
        checks = _checks(positioner, meas, command, cfg, _since_settled(result, move, settled, command))
        step = Step(
            move,
            positioner.stage,
            truth,
            command.vector,
            None,
            meas.image_error,
            meas.mean_offset,
            change,
            compute_ms,
            frame,
            meas,
            command.spread,
            error_name,
            meas.cost,
            checks.outcome(cfg, "")[0],
        )
        result.steps.append(step)
        if initial_error is None:
            initial_error = meas.image_error
        if settled and result.settled_move is None:
            result.settled_move, result.reason = move, settled

        status, reason = _decide(meas, command, cfg, move - first_move, initial_error, settled, result, checks)
        if status is None and handed:
            status, reason = outcome.CONVERGED, handed
        gain = gain_at(cfg, move, result.settled_move)
        if status is None:
            commanded = command.commanded(gain)
            limit = step_limit_reason(cfg, commanded)
            if limit is not None:
                status, reason = outcome.DIVERGED, limit
            else:
                step.commanded = commanded
        if on_step:
            on_step(step)
        if status is not None:
            assert reason is not None  # a status comes with its reason
            result.status, result.reason = status, reason
            return result
        robot.move_relative(command.move(gain, rotation_center_mm))
        move += 1


def averaged(looks: Sequence[tuple[Measurement, Command]]) -> tuple[Measurement, Command]:
    """One look from the frames taken at a pose: the mean command (and spread), and the last
    frame's measurement with the mean image error and mean offset (the stopping rule's input).
    A single look is returned as it is."""
    if len(looks) == 1:
        return looks[0]
    meas = [m for m, _ in looks]
    commands = [c for _, c in looks]
    spreads = [c.spread for c in commands]
    spread = None if any(s is None for s in spreads) else np.mean([s for s in spreads if s is not None], axis=0)
    command = Command(commands[-1].kind, np.mean([c.vector for c in commands], axis=0), spread)
    costs = [m.cost for m in meas]
    last = replace(
        meas[-1],
        image_error=float(np.mean([m.image_error for m in meas])),
        mean_offset=float(np.mean([m.mean_offset for m in meas])),
        cost=None if any(c is None for c in costs) else float(np.mean([c for c in costs if c is not None])),
    )
    return last, command


@dataclass(frozen=True)
class Checks:
    """What a settled outcome is judged on at one image: the positioner's input distance,
    spread and residual, each over its 99th percentile, the share of its reference features
    that agree and the share of those found there again over the whole image (None: a
    positioner without it, or a check that is off)."""

    input_distance_q99: float | None
    spread_q99: float | None
    residual_q99: float | None
    agreement: float | None = None
    global_match: float | None = None
    drift: tuple[float, int] | None = None  # the estimates' t statistic since the rule fired, and its axis
    image_error: tuple[float, str] | None = None  # the law's image error here, and its unit

    def outcome(self, cfg: ServoConfig, settled: str) -> tuple[str, str]:
        return outcome.settled_outcome(
            cfg,
            self.input_distance_q99,
            settled,
            self.spread_q99,
            self.residual_q99,
            self.agreement,
            self.global_match,
            self.drift,
            self.image_error,
        )


def _checks(
    positioner: Controller, meas: Measurement, command: Command, cfg: ServoConfig, since_settled: list[np.ndarray]
) -> Checks:
    return Checks(
        positioner.input_distance_q99(meas),
        positioner.spread_q99(command),
        positioner.residual_q99(meas),
        _agreement(positioner, meas),
        _global_match(positioner, meas, cfg),
        outcome.drift_t(since_settled) if cfg.max_drift_t is not None else None,
        (meas.image_error, meas.image_error_unit) if cfg.max_end_image_error is not None else None,
    )


def _since_settled(result: TrialResult, move: int, settled: str | None, command: Command) -> list[np.ndarray]:
    """The stage's estimates at the images since its rule first fired, this one's included
    (none before it fires)."""
    first = result.settled_move if result.settled_move is not None else (move if settled else None)
    if first is None:
        return []
    earlier = [s.estimate for s in result.steps if s.move >= first and s.estimate is not None]
    return [*earlier, command.vector]


def _global_match(positioner: Controller, meas: Measurement, cfg: ServoConfig) -> float | None:
    """The share of the positioner's agreeing features found there again over the whole image,
    if it can say (a windows law) and the check is on (``min_global_match``: it searches every
    window over the whole image)."""
    global_match = getattr(positioner, "global_match", None)
    if global_match is None or cfg.min_global_match is None:
        return None
    return global_match(meas, cfg.global_match_px)


def _agreement(positioner: Controller, meas: Measurement) -> float | None:
    """The share of the positioner's reference features that agree, if it counts them (a windows law)."""
    agreement = getattr(positioner, "agreement", None)
    return None if agreement is None else agreement(meas)


def _decide(
    meas: Measurement,
    command: Command,
    cfg: ServoConfig,
    moves_made: int,
    initial_error: float,
    settled: str | None,
    result: TrialResult,
    checks: Checks,
) -> tuple[str | None, str | None]:
    """The outcome at this image, or (None, None) to make another move."""
    if not np.all(np.isfinite(command.vector)):
        return outcome.DIVERGED, "the positioner's command is not finite"
    grown = outcome.growth_reason(cfg, moves_made, meas.image_error, initial_error, meas.image_error_unit)
    if grown:
        return outcome.DIVERGED, grown
    if settled and not cfg.run_to_max_moves:
        return checks.outcome(cfg, settled)
    if moves_made >= cfg.max_moves:
        result.move_limit = True
        if result.settled_move is not None:
            ran_on = f"{result.reason} at move {result.settled_move}; ran on to {cfg.max_moves} moves"
            return checks.outcome(cfg, ran_on)
        return outcome.MAX_MOVES, f"stopped after {cfg.max_moves} moves"
    return None, None


def _ended_without_command(
    result: TrialResult, step: Step, reason: str, on_step: Callable[[Step], None] | None, at_start: bool
) -> TrialResult:
    """End a trial at an image that gave no command (no view, or no descriptor): ``no_start``
    at the trial's first image, ``diverged`` after a move."""
    result.steps.append(step)
    if on_step:
        on_step(step)
    result.status, result.reason = (outcome.NO_START if at_start else outcome.DIVERGED), reason
    return result


def _ready(nxt: Controller, share: float) -> Callable[[StereoFrame], str | None]:
    """Whether ``nxt`` sees at least ``share`` of its reference features agree in a frame."""
    agreement = getattr(nxt, "agreement", None)
    if agreement is None:
        raise ControllerError(f"hand_over_agreement: the {nxt.stage} stage's positioner counts no features that agree")

    best = [0.0]

    def ready(frame: StereoFrame) -> str | None:
        try:
            seen = agreement(nxt.measure(frame))
        except DescriptorError:
            seen = 0.0
        if seen >= share:
            return f"handed over: the {nxt.stage} stage sees {seen:.0%} of its features agree"
        if best[0] >= share / 2 and seen < best[0]:
            return (
                f"handed over: the {nxt.stage} stage sees {seen:.0%} of its features agree, fewer than "
                f"the {best[0]:.0%} of the image before (the stage leads away from the reference)"
            )
        best[0] = max(best[0], seen)
        return None

    return ready


HAND_OVER = ("converged", "settled")


def run_stages(
    robot: Robot,
    positioners: Sequence[Controller],
    configs: Sequence[ServoConfig],
    rotation_center_mm: float,
    on_step: Callable[[Step], None] | None = None,
    hand_over: str = "converged",
    hand_over_agreement: float | None = None,
) -> TrialResult:
    """Controllers in turn (section 5: coarse, then fine), each until its moves settle or its limit.

    ``hand_over="converged"``: a stage hands over when it converged or reached its move limit;
    one that ended in any other outcome ends the trial. ``"settled"``: it also hands over where
    its rule fired but its checks failed (extrapolated, uncertain, stalled, changed, aliased,
    unsettled): the next law
    starts from there and its own checks judge the end. A stage that diverged or could not
    start ends the trial either way. Each step carries its stage; the result's status and
    settled move are the last stage's, and ``switch_move`` is the move at which it took over.

    ``hand_over_agreement``: a stage also hands over at the first image where the next stage's
    positioner sees at least this share of its reference features agree (its ``agreement``):
    the next law can take over from there, and the stage would only carry on to its own fixed
    point (under an occluder, a biased one).
    """
    if hand_over not in HAND_OVER:
        raise ValueError(f"hand_over must be one of {HAND_OVER}, got {hand_over!r}")
    if len(positioners) == 1:
        return run_trial(robot, positioners[0], configs[0], rotation_center_mm, on_step)
    result = TrialResult()
    first = 0
    for i, (positioner, cfg) in enumerate(zip(positioners, configs)):
        ready = None
        if hand_over_agreement is not None and i + 1 < len(positioners):
            ready = _ready(positioners[i + 1], hand_over_agreement)
        part = run_trial(robot, positioner, cfg, rotation_center_mm, on_step, first_move=first, ready=ready)
        result.steps += part.steps
        last = i == len(positioners) - 1
        if last:
            result.status, result.settled_move = part.status, part.settled_move
            result.switch_move, result.move_limit = first, part.move_limit
            result.reason += f"{positioner.stage} stage: {part.reason}"
            return result
        ending: tuple[str, ...] = (outcome.DIVERGED, outcome.NO_START)
        if hand_over == "converged":
            ending += tuple(o for o in outcome.SETTLED_OUTCOMES if o != outcome.CONVERGED)
        if part.status in ending:
            result.status, result.reason = part.status, f"{positioner.stage} stage: {part.reason}"
            result.switch_move = part.movements
            return result
        handed = {
            outcome.CONVERGED: "settled",
            outcome.MAX_MOVES: f"reached its {cfg.max_moves} moves",
        }.get(part.status, f"settled {part.status}")
        result.reason += f"{positioner.stage} stage {handed} at move {part.movements}; "
        first = part.movements
    raise AssertionError("unreachable")


def step_row(step: Step) -> dict[str, Any]:
    """A flat record of a step for the trials table (no wall-clock time: the table is byte-stable)."""
    row: dict[str, Any] = {"move": step.move, "stage": step.stage}
    for i, a in enumerate(AXES):
        row[f"true_{a}"] = float(step.true_displacement[i])
    for prefix, vec in (("estimate", step.estimate), ("commanded", step.commanded), ("spread", step.spread)):
        for i, a in enumerate(AXES):
            row[f"{prefix}_{a}"] = None if vec is None else float(vec[i])
    row[step.image_error_name] = _none_if_nan(step.image_error)
    row["mean_offset"] = _none_if_nan(step.mean_offset)
    row["mean_offset_change"] = _none_if_nan(step.mean_offset_change)
    if step.cost is not None:  # a law with a cost of its own (the networks have none)
        row["cost"] = _none_if_nan(step.cost)
    row["verdict"] = step.verdict
    return row


def _none_if_nan(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)
