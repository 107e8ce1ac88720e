"""Importing ROS 2 recordings made elsewhere (``imports.<name>``), written by rosbags.

The recordings are written by ``tests/ros2_bags.py`` (rosbags' serialiser and message
definitions, the mcap library's writer or rosbags' rosbag2 writer), never by the project.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import polars as pl
import pytest
import ros2_bags as rb
from conftest import default_params_dict

from pipeline.config import parse_params
from pipeline.errors import RecordingError
from pipeline.geometry import displacement_to_pose, pose_to_displacement, random_displacements
from pipeline.recording.importer import image_to_grey, pair_stamps, read_foreign
from pipeline.recording.reader import read_recording
from pipeline.stages.acquire import acquire
from pipeline.stages.featurize import featurize
from pipeline.stages.train import train

CENTER = 750.0


def lab_params(path, **changes) -> dict:
    """The project's params plus the README's import edit: ``imports.lab`` and a model of it."""
    d = copy.deepcopy(default_params_dict())
    d["imports"] = {
        "lab": {
            "path": str(path),
            "topics": dict(rb.TOPICS),
            "rig_in_tool": rb.RIG_IN_TOOL,
            "rotation_center_mm": CENTER,
            "test_fraction": 0.2,
            "seed": 4,
            "descriptors": ["points"],
            **changes,
        }
    }
    d["models"]["lab_points"] = {**d["models"]["points4_points"], "dataset": "lab", "epochs": 40}
    return d


def displacements(n: int, seed: int = 0) -> np.ndarray:
    return np.vstack([np.zeros(6), random_displacements(np.random.default_rng(seed), n - 1, 50.0, 3.0)])


@pytest.fixture(scope="module")
def params():
    return parse_params(default_params_dict())


@pytest.fixture(scope="module")
def session(params):
    """Ten views of points4 and their displacements, as a lab's recorder publishes them."""
    disp = displacements(10)
    return rb.simulated_session(params, "points4", disp, CENTER), disp


def read(path, **changes):
    p = parse_params(lab_params(path, **changes))
    return read_foreign(p.imports["lab"], p.camera, "lab")


def test_labels_are_the_rig_poses_relative_to_the_reference(tmp_path, session):
    msgs, disp = session
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", msgs))
    assert [s.index for s in rec.samples] == list(range(10)) and rec.samples[0].split == "reference"
    got = np.stack([s.displacement for s in rec.samples])
    np.testing.assert_allclose(got, disp, atol=1e-9)  # through base frame, quaternions, hand-eye
    assert rec.dropped == {"left": 0, "right": 0, "pose": 0}
    # bgr8 of a grey picture converts back to exactly that picture.
    left = [m for m in msgs if m.topic == rb.TOPICS["left"]]
    np.testing.assert_array_equal(
        rec.samples[3].images["left"], np.asarray(left[3].msg.data).reshape(128, 128, 3)[:, :, 0]
    )


def test_without_the_hand_eye_transform_the_labels_are_wrong(tmp_path, session):
    """rig_in_tool is not decoration: the flange's motion is not the rig's."""
    msgs, disp = session
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", msgs), rig_in_tool={})
    got = np.stack([s.displacement for s in rec.samples])
    assert np.abs(got - disp).max() > 10.0


@pytest.mark.parametrize(
    "encoding,big_endian", [("mono8", False), ("rgb8", False), ("bgr8", False), ("mono16", False), ("mono16", True)]
)
def test_every_encoding_gives_the_same_grey(encoding, big_endian):
    grey = np.random.default_rng(1).integers(0, 256, (7, 5), dtype=np.uint8)
    msg = rb.image(grey, encoding, 0, pad=3, big_endian=big_endian)
    np.testing.assert_array_equal(image_to_grey(msg, 65535), grey)


def test_mono16_is_scaled_by_its_full_scale():
    raw = np.array([[0, 1000, 2048, 4095, 65535]], dtype=np.uint16)
    msg = rb.T[rb.IMAGE](
        header=rb.header(0),
        height=1,
        width=5,
        encoding="mono16",
        is_bigendian=0,
        step=10,
        data=raw.astype("<u2").view(np.uint8).reshape(-1),
    )
    np.testing.assert_array_equal(image_to_grey(msg, 4095), [[0, 62, 128, 255, 255]])  # 12-bit camera


def test_pairing_takes_mutual_nearest_frames_within_the_tolerance():
    left = np.array([0, 100, 200, 300])
    right = np.array([3, 104, 108, 290, 520])
    # 104 is 100's nearest; 108 is left over; 300 and 290 are 10 apart.
    np.testing.assert_array_equal(pair_stamps(left, right, 5), [0, 1, -1, -1])
    np.testing.assert_array_equal(pair_stamps(left, right, 10), [0, 1, -1, 3])
    np.testing.assert_array_equal(pair_stamps(left, np.array([], dtype=np.int64), 5), [-1, -1, -1, -1])


def test_unpaired_frames_can_be_dropped(tmp_path, session, capsys):
    msgs, disp = session
    right = [m for m in msgs if m.topic == rb.TOPICS["right"]]
    pose = [m for m in msgs if m.topic == rb.TOPICS["pose"]]
    kept = [m for m in msgs if m is not right[4] and m not in pose[3 * 7 : 3 * 8]]
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", kept), unpaired="drop")
    assert rec.dropped == {"left": 1, "right": 0, "pose": 1}
    got = np.stack([s.displacement for s in rec.samples])
    np.testing.assert_allclose(got, np.delete(disp, [4, 7], axis=0), atol=1e-9)


