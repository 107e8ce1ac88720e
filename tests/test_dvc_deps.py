"""dvc.yaml's code deps are each stage's import closure, no more and no less (and not hidden from
DVC by .dvcignore), and there are no import cycles in ``pipeline/``: so ``dvc repro`` can never
call stale results up to date, and an edit reruns only the stages that run the edited code.

``tests/stage_deps.py`` computes the closure (``python tests/stage_deps.py --write`` puts it
into dvc.yaml); ``tests/test_pipeline_dvc.py`` checks it against what ``dvc repro`` imports.
"""

from __future__ import annotations

import pytest
import stage_deps
from imports import cycles, direct_imports

STAGES = sorted(stage_deps.dvc_stages())


@pytest.mark.parametrize("stage", STAGES)
def test_a_stage_s_code_deps_are_its_import_closure(stage):
    listed, expected = stage_deps.listed_code_deps(stage), stage_deps.expected_code_deps(stage)
    assert listed == expected, (
        f"dvc.yaml stage {stage!r}: code deps missing {sorted(set(expected) - set(listed))}, "
        f"not imported {sorted(set(listed) - set(expected))} (python tests/stage_deps.py --write)"
    )


def test_the_edits_the_issue_names_rerun_only_what_runs_them():
    # issue 32's acceptance, in terms of the deps (test_pipeline_dvc.py checks DVC's own verdict)
    def stale(path: str) -> set[str]:
        return {s for s in STAGES if any(path == d or path.startswith(d + "/") for d in stage_deps.listed_code_deps(s))}

    assert stale("pipeline/viz/trials.py") == {"evaluate", "evaluate_two_stage", "track"}
    assert not stale("pipeline/servo/loop.py") & {"acquire", "featurize", "train", "import", "featurize_import"}
    assert not stale("pipeline/descriptors/moments.py") & {"acquire", "train", "import"}
    assert {"acquire", "import"} <= stale("pipeline/render.py")


def test_dvcignore_hides_no_module_a_stage_imports():
    # .dvcignore leaves the tooling inside a directory a stage depends on (the viewer's
    # screenshots, an acquisition's Rerun file) out of it; a module a stage runs left out
    # would never re-run it.
    seen = stage_deps.visible_files()
    needed = {stage_deps.module_path(m) for s in STAGES for m in stage_deps.stage_modules(s, stage_deps.spec(s)["cmd"])}
    assert not needed - seen, f".dvcignore hides {sorted(needed - seen)} from DVC, but stages import them"
    assert "pipeline/viz/screenshot.py" not in seen  # the tooling is left out: the check above can fail


def test_the_cli_imports_each_stage_inside_its_command_only():
    # The closure counts only the CLI's module-level imports: a stage module imported at module
    # level would be a dependency of every stage.
    assert not {m for m in direct_imports("pipeline.cli", top_level_only=True) if m.startswith("pipeline.stages")}


def test_reading_params_imports_no_scene_descriptor_or_controller():
    # config's registries hold names only: a stage imports the modules it looks up
    from imports import closure

    loaded = closure({"pipeline.config"})
    heavy = {m for m in loaded if m.rsplit(".", 1)[-1] not in ("__init__",) and m.count(".") >= 2}
    assert heavy <= {"pipeline.servo.settings"}, heavy


def test_no_import_cycles_in_pipeline():
    assert cycles() == []


def test_the_build_stage_lists_every_analytic_peer_s_files():
    # DVC cannot take a stage's outs from params: the one build stage names them itself
    from conftest import default_params_dict

    peers = default_params_dict()["analytic_models"]
    build = stage_deps.dvc_stages()["build"]
    want = sorted(f"data/models/{m}.{ext}" for m in peers for ext in ("safetensors", "json"))
    assert sorted(map(str, build["outs"])) == want, (
        "dvc.yaml stage 'build': its outs must be data/models/<peer>.{safetensors,json} for every analytic_models entry"
    )
    features = {f"data/features/{p['dataset']}" for p in peers.values()}
    assert features <= {str(d) for d in build["deps"]}
