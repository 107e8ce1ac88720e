"""Every recording the pipeline writes opens in the Rerun viewer (pipeline/viz/glyphs.py,
pipeline/viz/check.py): text its bundled fonts draw, and no view in error.

The viewer tests need a Vulkan adapter (a GPU, or Mesa's lavapipe: Debian package
``mesa-vulkan-drivers``). Where none is found they skip, except where
``PIPELINE_REQUIRE_VIEWER=1`` (set by .ci/run): there a viewer that does not start fails them.
"""

from __future__ import annotations

import numpy as np
import pytest
import rerun as rr
from conftest import tiny_params_dict, viewer_required
from viz.test_trials import FakeStage, _step, write_trials

from pipeline.config import parse_params
from pipeline.servo import outcome
from pipeline.servo.loop import TrialResult
from pipeline.viz import glyphs, layout, rrd
from pipeline.viz.check import check_file, file_text, recordings_to_open, undrawable_text
from pipeline.viz.style import OUTCOME_MARKS
from pipeline.viz.trials import recording_name

# --------------------------------------------------------------------------- the fonts


def test_every_character_a_recording_may_hold_is_drawn_by_both_viewer_fonts():
    drawn = glyphs.viewer_characters()
    assert not sorted(glyphs.DRAWABLE - drawn - {"\n", "\t"})
    assert "∼" not in drawn  # the character that panicked the viewer: the check can fail


def test_text_outside_the_drawable_set_is_written_as_a_question_mark():
    assert glyphs.drawable("r1 003 ∼ → 0.1°") == "r1 003 ? → 0.1°"
    assert glyphs.drawable("plain") == "plain"


@pytest.mark.parametrize("status", outcome.OUTCOMES)
def test_every_outcome_s_name_in_the_recording_list_is_drawable(status):
    assert status in OUTCOME_MARKS
    assert not glyphs.undrawable(recording_name("1", 7, status))


def test_a_writer_refuses_a_chunk_with_text_the_viewer_cannot_draw(tmp_path):
    writer = rrd.StoreWriter()
    writer.set_time("move", sequence=0)
    writer.log("moves", rr.TextLog("settled ∼ here"))
    with pytest.raises(ValueError, match="cannot draw"):
        writer.write(tmp_path / "part.rrd", "demo", "demo-1", 0)


# --------------------------------------------------------------------------- every outcome, every layout

LAYOUTS = {
    "mono": [FakeStage("coarse", ("left",), 0.0)],
    "stereo": [FakeStage("coarse", ("left", "right"), 0.0, ensemble_size=3)],
    "two_stage": [
        FakeStage("coarse", ("left", "right"), 0.0, ensemble_size=3),
        FakeStage("fine", ("left", "right"), 5.0),
    ],
}
REASONS = {  # what the servo says of each (pipeline/servo/outcome.py, loop.py)
    outcome.CONVERGED: "mean offset changed by 0.00031 < 0.001",
    outcome.EXTRAPOLATED: "settled where the network extrapolates: its input is 3.20 × the test q99",
    outcome.UNCERTAIN: "settled where the networks disagree: 4.10 × their 99th-percentile spread",
    outcome.STALLED: "settled far from the reference image: its residual is 9.30 × its q99 at the reference",
    outcome.CHANGED: "settled where 15% of the reference's features are seen alike and agree (at least 40%)",
    outcome.ALIASED: "settled where 60% of the features that agree are found there again (at least 85%)",
    outcome.UNSETTLED: "settled, but the law's estimates since then keep pointing one way: 9.1 standard errors on ry",
    outcome.MAX_MOVES: "the stopping rule did not fire within 10 moves",
    outcome.DIVERGED: "image error grew to 80.0 px from 10.0 px",
    outcome.NO_START: "no view at the start pose: object out of view",
}


def record_every_outcome(out, kind: str) -> None:
    """One trial of each outcome, in the ``kind`` layout, as evaluate writes them."""
    stages = LAYOUTS[kind]
    cameras = stages[0].cameras
    images = {s.stage: {c: np.full((128, 128), 90 + 20 * i, np.uint8) for c in cameras} for i, s in enumerate(stages)}
    trials = []
    for index, status in enumerate(outcome.OUTCOMES):
        if status == outcome.NO_START:
            steps = []
        elif kind == "two_stage":
            steps = [_step(0, "coarse", 20.0), _step(1, "coarse", 2.0), _step(1, "fine", 2.0), _step(2, "fine", 0.1)]
        else:
            steps = [_step(m, "coarse", e, cameras=cameras) for m, e in enumerate((10.0, 1.0, 0.01))]
        switch = 1 if kind == "two_stage" and steps else None
        trials.append((index, steps, TrialResult(steps, status, REASONS[status], 2 if steps else None, switch)))
    write_trials(out, kind, stages, images, trials)


@pytest.fixture(scope="module", params=sorted(LAYOUTS))
def every_outcome(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / f"{request.param}.rrd"
    record_every_outcome(out, request.param)
    return out


def test_a_file_of_every_outcome_holds_only_drawable_text_and_names_each_outcome(every_outcome):
    text = file_text(every_outcome, workers=1)
    assert undrawable_text(text) == []
    assert sorted(o for o in text.outcomes.values()) == sorted(outcome.OUTCOMES)
    assert len(recordings_to_open(text.outcomes)) == len(outcome.OUTCOMES)


@pytest.mark.slow
def test_a_file_of_every_outcome_opens_in_the_viewer_with_no_view_in_error(viewer, every_outcome):
    assert check_file(every_outcome) == []


# --------------------------------------------------------------------------- real controllers


@pytest.fixture(scope="module")
def evaluated(trained_points4):
    """table1 (the network, stereo), table1_ibvs and table1_pbvs (mono) evaluated on tiny params."""
    import os

    from pipeline.stages.build import build
    from pipeline.stages.evaluate import evaluate

    params = parse_params(tiny_params_dict())
    cwd = os.getcwd()
    os.chdir(trained_points4)
    try:
        build(params, ["points4_ibvs", "points4_pbvs"])
        for name in ("table1", "table1_ibvs", "table1_pbvs"):
            evaluate(params, name, progress=False)
    finally:
        os.chdir(cwd)
    return trained_points4 / "recordings" / "trials"


@pytest.mark.slow
@pytest.mark.parametrize("experiment", ["table1", "table1_ibvs", "table1_pbvs"])
def test_a_real_controller_s_trials_open_in_the_viewer_with_no_view_in_error(viewer, evaluated, experiment):
    assert check_file(evaluated / f"{experiment}.rrd") == []


@pytest.mark.slow
def test_a_viewer_crash_is_named_not_hidden(viewer, tmp_path):
    # A file the fonts cannot draw, written past the writers' check: the check names the
    # character, and the viewer's own panic is reported as one line.
    from pipeline.viz.screenshot import view_reports

    out = tmp_path / "bad.rrd"
    rec = rr.RecordingStream("bad", recording_id="bad-1")
    rec.save(str(out))
    rec.send_recording_name("r1 000 ∼")
    rec.log(layout.MOVES_LOG, rr.TextLog("x"))
    rec.flush()
    rec.disconnect()
    (problem,) = check_file(out)
    assert "U+223C" in problem
    with pytest.raises(Exception, match="crashed on the file: panicked at"):
        view_reports(out)


def test_viewer_required_is_read_from_the_environment(monkeypatch):
    monkeypatch.setenv("PIPELINE_REQUIRE_VIEWER", "1")
    assert viewer_required()
    monkeypatch.delenv("PIPELINE_REQUIRE_VIEWER")
    assert not viewer_required()
