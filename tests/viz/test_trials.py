"""Trial recordings (pipeline/viz/trials.py): what a trial logs, that the layout shows all of it,
the catalogue's properties, stage hand-over, and the same bytes from two processes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rrd_contents import Row, RrdReader, blueprints, recordings, rows, verify

from pipeline.camera import CameraConfig, StereoRig
from pipeline.controllers.interface import Measurement
from pipeline.marks import Crosses
from pipeline.robots import StereoFrame
from pipeline.servo.loop import Step, TrialResult
from pipeline.viz import layout
from pipeline.viz.style import AXIS_COLORS
from pipeline.viz.trials import TrialLayout, TrialRecorder, TrialRecording, recording_name

RIG = StereoRig.from_config(CameraConfig())
TESTS = Path(__file__).resolve().parent  # and its parent: the shared helpers


class FakeStage:
    """A controller as the recorder sees it: a stage, cameras, marks."""

    image_error_name = "image_error_px"

    def __init__(self, stage: str, cameras: tuple[str, ...], offset_px: float, ensemble_size: int = 1) -> None:
        self.stage, self.cameras, self.offset_px = stage, cameras, offset_px
        self.ensemble_size = ensemble_size

    def reference_marks(self, camera):
        return [("points", Crosses(np.array([[40.0, 40.0], [80.0, 80.0]]) + self.offset_px, diagonal=True))]

    def marks(self, measurement, camera):
        return [("points", Crosses(measurement.points_px[camera], diagonal=False))]


def _step(move: int, stage: str, error_mm: float, cameras=("left", "right")) -> Step:
    rng = np.random.default_rng(move)
    images = {c: rng.integers(0, 256, (128, 128), dtype=np.uint8) for c in ("left", "right")}
    truth = np.array([error_mm, -error_mm / 2, error_mm / 3, error_mm / 50, 0.0, -error_mm / 40])
    points = {c: np.array([[40.0, 40.0], [80.0, 80.0]]) + error_mm for c in cameras}
    meas = Measurement(
        np.zeros(4), image_error=10 * error_mm, image_error_unit="px", mean_offset=error_mm, points_px=points
    )
    return Step(
        move,
        stage,
        truth,
        -truth,
        -0.5 * truth,
        10 * error_mm,
        error_mm,
        0.1,
        1.0,
        StereoFrame(images, 1_000 + move, {}),
        meas,
        spread=np.full(6, error_mm / 10),
    )


def write_trials(
    out: Path, name: str, stages: list, images: dict, trials: list[tuple[int, list[Step], TrialResult]]
) -> None:
    """Record ``trials`` (index, steps, result; in any order) of experiment ``name`` to ``out``,
    as evaluate does: staged beside the target, then moved onto it."""
    recorder = TrialRecorder(out, TrialLayout.of(name, stages, RIG), RIG)
    for index, steps, result in trials:
        recorder.start_trial(
            index=index,
            recording_id=f"{name}-ratio1-trial{index:03d}",
            ratio=1.0,
            ratio_label="1",
            trial=index,
            positioners=stages,
            reference_images=images,
            rotation_center_mm=750.0,
        )
        for step in steps:
            recorder.log_step(step)
        recorder.end_trial(result)
    target = out.with_name(out.name + ".staged")
    recorder.close(target)
    target.replace(out)


def record_two_stage(out: Path) -> None:
    """Two trials of a coarse → fine experiment (stereo), the hand-over at move 2."""
    stages = [FakeStage("coarse", ("left", "right"), 0.0, ensemble_size=3), FakeStage("fine", ("left", "right"), 5.0)]
    images = {
        s.stage: {c: np.full((128, 128), 100 + i, np.uint8) for c in ("left", "right")} for i, s in enumerate(stages)
    }
    steps = [
        _step(0, "coarse", 20.0),
        _step(1, "coarse", 5.0),
        _step(2, "coarse", 2.0),
        _step(2, "fine", 2.0),
        _step(3, "fine", 0.1),
        _step(4, "fine", 0.003),
    ]
    result = TrialResult(steps, "converged", "coarse stage settled at move 2; fine stage: settled", 4, 2)
    # any order: the merge puts them in trial order
    write_trials(out, "demo", stages, images, [(index, steps, result) for index in (1, 0)])


def record_mono(out: Path) -> None:
    stage = FakeStage("coarse", ("left",), 0.0)
    steps = [_step(m, "coarse", e, cameras=("left",)) for m, e in enumerate((10.0, 1.0, 0.01))]
    result = TrialResult(steps, "diverged", "image error grew", None, None)
    images = {"coarse": {"left": np.zeros((128, 128), np.uint8)}}
    write_trials(out, "mono", [stage], images, [(0, steps, result)])


@pytest.fixture(scope="module")
def two_stage(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("two_stage") / "demo.rrd"
    record_two_stage(out)
    return out


def test_one_recording_per_trial_in_trial_order_and_the_layout(two_stage):
    assert recordings(two_stage) == ["demo-ratio1-trial000", "demo-ratio1-trial001"]
    assert blueprints(two_stage) == ["demo.layout"]
    data = two_stage.read_bytes()
    # the viewer opens the first recording of a file without a footer: trial 000
    assert data.find(b"demo.layout") < data.find(b"demo-ratio1-trial000") < data.find(b"demo-ratio1-trial001")
    assert verify(two_stage).returncode == 0, verify(two_stage).stderr
    assert list(two_stage.parent.iterdir()) == [two_stage]  # no parts left behind


def test_two_processes_write_the_same_bytes(tmp_path):
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(TESTS), str(TESTS.parent), os.environ.get("PYTHONPATH", "")]),
    }
    outs = []
    for run in ("a", "b"):
        out = tmp_path / run / "demo.rrd"
        out.parent.mkdir()
        subprocess.run(
            [
                sys.executable,
                "-c",
                f"import test_trials as t; t.record_two_stage(__import__('pathlib').Path({str(out)!r}))",
            ],
            check=True,
            env=env,
            cwd=tmp_path,
        )
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]


def test_no_wall_clock_in_the_recording(two_stage):
    reader = RrdReader(two_stage)
    for entry in reader.recordings() + reader.blueprints():
        for chunk in reader.stream(store=entry).to_chunks():
            assert "log_time" not in chunk.to_record_batch().schema.names


def _shown(view, entity: str) -> bool:
    contents = view.contents if isinstance(view.contents, (list, tuple)) else [view.contents]
    assert contents == ["$origin/**"], f"the test knows only the default query, not {contents}"
    origin = str(view.origin).strip("/")
    return entity.strip("/") == origin or entity.strip("/").startswith(origin + "/")


# What each kind of view draws (rerun 0.41 visualizers), for the archetypes a trial logs.
VIEW_DRAWS = {
    "2D": {"EncodedImage", "Image", "Points2D", "LineStrips2D", "Pinhole"},
    "3D": {"Transform3D", "Pinhole", "Points3D", "LineStrips3D", "Boxes3D", "ViewCoordinates", "EncodedImage"},
    "TimeSeries": {"Scalars", "SeriesLines", "SeriesPoints"},
    "TextLog": {"TextLog"},
    "TextDocument": {"TextDocument"},
}
NOT_DRAWN = {"Clear", "RecordingInfo"}  # a clear removes, properties are the catalogue's


@pytest.mark.parametrize(
    "record, recording_id", [(record_two_stage, "demo-ratio1-trial000"), (record_mono, "mono-ratio1-trial000")]
)
def test_every_entity_a_trial_logs_appears_in_some_view(tmp_path, record, recording_id):
    out = tmp_path / "t.rrd"
    record(out)
    app = recording_id.split("-")[0]
    stages = ("coarse", "fine") if app == "demo" else ("coarse",)
    cameras = ("left", "right") if app == "demo" else ("left",)
    views = layout.views(
        layout.trial_blueprint(app, stages, cameras, ("image_error_px",), (128, 128), spread=app == "demo")
    )
    logged: dict[str, set[str]] = {}
    for row in rows(out, recording_id):
        if not row.entity.startswith("/__properties"):
            logged.setdefault(row.entity, set()).update(row.archetypes())
    assert len(logged) > 15
    unseen = {
        entity: sorted(
            archetypes - NOT_DRAWN - set().union(*(VIEW_DRAWS[v.class_identifier] for v in views if _shown(v, entity)))
        )
        for entity, archetypes in logged.items()
    }
    assert {e: a for e, a in unseen.items() if a} == {}


def _rows_by_entity(path: Path, recording_id: str) -> dict[str, list[tuple[int | None, str]]]:
    """Each entity's rows in time order (a stable sort: rows at one time keep their order)."""
    out: dict[str, list[tuple[int | None, str]]] = {}
    for r in rows(path, recording_id):
        out.setdefault(r.entity, []).append((r.time, repr(sorted(r.components.items()))))
    return {e: sorted(v, key=lambda row: -1 if row[0] is None else row[0]) for e, v in out.items()}


