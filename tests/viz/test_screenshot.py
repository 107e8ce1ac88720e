"""The viewer's own account (pipeline/viz/screenshot.py): files open at their first trial, with
no view reporting an error, and screenshots are written. Needs a Vulkan adapter (a GPU, or
Mesa's lavapipe: apt-get install mesa-vulkan-drivers); skipped where the viewer cannot start,
except under PIPELINE_REQUIRE_VIEWER=1 (CI), where that fails."""

from __future__ import annotations

import cv2
import pytest
from conftest import default_params_dict
from recording.test_recording import write_small
from viz.test_trials import record_two_stage

from pipeline.config import parse_params
from pipeline.errors import PipelineError
from pipeline.viz import screenshot as shot

pytestmark = pytest.mark.slow


@pytest.fixture
def viewer_works(viewer):  # conftest's: skips where no viewer starts, unless PIPELINE_REQUIRE_VIEWER=1
    return viewer


def test_a_trial_file_opens_at_its_first_trial_with_no_view_in_error(viewer_works, tmp_path):
    out = tmp_path / "demo.rrd"
    record_two_stage(out)
    png = tmp_path / "demo.png"
    assert shot.screenshot(out, png, at=3) == "demo-ratio1-trial000 at move 3"
    assert cv2.imread(str(png)).shape == (1080, 1920, 3)
    reports = shot.view_reports(out, recording="demo-ratio1-trial001")
    assert len(reports) == 16 and not {v: r for v, r in reports.items() if r}  # with the ensemble's spread plots


def test_an_acquisition_mcap_has_a_working_3d_view(viewer_works, tmp_path):
    path = tmp_path / "demo.mcap"
    write_small(path, n=4)
    reports = shot.view_reports(path)
    assert "/" in reports  # the importer's 3-D view …
    assert not {v: r for v, r in reports.items() if r}  # … places both cameras (/tf_static, /tf)


def test_an_acquisition_rrd_opens_with_no_view_in_error(viewer_works, tmp_path, monkeypatch):
    from pipeline.viz.acquisition import write_acquisition_rrd

    monkeypatch.chdir(tmp_path)
    (tmp_path / "recordings/acquire").mkdir(parents=True)
    write_small(tmp_path / "recordings/acquire/demo.mcap", n=4)
    out = write_acquisition_rrd(parse_params(default_params_dict()).camera, "demo")
    reports = shot.view_reports(out)
    assert len(reports) == 6 and not {v: r for v, r in reports.items() if r}


def test_a_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(PipelineError, match="nothing.rrd: file not found"):
        shot.screenshot(tmp_path / "nothing.rrd", tmp_path / "x.png")
