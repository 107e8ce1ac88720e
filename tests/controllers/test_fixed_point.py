"""The neural positioner's fixed point is the reference: captures about the reference (standing
or in mirrored pairs of small moves) averaged into the reference, each network's mean error
there stored and subtracted by the servo; an ensemble's mean and spread; the uncertain outcome."""

import os

import numpy as np
import polars as pl
import pytest
from conftest import tiny_params_dict

from pipeline.config import parse_params
from pipeline.controllers.interface import Command
from pipeline.controllers.neural import NeuralPositioner
from pipeline.dataset import feature_columns, network_arrays
from pipeline.model import PoseRegressor
from pipeline.recording.reader import read_recording
from pipeline.servo import outcome
from pipeline.servo.settings import ServoConfig
from pipeline.stages.acquire import acquire
from pipeline.stages.featurize import featurize
from pipeline.stages.train import train

REPEATS = 6


def _params(jitter: bool):
    d = tiny_params_dict()
    d["datasets"]["points4"].update(
        train=120,
        test=30,
        reference_repeats=REPEATS,
        reference_jitter_mm=0.5 if jitter else 0.0,
        reference_jitter_deg=0.05 if jitter else 0.0,
    )
    d["models"]["points4_points"].update(epochs=20, networks=3)
    return parse_params(d)


@pytest.fixture(scope="module", params=[False, True], ids=["standing", "jittered"])
def project(request, tmp_path_factory):
    root = tmp_path_factory.mktemp("fixed_point")
    params = _params(request.param)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        acquire(params, "points4", progress=False)
        featurize(params, "points4", progress=False)
        train(params, "points4_points", progress=False)
        yield root, params, request.param
    finally:
        os.chdir(cwd)


def test_captures_about_the_reference_are_recorded(project):
    root, _params, jittered = project
    rec = read_recording(root / "recordings/acquire/points4.mcap")
    assert [s.split for s in rec.samples[: 1 + REPEATS]] == ["reference"] + ["reference_repeat"] * REPEATS
    labels = np.stack([s.displacement for s in rec.samples[1 : 1 + REPEATS]])
    if jittered:
        assert np.all(np.abs(labels[:, :3]) <= 0.5 + 0.1) and np.all(np.abs(labels[:, 3:]) <= 0.05 + 0.02)
        assert np.abs(labels).max() > 0.05  # they moved (labels: the reported, i.e. commanded, pose)
        np.testing.assert_allclose(labels[0::2] + labels[1::2], 0.0, atol=1e-9)  # mirrored pairs
    else:
        assert not labels.any()


def test_the_captures_leave_the_training_poses_alone(project, tmp_path):
    root, _params, _ = project
    d = tiny_params_dict()
    d["datasets"]["points4"].update(train=120, test=30)
    out = tmp_path / "plain.mcap"
    acquire(parse_params(d), "points4", out=out, progress=False)
    plain = np.stack([s.displacement for s in read_recording(out).samples if s.split == "train"])
    rep = np.stack(
        [s.displacement for s in read_recording(root / "recordings/acquire/points4.mcap").samples if s.split == "train"]
    )
    np.testing.assert_allclose(plain, rep, atol=1e-9)


def test_featurize_averages_the_captures_into_the_reference(project):
    root, _, _ = project
    import json

    t = pl.read_parquet(root / "data/features/points4/points.parquet")
    cols = [c for c in t.columns if c.startswith("left_")]
    ref = t.filter(pl.col("split") == "reference").select(cols).to_numpy()[0]
    reps = t.filter(pl.col("split") == "reference_repeat").select(cols).to_numpy()
    assert len(reps) == REPEATS
    np.testing.assert_allclose(ref, reps.mean(axis=0), rtol=0, atol=1e-12)
    meta = json.loads((root / "data/features/points4/points.reference.json").read_text())
    assert meta["reference_repeats"] == REPEATS


def test_each_networks_mean_error_about_the_reference_is_stored(project):
    root, params, _ = project
    reg = PoseRegressor.load(root / "data/models/points4_points")
    assert len(reg.networks) == 3 and [m.seed for m in reg.info.members] == [2, 3, 4]
    t = pl.read_parquet(root / "data/features/points4/points.parquet")
    x, y, _ = network_arrays(t, feature_columns(params.descriptor("points").columns, ["left"]), "reference_repeat")
    want = (reg.predict_members(x) - y[None]).mean(axis=1)
    np.testing.assert_allclose(reg.reference_biases(), want, atol=1e-8)
    assert reg.info.reference_captures == REPEATS and len(reg.info.spread_q99) == 6
    assert reg.info.domain.reference_captures == REPEATS  # the captures are inside the domain


def test_the_servo_subtracts_it_and_reports_the_networks_spread(project):
    root, params, _ = project
    reg = PoseRegressor.load(root / "data/models/points4_points")
    raw = NeuralPositioner.from_regressor(reg, params.descriptor("points"))
    fixed = NeuralPositioner.from_regressor(reg, params.descriptor("points"), subtract_reference=True)
    x = np.linspace(-2.0, 2.0, reg.n_inputs)
    np.testing.assert_allclose(raw.estimate(x) - fixed.estimate(x), reg.reference_biases().mean(axis=0), atol=1e-9)
    from pipeline.controllers.interface import Measurement

    cmd = fixed.command(Measurement(x, 0.0, "px", 0.0))
    each = reg.predict_members(x) - reg.reference_biases()
    np.testing.assert_allclose(cmd.vector, each.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(cmd.spread, each.std(axis=0, ddof=1), atol=1e-12)
    assert np.all(cmd.spread > 0)  # three seeds, three networks
    q99 = np.asarray(reg.info.spread_q99)
    assert fixed.spread_q99(cmd) == pytest.approx(float(np.max(cmd.spread / q99)))


def test_a_settled_trial_whose_networks_disagree_is_uncertain():
    cfg = ServoConfig(max_spread_q99=2.0)
    assert outcome.settled_outcome(cfg, 0.5, "r", 1.9) == (outcome.CONVERGED, "r")
    status, reason = outcome.settled_outcome(cfg, 0.5, "r", 2.5)
    assert status == outcome.UNCERTAIN and "2.50 ×" in reason
    assert outcome.settled_outcome(ServoConfig(max_spread_q99=None), 0.5, "r", 9.0)[0] == outcome.CONVERGED
    assert Command("displacement", np.zeros(6)).spread is None
