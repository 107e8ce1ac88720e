"""One sweep task, as a Dask worker runs it: a fresh clone, DVC through the shared remote, the result.

Every task works in a clone of the driver's commit of its own (its own DVC cache) and shares
stage outputs with the other tasks only through the DVC remote: it starts from the baseline's
``dvc.lock`` and the remote's run-cache entries, runs DVC with ``--pull`` (a stage whose lock
entry or run-cache entry matches is restored from the remote, not run), and pushes its
run-cache (the entries and outputs of every stage that ran) whether or not it succeeded. So
a retry, on this worker or another, restores what an earlier attempt finished; nothing is
written outside the clone but content-addressed files in the remote, which is what makes a
retry idempotent.

Kinds: ``baseline`` (``dvc repro`` of the targets at the commit's params), ``shared`` (one
stage several variants rerun alike, with one of their overrides) and ``variant`` (``dvc exp run
-n <name> -S … <target>``: an experiment, returned as a git bundle of its ref with its metrics
and ``dvc.lock``). A stage that fails is a result (``ok`` False, the end of the log), not an
exception: Dask retries exceptions, and a stage that fails fails again. Infrastructure errors
(the clone, the remote) raise, and are retried.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from pipeline.ablations import guard

LOG_LINES = 25
REMOTE_NAME = "sweeps"


@dataclass(frozen=True)
class TaskSpec:
    kind: str  # baseline, shared, variant
    key: str  # the Dask key: baseline-<commit>, shared-<signature>, variant-<experiment>
    repo: str  # what `git clone` takes: the driver's repository (a path or URL every worker reaches)
    commit: str
    remote: str  # the DVC remote's URL (a local directory by default)
    targets: tuple[str, ...]  # the stages to reproduce
    overrides: tuple[str, ...] = ()  # `-S` arguments
    name: str | None = None  # the experiment's name (variant)
    workdir: str | None = None  # where clones go (default: the system's temporary directory)


@dataclass
class TaskResult:
    key: str
    ok: bool
    worker: str
    seconds: float
    lock: str | None = None  # the clone's dvc.lock after the run
    metrics: dict[str, tuple[str, str]] = field(default_factory=dict)  # path -> (md5, JSON text)
    ref: str | None = None  # the experiment's git ref (variant)
    bundle: bytes | None = None  # `git bundle` of that ref, against the commit
    ran: tuple[str, ...] = ()  # stages that ran (others were restored)
    log: str = ""  # the end of DVC's output
    environment: dict[str, Any] = field(default_factory=dict)  # stage -> the fingerprint it ran with


class TaskError(RuntimeError):
    """The clone, the remote or git failed: worth a retry (elsewhere)."""


def _dvc() -> str:
    here = Path(sys.executable).parent / "dvc"  # the worker's environment's, not whatever PATH finds first
    return str(here) if here.exists() else "dvc"


def _env(clone: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("DVC_")}
    env["PYTHONPATH"] = str(clone)  # the stage commands import the clone's pipeline, whatever the worker's
    return env


def _guarded(args: list[str], clone: Path | None) -> list[str]:
    """``args`` run under :mod:`pipeline.ablations.guard`: ended, with its children, if this worker
    dies (and then ``clone`` removed)."""
    # guard runs as a file: the clone's PYTHONPATH need not reach this one
    return [sys.executable, guard.__file__, str(os.getpid()), *(["--clean", str(clone)] if clone else []), "--", *args]


def run_logged(args: list[str], cwd: Path, log: list[str], check: bool = True, clone: Path | None = None) -> int:
    """Run ``args`` in ``cwd`` (guarded), appending its output to ``log``; raise TaskError if ``check``."""
    proc = subprocess.run(
        _guarded(args, clone or cwd), cwd=cwd, env=_env(cwd), stdin=subprocess.DEVNULL, capture_output=True, text=True
    )
    log.append(f"$ {' '.join(args)}\n{proc.stdout}{proc.stderr}")
    if check and proc.returncode != 0:
        raise TaskError(f"`{' '.join(args)}` failed (exit {proc.returncode}):\n{tail(log)}")
    return proc.returncode


def tail(log: list[str], lines: int = LOG_LINES) -> str:
    import re

    text = "\n".join(log)
    kept = [s for s in re.split(r"[\r\n]+", text) if s.strip()]  # progress bars redraw with \r
    return "\n".join(kept[-lines:])


OWNER = ".sweep-owner"  # beside each clone <dir>: <dir>.sweep-owner, "<host> <pid> <start>" of the worker that made it


def _remove_orphans(root: Path) -> None:
    """Remove the clones that a dead worker on this host left behind (killed mid-task, its guard
    had no chance to): their owner's process is gone."""
    import socket

    for owner in root.glob(f"*{OWNER}"):
        d = owner.with_name(owner.name.removesuffix(OWNER))
        try:
            host, pid, *start = owner.read_text().split()
            worker, started = int(pid), (int(start[0]) if start else None)
        except (OSError, ValueError):
            continue
        if host != socket.gethostname():
            continue
        alive = guard.alive(worker, started)
        if not alive:
            _remove(d)


