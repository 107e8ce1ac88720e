"""The DVC side of the ablations: queue the variants, run the queue, collect the metrics.

Each variant is one ``dvc exp run --queue -n <ablation>-<variant> -S … evaluate@<experiment>``:
DVC runs it from HEAD (plus the workspace's uncommitted changes) in a temporary copy, reruns
only the stages the overrides touch on the way to that target, and restores the others from
the cache. The baseline is HEAD's own metrics, which ``dvc repro`` in the workspace makes (and
puts in the cache the experiments share). Experiments already stored for HEAD with the same
overrides are reused, so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import json
import re
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from pipeline import paths
from pipeline.ablations.definitions import BASELINE, Plan, Variant
from pipeline.ablations.rules import Measurement
from pipeline.errors import AblationError

Echo = Callable[[str], None]
POLL_S = 10.0
# Code and params the experiments are made of: they must be committed (DESIGN.md, Amendments).
SOURCES = ("params.yaml", "dvc.yaml", "pipeline")


@dataclass(frozen=True)
class StoredExp:
    """One experiment of ``dvc exp show --json`` under the HEAD baseline."""

    name: str
    state: str  # success, failed, queued, running (DVC's executor state)
    error: str | None
    params: dict  # params.yaml as the experiment ran it
    metrics: dict[str, dict | None]  # metrics file -> its content (None: unreadable)
    log: str | None  # the queue task's log file


@dataclass(frozen=True)
class ExpShow:
    head: str
    baseline_metrics: dict[str, dict | None]
    exps: dict[str, StoredExp]
    workspace_metrics: dict[str, dict | None] | None = None  # the workspace's own (its dvc.lock), if shown
    differing_outs: tuple[str, ...] = ()  # outputs whose hash in the workspace's dvc.lock is not HEAD's

    def with_baseline(self, metrics: dict[str, dict | None]) -> ExpShow:
        return replace(self, baseline_metrics=metrics)


def _run(args: list[str], capture: bool = True) -> str:
    try:
        proc = subprocess.run(args, capture_output=capture, text=True)
    except FileNotFoundError:
        raise AblationError(f"`{args[0]}` not found (is the environment activated?)") from None
    if proc.returncode != 0:
        tail = "\n".join((proc.stderr or proc.stdout or "").strip().splitlines()[-15:])
        raise AblationError(f"`{' '.join(args)}` failed (exit {proc.returncode})" + (f":\n{tail}" if tail else ""))
    return proc.stdout if capture else ""


def _metrics_of(data: dict | None, cache_dir: Path | None = None) -> dict[str, dict | None]:
    """The metrics files of one revision, and its full statistics: the JSON outputs under
    ``data/metrics/`` (evaluate's and train's, which are outputs, not DVC metrics, so that
    ``dvc metrics show`` stays readable), read from the DVC cache by their hash."""
    out: dict[str, dict | None] = {}
    for path, entry in ((data or {}).get("metrics") or {}).items():
        out[path] = entry.get("data") if isinstance(entry, dict) and "error" not in entry else None
    if cache_dir is not None:
        for path, entry in ((data or {}).get("outs") or {}).items():
            if path.startswith("data/metrics/") and path.endswith(".json") and isinstance(entry, dict):
                digest = entry.get("hash") or ""
                blob = cache_dir / "files" / "md5" / digest[:2] / digest[2:]
                try:
                    out[path] = json.loads(blob.read_text())
                except (OSError, ValueError):
                    out[path] = None
    return out


def _out_hashes(data: dict | None) -> dict[str, str]:
    return {p: str(e.get("hash")) for p, e in ((data or {}).get("outs") or {}).items() if isinstance(e, dict)}


def parse_exp_show(data: list[dict], head: str, cache_dir: Path | None = None) -> ExpShow:
    """The HEAD baseline's metrics and its experiments, from ``dvc exp show --json`` (and the
    DVC cache at ``cache_dir``, for the statistics files); also the workspace's metrics, and
    which outputs its ``dvc.lock`` has other bytes of than HEAD's (another CPU or library
    build makes other bytes, pipeline/fingerprint.py)."""
    workspace = next((e for e in data if e.get("rev") == "workspace"), None)
    for entry in data:
        if entry.get("rev") != head:
            continue
        exps: dict[str, StoredExp] = {}
        for group in entry.get("experiments") or []:
            name = group.get("name")
            revs = group.get("revs") or []
            if not name or not revs:
                continue
            rev = revs[0]
            executor = group.get("executor") or {}
            state = executor.get("state") or ("failed" if rev.get("error") else "success")
            err = rev.get("error")
            rdata = rev.get("data") or {}
            exps[name] = StoredExp(
                name=name,
                state=state,
                error=(err or {}).get("msg") if err else None,
                params=((rdata.get("params") or {}).get("params.yaml") or {}).get("data") or {},
                metrics=_metrics_of(rdata, cache_dir),
                log=(executor.get("local") or {}).get("log"),
            )
        ws_metrics = _metrics_of(workspace.get("data"), cache_dir) if workspace else None
        ours, committed = _out_hashes((workspace or {}).get("data")), _out_hashes(entry.get("data"))
        differing = tuple(sorted(p for p in ours if p in committed and ours[p] != committed[p]))
        return ExpShow(head, _metrics_of(entry.get("data"), cache_dir), exps, ws_metrics, differing)
    raise AblationError(f"dvc exp show: no entry for HEAD ({head[:7]})")


def _value_at(params: dict, key: str) -> tuple[bool, Any]:
    node: Any = params
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return False, None
        node = node[part]
    return True, node


def matches(exp: StoredExp, variant: Variant) -> bool:
    """A stored experiment is this variant's if it succeeded with the variant's overrides."""
    if exp.state != "success" or exp.error:
        return False
    for o in variant.overrides:
        found, value = _value_at(exp.params, o.key)
        if not found or value != o.value:
            return False
    return True


def measurement(metrics: dict[str, dict | None], experiment: str, model: str) -> Measurement:
    return Measurement(
        evaluate=metrics.get(paths.evaluate_metrics(experiment).as_posix()),
        train=metrics.get(paths.train_metrics(model).as_posix()),
    )


def collect(plan: Plan, shown: ExpShow) -> tuple[dict[str, dict[str, Measurement | None]], list[Variant]]:
    """Each ablation's measurements by variant (``baseline`` from HEAD), and the failed variants."""
    results: dict[str, dict[str, Measurement | None]] = {}
    failed: list[Variant] = []
    for a_name, ab in plan.definitions.ablations.items():
        res: dict[str, Measurement | None] = {
            BASELINE: measurement(shown.baseline_metrics, ab.experiment, plan.models[a_name])
        }
        for v in plan.of(a_name):
            exp = shown.exps.get(v.exp_name)
            if exp is not None and matches(exp, v):
                res[v.name] = measurement(exp.metrics, v.experiment, v.model)
            else:
                res[v.name] = None
                failed.append(v)
        results[a_name] = res
    return results, failed


