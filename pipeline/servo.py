"""The static look-and-move servo of section 2.3.

Each iteration: capture a stereo pair, compute the descriptors, feed their offsets from the
reference to the network, and command the move that would bring the rig back to the
reference if the network's estimate were exact (scaled by the gain). The paper's stopping
rule ends a trial when the *mean* of the image offsets changes by less than a threshold
between two iterations (0.001 px in the paper); since sensor noise keeps that change above
such a threshold, a trial also stops once the change has stopped decreasing for
``stall_moves`` moves (the paper's "no further convergence could be observed", §3.4). A move
limit bounds every trial; ``run_to_max_moves`` makes every trial use it (the paper's 10-move
trials of tables 2–4), with ``settle_gain`` for the moves after the rule fired.
:func:`run_two_stage` chains a coarse and a fine positioner (section 5).

A trial *diverges*, and is recorded as such with its reason, when the robot has no view
(:class:`~pipeline.errors.NoViewError`: the simulator with part of the scene behind the
camera), the descriptor cannot be
computed (the object left the view, or its values are not finite), the network's output is
not finite, a commanded step exceeds the safety limits, or the image error grows beyond
``divergence_factor`` times its initial value. A trial whose rule fired but whose final
network input lies off the training data (``max_input_distance_q99``) is *extrapolated*:
the loop stalled at a false fixed point of the network, not at the reference.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from pipeline.config import ServoConfig
from pipeline.descriptors import Descriptor, checked_values
from pipeline.errors import DescriptorError, NoViewError, RobotError
from pipeline.geometry import AXES, Pose, displacement_to_pose, move_between, pose_to_displacement, servo_move
from pipeline.model import PoseRegressor
from pipeline.robots import Robot, StereoFrame


@dataclass
class Measurement:
    """What the servo sees in one frame."""

    values: dict[str, np.ndarray]  # descriptor vector per camera
    offsets: np.ndarray  # network input: values − reference values, in model column order
    image_error_px: float
    mean_offset: float


@dataclass
class Positioner:
    """A trained regressor with its descriptor and reference: frame → displacement estimate."""

    regressor: PoseRegressor
    descriptor: Descriptor
    cameras: tuple[str, ...]
    reference_states: dict[str, dict[str, Any]]
    reference_values: dict[str, np.ndarray]
    source: str = "image"  # or "projection": use the simulator's exact keypoint projections
    stage: str = "coarse"

    @staticmethod
    def from_regressor(regressor: PoseRegressor, descriptor: Descriptor, stage: str = "coarse") -> "Positioner":
        info = regressor.info
        ref = info["reference"]
        cams = tuple(info["cameras"])
        return Positioner(
            regressor=regressor,
            descriptor=descriptor,
            cameras=cams,
            reference_states={c: ref[c]["state"] for c in cams},
            reference_values={c: np.asarray(ref[c]["values"], dtype=np.float64) for c in cams},
            source=info.get("source", "image"),
            stage=stage,
        )

    def measure(self, frame: StereoFrame) -> Measurement:
        values: dict[str, np.ndarray] = {}
        errors = []
        for cam in self.cameras:
            if self.source == "projection":
                if cam not in frame.keypoints_px:
                    raise DescriptorError(f"camera {cam}: no exact projections in this frame")
                v = self.descriptor.compute_from_points(frame.keypoints_px[cam], self.reference_states[cam])
            else:
                v = self.descriptor.compute(frame.images[cam], self.reference_states[cam])
            values[cam] = v = checked_values(self.descriptor, v)
            errors.append(self.descriptor.image_error_px(v, self.reference_values[cam]))
        offsets = np.concatenate([values[c] - self.reference_values[c] for c in self.cameras])
        if not np.all(np.isfinite(offsets)):
            raise DescriptorError("descriptor offsets are not finite")
        return Measurement(values, offsets, float(np.mean(errors)), float(offsets.mean()))

    def estimate(self, measurement: Measurement, subtract_reference: bool = False) -> np.ndarray:
        """The network's displacement estimate (mm, deg) for a measurement.

        ``subtract_reference`` removes the network's output at zero offsets (the reference
        image itself): the network's bias at the reference, which would otherwise be where
        the loop settles.
        """
        estimate = self.regressor.predict(measurement.offsets)
        if subtract_reference:
            estimate = estimate - self.regressor.predict(np.zeros_like(measurement.offsets))
        return estimate


@dataclass
class Step:
    """One iteration of a trial: the image after ``move`` moves, and what was done about it."""

    move: int
    stage: str
    true_displacement: np.ndarray  # ground truth at this image (mm, deg)
    estimate: np.ndarray | None  # network output (mm, deg)
    commanded: np.ndarray | None  # the move sent, as a change of displacement (mm, deg)
    image_error_px: float
    mean_offset: float
    mean_offset_change: float
    compute_ms: float  # descriptor + network for this image
    frame: StereoFrame | None = None
    measurement: Measurement | None = None


@dataclass
class TrialResult:
    steps: list[Step] = field(default_factory=list)
    status: str = "max_moves"  # 'converged', 'extrapolated', 'max_moves' or 'diverged'
    reason: str = ""
    settled_move: int | None = None  # first move at which the stopping rule fired
    switch_move: int | None = None  # two-stage trials: the move at which the fine stage took over

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def movements(self) -> int:
        return self.steps[-1].move if self.steps else 0

    @property
    def final_error(self) -> np.ndarray:
        return self.steps[-1].true_displacement


def _truth(robot: Robot, center_mm: float) -> np.ndarray:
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
        raise RobotError("the robot does not report its pose (pose() is None); evaluate needs it "
                         "to place each trial at its initial displacement")
    robot.move_relative(move_between(current, displacement_to_pose(displacement, center_mm)))


def run_trial(
    robot: Robot,
    positioner: Positioner,
    cfg: ServoConfig,
    rotation_center_mm: float,
    on_step: Callable[[Step], None] | None = None,
    first_move: int = 0,
) -> TrialResult:
    """Servo from wherever the robot is until the stopping rule, the move limit or divergence."""
    result = TrialResult()
    prev_mean: float | None = None
    last_change = float("inf")  # the change seen at the previous image
    stalled = 0  # consecutive moves whose change of the mean offset did not decrease
    initial_error: float | None = None
    move = first_move
    while True:
        truth = _truth(robot, rotation_center_mm)
        try:
            frame = robot.capture()  # the stereo pair: Rerun shows both cameras even for mono models
        except NoViewError as err:  # e.g. the last move put part of the scene behind the camera
            return _diverged_without_estimate(result, Step(move, positioner.stage, truth, None, None, float("nan"),
                                                           float("nan"), float("nan"), 0.0), f"no view: {err}", on_step)
        t0 = time.perf_counter()
        try:
            meas = positioner.measure(frame)
            estimate = positioner.estimate(meas, cfg.subtract_reference_estimate)
        except DescriptorError as err:
            step = Step(move, positioner.stage, truth, None, None, float("nan"), float("nan"),
                        float("nan"), (time.perf_counter() - t0) * 1e3, frame)
            return _diverged_without_estimate(result, step, f"descriptor failed: {err}", on_step)
        compute_ms = (time.perf_counter() - t0) * 1e3
        change = abs(meas.mean_offset - prev_mean) if prev_mean is not None else float("nan")
        if prev_mean is not None:
            stalled = stalled + 1 if change >= last_change else 0
            reason_change = f"{change:.2g} after {last_change:.2g}"
            last_change = change
        step = Step(move, positioner.stage, truth, estimate, None, meas.image_error_px,
                    meas.mean_offset, change, compute_ms, frame, meas)
        result.steps.append(step)
        if initial_error is None:
            initial_error = meas.image_error_px

        status = reason = None
        settled = None
        if cfg.stop_rule == "mean_offset_change" and prev_mean is not None and change < cfg.stop_threshold:
            settled = f"mean offset changed by {change:.2g} < {cfg.stop_threshold:g}"
        elif cfg.stop_rule == "mean_offset_change" and cfg.stall_moves and stalled >= cfg.stall_moves:
            settled = f"mean offset change stopped decreasing ({reason_change})"
        if settled and result.settled_move is None:
            result.settled_move, result.reason = move, settled
        if not np.all(np.isfinite(estimate)):
            status, reason = "diverged", "network output is not finite"
        elif move - first_move >= 2 and meas.image_error_px > cfg.divergence_factor * max(initial_error, 1.0):
            status, reason = "diverged", (
                f"image error grew to {meas.image_error_px:.1f} px from {initial_error:.1f} px")
        elif settled and not cfg.run_to_max_moves:
            status, reason = _converged_or_extrapolated(positioner, meas, cfg, settled)
        elif move - first_move >= cfg.max_moves:
            if result.settled_move is not None:
                status, reason = _converged_or_extrapolated(positioner, meas, cfg, (
                    f"{result.reason} at move {result.settled_move}; ran on to {cfg.max_moves} moves"))
            else:
                status, reason = "max_moves", f"stopped after {cfg.max_moves} moves"
        gain = cfg.gain
        if result.settled_move is not None:
            since = move - result.settled_move
            gain = cfg.settle_gain / (since + 1) if cfg.settle_schedule == "harmonic" else cfg.settle_gain
        if status is None:
            commanded = -gain * estimate
            if (np.abs(commanded[:3]).max() > cfg.max_step_mm
                    or np.abs(commanded[3:]).max() > cfg.max_step_deg):
                status, reason = "diverged", (
                    f"commanded step {np.round(commanded, 1).tolist()} exceeds the safety limits")
            else:
                step.commanded = commanded
        if on_step:
            on_step(step)
        if status is not None:
            result.status, result.reason = status, reason
            return result
        robot.move_relative(servo_move(estimate, rotation_center_mm, gain))
        prev_mean = meas.mean_offset
        move += 1


def _diverged_without_estimate(result: TrialResult, step: Step, reason: str,
                               on_step: Callable[[Step], None] | None) -> TrialResult:
    """End a trial at an image that gave no estimate (no view, or no descriptor)."""
    result.steps.append(step)
    if on_step:
        on_step(step)
    result.status, result.reason = "diverged", reason
    return result


def _converged_or_extrapolated(positioner: Positioner, meas: Measurement, cfg: ServoConfig,
                               settled: str) -> tuple[str, str]:
    """A settled trial's outcome: converged, unless the network's input is off its training data."""
    limit = cfg.max_input_distance_q99
    ratio = None if limit is None else positioner.regressor.input_distance_q99(meas.offsets)
    if ratio is not None and ratio > limit:
        return "extrapolated", (f"settled where the network extrapolates: its input is {ratio:.2f} × the "
                                f"test split's 99th-percentile distance from the training inputs "
                                f"(limit {limit:g}); {settled}")
    return "converged", settled


def run_two_stage(
    robot: Robot,
    coarse: Positioner,
    fine: Positioner,
    coarse_cfg: ServoConfig,
    fine_cfg: ServoConfig,
    rotation_center_mm: float,
    on_step: Callable[[Step], None] | None = None,
) -> TrialResult:
    """Section 5: the coarse positioner until its moves settle (or its move limit), then the fine.

    Each step carries its stage; the result's status and settled move are the fine stage's,
    and ``switch_move`` is the move at which the fine stage took over.
    """
    first = run_trial(robot, coarse, coarse_cfg, rotation_center_mm, on_step)
    result = TrialResult(steps=list(first.steps))
    result.switch_move = first.movements
    if first.status in ("diverged", "extrapolated"):
        result.status, result.reason = first.status, f"coarse stage: {first.reason}"
        return result
    second = run_trial(robot, fine, fine_cfg, rotation_center_mm, on_step, first_move=first.movements)
    result.steps += second.steps
    result.status, result.settled_move = second.status, second.settled_move
    handed = "settled" if first.status == "converged" else f"reached its {coarse_cfg.max_moves} moves"
    result.reason = f"coarse stage {handed} at move {first.movements}; fine stage: {second.reason}"
    return result


def step_row(step: Step) -> dict[str, Any]:
    """A flat record of a step for the trials table."""
    row: dict[str, Any] = {"move": step.move, "stage": step.stage}
    for i, a in enumerate(AXES):
        row[f"true_{a}"] = float(step.true_displacement[i])
    for prefix, vec in (("estimate", step.estimate), ("commanded", step.commanded)):
        for i, a in enumerate(AXES):
            row[f"{prefix}_{a}"] = None if vec is None else float(vec[i])
    row["image_error_px"] = _none_if_nan(step.image_error_px)
    row["mean_offset"] = _none_if_nan(step.mean_offset)
    row["mean_offset_change"] = _none_if_nan(step.mean_offset_change)
    row["compute_ms"] = float(step.compute_ms)
    return row


def _none_if_nan(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


__all__ = ["Measurement", "Positioner", "Step", "TrialResult", "place_robot", "run_trial", "step_row", "Pose"]
