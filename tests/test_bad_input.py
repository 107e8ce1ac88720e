"""Every kind of bad input ends in one clear message and leaves no output behind.

Each case runs the stage the user would run (through the CLI where the message matters:
exit status 2, one line naming the file and the topic, message, sample or key) in an empty
project directory, then checks that nothing but the inputs is left: no output, no temporary
file. Foreign recordings are written by rosbags (``tests/ros2_bags.py``), not by the project.
"""

from __future__ import annotations

import copy
import json
import pickle
import shutil

import numpy as np
import polars as pl
import pytest
import ros2_bags as rb
import yaml
from conftest import default_params_dict, files_under, tiny_params_dict
from recording.test_importer import displacements, lab_params
from typer.testing import CliRunner

from pipeline.camera import StereoRig
from pipeline.cli import app
from pipeline.config import Params, parse_params
from pipeline.controllers.neural import NeuralPositioner
from pipeline.descriptors import DESCRIPTOR_NAMES
from pipeline.errors import DescriptorError, ModelError
from pipeline.model import PoseRegressor
from pipeline.recording.writer import RecordingWriter
from pipeline.robots.backends import RobotSettings, build_robot
from pipeline.servo.loop import place_robot, run_trial
from pipeline.servo.settings import ServoConfig

CENTER = 750.0


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def cli(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, [*args, "--params", "params.yaml"])
    assert "Traceback" not in result.output
    return result.exit_code, result.stderr.strip()


def write_params(d: dict) -> None:
    with open("params.yaml", "w") as f:
        yaml.safe_dump(d, f, sort_keys=False)


@pytest.fixture(scope="module")
def session():
    p = parse_params(default_params_dict())
    return rb.simulated_session(p, "points4", displacements(6), CENTER)


def import_fails(root, msgs_or_bytes, *, params_changes=None, **import_changes) -> str:
    """Run ``acquire lab`` on a foreign recording; return its error; check nothing was written."""
    (root / "ext").mkdir()
    if isinstance(msgs_or_bytes, bytes):
        (root / "ext" / "lab.mcap").write_bytes(msgs_or_bytes)
    else:
        rb.write_mcap(root / "ext" / "lab.mcap", msgs_or_bytes)
    d = lab_params("ext/lab.mcap", **import_changes)
    if params_changes:
        params_changes(d)
    write_params(d)
    before = files_under(root)
    code, err = cli("acquire", "lab", "--no-progress")
    assert code == 2, err
    assert len(err.splitlines()) == 1, err
    assert files_under(root) == before  # no recording, no temporary file
    return err


def valid_bytes(msgs) -> bytes:
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        return rb.write_mcap(Path(d) / "x.mcap", msgs).read_bytes()


# --------------------------------------------------------------------------- foreign MCAP