def _remove(clone: Path) -> None:
    shutil.rmtree(clone, ignore_errors=True)
    clone.with_name(clone.name + OWNER).unlink(missing_ok=True)


def _clone(spec: TaskSpec, base_lock: str | None, log: list[str]) -> Path:
    import socket

    root = Path(spec.workdir or tempfile.gettempdir()) / "pipeline-sweeps"
    root.mkdir(parents=True, exist_ok=True)
    _remove_orphans(root)
    clone = Path(tempfile.mkdtemp(prefix=f"{spec.key[:60]}-", dir=root))
    me, started = os.getpid(), guard.started_at(os.getpid())
    owner = f"{socket.gethostname()} {me}" + ("" if started is None else f" {started}")
    (clone.parent / f"{clone.name}{OWNER}").write_text(owner)
    try:
        _checkout(spec, base_lock, clone, root, log)
    except BaseException:
        _remove(clone)
        raise
    return clone


def _checkout(spec: TaskSpec, base_lock: str | None, clone: Path, root: Path, log: list[str]) -> None:
    run_logged(["git", "clone", "--quiet", "--no-checkout", spec.repo, str(clone)], root, log, clone=clone)
    if run_logged(["git", "checkout", "--quiet", "--detach", spec.commit], clone, log, check=False) != 0:
        run_logged(["git", "fetch", "--quiet", "origin", spec.commit], clone, log)  # not on a branch
        run_logged(["git", "checkout", "--quiet", "--detach", spec.commit], clone, log)
    # `dvc config` and `dvc remote add --local` would write this, at a second of start-up each
    (clone / ".dvc" / "config.local").write_text(
        f"[core]\n    analytics = false\n    remote = {REMOTE_NAME}\n"
        f"['remote \"{REMOTE_NAME}\"']\n    url = {spec.remote}\n"
    )
    if base_lock is not None:  # the baseline as this sweep computed it (it may differ from the commit's)
        (clone / "dvc.lock").write_text(base_lock)
    # The run-cache's entries (small YAML files; the outputs they name are pulled when restored)
    code = "from dvc.repo import Repo\nr = Repo('.')\ntry:\n    r.stage_cache.pull(None)\nfinally:\n    r.close()\n"
    run_logged([sys.executable, "-c", code], clone, log)


def _ran(log: list[str]) -> tuple[str, ...]:
    import re

    return tuple(dict.fromkeys(re.findall(r"Running stage '([^']+)'", "\n".join(log))))


def _metrics(clone: Path, lock_text: str) -> dict[str, tuple[str, str]]:
    """The JSON metrics and statistics files the report reads (data/metrics/…), with their hashes."""
    out: dict[str, tuple[str, str]] = {}
    lock = yaml.safe_load(lock_text) or {}
    for stage in (lock.get("stages") or {}).values():
        for o in stage.get("outs") or []:
            path = str(o.get("path", ""))
            if path.startswith("data/metrics/") and path.endswith(".json") and (clone / path).is_file():
                text = (clone / path).read_text()
                if hashlib.md5(text.encode()).hexdigest() == o.get("md5"):
                    out[path] = (str(o["md5"]), text)
    return out


