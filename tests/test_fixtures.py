"""Regression fixtures: the committed recordings must featurize to the pinned values.

A change to a descriptor, the renderer or the sensor model that moves a value fails here and
names the sample and column. If the change is intended, regenerate with
``python tests/make_fixtures.py`` and re-pin the printed values.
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
}


@pytest.fixture(scope="module")
def fixture_params():
    return load_params(FIXTURES / "params.yaml")


@pytest.mark.parametrize("dataset,descriptor", sorted(PINNED))
def test_fixture_featurizes_to_pinned_values(fixture_params, dataset, descriptor):
    rec = read_recording(FIXTURES / f"{dataset}.mcap")
    table, _ = descriptor_table(rec, descriptor, fixture_params, progress=False)
    cols = [c for c in table.columns if c.startswith(("left_", "right_"))]
    got = table.select(cols).to_numpy()
    want = PINNED[(dataset, descriptor)]
    assert got.shape == want.shape
    bad = np.argwhere(np.abs(got - want) > 1e-5)
    assert not len(bad), "; ".join(
        f"sample {table['sample'][int(i)]} column {cols[int(j)]}: {got[i, j]:.6f} != pinned {want[i, j]:.6f}"
        for i, j in bad[:10])


@pytest.mark.parametrize("dataset", sorted({d for d, _ in PINNED}))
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