def parse_queue_status(text: str) -> tuple[list[tuple[str, str, str]], int]:
    """``dvc queue status`` → [(task, name, status)] and the number of live workers."""
    rows, workers = [], 0
    for line in text.splitlines():
        tok = line.split()
        if line.startswith("Worker status:"):
            nums = [int(t) for t in line.replace(",", " ").split() if t.isdigit()]
            workers = sum(nums)
        elif len(tok) >= 4 and tok[0] != "Task" and tok[-1] in ("Queued", "Running", "Success", "Failed"):
            rows.append((tok[0], tok[1], tok[-1]))
    return rows, workers


def round_robin(variants: list[Variant]) -> list[Variant]:
    """Queue order: the first variant of each ablation, then the second, … so that two parallel
    workers rarely rebuild the same upstream stage (e.g. one 10 000-pose acquisition) at once."""
    by_ab: dict[str, list[Variant]] = {}
    for v in variants:
        by_ab.setdefault(v.ablation, []).append(v)
    out: list[Variant] = []
    depth = max((len(vs) for vs in by_ab.values()), default=0)
    for i in range(depth):
        out += [vs[i] for vs in by_ab.values() if i < len(vs)]
    return out


class Dvc:
    """The few git and DVC commands the ablations need (a class so tests can fake it)."""

    def head(self, rev: str = "HEAD") -> str:
        try:
            return _run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"]).strip()
        except AblationError:
            raise AblationError(f"no commit {rev!r} in this repository") from None

    def dirty(self, sources: tuple[str, ...] = SOURCES) -> list[str]:
        out = _run(["git", "status", "--porcelain", "--", *sources])
        return [line[3:] for line in out.splitlines() if line.strip()]

    def repro(self, targets: list[str] | tuple[str, ...] = ()) -> None:
        _run(["dvc", "repro", *targets], capture=False)

    def cache_dir(self) -> Path:
        return Path(_run(["dvc", "cache", "dir"]).strip())

    def exp_show(self, rev: str | None = None) -> list[dict]:
        text = _run(["dvc", "exp", "show", "--json", *(["--rev", rev] if rev else [])])
        try:
            return json.loads(text)
        except ValueError as err:
            raise AblationError(f"dvc exp show --json: not JSON ({err})") from None

    def remove(self, names: list[str]) -> None:
        if names:
            _run(["dvc", "exp", "remove", *names])

    def queue(self, v: Variant) -> None:
        args = ["dvc", "exp", "run", "--queue", "-n", v.exp_name]
        for o in v.overrides:
            args += ["-S", o.arg]
        _run([*args, v.target])

    def start(self, jobs: int) -> None:
        # The workers it spawns inherit its stdout and stderr: captured through pipes, they would
        # hold them open and the call would return only once the whole queue has run.
        args = ["dvc", "queue", "start", "-j", str(jobs)]
        with tempfile.TemporaryFile("w+") as out:
            code = subprocess.run(args, stdin=subprocess.DEVNULL, stdout=out, stderr=out).returncode
            if code != 0:
                out.seek(0)
                raise AblationError(f"`{' '.join(args)}` failed (exit {code}):\n{out.read().strip()}")

    def status(self) -> tuple[list[tuple[str, str, str]], int]:
        return parse_queue_status(_run(["dvc", "queue", "status"]))


