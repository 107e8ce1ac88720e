"""``guard.py WORKER_PID [--clean DIR] -- COMMAND…``: COMMAND, ended with its children if the worker dies.

A Dask worker killed mid-task (the scheduler then reruns the task elsewhere) leaves the DVC
run it started going on: its stages would compute for nobody and hold the cores. This guard
runs COMMAND in a process group of its own and ends that group (SIGTERM, which the stage
commands handle by discarding their partial outputs) when the worker is gone or when the
guard itself is terminated, and then removes DIR (the task's clone, which the dead worker can no
longer remove). Linux asks the kernel to signal it when its parent dies; elsewhere
it polls the worker's pid. COMMAND is reaped only once its group is ended: until then its
zombie keeps the group's number (COMMAND's pid) from going to another process.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time


def started_at(pid: int) -> int | None:
    """When process ``pid`` started (clock ticks after boot, /proc's field 22); None when it is
    gone, a zombie, or there is no /proc. With its pid it names one process: pids are reused."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except (OSError, ValueError):
        return None
    return None if fields[0] in ("Z", "X") else int(fields[19])


def alive(pid: int, start: int | None = None) -> bool:
    """Whether process ``pid`` lives (not a zombie) and, given ``start`` (:func:`started_at`), is
    still the process that started then, not a later one that got its pid."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    if not os.path.isdir("/proc"):
        return True  # no way to tell a zombie or a reused pid: alive, which at worst keeps a clone
    now = started_at(pid)
    return now is not None and (start is None or now == start)


def main(argv: list[str]) -> int:
    worker = int(argv[0])
    clean = argv[argv.index("--clean") + 1] if "--clean" in argv[: argv.index("--")] else None
    command = argv[argv.index("--") + 1 :]
    worker_start = started_at(worker)  # the worker is this guard's parent, alive now
    orphaned = threading.Event()
    child = subprocess.Popen(command, start_new_session=True)
    # The group's number is COMMAND's pid, and it stays the group's only while COMMAND is not
    # reaped (its zombie holds the pid; Linux gives no new process a pid that a live process
    # has for its group). Reaped, the number may soon be a stranger's group (pids wrap within
    # minutes). So COMMAND is watched without reaping it, and reaped only once its group is
    # ended; after that nothing here signals the group.
    reaping = threading.Event()
    signalling = threading.RLock()  # reentrant: the signal handlers run on the main thread

    def end(*_: object) -> None:
        with signalling:
            if not reaping.is_set():
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(child.pid, signal.SIGTERM)

    def terminated(*_: object) -> None:  # PR_SET_PDEATHSIG's signal, or someone's kill
        orphaned.set()
        end()

    signal.signal(signal.SIGTERM, terminated)

    def interrupted(*_: object) -> None:
        end()
        sys.exit(130)

    signal.signal(signal.SIGINT, interrupted)
    try:  # Linux: SIGTERM to this guard when the worker (its parent) dies
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass

    def watch() -> None:
        while not _exited(child.pid):
            if not alive(worker, worker_start):
                orphaned.set()
                end()
                return
            time.sleep(1.0)

    threading.Thread(target=watch, daemon=True).start()
    os.waitid(os.P_PID, child.pid, os.WEXITED | os.WNOWAIT)  # exited; not reaped
    _end_group(child.pid)  # whatever COMMAND left behind in its group (a stage's pool) goes with it
    with signalling:
        reaping.set()
    code = child.wait()
    if orphaned.is_set() and clean and not alive(worker, worker_start):
        import shutil

        shutil.rmtree(clean, ignore_errors=True)
        with contextlib.suppress(OSError):  # the owner file beside it (pipeline/ablations/task.py)
            os.unlink(clean.rstrip("/") + ".sweep-owner")
        return 143
    return code


def _exited(pid: int) -> bool:
    """Whether child ``pid`` has exited, without reaping it (a reaped one has exited too)."""
    try:
        return os.waitid(os.P_PID, pid, os.WEXITED | os.WNOWAIT | os.WNOHANG) is not None
    except ChildProcessError:
        return True


def _end_group(pgid: int, grace_s: float = 10.0) -> None:
    """SIGTERM the process group ``pgid`` (again whenever a new member shows up), SIGKILL what is
    left after ``grace_s``; return once no member is alive.

    Its leader, process ``pgid``, must have exited and not been reaped: its zombie keeps the
    number the group's, so no signal here reaches a stranger. A zombie is still a member for
    killpg, which therefore never fails here: the members alive are counted in /proc.
    """
    deadline, signalled = time.monotonic() + grace_s, set[int]()
    while True:
        alive = _live_members(pgid)
        if alive is None:  # no /proc: SIGTERM, the grace, SIGKILL
            _end_group_blind(pgid, grace_s)
            return
        if not alive:
            return
        if time.monotonic() > deadline:
            os.killpg(pgid, signal.SIGKILL)
        elif not alive <= signalled:
            os.killpg(pgid, signal.SIGTERM)
            signalled |= alive
        time.sleep(0.1)


def _live_members(pgid: int) -> set[int] | None:
    """The pids of the processes in group ``pgid`` that are alive (zombies are not); None without /proc."""
    try:
        pids = [int(d) for d in os.listdir("/proc") if d.isdigit()]
    except OSError:
        return None
    alive = set()
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as f:
                state, _ppid, pgrp = f.read().rsplit(")", 1)[1].split()[:3]
        except (OSError, ValueError):  # gone meanwhile
            continue
        if int(pgrp) == pgid and state not in ("Z", "X"):
            alive.add(pid)
    return alive


def _end_group_blind(pgid: int, grace_s: float) -> None:
    """:func:`_end_group` where no member can be seen: SIGTERM, up to ``grace_s`` for the group to
    be gone (where a zombie is no member for killpg), then SIGKILL."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pgid, signal.SIGTERM)
    deadline = time.monotonic() + grace_s
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.2)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pgid, signal.SIGKILL)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