def test_a_file_gets_the_rows_a_live_stream_gets(two_stage, tmp_path, monkeypatch):
    """A file recording sends its time series at the trial's end (one call an entity); logging
    every row as it comes, as a live viewer gets them, gives the same rows at the same times."""
    to_file = TrialRecording.to_file
    monkeypatch.setattr(
        TrialRecording, "to_file", staticmethod(lambda *args, **kwargs: to_file(*args, batched=False, **kwargs))
    )
    unbatched = tmp_path / "demo.rrd"
    record_two_stage(unbatched)
    for rid in ("demo-ratio1-trial000", "demo-ratio1-trial001"):
        assert _rows_by_entity(two_stage, rid) == _rows_by_entity(unbatched, rid)


def test_trials_started_from_the_recorders_static_rows_are_the_trials_that_log_their_own(
    two_stage, tmp_path, monkeypatch
):
    """The recorder logs a trial's static rows once and starts each trial from a copy: the same
    bytes as each trial logging them itself."""
    to_file = TrialRecording.to_file
    monkeypatch.setattr(
        TrialRecording, "to_file", staticmethod(lambda *args, static=None, **kwargs: to_file(*args, **kwargs))
    )
    own = tmp_path / "demo.rrd"
    record_two_stage(own)
    assert own.read_bytes() == two_stage.read_bytes()


