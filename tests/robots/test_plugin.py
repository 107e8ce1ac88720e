"""A robot backend from another package, found through the ``pipeline.robots`` entry points.

The backend is the example in ``docs/examples/pipeline_robot_example`` (a lab's driver in
shape; its controller is the simulator). It is registered the way ``pip install`` would,
without pip: a ``*.dist-info`` with the ``entry_points.txt`` its ``pyproject.toml`` declares,
on ``sys.path``, which ``importlib.metadata`` discovers. Then acquire and evaluate run
through it with nothing but a params edit.
"""

from __future__ import annotations

import copy
import shutil
import sys
import tomllib

import numpy as np
import polars as pl
import pytest
import yaml
from conftest import ROOT, files_under, tiny_params_dict

from pipeline.config import parse_params
from pipeline.errors import RobotError
from pipeline.geometry import Pose
from pipeline.recording.reader import read_recording
from pipeline.robots import ENTRY_POINT_GROUP, StereoFrame
from pipeline.robots.backends import RobotSettings, build_robot, load_robot
from pipeline.robots.checked import CheckedRobot
from pipeline.stages.acquire import acquire
from pipeline.stages.evaluate import evaluate

EXAMPLE = ROOT / "docs" / "examples" / "pipeline_robot_example"


def register(site, monkeypatch, name: str, version: str, eps: dict[str, str]) -> None:
    """Install entry points as pip would: a ``*.dist-info`` in a directory on sys.path."""
    dist = site / f"{name.replace('-', '_')}-{version}.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (dist / "entry_points.txt").write_text(f"[{ENTRY_POINT_GROUP}]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()))
    monkeypatch.syspath_prepend(str(site))


@pytest.fixture
def example_backend(tmp_path, monkeypatch):
    """The example package's entry points, as its pyproject.toml declares them."""
    project = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())["project"]
    eps = project["entry-points"][ENTRY_POINT_GROUP]
    register(tmp_path / "site", monkeypatch, project["name"], project["version"], eps)
    monkeypatch.syspath_prepend(str(EXAMPLE))
    yield eps
    sys.modules.pop("pipeline_robot_example", None)


FLAKY = """
from pipeline_robot_example import make_robot


class Flaky:
    # The example driver, losing its controller connection after a number of moves.

    def __init__(self, moves_before_failure, **options):
        self.robot, self.left = make_robot(**options), moves_before_failure

    def move_relative(self, motion):
        self.left -= 1
        if self.left < 0:
            raise ConnectionError("controller connection lost")
        self.robot.move_relative(motion)

    def capture(self, cameras=("left", "right")):
        return self.robot.capture(cameras)

    def pose(self):
        return self.robot.pose()
"""


@pytest.fixture
def flaky_backend(tmp_path, monkeypatch, example_backend):
    (tmp_path / "flaky_site").mkdir()
    (tmp_path / "flaky_site" / "flaky_robot.py").write_text(FLAKY)
    register(tmp_path / "flaky_site", monkeypatch, "flaky-robot", "0.1", {"flaky": "flaky_robot:Flaky"})
    yield
    sys.modules.pop("flaky_robot", None)


@pytest.fixture
def project(tmp_path, monkeypatch, trained_points4):
    """A project directory whose params select the example backend (the README's edit)."""
    root = tmp_path / "lab"
    (root / "data" / "models").mkdir(parents=True)
    for f in (trained_points4 / "data" / "models").iterdir():
        shutil.copy(f, root / "data" / "models" / f.name)
    d = tiny_params_dict()
    d["robot"].update(backend="example", options={"params": "params.yaml", "scene": "points4", "seed": 5})
    d["datasets"]["points4"].update(train=12, test=3)
    d["experiments"]["table1"].update(trials=2, ratios=[1])
    (root / "params.yaml").write_text(yaml.safe_dump(d, sort_keys=False))
    monkeypatch.chdir(root)
    return root, d


def test_the_example_backend_is_found_by_name(example_backend):
    assert example_backend == {"example": "pipeline_robot_example:make_robot"}
    robot = load_robot("example", params=str(ROOT / "params.yaml"))
    assert type(robot).__name__ == "ExampleRobot"
    assert robot.pose() is not None and robot.pose().angle_deg() == pytest.approx(0.0, abs=1e-9)


