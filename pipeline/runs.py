"""Runs that cannot break each other, and leave nothing behind.

- **A run's identity** is its process id and start time, ``<pid>-<start>`` (:func:`run_id`):
  unlike a pid alone it is never another process's, so whatever a run leaves (a temporary
  file beside an output, its temporary directory) says who owns it, and :func:`owner_alive`
  tells whether the owner still runs. A worker process works for its stage: it inherits the
  stage's id (``PIPELINE_RUN_ID``).
- **A run's temporary directory**, ``<tmp>/pipeline-<id>/`` (:func:`enter`), is the
  ``TMPDIR`` of the command and every process it starts: the worker pools' ``pymp-*``
  folders and torch's ``torchinductor_<user>`` cache go there. It is removed when the command
  ends, however it ends (an error, Ctrl-C, SIGTERM); one left by a run killed outright
  (SIGKILL) is swept by the next command, once its owner is gone.
- **A stage's lock** (:func:`stage_lock`): a second run of the stage that writes the same
  outputs (``train points4_points`` twice, or ``bounds`` and ``bounds points4``) refuses at
  once with one line naming the holder, instead of both writing the same files. The locks are
  ``.pipeline/locks/<stage>@<name>.lock`` files in the project, held with ``flock`` (released by
  the kernel even when the holder is killed), and removed by the holder on release.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

from pipeline.ablations import guard
from pipeline.errors import BusyError, OutputError

RUN_PREFIX = "pipeline-"
# A fork server listens on <run dir>/pymp-xxxxxxxx/listener-xxxxxxxx, and a Unix socket's path
# has at most 107 bytes: under a longer temporary directory the run's goes to /tmp instead.
SOCKET_ROOM = len("/pymp-xxxxxxxx/listener-xxxxxxxx")
MAX_SOCKET_PATH = 107
LOCK_DIR = Path(".pipeline/locks")
_RUN_ID = re.compile(r"^(\d+)-(\d+)$")


def _start_ticks(pid: int) -> int | None:
    """When process ``pid`` started (clock ticks since boot), or None if there is no such process
    (or it is a zombie: killed, not yet reaped). 0 where /proc is missing (then a pid is all we know)."""
    if os.path.isdir("/proc"):
        return guard.started_at(pid)
    return 0 if guard.alive(pid) else None


_OWN_ID: str | None = None


def _own_id() -> str:
    global _OWN_ID
    if _OWN_ID is None:
        _OWN_ID = f"{os.getpid()}-{_start_ticks(os.getpid()) or 0}"
    return _OWN_ID


def run_id() -> str:
    """This run's ``<pid>-<start>``; a worker's is its stage's (``PIPELINE_RUN_ID``, set by :func:`enter`)."""
    if _ENTERED is not None:
        return _own_id()
    inherited = os.environ.get("PIPELINE_RUN_ID")
    if inherited and _RUN_ID.match(inherited):
        return inherited
    return _own_id()


def forget_inherited() -> None:
    """A command line started by another run (``dvc repro`` inside ``ablations run``, say) is a
    run of its own, not a worker of that one."""
    if _ENTERED is None:
        os.environ.pop("PIPELINE_RUN_ID", None)


def owner_alive(owner: str) -> bool:
    """Whether the run ``owner`` (``<pid>-<start>``) still runs; False for a malformed id."""
    m = _RUN_ID.match(owner)
    if m is None:
        return False
    started = _start_ticks(int(m.group(1)))
    return started is not None and (started == int(m.group(2)) or started == 0 or int(m.group(2)) == 0)


# --------------------------------------------------------------------------- temporary directory

_ENTERED: Path | None = None


def sweep_stale_runs(tmp: Path) -> None:
    """Remove the temporary directories of runs that are gone (killed outright)."""
    try:
        entries = list(os.scandir(tmp))
    except OSError:
        return
    for entry in entries:
        owner = entry.name[len(RUN_PREFIX) :]
        if entry.name.startswith(RUN_PREFIX) and _RUN_ID.match(owner) and not owner_alive(owner):
            shutil.rmtree(entry.path, ignore_errors=True)


def _remove(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


def enter() -> Path:
    """Make this process's run directory its temporary directory and that of every process it
    starts; it is removed at exit (once per process: later calls return it)."""
    global _ENTERED
    if _ENTERED is not None:
        return _ENTERED
    import multiprocessing.util

    tmp = Path(tempfile.gettempdir())
    own = tmp / f"{RUN_PREFIX}{_own_id()}"
    if len(str(own)) + SOCKET_ROOM > MAX_SOCKET_PATH and os.access("/tmp", os.W_OK):
        tmp = Path("/tmp")
        own = tmp / f"{RUN_PREFIX}{_own_id()}"
    sweep_stale_runs(tmp)
    try:
        own.mkdir(mode=0o700, exist_ok=True)
    except OSError as err:
        raise OutputError(
            f"{own}: the run's temporary directory cannot be made ({err.strerror}); check TMPDIR"
        ) from None
    os.environ["PIPELINE_RUN_ID"] = _own_id()
    for var in ("TMPDIR", "TEMP", "TMP"):
        os.environ[var] = str(own)
    tempfile.tempdir = str(own)
    # Removed after multiprocessing has removed its own pymp-* folder inside (its finalizer has
    # priority -100; later ones run later): removed first, that finalizer would print a traceback.
    multiprocessing.util.Finalize(None, _remove, args=(own,), exitpriority=-1000)
    _ENTERED = own
    return own


# --------------------------------------------------------------------------- stage locks


def _holder(fd: int) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        info = json.loads(os.read(fd, 4096) or b"{}")
        since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(info["since"])))
        return f"pid {int(info['pid'])}, `{info['command']}`, since {since}"
    except (OSError, ValueError, KeyError, TypeError):
        return "a run that has not said who it is yet"


@contextmanager
def _one_lock(key: str) -> Iterator[None]:
    path = LOCK_DIR / f"{key}.lock"
    for _ in range(1000):
        try:
            LOCK_DIR.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except FileNotFoundError:
            continue  # another run removed the empty folder in between
        except OSError:
            yield  # a read-only project: no lock, and no output either (the stage says so)
            return
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise BusyError(
                f"{key}: another run is writing these outputs ({holder}); wait for it to end, or stop it"
            ) from None
        # The holder removes the file on release: a lock on a file no longer at `path` is no lock.
        try:
            same = os.path.samestat(os.fstat(fd), os.stat(path))
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    else:
        raise BusyError(f"{key}: its lock file {path} keeps being replaced; is the project folder being removed?")
    try:
        program = "python -m pipeline" if sys.argv[0].endswith("__main__.py") else Path(sys.argv[0]).name
        command = " ".join([program, *sys.argv[1:]]) if program in ("python -m pipeline", "pipeline") else key
        info = {"pid": os.getpid(), "command": command, "since": time.time()}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(info).encode())
        yield
    finally:
        try:
            os.unlink(path)
        finally:
            os.close(fd)
        for folder in (LOCK_DIR, LOCK_DIR.parent):  # leave no empty folder behind
            try:
                folder.rmdir()
            except OSError:
                break


@contextmanager
def stage_lock(*keys: str) -> Iterator[None]:
    """Hold the locks ``keys`` (``train@points4_points``, …) for the block, or raise BusyError
    naming the holder of the first one another run holds."""
    with ExitStack() as stack:
        for key in sorted(set(keys)):
            stack.enter_context(_one_lock(key))
        yield