def test_the_hand_over_clears_what_was_drawn_at_its_move(two_stage):
    """A recursive clear removes what was logged before it at its time: the coarse marks of the
    hand-over move must precede the clear in row order (chunks are in the order of their rows)."""
    order = [(r.entity, r.time, "Clear:is_recursive" in r.components) for r in rows(two_stage, "demo-ratio1-trial000")]
    for parent in ("/world/rig/left", "/world/rig/right"):
        clear = order.index((f"{parent}/marks/coarse", 2, True))
        drawn = [
            i
            for i, (e, t, is_clear) in enumerate(order)
            if e.startswith(f"{parent}/marks/coarse/current/") and t == 2 and not is_clear
        ]
        assert drawn and max(drawn) < clear


def test_a_mono_layout_has_no_view_of_the_unused_camera():
    views = layout.views(layout.trial_blueprint("mono", ("coarse",), ("left",), ("image_error_px",), (128, 128)))
    assert not [v for v in views if "right" in str(v.origin) or "right" in str(v.name)]
    assert {str(v.origin) for v in views if v.class_identifier == "2D"} == {"world/rig/left", "reference/left"}


def test_only_the_active_stage_reference_marks_are_drawn_and_the_hand_over_is_logged(two_stage):
    log = [(r.time, r.one("TextLog:text")) for r in rows(two_stage, "demo-ratio1-trial000") if r.entity == "/moves"]
    assert (2, "HAND-OVER: coarse stage → fine stage") in log
    assert all(("coarse · " in text) == (t < 2 or (t == 2 and i < 3)) for i, (t, text) in enumerate(log[:6]))
    marks = [r for r in rows(two_stage, "demo-ratio1-trial000") if "/marks/" in r.entity]
    cleared = {(r.entity, r.time) for r in marks if "Clear:is_recursive" in r.components}
    for parent in ("/world/rig/left", "/reference/left", "/world/rig/right", "/reference/right"):
        assert (f"{parent}/marks/coarse", 2) in cleared  # the coarse marks go at the hand-over …
        fine = [
            r.time
            for r in marks
            if r.entity == f"{parent}/marks/fine/reference/points"
            and r.components.get("LineStrips2D:strips") is not None
        ]
        assert fine == [2]  # … and the fine stage's reference marks come then, not before
    assert not [r for r in marks if r.entity.endswith("/reference/points") and r.time is None]  # none static