def test_acquire_runs_through_the_plugin(example_backend, project):
    root, d = project
    out = acquire(parse_params(d), "points4", progress=False)
    rec = read_recording(out)
    repeats = d["datasets"]["points4"]["reference_repeats"]  # captures about the reference
    assert len(rec.samples) == 1 + repeats + 12 + 3 and rec.cameras == ("left", "right")
    assert rec.metadata["params"]["robot"]["backend"] == "example"
    # The driver reports poses relative to the reference, through its base frame and its
    # hand-eye transform: the labels are the planned displacements up to round-off.
    d_plain = copy.deepcopy(d)
    d_plain["robot"] = tiny_params_dict()["robot"]
    sim = read_recording(acquire(parse_params(d_plain), "points4", out=root / "sim.mcap", progress=False))
    for a, b in zip(rec.samples, sim.samples):
        np.testing.assert_allclose(a.displacement, b.displacement, atol=1e-9)


def test_acquire_without_a_pose_labels_with_the_commanded_displacement(example_backend, project):
    root, d = project
    d["robot"]["options"]["report_pose"] = False
    rec = read_recording(acquire(parse_params(d), "points4", progress=False))
    d_plain = copy.deepcopy(d)
    d_plain["robot"] = tiny_params_dict()["robot"]
    sim = read_recording(acquire(parse_params(d_plain), "points4", out=root / "sim.mcap", progress=False))
    for a, b in zip(rec.samples, sim.samples):
        np.testing.assert_allclose(a.displacement, b.displacement, atol=1e-9)


def test_servo_trials_run_through_the_plugin(example_backend, project, monkeypatch):
    import pipeline.runner as runner

    root, d = project
    made = []
    real = runner.build_robot
    monkeypatch.setattr(runner, "build_robot", lambda *a, **k: made.append(real(*a, **k)) or made[-1])
    evaluate(parse_params(d), "table1", progress=False)
    assert [r.backend for r in made] == ["example"]
    trials = pl.read_parquet(root / "data/trials/table1.parquet")
    final = trials.group_by("trial").agg(pl.col("status").last(), pl.col("image_error_px").last())
    assert final["status"].to_list() == ["converged", "converged"], trials["reason"].to_list()
    assert final["image_error_px"].max() < 0.5
    assert (root / "recordings/trials/table1.rrd").is_file()


def test_evaluate_needs_a_pose_and_says_so(example_backend, project):
    root, d = project
    d["robot"]["options"]["report_pose"] = False
    with pytest.raises(RobotError, match="robot backend 'example' does not report its pose"):
        evaluate(parse_params(d), "table1", progress=False)
    assert files_under(root / "data") == sorted(f"models/{f.name}" for f in (root / "data/models").iterdir())
    assert not (root / "recordings").exists()


def test_an_unknown_backend_lists_the_known_ones(example_backend):
    with pytest.raises(RobotError, match=r"no robot backend 'ur5'.*known: example, sim"):
        load_robot("ur5")


def test_an_option_the_factory_does_not_take_is_named(example_backend):
    with pytest.raises(RobotError, match=r"robot.options: backend 'example' could not start with options \['sceen'\]"):
        load_robot("example", sceen="points4")


class Fake:
    """A driver that misbehaves in one chosen way (the test double is the robot driver)."""

    def __init__(self, image=None, stamps=(1, 2), pose=None, fail=None):
        self.image = np.zeros((128, 128), np.uint8) if image is None else image
        self.stamps = list(stamps)
        self._pose = pose
        self.fail = fail

    def move_relative(self, motion):
        if self.fail:
            raise ConnectionError(self.fail)

    def capture(self, cameras=("left", "right")):
        return StereoFrame(dict.fromkeys(cameras, self.image), self.stamps.pop(0))

    def pose(self):
        return self._pose


