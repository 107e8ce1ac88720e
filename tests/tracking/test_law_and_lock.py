"""The continuous law closed around the simulated robot, with an exact positioner; the gain; the lock rule."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.camera import CameraConfig, SensorConfig, SensorModel, StereoRig
from pipeline.controllers.interface import Command, Measurement
from pipeline.robots.sim_velocity import SimVelocityRobot
from pipeline.robots.velocity import CheckedVelocityRobot, VelocityRobotConfig
from pipeline.scenes import build_scene
from pipeline.scenes.points4 import Points4Scene
from pipeline.tracking import lock
from pipeline.tracking.filter import FilterConfig
from pipeline.tracking.gain import GainConfig, gain_per_s
from pipeline.tracking.law import ContinuousLaw
from pipeline.tracking.lock import LockConfig
from pipeline.tracking.loop import run_tracking_trial, true_error
from pipeline.tracking.target import ConveyorTarget, trajectory

CENTER = 750.0


class Exact:
    """A positioner that reads the true error off the simulator (the law's test, not a peer's)."""

    cameras, stage, image_error_name = ("left",), "coarse", "image_error_px"

    def __init__(self, robot):
        self.robot = robot

    def measure(self, frame):
        return Measurement(true_error(self.robot, CENTER)[0], 0.0, "px", 0.0)

    def command(self, m):
        return Command("displacement", m.feature_error)


def follow(compensation: str, speed: float, latency: int, lam: float = 3.0):
    sim = SimVelocityRobot(
        scene=build_scene(Points4Scene(kind="points4")),
        rig=StereoRig.from_config(CameraConfig()),
        sensor=SensorModel.from_config(SensorConfig()),
        repeatability_mm=0.0,
        repeatability_deg=0.0,
        seed=0,
        velocity=VelocityRobotConfig(latency_frames=latency),
    )
    robot = CheckedVelocityRobot(sim, "sim", (128, 128))
    robot.set_target_motion(
        trajectory(ConveyorTarget(kind="conveyor", seed=5, heading_spread_deg=40.0), speed, 0, CENTER, 6.0)
    )
    law = ContinuousLaw(
        compensation, GainConfig(lambda_per_s=lam), FilterConfig(), robot.frame_period_s, latency, CENTER
    )
    cfg = LockConfig(transient_s=3.0, lock_mm=1.0, lock_deg=0.5, lost_ratio=10.0)
    return run_tracking_trial(robot, Exact(sim), law, cfg, (50.0, 3.0), 6.0, CENTER)


@pytest.mark.parametrize("latency", [0, 2])
def test_the_plain_law_trails_a_conveyor_by_v_over_lambda(latency):
    # e_{k+1} = e_k + v Δ − λ Δ e_{k−L}: at the steady state e = v / λ, whatever the latency
    result = follow("none", 30.0, latency)
    steady = np.array([f.error for f in result.frames if f.time_s >= 3.0])
    along = np.linalg.norm(steady[:, :3], axis=1)
    assert np.allclose(along, 30.0 / 3.0, rtol=2e-3)
    assert result.status == lock.TRAILING


@pytest.mark.parametrize("latency", [0, 2])
def test_compensation_takes_the_lag_away(latency):
    result = follow("kalman", 30.0, latency)
    steady = np.array([f.error for f in result.frames if f.time_s >= 3.0])
    assert np.abs(steady[:, :3]).max() < 0.05 and np.abs(steady[:, 3:]).max() < 1e-3
    assert result.status == lock.LOCKED
    ff = np.array([f.law.feedforward for f in result.frames if f.time_s >= 3.0])
    assert np.allclose(np.linalg.norm(ff[:, :3], axis=1), 30.0, rtol=1e-2)  # the belt's speed, fed forward


def test_the_adaptive_gain_is_vispss():
    cfg = GainConfig(kind="adaptive", lambda_per_s=4.0, at_infinity_per_s=0.4, slope_at_zero_per_s=30.0)
    assert gain_per_s(cfg, np.zeros(6)) == pytest.approx(4.0)
    assert gain_per_s(cfg, np.full(6, 1e6)) == pytest.approx(0.4)
    h = 1e-7  # slope at zero: λ'₀, in the error's largest axis
    assert (gain_per_s(cfg, np.array([h, 0, 0, 0, 0, 0])) - 4.0) / h == pytest.approx(-30.0, rel=1e-4)
    assert gain_per_s(GainConfig(lambda_per_s=2.5), np.ones(6)) == 2.5


def test_the_lock_rule():
    cfg = LockConfig(transient_s=1.0, lock_mm=1.0, lock_deg=0.5)
    times = np.arange(0.0, 3.0, 0.5)
    errors = np.zeros((6, 6))
    errors[:2, 0] = 2.0  # out of the band until 1 s
    assert lock.lock_time_s(cfg, times, errors) == 1.0
    assert lock.outcome(cfg, False, 1.0) == lock.LOCKED
    errors[3, 4] = 0.6  # out again at 1.5 s (rotation)
    assert lock.lock_time_s(cfg, times, errors) == 2.0 and lock.outcome(cfg, False, 2.0) == lock.TRAILING
    errors[-1, 2] = 1.5
    assert lock.lock_time_s(cfg, times, errors) is None and lock.outcome(cfg, True, None) == lock.LOST
    assert lock.lost_reason(cfg, np.array([0, 0, 80.0, 0, 0, 0]), (25.0, 15.0)) is not None
    assert lock.lost_reason(cfg, np.array([0, 0, 70.0, 0, 0, 44.0]), (25.0, 15.0)) is None
