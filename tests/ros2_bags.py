"""Write ROS 2 recordings the way a lab's own stack would, independently of the project.

Messages are built and CDR-serialised by ``rosbags`` with its copy of the standard ROS 2
(Humble) message definitions, and written either as a single MCAP file (the ``mcap``
library's writer, zstd chunks: what ``ros2 bag record -s mcap`` writes) or as a rosbag2
directory (``rosbags.rosbag2.Writer``: ``metadata.yaml`` plus the ``.mcap``). Nothing here
uses ``pipeline.recording``'s writer.

``simulated_session`` makes a realistic recording: the simulator's stereo views of a scene,
published as a lab would (colour encodings, the right camera a few ms late, tool poses in
the robot's base frame on a faster topic, the camera mounted off the flange).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

if __name__ == "__main__":  # run as a script: this checkout's pipeline, not an installed one
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2
import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.typesys import Stores, get_typestore

from pipeline.geometry import Pose, displacement_to_pose

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
IMAGE = "sensor_msgs/msg/Image"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TRANSFORM_STAMPED = "geometry_msgs/msg/TransformStamped"
HEADER = "std_msgs/msg/Header"


@dataclass(frozen=True)
class Out:
    """One message to write: its topic, ROS type, rosbags message object and log time."""

    topic: str
    msgtype: str
    msg: Any
    log_time_ns: int


def header(stamp_ns: int, frame_id: str = "") -> Any:
    return T[HEADER](
        stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9), frame_id=frame_id
    )


def image(
    grey: np.ndarray,
    encoding: str,
    stamp_ns: int,
    pad: int = 0,
    big_endian: bool = False,
    mono16_full_scale: int = 65535,
) -> Any:
    """A sensor_msgs/msg/Image of an 8-bit grey picture in ``encoding`` (rows padded by ``pad``)."""
    h, w = grey.shape
    if encoding == "mono8":
        pixels = grey
    elif encoding == "rgb8":
        pixels = cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB)
    elif encoding == "bgr8":
        pixels = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    elif encoding == "mono16":
        wide = np.round(grey.astype(np.float64) * mono16_full_scale / 255.0).astype(np.uint16)
        pixels = wide.astype(">u2" if big_endian else "<u2").view(np.uint8).reshape(h, 2 * w)
    else:  # an encoding the importer must refuse: any bytes of a plausible size
        pixels = np.repeat(grey, 2, axis=1)
    rows = np.ascontiguousarray(pixels).reshape(h, -1)
    step = rows.shape[1] + pad
    data = np.zeros((h, step), dtype=np.uint8)
    data[:, : rows.shape[1]] = rows
    return T[IMAGE](
        header=header(stamp_ns, "camera"),
        height=h,
        width=w,
        encoding=encoding,
        is_bigendian=int(big_endian),
        step=step,
        data=data.reshape(-1),
    )


def _position_quaternion(pose_mm: Pose) -> tuple[np.ndarray, np.ndarray]:
    return pose_mm.translation_mm / 1000.0, pose_mm.rotation.as_quat()


def pose_stamped(pose_mm: Pose, stamp_ns: int, frame_id: str = "base") -> Any:
    t, q = _position_quaternion(pose_mm)
    return T[POSE_STAMPED](
        header=header(stamp_ns, frame_id),
        pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=t[0], y=t[1], z=t[2]),
            orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )


def transform_stamped(pose_mm: Pose, stamp_ns: int, frame_id: str = "base", child: str = "tool0") -> Any:
    t, q = _position_quaternion(pose_mm)
    return T[TRANSFORM_STAMPED](
        header=header(stamp_ns, frame_id),
        child_frame_id=child,
        transform=T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=t[0], y=t[1], z=t[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
        ),
    )


def serialize(msg: Any, msgtype: str) -> bytes:
    return bytes(STORE.serialize_cdr(msg, msgtype))


def write_mcap(
    path: Path,
    messages: list[Out],
    compression: CompressionType = CompressionType.ZSTD,
    chunk_size: int = 1 << 20,
    enable_crcs: bool = True,
) -> Path:
    """One MCAP file with ROS 2 profile, ros2msg schemas and CDR messages, in log-time order."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        w = McapWriter(f, compression=compression, chunk_size=chunk_size, enable_crcs=enable_crcs)
        w.start(profile="ros2", library="tests/ros2_bags.py")
        schemas: dict[str, int] = {}
        channels: dict[str, int] = {}
        for seq, m in enumerate(sorted(messages, key=lambda m: m.log_time_ns)):
            if m.msgtype not in schemas:
                text, _ = STORE.generate_msgdef(m.msgtype, ros_version=2)
                schemas[m.msgtype] = w.register_schema(m.msgtype, "ros2msg", text.encode())
            if m.topic not in channels:
                channels[m.topic] = w.register_channel(m.topic, "cdr", schemas[m.msgtype])
            w.add_message(channels[m.topic], m.log_time_ns, serialize(m.msg, m.msgtype), m.log_time_ns, seq)
        w.finish()
    return path


