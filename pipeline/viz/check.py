"""Does a recording open in the Rerun viewer? Checked the two ways it can fail.

    python -m pipeline check-recordings                 # every .rrd under recordings/
    python -m pipeline check-recordings recordings/trials/table4.rrd

1. Text: every string the file holds (recording names, log lines, documents, properties, the
   blueprint's view names) is read back and checked against the fonts of the installed viewer
   (:func:`pipeline.viz.glyphs.viewer_characters`); a character they lack panics the viewer.
2. The viewer itself: the file is opened headless (:mod:`pipeline.viz.screenshot`), which lays
   out every recording's name, and the views of its first recording and of one recording of
   each other outcome report no error.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.errors import PipelineError
from pipeline.viz.glyphs import strings_in, viewer_characters


@dataclass
class FileText:
    """The strings of one .rrd file, and each trial recording's outcome (``None`` where it has none)."""

    strings: set[str] = field(default_factory=set)
    outcomes: dict[str, str | None] = field(default_factory=dict)  # recording id → outcome, in file order


def _reader(path: Path):  # a rerun.chunk.RrdReader
    from rerun.chunk import RrdReader

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="RRD file has no footer")  # the pipeline writes none
        return RrdReader(path)


def _store_text(path: Path, index: int) -> tuple[str | None, str | None, set[str]]:
    """Store ``index`` of ``path`` (its recordings, then its blueprints): its recording id (None
    for a blueprint), its trial outcome (None where it has none) and its strings."""
    reader = _reader(path)
    recordings = reader.recordings()
    stores = [*recordings, *reader.blueprints()]
    store = stores[index]
    strings = {s for s in (store.application_id, store.recording_id) if s}
    outcome = None
    for chunk in reader.stream(store=store).to_chunks():
        batch = chunk.to_record_batch()
        for column in batch.columns:
            strings_in(column, strings)
        entity = batch.schema.metadata.get(b"rerun:entity_path", b"").decode()
        if entity == "/__properties/trial" and "outcome" in batch.schema.names:
            values = batch.column("outcome").to_pylist()
            outcome = values[0][0] if values and values[0] else None
    return (store.recording_id if index < len(recordings) else None), outcome, strings


def file_text(path: Path, workers: int | None = None) -> FileText:
    """Read every store of ``path`` (recordings and blueprints) for its strings and outcomes.

    The reader scans the whole file for each store (a file without a footer has no index), so
    the stores are read on every core."""
    from pipeline.parallel import default_workers, process_pool

    reader = _reader(path)
    n = len(reader.recordings()) + len(reader.blueprints())
    workers = min(workers or default_workers(), n)
    if workers > 1:
        with process_pool(workers, ["pipeline.viz.check"]) as pool:
            results = list(pool.map(_store_text, [path] * n, range(n), chunksize=max(1, n // (4 * workers))))
    else:
        results = [_store_text(path, i) for i in range(n)]
    text = FileText()
    for recording, outcome, strings in results:
        text.strings |= strings
        if recording is not None:
            text.outcomes[recording] = outcome
    return text


def undrawable_text(text: FileText) -> list[str]:
    """One problem per character the viewer's fonts lack, with how many strings hold it and one of them."""
    known = viewer_characters() | {"\n", "\t", "\r"}
    holders: dict[str, list[str]] = {}
    for s in sorted(text.strings):
        for c in sorted(set(s) - known):
            holders.setdefault(c, []).append(s)
    return [
        f"{len(strings)} text(s) hold {c!r} (U+{ord(c):04X}), which the viewer's fonts cannot draw, "
        f"e.g. {strings[0][:60]!r}"
        for c, strings in holders.items()
    ]


def recordings_to_open(outcomes: dict[str, str | None]) -> list[str]:
    """The first recording, then the first of each other outcome."""
    chosen: dict[str | None, str] = {}
    for recording, outcome in outcomes.items():
        chosen.setdefault(outcome, recording)
    first = next(iter(outcomes), None)
    return [r for r in dict.fromkeys([first, *chosen.values()]) if r is not None]


def check_file(path: Path) -> list[str]:
    """Every reason ``path`` would not open cleanly in the viewer (empty: it does)."""
    from pipeline.viz.screenshot import views_reports

    text = file_text(path)
    problems = undrawable_text(text)
    if problems:
        return problems  # the viewer would panic on it: opening it proves nothing more
    opened: Sequence[str | None] = recordings_to_open(text.outcomes) or [None]
    first, *others = opened
    try:
        reports = views_reports(path, [None, *others])  # None: the one the viewer opens first
    except PipelineError as err:
        return [str(err)]
    for recording, views in reports.items():
        shown = recording or first or "the first recording"
        problems += [f"{shown}: view {v!r}: {'; '.join(r)}" for v, r in views.items() if r]
    return problems


def rrd_files(paths: Iterable[Path]) -> Iterator[Path]:
    """The .rrd files named, and those under the folders named, sorted."""
    for p in paths:
        p = Path(p)
        if p.is_dir():
            yield from sorted(p.rglob("*.rrd"))
        elif p.is_file():
            yield p
        else:
            raise PipelineError(f"{p}: no such file or folder")
