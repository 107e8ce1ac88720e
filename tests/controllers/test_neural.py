"""The paper's positioner: what ``measure`` makes of a stereo frame."""

import numpy as np
import pytest
from conftest import ROOT, default_params_dict

from pipeline.config import parse_params
from pipeline.controllers.neural import NeuralPositioner
from pipeline.descriptors.base import checked_values
from pipeline.model import Network, PoseRegressor
from pipeline.recording.reader import read_recording
from pipeline.robots import StereoFrame

FIXTURES = ROOT / "recordings" / "fixtures"


def positioner_on(recording: str, descriptor_name: str) -> tuple[NeuralPositioner, list[StereoFrame]]:
    """A stereo positioner with the fixture's first sample as its reference (the network's
    weights are a fixed seed's: ``measure`` does not use them)."""
    params = parse_params(default_params_dict())
    desc = params.descriptor(descriptor_name)
    rec = read_recording(FIXTURES / f"{recording}.mcap")
    frames = [StereoFrame(images=dict(s.images), stamp_ns=s.stamp_ns) for s in rec.samples]
    states = {c: desc.reference(frames[0].images[c]) for c in rec.cameras}
    values = {c: checked_values(desc, desc.compute(frames[0].images[c], states[c])) for c in rec.cameras}
    n_in = len(desc.columns) * len(rec.cameras)
    rng = np.random.default_rng(0)
    weights = [
        (rng.normal(size=(8, n_in)).astype(np.float32), np.zeros(8, np.float32)),
        (rng.normal(size=(6, 8)).astype(np.float32), np.zeros(6, np.float32)),
    ]
    reg = PoseRegressor(
        [Network(weights, "tanh", rng.normal(size=n_in), np.ones(n_in), np.zeros(6), np.ones(6))],
        input_columns=[str(i) for i in range(n_in)],
    )
    return NeuralPositioner(reg, desc, tuple(rec.cameras), states, values), frames


@pytest.mark.parametrize(
    "recording,descriptor_name",
    [("cylinder_head_fixture", "moments"), ("valve_fixture", "moments_hi"), ("points4_fixture", "points")],
)
def test_a_stereo_measure_is_each_cameras_descriptor_bit_for_bit(recording, descriptor_name):
    """One call for both cameras (moments) or one per camera (points): the same bits as each
    camera's descriptor alone, concatenated; the image error and mean offset as np.mean gives them."""
    pos, frames = positioner_on(recording, descriptor_name)
    for frame in frames[1:]:
        m = pos.measure(frame)
        alone = {
            c: checked_values(pos.descriptor, pos.descriptor.compute(frame.images[c], pos.reference_states[c]))
            for c in pos.cameras
        }
        offsets = np.concatenate([alone[c] - pos.reference_values[c] for c in pos.cameras])
        assert m.feature_error.tobytes() == offsets.tobytes()
        assert m.mean_offset == float(offsets.mean())
        errors = [pos.descriptor.image_error_px(alone[c], pos.reference_values[c]) for c in pos.cameras]
        assert m.image_error == float(np.mean(errors))
        assert all(m.details["values"][c].tobytes() == alone[c].tobytes() for c in pos.cameras)


def test_a_reference_weight_without_captures_about_the_reference_is_refused(monkeypatch):
    from types import SimpleNamespace

    from pipeline import fitting as neural
    from pipeline.errors import PipelineError
    from pipeline.io import Outputs

    data = default_params_dict()
    data["models"]["points4_points"]["reference_weight"] = 1.0
    params = parse_params(data)
    empty = SimpleNamespace(x_about=np.zeros((0, 8)), y_about=np.zeros((0, 6)))
    monkeypatch.setattr(neural._TrainingData, "of", staticmethod(lambda *a: empty))
    with pytest.raises(PipelineError, match=r"models\.points4_points\.reference_weight is 1.*no usable captures"):
        neural.fit(
            "points4_points", params.network("points4_points"), params.dataset("points4"), Outputs(), progress=False
        )


def test_every_fourth_mirrored_pair_is_held_out_both_halves_together():
    from pipeline.fitting import held_out_pairs

    samples = np.arange(1, 17)  # the reference is sample 0; pairs (1, 2), (3, 4), …
    held = held_out_pairs(samples)
    assert samples[held].tolist() == [7, 8, 15, 16]
    # a capture that failed its descriptor leaves a gap: the pairing is by sample number
    assert held_out_pairs(np.array([1, 2, 3, 7, 8, 9])).tolist() == [False, False, False, True, True, False]


