"""Screenshots of the Rerun viewer, made headless (no display needed).

    python -m pipeline screenshot recordings/trials/table4.rrd docs/images/rerun_table4.png \\
        --recording table4-ratio1-trial000 --at 5

runs the viewer of the pinned rerun-sdk with ``--headless`` (an offscreen window drawn by the
GPU driver, or by Mesa's software rasterizer ``lavapipe`` when there is no GPU: Debian package
``mesa-vulkan-drivers``), opens the file, goes to a recording (or to the catalogue of its
recordings with ``--catalogue``) and a move, and saves what the viewer draws
(``rerun.experimental.ViewerClient``). It can also report the viewer's own account of each
view (:func:`view_reports`), e.g. the 3-D view's "no transform path" errors.
"""

from __future__ import annotations

import contextlib
import os
import re
import socket
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

from pipeline.errors import PipelineError


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _viewer_executable() -> str:
    import rerun_cli  # the viewer binary of the installed rerun-sdk

    exe = Path(rerun_cli.__file__).parent / "rerun"
    if not exe.is_file():
        raise PipelineError(f"no Rerun viewer binary at {exe}; reinstall rerun-sdk")
    return str(exe)


# What a file the viewer opens begins with: a Rerun recording, or an MCAP file.
MAGIC = (b"RRF0", b"RRF1", b"RRF2", b"\x89MCAP")


@contextmanager
def _child_io(log: IO[bytes], tmpdir: str) -> Iterator[None]:
    """A process spawned meanwhile writes its stderr to ``log`` and its temporaries under ``tmpdir``."""
    sys.stderr.flush()
    saved, saved_tmp = os.dup(2), os.environ.get("TMPDIR")
    try:
        os.dup2(log.fileno(), 2)
        os.environ["TMPDIR"] = tmpdir
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        if saved_tmp is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = saved_tmp


def _viewer_said(log: IO[bytes]) -> str:
    """The viewer's last error line in its log ('' if none), without its colour codes."""
    log.seek(0)
    text = re.sub(r"\x1b\[[0-9;]*m", "", log.read().decode("utf-8", "replace"))
    errors = [line.split("ERROR", 1)[1].strip(" :") for line in text.splitlines() if "ERROR" in line]
    return f" (the viewer: {errors[-1][:200]})" if errors else ""


def _panic(log: IO[bytes]) -> str | None:
    """The viewer's panic message in its log, if it panicked (``thread 'main' panicked at '…'``)."""
    log.seek(0)
    text = log.read().decode("utf-8", "replace")
    m = re.search(r"panicked at (.*)", text)
    return " ".join(m.group(1).split())[:300] if m else None


@contextmanager
def headless_viewer(path: Path, timeout_s: float = 60.0) -> Iterator[tuple[Any, str]]:
    """A headless viewer with ``path`` open and loaded; yields ``(client, dataset id)``.

    The viewer's log and its temporaries (``rerun-data-*``) go to a directory of this call's
    that is removed at the end, so nothing is left behind, its start-up chatter stays off the
    terminal, and a panic can be named: a viewer that crashes on the file raises
    :class:`PipelineError` with the panic's message."""
    from rerun.experimental import ViewerClient

    if not Path(path).is_file():
        raise PipelineError(f"{path}: file not found")
    with open(path, "rb") as f:
        head = f.read(8)
    if not head.startswith(MAGIC):
        raise PipelineError(f"{path}: not a Rerun recording (.rrd) or an MCAP file (it begins {head[:4]!r})")
    with (
        tempfile.TemporaryDirectory(prefix="pipeline-viewer-") as tmpdir,
        open(Path(tmpdir) / "viewer.log", "w+b") as log,
    ):
        try:
            with _child_io(log, tmpdir):
                viewer = ViewerClient.spawn(
                    headless=True, port=_free_port(), hide_welcome_screen=True, executable_path=_viewer_executable()
                )
        except Exception as err:  # no graphics adapter (install mesa-vulkan-drivers), or the binary failed
            raise PipelineError(
                f"the Rerun viewer did not start headless ({_panic(log) or err}); without a GPU it needs "
                f"Mesa's software Vulkan driver (Debian: apt-get install mesa-vulkan-drivers)"
            ) from None
        try:
            viewer.open(str(Path(path).resolve()))
            deadline = time.monotonic() + timeout_s
            while True:
                state = viewer.get_state()
                if state.active_recording and not state.loading:
                    break
                said = _viewer_said(log)
                if "Failed to load" in said:  # a truncated or corrupt file: no use waiting
                    raise PipelineError(f"{path}: the viewer cannot load it{said}")
                if time.monotonic() > deadline:
                    raise PipelineError(f"{path}: the viewer did not finish loading within {timeout_s:.0f} s{said}")
                time.sleep(0.25)
            # A store id is Recording:<application or dataset id>:<recording id>.
            yield viewer, state.active_recording.split(":")[1]
        except (ConnectionError, OSError) as err:
            time.sleep(0.5)  # let the dying viewer finish its log
            panic = _panic(log)
            if panic is None:
                raise PipelineError(f"{path}: the Rerun viewer stopped answering ({type(err).__name__})") from None
            raise PipelineError(f"{path}: the Rerun viewer crashed on the file: panicked at {panic}") from None
        finally:
            with contextlib.suppress(Exception):
                viewer.quit()


