"""The object's paths: each kind starts at the reference, moves at the experiment's speed, and is seeded."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.tracking.target import ConveyorTarget, SinusoidTarget, StopAndGoTarget, trajectory

KINDS = [
    ConveyorTarget(kind="conveyor", seed=1, heading_deg=10.0, heading_spread_deg=30.0),
    SinusoidTarget(kind="sinusoid", seed=2, period_s=1.5, rotation_deg_per_mm=0.2),
    StopAndGoTarget(kind="stop_and_go", seed=3, accel_mm_s2=300.0, go_s=[0.5, 1.0], stop_s=[0.2, 0.4]),
]
TIMES = np.arange(0.0, 6.0, 0.01)


@pytest.mark.parametrize("cfg", KINDS, ids=lambda c: c.kind)
def test_a_path_starts_at_the_reference_and_peaks_at_its_speed(cfg):
    path = trajectory(cfg, 40.0, trial=0, rotation_center_mm=550.0, duration_s=6.0)
    assert np.allclose(path.displacement_at(0.0), 0.0) and np.allclose(path.pose_at(0.0).as_matrix(), np.eye(4))
    p = np.array([path.displacement_at(t) for t in TIMES])
    speed = np.linalg.norm(np.diff(p[:, :3], axis=0), axis=1) / 0.01
    assert speed.max() == pytest.approx(40.0, rel=2e-3)
    if cfg.kind != "sinusoid":
        assert np.allclose(p[:, 2:], 0.0)  # in the table plane, no rotation
        heading = np.degrees(np.arctan2(p[-1, 1], p[-1, 0]))
        assert abs(heading - cfg.heading_deg) <= cfg.heading_spread_deg
    else:
        assert np.abs(p[:, 3:]).max() > 0.1  # it turns too


@pytest.mark.parametrize("cfg", KINDS, ids=lambda c: c.kind)
def test_a_trial_follows_the_same_path_at_every_speed_and_another_trial_another(cfg):
    slow = trajectory(cfg, 10.0, trial=2, rotation_center_mm=550.0, duration_s=6.0)
    fast = trajectory(cfg, 30.0, trial=2, rotation_center_mm=550.0, duration_s=6.0)
    other = trajectory(cfg, 30.0, trial=3, rotation_center_mm=550.0, duration_s=6.0)
    a = np.array([slow.displacement_at(t)[:3] for t in TIMES])
    b = np.array([fast.displacement_at(t)[:3] for t in TIMES])
    if cfg.kind == "conveyor":
        assert np.allclose(3 * a, b)
    assert slow.describe()["kind"] == cfg.kind
    assert not np.allclose(b, [other.displacement_at(t)[:3] for t in TIMES])


def test_stop_and_go_stands_still_between_its_runs():
    cfg = KINDS[2]
    path = trajectory(cfg, 40.0, trial=0, rotation_center_mm=550.0, duration_s=6.0)
    cruise, stop = path.phases[0]
    ramp = 40.0 / cfg.accel_mm_s2
    stopped_at = 2 * ramp + cruise
    d = [path.distance_at(stopped_at + u) for u in np.linspace(0.0, stop, 5)]
    assert np.allclose(d, d[0]) and d[0] == pytest.approx(40.0 * (ramp + cruise))
    assert path.distance_at(stopped_at + stop + 0.1) > d[0]
