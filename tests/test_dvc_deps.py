"""Every module a stage's command imports is one of its deps in dvc.yaml (and not hidden from
DVC by .dvcignore), and there are no import cycles in ``pipeline/``: so ``dvc repro`` can never
call stale results up to date."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml
from imports import ROOT, closure, cycles, module_file

DVC = yaml.safe_load((ROOT / "dvc.yaml").read_text())
STAGES = sorted(DVC["stages"])


def _entry_modules(cmd: str) -> set[str]:
    """``python -m pipeline <command> …`` runs the CLI and the command's stage module."""
    m = re.match(r"python -m pipeline (\w+)", cmd)
    assert m, f"a stage command that is not `python -m pipeline <command>`: {cmd}"
    return {"pipeline.__main__", "pipeline.cli", f"pipeline.stages.{m.group(1)}"}


def _covered(path: str, deps: list[str]) -> bool:
    return any(path == d or path.startswith(d.rstrip("/") + "/") for d in deps)


@pytest.mark.parametrize("stage", STAGES)
def test_stage_deps_cover_the_import_closure_of_its_command(stage):
    spec = DVC["stages"][stage].get("do", DVC["stages"][stage])
    deps = [str(d) for d in spec["deps"]]
    needed = closure(_entry_modules(spec["cmd"]), shallow=frozenset({"pipeline.cli"}))
    files = sorted(str(module_file(m).relative_to(ROOT)) for m in needed)
    missing = [f for f in files if not _covered(f, deps)]
    assert not missing, f"dvc.yaml stage {stage!r} imports {missing} but does not list them in deps"


def _closure_files(stage: str) -> list[str]:
    spec = DVC["stages"][stage].get("do", DVC["stages"][stage])
    needed = closure(_entry_modules(spec["cmd"]), shallow=frozenset({"pipeline.cli"}))
    return sorted(str(module_file(m).relative_to(ROOT)) for m in needed)


def test_dvcignore_hides_no_module_a_stage_imports():
    # .dvcignore leaves the project's tooling (figures, ablations…) out of the pipeline/
    # directory the stages depend on; a module a stage runs left out would never re-run it.
    from dvc.repo import Repo

    repo = Repo(str(ROOT))
    try:
        seen = {str(Path(f)) for f in repo.dvcignore.find(repo.fs, str(ROOT / "pipeline"))}
    finally:
        repo.close()
    seen = {str(Path(f).relative_to(ROOT)) if Path(f).is_absolute() else f for f in seen}
    hidden = sorted({f for stage in STAGES for f in _closure_files(stage)} - seen)
    assert not hidden, f".dvcignore hides {hidden} from DVC, but stages import them"
    assert "pipeline/figures.py" not in seen  # the tooling is left out: the check above can fail


def test_the_cli_imports_each_stage_inside_its_command_only():
    # The closure above counts only the CLI's module-level imports: a stage module imported
    # at module level would be a dependency of every stage.
    from imports import direct_imports

    assert not {m for m in direct_imports("pipeline.cli", top_level_only=True) if m.startswith("pipeline.stages")}


def test_no_import_cycles_in_pipeline():
    assert cycles() == []


def test_the_build_stage_lists_every_analytic_peer_s_files():
    # DVC cannot take a stage's outs from params: the one build stage names them itself
    from conftest import default_params_dict

    peers = default_params_dict()["analytic_models"]
    want = sorted(f"data/models/{m}.{ext}" for m in peers for ext in ("safetensors", "json"))
    assert sorted(map(str, DVC["stages"]["build"]["outs"])) == want, (
        "dvc.yaml stage 'build': its outs must be data/models/<peer>.{safetensors,json} for every analytic_models entry"
    )
    features = {f"data/features/{p['dataset']}" for p in peers.values()}
    assert all(_covered(f, [str(d) for d in DVC["stages"]["build"]["deps"]]) for f in features)
