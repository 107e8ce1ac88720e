"""Read back what an .rrd holds, for the tests of pipeline/viz: stores, and rows per entity."""

from __future__ import annotations

import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rerun.chunk import RrdReader as _RrdReader


def RrdReader(path: Path) -> _RrdReader:
    """The SDK's reader, quiet about the missing footer (the files have none on purpose)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="RRD file has no footer")
        return _RrdReader(path)


@dataclass(frozen=True)
class Row:
    entity: str
    time: int | None  # on the recording's sequence timeline; None: static
    components: dict[str, Any]  # "Archetype:field" → value (None where the row has none)

    def one(self, component: str) -> Any:
        """The single value of a component logged as a batch of one (None if absent)."""
        value = self.components.get(component)
        if value is None:
            return None
        assert len(value) == 1, f"{self.entity} {component}: {len(value)} values"
        return value[0]

    def archetypes(self) -> set[str]:
        return {c.split(":")[0] for c, v in self.components.items() if v is not None}


def recordings(path: Path) -> list[str]:
    return [e.recording_id for e in RrdReader(path).recordings()]


def blueprints(path: Path) -> list[str]:
    return [e.recording_id for e in RrdReader(path).blueprints()]


def rows(path: Path, recording_id: str, timeline: str = "move") -> list[Row]:
    """Every row of one recording, entity by entity, in chunk order."""
    reader = RrdReader(path)
    (entry,) = [e for e in reader.recordings() if e.recording_id == recording_id]
    out = []
    for chunk in reader.stream(store=entry).to_chunks():
        batch = chunk.to_record_batch()
        entity = batch.schema.metadata[b"rerun:entity_path"].decode()
        data = [f.name for f in batch.schema if f.metadata and f.metadata.get(b"rerun:kind") == b"data"]
        times = batch.column(timeline).to_pylist() if timeline in batch.schema.names else [None] * batch.num_rows
        columns = {name: batch.column(name).to_pylist() for name in data}
        for i in range(batch.num_rows):
            out.append(Row(entity, times[i], {name: values[i] for name, values in columns.items()}))
    return out


def verify(path: Path) -> subprocess.CompletedProcess:
    """``rerun rrd verify`` (the files are written without a footer: see pipeline/viz/rrd.py)."""
    return subprocess.run(
        [sys.executable, "-m", "rerun", "rrd", "verify", "--check-footers", "false", str(path)],
        capture_output=True,
        text=True,
    )
