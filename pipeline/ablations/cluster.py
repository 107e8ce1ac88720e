"""The sweep on Dask distributed: ``ablations run --scheduler local[:N]`` or ``--scheduler ADDRESS``.

The driver (this process) turns the variants still to run into a Dask task graph (one
``baseline`` task, one task for each stage several variants rerun alike, one task a variant:
pipeline/ablations/graph.py), submits it to an embedded ``LocalCluster`` of N single-threaded
worker processes or to a running scheduler, and imports each result as it comes: the
experiment's git ref (so ``dvc exp show`` lists it as if DVC's queue had run it) and its
metrics files into this repository's DVC cache. Every task runs in a fresh clone on its
worker (pipeline/ablations/task.py) and shares outputs only through the DVC remote, which all
workers must reach. A restarted driver finds the experiments already imported and runs only
the others; a task whose worker dies is rerun elsewhere by the scheduler.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.ablations.definitions import Plan, Variant
from pipeline.ablations.exps import (
    Dvc,
    Echo,
    _fmt_s,
    _run,
    differing_note,
    parse_exp_show,
    refuse_dirty,
    round_robin,
    still_to_run,
)
from pipeline.ablations.graph import Builds, load_stages, plan_builds
from pipeline.ablations.task import TaskResult, TaskSpec, deciding_environment, run_task
from pipeline.errors import AblationError

DEFAULT_REMOTE = Path(".dvc/tmp/sweeps/remote")  # a local directory: enough for one machine
LOGS = Path(".dvc/tmp/sweeps/logs")  # each task's log, by Dask key
RETRIES = 2  # a task that raised (a clone, the remote) is tried this many more times


def parse_scheduler(text: str) -> tuple[str, int | None]:
    """``local`` (a worker a core), ``local:N`` or a scheduler's address (``tcp://host:8786``)."""
    if text == "local" or text.startswith("local:"):
        _, _, n = text.partition(":")
        if n and (not n.isdigit() or int(n) < 1):
            raise AblationError(f"--scheduler {text}: local:N takes a number of workers ≥ 1")
        return "local", int(n) if n else None
    if "://" not in text and ":" not in text:
        raise AblationError(f"--scheduler {text}: expected local, local:N or a scheduler address (tcp://host:8786)")
    return text, None


@contextmanager
def client_for(scheduler: str, echo: Echo, wait_s: float = 60.0) -> Iterator[Any]:
    """A Dask client: of an embedded LocalCluster of single-threaded workers, or of a running scheduler."""
    import logging

    from distributed import Client, LocalCluster

    address, n = parse_scheduler(scheduler)
    if address == "local":
        if n is None:  # a worker a core
            n = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,  # a failed task is reported once, by the driver
        )
        echo(f"ablations: a LocalCluster of {n} single-threaded worker(s)")
        try:
            with Client(cluster) as client:
                yield client
        finally:
            cluster.close()
        return
    try:
        client = Client(address, timeout="20s")
    except OSError as err:
        raise AblationError(f"--scheduler {address}: no Dask scheduler answers there ({err})") from None
    try:
        try:
            client.wait_for_workers(1, timeout=wait_s)
        except TimeoutError:
            raise AblationError(
                f"--scheduler {address}: no worker joined within {wait_s:.0f} s "
                f"(start them with `dask worker {address}`)"
            ) from None
        echo(f"ablations: scheduler {address}, {len(client.scheduler_info()['workers'])} worker(s)")
        yield client
    finally:
        client.close()


@dataclass
class Swept:
    baseline_metrics: dict[str, dict | None] | None = None
    logs: dict[str, str] = field(default_factory=dict)  # experiment -> the end of its failed task's log
    results: dict[str, TaskResult] = field(default_factory=dict)  # Dask key -> result


def _git(args: list[str], cwd: Path | None = None) -> str:
    proc = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise AblationError(f"`git {' '.join(args)}` failed: {proc.stderr.strip()}")
    return proc.stdout


def _root() -> Path:
    return Path(_git(["rev-parse", "--show-toplevel"]).strip())


def remote_url(remote: str | None, root: Path) -> str:
    """The DVC remote every task shares outputs through: a URL, or a local directory (made here)."""
    text = remote or str(root / DEFAULT_REMOTE)
    if "://" in text:
        return text
    path = Path(text).expanduser()
    path = path if path.is_absolute() else root / path
    path.mkdir(parents=True, exist_ok=True)
    return str(path)


