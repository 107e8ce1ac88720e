"""The track stage: tracking trials of a network and a peer, their outputs, and their bytes
whatever the worker count."""

from __future__ import annotations

import json
import os
import shutil

import polars as pl
import pytest
from conftest import tiny_params_dict
from rrd_contents import blueprints, recordings, rows, verify

from pipeline.config import parse_params
from pipeline.errors import ParamsError
from pipeline.stages.build import build
from pipeline.stages.track import track

OUTPUTS = (
    "data/tracking/tracking_points4.parquet",
    "data/metrics/tracking/tracking_points4.json",
    "data/plots/tracking/tracking_points4.png",
    "recordings/tracking/tracking_points4.rrd",
)


def tiny_tracking() -> dict:
    d = tiny_params_dict()
    e = d["tracking_experiments"]["tracking_points4"]
    e.update(positioners=["points4_points", "points4_ibvs"], speeds_mm_s=[0.0, 60.0], trials=1)
    e["tracking"] = {**e.get("tracking", {}), "duration_s": 1.0, "lock": {"transient_s": 0.4}}
    return d


@pytest.fixture
def project(trained_points4, tmp_path):
    root = tmp_path / "project"
    shutil.copytree(trained_points4, root)
    cwd = os.getcwd()
    os.chdir(root)
    build(parse_params(tiny_params_dict()), ["points4_ibvs"])
    yield root
    os.chdir(cwd)


@pytest.mark.slow
def test_track_writes_every_output_and_the_same_bytes_whatever_the_number_of_workers(project):
    params = parse_params(tiny_tracking())
    written = []
    for workers in (1, 2):
        m = track(params, "tracking_points4", progress=False, workers=workers)
        written.append(tuple(open(p, "rb").read() for p in OUTPUTS))
    assert written[0] == written[1]
    runs = m["runs"]
    assert sorted(runs) == [
        "points4_ibvs/kalman",
        "points4_ibvs/none",
        "points4_points/kalman",
        "points4_points/none",
    ]
    for run in runs.values():
        assert sorted(run["speeds"]) == ["0", "60"]
        for s in run["speeds"].values():
            assert {"converged_fraction", "steady_rms", "lag_s", "lock_time_s", "outcomes"} <= set(s)
            assert sorted(s["steady_rms"]) == ["rx", "ry", "rz", "tx", "ty", "tz"]
    assert json.loads(open(OUTPUTS[1]).read()) == m
    frames = pl.read_parquet(OUTPUTS[0])
    assert frames.height == sum(
        len(g) for _, g in frames.group_by(["positioner", "compensation", "speed_mm_s", "trial"])
    )
    assert set(frames["frame_period_s"].to_list()) == {0.04} and set(frames["latency_frames"].to_list()) == {2}
    # the plain law trails the belt; the compensated one does not
    plain = runs["points4_points/none"]["speeds"]["60"]["steady_rms_worst"]["mm"]
    compensated = runs["points4_points/kalman"]["speeds"]["60"]["steady_rms_worst"]["mm"]
    assert compensated < plain / 2


@pytest.mark.slow
def test_the_recording_holds_a_trial_a_store_on_the_time_timeline(project):
    track(parse_params(tiny_tracking()), "tracking_points4", progress=False, workers=1)
    rrd = project / OUTPUTS[-1]
    assert verify(rrd).returncode == 0, verify(rrd).stderr
    assert blueprints(rrd) == ["tracking_points4.layout"]
    ids = recordings(rrd)
    assert sorted(ids) == sorted(
        f"{p}-{c}-v{v}-trial000"
        for p in ("points4_points", "points4_ibvs")
        for c in ("kalman", "none")
        for v in (0, 60)
    )
    got = rows(rrd, "points4_points-kalman-v60-trial000", timeline="frame")
    entities = {r.entity.lstrip("/") for r in got}
    for entity in (
        "world/object",
        "world/rig",
        "world/object_path",
        "world/rig_path",
        "outcome",
        "events",
        "plots/error_T_mm/true",
        "plots/twist_T_mm_s/feedforward",
        "plots/target_rate_T_mm_s/filtered",
        "world/rig/left/image",
        "reference/left/image",
    ):
        assert entity in entities, entity
    images = [r.time for r in got if r.entity.lstrip("/") == "world/rig/left/image" and r.time is not None]
    assert images == list(range(0, 26, 5))  # one frame in image_every_frames


def test_an_unknown_target_or_positioner_is_named(project):
    d = tiny_tracking()
    d["tracking_experiments"]["tracking_points4"]["target"] = "belt"
    d["tracking_experiments"]["tracking_points4"]["positioners"] = ["points4_points", "points4_nn"]
    with pytest.raises(ParamsError) as err:
        parse_params(d)
    assert "tracking_experiments.tracking_points4.target: unknown target 'belt'" in str(err.value)
    assert "tracking_experiments.tracking_points4.positioners: unknown model 'points4_nn'" in str(err.value)
