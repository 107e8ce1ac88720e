"""pipeline/portable_math.py: the same bits on a CPU with AVX-512 as without.

numpy's kernels are picked by CPU at run time; ``NPY_DISABLE_CPU_FEATURES`` switches its
AVX-512 ones off, so one machine can compare what a CPU with them and one without compute.
On a CPU without AVX-512 both runs are the same run, and the checks hold trivially.
"""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from pipeline import portable_math
from pipeline.descriptors.fourier import FourierDescriptor, FourierDescriptorConfig

WITHOUT_AVX512 = "X86_V4 AVX512_ICL AVX512_SPR"

# What both processes compute: numpy's own exp, log10 and arctan2, and the Fourier descriptors of
# ellipses (their start-point normalisation takes the phase of D₁).
PROBE = """
import json, sys
import numpy as np
from pipeline.descriptors.fourier import FourierDescriptor, FourierDescriptorConfig
rng = np.random.default_rng(7)
x, y = rng.normal(size=4000), rng.normal(size=4000)
from test_portable_math import ellipses
fd = FourierDescriptor(FourierDescriptorConfig())
out = {"exp": np.exp(-x * x), "log10": np.log10(np.abs(y)), "arctan2": np.arctan2(y, x),
       "fourier": np.stack([fd.from_contour(e) for e in ellipses()])}
json.dump({k: v.tobytes().hex() for k, v in out.items()}, sys.stdout)
"""


def probe(env_extra: dict[str, str]) -> dict[str, bytes]:
    env = {**os.environ, **env_extra, "PYTHONPATH": os.pathsep.join([str(ROOT / "tests"), str(ROOT)])}
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=env, cwd=ROOT)
    if done.returncode != 0:
        pytest.skip(f"numpy would not start with {env_extra}: {done.stderr.strip().splitlines()[-1:]}")
    return {k: bytes.fromhex(v) for k, v in json.loads(done.stdout).items()}


@pytest.fixture(scope="module")
def without_avx512() -> dict[str, bytes]:
    return probe({"NPY_DISABLE_CPU_FEATURES": WITHOUT_AVX512})


def ellipses(n: int = 100) -> list[np.ndarray]:
    """``n`` off-centre, turned ellipses (700, 2) (px), of random size and phase."""
    rng = np.random.default_rng(11)
    t = np.linspace(0, 2 * np.pi, 700, endpoint=False)
    out = []
    for cx, cy, a, b, turn, phase in rng.uniform([30, 30, 15, 5, 0, 0], [90, 90, 40, 14, np.pi, 2 * np.pi], (n, 6)):
        u, v = a * np.cos(t + phase), b * np.sin(t + phase)
        out.append(
            np.stack([cx + u * np.cos(turn) - v * np.sin(turn), cy + u * np.sin(turn) + v * np.cos(turn)], axis=1)
        )
    return out


def sample() -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    return rng.normal(size=4000), rng.normal(size=4000)


def test_the_functions_are_the_c_librarys():
    x, y = sample()
    assert portable_math.exp(-x * x).tolist() == [math.exp(v) for v in (-x * x).tolist()]
    assert portable_math.log10(np.abs(y)).tolist() == [math.log10(v) for v in np.abs(y).tolist()]
    assert portable_math.atan2(y, x).tolist() == [math.atan2(b, a) for a, b in zip(x.tolist(), y.tolist())]
    assert portable_math.exp(np.zeros((2, 3))).shape == (2, 3)
    assert portable_math.atan2(np.ones((4, 1)), np.ones(3)).shape == (4, 3)  # broadcast
    # a scalar gives a 0-d float64 array, as numpy's ufuncs give a float64 scalar
    for out, want in (
        (portable_math.exp(1.5), math.exp(1.5)),
        (portable_math.log10(2.0), math.log10(2.0)),
        (portable_math.atan2(1.0, -2.0), math.atan2(1.0, -2.0)),
    ):
        assert out.dtype == np.float64 and out.shape == () and float(out) == want


def test_the_bits_of_numpy_without_its_avx512_kernels(without_avx512):
    x, y = sample()
    assert portable_math.exp(-x * x).tobytes() == without_avx512["exp"]
    assert portable_math.log10(np.abs(y)).tobytes() == without_avx512["log10"]
    assert portable_math.atan2(y, x).tobytes() == without_avx512["arctan2"]


def test_the_fourier_descriptor_has_the_same_bits_either_way(without_avx512):
    """Its phase normalisation took numpy's arctan2, whose AVX-512 kernel rounds otherwise: a
    valve table differed in the last bits of one value in twenty, and table 2's networks with it."""
    fd = FourierDescriptor(FourierDescriptorConfig())
    here = np.stack([fd.from_contour(e) for e in ellipses()])
    assert here.tobytes() == without_avx512["fourier"]
