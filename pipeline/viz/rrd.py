""".rrd files whose bytes depend only on what was logged: the same params, the same file.

The Rerun SDK stamps every row, chunk and store announcement with a random time-based id
(TUID: 64 bits of wall-clock nanoseconds, 64 bits of random increment), adds a wall-clock
``log_time`` timeline, and gives a blueprint a random store id and random view ids. None of
that is data, so an output file that carries it changes on every run (and DVC sees a new
output). A file here is written in three steps:

1. **Log** through :func:`recording_stream`, whose batcher cuts rows into chunks only when the
   recording is flushed (never on a timer), so the chunks depend on the data alone.
2. **Normalise** each store (:func:`write_store`, :func:`write_blueprint`): read its chunks back
   (``rerun.chunk.RrdReader``), renumber row ids and chunk ids in their original order (so
   every "latest row wins" decision is unchanged) from the store's index in the file, drop
   ``log_time``, and write the store again (``LazyChunkStream.write_rrd``; a blueprint through
   a blueprint stream, with its store id set by ``rerun rrd route --recording-id``).
3. **Merge** the stores in order with ``rerun rrd route`` (which copies messages without
   decoding them), renumber the one id left, the row id of each store's ``SetStoreInfo``
   message, in place, and end the file without a footer (:func:`finish_merged`), as the SDK
   does with ``save(..., write_footer=False)``; check that every store made it.

Steps 1–2 run once per trial, in whichever process ran it; step 3 once per output. A trial
takes a shortcut through steps 1–2 (:class:`StoreWriter`): it keeps its logging calls in memory
and makes the chunks the stream's batcher would make, so it writes the same store without a
file written, flushed and read back (a third of a trial's recording time).

Why no footer: the footer is an index of the chunks that Rerun builds from hash maps, whose
order is random per process, so its bytes change every run with the same content; and the
viewer (0.41) opens a file with a footer at a random one of its recordings, a file without
one at its first (ratio 1, trial 000). Without it, ``rerun rrd verify --check-footers false``
still decodes and checks every message; what is lost is lazy loading of large files.

Step 3 works on Rerun's file framing (RRF2: a stream header, then messages framed by kind and
length); rerun-sdk is pinned, anything unexpected is a ValueError, and tests/test_viz_rrd.py
checks the result with ``rerun rrd verify``.
"""

from __future__ import annotations

import importlib.util
import os
import struct
import subprocess
import sys
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
import rerun_bindings
from rerun.chunk import Chunk, LazyChunkStream, RrdReader
from rerun.recording_stream import RecordingStream

from pipeline.errors import OutputError
from pipeline.viz.glyphs import check_drawable

ROW_ID_COLUMN = "rerun.controls.RowId"
WALL_CLOCK_TIMELINES = ("log_time",)  # the SDK's own timeline: when a row was logged, not data
CHUNK_ID_FLAG = 1 << 63  # chunk ids and row ids of one store never share a TUID
_MESSAGE_HEADER = struct.Struct("<QQ")  # RRF2 framing: message kind, payload length (bytes)
_KIND_END, _KIND_SET_STORE_INFO = 0, 1
_STREAM_HEADER_BYTES = 12  # "RRF2", the writer's version (4 bytes), encoding options (4 bytes)


def recording_stream(application_id: str, recording_id: str) -> rr.RecordingStream:
    """A recording stream whose chunks depend on what is logged, not on when (see the module doc)."""
    batcher = rr.ChunkBatcherConfig(flush_tick=1e9, flush_num_bytes=1 << 62, flush_num_rows=1 << 62)
    # send_properties=False: no RecordingInfo with the wall-clock start time.
    return rr.RecordingStream(
        application_id,
        recording_id=recording_id,
        make_default=False,
        make_thread_default=False,
        send_properties=False,
        batcher_config=batcher,
    )


def tuid(time_ns: int, inc: int) -> bytes:
    """A TUID as Rerun stores it in a row-id column: big-endian time, then big-endian increment."""
    return time_ns.to_bytes(8, "big") + inc.to_bytes(8, "big")


