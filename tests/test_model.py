"""PoseRegressor: its numpy forward pass is the trained torch network's, in float64; its files
round-trip and are checked against each other."""

import copy

import numpy as np
import pytest
import torch

from pipeline.errors import ModelError
from pipeline.io import outputs
from pipeline.model import ACTIVATIONS, Network, PoseRegressor
from pipeline.model_file import MLP_FORMAT, ModelFile
from pipeline.training import build_mlp, layer_weights


def network_and_regressor(n_in: int, hidden: list[int], activation: str, seed: int = 0):
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    net = build_mlp(n_in, hidden, 6, activation)
    network = Network(
        layer_weights(net),
        activation,
        rng.normal(size=n_in),
        rng.uniform(0.2, 3, n_in),
        rng.normal(size=6) * 10,
        rng.uniform(0.5, 20, 6),
    )
    return net, PoseRegressor([network], [f"c{i}" for i in range(n_in)])


def described(reg: PoseRegressor, hidden: list[int], activation: str = "tanh") -> ModelFile:
    """A model file for ``reg``: its columns and architecture, and provenance that says little."""
    return ModelFile(
        format=MLP_FORMAT,
        model="m",
        controller="neural",
        dataset="d",
        scene=None,
        scene_settings=None,
        camera={"width_px": 16, "height_px": 16, "focal_length_px": 10.0, "stereo_baseline_mm": 100.0},
        cameras=["left"],
        settings={},
        rotation_center_mm=500.0,
        ranges={"translation_mm": 10.0, "rotation_deg": 1.0},
        descriptor="points",
        descriptor_settings={"key": "points", "values": {}},
        source="image",
        input_columns=reg.input_columns,
        networks=len(reg.networks),
        architecture={"hidden": hidden, "activation": activation, "outputs": 6},
        members=[{"seed": k, "best_epoch": 0} for k in range(len(reg.networks))],
        reference={"left": {"state": {}, "values": [0.0] * reg.n_inputs}},
        reference_captures=0,
        spread_captures=0,
        spread_q99=None,
        domain={"train_inputs": 1, "reference_captures": 0, "nearest_distance_q99": 1.0},
    )


def float64_torch(net, reg: PoseRegressor, x: np.ndarray) -> np.ndarray:
    """The same network run by torch in float64: the exact answer the float32 one approximates."""
    net = copy.deepcopy(net).double()
    with torch.no_grad():
        n = reg.networks[0]
        z = net(torch.from_numpy((np.atleast_2d(x) - n.input_mean) / n.input_std)).numpy()
    return z * n.output_std + n.output_mean


@pytest.mark.parametrize("activation", sorted(ACTIVATIONS))
@pytest.mark.parametrize("hidden", [[30], [20, 10]])
def test_numpy_forward_is_the_network_in_float64(activation, hidden):
    net, reg = network_and_regressor(12, hidden, activation)
    n = reg.networks[0]
    x = n.input_mean + n.input_std * np.random.default_rng(1).normal(size=(500, 12))
    want = float64_torch(net, reg, x)
    scale = np.abs(want).max()
    np.testing.assert_allclose(reg.predict(x), want, atol=1e-13 * scale, rtol=0)
    single = reg.predict(x[3])
    assert single.shape == (6,)
    np.testing.assert_allclose(single, want[3], atol=1e-13 * scale, rtol=0)


def test_model_files_round_trip(tmp_path):
    _, reg = network_and_regressor(7, [9], "tanh")
    reg.info = described(reg, [9])
    reg.reference_images = {"left": np.arange(16, dtype=np.uint8).reshape(4, 4)}
    with outputs() as out:
        reg.save(tmp_path / "m", out)
    back = PoseRegressor.load(tmp_path / "m")
    x = np.random.default_rng(3).normal(size=(5, 7))
    np.testing.assert_array_equal(back.predict(x), reg.predict(x))
    np.testing.assert_array_equal(back.reference_images["left"], reg.reference_images["left"])


def test_files_that_disagree_with_their_architecture_are_refused(tmp_path):
    import json

    _, reg = network_and_regressor(7, [9], "tanh")
    reg.info = described(reg, [9])
    with outputs() as out:
        reg.save(tmp_path / "m", out)
    meta = tmp_path / "m.json"
    info = json.loads(meta.read_text())
    info["architecture"]["hidden"] = [10]
    meta.write_text(json.dumps(info))
    with pytest.raises(ModelError, match="model files do not match each other .*layer 0"):
        PoseRegressor.load(tmp_path / "m")


def test_wrong_input_width_is_a_model_error():
    _, reg = network_and_regressor(5, [8], "tanh")
    for bad in (np.zeros(4), np.zeros((3, 6)), np.float64(1.0)):
        with pytest.raises(ModelError, match="model expects 5 inputs"):
            reg.predict(bad)


def test_an_ensemble_is_the_mean_of_its_networks_and_round_trips(tmp_path):
    nets = [network_and_regressor(6, [8], "tanh", seed=k)[1].networks[0] for k in range(3)]
    reg = PoseRegressor(nets, [f"c{i}" for i in range(6)])
    reg.info = described(reg, [8])
    x = np.random.default_rng(4).normal(size=(7, 6))
    each = reg.predict_members(x)
    assert each.shape == (3, 7, 6)
    np.testing.assert_allclose(reg.predict(x), each.mean(axis=0), rtol=0, atol=0)
    with outputs() as out:
        reg.save(tmp_path / "e", out)
    back = PoseRegressor.load(tmp_path / "e")
    assert len(back.networks) == 3
    np.testing.assert_array_equal(back.predict_members(x), each)


@pytest.mark.parametrize("activation", sorted(ACTIVATIONS))
@pytest.mark.parametrize("hidden", [[30], [20, 10]])
def test_the_stacked_ensemble_forward_gives_each_networks_own_bits(activation, hidden):
    # predict_members runs the K networks as one matmul a layer; every member's estimate must be
    # the one its own network gives alone, for one input (the servo) and for a batch (train)
    nets = [network_and_regressor(12, hidden, activation, seed=k)[1].networks[0] for k in range(3)]
    reg = PoseRegressor(nets, [f"c{i}" for i in range(12)])
    rng = np.random.default_rng(5)
    batch = nets[0].input_mean + nets[0].input_std * rng.normal(size=(50, 12))
    each = reg.predict_members(batch)
    assert each.shape == (3, 50, 6)
    for k, net in enumerate(nets):
        assert each[k].tobytes() == net.predict(batch).tobytes()
        for x in batch[:10]:
            assert reg.predict_members(x)[k].tobytes() == net.predict(x).tobytes()


def test_networks_of_different_shapes_still_make_an_ensemble():
    nets = [network_and_regressor(6, hidden, "tanh", seed=k)[1].networks[0] for k, hidden in enumerate([[8], [5]])]
    reg = PoseRegressor(nets, [f"c{i}" for i in range(6)])
    x = np.random.default_rng(6).normal(size=6)
    np.testing.assert_array_equal(reg.predict_members(x), np.stack([n.predict(x) for n in nets]))
