"""Regression fixtures: the committed recordings must featurize to the pinned values.

A change to a descriptor, the renderer or the sensor model that moves a value fails here and
names the sample and column. If the change is intended, regenerate with
``python tests/make_fixtures.py`` and re-pin the printed values.

The fixtures are the ``datasets`` (the project's own recordings, one per scene and with a
stereo pair) and ``imports`` (ROS 2 style recordings from elsewhere, converted by the import
first, whose labels are pinned too) of ``recordings/fixtures/params.yaml``. A scene's fixture
is pinned by adding its ``(dataset, descriptor)`` to ``PINNED``.
"""

import numpy as np
import pytest

from pipeline.config import load_params
from pipeline.recording import read_recording
from pipeline.stages.acquire import acquire
from pipeline.stages.featurize import descriptor_table

from conftest import ROOT

FIXTURES = ROOT / "recordings" / "fixtures"

PINNED = {
    ("points4_fixture", "points"): np.array([
        [63.489101, 54.691633, 83.505144, 53.502781, 83.502644, 73.503865, 63.494457, 73.495211, 45.846094, 54.647354,
         63.499894, 53.503196, 63.502036, 73.498306, 43.502204, 73.506339],
        [68.375938, 64.379970, 88.162630, 63.604958, 88.322155, 82.791872, 69.124799, 82.753530, 51.440264, 64.377908,
         69.080810, 63.596013, 69.112019, 82.758446, 49.884697, 82.755972],
        [70.048419, 59.365083, 90.823110, 60.420986, 90.099521, 80.900385, 69.568701, 80.249545, 51.959675, 59.374071,
         70.194159, 60.421794, 69.578215, 80.892202, 49.187968, 80.256006],
        [57.916265, 56.061010, 76.225648, 56.935405, 75.221475, 75.718786, 56.425317, 74.873960, 41.086948, 56.069007,
         57.299347, 56.942880, 56.406442, 75.754726, 37.577038, 74.867737],
        [69.678968, 59.518647, 91.472348, 58.697614, 92.052830, 78.799684, 72.007564, 79.559507, 51.781129, 59.509070,
         71.313479, 58.690840, 71.919577, 78.797293, 51.767379, 79.563932],
        [59.687582, 62.421815, 80.217193, 63.388892, 79.279217, 84.728613, 57.938539, 83.818101, 41.002517, 62.431257,
         58.778308, 63.390112, 57.901785, 84.753322, 36.605766, 83.764906],
    ]),
    ("ros2_points4", "points"): np.array([
        [63.509990, 54.682060, 83.511195, 53.493267, 83.509483, 73.488757, 63.513021, 73.499299, 45.855744, 54.634803,
         63.510492, 53.483729, 63.515008, 73.491411, 43.512245, 73.483392],
        [69.545555, 52.454754, 91.646197, 51.462792, 91.496273, 72.326973, 70.680318, 72.281657, 51.150853, 52.452434,
         70.745633, 51.473719, 70.647853, 72.333785, 49.797844, 72.286897],
        [56.792047, 52.410190, 76.338861, 51.693535, 75.947920, 73.107145, 54.626950, 72.694987, 38.090884, 52.419970,
         54.882558, 51.716177, 54.567875, 73.143879, 33.390059, 72.691705],
        [58.198731, 53.449428, 79.485424, 51.799004, 78.863989, 72.926266, 57.622702, 72.186648, 39.633102, 53.460139,
         58.396628, 51.790801, 57.619074, 72.903403, 36.233157, 72.182147],
        [62.375860, 49.066230, 83.646860, 48.809990, 82.548974, 70.006203, 61.438843, 69.054620, 43.667037, 49.068775,
         62.411221, 48.813306, 61.418968, 70.004939, 40.257262, 69.042854],
        [59.324030, 52.821597, 77.942391, 52.311563, 77.867989, 71.345773, 58.850873, 71.339609, 42.372324, 52.825658,
         58.834649, 52.297909, 58.859227, 71.349688, 39.840455, 71.343512],
    ]),
}

# Labels of the imported fixtures (tx, ty, tz mm; rx, ry, rz deg): the import's pose conversion.
PINNED_LABELS = {
    "ros2_points4": np.array([
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-3.400089e+01, 8.594351e+00, 3.238368e+01, -1.216439e+00, 1.109397e+00, -2.166950e-01],
        [3.913574e+01, 6.487326e+00, 4.931920e+01, -1.544871e+00, -2.344222e+00, -9.267005e-01],
        [2.792145e+01, 3.965251e+00, 4.242555e+01, 2.966194e+00, 2.533467e+00, -2.026143e+00],
        [9.007111e+00, 2.256431e+01, 4.189663e+01, -2.121537e+00, 6.756915e-01, -2.675369e+00],
        [2.431127e+01, 7.295948e+00, -3.733820e+01, -2.317933e+00, 1.468187e-01, -3.593564e-02],
    ]),
}