def chunk_id(time_ns: int, inc: int) -> str:
    """A chunk id as ``rerun:id`` schema metadata spells it (``chunk_`` + the TUID in hex)."""
    return f"chunk_{time_ns:016X}{inc:016x}"


def normalised_chunks(chunks: Iterable[Chunk], store_index: int) -> list[Chunk]:
    """The chunks of one store with ids renumbered from ``store_index`` and no wall-clock timeline.

    Row ids keep their order (the viewer breaks ties between rows at the same time by row id;
    the SDK makes them in logging order). Chunks are put in the order of their first row and
    numbered in that order: the SDK's own chunk ids follow the order in which its batcher
    happened to flush the entities, which varies from run to run. ``store_index`` (≥ 0) is the
    store's place in its file, so ids are unique across the file's stores.
    """
    batches = [c.to_record_batch() for c in chunks]
    rows = sorted(bytes(r) for b in batches for r in b.column(ROW_ID_COLUMN).to_pylist())
    row_rank = {r: i + 1 for i, r in enumerate(rows)}
    if len(row_rank) != len(rows):
        raise ValueError("two rows share a row id")
    return _renumbered(
        [(b, [row_rank[bytes(r)] for r in b.column(ROW_ID_COLUMN).to_pylist()]) for b in batches], store_index
    )


def _renumbered(batches: list[tuple[pa.RecordBatch, list[int]]], store_index: int) -> list[Chunk]:
    """Chunks from record batches whose rows have the logging-order ranks given (1, 2, …; one list
    a batch): row ids TUID(store_index + 1, rank), no wall-clock timeline, chunks in the order of
    their first row and numbered so (:func:`normalised_chunks`)."""
    time_ns = store_index + 1
    out: list[tuple[int, dict, list, list]] = []
    for batch, ranks in batches:
        check_drawable(batch)
        first_row = min(ranks)
        fields, columns = [], []
        for field, column in zip(batch.schema, batch.columns):
            if field.name in WALL_CLOCK_TIMELINES:
                continue
            if field.name == ROW_ID_COLUMN:
                column = _row_ids(time_ns, ranks, column.type)
            fields.append(field)
            columns.append(column)
        was_temporal = any(f.metadata and f.metadata.get(b"rerun:kind") == b"index" for f in batch.schema)
        now_temporal = any(f.metadata and f.metadata.get(b"rerun:kind") == b"index" for f in fields)
        if was_temporal and not now_temporal:
            # Logged with no timeline but log_time: dropping it would make the rows static.
            path = batch.schema.metadata.get(b"rerun:entity_path", b"?").decode()
            raise ValueError(f"entity {path} was logged on no timeline but the wall clock")
        metadata = dict(batch.schema.metadata)
        out.append((first_row, metadata, fields, columns))
    out.sort(key=lambda item: item[0])
    chunks_out = []
    for rank, (_, metadata, fields, columns) in enumerate(out, start=1):
        metadata[b"rerun:id"] = chunk_id(time_ns, CHUNK_ID_FLAG | rank).encode()
        batch = pa.RecordBatch.from_arrays(columns, schema=pa.schema(fields, metadata=metadata))
        (chunk,) = Chunk.from_record_batch(batch)  # row ids and chunk id present: both kept
        chunks_out.append(chunk)
    return chunks_out


def _row_ids(time_ns: int, ranks: list[int], type_: pa.DataType) -> pa.Array:
    """The row-id column TUID(time_ns, rank) of each rank, as :func:`tuid` spells them (one
    buffer of big-endian pairs rather than a bytes object a row)."""
    ids = np.empty(len(ranks), dtype=[("time_ns", ">u8"), ("inc", ">u8")])
    ids["time_ns"] = time_ns
    ids["inc"] = ranks
    return pa.Array.from_buffers(type_, len(ranks), [None, pa.py_buffer(ids.tobytes())])


def write_store(raw: Path, out: Path, application_id: str, recording_id: str, store_index: int) -> None:
    """Rewrite the one recording of ``raw`` (as an SDK wrote it) to ``out``, normalised."""
    reader = RrdReader(raw)
    (entry,) = reader.recordings()
    chunks = normalised_chunks(reader.stream(store=entry).to_chunks(), store_index)
    LazyChunkStream.from_iter(chunks).write_rrd(out, application_id=application_id, recording_id=recording_id)


