"""``dvc repro`` end to end on tiny params, in a temporary copy of the project."""

import json
import os
import re
import shutil
import subprocess
import sys

import pytest
import yaml
from conftest import ROOT, tiny_params_dict

pytestmark = pytest.mark.slow


def run(cmd, cwd, env=None):
    """The command's output, stdout and stderr in the order they were written."""
    proc = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout[-6000:]}"
    return proc.stdout


def ran_stages(output: str) -> set[str]:
    return set(re.findall(r"Running stage '([^']+)'", output))


def imported_modules(output: str) -> dict[str, set[str]]:
    """The pipeline modules each stage's command (and its workers) imported, from the lines
    ``PYTHONPROFILEIMPORTTIME`` writes."""
    found: dict[str, set[str]] = {}
    stage = None
    for line in output.splitlines():
        if m := re.match(r"Running stage '([^']+)'", line):
            stage = m.group(1)
            found[stage] = set()
        elif stage and (m := re.match(r"import time:\s+\d+ \|\s+\d+ \|\s*(pipeline(\.\w+)*)\s*$", line)):
            found[stage].add(m.group(1))
    return found


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("project")
    shutil.copytree(ROOT / "pipeline", root / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("dvc.yaml", ".gitignore", ".dvcignore"):
        shutil.copy(ROOT / name, root / name)
    (root / "params.yaml").write_text(yaml.safe_dump(tiny_params_dict(), sort_keys=False))
    run(["git", "init", "-q"], root)
    run(["dvc", "init", "-q"], root)
    run(["dvc", "config", "core.analytics", "false"], root)
    return root


def _git_status(root) -> list[str]:
    return run(["git", "status", "--porcelain", "--untracked-files=all"], root).splitlines()


def test_dvc_repro_builds_everything_then_nothing(project):
    run(["git", "add", "-A"], project)
    run(["git", "-c", "user.name=ci", "-c", "user.email=ci@example.invalid", "commit", "-qm", "project"], project)
    # Python notes every module it imports: each stage's are checked against its deps below
    out = run(["dvc", "repro"], project, env={**os.environ, "PYTHONPROFILEIMPORTTIME": "1"})
    # every output is DVC's (git-ignored): a clean checkout stays clean but for the lock file
    assert _git_status(project) == ["?? dvc.lock"]
    p = tiny_params_dict()
    assert ran_stages(out) == {
        *(f"acquire@{d}" for d in p["datasets"]),
        *(f"featurize@{d}" for d in p["datasets"]),
        *(f"train@{m}" for m in p["models"]),
        *(f"evaluate@{e}" for e in p["experiments"]),
        *(f"evaluate_two_stage@{e}" for e in p["two_stage_experiments"]),
        *(f"track@{e}" for e in p["tracking_experiments"]),
        "bounds",
        "build",
        "domain",
        "report",
    }
    for path in (
        "recordings/acquire/points4.mcap",
        "data/features/points4/points.parquet",
        "data/models/points4_points.safetensors",
        "data/trials/table1.parquet",
        "recordings/trials/table1.rrd",
        "data/tables/table1.md",
        "data/tables/table2.md",
        "data/tables/table3.md",
        "data/tables/table4.md",
        "data/features/valve/fourier.parquet",
        "data/features/cylinder_head_fine/correlation.parquet",
        "recordings/trials/table4.rrd",
        "data/features/cylinder_head/moments.parquet",
        "data/metrics/bounds/valve.json",
        "data/tracking/tracking_cylinder_head.parquet",
        "data/metrics/tracking/tracking_valve.json",
        "recordings/tracking/tracking_points4.rrd",
    ):
        assert (project / path).is_file(), path
    # the two-stage experiment: every trial has coarse moves, then fine ones
    import polars as pl

    t4 = pl.read_parquet(project / "data/trials/table4.parquet")
    assert set(t4["stage"].unique()) == {"coarse", "fine"}
    assert 2 in t4.group_by("trial").agg(pl.col("stage").n_unique())["stage"].to_list()
    m4 = json.loads((project / "data/metrics/evaluate/table4.json").read_text())
    assert set(m4["ratios"]["1"]["coarse_final_error"]) == {"tx", "ty", "tz", "rx", "ry", "rz"}
    again = run(["dvc", "repro"], project)
    assert ran_stages(again) == set() and "up to date" in again
    _check_imports_against_deps(project, imported_modules(out))
    assert _git_status(project) == ["?? dvc.lock"]

    shown = run(["dvc", "metrics", "show", "--json"], project)
    metrics = json.loads(shown[shown.index("{") :])
    files = next(iter(metrics.values()))["data"]
    assert set(files["data/metrics/summary/table1/r1.json"]["data"]) == {
        "converged",
        "arrived",
        "no_start",
        "T_rms_mm",
        "R_rms_deg",
        "moves",
    }
    assert set(files["data/metrics/summary/points4_points.json"]["data"]) == {"T_rms_mm", "R_rms_deg"}
    # a narrow table: every metrics file has a few figures, the full statistics are outputs
    table = run(["dvc", "metrics", "show"], project)
    assert max(len(line) for line in table.splitlines()) < 160, table


def _check_imports_against_deps(project, imported: dict[str, set[str]]) -> None:
    """What each stage really imported is among its deps in dvc.yaml, and among what
    tests/stage_deps.py says its command may import (so its LOOKUPS miss nothing)."""
    import stage_deps
    from dvc.repo import Repo

    repo = Repo(str(project))
    try:
        deps = {s.name: [str(d.def_path) for d in s.deps] for s in repo.index.stages}
    finally:
        repo.close()
    assert set(imported) == set(deps), "every stage ran, with its imports noted"
    # cli._records_environment imports these once a stage's outputs are written, to note the
    # environment it ran in beside the metrics: no output depends on them (pipeline/fingerprint.py)
    from imports import closure

    after_outputs = closure({"pipeline.fingerprint"})
    for stage, modules in imported.items():
        family = stage.split("@")[0]
        cmd = stage_deps.spec(family)["cmd"]
        modules = modules - (after_outputs - stage_deps.stage_modules(family, cmd))
        # the notes are complete (python -m runs __main__ without importing it)
        assert stage_deps.entry_modules(cmd) - {"pipeline.__main__"} <= modules, (stage, sorted(modules))
        files = {stage_deps.module_path(m) for m in modules}
        missing = sorted(f for f in files if not any(f == d or f.startswith(d + "/") for d in deps[stage]))
        assert not missing, f"{stage} imported {missing}, not among its deps in dvc.yaml"
        beyond = modules - stage_deps.stage_modules(family, cmd)
        assert not beyond, f"{stage} imported {sorted(beyond)}, which tests/stage_deps.py does not expect"


def test_editing_a_model_param_reruns_only_what_depends_on_it(project):
    params = yaml.safe_load((project / "params.yaml").read_text())
    params["models"]["points4_points"]["hidden"] = [20]
    (project / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    out = run(["dvc", "repro"], project)
    # the convergence domains and the tracking experiments depend on every model file (dvc.yaml
    # cannot list an entry's own)
    tracking = {f"track@{e}" for e in params["tracking_experiments"]}
    # best_points4 starts with the points network
    assert ran_stages(out) == {
        "train@points4_points",
        "evaluate@table1",
        "evaluate_two_stage@best_points4",
        "report",
        "domain",
        *tracking,
    }
    meta = json.loads((project / "data/models/points4_points.json").read_text())
    assert meta["architecture"]["hidden"] == [20]


def test_cli_reports_bad_params_in_one_line(project):
    bad = project / "bad.yaml"
    params = yaml.safe_load((project / "params.yaml").read_text())
    params["datasets"]["points4"]["train"] = -1
    bad.write_text(yaml.safe_dump(params))
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline", "acquire", "points4", "--params", str(bad)],
        cwd=project,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "datasets.points4.train" in proc.stderr and "Traceback" not in proc.stderr


def test_an_imported_ros2_bag_goes_through_featurize_and_train_with_a_params_edit(project):
    """The README's import recipe: a bag under recordings/external/, two params entries, dvc repro."""
    import numpy as np
    import ros2_bags as rb

    from pipeline.config import parse_params
    from pipeline.geometry import random_displacements

    params = yaml.safe_load((project / "params.yaml").read_text())
    views = np.vstack([np.zeros(6), random_displacements(np.random.default_rng(8), 29, 50.0, 3.0)])
    bag = project / "recordings" / "external" / "lab"
    rb.write_bag_dir(bag, rb.simulated_session(parse_params(params), "points4", views, 750.0))
    params["imports"] = {
        "lab": {
            "path": "recordings/external/lab",
            "topics": dict(rb.TOPICS),
            "rig_in_tool": rb.RIG_IN_TOOL,
            "rotation_center_mm": 750.0,
            "descriptors": ["points"],
        }
    }
    params["models"]["lab_points"] = {**params["models"]["points4_points"], "dataset": "lab", "epochs": 30}
    (project / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))

    out = run(["dvc", "repro"], project)
    # the domain and tracking stages: a new model file in data/models
    tracking = {f"track@{e}" for e in params["tracking_experiments"]}
    assert ran_stages(out) == {"import@lab", "featurize_import@lab", "train@lab_points", "domain", *tracking}
    assert (project / "data/models/lab_points.safetensors").is_file()
    assert json.loads((project / "data/metrics/train/lab_points.json").read_text())["samples"]["test"] == 6

    # A new take of the bag makes exactly the import stale (and what follows it).
    shutil.rmtree(bag)
    rb.write_bag_dir(bag, rb.simulated_session(parse_params(params), "points4", views, 750.0, seed=1))
    status = run(["dvc", "status", "--json"], project)
    stale = json.loads(status[status.index("{") :])
    assert set(stale) == {"import@lab"}, stale