def _fmt_s(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m} min {s:02d} s" if m else f"{s} s"


def refuse_dirty(dvc: Dvc) -> None:
    dirty = dvc.dirty()
    if dirty:
        raise AblationError(
            "uncommitted changes in " + ", ".join(dirty) + ": the ablations are measured "
            "against HEAD; commit or stash them first"
        )


def still_to_run(plan: Plan, dvc: Dvc, shown: ExpShow, rerun: bool, echo: Echo, only: set[str] | None) -> list[Variant]:
    """The variants with no experiment stored for HEAD with their overrides (all with ``rerun``);
    stale or failed experiments of those names are removed first."""
    wanted = [v for v in plan.variants if only is None or v.ablation in only]
    todo, reuse, stale = [], [], []
    for v in wanted:
        exp = shown.exps.get(v.exp_name)
        if exp is not None and matches(exp, v) and not rerun:
            reuse.append(v)
        else:
            todo.append(v)
            if exp is not None:
                stale.append(v.exp_name)
    dvc.remove(stale)
    echo(
        f"ablations: {len(wanted)} variants at {shown.head[:7]}: {len(reuse)} already stored, "
        f"{len(todo)} to run" + (f" ({len(stale)} stale or failed removed)" if stale else "")
    )
    return todo


def differing_note(n_outputs: int, head: str, whose: str = "this clone's `dvc repro`") -> str:
    """The one line that says why the baseline is not read from the commit's dvc.lock."""
    return (
        f"ablations: {whose} made other bytes than commit {head[:7]}'s dvc.lock in {n_outputs} output(s) "
        "(another CPU or library build: `python -m pipeline environment` names what differs from the machine "
        "that made it); the baseline and every variant are this sweep's own runs"
    )


