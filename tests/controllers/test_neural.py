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