def _bundle(clone: Path, spec: TaskSpec, log: list[str]) -> tuple[str, bytes]:
    refs = subprocess.run(
        ["git", "for-each-ref", "--format=%(refname)", "refs/exps/"], cwd=clone, capture_output=True, text=True
    ).stdout.split()
    mine = [r for r in refs if r.rsplit("/", 1)[-1] == spec.name]
    if len(mine) != 1:
        raise TaskError(f"{spec.name}: dvc exp run made no experiment ref ({refs})")
    path = clone / ".git" / "sweep.bundle"
    run_logged(["git", "bundle", "create", "--quiet", str(path), mine[0], f"^{spec.commit}"], clone, log)
    return mine[0], path.read_bytes()


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid {os.getpid()}"


def run_task(spec: TaskSpec, baseline: TaskResult | None = None, *needs: TaskResult) -> TaskResult:
    """Run one task (see the module docstring); ``baseline``: the baseline task's result, whose
    ``dvc.lock`` the clone starts from; ``needs``: the shared builds waited for (not read: their
    stages come from the remote's run-cache)."""
    from pipeline import fingerprint

    t0 = time.monotonic()
    log: list[str] = []
    if baseline is not None and not baseline.ok:
        return TaskResult(spec.key, False, _worker_name(), 0.0, log="the baseline failed:\n" + baseline.log)
    clone = _clone(spec, baseline.lock if baseline else None, log)
    try:
        dvc = _dvc()
        if spec.kind == "baseline":
            args = [dvc, "repro", "--pull", *spec.targets]
        else:
            args = [dvc, "exp", "run", "--pull", *(["-n", spec.name] if spec.name else [])]
            for o in spec.overrides:
                args += ["-S", o]
            args += list(spec.targets)
        code = run_logged(args, clone, log, check=False)
        # the run-cache of every stage that ran, also when one failed: a retry restores them
        run_logged([dvc, "push", "--run-cache", "--quiet"], clone, log)
        if code != 0:
            return TaskResult(spec.key, False, _worker_name(), time.monotonic() - t0, ran=_ran(log), log=tail(log))
        lock = (clone / "dvc.lock").read_text()
        ref, bundle = _bundle(clone, spec, log) if spec.kind == "variant" else (None, None)
        # where each stage that ran here computed (the records the stage commands wrote)
        records = clone / fingerprint.RECORDS
        env = {p.stem: json.loads(p.read_text()) for p in sorted(records.glob("*.json"))} if records.is_dir() else {}
        return TaskResult(
            spec.key,
            True,
            _worker_name(),
            time.monotonic() - t0,
            lock=lock,
            metrics=_metrics(clone, lock),
            ref=ref,
            bundle=bundle,
            ran=_ran(log),
            log=tail(log),
            environment=env,
        )
    finally:
        _remove(clone)


_FINGERPRINT = (
    "import json, sys, pipeline\n"
    "from pipeline import fingerprint\n"
    "print(json.dumps(fingerprint.fingerprint(sys.argv[1])))"
)


def deciding_environment(lock_text: str) -> dict[str, Any]:
    """The entries of the fingerprint a stage on this worker computes with that decide outputs'
    bytes, for the packages ``lock_text`` pins (a fresh process: what a stage command sees)."""
    from pipeline import fingerprint
    from pipeline.provenance import flatten

    with tempfile.TemporaryDirectory() as tmp:
        lock = Path(tmp) / "requirements.lock"
        lock.write_text(lock_text)
        proc = subprocess.run([sys.executable, "-c", _FINGERPRINT, str(lock)], capture_output=True, text=True)
    if proc.returncode != 0:
        return {"error": (proc.stderr.strip().splitlines() or ["?"])[-1]}
    flat = flatten(json.loads(proc.stdout), "env")
    return {k.removeprefix("env."): v for k, v in flat.items() if fingerprint.deciding(k.removeprefix("env."))}