def write_bag_dir(path: Path, messages: list[Out]) -> Path:
    """A rosbag2 directory (``metadata.yaml`` + ``.mcap``), as ``ros2 bag record -s mcap`` makes."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns: dict[str, Any] = {}
        for m in sorted(messages, key=lambda m: m.log_time_ns):
            if m.topic not in conns:
                conns[m.topic] = w.add_connection(m.topic, m.msgtype, typestore=STORE)
            w.write(conns[m.topic], m.log_time_ns, serialize(m.msg, m.msgtype))
    return path


# A lab's setup, as the simulated session publishes it: the robot base is somewhere in the
# room, and the rig sits 80 mm in front of the flange, turned a quarter turn about its axis.
BASE_TO_REFERENCE_TOOL = displacement_to_pose([420.0, -150.0, 610.0, 170.0, -20.0, 35.0], 0.0)
RIG_IN_TOOL = {"translation_mm": [0.0, 0.0, 80.0], "rotation_deg": [0.0, 0.0, 90.0]}
TOPICS = {"left": "/stereo/left/image_raw", "right": "/stereo/right/image_raw", "pose": "/arm/tool_pose"}


def rig_in_tool() -> Pose:
    return displacement_to_pose([*RIG_IN_TOOL["translation_mm"], *RIG_IN_TOOL["rotation_deg"]], 0.0)


def simulated_session(
    params: Any,
    scene: str,
    displacements: np.ndarray,
    center_mm: float,
    *,
    seed: int = 0,
    encoding: str = "bgr8",
    right_delay_ms: float = 3.0,
    pose_type: str = TRANSFORM_STAMPED,
    poses_per_frame: int = 3,
    start_ns: int = 1_700_000_000_000_000_000,
) -> list[Out]:
    """Messages of a session that visits ``displacements`` (N, 6; row 0 the reference).

    The poses published are the commanded ones, as a controller reports them, so the imported
    labels must come back as ``displacements``.
    """
    from pipeline.camera import SensorModel, StereoRig
    from pipeline.robots.sim import SimRobot
    from pipeline.scenes import build_scene

    robot = SimRobot(
        build_scene(params.scene(scene)),
        StereoRig.from_config(params.camera),
        SensorModel.from_config(params.sensor),
        params.robot.repeatability_mm,
        params.robot.repeatability_deg,
        seed=seed,
    )
    tool_of_rig = rig_in_tool().inverse()
    out: list[Out] = []
    for i, d in enumerate(np.asarray(displacements, dtype=np.float64)):
        target = displacement_to_pose(d, center_mm)
        robot.move_relative(robot.pose().inverse() @ target)
        frame = robot.capture()
        t = start_ns + i * 400_000_000  # one view every 0.4 s
        right_t = t + int(right_delay_ms * 1e6)
        out.append(Out(TOPICS["left"], IMAGE, image(frame.images["left"], encoding, t), t + 1_000_000))
        out.append(Out(TOPICS["right"], IMAGE, image(frame.images["right"], encoding, right_t), right_t + 1_000_000))
        # The controller's tool pose in its base frame, at 10 ms intervals around the capture.
        base_tool = BASE_TO_REFERENCE_TOOL @ rig_in_tool() @ robot.pose() @ tool_of_rig
        for k in range(poses_per_frame):
            pt = t + (k - poses_per_frame // 2) * 10_000_000 + 400_000
            make = transform_stamped if pose_type == TRANSFORM_STAMPED else pose_stamped
            out.append(Out(TOPICS["pose"], pose_type, make(base_tool, pt), pt))
    return out


def main(argv: list[str] | None = None) -> None:
    """``python tests/ros2_bags.py OUT_DIR``: a demo bag of a simulated lab session.

    For trying the import without a robot (README, "Importing a ROS 2 recording"): a rosbag2
    directory with ``--views`` stereo views of points4 within ±50 mm, ±3°, published as
    ``simulated_session`` describes.
    """
    import argparse

    root = Path(__file__).resolve().parents[1]
    from pipeline.config import load_params
    from pipeline.geometry import random_displacements

    ap = argparse.ArgumentParser(description=main.__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the rosbag2 directory to write (must not exist)")
    ap.add_argument("--views", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--params", type=Path, default=root / "params.yaml")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    views = np.vstack([np.zeros(6), random_displacements(rng, args.views - 1, 50.0, 3.0)])
    write_bag_dir(args.out, simulated_session(load_params(args.params), "points4", views, 750.0, seed=args.seed))
    print(f"wrote {args.out} ({args.views} stereo views; topics {', '.join(TOPICS.values())})")


if __name__ == "__main__":
    main()
