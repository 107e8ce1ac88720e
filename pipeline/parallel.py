"""Work spread over every core, with results that do not depend on how many there are.

:func:`process_pool` is a pool of worker processes that each run one task at a time on one
thread (torch and OpenCV pinned to one), fork from a server that imported the pipeline once,
ignore Ctrl-C (the stage handles it) and exit once the stage that started them is gone.
Callers give every task its own seed and put results back in task order, so the bytes are
the same whatever the worker count.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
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


class _Pool(ProcessPoolExecutor):
    """A ProcessPoolExecutor that starts its workers with Ctrl-C and SIGTERM held back, and
    whose ``with`` block, left by an exception (an error, Ctrl-C, SIGTERM), drops the tasks
    not yet started (it waits for the running ones only).

    A signal that unwound the stage while the pool started a worker (between the fork
    server's fork and the pool's record of the pid) would leave a worker the pool does not
    know of, half started (a traceback on stderr): it takes a stop sentinel meant for a
    known worker, and the pool's shutdown would wait forever for that one.
    """

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Any:
        # submit starts a worker while the pool has fewer than it may
        with _signals_held():
            return super().submit(fn, *args, **kwargs)

    def __exit__(self, exc_type: Any, exc_val: Any, exc_tb: Any) -> Any:
        self.shutdown(wait=True, cancel_futures=exc_type is not None)
        return False


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """SIGINT and SIGTERM that arrive in the block are acted on at its end (on the main thread;
    elsewhere Python runs no handler anyway)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    before = {sig: signal.signal(sig, lambda signum, _frame: held.append(signum)) for sig in _HELD}
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        for signum in held:
            signal.raise_signal(signum)  # its own handler now runs (raises) here


_HELD = (signal.SIGINT, signal.SIGTERM)


def process_pool(
    workers: int, preload: list[str], initializer: Callable[..., None] | None = None, initargs: tuple[Any, ...] = ()
) -> ProcessPoolExecutor:
    """A pool of ``workers`` processes; ``preload``: the modules its fork server imports once
    (unless :func:`start_server` started it already). Left by an exception, it drops the
    tasks not yet started."""
    ctx = _context(preload)
    return _Pool(
        max_workers=workers, mp_context=ctx, initializer=_start_worker, initargs=(os.getpid(), initializer, initargs)
    )