class _Arrow:
    """An Arrow array as a component batch (what ``rr.ComponentColumn`` takes)."""

    def __init__(self, array: pa.Array) -> None:
        self.array = array

    def as_arrow_array(self) -> pa.Array:
        return self.array


@dataclass
class _Row:
    rank: int  # the row's place in the logging order, from 1
    times: dict[str, int] | None  # sequence timelines; None: static
    components: dict[Any, pa.Array]  # descriptor → the row's values

    def time(self, timeline: str) -> int:
        assert self.times is not None  # asked only of rows on timelines
        return self.times[timeline]


class StoreWriter:
    """One recording's logging calls, kept in memory and written as a normalised store.

    It takes the calls a trial recording makes of an ``rr.RecordingStream`` (``set_time`` on
    sequence timelines, ``log``, ``send_columns``, ``send_property``, ``send_recording_name``),
    and :meth:`write` makes the chunks that :func:`recording_stream`'s batcher makes at its one
    flush: the ``log`` rows of one entity with the same timelines and the same components (by
    descriptor and datatype) form one chunk, in logging order, and every other call is a chunk
    of its own. Written through :func:`_renumbered`, as :func:`write_store` writes what the
    stream saved: the same bytes (tests/test_viz_rrd.py compares them). Rows go in time order
    on each timeline, as a trial logs them (a ValueError otherwise): a chunk built from columns
    is sorted by time, where the batcher keeps the logging order.
    """

    def __init__(self) -> None:
        self._times: dict[str, int] = {}
        self._rows: dict[tuple, list[_Row]] = {}  # by (entity, timelines, components): the batcher's groups
        self._chunks: list[tuple[int, Chunk]] = []  # (first rank, chunk) of the other calls
        self._count = 0

    def copy(self) -> StoreWriter:
        """A writer that has had the calls this one has had (so far): a trial's static rows are
        logged once and each trial starts from a copy. The rows themselves are shared, never changed."""
        other = StoreWriter()
        other._times = dict(self._times)
        other._rows = {key: list(rows) for key, rows in self._rows.items()}
        other._chunks = list(self._chunks)
        other._count = self._count
        return other

    def _ranks(self, n: int) -> int:
        first = self._count + 1
        self._count += n
        return first

    def set_time(self, timeline: str, *, sequence: int) -> None:
        self._times[timeline] = int(sequence)

    def log(self, entity_path: str, entity: Any, *extra: Any, static: bool = False) -> None:
        components: dict[Any, pa.Array] = {}
        for item in (entity, *extra):
            batches = item.as_component_batches() if hasattr(item, "as_component_batches") else item
            for batch in batches:
                descriptor, array = batch.component_descriptor(), batch.as_arrow_array()
                if array is not None:
                    components.setdefault(descriptor, array)  # the first of a repeated component, as the SDK
        if not static and not self._times:
            raise ValueError(f"entity {entity_path} was logged on no timeline but the wall clock")
        times = None if static else dict(self._times)
        key = (
            entity_path,
            None if times is None else tuple(times),
            frozenset((d, a.type) for d, a in components.items()),
        )
        rows = self._rows.setdefault(key, [])
        if times is not None and rows and any(times[t] < rows[-1].time(t) for t in times):
            raise ValueError(
                f"entity {entity_path}: a row at {times} logged after one at {rows[-1].times}: "
                f"a StoreWriter takes each entity's rows in time order"
            )
        rows.append(_Row(self._ranks(1), times, components))

    def send_columns(self, entity_path: str, indexes: Iterable[Any], columns: Iterable[Any]) -> None:
        indexes = list(indexes)
        for index in indexes:
            times = index.as_arrow_array().to_numpy()
            if (times[1:] < times[:-1]).any():
                raise ValueError(
                    f"entity {entity_path}: the {index.timeline_name()} column is not in time order: "
                    f"a StoreWriter takes columns in time order"
                )
        chunk = Chunk.from_columns(entity_path, indexes=indexes, columns=columns)
        self._chunks.append((self._ranks(chunk.num_rows), chunk))

    def send_property(self, name: str, values: Any) -> None:
        chunk = Chunk.from_property(name, values)
        self._chunks.append((self._ranks(chunk.num_rows), chunk))

    def send_recording_name(self, name: str) -> None:
        self.log("/__properties", rr.archetypes.RecordingInfo(name=name), static=True)

    def chunks(self, store_index: int) -> list[Chunk]:
        """The store's chunks, normalised for its place ``store_index`` in the file."""
        batches = [
            (chunk.to_record_batch(), list(range(first, first + chunk.num_rows))) for first, chunk in self._chunks
        ]
        for (entity_path, timelines, _), rows in self._rows.items():
            descriptors = list(rows[0].components)
            indexes = [rr.TimeColumn(t, sequence=[r.time(t) for r in rows]) for t in timelines or ()]
            columns = []
            for d in descriptors:
                arrays = [r.components[d] for r in rows]
                values = _Arrow(pa.concat_arrays(arrays))
                columns.append(rr.ComponentColumn(d, values, lengths=[len(a) for a in arrays]))
            chunk = Chunk.from_columns(entity_path, indexes=indexes, columns=columns)
            batches.append((chunk.to_record_batch(), [r.rank for r in rows]))
        return _renumbered(batches, store_index)

    def write(self, out: Path, application_id: str, recording_id: str, store_index: int) -> None:
        """Write the store to ``out`` (a part for :func:`merge`), its chunks numbered from ``store_index``."""
        LazyChunkStream.from_iter(self.chunks(store_index)).write_rrd(
            out, application_id=application_id, recording_id=recording_id
        )