def test_truncated_mcap(root, session):
    data = valid_bytes(session)
    err = import_fails(root, data[: len(data) * 3 // 5])
    assert err.startswith("error: ext/lab.mcap: not a complete, readable MCAP file (read ")


def test_corrupt_mcap(root, session):
    data = bytearray(valid_bytes(session))
    data[len(data) // 3 : len(data) // 3 + 64] = bytes(64)  # zero a stretch inside a chunk
    err = import_fails(root, bytes(data))
    assert "ext/lab.mcap: not a complete, readable MCAP file" in err


def test_not_an_mcap_at_all(root):
    err = import_fails(root, b"rosbag2 exported to CSV, not MCAP\n" * 20)
    assert "ext/lab.mcap: not a complete, readable MCAP file" in err and "InvalidMagic" in err


def test_missing_topic(root, session):
    err = import_fails(root, session, topics={**rb.TOPICS, "right": "/stereo/rigth/image_raw"})
    assert (
        "error: ext/lab.mcap: missing topic /stereo/rigth/image_raw (imports.lab.topics.right); "
        "the recording has: /arm/tool_pose (geometry_msgs/msg/TransformStamped), "
        "/stereo/left/image_raw (sensor_msgs/msg/Image)"
    ) in err


def test_unknown_image_encoding(root, session):
    msgs = [
        m
        if m.topic != rb.TOPICS["left"] or i > 0
        else rb.Out(
            m.topic,
            m.msgtype,
            rb.image(np.zeros((128, 128), np.uint8), "yuv422", 1_700_000_000_000_000_000),
            m.log_time_ns,
        )
        for i, m in enumerate(session)
    ]
    err = import_fails(root, msgs)
    assert (
        "ext/lab.mcap: topic /stereo/left/image_raw: message 0 (stamp 1700000000.000000 s): "
        "image encoding 'yuv422' is not supported (mono8, rgb8, bgr8, mono16)"
    ) in err


def test_image_size_differs_from_params(root, session):
    err = import_fails(root, session, params_changes=lambda d: d["camera"].update(width_px=96))
    assert (
        "ext/lab.mcap: topic /stereo/left/image_raw: message 0 (stamp 1700000000.000000 s): "
        "image is 128×128, params camera is 96×128 (camera.width_px, camera.height_px)"
    ) in err


def test_unpaired_stereo_frames(root, session):
    right = [m for m in session if m.topic == rb.TOPICS["right"]]
    err = import_fails(root, [m for m in session if m is not right[2]])
    assert (
        "ext/lab.mcap: topic /stereo/left/image_raw: message 2 (stamp 1700000000.800000 s): "
        "no image on /stereo/right/image_raw within 5 ms (unpaired stereo frame; raise "
        "imports.lab.pair_tolerance_ms (5) or set imports.lab.unpaired: drop)"
    ) in err


def test_stereo_frames_further_apart_than_the_tolerance(root, session):
    err = import_fails(root, session, pair_tolerance_ms=2.0)  # the right camera is 3 ms late
    assert "message 0 (stamp 1700000000.000000 s): no image on /stereo/right/image_raw within 2 ms" in err


def test_an_image_without_a_pose(root, session):
    poses = [m for m in session if m.topic == rb.TOPICS["pose"]]
    err = import_fails(root, [m for m in session if m not in poses[3:6]])
    assert (
        "topic /stereo/left/image_raw: message 1 (stamp 1700000000.400000 s): no pose on /arm/tool_pose within 5 ms"
    ) in err


def test_a_pose_that_is_not_a_rotation(root, session):
    first = next(i for i, m in enumerate(session) if m.topic == rb.TOPICS["pose"])
    m = session[first]
    bad = copy.deepcopy(m.msg)
    bad.transform.rotation.w = bad.transform.rotation.x = bad.transform.rotation.y = bad.transform.rotation.z = 0.0
    msgs = list(session)
    msgs[first] = rb.Out(m.topic, m.msgtype, bad, m.log_time_ns)
    err = import_fails(root, msgs)
    assert (
        "topic /arm/tool_pose: message 0 (stamp 1699999999.990400 s): orientation is not a unit quaternion (norm 0"
        in err
    )


def test_a_schema_without_the_fields_of_its_type(root, session, tmp_path_factory):
    """Found by the fuzzer: an 'Image' schema whose 'step' field is called something else."""
    from mcap.writer import CompressionType

    path = tmp_path_factory.mktemp("schema") / "x.mcap"
    data = rb.write_mcap(path, session, compression=CompressionType.NONE, enable_crcs=False).read_bytes()
    err = import_fails(root, data.replace(b"uint32 step\n", b"uint32 stop\n"))
    assert (
        "topic /stereo/left/image_raw: message 0 (stamp 1700000000.000000 s): not a usable "
        "sensor_msgs/msg/Image message (AttributeError: 'Image' object has no attribute 'step')"
    ) in err


def test_a_topic_of_the_wrong_type(root, session):
    err = import_fails(root, session, topics={**rb.TOPICS, "pose": rb.TOPICS["right"], "right": None})
    assert (
        "topic /stereo/right/image_raw: message 0: type sensor_msgs/msg/Image, but "
        "imports.lab.topics.pose must be geometry_msgs/msg/PoseStamped or "
        "geometry_msgs/msg/TransformStamped (imports.lab.pose_type: auto)"
    ) in err


# --------------------------------------------------------------------------- params


@pytest.mark.parametrize(
    "mutate,message",
    [
        (lambda d: d["imports"]["lab"].update(pair_tolerance_msec=5), "imports.lab.pair_tolerance_msec: unknown key"),
        (
            lambda d: d["imports"]["lab"]["topics"].update(left=5),
            "imports.lab.topics.left: Input should be a valid string (got 5)",
        ),
        (
            lambda d: d["imports"]["lab"].update(test_fraction=1.5),
            "imports.lab.test_fraction: Input should be less than 1 (got 1.5)",
        ),
        (
            lambda d: d["imports"]["lab"].update(reference={"index": 0, "topic": "/r"}),
            "imports.lab.reference: give exactly one of index or topic",
        ),
        (
            lambda d: d["imports"]["lab"].update(pose_type="Odometry"),
            "imports.lab.pose_type: Input should be 'auto', 'PoseStamped' or 'TransformStamped'",
        ),
        (lambda d: d["robot"].update(backend=""), "robot.backend: String should have at least 1 character"),
        (
            lambda d: d["datasets"]["points4"].update(train="many"),
            "datasets.points4.train: Input should be a valid integer",
        ),
        (
            lambda d: d["camera"].update(width_px=8),
            "camera.width_px: Input should be greater than or equal to 16 (got 8)",
        ),
        (lambda d: d.update(imports={"points4": d["imports"]["lab"]}), "imports.points4: the name is also a dataset"),
    ],
)
def test_bad_params_are_named_and_nothing_is_written(root, session, mutate, message):
    (root / "ext").mkdir()
    rb.write_mcap(root / "ext" / "lab.mcap", session)
    d = lab_params("ext/lab.mcap")
    mutate(d)
    write_params(d)
    before = files_under(root)
    # a stage checks the sections it reads: an import drives no robot, so it does not read robot
    stages = [("acquire", "points4")] if message.startswith("robot.") else [("acquire", "lab"), ("acquire", "points4")]
    for stage in stages:
        code, err = cli(*stage, "--no-progress")
        assert code == 2 and f"params.yaml: {message}" in err, err
    assert files_under(root) == before


# --------------------------------------------------------------------------- project recordings


def sim_recording(path, params, disp, center=CENTER) -> None:
    """A project recording of the simulator's views of ``disp`` (row 0 the reference)."""
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 3, scene_settings=params.scene("points4")
    )
    with RecordingWriter(path, StereoRig.from_config(params.camera), {"dataset": "points4", "scene": "points4"}) as w:
        for i, d in enumerate(disp):
            place_robot(robot, d, center)
            split = "reference" if i == 0 else ("train" if i % 4 else "test")
            w.write_sample(i, split, d, center, robot.capture(), robot.pose())


@pytest.fixture(scope="module")
def recording_bytes(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "points4.mcap"
    disp = displacements(6)
    disp[4] = [400.0, 0, 0, 0, 0, 0]  # every dot out of view
    sim_recording(path, parse_params(tiny_params_dict()), disp)
    return path.read_bytes()


def place_recording(root, data: bytes) -> None:
    (root / "recordings" / "acquire").mkdir(parents=True)
    (root / "recordings" / "acquire" / "points4.mcap").write_bytes(data)
    write_params(tiny_params_dict())


def featurize_fails(root) -> str:
    before = files_under(root)
    code, err = cli("featurize", "points4", "--no-progress")
    assert code == 2 and len(err.splitlines()) == 1, err
    assert files_under(root) == before
    return err


def test_truncated_project_recording(root, recording_bytes):
    place_recording(root, recording_bytes[:-200])
    err = featurize_fails(root)
    assert "recordings/acquire/points4.mcap: not a complete, readable MCAP recording (read " in err


def test_a_foreign_file_where_a_recording_should_be(root, session):
    place_recording(root, valid_bytes(session))
    err = featurize_fails(root)
    assert (
        "recordings/acquire/points4.mcap: no 'pipeline' metadata record; not a pipeline recording "
        "(a recording made elsewhere is read through imports.<name>)"
    ) in err


def test_project_recording_of_another_image_size(root, recording_bytes):
    place_recording(root, recording_bytes)
    d = tiny_params_dict()
    d["camera"]["height_px"] = 120
    write_params(d)
    err = featurize_fails(root)
    assert (
        "recordings/acquire/points4.mcap: sample 0: /camera/left/image_raw is 128×128, params camera "
        "is 128×120 (camera.width_px, camera.height_px)"
    ) in err


def test_the_object_leaving_the_view_is_a_row_error_not_a_failure(root, recording_bytes):
    place_recording(root, recording_bytes)
    result = CliRunner().invoke(app, ["featurize", "points4", "--params", "params.yaml", "--no-progress"])
    assert result.exit_code == 0, result.output
    assert "featurize points4/points: 1 of 6 samples have no descriptor (first: sample 4: points:" in result.stdout
    t = pl.read_parquet("data/features/points4/points.parquet")
    assert t.filter(pl.col("sample") == 4)["error"][0].endswith("(object lost)")
    assert t.filter(pl.col("sample") == 4)["left_u0"][0] is None
    assert t["error"].null_count() == 5


def test_the_object_out_of_view_at_the_reference_is_an_error_and_keeps_the_old_output(root):
    disp = displacements(4)
    disp[0] = [400.0, 0, 0, 0, 0, 0]
    (root / "recordings" / "acquire").mkdir(parents=True)
    sim_recording(root / "recordings" / "acquire" / "points4.mcap", parse_params(tiny_params_dict()), disp)
    write_params(tiny_params_dict())
    (root / "data" / "features" / "points4").mkdir(parents=True)
    (root / "data" / "features" / "points4" / "points.parquet").write_bytes(b"the previous run's table")
    err = featurize_fails(root)
    assert (
        "recordings/acquire/points4.mcap: reference sample 0, camera left: points: found 2 of 4 dots in "
        "the image (object lost)"
    ) in err
    assert (root / "data/features/points4/points.parquet").read_bytes() == b"the previous run's table"


@pytest.mark.parametrize("name", DESCRIPTOR_NAMES)
@pytest.mark.parametrize("grey", [0, 30, 255])
def test_every_descriptor_refuses_an_image_without_an_object(name, grey):
    """A uniform image has no object: empty contour, zero moment mass, nothing to correlate."""
    params = parse_params(default_params_dict())
    desc = params.descriptor(name)
    blank = np.full((params.camera.height_px, params.camera.width_px), grey, np.uint8)
    with pytest.raises(DescriptorError, match=name):
        desc.reference(blank)


def points_leaving_the_view(shape):
    """Four dots; then the pattern shifted so that two of them are off the image."""
    from pipeline.render import draw_disc

    def draw(shift):
        img = np.full(shape, 30.0, np.float32)
        for c in np.array([[40.0, 30.0], [90.0, 35.0], [85.0, 95.0], [35.0, 88.0]]) + shift:
            draw_disc(img, tuple(c), 2.5, 220.0)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    return draw([0.0, 0.0]), draw([-60.0, 0.0]), r"points: found 2 of 4 dots in the image \(object lost\)"


# Per descriptor: (reference image, image with the object partly out of view, expected error).
# A descriptor's own way of losing the object belongs here: an empty contour (fourier), zero
# moment mass (moments), a correlation window off the image (correlation).
def disc_leaving_the_view(shape, message):
    """A dark disc on a bright table; then the camera moved so far that only the table is seen."""
    from pipeline.render import fill_convex

    def draw(shift):
        img = np.full(shape, 215.0, np.float32)
        t = np.linspace(0, 2 * np.pi, 96, endpoint=False)
        fill_convex(img, [np.stack([70 + shift + 22 * np.cos(t), 60 + 15 * np.sin(t)], axis=1)], 40.0, convex=True)
        return np.clip(np.rint(img), 0, 255).astype(np.uint8)

    return draw(0.0), draw(300.0), message


def texture_leaving_the_view(shape):
    """A textured scene; then a view that moved so far that the windows' matches left their areas."""
    from pipeline.render import smooth_noise

    field = smooth_noise(np.random.default_rng(5), (shape[0], shape[1] + 64), (1.5, 4.0), (1.0, 0.6))
    img = np.clip(128 + 40 * field, 0, 255).astype(np.uint8)
    return img[:, : shape[1]].copy(), img[:, 12 : 12 + shape[1]].copy(), r"correlation: window \d: "


LEAVES_THE_VIEW = {
    "points": points_leaving_the_view,
    "correlation": texture_leaving_the_view,
    "fourier": lambda shape: disc_leaving_the_view(shape, r"fourier: no object in the image \(empty contour\)"),
    **{
        name: (
            lambda shape, name=name: disc_leaving_the_view(
                shape, rf"{name}: the gradient image is empty \(zero moment mass; object lost\)"
            )
        )
        for name in ("moments", "moments_hi", "moments_raw")
    },
}


def test_every_descriptor_has_a_leaves_the_view_case():
    assert set(LEAVES_THE_VIEW) == set(DESCRIPTOR_NAMES), "add the new descriptor to LEAVES_THE_VIEW"


@pytest.mark.parametrize("name", sorted(LEAVES_THE_VIEW))
def test_an_object_leaving_the_view_is_a_descriptor_error(name):
    params = parse_params(default_params_dict())
    desc = params.descriptor(name)
    reference, current, message = LEAVES_THE_VIEW[name]((params.camera.height_px, params.camera.width_px))
    state = desc.reference(reference)
    with pytest.raises(DescriptorError, match=message):
        desc.compute(current, state)


# --------------------------------------------------------------------------- non-finite values


class NaNEvery:
    """Wraps a descriptor so that every ``period``-th computation returns NaN or inf."""

    def __init__(self, inner, period: int, value: float = np.nan):
        self.inner, self.period, self.value, self.calls = inner, period, value, 0
        self.name, self.columns, self.settings = inner.name, inner.columns, inner.settings

    def reference(self, image):
        return self.inner.reference(image)

    def compute(self, image, state):
        self.calls += 1
        v = np.array(self.inner.compute(image, state))
        if self.calls % self.period == 0:
            v[1] = self.value
        return v

    def image_error_px(self, a, b):
        return self.inner.image_error_px(a, b)


def test_non_finite_descriptor_values_become_row_errors(root, recording_bytes, monkeypatch):
    place_recording(root, recording_bytes)
    real = Params.descriptor
    monkeypatch.setattr(Params, "descriptor", lambda self, n: NaNEvery(real(self, n), 6, np.inf))
    result = CliRunner().invoke(app, ["featurize", "points4", "--params", "params.yaml", "--no-progress"])
    assert result.exit_code == 0, result.output
    t = pl.read_parquet("data/features/points4/points.parquet")
    errors = dict(zip(t["sample"].to_list(), t["error"].to_list()))
    # Calls 1–2 are the reference values, then left and right of each sample: the 6th is sample 1.
    assert errors[1] == "points: non-finite values in v0"
    assert t.filter(pl.col("sample") == 1)["right_v0"][0] is None
    assert errors[0] is None and errors[4].endswith("(object lost)")


def test_non_finite_values_at_the_reference_are_an_error(root, recording_bytes, monkeypatch):
    place_recording(root, recording_bytes)
    real = Params.descriptor
    monkeypatch.setattr(Params, "descriptor", lambda self, n: NaNEvery(real(self, n), 1))
    err = featurize_fails(root)
    assert "points4.mcap: reference sample 0, camera left: points: non-finite values in v0" in err


def test_non_finite_values_in_a_feature_table_stop_train(root, trained_points4):
    shutil.copytree(trained_points4 / "data" / "features", root / "data" / "features")
    write_params(tiny_params_dict())
    path = root / "data/features/points4/points.parquet"
    t = pl.read_parquet(path)
    t = t.with_columns(pl.when(pl.col("sample") == 7).then(float("inf")).otherwise(pl.col("left_v2")).alias("left_v2"))
    t.write_parquet(path)
    before = files_under(root)
    code, err = cli("train", "points4_points", "--no-progress")
    assert code == 2 and err == (
        "error: data/features/points4/points.parquet: non-finite descriptor values in samples [7]"
    ), err
    assert files_under(root) == before


# --------------------------------------------------------------------------- servo and models


@pytest.fixture
def project_with_model(root, trained_points4):
    shutil.copytree(trained_points4 / "data" / "models", root / "data" / "models")
    d = tiny_params_dict()
    d["experiments"]["table1"].update(trials=3, ratios=[1, 20])
    write_params(d)
    return root, d


def test_diverging_trials_are_recorded_and_the_experiment_goes_on(project_with_model):
    root, _d = project_with_model
    code, err = cli("evaluate", "table1", "--no-progress")
    assert code == 0, err
    m = json.loads((root / "data/metrics/evaluate/table1.json").read_text())
    assert m["ratios"]["1"]["outcomes"] == {
        "converged": 3,
        "extrapolated": 0,
        "uncertain": 0,
        "stalled": 0,
        "changed": 0,
        "aliased": 0,
        "unsettled": 0,
        "max_moves": 0,
        "diverged": 0,
        "no_start": 0,
    }
    r20 = m["ratios"]["20"]
    assert r20["outcomes"]["no_start"] == 2  # started with the dots out of view: counted apart
    assert r20["started"] == 1 and r20["converged_fraction_of_started"] in (0.0, 1.0)
    assert r20["converged_fraction"] == r20["outcomes"]["converged"] / 3
    final = (
        pl.read_parquet(root / "data/trials/table1.parquet")
        .filter(pl.col("ratio") == 20.0)
        .group_by("trial")
        .agg(pl.col("status").last(), pl.col("reason").last(), pl.len())
    )
    lost = final.filter(pl.col("status") == "no_start")
    assert all(r.startswith("descriptor failed: points: ") and r.endswith("(object lost)") for r in lost["reason"])
    assert lost["len"].to_list() == [1, 1]  # one row each: the first image had no object
    for out in ("data/trials/table1.parquet", "recordings/trials/table1.rrd"):
        assert (root / out).is_file()


def test_a_non_finite_descriptor_diverges_the_trial(trained_points4):
    params = parse_params(tiny_params_dict())
    reg = PoseRegressor.load(trained_points4 / "data/models/points4_points")
    pos = NeuralPositioner.from_regressor(reg, NaNEvery(params.descriptor("points"), 2))
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 4, scene_settings=params.scene("points4")
    )
    place_robot(robot, np.array([10.0, 5, -5, 1, 0, 0]), CENTER)
    result = run_trial(robot, pos, ServoConfig(), CENTER)
    assert result.status == "diverged" and result.reason == "descriptor failed: points: non-finite values in v0"


def test_a_model_whose_columns_do_not_match_the_features(project_with_model):
    root, _d = project_with_model
    meta = root / "data/models/points4_points.json"
    info = json.loads(meta.read_text())
    info["input_columns"] = [c.replace("left_", "right_") for c in info["input_columns"]]
    meta.write_text(json.dumps(info))
    before = files_under(root)
    code, err = cli("evaluate", "table1", "--no-progress")
    assert code == 2
    assert err.startswith("error: data/models/points4_points.json: input columns ['right_u0', ")
    assert "do not match the points features of cameras ['left'] (['left_u0', 'left_v0'," in err
    assert files_under(root) == before


def evaluate_refuses(root) -> str:
    before = files_under(root)
    code, err = cli("evaluate", "table1", "--no-progress")
    assert code == 2 and len(err.splitlines()) == 1, err
    assert files_under(root) == before
    return err


def test_a_model_trained_with_other_descriptor_settings_is_refused(project_with_model):
    root, d = project_with_model
    d["descriptors"]["points"]["window_px"] = 6
    write_params(d)
    err = evaluate_refuses(root)
    assert err == (
        "error: data/models/points4_points.json: descriptors.points.window_px is 4 in the model, 6 in "
        "params; retrain the model (dvc repro train@points4_points)"
    )


def test_a_model_of_another_scene_state_is_refused(project_with_model):
    root, d = project_with_model
    d["scenes"]["points4"]["side_mm"] = 120.0
    write_params(d)
    err = evaluate_refuses(root)
    assert "scenes.points4.side_mm is 100.0 in the model, 120.0 in params; retrain" in err


def test_a_model_of_another_scene_renamed_by_hand_is_refused(project_with_model):
    """A valve model whose name field says points4_points: its scene, descriptor and columns disagree."""
    root, d = project_with_model
    meta = root / "data/models/points4_points.json"
    info = json.loads(meta.read_text())
    info.update(scene="valve", scene_settings=d["scenes"]["valve"])
    meta.write_text(json.dumps(info))
    err = evaluate_refuses(root)
    assert "the scene is 'valve' in the model, 'points4' in the experiment" in err


def test_a_model_that_does_not_say_how_it_was_made_is_refused(project_with_model):
    root, _d = project_with_model
    meta = root / "data/models/points4_points.json"
    info = json.loads(meta.read_text())
    del info["descriptor_settings"]
    meta.write_text(json.dumps(info))
    err = evaluate_refuses(root)
    assert err == (
        "error: data/models/points4_points.json: descriptor_settings: required key is missing; "
        "retrain the model (dvc repro train@points4_points)"
    )


def test_a_model_file_is_never_unpickled(project_with_model, monkeypatch):
    root, _d = project_with_model
    weights = root / "data/models/points4_points.safetensors"
    good = weights.read_bytes()

    class Exploit:
        def __reduce__(self):
            return (open, (str(root / "pwned"), "w"))

    weights.write_bytes(pickle.dumps(Exploit()))
    with pytest.raises(ModelError, match="points4_points.safetensors: not a readable safetensors file"):
        PoseRegressor.load(root / "data/models/points4_points")
    assert not (root / "pwned").exists()
    # A good model loads with every unpickler disabled.
    import torch

    def refuse(*a, **k):
        raise AssertionError("a model file was unpickled")

    weights.write_bytes(good)
    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(torch, "load", refuse)
    assert PoseRegressor.load(root / "data/models/points4_points").n_inputs == 8