def check_environments(client: Any, lock_text: str, echo: Echo) -> None:
    """Every worker must compute with what decides bytes here (packages, kernels, CPU flags)."""
    ours = deciding_environment(lock_text)
    theirs = client.run(deciding_environment, lock_text)
    for worker, env in sorted(theirs.items()):
        diff = [k for k in sorted(set(ours) | set(env)) if ours.get(k) != env.get(k)]
        if diff:
            shown = "; ".join(
                f"{k}: {ours.get(k, '<absent>')!r} here, {env.get(k, '<absent>')!r} there" for k in diff[:4]
            )
            raise AblationError(
                f"worker {worker} would compute other bytes ({len(diff)} difference(s): {shown}): install "
                "requirements.lock on every node (docs/sweeps.md)"
            )
    echo(f"ablations: {len(theirs)} worker(s) compute with the same packages and kernels as this machine")


def seed_remote(dvc_bin: str, targets: list[str], echo: Echo) -> None:
    """Push what this repository's cache has of the commit's outputs to the remote, so the baseline
    task restores them instead of computing them (missing ones are left to it)."""
    proc = subprocess.run([dvc_bin, "push", "-r", "sweeps", "--with-deps", *targets], capture_output=True, text=True)
    note = "" if proc.returncode == 0 else " (some outputs are not in this cache: the baseline task makes them)"
    echo(f"ablations: pushed this cache's outputs of the baseline to the remote{note}")


def import_result(r: TaskResult, cache_dir: Path, root: Path) -> None:
    """An experiment's metrics files into this cache (so ``dvc exp show`` reads them), then its ref."""
    import hashlib

    for md5, text in r.metrics.values():
        blob = cache_dir / "files" / "md5" / md5[:2] / md5[2:]
        data = text.encode()
        if blob.exists() or hashlib.md5(data).hexdigest() != md5:
            continue
        blob.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=blob.parent, prefix=".tmp-")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o444)  # DVC keeps its cache read-only
        os.replace(tmp, blob)
    if r.bundle and r.ref:
        with tempfile.NamedTemporaryFile(suffix=".bundle") as f:
            f.write(r.bundle)
            f.flush()
            _git(["fetch", "--quiet", f.name, f"+{r.ref}:{r.ref}"], root)


def _specs(
    plan: Plan, only: set[str] | None, todo: list[Variant], builds: Builds, head: str, repo: str, remote: str
) -> tuple[TaskSpec, dict[str, TaskSpec], dict[str, TaskSpec]]:
    # the baseline of every ablation reported, whether or not its variants still run
    targets = sorted({v.target for v in plan.variants if only is None or v.ablation in only})
    base = TaskSpec("baseline", f"baseline-{head[:12]}", repo, head, remote, tuple(targets))
    shared = {
        k: TaskSpec(
            "shared", f"shared-{b.stage}-{k}", repo, head, remote, (b.stage,), tuple(o.arg for o in b.variant.overrides)
        )
        for k, b in builds.shared.items()
    }
    variants = {
        v.exp_name: TaskSpec(
            "variant",
            f"variant-{v.exp_name}",
            repo,
            head,
            remote,
            (v.target,),
            tuple(o.arg for o in v.overrides),
            v.exp_name,
        )
        for v in todo
    }
    return base, shared, variants


