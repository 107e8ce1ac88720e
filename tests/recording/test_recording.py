import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader

from pipeline.camera import CameraConfig, StereoRig
from pipeline.errors import RecordingError
from pipeline.geometry import displacement_to_pose
from pipeline.recording.reader import read_recording
from pipeline.recording.writer import RecordingWriter
from pipeline.robots import StereoFrame

RIG = StereoRig.from_config(CameraConfig())


def frame(seed: int, stamp_ns: int) -> StereoFrame:
    rng = np.random.default_rng(seed)
    imgs = {c: rng.integers(0, 256, (128, 128), dtype=np.uint8) for c in ("left", "right")}
    kp = {c: rng.uniform(0, 128, (4, 2)) for c in ("left", "right")}
    return StereoFrame(imgs, stamp_ns, kp)


def write_small(path, n=3):
    samples = []
    with RecordingWriter(path, RIG, {"dataset": "demo", "scene": "points4", "params": {"a": 1}}) as w:
        for i in range(n):
            split = "reference" if i == 0 else ("train" if i < n - 1 else "test")
            d = np.zeros(6) if i == 0 else np.array([i, -i, 2 * i, 0.1 * i, -0.2 * i, 0.3 * i])
            f = frame(i, 1_000_000_000 + i * 40_000_000)
            w.write_sample(i, split, d, 750.0, f, displacement_to_pose(d, 750.0))
            samples.append((split, d, f))
    return samples


def test_write_read_round_trip(tmp_path):
    path = tmp_path / "demo.mcap"
    written = write_small(path)
    rec = read_recording(path)
    assert rec.metadata["dataset"] == "demo" and rec.metadata["params"] == {"a": 1}
    assert rec.rotation_center_mm == 750.0
    assert rec.cameras == ("left", "right")
    assert [s.split for s in rec.samples] == ["reference", "train", "test"]
    for s, (_split, d, f) in zip(rec.samples, written):
        np.testing.assert_array_equal(s.displacement, d)
        for c in ("left", "right"):
            np.testing.assert_array_equal(s.images[c], f.images[c])
            np.testing.assert_array_equal(s.keypoints_px[c], f.keypoints_px[c])
        assert s.stamp_ns == f.stamp_ns


def test_a_ros2_reader_sees_the_standard_types(tmp_path):
    """rosbags decodes our CDR with its own copy of the ROS 2 message definitions."""
    from rosbags.typesys import Stores, get_typestore

    path = tmp_path / "demo.mcap"
    written = write_small(path)
    store = get_typestore(Stores.ROS2_HUMBLE)
    seen = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
            seen.setdefault(channel.topic, []).append((schema.name, message.data))
    assert {t: v[0][0] for t, v in seen.items() if not t.startswith("/rig/sample")} == {
        "/camera/left/image_raw": "sensor_msgs/msg/Image",
        "/camera/right/image_raw": "sensor_msgs/msg/Image",
        "/camera/left/camera_info": "sensor_msgs/msg/CameraInfo",
        "/camera/right/camera_info": "sensor_msgs/msg/CameraInfo",
        "/rig/pose": "geometry_msgs/msg/PoseStamped",
        "/camera/left/keypoints_gt": "pipeline_msgs/msg/Keypoints2D",
        "/camera/right/keypoints_gt": "pipeline_msgs/msg/Keypoints2D",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/tf_static": "tf2_msgs/msg/TFMessage",
    }
    img = store.deserialize_cdr(seen["/camera/left/image_raw"][1][1], "sensor_msgs/msg/Image")
    assert (img.height, img.width, img.encoding, img.step) == (128, 128, "mono8", 128)
    np.testing.assert_array_equal(np.asarray(img.data).reshape(128, 128), written[1][2].images["left"])
    info = store.deserialize_cdr(seen["/camera/right/camera_info"][0][1], "sensor_msgs/msg/CameraInfo")
    assert info.k[0] == 150.0 and info.p[3] == pytest.approx(-150.0 * 0.1)  # Tx = -fx·B (m)
    pose = store.deserialize_cdr(seen["/rig/pose"][2][1], "geometry_msgs/msg/PoseStamped")
    expected = displacement_to_pose(written[2][1], 750.0)
    np.testing.assert_allclose(
        [pose.pose.position.x, pose.pose.position.y, pose.pose.position.z], expected.translation_mm / 1000.0
    )
    assert pose.header.frame_id == "reference"
    # the transform tree: rig → camera_<name> once, reference → rig at every sample
    (static,) = seen["/tf_static"]
    mounts = store.deserialize_cdr(static[1], "tf2_msgs/msg/TFMessage").transforms
    assert [(t.header.frame_id, t.child_frame_id) for t in mounts] == [("rig", "camera_left"), ("rig", "camera_right")]
    assert [mounts[0].transform.translation.x, mounts[1].transform.translation.x] == pytest.approx([-0.05, 0.05])
    assert len(seen["/tf"]) == len(written)
    tf = store.deserialize_cdr(seen["/tf"][2][1], "tf2_msgs/msg/TFMessage").transforms[0]
    assert (tf.header.frame_id, tf.child_frame_id) == ("reference", "rig")
    np.testing.assert_allclose(
        [tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z],
        expected.translation_mm / 1000.0,
    )
    np.testing.assert_allclose(
        [tf.transform.rotation.x, tf.transform.rotation.y, tf.transform.rotation.z, tf.transform.rotation.w],
        expected.quaternion_xyzw(),
    )
    img_header = store.deserialize_cdr(seen["/camera/left/image_raw"][0][1], "sensor_msgs/msg/Image").header
    assert img_header.frame_id == "camera_left"  # the image sits in the tree


def test_rerun_opens_the_recording(tmp_path):
    path = tmp_path / "demo.mcap"
    write_small(path)
    out = tmp_path / "demo.rrd"
    run = subprocess.run(
        [sys.executable, "-m", "rerun", "mcap", "convert", str(path), "-o", str(out)], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    verify = subprocess.run([sys.executable, "-m", "rerun", "rrd", "verify", str(out)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr


def test_rerun_mcap_check_passes(tmp_path):
    path = tmp_path / "demo.mcap"
    write_small(path)
    run = subprocess.run([sys.executable, "-m", "rerun", "mcap", "check", str(path)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "/tf_static" in run.stdout and "/tf " in run.stdout


def test_a_sample_without_a_reported_pose_has_no_tf(tmp_path):
    path = tmp_path / "demo.mcap"
    with RecordingWriter(path, RIG, {"dataset": "demo"}) as w:
        w.write_sample(0, "reference", np.zeros(6), 750.0, frame(0, 0), None)
    with open(path, "rb") as f:
        topics = {channel.topic for _, channel, _ in make_reader(f).iter_messages()}
    assert "/tf_static" in topics and "/tf" not in topics and "/rig/pose" not in topics


def test_truncated_file_is_a_clear_error(tmp_path):
    path = tmp_path / "demo.mcap"
    write_small(path)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(RecordingError, match="cut.mcap: not a complete, readable MCAP"):
        read_recording(cut)


def test_not_an_mcap_is_a_clear_error(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"this is not an mcap file at all")
    with pytest.raises(RecordingError, match="bad.mcap"):
        read_recording(bad)


def test_failed_write_leaves_no_file(tmp_path):
    path = tmp_path / "demo.mcap"
    with pytest.raises(RuntimeError), RecordingWriter(path, RIG, {"dataset": "demo"}) as w:
        w.write_sample(0, "reference", np.zeros(6), 750.0, frame(0, 0), None)
        raise RuntimeError("robot e-stop")
    assert list(tmp_path.iterdir()) == []
