"""The steps of the importer's pairing (``pipeline.recording.importer._pair_and_label``), each alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.config import ImportConfig
from pipeline.errors import RecordingError
from pipeline.geometry import Pose, displacement_to_pose, pose_to_displacement
from pipeline.recording.importer import (
    _labelled_samples,
    _pose_partners,
    _reference_index,
    _splits_about,
    _stereo_partners,
    _Timed,
)

ROLES = {"left": "/left", "right": "/right", "pose": "/pose", "reference": "/mark"}
MS = 1_000_000  # ns


def config(**changes: object) -> ImportConfig:
    fields = {
        "path": "lab.mcap",
        "topics": {"left": "/left", "right": "/right", "pose": "/pose"},
        "rotation_center_mm": 750.0,
        "descriptors": ["points"],
        **changes,
    }
    return ImportConfig.model_validate(fields)


def timed(stamps_ms: list[float], value: object = None) -> list[_Timed]:
    return [_Timed(Path("lab.mcap"), i, int(t * MS), value) for i, t in enumerate(stamps_ms)]


def test_stereo_partners_are_mutual_nearest_and_an_unpaired_frame_is_named():
    left, right = timed([100, 200, 300]), timed([101, 203, 250, 420])
    right_of, lonely = _stereo_partners(left, right, ROLES, config(unpaired="drop"), "imports.lab")
    assert right_of.tolist() == [0, 1, -1] and lonely == 2
    with pytest.raises(RecordingError, match=r"topic /left: message 2 .*no image on /right within 5 ms"):
        _stereo_partners(left, right, ROLES, config(), "imports.lab")
    with pytest.raises(RecordingError, match=r"topic /right: message 2 .*no image on /left within 5 ms"):
        _stereo_partners(left[:2], right, ROLES, config(), "imports.lab")


def test_pose_partners_are_the_nearest_poses_within_the_tolerance():
    left, poses = timed([100, 200, 300]), timed([99, 210, 302])
    paired = np.array([True, True, False])
    pose_of, no_pose = _pose_partners(left, poses, paired, ROLES, config(unpaired="drop"), "imports.lab")
    assert pose_of.tolist() == [0, 1, 2] and no_pose.tolist() == [False, True, False]
    with pytest.raises(RecordingError, match=r"message 1 .*no pose on /pose within 5 ms .*unpaired: drop"):
        _pose_partners(left, poses, paired, ROLES, config(), "imports.lab")
    # a frame already left out (no stereo partner) is not an error for want of a pose
    _pose_partners(left, poses, np.array([True, False, True]), ROLES, config(), "imports.lab")


def test_the_reference_is_the_index_or_the_pair_nearest_the_marker():
    chosen = timed([100, 200, 300])
    path = Path("lab.mcap")
    assert _reference_index(chosen, [], ROLES, config(reference={"index": 2}), "imports.lab", path) == 2
    with pytest.raises(RecordingError, match="reference.index is 3, but the recording has 3 stereo pairs"):
        _reference_index(chosen, [], ROLES, config(reference={"index": 3}), "imports.lab", path)
    marked = config(reference={"topic": "/mark"})
    assert _reference_index(chosen, timed([198]), ROLES, marked, "imports.lab", path) == 1
    with pytest.raises(RecordingError, match="has 2 messages; the reference marker must be one"):
        _reference_index(chosen, timed([198, 300]), ROLES, marked, "imports.lab", path)
    with pytest.raises(RecordingError, match="no stereo pair within 5 ms of the reference marker"):
        _reference_index(chosen, timed([250]), ROLES, marked, "imports.lab", path)


def test_the_splits_put_the_reference_in_place_and_need_one_train_and_one_test():
    splits = _splits_about(11, 4, config(test_fraction=0.2, seed=3), "imports.lab", Path("lab.mcap"))
    assert splits[4] == "reference" and splits.count("test") == 2 and splits.count("train") == 8
    assert splits == _splits_about(11, 4, config(test_fraction=0.2, seed=3), "imports.lab", Path("lab.mcap"))
    with pytest.raises(RecordingError, match="3 stereo pairs leave 2 train and 0 test samples"):
        _splits_about(3, 0, config(test_fraction=0.2), "imports.lab", Path("lab.mcap"))


def test_samples_are_labelled_in_the_reference_rig_frame():
    tool = [displacement_to_pose(np.array(d, float), 750.0) for d in ([5, 0, 0, 0, 0, 2], [0, 0, 0, 0, 0, 0])]
    images = [{"left": np.zeros((2, 2), np.uint8)}, {"left": np.ones((2, 2), np.uint8)}]
    samples = _labelled_samples(images, [100, 200], tool, 1, ["train", "reference"], ["a", "b"], config())
    assert [s.split for s in samples] == ["train", "reference"] and [s.stamp_ns for s in samples] == [100, 200]
    assert np.array_equal(samples[1].displacement, np.zeros(6))
    expected = pose_to_displacement(tool[1].inverse() @ tool[0], 750.0)
    np.testing.assert_allclose(samples[0].displacement, expected, atol=1e-9)
    bad = [Pose(np.eye(3), np.array([np.nan, 0.0, 0.0])), tool[1]]
    with pytest.raises(RecordingError, match="a: displacement .* is not finite"):
        _labelled_samples(images, [100, 200], bad, 1, ["train", "reference"], ["a", "b"], config())