def run_sweep(
    plan: Plan,
    dvc: Dvc,
    scheduler: str,
    rerun: bool,
    echo: Echo,
    only: set[str] | None = None,
    remote: str | None = None,
    repo: str | None = None,
    retries: int = RETRIES,
) -> Swept:
    """Run the variants not yet stored for HEAD on Dask and import them (see the module docstring)."""
    import yaml
    from distributed import as_completed

    from pipeline.ablations.task import _dvc

    refuse_dirty(dvc)
    root = _root()
    head = dvc.head()
    cache_dir = dvc.cache_dir()
    shown = parse_exp_show(dvc.exp_show(), head, cache_dir)
    todo = still_to_run(plan, dvc, shown, rerun, echo, only)
    swept = Swept()
    url = remote_url(remote, root)
    _run([_dvc(), "remote", "add", "--local", "--force", "sweeps", url])
    base_params = yaml.safe_load((root / "params.yaml").read_text())
    builds = plan_builds(load_stages(root), base_params, todo)
    base, shared, variants = _specs(plan, only, todo, builds, head, repo or str(root), url)
    seed_remote(_dvc(), list(base.targets), echo)
    lock_text = (root / "requirements.lock").read_text() if (root / "requirements.lock").is_file() else ""
    LOGS.mkdir(parents=True, exist_ok=True)
    with client_for(scheduler, echo) as client:
        check_environments(client, lock_text, echo)
        f_base = client.submit(run_task, base, key=base.key, pure=False, retries=retries, priority=100)
        futures = {f_base: base}
        f_shared: dict[str, Any] = {}
        for k, b in builds.shared.items():  # in dependency order: a build's needs are submitted before it
            spec = shared[k]
            f = client.submit(
                run_task,
                spec,
                f_base,
                *(f_shared[n] for n in b.needs),
                key=spec.key,
                pure=False,
                retries=retries,
                priority=50,
            )
            f_shared[k], futures[f] = f, spec
        order = round_robin(todo)
        for i, v in enumerate(order):
            spec = variants[v.exp_name]
            f = client.submit(
                run_task,
                spec,
                f_base,
                *(f_shared[k] for k in builds.needs[v.exp_name]),
                key=spec.key,
                pure=False,
                retries=retries,
                priority=-i,
            )
            futures[f] = spec
        echo(
            f"ablations: {len(todo)} variant(s), {len(builds.shared)} shared build(s) and the baseline submitted; "
            f"remote {url}"
        )
        t0 = time.monotonic()
        done = failed = 0
        for f in as_completed(list(futures)):
            spec = futures[f]
            try:
                r: TaskResult = f.result()
            except Exception as err:  # retries exhausted, a lost worker three times: report it
                r = TaskResult(spec.key, False, "?", 0.0, log=f"{type(err).__name__}: {err}")
            swept.results[spec.key] = r
            (LOGS / f"{spec.key}.log").write_text(r.log + "\n")
            if spec.kind == "baseline":
                if not r.ok:
                    raise AblationError(f"the baseline task failed on {r.worker}; the end of its log:\n{r.log}")
                swept.baseline_metrics = {p: yaml.safe_load(text) for p, (_, text) in r.metrics.items()}
                differing = _differing_outs(root, head, r.lock or "")
                if differing:
                    echo(differing_note(differing, head, "the baseline task's `dvc repro`"))
                echo(f"  [{_fmt_s(time.monotonic() - t0)}] baseline on {r.worker} ({_ran_text(r)})")
                continue
            if spec.kind == "variant":
                if r.ok:
                    import_result(r, cache_dir, root)
                    done += 1
                else:
                    failed += 1
                    swept.logs[spec.name or spec.key] = r.log
                echo(
                    f"  [{_fmt_s(time.monotonic() - t0)}] {done + failed}/{len(variants)} done"
                    + (f", {failed} failed" if failed else "")
                    + f": {spec.name} {'ok' if r.ok else 'FAILED'} on {r.worker} in {_fmt_s(r.seconds)}"
                    + f" ({_ran_text(r)})"
                )
            else:
                echo(f"  [{_fmt_s(time.monotonic() - t0)}] shared {spec.targets[0]} on {r.worker} ({_ran_text(r)})")
        echo(f"ablations: sweep finished in {_fmt_s(time.monotonic() - t0)}")
    return swept


def _ran_text(r: TaskResult) -> str:
    return f"ran {', '.join(r.ran)}" if r.ran else "all restored"


def _differing_outs(root: Path, head: str, lock_text: str) -> int:
    """How many outputs the baseline task's dvc.lock has other bytes of than the commit's."""
    import yaml

    def outs(text: str) -> dict[str, str]:
        lock = yaml.safe_load(text) or {}
        return {
            str(o.get("path")): str(o.get("md5"))
            for st in (lock.get("stages") or {}).values()
            for o in st.get("outs") or []
        }

    try:
        committed = outs(_git(["show", f"{head}:dvc.lock"], root))
    except AblationError:
        return 0
    ours = outs(lock_text)
    return sum(1 for p, h in ours.items() if p in committed and committed[p] != h)