def write_blueprint(blueprint: rrb.Blueprint, application_id: str, out: Path) -> None:
    """Write ``blueprint`` as the default layout of ``application_id``, normalised (store index 0).

    Its view and container ids must already be fixed (:func:`pipeline.viz.layout.fix_ids`).
    The blueprint store's id becomes ``<application_id>.layout``.
    """
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        raw, normalised = Path(tmp) / "raw.rbl", Path(tmp) / "normalised.rbl"
        blueprint.save(application_id, raw)
        reader = RrdReader(raw)
        (entry,) = reader.blueprints()
        chunks = normalised_chunks(reader.stream(store=entry).to_chunks(), store_index=0)
        # The SDK offers no public way to send chunks to a blueprint store; these are the calls
        # rr.Blueprint.save makes (rerun-sdk is pinned, and tests/test_viz_rrd.py checks the result).
        stream = RecordingStream._from_native(
            rerun_bindings.new_blueprint(
                application_id=application_id, make_default=False, make_thread_default=False, default_enabled=True
            )
        )
        rr.send_chunks(chunks, recording=stream)
        rerun_bindings.save_blueprint(str(normalised), stream.to_native())  # then the activation command
        stream.flush()
        stream.disconnect()  # closes the file: writes its footer
        _rerun("rrd", "route", "--recording-id", f"{application_id}.layout", "-o", str(out), str(normalised), what=out)


def merge(parts: list[Path], out: Path, name: Path | None = None) -> None:
    """Concatenate normalised stores into ``out`` in the order given; ``name``: the output to blame."""
    what = name or out
    try:
        expected = [store for part in parts for store in announced_stores(part)]
    except ValueError as err:
        raise OutputError(f"{what}: a part to merge is not a Rerun file ({err})") from None
    _rerun("rrd", "route", "-o", str(out), *map(str, parts), what=what)
    try:
        merged = finish_merged(out)
    except OSError as err:  # e.g. a full disk while rewriting
        raise OutputError(f"{what}: cannot be written ({err.strerror or type(err).__name__})") from None
    if merged != expected:  # `rerun rrd route` skips what it cannot read without failing
        raise OutputError(f"{what}: rerun rrd route wrote stores {merged}, not {expected}")


def announced_stores(path: Path) -> list[str]:
    """The ``kind:recording id`` of each store announced in ``path``, in order (an SDK announces
    a store twice in a row: once)."""
    return _walk(path, patch=False)