def test_the_outcome_is_in_view_and_the_catalogue_has_its_columns(two_stage):
    data = rows(two_stage, "demo-ratio1-trial001")
    (doc,) = [r for r in data if r.entity == "/outcome"]
    assert doc.time is None and doc.one("TextDocument:text").startswith("## converged after 4 moves")
    assert "coarse stage settled at move 2" in doc.one("TextDocument:text")
    props = {k: v for r in data if r.entity == "/__properties/trial" for k, v in r.components.items()}
    assert props["outcome"] == ["converged"] and props["moves"] == [4] and props["trial"] == [1]
    assert props["ratio"] == [1.0] and props["handover_move"] == [2]
    t = np.linalg.norm([0.003, 0.0015, 0.001])
    assert props["translation_error_mm"][0] == pytest.approx(t, rel=1e-3)
    (name,) = [r.one("RecordingInfo:name") for r in data if r.entity == "/__properties"]
    assert name == recording_name("1", 1, "converged") == "r1 001 ✓"
    last = [r for r in data if r.entity == "/moves"][-1]
    assert last.time == 4 and last.one("TextLog:text").startswith("CONVERGED:")
    assert last.one("TextLog:level") == "INFO"


def test_each_axis_has_one_colour_in_every_plot_and_the_stages_their_markers(two_stage):
    styles: dict[str, dict] = {}
    for r in rows(two_stage, "demo-ratio1-trial000"):
        if r.entity.startswith("/plots/") and r.time is None:
            styles.setdefault(r.entity, {}).update({k: v for k, v in r.components.items() if v is not None})
    for plot in layout.AXIS_PLOTS:
        for stage, marker in (("coarse", 1), ("fine", 2)):  # Circle, Diamond
            style = styles[f"/{layout.plot_entity(plot, stage)}"]
            names = style["SeriesLines:names"]
            assert names == [f"{a} {stage}" for a in plot.axes]
            colors = style["SeriesLines:colors"]
            assert len(set(colors)) == 3  # distinct within a plot …
            assert style["SeriesPoints:markers"] == [marker] * 3
            expected = [int.from_bytes(bytes((*AXIS_COLORS[a], 255)), "big") for a in plot.axes]
            assert colors == expected  # … and the same axis colour in every plot


def test_log_plots_show_the_sub_millimetre_convergence(two_stage):
    log_t = [
        r
        for r in rows(two_stage, "demo-ratio1-trial000")
        if r.entity == f"/{layout.plot_entity(layout.LOG_ERROR_T, 'fine')}" and r.time is not None
    ]
    last = log_t[-1]
    assert last.time == 4 and last.components["Scalars:scalars"][0] == pytest.approx(np.log10(0.003))


def test_a_mono_trial_logs_only_its_camera(tmp_path):
    out = tmp_path / "mono.rrd"
    record_mono(out)
    entities = {r.entity for r in rows(out, "mono-ratio1-trial000")}
    assert "/world/rig/left/image" in entities and not [e for e in entities if "right" in e]
    last = [r for r in rows(out, "mono-ratio1-trial000") if r.entity == "/moves"][-1]
    assert last.one("TextLog:level") == "ERROR"  # diverged shows in red


def test_a_discarded_recorder_leaves_nothing(tmp_path):
    stage = FakeStage("coarse", ("left",), 0.0)
    recorder = TrialRecorder(tmp_path / "x.rrd", TrialLayout.of("x", [stage], RIG), RIG)
    recorder.start_trial(
        index=0,
        recording_id="x-ratio1-trial000",
        ratio=1.0,
        ratio_label="1",
        trial=0,
        positioners=[stage],
        reference_images={},
        rotation_center_mm=750.0,
    )
    recorder.log_step(_step(0, "coarse", 1.0, cameras=("left",)))
    recorder.discard()
    assert list(tmp_path.iterdir()) == []


def test_rows_helper_sees_static_rows(two_stage):
    assert any(isinstance(r, Row) and r.time is None for r in rows(two_stage, "demo-ratio1-trial000"))


def test_an_ensembles_spread_is_plotted_per_move_and_only_for_an_ensemble(two_stage, tmp_path):
    spread = [
        r
        for r in rows(two_stage, "demo-ratio1-trial000")
        if r.entity == f"/{layout.plot_entity(layout.SPREAD_T, 'coarse')}" and r.time is not None
    ]
    assert [r.time for r in spread] == [0, 1, 2]
    mono = tmp_path / "m.rrd"
    record_mono(mono)  # one network: no spread plot, nothing logged there
    assert not [r for r in rows(mono, "mono-ratio1-trial000") if "spread" in r.entity]