@pytest.fixture(scope="module")
def fixture_params():
    return load_params(FIXTURES / "params.yaml")


def fixture_recording(params, dataset, tmp_path, monkeypatch):
    """The committed recording; an imported fixture is converted first (paths from the root)."""
    if dataset not in params.imports:
        return read_recording(FIXTURES / f"{dataset}.mcap")
    monkeypatch.chdir(ROOT)
    return read_recording(acquire(params, dataset, out=tmp_path / f"{dataset}.mcap", progress=False))


def test_every_fixture_is_pinned(fixture_params):
    """A fixture added to the fixture params without pinned values would guard nothing."""
    for name in [*fixture_params.datasets, *fixture_params.imports]:
        for descriptor in fixture_params.source(name).descriptors:
            assert (name, descriptor) in PINNED, f"{name} · {descriptor}: not pinned in PINNED"
    assert set(PINNED_LABELS) == set(fixture_params.imports)


def test_every_scene_has_a_stereo_fixture(fixture_params):
    """Each scene kind of the project's params is covered by a committed stereo recording.

    The hook for a new scene: add its dataset (e.g. ``valve_fixture``) to the fixture params,
    run ``python tests/make_fixtures.py`` and pin what it prints in ``PINNED``.
    """
    project = load_params(ROOT / "params.yaml")
    covered = set()
    for name, ds in fixture_params.datasets.items():
        rec = read_recording(FIXTURES / f"{name}.mcap")
        assert rec.cameras == ("left", "right"), f"{name}: not a stereo recording"
        covered.add(fixture_params.scenes[ds.scene].kind)
    missing = {s.kind for s in project.scenes.values()} - covered
    assert not missing, f"scenes without a fixture in recordings/fixtures/: {sorted(missing)}"


@pytest.mark.parametrize("dataset", sorted(PINNED_LABELS))
def test_imported_fixture_has_pinned_labels(fixture_params, dataset, tmp_path, monkeypatch):
    rec = fixture_recording(fixture_params, dataset, tmp_path, monkeypatch)
    assert rec.cameras == ("left", "right") and [s.split for s in rec.samples].count("reference") == 1
    got = np.stack([s.displacement for s in rec.samples])
    want = PINNED_LABELS[dataset]
    bad = np.argwhere(np.abs(got - want) > 1e-5)
    assert not len(bad), "; ".join(
        f"sample {rec.samples[int(i)].index} label {'tx ty tz rx ry rz'.split()[int(j)]}: {got[i, j]:.6f} != "
        f"pinned {want[i, j]:.6f}" for i, j in bad[:10])


@pytest.mark.parametrize("dataset,descriptor", sorted(PINNED))
def test_fixture_featurizes_to_pinned_values(fixture_params, dataset, descriptor, tmp_path, monkeypatch):
    rec = fixture_recording(fixture_params, dataset, tmp_path, monkeypatch)
    table, _ = descriptor_table(rec, descriptor, fixture_params, progress=False)
    cols = [c for c in table.columns if c.startswith(("left_", "right_"))]
    got = table.select(cols).to_numpy()
    want = PINNED[(dataset, descriptor)]
    assert got.shape == want.shape
    bad = np.argwhere(np.abs(got - want) > 1e-5)
    assert not len(bad), "; ".join(
        f"sample {table['sample'][int(i)]} column {cols[int(j)]}: {got[i, j]:.6f} != pinned {want[i, j]:.6f}"
        for i, j in bad[:10])


@pytest.mark.parametrize("dataset", sorted(load_params(FIXTURES / "params.yaml").datasets))
def test_acquire_reproduces_the_fixture(fixture_params, dataset, tmp_path):
    """The simulator, sensor model and writer still make exactly the committed recording."""
    fresh = read_recording(acquire(fixture_params, dataset, out=tmp_path / "again.mcap", progress=False))
    committed = read_recording(FIXTURES / f"{dataset}.mcap")
    assert len(fresh.samples) == len(committed.samples)
    for a, b in zip(fresh.samples, committed.samples):
        assert (a.index, a.split, a.stamp_ns) == (b.index, b.split, b.stamp_ns)
        np.testing.assert_array_equal(a.displacement, b.displacement)
        for cam in b.images:
            np.testing.assert_array_equal(a.images[cam], b.images[cam], err_msg=f"sample {b.index} {cam}")
