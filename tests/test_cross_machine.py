"""The same bytes on any x86-64 CPU with AVX2 and FMA, whatever its wider kernels and core count.

One machine stands in for others: numpy (``NPY_DISABLE_CPU_FEATURES``), OpenCV
(``OPENCV_CPU_DISABLE``) and torch (``ATEN_CPU_CAPABILITY``) can switch their AVX-512 kernels
off, as on a CPU without them (an AMD EPYC before Zen 4); a user's ``OPENBLAS_CORETYPE`` asks for
other BLAS kernels (pipeline/kernels.py pins Haswell's); ``taskset`` leaves one core (one worker
process, one BLAS thread). In each, the committed fixture recordings are acquired again
(their bytes must be the committed files') and featurized, and a short acquisition →
featurize → train on tiny params runs (one network trained by torch's Adam, one by scipy's
L-BFGS-B): every output's hash must be the pinned one.

The pins change with the code: ``python tests/test_cross_machine.py`` prints them afresh.
On a CPU without AVX-512 the "off" run is the "on" run and the check holds trivially; without
AVX2 numpy's and OpenCV's loops round otherwise (DESIGN.md, Determinism): not covered.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "recordings" / "fixtures"

WITHOUT_AVX512 = {
    "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR",
    "OPENCV_CPU_DISABLE": "AVX512F,AVX512-SKX,AVX512-CLX,AVX512-COMMON,AVX512-CNL,AVX512-ICL,AVX_VNNI",
    "ATEN_CPU_CAPABILITY": "avx2",
}
CONFIGS = {
    "avx512_off": WITHOUT_AVX512,
    "skylakex_asked_one_core": {"OPENBLAS_CORETYPE": "SkylakeX", "OMP_NUM_THREADS": "1", "taskset": "0"},
}

# What the probe computes: every file's md5, made with the wide kernels on (python tests/test_cross_machine.py).
PINNED: dict[str, str] = {
    "data/features/points4/points.parquet": "42e1f91f30d99110b2bad62401e76bd0",
    "data/features/points4/points.reference.json": "bc0235b4471c4ded9fe2e645b63c5818",
    "data/features/points4/reference_left.png": "8b6c12d4526ffa75f6d024ff234945cf",
    "data/features/points4/reference_right.png": "5d8c87c74c3903e63102cfcfb9d00908",
    "data/features/valve/fourier.parquet": "b96687efaefe441316187cff83c160e2",
    "data/features/valve/fourier.reference.json": "359d72dcefed263e70d7c486f0d9418a",
    "data/features/valve/moments.parquet": "cf0bf671098c8f8b9c1ca82aee1ba3f2",
    "data/features/valve/moments.reference.json": "4efac95f734a548c6140d0592873b140",
    "data/features/valve/moments_hi.parquet": "631c1bab3e545b5a1b29f92b70152a95",
    "data/features/valve/moments_hi.reference.json": "577d135216c4147f6efb65ef4c75b836",
    "data/features/valve/moments_raw.parquet": "c3346d92a617d050e060c961084927ef",
    "data/features/valve/moments_raw.reference.json": "9a5f69bae7a640b2d8c46e8705cf3ee9",
    "data/features/valve/reference_left.png": "802a509ed429a0e5c9a6267d8e2d733b",
    "data/features/valve/reference_right.png": "9d86ef70bed8a24e63ce0fec46437aef",
    "data/metrics/summary/points4_points.json": "1aadb0c5b47740893ddce6e07600fe50",
    "data/metrics/summary/valve_fourier.json": "bc5cdcdc8e32f04bc56c67c2441dd87d",
    "data/metrics/train/points4_points.json": "316fad359796578eea643886de42e771",
    "data/metrics/train/valve_fourier.json": "86d053c17f793f010147a020460d9be2",
    "data/models/points4_points.json": "59bc2c663eb8cbcb3a4eac74bf937411",
    "data/models/points4_points.safetensors": "0ac2693c4584da35ec662bc15e4972a0",
    "data/models/valve_fourier.json": "604f07b8660bd51f3e3841225d5e5808",
    "data/models/valve_fourier.safetensors": "54e80ca902e189840eae01fd508d3a84",
    "data/plots/train/points4_points.csv": "2934ae417ef30673ba612305da3907cd",
    "data/plots/train/valve_fourier.csv": "84769678b70fcf754bc6b2e90f35838c",
    "fixture cylinder_head_fine_fixture correlation": "549f75fe29db7058c062df94ec1b870a",
    "fixture cylinder_head_fine_fixture.mcap": "b6e46ce4545999e754de0d4a10d354c5",
    "fixture cylinder_head_fixture moments": "3ebddbe27734188c72244bdd410b72eb",
    "fixture cylinder_head_fixture.mcap": "9b70cacf009f513d00755aced34178c9",
    "fixture points4_fixture points": "1b20ae87e8035c7deb243a342d7cff8d",
    "fixture points4_fixture.mcap": "bcbf0bcede887c294258f449d637aaa0",
    "fixture valve_fixture fourier": "cd0256df66262d3df2f78052bd1e7669",
    "fixture valve_fixture moments": "ad2db0c091c97957a432b6dd1a120dae",
    "fixture valve_fixture.mcap": "6c0f6fc59ce3e75c79ab38cbd01b4771",
    "recordings/acquire/points4.mcap": "d003623033472fbf89b8d625fe2c9ec5",
    "recordings/acquire/valve.mcap": "a71d0a2856523d2219d8d6db742fa4ef",
}

PROBE = r"""
import hashlib, json, sys
from pathlib import Path
import pipeline  # before numpy: the BLAS kernels (pipeline/kernels.py)
import yaml
sys.path.insert(0, sys.argv[1] + "/tests")
from conftest import tiny_params_dict
from pipeline.config import load_params, parse_params
from pipeline.stages.acquire import acquire
from pipeline.stages.featurize import descriptor_table, featurize
from pipeline.stages.train import train
from pipeline.recording.reader import read_recording

