"""pipeline/ablations/guard.py: COMMAND's process group is ended, and no signal reaches another
group that got COMMAND's pid once COMMAND was reaped."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import ROOT

from pipeline.ablations import guard

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")

# The guard, with os.killpg checked: a group may be signalled only while its leader, the
# guard's child, is not reaped (its zombie holds the number). A killpg after the reap is
# reported and not sent (it could reach a stranger's group).
GUARD_CHECKED = f"""
import os, sys
sys.path.insert(0, {str(ROOT)!r})
from pipeline.ablations import guard

killpg = os.killpg

def checked(pgid, sig):
    try:
        os.waitid(os.P_PID, pgid, os.WEXITED | os.WNOWAIT | os.WNOHANG)
    except ChildProcessError:
        print(f"killpg({{pgid}}, {{sig}}) after its leader was reaped", file=sys.stderr, flush=True)
        raise ProcessLookupError from None
    killpg(pgid, sig)

os.killpg = checked
sys.exit(guard.main(sys.argv[1:]))
"""


def _stat(pid: int) -> tuple[str, int, int] | None:
    """State, parent and group of process ``pid``; None once it is gone."""
    try:
        state, ppid, pgrp = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[:3]
    except OSError:
        return None
    return state, int(ppid), int(pgrp)


def _running_in(pid: int, pgid: int) -> bool:
    s = _stat(pid)
    return s is not None and s[0] not in ("Z", "X") and s[2] == pgid


def _guard(*command: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", GUARD_CHECKED, str(os.getpid()), "--", *command],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def test_what_command_leaves_in_its_group_is_ended_before_command_is_reaped(tmp_path):
    pids = tmp_path / "pids"
    # COMMAND exits by itself at once, its background sleep still running in its group
    proc = _guard("sh", "-c", 'sleep 30 >/dev/null 2>&1 & echo $$ $! > "$0"; exit 3', str(pids))
    try:
        _, err = proc.communicate(timeout=20)
        leader, sleeper = map(int, pids.read_text().split())
        assert "after its leader was reaped" not in err, err
        assert proc.returncode == 3, err  # COMMAND's status
        assert not _running_in(sleeper, leader)
    finally:
        if pids.exists():
            leader, sleeper = map(int, pids.read_text().split())
            if _running_in(sleeper, leader):
                os.kill(sleeper, signal.SIGKILL)


def _running_members(pgid: int) -> list[int]:
    return [int(d) for d in os.listdir("/proc") if d.isdigit() and _running_in(int(d), pgid)]


def _child_of(ppid: int) -> int | None:
    """The process that ``ppid`` started in a group of its own, if any."""
    for d in os.listdir("/proc"):
        if d.isdigit() and (s := _stat(int(d))) and s[1] == ppid and s[2] == int(d):
            return int(d)
    return None


def _catches(pid: int, sig: int) -> bool:
    """Whether process ``pid`` has a handler for ``sig`` installed."""
    status = Path(f"/proc/{pid}/status").read_text()
    caught = int(next(line for line in status.splitlines() if line.startswith("SigCgt:")).split()[1], 16)
    return bool(caught >> (sig - 1) & 1)


def test_a_terminated_guard_ends_command_and_signals_nothing_after():
    proc = _guard("sleep", "30")
    try:
        deadline = time.monotonic() + 20
        # COMMAND runs and the guard handles SIGTERM (before, SIGTERM would just kill the guard)
        while (child := _child_of(proc.pid)) is None or not _catches(proc.pid, signal.SIGTERM):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.02)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
        assert "after its leader was reaped" not in err, err
        assert proc.returncode != 0, err
        assert not _running_in(child, child)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_end_group_kills_what_ignores_sigterm_after_the_grace_and_leaves_the_leader_unreaped():
    # the leader exits at once; its background sleep ignores SIGTERM (an ignored signal stays
    # ignored across fork and exec)
    leader = subprocess.Popen(["sh", "-c", "trap '' TERM; sleep 30 & exit 0"], start_new_session=True)
    os.waitid(os.P_PID, leader.pid, os.WEXITED | os.WNOWAIT)
    assert _running_members(leader.pid), "the sleep runs in the leader's group"
    started = time.monotonic()
    ending = threading.Thread(target=guard._end_group, args=(leader.pid, 0.5), daemon=True)
    ending.start()
    ending.join(timeout=5)
    # (left unreaped if not: the leader's zombie keeps the number this thread signals ours)
    assert not ending.is_alive(), "_end_group did not return once only the zombie leader was left"
    assert time.monotonic() - started >= 0.5  # SIGTERM did nothing; SIGKILL came after the grace
    assert _running_members(leader.pid) == []
    assert os.waitid(os.P_PID, leader.pid, os.WEXITED | os.WNOWAIT | os.WNOHANG) is not None  # not reaped
    assert leader.wait() == 0


def test_a_process_is_its_pid_and_start_time():
    me = os.getpid()
    start = guard.started_at(me)
    assert start is not None and guard.alive(me, start) and guard.alive(me)
    assert not guard.alive(me, start + 1)  # another process that got this pid later
    gone = subprocess.Popen(["true"])
    gone.wait()
    assert guard.started_at(gone.pid) is None and not guard.alive(gone.pid)
    zombie = subprocess.Popen(["true"])
    os.waitid(os.P_PID, zombie.pid, os.WEXITED | os.WNOWAIT)  # exited, not reaped
    assert not guard.alive(zombie.pid)
    zombie.wait()


def test_a_sweep_clone_is_removed_once_its_worker_is_gone_even_if_its_pid_is_reused(tmp_path):
    import socket

    from pipeline.ablations import task

    me, start, host = os.getpid(), guard.started_at(os.getpid()), socket.gethostname()
    owners = {
        "mine": f"{host} {me} {start}",
        "reused": f"{host} {me} {start - 1}",  # this pid, but the worker that made the clone started earlier
        "legacy": f"{host} {me}",  # no start time recorded: the pid alone
        "elsewhere": f"{host}-other {me} 1",  # another host's: not this host's to judge
    }
    for name, owner in owners.items():
        (tmp_path / name).mkdir()
        (tmp_path / f"{name}{task.OWNER}").write_text(owner)
    task._remove_orphans(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_dir()) == ["elsewhere", "legacy", "mine"]
    assert not (tmp_path / f"reused{task.OWNER}").exists()