def _go_to(viewer, catalog_url: str, dataset: str, recording: str) -> None:
    """Open one recording of the file, a segment of the dataset the viewer registered it as."""
    result = viewer.open(f"{catalog_url}/dataset/{dataset}?segment_id={recording}")
    deadline = time.monotonic() + 30.0
    while not any(s.endswith(f":{recording}") for s in [viewer.get_state().active_recording or ""]):
        if time.monotonic() > deadline:
            raise PipelineError(f"no recording {recording!r} in the file (opened {result.store_ids})")
        time.sleep(0.25)


def screenshot(
    path: Path,
    out: Path,
    recording: str | None = None,
    at: int | None = None,
    catalogue: bool = False,
    settle_s: float = 3.0,
) -> str:
    """Save the viewer's picture of ``path`` to ``out`` (PNG, 1920 × 1080); returns what it showed.

    ``recording``: a recording id (default: the one the viewer opens); ``at``: a value of the
    recording's sequence timeline (``move`` of a trial, ``sample`` of an acquisition)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with headless_viewer(path) as (viewer, dataset):
        state = viewer.get_state()
        if catalogue:
            viewer.set_location(f"{state.catalog_url}/entry/{dataset}")
            shown = "the catalogue"
        else:
            if recording is not None:
                _go_to(viewer, state.catalog_url, dataset, recording)
            state = viewer.get_state()
            shown = state.active_recording.split(":", 2)[2]
            if at is not None:
                active = next(r for r in state.recordings if r.store_id == state.active_recording)
                timeline = next((t.name for t in active.timelines if t.time_type == "sequence"), None)
                if timeline is None:
                    raise PipelineError(f"{path}: recording {shown} has no sequence timeline to go to {at} on")
                viewer.set_time(timeline, sequence=at, play_state="paused")
                shown += f" at {timeline} {at}"
        time.sleep(settle_s)  # let the chunks in view arrive and the software rasterizer draw
        png = viewer.take_screenshot()
    _write_png(out, png)
    return shown


def _write_png(out: Path, png: bytes) -> None:
    """Write the viewer's PNG recompressed (zlib level 9: a third smaller for the docs)."""
    import cv2
    import numpy as np

    from pipeline.io import write_bytes

    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    if image is None:
        raise PipelineError(f"{out}: the viewer returned no image")
    ok, buf = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    assert ok
    write_bytes(out, buf.tobytes())


def view_reports(path: Path, recording: str | None = None) -> dict[str, list[str]]:
    """The viewer's warnings and errors per view of ``path`` (view name → reports)."""
    return views_reports(path, [recording])[recording]


def views_reports(path: Path, recordings: list[str | None]) -> dict[str | None, dict[str, list[str]]]:
    """:func:`view_reports` of each of ``recordings`` (``None``: the one the viewer opens first), in one viewer."""
    out: dict[str | None, dict[str, list[str]]] = {}
    with headless_viewer(path) as (viewer, dataset):
        for recording in recordings:
            if recording is not None:
                _go_to(viewer, viewer.get_state().catalog_url, dataset, recording)
            time.sleep(2.0)
            out[recording] = {
                v.name: [f"{r.severity}: {r.summary}" for r in v.reports] for v in viewer.get_state().views
            }
    return out