out = {}
fixtures = Path(sys.argv[1]) / "recordings" / "fixtures"
fp = load_params(fixtures / "params.yaml")
for name in sorted(fp.datasets):
    path = acquire(fp, name, out=Path(f"{name}.mcap"), progress=False)
    out[f"fixture {name}.mcap"] = hashlib.md5(Path(path).read_bytes()).hexdigest()
    rec = read_recording(fixtures / f"{name}.mcap")
    for d in fp.source(name).descriptors:
        table, _ = descriptor_table(rec, d, fp, progress=False)
        cols = [c for c in table.columns if c.startswith(("left_", "right_"))]  # the descriptor values
        out[f"fixture {name} {d}"] = hashlib.md5(table.select(cols).to_numpy().tobytes()).hexdigest()
d = tiny_params_dict()
d["datasets"]["points4"].update(train=150, test=40)
d["datasets"]["valve"].update(train=60, test=20)
for m in ("points4_points", "valve_fourier"):
    d["models"][m].update(epochs=20)
d["models"]["points4_points"].update(optimizer="adam", learning_rate=0.003)  # torch's numerics too
p = parse_params(d)
for ds in ("points4", "valve"):
    acquire(p, ds, progress=False)
    featurize(p, ds, progress=False)
for m in ("points4_points", "valve_fourier"):
    train(p, m, progress=False)
for f in sorted(Path(".").rglob("*")):
    if f.is_file() and not f.name.endswith(".mcap") or f.parts[:2] == ("recordings", "acquire"):
        if f.is_file() and "environment" not in f.parts:
            out[str(f)] = hashlib.md5(f.read_bytes()).hexdigest()
json.dump(out, sys.stdout, indent=1, sort_keys=True)
"""


def probe(workdir: Path, settings: dict[str, str]) -> dict[str, str]:
    """The probe's hashes, run in ``workdir`` with ``settings`` in the environment."""
    workdir.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.update({k: v for k, v in settings.items() if k != "taskset"})
    cmd = [sys.executable, "-c", PROBE, str(ROOT)]
    if "taskset" in settings:
        if not shutil.which("taskset"):
            pytest.skip("no taskset here")
        cmd = ["taskset", "-c", settings["taskset"], *cmd]
    done = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout)


def committed_fixture_hashes() -> dict[str, str]:
    return {f"fixture {p.name}": hashlib.md5(p.read_bytes()).hexdigest() for p in FIXTURES.glob("*_fixture.mcap")}


pytestmark = pytest.mark.slow


@pytest.mark.parametrize("config", sorted(CONFIGS))
def test_the_same_bytes_with_other_kernels_and_cores(config, tmp_path):
    got = probe(tmp_path, CONFIGS[config])
    for key, md5 in committed_fixture_hashes().items():
        assert got.get(key) == md5, f"{config}: acquiring {key} again made other bytes than the committed file"
    assert PINNED, "no pinned hashes: python tests/test_cross_machine.py prints them"
    differ = sorted(k for k in set(PINNED) | set(got) if PINNED.get(k) != got.get(k))
    assert not differ, f"{config}: {len(differ)} of {len(PINNED)} outputs differ from the pinned hashes: {differ[:8]}"


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        print(json.dumps(probe(Path(tmp), {}), indent=1, sort_keys=True))
