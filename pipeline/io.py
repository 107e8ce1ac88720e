"""File output that a stage can trust: all or nothing, named errors, no strays.

- Every output is written to a temporary file *beside* its target (``.<name>.<random>.tmp``)
  and renamed over it only once complete; on any error (an exception, Ctrl-C, a SIGTERM from
  ``dvc`` or a timeout) the temporary file is removed and the old target, if any, is kept.
- A temporary's name says which run owns it (``.<name>.<pid>-<start>.<random>.tmp``,
  :func:`pipeline.runs.run_id`). A run that was killed outright (SIGKILL) cannot clean up: its
  temporaries are swept by the next write of the same target, once their owner is gone; a
  concurrent run's are left alone.
- :func:`outputs` makes a stage's outputs one transaction: every file is staged first, and
  only when all are written are they renamed into place, so a failure on the third file
  leaves the first two untouched too.
- Any failure to write (a full disk, a file where a directory should be, a read-only mount)
  is an :class:`~pipeline.errors.OutputError` naming the target, whichever library wrote it:
  outputs are serialised in memory and written with Python's own file I/O, whose errors are
  ``OSError`` (libraries report them inconsistently: polars and safetensors as their own
  exception types, OpenCV's ``imwrite`` not at all).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from pipeline.errors import OutputError
from pipeline.runs import owner_alive, run_id


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _failed(path: Path, err: OSError) -> OutputError:
    return OutputError(f"{path}: cannot be written ({err.strerror or type(err).__name__})")


_SWEPT: set[Path] = set()  # targets swept by this process (once is enough: owners do not come back)


def _owner(temporary: str, target: str) -> str:
    """The run id in a temporary's name (``.<target>.<run>.<random><suffix>``; '' if none)."""
    return temporary[len(target) + 2 :].split(".", 1)[0]


def sweep_stale_temporaries(path: Path) -> None:
    """Remove what earlier, killed writes of ``path`` left beside it: the temporaries whose owner
    is gone (once per process and target). A running stage's temporaries stay."""
    key = path.resolve()
    if key in _SWEPT:
        return
    _SWEPT.add(key)
    parent = path.parent
    if not parent.is_dir():
        return
    for stale in parent.glob(f".{path.name}.*"):
        if stale.suffix in (".tmp", ".old", ".parts") and not owner_alive(_owner(stale.name, path.name)):
            if stale.is_dir() and not stale.is_symlink():
                shutil.rmtree(stale, ignore_errors=True)
            else:
                stale.unlink(missing_ok=True)


def temporary_beside(path: Path, suffix: str = ".tmp", directory: bool = False) -> Path:
    """A new empty temporary file (or directory) beside ``path``, after sweeping stale ones."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        sweep_stale_temporaries(path)
        if directory:
            tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.{run_id()}.", suffix=suffix, dir=path.parent))
            os.chmod(tmp, 0o777 & ~_umask())
        else:
            fd, name = tempfile.mkstemp(prefix=f".{path.name}.{run_id()}.", suffix=suffix, dir=path.parent)
            os.close(fd)
            tmp = Path(name)
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs are ordinary files
    except OSError as err:
        raise _failed(path, err) from None
    return tmp


@contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block succeeds.

    For writers that stream to a file (MCAP, Rerun); an ``OSError`` inside the block becomes
    an OutputError naming ``path``.
    """
    path = Path(path)
    tmp = temporary_beside(path)
    try:
        try:
            yield tmp
            os.replace(tmp, path)
        except OSError as err:
            raise _failed(path, err) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextmanager
def atomic_dir(path: Path | str) -> Iterator[Path]:
    """Yield a temporary directory beside ``path``; it replaces ``path`` on success."""
    path = Path(path)
    tmp = temporary_beside(path, directory=True)
    try:
        try:
            yield tmp
            if path.exists():
                # A directory cannot be renamed over a non-empty one: swap, then remove the old.
                old = temporary_beside(path, suffix=".old", directory=True)
                os.replace(path, old / path.name)
                os.replace(tmp, path)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, path)
        except OSError as err:
            raise _failed(path, err) from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _write_all(tmp: Path, data: bytes, target: Path) -> None:
    try:
        with open(tmp, "wb") as f:
            f.write(data)
    except OSError as err:
        raise _failed(target, err) from None


class Outputs:
    """A stage's outputs, staged beside their targets until :func:`outputs` commits them."""

    def __init__(self) -> None:
        self._staged: list[tuple[Path, Path]] = []

    def write_bytes(self, path: Path | str, data: bytes) -> None:
        path = Path(path)
        tmp = temporary_beside(path)
        self._staged.append((tmp, path))
        _write_all(tmp, data, path)

    def write_text(self, path: Path | str, text: str) -> None:
        self.write_bytes(path, text.encode("utf-8"))

    def write_json(self, path: Path | str, data: Any) -> None:
        self.write_bytes(path, json_bytes(data))

    def path(self, path: Path | str) -> Path:
        """A staged temporary file for a writer that streams to a path itself (``rerun rrd merge``)."""
        path = Path(path)
        tmp = temporary_beside(path)
        self._staged.append((tmp, path))
        return tmp

    def _commit(self) -> None:
        for tmp, path in self._staged:
            try:
                os.replace(tmp, path)
            except OSError as err:
                raise _failed(path, err) from None

    def _discard(self) -> None:
        for tmp, _ in self._staged:
            tmp.unlink(missing_ok=True)


@contextmanager
def outputs(within: Outputs | None = None) -> Iterator[Outputs]:
    """A transaction of output files: all are renamed into place at the end, or none.

    ``within``: a caller's transaction, which the files join instead (it commits them).
    """
    if within is not None:
        yield within
        return
    out = Outputs()
    try:
        yield out
        out._commit()
    except BaseException:
        out._discard()
        raise


def parquet_bytes(table: Any) -> bytes:
    """A polars table as zstd parquet (with statistics), in memory: the same table, the same bytes."""
    import io as _io

    buf = _io.BytesIO()
    table.write_parquet(buf, compression="zstd", statistics=True)
    return buf.getvalue()


def json_bytes(data: Any) -> bytes:
    """``data`` as stable, sorted, indented JSON (the same data gives the same bytes)."""
    return (json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n").encode("utf-8")


def write_bytes(path: Path | str, data: bytes) -> None:
    """Write one file atomically."""
    with outputs() as out:
        out.write_bytes(path, data)


def write_json(path: Path | str, data: Any) -> None:
    write_bytes(path, json_bytes(data))


def write_text(path: Path | str, text: str) -> None:
    write_bytes(path, text.encode("utf-8"))