def test_with_reference_weight_the_networks_fit_three_quarters_and_the_spread_is_the_held_out_quarter(monkeypatch):
    from types import SimpleNamespace

    from pipeline import fitting as neural
    from pipeline.io import Outputs

    rng = np.random.default_rng(0)
    x_about, y_about = rng.normal(size=(16, 8)), rng.normal(size=(16, 6))
    data = SimpleNamespace(x_about=x_about, y_about=y_about, about_samples=np.arange(1, 17))
    seen = {}

    class Stop(Exception):
        pass

    def train(cfg, seeds, fitted, *args):
        seen["fitted"] = fitted.x_about
        raise Stop

    monkeypatch.setattr(neural._TrainingData, "of", staticmethod(lambda *a: data))
    monkeypatch.setattr(neural, "replace", lambda d, **kw: SimpleNamespace(**{**vars(d), **kw}))
    monkeypatch.setattr(neural, "_train_networks", train)
    params_data = default_params_dict()
    params_data["models"]["points4_points"]["reference_weight"] = 1.0
    params = parse_params(params_data)
    with pytest.raises(Stop):
        neural.fit(
            "points4_points", params.network("points4_points"), params.dataset("points4"), Outputs(), progress=False
        )
    np.testing.assert_array_equal(seen["fitted"], x_about[~neural.held_out_pairs(data.about_samples)])
    assert len(seen["fitted"]) == 12

    # the spread scale comes from the held-out rows alone, the biases from every capture
    reg = SimpleNamespace(predict_members=lambda x: np.stack([x[:, :6], x[:, :6] + 0.1 * x[:, 1:7]]), networks=[0, 1])
    held = neural.held_out_pairs(data.about_samples)
    about = neural._about_reference(reg, data, held)
    errors = reg.predict_members(x_about) - y_about[None]
    np.testing.assert_allclose(about["biases"], errors.mean(axis=1))
    want = np.quantile((errors[:, held] - errors.mean(axis=1)[:, None]).std(axis=0, ddof=1), 0.99, axis=0)
    np.testing.assert_allclose(about["spread_q99"], want, atol=1e-9)
    assert about["spread_captures"] == 4 and about["captures"] == 16


def test_the_error_at_the_reference_is_the_quadratic_intercept_not_the_curved_mean():
    from pipeline.fitting import error_at_reference

    rng = np.random.default_rng(1)
    half = rng.uniform(-1, 1, size=(64, 6)) * [0.5, 0.5, 0.5, 0.3, 0.3, 0.3]  # mm, deg
    y = np.concatenate([half, -half])  # mirrored pairs, as acquire records them
    e0 = np.array([[0.02, -0.01, 0.0, 0.005, 0.0, -0.003], [0.0, 0.01, 0.01, 0.0, 0.002, 0.0]])
    slope = np.diag([-0.2, -0.1, -0.3, -0.2, -0.25, -0.1])
    curved = 0.8 * y[:, [0]] * y[:, [4]] + 0.5 * y[:, [1]] ** 2  # the same curvature on every axis
    errors = np.stack([e + y @ slope + curved for e in e0])  # (2, 128, 6)
    np.testing.assert_allclose(error_at_reference(errors, y), e0, atol=1e-12)
    assert np.abs(errors.mean(axis=1) - e0).max() > 0.01  # the mean is off by the curvature

    still = np.zeros((16, 6))  # captures without jitter: the mean
    noisy = rng.normal(size=(2, 16, 6))
    np.testing.assert_allclose(error_at_reference(noisy, still), noisy.mean(axis=1), atol=1e-12)


def test_reference_bias_intercept_is_what_the_model_subtracts():
    from types import SimpleNamespace

    from pipeline import fitting as neural

    rng = np.random.default_rng(2)
    y = rng.uniform(-0.5, 0.5, size=(40, 6))
    data = SimpleNamespace(x_about=np.hstack([y, y**2]), y_about=y)
    reg = SimpleNamespace(predict_members=lambda x: np.stack([0.9 * x[:, :6] + 0.3 * x[:, 6:] + 0.01]), networks=[0])
    mean = neural._about_reference(reg, data, None, "mean")["biases"]
    intercept = neural._about_reference(reg, data, None, "intercept")["biases"]
    np.testing.assert_allclose(intercept, np.full((1, 6), 0.01), atol=1e-12)
    np.testing.assert_allclose(mean, 0.01 + (0.3 * y**2 - 0.1 * y).mean(axis=0)[None], atol=1e-12)
