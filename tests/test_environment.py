"""requirements.lock, environment.json and the fingerprint (pipeline/fingerprint.py)."""

from __future__ import annotations

import json
import tomllib

from conftest import ROOT
from packaging.requirements import Requirement

from pipeline import fingerprint, kernels

LOCK = ROOT / "requirements.lock"


def _canonical(name: str) -> str:
    return fingerprint._canonical(name)


def test_every_requirement_of_pyproject_is_locked_at_a_version_it_allows():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    pins = fingerprint.locked_versions(LOCK)
    wanted = [*project["dependencies"], *project["optional-dependencies"]["test"]]
    problems = []
    for text in wanted:
        req = Requirement(text)
        pin = pins.get(_canonical(req.name))
        if pin is None:
            problems.append(f"{req.name}: not in requirements.lock")
        elif not req.specifier.contains(pin, prereleases=True):
            problems.append(f"{req.name}: locked at {pin}, pyproject.toml asks {req.specifier}")
    assert not problems, "recompile the lock (docs/environment.md): " + "; ".join(problems)


def test_environment_json_was_made_with_the_locked_packages_and_the_pinned_kernels():
    made = json.loads((ROOT / "environment.json").read_text())
    assert made["packages"] == fingerprint.locked_versions(LOCK), (
        "environment.json is another lock's: write it again with the dvc.lock the lock made "
        "(python -m pipeline environment --write environment.json)"
    )
    assert made["kernels"]["openblas"]["architecture"] == kernels.PINNED_CORETYPE


def test_differences_name_what_decides_bytes_first():
    ref = {"packages": {"numpy": "2.4.6"}, "kernels": {"openblas": {"architecture": "Haswell", "threads": 2}}}
    here = {"packages": {"numpy": "2.4.7"}, "kernels": {"openblas": {"architecture": "Haswell", "threads": 32}}}
    lines = fingerprint.explain(ref, here, "environment.json")
    assert lines == [
        "packages.numpy: '2.4.6' in environment.json, '2.4.7' here (decides bytes)",
        "kernels.openblas.threads: 2 in environment.json, 32 here",
    ]
    assert fingerprint.explain(ref, ref) == []


def test_the_fingerprint_of_this_process():
    fp = fingerprint.fingerprint(LOCK)
    assert set(fp) == {"packages", "python", "platform", "cpu", "kernels", "settings"}
    assert fp["packages"]["numpy"] is not None and "dvc" in fp["packages"]
    assert isinstance(fp["kernels"]["numpy"], str) and "avx2" in fp["cpu"]["flags"]
    json.dumps(fp)  # plain JSON


def test_a_stage_command_records_where_it_ran_beside_the_metrics(trained_points4, tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from pipeline.cli import app

    monkeypatch.chdir(tmp_path)
    (tmp_path / "recordings").symlink_to(trained_points4 / "recordings")
    import yaml
    from conftest import tiny_params_dict

    (tmp_path / "params.yaml").write_text(yaml.safe_dump(tiny_params_dict()))
    res = CliRunner().invoke(app, ["featurize", "points4", "--no-progress"])
    assert res.exit_code == 0, res.output
    record = json.loads((tmp_path / "data/metrics/environment/featurize@points4.json").read_text())
    assert record["kernels"]["openblas"]["architecture"]