def test_pose_stamped_is_read_as_well(tmp_path, params):
    disp = displacements(6, seed=2)
    msgs = rb.simulated_session(params, "points4", disp, CENTER, pose_type=rb.POSE_STAMPED, encoding="mono16")
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", msgs), pose_type="PoseStamped")
    np.testing.assert_allclose(np.stack([s.displacement for s in rec.samples]), disp, atol=1e-9)


def test_the_reference_can_be_any_pair(tmp_path, session):
    msgs, disp = session
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", msgs), reference={"index": 3})
    ref = displacement_to_pose(disp[3], CENTER)
    want = [pose_to_displacement(ref.inverse() @ displacement_to_pose(d, CENTER), CENTER) for d in disp]
    assert rec.samples[3].split == "reference" and rec.reference.index == 3
    np.testing.assert_allclose(np.stack([s.displacement for s in rec.samples]), want, atol=1e-9)


def test_the_reference_can_be_marked_by_a_topic(tmp_path, session):
    msgs, _disp = session
    t5 = [m for m in msgs if m.topic == rb.TOPICS["left"]][5].msg.header.stamp
    stamp = t5.sec * 10**9 + t5.nanosec + 2_000_000  # published 2 ms after the frame
    marker = rb.Out("/reference_here", "std_msgs/msg/String", rb.T["std_msgs/msg/String"](data="ref"), stamp)
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", msgs + [marker]), reference={"topic": "/reference_here"})
    assert rec.reference.index == 5 and np.all(rec.reference.displacement == 0)


def test_a_mono_recording(tmp_path, session):
    msgs, disp = session
    rec = read(
        rb.write_mcap(tmp_path / "lab.mcap", [m for m in msgs if m.topic != rb.TOPICS["right"]]),
        topics={"left": rb.TOPICS["left"], "pose": rb.TOPICS["pose"]},
    )
    assert set(rec.samples[0].images) == {"left"}
    np.testing.assert_allclose(np.stack([s.displacement for s in rec.samples]), disp, atol=1e-9)


def test_the_split_is_seeded(tmp_path, session):
    path = rb.write_mcap(tmp_path / "lab.mcap", session[0])
    a = [s.split for s in read(path).samples]
    assert a == [s.split for s in read(path).samples]
    assert a.count("test") == 2 and a.count("train") == 7  # round(0.2 × 9)
    assert a != [s.split for s in read(path, seed=5).samples]


def test_a_rosbag2_directory_goes_through_featurize_and_train(tmp_path, monkeypatch, params):
    """The acceptance path: a lab's bag, a params edit, then the stages unchanged."""
    disp = displacements(40, seed=3)
    bag = rb.write_bag_dir(
        tmp_path / "recordings" / "external" / "lab",
        rb.simulated_session(params, "points4", disp, CENTER, encoding="rgb8"),
    )
    assert (bag / "metadata.yaml").is_file()
    monkeypatch.chdir(tmp_path)
    p = parse_params(lab_params("recordings/external/lab"))
    out = acquire(p, "lab", progress=False)
    assert str(out) == "recordings/acquire/lab.mcap"
    rec = read_recording(out)  # the project's own format now
    assert rec.cameras == ("left", "right") and rec.rotation_center_mm == CENTER
    np.testing.assert_allclose(np.stack([s.displacement for s in rec.samples]), disp, atol=1e-9)
    featurize(p, "lab", progress=False)
    table = pl.read_parquet("data/features/lab/points.parquet")
    assert table.height == 40 and table["error"].null_count() == 40
    metrics = train(p, "lab_points", progress=False)
    assert metrics["samples"]["test"] == 8
    info = json.loads(open("data/models/lab_points.json").read())
    assert info["dataset"] == "lab" and info["ranges"]["translation_mm"] <= 50.0


def test_import_is_deterministic(tmp_path, session):
    path = rb.write_mcap(tmp_path / "lab.mcap", session[0])
    p = parse_params(lab_params(path))
    a = acquire(p, "lab", out=tmp_path / "a.mcap", progress=False).read_bytes()
    b = acquire(p, "lab", out=tmp_path / "b.mcap", progress=False).read_bytes()
    assert a == b


def test_topics_mapped_twice_are_refused(tmp_path, session):
    path = rb.write_mcap(tmp_path / "lab.mcap", session[0])
    with pytest.raises(RecordingError, match="imports.lab.topics: two roles map to the same topic"):
        read(path, topics={**rb.TOPICS, "right": rb.TOPICS["left"]})


@pytest.mark.parametrize("compression", ["LZ4", "NONE"])
def test_lz4_and_uncompressed_chunks_read_as_zstd_does(tmp_path, session, compression):
    """MCAP writers other than rosbag2's default compress chunks with lz4, or not at all."""
    from mcap.writer import CompressionType

    msgs, disp = session
    rec = read(rb.write_mcap(tmp_path / "lab.mcap", msgs, compression=CompressionType[compression]))
    np.testing.assert_allclose(np.stack([s.displacement for s in rec.samples]), disp, atol=1e-9)