@pytest.mark.parametrize(
    "fake,call,message",
    [
        (
            Fake(image=np.zeros((128, 128, 3), np.uint8)),
            "capture",
            r"camera 'left' gave uint8 \(128, 128, 3\); expected an 8-bit grey image of shape \(128, 128\)",
        ),
        (Fake(image=np.zeros((64, 64), np.uint8)), "capture", r"gave uint8 \(64, 64\)"),
        (Fake(image=np.zeros((128, 128), np.float32)), "capture", r"gave float32"),
        (Fake(stamps=(5, 5)), "capture_twice", r"stamp_ns 5 does not follow the previous frame's 5"),
        (Fake(pose=np.eye(4)), "pose", r"pose\(\) returned ndarray, expected a pipeline.geometry.Pose"),
        (Fake(pose=Pose.from_translation([np.nan, 0, 0])), "pose", r"pose\(\) is not finite"),
        (Fake(fail="controller unreachable"), "move", r"move_relative failed: ConnectionError: controller unreachable"),
    ],
)
def test_a_misbehaving_driver_is_a_clear_robot_error(fake, call, message):
    robot = CheckedRobot(fake, "lab", (128, 128))
    with pytest.raises(RobotError, match=r"robot backend 'lab': .*" + message):
        if call == "capture":
            robot.capture()
        elif call == "capture_twice":
            robot.capture()
            robot.capture()
        elif call == "pose":
            robot.pose()
        else:
            robot.move_relative(Pose.identity())


def test_the_sim_is_checked_too_and_keeps_its_ground_truth():
    params = parse_params(tiny_params_dict())
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 1, scene_settings=params.scene("points4")
    )
    assert isinstance(robot, CheckedRobot) and robot.true_pose is not None
    frame = robot.capture()
    assert frame.images["left"].shape == (128, 128)


@pytest.mark.parametrize("stage", ["acquire", "evaluate"])
def test_a_robot_failing_mid_stage_leaves_no_output(flaky_backend, project, stage, monkeypatch, tmp_path):
    import tempfile

    root, d = project
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "systmp"))  # to see the .rrd scratch files
    (tmp_path / "systmp").mkdir()
    d["robot"] = {**d["robot"], "backend": "flaky", "options": {**d["robot"]["options"], "moves_before_failure": 6}}
    before = files_under(root)
    run = acquire if stage == "acquire" else evaluate
    with pytest.raises(
        RobotError, match="robot backend 'flaky': move_relative failed: ConnectionError: controller connection lost"
    ):
        run(parse_params(d), "points4" if stage == "acquire" else "table1", progress=False)
    assert files_under(root) == before
    assert files_under(tmp_path / "systmp") == []


def tracking_params(d: dict) -> dict:
    d = copy.deepcopy(d)
    e = d["tracking_experiments"]["tracking_points4"]
    e.update(positioners=["points4_points"], speeds_mm_s=[0.0, 40.0], trials=1, compensations=["kalman"])
    e["tracking"] = {**e.get("tracking", {}), "duration_s": 1.0, "lock": {"transient_s": 0.4}}
    return d


def test_tracking_trials_run_through_the_plugin_s_velocity_interface(example_backend, project):
    from pipeline.stages.track import track

    root, d = project
    d = tracking_params(d)
    (root / "params.yaml").write_text(yaml.safe_dump(d, sort_keys=False))  # the driver's simulated cell reads it
    m = track(parse_params(d), "tracking_points4", progress=False)
    assert m["robot"] == {"backend": "example", "rate_hz": 25.0, "latency_frames": 2}
    assert m["scored_against"] == ["estimate"]  # a driver has no ground truth
    speeds = m["runs"]["points4_points/kalman"]["speeds"]
    assert [s["outcomes"]["lost"] for s in speeds.values()] == [0, 0]
    frames = pl.read_parquet(root / "data/tracking/tracking_points4.parquet")
    # the rig followed the belt: its twist, through the hand-eye transform, is the belt's speed
    moving = frames.filter((pl.col("speed_mm_s") == 40.0) & (pl.col("time_s") >= 0.6))
    speed = np.hypot(moving["twist_tx"].to_numpy(), moving["twist_ty"].to_numpy())
    assert np.all(np.abs(speed - 40.0) < 15.0), speed


def test_tracking_refuses_a_backend_without_the_velocity_interface(flaky_backend, project):
    from pipeline.stages.track import track

    root, d = project
    d = tracking_params(d)
    d["robot"].update(backend="flaky", options={**d["robot"]["options"], "moves_before_failure": 100})
    with pytest.raises(
        RobotError, match=r"^robot backend 'flaky' has no velocity interface \(lacks start_velocity_control"
    ):
        track(parse_params(d), "tracking_points4", progress=False)
    assert not (root / "data/tracking").exists() and not (root / "recordings/tracking").exists()