def run_queue(
    plan: Plan, dvc: Dvc, jobs: int, rerun: bool, echo: Echo, only: set[str] | None = None, poll_s: float = POLL_S
) -> None:
    """Bring the workspace to HEAD's params (``dvc repro`` of the compared experiments), queue what is
    missing, run, wait."""
    refuse_dirty(dvc)
    # the experiments compared (the baseline), and the cache every experiment starts from
    targets = sorted({v.target for v in plan.variants if only is None or v.ablation in only})
    echo(f"ablations: dvc repro {' '.join(targets)}")
    dvc.repro(targets)
    head = dvc.head()
    shown = parse_exp_show(dvc.exp_show(), head, dvc.cache_dir())
    if shown.differing_outs:
        echo(differing_note(len(shown.differing_outs), head))
    todo = still_to_run(plan, dvc, shown, rerun, echo, only)
    if not todo:
        return
    before = {task for task, _, _ in dvc.status()[0]}
    for v in round_robin(todo):
        dvc.queue(v)
        echo(f"  queued {v.exp_name}: {' '.join('-S ' + o.arg for o in v.overrides)} {v.target}")
    t0 = time.monotonic()
    dvc.start(jobs)
    echo(
        f"ablations: dvc queue start -j {jobs}; waiting (Ctrl-C stops waiting, not the queue: "
        "`dvc queue status`, `dvc queue kill <name>`)"
    )
    names = {v.exp_name for v in todo}
    last: tuple = ()
    idle_polls = 0
    while True:
        rows, workers = dvc.status()
        ours = {name: st for task, name, st in rows if name in names and task not in before}
        queued = sorted(n for n, s in ours.items() if s == "Queued")
        running = sorted(n for n, s in ours.items() if s == "Running")
        failed = sorted(n for n, s in ours.items() if s == "Failed")
        finished = len(names) - len(queued) - len(running)
        state = (finished, tuple(failed), tuple(running))
        if state != last:  # a line whenever something starts, ends or fails
            echo(
                f"  [{_fmt_s(time.monotonic() - t0)}] {finished}/{len(names)} done"
                + (f", {len(failed)} failed ({', '.join(failed)})" if failed else "")
                + (f"; running {', '.join(running)}" if running else "")
            )
            last = state
        if not queued and not running:
            break
        idle_polls = idle_polls + 1 if (queued and not running and workers == 0) else 0
        if idle_polls >= 3:  # workers exit when they find the queue empty; restart them
            echo("  no queue worker alive with experiments queued: dvc queue start again")
            dvc.start(jobs)
            idle_polls = 0
        time.sleep(poll_s)
    echo(f"ablations: queue finished in {_fmt_s(time.monotonic() - t0)}")


def failure_report(failed: list[Variant], shown: ExpShow, lines: int = 12, logs: dict[str, str] | None = None) -> str:
    """Which variants have no measurement, with the end of each one's log (``logs``: a sweep's
    task logs by experiment, for variants that ran on Dask)."""
    parts = []
    for v in failed:
        exp = shown.exps.get(v.exp_name)
        head = f"{v.exp_name} ({' '.join('-S ' + o.arg for o in v.overrides)} {v.target}): "
        if logs and v.exp_name in logs:
            tail = "\n".join("    " + s for s in logs[v.exp_name].splitlines()[-lines:])
            parts.append(head + "failed on Dask; the end of its log:\n" + tail)
            continue
        if exp is None:
            parts.append(head + "no experiment stored (run `python -m pipeline ablations run`)")
            continue
        if exp.state != "success" or exp.error:
            head += f"{exp.state}" + (f", {exp.error}" if exp.error else "")
        else:
            head += "stored with other params (ablations.yaml changed since: run again)"
        tail = ""
        if exp.log and Path(exp.log).is_file():
            # progress bars redraw with \r: keep each line's last state
            log = [s for s in re.split(r"[\r\n]+", Path(exp.log).read_text(errors="replace")) if s.strip()]
            tail = "\n".join("    " + s for s in log[-lines:])
        parts.append(head + (f"; log {exp.log}:\n{tail}" if tail else f" (see `dvc queue logs {v.exp_name}`)"))
    return "\n".join(parts)
