"""Shared test helpers: small params, and a small trained points4 model built once per session.

Fuzz tests (``-m fuzz``) run under a hypothesis profile picked by ``HYPOTHESIS_PROFILE``:
``ci`` (the default: few examples, derandomised so CI is repeatable) or ``long`` (the
README's longer run, random and many more examples).
"""

from __future__ import annotations

import copy
import os
import signal
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, settings

import pipeline  # noqa: F401  (before numpy: it pins the BLAS kernels, pipeline/kernels.py)
from pipeline.config import Params, parse_params

ROOT = Path(__file__).resolve().parents[1]

# A shell's background job (`bash .ci/run &`, nohup) starts with SIGINT ignored, and an ignored
# signal stays ignored across exec: the Ctrl-C tests' stages would never see it. Give this
# process (and so every child it starts) the interactive default a user's terminal has.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    derandomize=True,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.register_profile(
    "long",
    max_examples=3000,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def files_under(root: Path) -> list[str]:
    """Every file below ``root`` (relative paths, hidden temporaries included), sorted."""
    return sorted(str(p.relative_to(root)) for p in Path(root).rglob("*") if p.is_file())


def default_params_dict() -> dict:
    return yaml.safe_load((ROOT / "params.yaml").read_text())


def tiny_params_dict() -> dict:
    """The project's params with small counts, so a stage runs in seconds."""
    d = copy.deepcopy(default_params_dict())
    for ds in d["datasets"].values():
        ds.update(train=120, test=40)
    d["datasets"]["points4"].update(train=300, test=60)
    for m in d["models"].values():
        m.update(epochs=40, train_samples=None, test_samples=None)
    d["models"]["points4_points"].update(epochs=60)
    for e in [*d["experiments"].values(), *d.get("two_stage_experiments", {}).values()]:
        e.update(trials=3)
    d["experiments"]["table1"].update(trials=5, ratios=[1, 2])
    for dom in d.get("convergence_domains", {}).values():
        dom.update(trials=2, ratios=[1, 3])
    for e in d.get("tracking_experiments", {}).values():  # a second a trial, two speeds
        e.update(trials=1, speeds_mm_s=[0.0, 40.0])
        own = e.get("tracking") or {}
        e["tracking"] = {**own, "duration_s": 1.0, "lock": {**own.get("lock", {}), "transient_s": 0.4}}
    return d


@pytest.fixture
def params() -> Params:
    return parse_params(default_params_dict())


@pytest.fixture(scope="session")
def trained_points4(tmp_path_factory) -> Path:
    """A project directory with points4 acquired, featurized and trained on tiny params."""
    import os

    from pipeline.stages.acquire import acquire
    from pipeline.stages.featurize import featurize
    from pipeline.stages.train import train

    root = tmp_path_factory.mktemp("points4")
    p = parse_params(tiny_params_dict())
    cwd = os.getcwd()
    os.chdir(root)
    try:
        acquire(p, "points4", progress=False)
        featurize(p, "points4", progress=False)
        train(p, "points4_points", progress=False)
    finally:
        os.chdir(cwd)
    return root


def viewer_required() -> bool:
    """True where a Rerun viewer test must run, not skip (``PIPELINE_REQUIRE_VIEWER=1``: CI)."""
    return os.environ.get("PIPELINE_REQUIRE_VIEWER") == "1"


@pytest.fixture(scope="session")
def viewer(tmp_path_factory) -> bool:
    """A headless Rerun viewer starts here; the test skips where none can (fails if required)."""
    from recording.test_recording import write_small

    from pipeline.errors import PipelineError
    from pipeline.viz import screenshot as shot

    path = tmp_path_factory.mktemp("viewer_probe") / "demo.mcap"
    write_small(path, n=2)
    try:
        with shot.headless_viewer(path):
            pass
    except PipelineError as err:
        if "did not start headless" in str(err) and not viewer_required():
            pytest.skip(str(err))
        raise
    return True
