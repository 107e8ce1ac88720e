"""A git + DVC project on tiny params with two small ablations, for the sweep tests.

``planar_points`` has two variants that share the planar acquisition (a shared build) and
``gain_points`` one that reruns only the evaluation; all three reproduce ``evaluate@table1``.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import yaml
from conftest import ROOT, tiny_params_dict

ABLATIONS = {
    "ablations": {
        "planar_points": {
            "section": "2.3",
            "claim": "With four coplanar points the servo converges to displaced positions.",
            "experiment": "table1",
            "variants": {
                "planar": ["scenes.points4.planar=true"],
                "planar_h10": ["scenes.points4.planar=true", "models.points4_points.hidden=[10]"],
            },
            "agree_if": [{"metric": "translation_mm", "of": "planar", "over": "baseline", "at_least": 2.0}],
        },
        "gain_points": {
            "section": "3.4",
            "claim": "Half the gain converges too.",
            "experiment": "table1",
            "variants": {"half": ["+experiments.table1.servo.gain=0.5"]},
            "agree_if": [{"metric": "converged", "of": "half", "at_least": 0.0}],
        },
    }
}
ONLY = ("planar_points", "gain_points")
EXPERIMENTS = ("planar_points-planar", "planar_points-planar_h10", "gain_points-half")


def run(cmd: list[str], cwd: Path, env: dict | None = None, check: bool = True) -> str:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env)
    if check:
        assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return proc.stdout + proc.stderr


def make_project(root: Path) -> Path:
    """A committed project at ``root`` (tiny params, the two ablations), its DVC cache its own."""
    root.mkdir(parents=True, exist_ok=True)
    shutil.copytree(ROOT / "pipeline", root / "pipeline", ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("dvc.yaml", ".gitignore", ".dvcignore", "requirements.lock"):
        shutil.copy(ROOT / name, root / name)
    params = tiny_params_dict()
    params["datasets"]["points4"].update(train=150, test=40)
    params["models"]["points4_points"].update(epochs=20)
    params["experiments"]["table1"].update(trials=2, ratios=[1])
    (root / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    (root / "ablations.yaml").write_text(yaml.safe_dump(ABLATIONS, sort_keys=False))
    run(["git", "init", "-q", "-b", "main"], root)
    run(["dvc", "init", "-q"], root)
    run(["dvc", "config", "core.analytics", "false"], root)
    run(["git", "add", "-A"], root)
    run(["git", "-c", "user.name=ci", "-c", "user.email=ci@example.invalid", "commit", "-qm", "project"], root)
    return root


def doctor_lock(text: str) -> str:
    """``dvc.lock`` as another machine would have made it: every output's hash replaced (where it
    is an output and where a later stage depends on it), the code's and the params' kept."""
    import hashlib

    lock = yaml.safe_load(text)
    outs = {str(o["md5"]) for st in lock["stages"].values() for o in st.get("outs") or []}
    for h in sorted(outs):
        stem, dot, ext = h.partition(".")
        text = text.replace(h, hashlib.md5(stem.encode()).hexdigest() + dot + ext)
    return text


def commit_other_machines_lock(root: Path) -> None:
    """Reproduce, then commit a dvc.lock whose outputs' hashes this machine never produces."""
    run(["dvc", "repro", "evaluate@table1"], root)
    (root / "dvc.lock").write_text(doctor_lock((root / "dvc.lock").read_text()))
    run(["git", "add", "dvc.lock"], root)
    run(["git", "-c", "user.name=ci", "-c", "user.email=ci@example.invalid", "commit", "-qm", "lock"], root)


def exp_refs(root: Path) -> dict[str, str]:
    """Experiment name → its git ref, for the experiments stored in ``root``."""
    out = run(["git", "for-each-ref", "--format=%(refname)", "refs/exps/"], root).split()
    return {r.rsplit("/", 1)[-1]: r for r in out if r.count("/") >= 4}


def lock_entries(root: Path, ref: str, stages: list[str]) -> dict:
    """The ``dvc.lock`` entries of ``stages`` in the experiment at ``ref``."""
    lock = yaml.safe_load(run(["git", "show", f"{ref}:dvc.lock"], root))
    return {s: lock["stages"][s] for s in stages if s in lock["stages"]}
