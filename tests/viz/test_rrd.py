""".rrd files with stable bytes (pipeline/viz/rrd.py): renumbered ids in their order, no wall
clock, the merge's framing rewrite, and two processes writing the same file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import rerun as rr
import rerun.blueprint as rrb
from rrd_contents import RrdReader, blueprints, recordings, rows, verify

from pipeline.viz import layout, rrd

TESTS = Path(__file__).resolve().parent  # and its parent: the shared helpers


def log_demo(rec, i: int) -> None:
    """What recording ``i`` of the demo logs: static and temporal rows, rows of one entity with
    other components, a row of two archetypes, columns, a property and a name."""
    log_demo_start(rec)
    log_demo_rest(rec, i)


def log_demo_start(rec) -> None:
    """What every recording of the demo logs first."""
    rec.log("x", rr.SeriesLines(names=["a", "b"]), static=True)
    rec.log("note", rr.TextDocument("first"), static=True)
    rec.log("note", rr.TextDocument("second"), static=True)  # the later row wins
    rec.log(
        "cam",
        rr.Transform3D(translation=[1.0, 2.0, 3.0]),
        rr.Pinhole(focal_length=100.0, resolution=[64, 48]),
        static=True,
    )


def log_demo_rest(rec, i: int) -> None:
    for t in range(5):
        rec.set_time("move", sequence=t)
        rec.log("x", rr.Scalars([float(t), float(i)]))
        rec.log("y", rr.Points2D([[t, i]]))
        if t == 2:
            rec.log("y", rr.Points2D([[t, i], [i, t]], radii=2.0))  # more components: a chunk of its own
            rec.log("x", rr.TextDocument(f"at move {t}"))
            rec.log("x", rr.Scalars([-1.0, float(i)]))  # a second row at this move: the later one wins
    rec.send_columns(
        "z", indexes=[rr.TimeColumn("move", sequence=[0, 3])], columns=rr.Scalars.columns(scalars=[1.0, 2.0])
    )
    rec.send_property("p", rr.AnyValues(value=i))
    rec.send_recording_name(f"run {i}")


def write_demo(out: Path, writer: str = "stream") -> None:
    """A layout and two recordings, merged: each logged through its own SDK stream and
    normalised (``writer="stream"``), or kept by a :class:`rrd.StoreWriter` (``"memory"``), or
    by a copy of one StoreWriter that logged the start once (``"copy"``)."""
    parts = out.parent / "parts"
    parts.mkdir()
    blueprint = layout.fix_ids(rrb.Blueprint(rrb.TimeSeriesView(origin="x", name="x")), "demo")
    rrd.write_blueprint(blueprint, "demo", parts / "layout.rbl")
    stores = [parts / "layout.rbl"]
    start = rrd.StoreWriter()
    log_demo_start(start)
    for i in range(2):
        if writer == "stream":
            rec = rrd.recording_stream("demo", f"run{i}")
            rec.save(parts / f"{i}.raw")
            log_demo(rec, i)
            rec.flush()
            rec.disconnect()
            rrd.write_store(parts / f"{i}.raw", parts / f"{i}.rrd", "demo", f"run{i}", store_index=i + 1)
        elif writer == "copy":
            memory = start.copy()
            log_demo_rest(memory, i)
            memory.write(parts / f"{i}.rrd", "demo", f"run{i}", store_index=i + 1)
        else:
            memory = rrd.StoreWriter()
            log_demo(memory, i)
            memory.write(parts / f"{i}.rrd", "demo", f"run{i}", store_index=i + 1)
        stores.append(parts / f"{i}.rrd")
    rrd.merge(stores, out)


@pytest.fixture(scope="module")
def demo(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("demo") / "demo.rrd"
    write_demo(out)
    return out


def test_the_merged_file_holds_the_stores_in_order_and_verifies(demo):
    assert recordings(demo) == ["run0", "run1"] and blueprints(demo) == ["demo.layout"]
    run = verify(demo)
    assert run.returncode == 0, run.stderr


def test_two_processes_write_the_same_bytes(tmp_path):
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(TESTS), str(TESTS.parent), os.environ.get("PYTHONPATH", "")]),
    }
    outs = []
    for run in ("a", "b"):
        (tmp_path / run).mkdir()
        out = tmp_path / run / "demo.rrd"
        code = f"import pathlib, test_rrd as t; t.write_demo(pathlib.Path({str(out)!r}))"
        subprocess.run([sys.executable, "-c", code], check=True, env=env)
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_a_store_writer_writes_the_bytes_the_stream_writes(demo, tmp_path):
    out = tmp_path / "memory.rrd"
    write_demo(out, writer="memory")
    assert out.read_bytes() == demo.read_bytes()


def test_copies_of_a_store_writer_go_on_as_the_writer_would(demo, tmp_path):
    out = tmp_path / "copy.rrd"
    write_demo(out, writer="copy")  # the second copy is made after the first has logged more
    assert out.read_bytes() == demo.read_bytes()


def test_a_store_writer_refuses_a_row_on_no_timeline():
    with pytest.raises(ValueError, match="entity x was logged on no timeline but the wall clock"):
        rrd.StoreWriter().log("x", rr.Scalars(1.0))  # no set_time


def test_a_store_writer_refuses_rows_out_of_time_order():
    # a chunk from columns is sorted by time, where the SDK's batcher keeps the logging order
    memory = rrd.StoreWriter()
    memory.set_time("move", sequence=3)
    memory.log("w", rr.Scalars(3.0))
    memory.set_time("move", sequence=1)
    with pytest.raises(ValueError, match="entity w: a row at {'move': 1} logged after one at {'move': 3}"):
        memory.log("w", rr.Scalars(1.0))
    with pytest.raises(ValueError, match="entity z: the move column is not in time order"):
        memory.send_columns(
            "z", indexes=[rr.TimeColumn("move", sequence=[3, 1])], columns=rr.Scalars.columns(scalars=[1.0, 2.0])
        )


def test_ids_are_renumbered_in_logging_order_and_the_wall_clock_is_gone(demo):
    reader = RrdReader(demo)
    for i, entry in enumerate(reader.recordings()):
        chunks = reader.stream(store=entry).to_chunks()
        ids = [c._internal.id for c in chunks]
        assert ids == [rrd.chunk_id(i + 2, rrd.CHUNK_ID_FLAG | k) for k in range(1, len(chunks) + 1)]
        row_ids = sorted(bytes(r) for c in chunks for r in c.to_record_batch().column(rrd.ROW_ID_COLUMN).to_pylist())
        assert row_ids == [rrd.tuid(i + 2, k) for k in range(1, len(row_ids) + 1)]
        for c in chunks:
            assert "log_time" not in c.to_record_batch().schema.names
    (note,) = [r for r in rows(demo, "run0") if r.entity == "/note"][-1:]
    assert note.one("TextDocument:text") == "second"  # the order of rows survives the renumbering


def test_store_announcements_get_fixed_ids_and_the_file_no_footer(demo):
    data = demo.read_bytes()
    assert b"FOOT" not in data[-32:]
    stores = ["blueprint:demo.layout", "recording:run0", "recording:run1"]
    assert rrd.finish_merged(demo) == stores  # idempotent
    assert demo.read_bytes() == data


def test_a_chunk_on_no_timeline_but_the_wall_clock_is_refused(tmp_path):
    rec = rrd.recording_stream("demo", "r")
    rec.save(tmp_path / "r.raw")
    rec.log("x", rr.Scalars(1.0))  # no set_time: only log_time
    rec.flush()
    rec.disconnect()
    with pytest.raises(ValueError, match="entity /x was logged on no timeline but the wall clock"):
        rrd.write_store(tmp_path / "r.raw", tmp_path / "r.rrd", "demo", "r", store_index=1)


def test_a_file_that_is_not_rrd_is_refused(tmp_path):
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not an rrd file at all")
    with pytest.raises(ValueError, match="not an RRF2 .rrd file"):
        rrd.finish_merged(bad)


def test_a_failed_merge_names_the_output(tmp_path):
    from pipeline.errors import OutputError

    (tmp_path / "junk.rrd").write_bytes(b"junk")
    with pytest.raises(OutputError, match="table1.rrd: a part to merge is not a Rerun file"):
        rrd.merge([tmp_path / "junk.rrd"], tmp_path / "out.rrd", name=Path("recordings/trials/table1.rrd"))


def test_a_merge_that_loses_a_store_is_an_error(demo, tmp_path, monkeypatch):
    import shutil

    from pipeline.errors import OutputError

    # `rerun rrd route` passes over input it cannot read with exit status 0: the merge counts stores.
    monkeypatch.setattr(rrd, "_rerun", lambda *args, what: shutil.copy(args[4], args[3]))
    parts = [demo, demo]
    with pytest.raises(OutputError, match="out.rrd: rerun rrd route wrote stores"):
        rrd.merge(parts, tmp_path / "out.rrd")
