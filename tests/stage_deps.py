"""The code each dvc.yaml stage runs, as the deps dvc.yaml lists: its command's import closure.

A stage's command imports its stage module and what that imports (``tests/imports.py``, a
static graph), and at run time the modules of the names it looks up: the registries' scenes,
descriptors and controllers (:mod:`pipeline.registry`) and the params sections checked when
first read (``pipeline.config.SECTION_CLASSES``). :data:`LOOKUPS` says which each stage's
command looks up; ``tests/test_pipeline_dvc.py`` checks it against what a ``dvc repro``
really imports.

A foreach stage's items share one deps list, so the closure is the union over whatever names
its params may give (an ablation's ``-S`` may name another scene or model). A subpackage whose
modules the closure holds all is one directory entry; other modules are listed one by one.

    python tests/stage_deps.py            # print each stage's code deps
    python tests/stage_deps.py --write    # put them into dvc.yaml
"""

from __future__ import annotations

import re
import sys
from functools import cache
from pathlib import Path

from imports import ROOT, closure, module_file

# What each stage's command looks up by name: a params section or a registry, and which of its
# names ("*": any). camera/sensor, robot, perturbations and models are sections whose class lives
# in one module; scenes, descriptors and controllers (analytic_models: the peers') are registries.
LOOKUPS: dict[str, dict[str, tuple[str, ...]]] = {
    "acquire": {
        "camera": (),
        "sensor": (),
        "robot": (),
        "perturbations": (),
        "augmentations": (),
        "scenes": ("*",),
    },
    "featurize": {"camera": (), "descriptors": ("*",)},
    "train": {"models": ()},
    "build": {
        "sensor": (),
        "descriptors": ("points", "correlation"),
        "scenes": ("*",),
        "augmentations": (),  # the windows laws' light variants
        "controllers": ("ibvs", "pbvs", "photometric", "windows"),
    },
    "evaluate": {
        "camera": (),
        "sensor": (),
        "robot": (),
        "arrival": (),
        "perturbations": (),
        "models": (),
        "scenes": ("*",),
        "descriptors": ("*",),
        "controllers": ("*",),
    },
    "bounds": {"camera": (), "sensor": (), "robot": (), "scenes": ("*",)},
    "report": {"sensor": (), "robot": ()},
}
LOOKUPS["domain"] = LOOKUPS["evaluate"]
LOOKUPS["track"] = {**LOOKUPS["evaluate"], "velocity_robot": (), "tracking": (), "tracking_experiments": ()}
COMMAND_OF = {"import": "acquire", "featurize_import": "featurize", "evaluate_two_stage": "evaluate"}


def _registry(kind: str):
    import pipeline.config  # noqa: F401  (the tables)
    from pipeline.controllers import CONTROLLERS
    from pipeline.descriptors import DESCRIPTORS
    from pipeline.scenes import SCENES

    return {"scenes": SCENES, "descriptors": DESCRIPTORS, "controllers": CONTROLLERS}[kind]


def looked_up_modules(command: str) -> set[str]:
    """The modules ``command``'s stage imports by name at run time."""
    from pipeline.config import SECTION_CLASSES

    out: set[str] = set()
    for what, names in LOOKUPS[command].items():
        if what in SECTION_CLASSES:
            out.add(SECTION_CLASSES[what][0])
            continue
        registry = _registry(what)
        out |= {registry.module(n) for n in (registry.names() if names == ("*",) else names)}
    return out


def entry_modules(cmd: str) -> set[str]:
    """``python -m pipeline <command> …`` runs the CLI and the command's stage module."""
    m = re.match(r"python -m pipeline (\w+)", cmd)
    assert m, f"a stage command that is not `python -m pipeline <command>`: {cmd}"
    return {"pipeline.__main__", "pipeline.cli", f"pipeline.stages.{m.group(1)}"}


def command_of(stage: str) -> str:
    return COMMAND_OF.get(stage, stage)


def stage_modules(stage: str, cmd: str) -> set[str]:
    """Every pipeline module the stage's command may import."""
    return closure(entry_modules(cmd) | looked_up_modules(command_of(stage)), shallow=frozenset({"pipeline.cli"}))


def module_path(module: str) -> str:
    f = module_file(module)
    assert f is not None, module
    return str(f.relative_to(ROOT))


@cache
def visible_files() -> frozenset[str]:
    """The files below pipeline/ that DVC sees (not left out by .dvcignore), relative to the root."""
    from dvc.repo import Repo

    repo = Repo(str(ROOT))
    try:
        found = repo.dvcignore.find(repo.fs, str(ROOT / "pipeline"))
    finally:
        repo.close()
    return frozenset(str(Path(f).relative_to(ROOT)) if Path(f).is_absolute() else str(f) for f in found)


def code_deps(modules: set[str]) -> list[str]:
    """``modules`` as dvc.yaml deps: a subpackage directory where every file DVC sees in it is one
    of them, else the module files, sorted."""
    files = {module_path(m) for m in modules}
    seen = visible_files()
    packages = sorted({str(Path(f).parent) for f in seen if Path(f).parent != Path("pipeline")}, key=len)
    deps: set[str] = set()
    covered: set[str] = set()
    for package in packages:  # outermost first
        if any(package.startswith(c + "/") for c in covered):
            continue
        inside = {f for f in seen if f.startswith(package + "/")}
        if inside and inside <= files:
            deps.add(package)
            covered.add(package)
    deps |= {f for f in files if not any(f.startswith(c + "/") for c in covered)}
    return sorted(deps)


def dvc_stages() -> dict[str, dict]:
    import yaml

    return yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def spec(stage: str) -> dict:
    s = dvc_stages()[stage]
    return s.get("do", s)


def expected_code_deps(stage: str) -> list[str]:
    return code_deps(stage_modules(stage, spec(stage)["cmd"]))


def listed_code_deps(stage: str) -> list[str]:
    return [str(d) for d in spec(stage)["deps"] if str(d).startswith("pipeline")]


def write_dvc_yaml() -> bool:
    """Put every stage's expected code deps into dvc.yaml (keeping its data deps and the rest
    of the file as written); whether anything changed."""
    path = ROOT / "dvc.yaml"
    text = path.read_text()
    out = text
    for stage in dvc_stages():
        lines = out.splitlines(keepends=True)
        start = next(i for i, line in enumerate(lines) if re.match(rf"  {re.escape(stage)}:\s*$", line))
        deps_at = next(i for i in range(start + 1, len(lines)) if re.match(r"\s+deps:", lines[i]))
        indent = re.match(r"(\s+)deps:", lines[deps_at]).group(1)
        end = deps_at + 1
        while end < len(lines) and lines[end].startswith(indent + "  - "):
            end += 1
        data = [d for d in spec(stage)["deps"] if not str(d).startswith("pipeline")]
        items = [f'"{d}"' if "$" in str(d) else str(d) for d in data] + expected_code_deps(stage)
        block = [f"{indent}deps:\n"] + [f"{indent}  - {d}\n" for d in items]
        out = "".join(lines[:deps_at] + block + lines[end:])
    if out != text:
        path.write_text(out)
    return out != text


if __name__ == "__main__":
    if "--write" in sys.argv[1:]:
        print("dvc.yaml " + ("updated" if write_dvc_yaml() else "up to date"))
    else:
        for stage in dvc_stages():
            print(f"{stage}:")
            for d in expected_code_deps(stage):
                print(f"  - {d}")
