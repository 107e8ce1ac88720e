"""An acquisition as a Rerun recording (pipeline/viz/acquisition.py): grey images, cameras,
sampled rig poses, labels; the same bytes twice."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import default_params_dict
from recording.test_recording import write_small
from rrd_contents import blueprints, recordings, rows, verify

from pipeline.config import parse_params
from pipeline.errors import RecordingError
from pipeline.viz.acquisition import write_acquisition_rrd


@pytest.fixture
def project(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "recordings/acquire").mkdir(parents=True)
    write_small(tmp_path / "recordings/acquire/demo.mcap", n=4)
    return tmp_path


def test_grey_images_cameras_poses_and_labels(project):
    out = write_acquisition_rrd(parse_params(default_params_dict()).camera, "demo")
    assert out == project / "recordings/acquire/demo.rrd" or out.resolve() == (project / "recordings/acquire/demo.rrd")
    assert recordings(out) == ["demo"] and blueprints(out) == ["acquisition demo.layout"]
    run = verify(out)
    assert run.returncode == 0, run.stderr
    data = rows(out, "demo", timeline="sample")
    images = [r for r in data if r.entity == "/world/rig/left/image"]
    assert [r.time for r in images] == [0, 1, 2, 3]
    assert {r.one("EncodedImage:media_type") for r in images} == {"image/png"}  # shown grey, not as depth
    import cv2

    png = np.frombuffer(bytes(images[1].one("EncodedImage:blob")), np.uint8)
    assert cv2.imdecode(png, cv2.IMREAD_UNCHANGED).ndim == 2  # one channel
    poses = [r for r in data if r.entity == "/world/rig" and r.time is not None]
    assert len(poses) == 4
    assert {r.entity for r in data} >= {
        "/world/rig/left",
        "/world/rig/right",
        "/world/sampled_rig_positions",
        "/displacement/T_mm",
        "/displacement/R_deg",
        "/samples",
    }
    t = [r.one("TextLog:text") for r in data if r.entity == "/samples"]
    assert t[0].startswith("reference · tx +0.00") and t[1].startswith("train · tx +1.00")
    props = {k: v for r in data if r.entity == "/__properties/acquisition" for k, v in r.components.items()}
    assert props["train_samples"] == [2] and props["test_samples"] == [1] and props["dataset"] == ["demo"]


def test_the_same_acquisition_gives_the_same_bytes(project):
    params = parse_params(default_params_dict())
    first = write_acquisition_rrd(params.camera, "demo", project / "a.rrd").read_bytes()
    assert write_acquisition_rrd(params.camera, "demo", project / "b.rrd").read_bytes() == first
    assert sorted(p.name for p in project.iterdir()) == ["a.rrd", "b.rrd", "recordings"]  # no parts left


def test_a_camera_that_disagrees_with_params_is_refused(project):
    d = default_params_dict()
    d["camera"]["width_px"] = 64
    with pytest.raises(RecordingError, match=r"demo.mcap: images are 128×128 px, params camera is 64×128"):
        write_acquisition_rrd(parse_params(d).camera, "demo")


def test_a_missing_acquisition_is_a_clear_error(project):
    with pytest.raises(RecordingError, match="nothing.mcap: recording not found"):
        write_acquisition_rrd(parse_params(default_params_dict()).camera, "nothing")
