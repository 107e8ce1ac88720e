"""Work spread over every core, with results that do not depend on how many there are.

:func:`process_pool` is a pool of worker processes that each run one task at a time on one
thread (torch and OpenCV pinned to one), fork from a server that imported the pipeline once,
ignore Ctrl-C (the stage handles it) and exit once the stage that started them is gone.
Callers give every task its own seed and put results back in task order, so the bytes are
the same whatever the worker count.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from typing import Any


def default_workers() -> int:
    """The cores this process may run on."""
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def _exit_with(stage_pid: int) -> None:
    """Exit once the stage's process is gone.

    (A worker's parent is the fork server, not the stage, and the pool's pipes stay open while
    any worker holds them, so neither a parent-death signal nor an EOF would tell it.)
    """
    import threading
    import time

    def alive() -> bool:
        try:  # a killed stage stays a zombie until its parent reaps it: not alive either
            with open(f"/proc/{stage_pid}/stat") as f:
                return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
        except FileNotFoundError:
            return False
        except OSError:  # no /proc: whether the process exists at all
            try:
                os.kill(stage_pid, 0)
                return True
            except ProcessLookupError:
                return False

    def watch() -> None:
        while alive():
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _start_worker(stage_pid: int, initializer: Callable[..., None] | None, initargs: tuple) -> None:
    import cv2
    from threadpoolctl import threadpool_limits

    _exit_with(stage_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the stage's to handle, not each worker's
    # One core a worker, and the bits do not depend on thread counts. torch only where the fork
    # server preloaded it (training): importing it takes a trial worker seconds for nothing; one
    # imported later starts on one thread (OMP_NUM_THREADS).
    os.environ["OMP_NUM_THREADS"] = "1"
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)
    cv2.setNumThreads(1)
    threadpool_limits(1)  # numpy's and scipy's BLAS too: workers × BLAS threads would oversubscribe the cores
    if initializer is not None:
        initializer(*initargs)


def _context(preload: list[str]) -> Any:
    # forkserver, not fork: torch's and OpenCV's threads do not survive a fork of this process
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["pipeline.parallel", *preload])  # no effect once the server runs
    return ctx


def start_server(preload: list[str]) -> None:
    """Start the pools' fork server now, importing ``preload``: it does so on another core while
    this process goes on, so the first pool does not wait for those imports (about a second)."""
    import multiprocessing.forkserver

    _context(preload)
    multiprocessing.forkserver.ensure_running()


def process_pool(
    workers: int, preload: list[str], initializer: Callable[..., None] | None = None, initargs: tuple[Any, ...] = ()
) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes; ``preload``: the modules its fork server imports once
    (unless :func:`start_server` started it already)."""
    ctx = _context(preload)
    return ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_start_worker, initargs=(os.getpid(), initializer, initargs)
    )
