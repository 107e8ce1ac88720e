"""``guard.py WORKER_PID [--clean DIR] -- COMMAND…``: COMMAND, ended with its children if the worker dies.

A Dask worker killed mid-task (the scheduler then reruns the task elsewhere) leaves the DVC
run it started going on: its stages would compute for nobody and hold the cores. This guard
runs COMMAND in a process group of its own and ends that group (SIGTERM, which the stage
commands handle by discarding their partial outputs) when the worker is gone or when the
guard itself is terminated, and then removes DIR (the task's clone, which the dead worker can no
longer remove). Linux asks the kernel to signal it when its parent dies; elsewhere
it polls the worker's pid.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return os.getppid() == pid or _not_zombie(pid)


def _not_zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return True


def main(argv: list[str]) -> int:
    worker = int(argv[0])
    clean = argv[argv.index("--clean") + 1] if "--clean" in argv[: argv.index("--")] else None
    command = argv[argv.index("--") + 1 :]
    orphaned = threading.Event()
    child = subprocess.Popen(command, start_new_session=True)

    def end(*_: object) -> None:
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
        while child.poll() is None:
            if not _alive(worker):
                orphaned.set()
                end()
                return
            time.sleep(1.0)

    threading.Thread(target=watch, daemon=True).start()
    code = child.wait()
    _end_group(child.pid)  # whatever COMMAND left behind in its group (a stage's pool) goes with it
    if orphaned.is_set() and clean and not _alive(worker):
        import shutil

        shutil.rmtree(clean, ignore_errors=True)
        with contextlib.suppress(OSError):  # the owner file beside it (pipeline/ablations/task.py)
            os.unlink(clean.rstrip("/") + ".sweep-owner")
        return 143
    return code


def _end_group(pgid: int, grace_s: float = 10.0) -> None:
    """SIGTERM the process group, SIGKILL what is left after ``grace_s``; return once it is empty."""
    sig, deadline = signal.SIGTERM, time.monotonic() + grace_s
    while True:
        try:
            os.killpg(pgid, sig)
        except ProcessLookupError:
            return
        if time.monotonic() > deadline:
            sig = signal.SIGKILL
        time.sleep(0.2)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
