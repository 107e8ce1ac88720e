"""One tracking trial at camera rate: capture, measure, command a twist, until the end or the loss.

Each frame: the robot's next image and its reported pose at it; the positioner's measurement
and command (the same ``measure``/``command`` as the look-and-move loop's,
:mod:`pipeline.controllers.interface`); its error screw; the law's twist (:mod:`.law`); the
lock rule's loss check on the true error (:mod:`.lock`); the twist sent. The robot is in
velocity control for the trial and brought to rest at its end, whatever ends it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.controllers.interface import Controller, Measurement
from pipeline.errors import DescriptorError, NoViewError
from pipeline.geometry import Pose, pose_to_displacement
from pipeline.robots import StereoFrame
from pipeline.tracking import lock
from pipeline.tracking.law import ContinuousLaw, LawOutput, estimate_screw, screw_as_displacement
from pipeline.tracking.lock import LockConfig


@dataclass
class TrackFrame:
    """One frame of a trial: what was true, seen, estimated and commanded (mm, deg; per second)."""

    frame: int
    time_s: float
    error: np.ndarray  # the rig's true pose relative to the moving reference (NaN: unknown)
    rig: Pose | None  # the rig's executed pose in W (ground truth), else the reported one
    target: Pose | None  # the object's (the reference's) pose in W, if the backend knows it
    estimate: np.ndarray | None = None  # the positioner's estimate of ``error``
    law: LawOutput | None = None
    image_error: float = math.nan
    image_error_name: str = "image_error_px"
    images: StereoFrame | None = None
    measurement: Measurement | None = None


@dataclass
class TrackingResult:
    frames: list[TrackFrame] = field(default_factory=list)
    status: str = lock.TRAILING
    reason: str = ""
    lock_time_s: float | None = None
    scored_against: str = "truth"  # or "estimate": a backend without ground truth

    @property
    def lost(self) -> bool:
        return self.status == lock.LOST


def true_error(robot: Any, rotation_center_mm: float) -> tuple[np.ndarray, Pose | None, Pose | None]:
    """The rig's pose relative to the moving reference (mm, deg), the rig's and the object's
    poses in W: ground truth where the backend has it, else NaN and the reported pose."""
    rig = getattr(robot, "true_pose", None)
    target = getattr(robot, "true_target_pose", None)
    if rig is None or target is None:
        return np.full(6, np.nan), rig if rig is not None else robot.pose(), target
    return pose_to_displacement(target.inverse() @ rig, rotation_center_mm), rig, target


def run_tracking_trial(
    robot: Any,
    positioner: Controller,
    law: ContinuousLaw,
    lock_cfg: LockConfig,
    ranges: tuple[float, float],
    duration_s: float,
    rotation_center_mm: float,
    on_frame: Callable[[TrackFrame], None] | None = None,
) -> TrackingResult:
    """Track from wherever the robot is for ``duration_s``, or until the object is lost.

    ``robot``: a velocity-controlled backend (:class:`pipeline.robots.velocity.CheckedVelocityRobot`);
    ``ranges``: the positioner's training ranges (± mm, ± deg), which bound the loss check.
    """
    result = TrackingResult()
    period = robot.frame_period_s
    frames = int(math.floor(duration_s / period + 1e-9)) + 1  # t = 0, Δ, …, duration
    name = positioner.image_error_name
    robot.start_velocity_control()
    try:
        for k in range(frames):
            t = k * period
            try:
                images = robot.capture()
            except NoViewError as err:
                error, rig, target = true_error(robot, rotation_center_mm)
                _lost(result, TrackFrame(k, t, error, rig, target, image_error_name=name), f"no view: {err}", on_frame)
                break
            error, rig, target = true_error(robot, rotation_center_mm)
            step = TrackFrame(k, t, error, rig, target, image_error_name=name, images=images)
            try:
                meas = positioner.measure(images)
                command = positioner.command(meas)
            except DescriptorError as err:
                _lost(result, step, f"no measurement: {err}", on_frame)
                break
            step.measurement, step.image_error = meas, meas.image_error
            if not np.all(np.isfinite(command.vector)):
                _lost(result, step, "the positioner's command is not finite", on_frame)
                break
            screw = estimate_screw(command, rotation_center_mm)
            step.estimate = (
                command.vector.copy()
                if command.kind == "displacement"
                else screw_as_displacement(screw, rotation_center_mm)
            )
            if not np.all(np.isfinite(error)):  # no ground truth: scored against the estimate
                result.scored_against = "estimate"
                step.error = step.estimate
            step.law = law.command(screw, robot.pose())
            reason = lock.lost_reason(lock_cfg, step.error, ranges)
            if reason is not None:
                _lost(result, step, reason, on_frame)
                break
            result.frames.append(step)
            if on_frame:
                on_frame(step)
            robot.set_velocity(step.law.twist)
    finally:
        robot.stop_velocity_control()
    times = np.array([f.time_s for f in result.frames])
    errors = np.array([f.error for f in result.frames]).reshape(-1, 6)
    result.lock_time_s = None if result.lost else lock.lock_time_s(lock_cfg, times, errors)
    result.status = lock.outcome(lock_cfg, result.lost, result.lock_time_s)
    if not result.lost:
        where = "" if result.lock_time_s is None else f", in the lock band from {result.lock_time_s:.2f} s"
        result.reason = f"followed for {duration_s:g} s{where}"
    return result


def _lost(result: TrackingResult, step: TrackFrame, reason: str, on_frame: Callable | None) -> None:
    result.frames.append(step)
    if on_frame:
        on_frame(step)
    result.status, result.reason = lock.LOST, f"lost at {step.time_s:.2f} s: {reason}"
