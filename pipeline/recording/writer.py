"""Write acquisitions to MCAP with ROS 2 message encoding (``mcap-ros2-support``).

Besides the images, camera models, poses and labels, the transform tree goes on the standard
topics, so ROS tools and ``rerun file.mcap`` place the cameras in 3-D: ``/tf_static`` (once, at
the first sample) from ``rig`` to each ``camera_<name>`` frame (the image headers' frame), and
``/tf`` at each sample whose pose the robot reports, from ``reference`` to ``rig`` (the same
pose as ``/rig/pose``). Metres and unit quaternions (REP 103).
"""

from __future__ import annotations

import json
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import numpy as np
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer as Ros2Writer

import pipeline
from pipeline.camera import StereoRig
from pipeline.geometry import Pose
from pipeline.io import atomic_path
from pipeline.recording import ros2_msgs
from pipeline.recording.topics import (
    CAMERA_FRAME,
    FRAME_REFERENCE,
    FRAME_RIG,
    METADATA_NAME,
    TOPIC_CAMERA_INFO,
    TOPIC_IMAGE,
    TOPIC_KEYPOINTS,
    TOPIC_POSE,
    TOPIC_SAMPLE,
    TOPIC_TF,
    TOPIC_TF_STATIC,
)
from pipeline.robots.base import StereoFrame


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def _transform(parent: str, child: str, pose: Pose, ns: int) -> dict[str, Any]:
    """A geometry_msgs/TransformStamped: ``pose`` is T_parent_child (mm), written in metres."""
    t = pose.translation_mm / 1000.0
    q = pose.quaternion_xyzw()
    return {
        "header": {"stamp": _stamp(ns), "frame_id": parent},
        "child_frame_id": child,
        "transform": {
            "translation": {"x": t[0], "y": t[1], "z": t[2]},
            "rotation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]},
        },
    }