def finish_merged(path: Path) -> list[str]:
    """Give the n-th ``SetStoreInfo`` message of ``path`` the row id TUID(n, 0) and cut the file
    before its end-of-stream message (the footer); returns :func:`announced_stores`.

    Rerun writes each ``SetStoreInfo`` (protobuf: field 1, the row id ``Tuid`` with two fixed64
    fields; field 2, the ``StoreInfo``) uncompressed, so its id is overwritten in place.
    """
    return _walk(path, patch=True)


def _walk(path: Path, patch: bool) -> list[str]:
    stores: list[str] = []
    count = 0
    with open(path, "r+b" if patch else "rb") as f:
        header = f.read(_STREAM_HEADER_BYTES)
        if header[:4] != b"RRF2":
            raise ValueError(f"{path}: not an RRF2 .rrd file")
        while True:
            start = f.tell()
            raw = f.read(_MESSAGE_HEADER.size)
            if not raw:
                return stores  # no footer (any more)
            if len(raw) < _MESSAGE_HEADER.size:
                raise ValueError(f"{path}: a message header is cut at byte {start}")
            kind, length = _MESSAGE_HEADER.unpack(raw)
            if kind == _KIND_END:
                if patch:
                    f.truncate(start)
                return stores
            payload_at = f.tell()
            if kind == _KIND_SET_STORE_INFO:
                payload = f.read(length)
                # 0a 12: field 1, 18 bytes; 09 <8 bytes>: time_ns; 11 <8 bytes>: inc
                if len(payload) < 20 or payload[0:3] != b"\x0a\x12\x09" or payload[11:12] != b"\x11":
                    raise ValueError(f"{path}: the SetStoreInfo message at byte {start} is not laid out as expected")
                store = _store_of(payload[20:])
                if not stores or stores[-1] != store:
                    stores.append(store)
                count += 1
                if patch:
                    f.seek(payload_at + 3)
                    f.write(struct.pack("<Q", count))
                    f.seek(payload_at + 12)
                    f.write(struct.pack("<Q", 0))
            f.seek(payload_at + length)


def _store_of(fields: bytes) -> str:
    """``kind:recording id`` from SetStoreInfo's fields after the row id: StoreInfo (field 2) →
    store_id (field 2) → kind (field 1, varint), recording_id (field 2, string)."""
    info = _message_field(fields, 2)
    store_id = _message_field(info, 2)
    kind = {1: "recording", 2: "blueprint"}.get(store_id[1] if store_id[:1] == b"\x08" else 0, "?")
    return f"{kind}:{_message_field(store_id, 2).decode()}"


def _message_field(data: bytes, number: int) -> bytes:
    """The first length-delimited field ``number`` of a protobuf message (varint and fixed fields
    are skipped)."""
    i = 0
    while i < len(data):
        key, i = _varint(data, i)
        wire = key & 7
        if wire == 0:
            _, i = _varint(data, i)
        elif wire in (1, 5):
            i += 8 if wire == 1 else 4
        elif wire == 2:
            length, i = _varint(data, i)
            if key >> 3 == number:
                return data[i : i + length]
            i += length
        else:
            raise ValueError(f"protobuf wire type {wire} in a SetStoreInfo message")
    raise ValueError(f"no field {number} in a SetStoreInfo message")


def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, i


def rerun_cli() -> list[str]:
    """The command that runs the ``rerun`` CLI of the installed rerun-sdk.

    Its binary itself, as ``python -m rerun`` finds it (``RERUN_CLI_PATH`` first), without the
    interpreter that ``python -m rerun`` starts only to launch it (half a second a call).
    """
    override = os.environ.get("RERUN_CLI_PATH")
    if override:
        return [override]
    spec = importlib.util.find_spec("rerun_cli")
    binary = Path(spec.origin).parent / "rerun" if spec is not None and spec.origin else None
    if binary is not None and binary.is_file() and os.access(binary, os.X_OK):
        return [str(binary)]
    return [sys.executable, "-m", "rerun"]  # e.g. a rerun-sdk packaged otherwise: let it find the CLI


def _rerun(*args: str, what: Path) -> None:
    proc = subprocess.run([*rerun_cli(), *args], capture_output=True, text=True)
    if proc.returncode != 0:  # e.g. a full disk: name the output, one line
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        raise OutputError(f"{what}: rerun {' '.join(args[:2])} failed ({last[-300:]})")
