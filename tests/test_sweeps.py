"""The ablation sweep through DVC's local queue, an embedded Dask cluster and a scheduler with two
workers started by hand (one killed mid-sweep): the same dvc.lock entries, metrics and table.

Each run is a clean clone of one project (tests/sweep_project.py) whose committed dvc.lock was
made "on another machine" (every output's hash differs from what this machine computes), as in a
user's fresh clone on another CPU: the baseline must come from the clone's own run.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml
from sweep_project import EXPERIMENTS, ONLY, commit_other_machines_lock, exp_refs, make_project, run

pytestmark = pytest.mark.slow

UPSTREAM = ["acquire@points4", "featurize@points4", "train@points4_points", "evaluate@table1"]
ONLY_ARGS = [a for name in ONLY for a in ("--only", name)]


@pytest.fixture(scope="module")
def origin(tmp_path_factory) -> Path:
    root = make_project(tmp_path_factory.mktemp("sweeps") / "origin")
    commit_other_machines_lock(root)
    return root


def clean_clone(origin: Path, dest: Path) -> tuple[Path, dict[str, str]]:
    run(["git", "clone", "-q", str(origin), str(dest)], dest.parent)
    env = {**os.environ, "PYTHONPATH": str(dest)}
    env.pop("DVC_CACHE_DIR", None)
    return dest, env


def pipeline(args: list[str], root: Path, env: dict[str, str]) -> str:
    return run([sys.executable, "-m", "pipeline", *args], root, env)


def outcome(root: Path) -> dict:
    """Per experiment: its dvc.lock entries up to evaluate@table1 and its metrics files' contents."""
    cache = Path(run(["dvc", "cache", "dir"], root).strip())
    refs = exp_refs(root)
    assert set(EXPERIMENTS) <= set(refs), refs
    out = {}
    for name in EXPERIMENTS:
        lock = yaml.safe_load(run(["git", "show", f"{refs[name]}:dvc.lock"], root))["stages"]
        entries = {s: lock[s] for s in UPSTREAM}
        metrics = {}
        for o in entries["evaluate@table1"]["outs"] + entries["train@points4_points"]["outs"]:
            if o["path"].startswith("data/metrics/") and o["path"].endswith(".json"):
                metrics[o["path"]] = json.loads((cache / "files" / "md5" / o["md5"][:2] / o["md5"][2:]).read_text())
        out[name] = {"lock": entries, "metrics": metrics}
    out["table"] = (root / "data/tables/ablations.md").read_text()
    return out


@pytest.fixture(scope="module")
def through_the_queue(origin, tmp_path_factory) -> dict:
    """The reference: ``ablations run`` through DVC's local queue, in a clean clone."""
    queue, env = clean_clone(origin, tmp_path_factory.mktemp("queue") / "clone")
    said = pipeline(["ablations", "run", *ONLY_ARGS, "--jobs", "2"], queue, env)
    assert "made other bytes than commit" in said  # the committed lock is another machine's
    expected = outcome(queue)
    for name in EXPERIMENTS:
        assert expected[name]["metrics"]["data/metrics/evaluate/table1.json"]["ratios"]["1"]["trials"] == 2
    return expected


def test_a_local_cluster_gives_the_queue_s_bytes_and_a_restart_skips_what_is_done(origin, through_the_queue, tmp_path):
    local, env = clean_clone(origin, tmp_path / "local")
    said = pipeline(["ablations", "run", *ONLY_ARGS, "--scheduler", "local:2"], local, env)
    assert "2 shared build(s)" in said and "made other bytes than commit" in said
    assert outcome(local) == through_the_queue
    again = pipeline(["ablations", "run", *ONLY_ARGS, "--scheduler", "local:2"], local, env)
    assert "3 already stored, 0 to run" in again  # a restarted driver skips finished variants
    shown = json.loads(run(["dvc", "exp", "show", "--json"], local))
    assert {g["name"] for e in shown for g in e.get("experiments") or []} >= set(EXPERIMENTS)


def test_two_workers_by_hand_one_killed_mid_sweep_give_the_queue_s_bytes(origin, through_the_queue, tmp_path):
    hand, env = clean_clone(origin, tmp_path / "hand")
    assert by_hand_killing_one_worker(hand, env) == through_the_queue


def by_hand_killing_one_worker(root: Path, env: dict[str, str]) -> dict:
    """``dask scheduler`` and two ``dask worker`` processes on localhost; the second worker is
    killed (SIGKILL) while it runs a task, and the sweep still completes on the first."""
    bin_dir = Path(sys.executable).parent
    file = root.parent / "scheduler.json"
    started = []
    try:
        started.append(
            subprocess.Popen(
                [
                    str(bin_dir / "dask"),
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(file),
                ],
                env=env,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        for _ in range(2):
            started.append(
                subprocess.Popen(
                    [
                        str(bin_dir / "dask"),
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--nworkers",
                        "1",
                        "--no-dashboard",
                        "--no-nanny",
                    ],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        driver = subprocess.Popen(
            [sys.executable, "-m", "pipeline", "ablations", "run", *ONLY_ARGS, "--scheduler", address],
            cwd=root,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        lines, killed = [], None
        for line in driver.stdout:
            lines.append(line)
            if killed is None and " baseline on " in line:
                killed = _kill_a_busy_worker(address, started[1:])
        assert driver.wait(timeout=600) == 0, "".join(lines)
        assert killed is not None, "".join(lines)
        left = list((Path(tempfile.gettempdir()) / "pipeline-sweeps").glob(f"{killed}-*"))
        assert not left, f"the killed worker's clone left behind: {left}"
        return outcome(root)
    finally:
        for p in reversed(started):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in started:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def _kill_a_busy_worker(address: str, workers: list[subprocess.Popen]) -> str:
    """SIGKILL the first of ``workers`` seen running a task after the baseline, a few seconds
    into it (its DVC run under way); the task's key."""
    from distributed import Client

    by_pid = {p.pid: p for p in workers}
    with Client(address, timeout="10s") as c:
        pids = c.run(os.getpid)  # worker address -> its process
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            for addr, keys in c.processing().items():
                if keys and pids.get(addr) in by_pid:
                    time.sleep(4)
                    by_pid[pids[addr]].send_signal(signal.SIGKILL)
                    return str(keys[0])
            time.sleep(0.3)
    raise AssertionError("no worker ran a task after the baseline")