class RecordingWriter:
    """Context manager writing one recording atomically to ``path``.

    Nothing appears at ``path`` unless the ``with`` block completes; an exception leaves any
    previous file untouched.
    """

    def __init__(self, path: Path | str, rig: StereoRig, metadata: dict[str, Any]) -> None:
        self.path = Path(path)
        self.rig = rig
        self.metadata = metadata
        self._atomic = atomic_path(self.path)
        self._file: IO[bytes] | None = None
        self._writer: Ros2Writer | None = None
        self._schemas: dict[str, Any] = {}
        self._sequence = 0
        self._tf_static_written = False

    def __enter__(self) -> RecordingWriter:
        tmp = self._atomic.__enter__()
        self._file = open(tmp, "wb")
        # Chunked zstd; CRCs on so corruption is detected on read.
        self._writer = Ros2Writer(self._file, compression=CompressionType.ZSTD, enable_crcs=True)
        for name, text in ros2_msgs.MSGDEFS.items():
            self._schemas[name] = self._writer.register_msgdef(name, text)
        data = {
            "software_version": pipeline.__version__,
            "format_version": "1",
            **{k: v if isinstance(v, str) else json.dumps(v, sort_keys=True) for k, v in self.metadata.items()},
        }
        self._writer.add_metadata(METADATA_NAME, data)
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            if exc_type is None:
                assert self._writer is not None
                self._writer.finish()
            if self._file is not None:
                self._file.close()
        except BaseException as err:  # finishing failed (a full disk): the file must not be renamed
            if self._file is not None:
                self._file.close()
            self._atomic.__exit__(type(err), err, err.__traceback__)
            raise
        self._atomic.__exit__(exc_type, exc, tb)

    def _write(self, topic: str, schema: str, msg: dict[str, Any], stamp_ns: int) -> None:
        assert self._writer is not None
        self._writer.write_message(
            topic,
            self._schemas[schema],
            msg,
            log_time=stamp_ns,
            publish_time=stamp_ns,
            sequence=self._sequence,
        )

    def write_sample(
        self,
        index: int,
        split: str,
        displacement: np.ndarray,
        rotation_center_mm: float,
        frame: StereoFrame,
        rig_pose: Pose | None,
    ) -> None:
        """Write one capture with its label; ``rig_pose`` is what the robot reports, if known."""
        ns = int(frame.stamp_ns)
        cam = self.rig.camera
        if not self._tf_static_written:
            self._write(
                TOPIC_TF_STATIC,
                ros2_msgs.TF_MESSAGE,
                {
                    "transforms": [
                        _transform(FRAME_RIG, CAMERA_FRAME.format(camera=name), self.rig.camera_in_rig(name), ns)
                        for name in frame.images
                    ]
                },
                ns,
            )
            self._tf_static_written = True
        for name, img in frame.images.items():
            header = {"stamp": _stamp(ns), "frame_id": CAMERA_FRAME.format(camera=name)}
            img = np.ascontiguousarray(img, dtype=np.uint8)
            self._write(
                TOPIC_IMAGE.format(camera=name),
                ros2_msgs.IMAGE,
                {
                    "header": header,
                    "height": img.shape[0],
                    "width": img.shape[1],
                    "encoding": "mono8",
                    "is_bigendian": 0,
                    "step": img.shape[1],
                    "data": img.tobytes(),
                },
                ns,
            )
            # ROS stereo convention: P of the right camera carries Tx = -fx * baseline (m).
            tx = -cam.fx_px * self.rig.baseline_mm / 1000.0 if name == "right" else 0.0
            self._write(
                TOPIC_CAMERA_INFO.format(camera=name),
                ros2_msgs.CAMERA_INFO,
                {
                    "header": header,
                    "height": cam.height_px,
                    "width": cam.width_px,
                    "distortion_model": "plumb_bob",
                    "d": [0.0] * 5,
                    "k": cam.intrinsic_matrix().reshape(-1).tolist(),
                    "r": np.eye(3).reshape(-1).tolist(),
                    "p": [cam.fx_px, 0.0, cam.cx_px, tx, 0.0, cam.fy_px, cam.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0],
                    "binning_x": 0,
                    "binning_y": 0,
                    "roi": {"x_offset": 0, "y_offset": 0, "height": 0, "width": 0, "do_rectify": False},
                },
                ns,
            )
            if name in frame.keypoints_px:
                kp = np.asarray(frame.keypoints_px[name], dtype=np.float64)
                self._write(
                    TOPIC_KEYPOINTS.format(camera=name),
                    ros2_msgs.KEYPOINTS,
                    {"header": header, "u": kp[:, 0].tolist(), "v": kp[:, 1].tolist()},
                    ns,
                )
        rig_header = {"stamp": _stamp(ns), "frame_id": FRAME_REFERENCE}
        if rig_pose is not None:
            self._write(
                TOPIC_TF,
                ros2_msgs.TF_MESSAGE,
                {"transforms": [_transform(FRAME_REFERENCE, FRAME_RIG, rig_pose, ns)]},
                ns,
            )
            t = rig_pose.translation_mm / 1000.0
            q = rig_pose.quaternion_xyzw()
            self._write(
                TOPIC_POSE,
                ros2_msgs.POSE_STAMPED,
                {
                    "header": rig_header,
                    "pose": {
                        "position": {"x": t[0], "y": t[1], "z": t[2]},
                        "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]},
                    },
                },
                ns,
            )
        d = np.asarray(displacement, dtype=np.float64).reshape(6)
        self._write(
            TOPIC_SAMPLE,
            ros2_msgs.SAMPLE,
            {
                "header": rig_header,
                "index": int(index),
                "split": split,
                "tx_mm": d[0],
                "ty_mm": d[1],
                "tz_mm": d[2],
                "rx_deg": d[3],
                "ry_deg": d[4],
                "rz_deg": d[5],
                "rotation_center_mm": float(rotation_center_mm),
            },
            ns,
        )
        self._sequence += 1
