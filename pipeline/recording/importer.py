"""Import a ROS 2 recording made elsewhere (``imports.<name>`` in ``params.yaml``).

Input: an MCAP file written by any ROS 2 recorder (``ros2 bag record -s mcap``, rosbags,
Foxglove, ...) or a rosbag2 directory (``metadata.yaml`` and its ``.mcap`` files), with CDR
messages and ``ros2msg`` schemas:

- images: ``sensor_msgs/msg/Image`` on ``topics.left`` (and ``topics.right`` for a stereo
  rig) in ``mono8``, ``rgb8``, ``bgr8`` or ``mono16``. They become 8-bit grey: rgb8 and bgr8
  by ``cv2.cvtColor`` (ITU-R 601 luma), mono16 linearly, ``grey = round(value · 255 /
  mono16_full_scale)`` saturated at 255 (``cv2.convertScaleAbs``), so a 12-bit camera sets
  ``mono16_full_scale: 4095``. A fixed scale, not a per-image stretch, so that grey levels
  mean the same in every frame;
- the tool pose: ``geometry_msgs/msg/PoseStamped`` or ``TransformStamped`` on
  ``topics.pose``, in metres and a unit quaternion (REP 103), in any fixed frame (the robot
  base, say). ``rig_in_tool`` places the rig frame (OpenCV axes, midway between the cameras)
  in the frame the pose is of.

Pairing: every message is timed by its header stamp (or its log time, ``stamp: log_time``).
Header stamps must increase along each topic in the order the messages were logged: a stamp
that goes back (a clock reset) is an error naming the message, since it would reorder the
views (``stamp: log_time`` avoids it).
A left image and a right image form a pair when each is the other's nearest in time and they
are at most ``pair_tolerance_ms`` apart; each pair takes the pose nearest to its left stamp
within the same tolerance. An image without a partner or a pose is an error naming it, or is
left out with ``unpaired: drop``.

Labels: with the rig poses ``T_w_ref`` of the reference pair and ``T_w_cur`` of a pair (the
reported tool pose times ``rig_in_tool``), the rig pose in the reference frame is
``T_ref_cur = T_w_ref⁻¹ · T_w_cur`` and the label is its displacement ``(tx..rz)`` (mm, deg)
about ``rotation_center_mm`` (:func:`pipeline.geometry.pose_to_displacement`).

Every problem is a :class:`~pipeline.errors.RecordingError` naming the file, the topic and the
message (its index on the topic, from 0, and its stamp), or the params key.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from scipy.spatial.transform import Rotation

from pipeline.camera import CameraConfig
from pipeline.config import ImportConfig
from pipeline.errors import RecordingError
from pipeline.geometry import Pose, displacement_to_pose, pose_to_displacement

IMAGE_TYPE = "sensor_msgs/msg/Image"
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TransformStamped")
# encoding → (channels, bytes per channel)
ENCODINGS = {"mono8": (1, 1), "rgb8": (3, 1), "bgr8": (3, 1), "mono16": (1, 2)}
QUATERNION_NORM_TOLERANCE = 1e-3  # ROS quaternions are unit; allow float32 round-off
MAX_POSITION_M = 1e4  # no tool is 10 km from its base frame: such a value is garbage


class _Bad(Exception):
    """A problem with one message; the reading loop adds the file, topic and message."""


# --------------------------------------------------------------------------- conversions


def image_to_grey(msg: Any, mono16_full_scale: int) -> np.ndarray:
    """8-bit grey ``(H, W)`` of a decoded sensor_msgs/msg/Image. Raises :class:`_Bad`."""
    encoding = str(msg.encoding)
    if encoding not in ENCODINGS:
        raise _Bad(f"image encoding {encoding!r} is not supported ({', '.join(ENCODINGS)})")
    channels, depth = ENCODINGS[encoding]
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    row_bytes = w * channels * depth
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if h < 1 or w < 1:
        raise _Bad(f"image is {w}×{h}")
    if step < row_bytes or data.size != h * step:
        raise _Bad(
            f"{encoding} image data has {data.size} bytes, expected {h} rows × step {step} "
            f"(≥ {row_bytes}) for a {w}×{h} image"
        )
    rows = data.reshape(h, step)[:, :row_bytes]
    if encoding == "mono8":
        return rows.copy()
    if encoding == "mono16":
        values = rows.copy().view(">u2" if msg.is_bigendian else "<u2").astype(np.uint16)
        return cv2.convertScaleAbs(values, alpha=255.0 / mono16_full_scale)
    colour = np.ascontiguousarray(rows.reshape(h, w, 3))
    return cv2.cvtColor(colour, cv2.COLOR_RGB2GRAY if encoding == "rgb8" else cv2.COLOR_BGR2GRAY)


def ros_pose(position_m: Any, quaternion_xyzw: Any) -> Pose:
    """The :class:`Pose` (mm) of a ROS position (m) and unit quaternion (x, y, z, w)."""
    t = np.array([position_m.x, position_m.y, position_m.z], dtype=np.float64)
    q = np.array([quaternion_xyzw.x, quaternion_xyzw.y, quaternion_xyzw.z, quaternion_xyzw.w], dtype=np.float64)
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(q))):
        raise _Bad(f"pose is not finite (position {t.tolist()} m, quaternion {q.tolist()})")
    if np.abs(t).max() > MAX_POSITION_M:
        raise _Bad(f"position {t.tolist()} m is not a tool position (beyond {MAX_POSITION_M:g} m)")
    norm = float(np.linalg.norm(q)) if np.abs(q).max() <= 2.0 else float("inf")  # no overflow
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise _Bad(f"orientation is not a unit quaternion (norm {norm:.6g}: {q.tolist()})")
    return Pose(Rotation.from_quat(q / norm), t * 1000.0)


def pose_of_message(msg: Any, type_name: str) -> Pose:
    """The tool pose carried by a PoseStamped or TransformStamped message."""
    if type_name == POSE_TYPES[0]:
        return ros_pose(msg.pose.position, msg.pose.orientation)
    return ros_pose(msg.transform.translation, msg.transform.rotation)


def rig_in_tool_pose(cfg: ImportConfig) -> Pose:
    """``T_tool_rig`` of ``imports.<name>.rig_in_tool``."""
    return displacement_to_pose([*cfg.rig_in_tool.translation_mm, *cfg.rig_in_tool.rotation_deg], 0.0)


def nearest(sorted_ns: np.ndarray, query_ns: np.ndarray) -> np.ndarray:
    """Index into ``sorted_ns`` (M,) of the stamp nearest to each query (N,); ties go earlier."""
    i = np.searchsorted(sorted_ns, query_ns)
    lo = np.clip(i - 1, 0, len(sorted_ns) - 1)
    hi = np.clip(i, 0, len(sorted_ns) - 1)
    return np.where(np.abs(query_ns - sorted_ns[lo]) <= np.abs(sorted_ns[hi] - query_ns), lo, hi)


def pair_stamps(a_ns: np.ndarray, b_ns: np.ndarray, tolerance_ns: int) -> np.ndarray:
    """For each stamp of ``a`` (N,), the index of its partner in ``b`` (M,), or -1.

    Both sorted. Partners are mutual nearest neighbours at most ``tolerance_ns`` apart, so no
    frame is used twice.
    """
    if len(a_ns) == 0 or len(b_ns) == 0:
        return np.full(len(a_ns), -1, dtype=np.int64)
    b_of_a = nearest(b_ns, a_ns)
    a_of_b = nearest(a_ns, b_ns)
    ok = (np.abs(b_ns[b_of_a] - a_ns) <= tolerance_ns) & (a_of_b[b_of_a] == np.arange(len(a_ns)))
    return np.where(ok, b_of_a, -1)


def split_labels(n: int, test_fraction: float, seed: int) -> list[str]:
    """'train' or 'test' for each of ``n`` non-reference samples: a seeded random split."""
    n_test = int(round(test_fraction * n))
    order = np.random.default_rng(seed).permutation(n)
    labels = ["train"] * n
    for i in order[:n_test]:
        labels[int(i)] = "test"
    return labels


# --------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class _Timed:
    """One message of a mapped topic, converted: where it came from, when, and its content."""

    file: Path
    index: int  # position on its topic, from 0, across the files of a bag
    stamp_ns: int
    value: Any  # grey image (H, W) uint8, tool Pose, or None for the reference marker
    log_ns: int = 0  # when the recorder logged it

    def where(self, topic: str) -> str:
        return f"{self.file}: topic {topic}: message {self.index} (stamp {_seconds(self.stamp_ns)})"


@dataclass
class _TopicInfo:
    types: set[str] = field(default_factory=set)  # schema names its channels declare
    count: int = 0  # messages seen so far


def _seconds(ns: int) -> str:
    return f"{ns / 1e9:.6f} s"


def mcap_files(path: Path) -> list[Path]:
    """The MCAP files of ``path``: the file itself, or a rosbag2 directory's files in order."""
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise RecordingError(f"{path}: recording not found")
    meta_path = path / "metadata.yaml"
    if not meta_path.is_file():
        files = sorted(path.glob("*.mcap"))
        if not files:
            raise RecordingError(f"{path}: a directory without metadata.yaml or .mcap files")
        return files
    try:
        info = yaml.safe_load(meta_path.read_text())["rosbag2_bagfile_information"]
        storage = str(info.get("storage_identifier", "mcap"))
        names = [str(n) for n in info.get("relative_file_paths") or []]
        compression = str(info.get("compression_mode") or "")
    except Exception as err:  # not YAML, not a mapping, no rosbag2 key
        raise RecordingError(f"{meta_path}: not a rosbag2 metadata file ({type(err).__name__}: {err})") from None
    if storage != "mcap":
        raise RecordingError(
            f"{meta_path}: storage {storage!r}; only MCAP bags can be imported (convert with `ros2 bag convert`)"
        )
    if compression and compression.upper() != "NONE":
        raise RecordingError(
            f"{meta_path}: file-level compression {compression!r} is not supported; "
            f"decompress the bag first (MCAP chunk compression is fine)"
        )
    files = [path / n for n in names]
    missing = [str(f) for f in files if not f.is_file()]
    if not files or missing:
        raise RecordingError(
            f"{meta_path}: lists no MCAP file"
            if not files
            else f"{meta_path}: listed files are missing: {', '.join(missing)}"
        )
    return files


def _stamp_ns(msg: Any, log_time: int, source: str, marker: bool = False) -> int:
    """When a message was taken: its header stamp, or its log time (``source``).

    A reference marker may be of any type; one without a header is timed by its log time.
    """
    if source == "log_time" or (marker and not hasattr(msg, "header")):
        return int(log_time)
    stamp = msg.header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _records(file: Path) -> Iterator[Any]:
    """The records of one MCAP file; a truncated or corrupt file is a RecordingError."""
    count = 0
    try:
        with open(file, "rb") as f:
            for record in StreamReader(f, validate_crcs=True).records:
                count += 1
                yield record
    except RecordingError:
        raise
    except Exception as err:  # bad magic, truncation, CRC mismatch, bad compression, ...
        reason = f"{type(err).__name__}: {err}" if str(err) else type(err).__name__
        raise RecordingError(
            f"{file}: not a complete, readable MCAP file (read {count} "
            f"record{'' if count == 1 else 's'}, then {reason})"
        ) from None


@dataclass(frozen=True)
class ImportedSample:
    """One labelled stereo pair of a foreign recording."""

    index: int  # position among the pairs, in stamp order
    split: str  # 'reference', 'train' or 'test'
    stamp_ns: int  # of the left image
    images: dict[str, np.ndarray]  # 8-bit grey (H, W) by camera
    rig_pose: Pose  # T_ref_rig (mm)
    displacement: np.ndarray  # (6,) mm, deg


@dataclass(frozen=True)
class ImportedRecording:
    path: Path
    files: list[Path]
    samples: list[ImportedSample]
    dropped: dict[str, int]  # messages left out per role with ``unpaired: drop``

    @property
    def reference(self) -> ImportedSample:
        return next(s for s in self.samples if s.split == "reference")


def read_foreign(cfg: ImportConfig, camera: CameraConfig, name: str) -> ImportedRecording:
    """Read, pair and label the foreign recording of ``imports.<name>``."""
    key = f"imports.{name}"
    path = Path(cfg.path)
    files = mcap_files(path)
    roles = {"left": cfg.topics.left, "pose": cfg.topics.pose}
    if cfg.topics.right is not None:
        roles["right"] = cfg.topics.right
    if cfg.reference.topic is not None:
        roles["reference"] = cfg.reference.topic
    if len(set(roles.values())) != len(roles):
        raise RecordingError(f"{key}.topics: two roles map to the same topic ({roles})")

    topics: dict[str, _TopicInfo] = {}
    timed: dict[str, list[_Timed]] = {r: [] for r in roles}
    for file in files:
        _read_file(file, roles, cfg, key, (camera.height_px, camera.width_px), topics, timed)
    for role, topic in roles.items():
        if topic not in topics:
            present = ", ".join(f"{t} ({'/'.join(sorted(i.types))})" for t, i in sorted(topics.items()))
            where = f"{key}.reference.topic" if role == "reference" else f"{key}.topics.{role}"
            raise RecordingError(
                f"{path}: missing topic {topic} ({where}); the recording has: {present or 'no topics'}"
            )
        if not timed[role]:
            raise RecordingError(f"{path}: topic {topic} has no messages")
        if cfg.stamp == "header" and role != "reference":
            _check_monotonic(timed[role], topic, key)
    return _pair_and_label(cfg, key, path, files, roles, timed)


def _check_monotonic(items: list[_Timed], topic: str, key: str) -> None:
    """Header stamps must increase in the order the messages were logged.

    Pairs are numbered in stamp order (``reference.index``), so a stamp that goes back (a
    camera clock reset or stepped by NTP) would silently reorder the views and make a later
    view the reference. Such a bag is refused, naming the message; ``stamp: log_time`` times
    every message by when it was logged instead.
    """
    logged = sorted(items, key=lambda m: (m.log_ns, m.index))
    for a, b in itertools.pairwise(logged):
        if b.stamp_ns < a.stamp_ns:
            raise RecordingError(
                f"{b.where(topic)}: header stamp goes back {(a.stamp_ns - b.stamp_ns) / 1e9:.6g} s from message "
                f"{a.index}, logged before it (a clock jump?); fix the stamps, or set {key}.stamp: log_time"
            )


def _read_file(
    file: Path,
    roles: dict[str, str],
    cfg: ImportConfig,
    key: str,
    shape: tuple[int, int],
    topics: dict[str, _TopicInfo],
    timed: dict[str, list[_Timed]],
) -> None:
    """One streaming pass over ``file``: note every topic, convert the mapped ones into ``timed``."""
    role_of = {t: r for r, t in roles.items()}
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Any] = {}
    factory = DecoderFactory()  # schema ids are per file
    for record in _records(file):
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
            schema = schemas.get(record.schema_id)
            topics.setdefault(record.topic, _TopicInfo()).types.add(schema.name if schema else "?")
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise RecordingError(
                    f"{file}: message on channel {record.channel_id}, which no channel record declares"
                )
            info = topics[channel.topic]
            index, info.count = info.count, info.count + 1
            role = role_of.get(channel.topic)
            if role is None:
                continue  # a topic we do not need: not even decoded
            schema = schemas.get(channel.schema_id)
            type_name = schema.name if schema is not None else "?"
            where = f"{file}: topic {channel.topic}: message {index}"
            _check_type(where, role, type_name, cfg, key)
            decoder = decoders.get(channel.id)
            if decoder is None:
                decoder = decoders[channel.id] = _decoder(where, factory, channel, schema, type_name)
            try:
                msg = decoder(record.data)
                stamp = _stamp_ns(msg, record.log_time, cfg.stamp, marker=role == "reference")
            except Exception as err:  # truncated CDR, wrong layout for the schema
                raise RecordingError(
                    f"{where}: cannot decode the {type_name} message ({type(err).__name__}: {err})"
                ) from None
            where = f"{where} (stamp {_seconds(stamp)})"
            try:
                value = _convert(role, msg, type_name, cfg, shape)
            except _Bad as err:
                raise RecordingError(f"{where}: {err}") from None
            except (AttributeError, TypeError, ValueError) as err:  # a schema without the fields
                raise RecordingError(
                    f"{where}: not a usable {type_name} message ({type(err).__name__}: {err})"
                ) from None
            timed[role].append(_Timed(file, index, stamp, value, int(record.log_time)))


def _decoder(where: str, factory: DecoderFactory, channel: Channel, schema: Schema | None, type_name: str) -> Any:
    try:
        decoder = factory.decoder_for(channel.message_encoding, schema)
    except Exception as err:
        raise RecordingError(f"{where}: cannot parse the {type_name} schema ({type(err).__name__}: {err})") from None
    if decoder is None:
        raise RecordingError(
            f"{where}: message encoding {channel.message_encoding!r} with schema "
            f"encoding {schema.encoding if schema else None!r}; expected ROS 2 "
            f"'cdr' with 'ros2msg' schemas"
        )
    return decoder


def _convert(role: str, msg: Any, type_name: str, cfg: ImportConfig, shape: tuple[int, int]) -> Any:
    """A grey image of the params ``shape`` (H, W), a tool Pose, or None for the marker."""
    if role in ("left", "right"):
        grey = image_to_grey(msg, cfg.mono16_full_scale)
        if grey.shape != shape:
            raise _Bad(
                f"image is {grey.shape[1]}×{grey.shape[0]}, params camera is "
                f"{shape[1]}×{shape[0]} (camera.width_px, camera.height_px)"
            )
        return grey
    if role == "pose":
        return pose_of_message(msg, _canonical(type_name))
    return None


def _canonical(type_name: str) -> str:
    """``pkg/msg/Type`` for ``pkg/Type`` too (some writers drop the ``msg`` part)."""
    parts = type_name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else type_name


def _check_type(where: str, role: str, type_name: str, cfg: ImportConfig, key: str) -> None:
    name = _canonical(type_name)
    if role in ("left", "right") and name != IMAGE_TYPE:
        raise RecordingError(f"{where}: type {type_name}, but {key}.topics.{role} must be {IMAGE_TYPE}")
    if role == "pose":
        allowed = POSE_TYPES if cfg.pose_type == "auto" else (f"geometry_msgs/msg/{cfg.pose_type}",)
        if name not in allowed:
            raise RecordingError(
                f"{where}: type {type_name}, but {key}.topics.pose must be "
                f"{' or '.join(allowed)} ({key}.pose_type: {cfg.pose_type})"
            )


def _sorted_unique(items: list[_Timed], topic: str) -> list[_Timed]:
    items = sorted(items, key=lambda m: (m.stamp_ns, m.index))
    for a, b in itertools.pairwise(items):
        if a.stamp_ns == b.stamp_ns:
            raise RecordingError(f"{b.where(topic)}: same stamp as message {a.index}")
    return items


def _tolerance_ns(cfg: ImportConfig) -> int:
    """``pair_tolerance_ms`` in ns: how far apart two messages may be and still pair."""
    return int(round(cfg.pair_tolerance_ms * 1e6))


def _unpaired_hint(cfg: ImportConfig, key: str) -> str:
    """What an unpaired-message error tells the user to do."""
    return f"raise {key}.pair_tolerance_ms ({cfg.pair_tolerance_ms:g}) or set {key}.unpaired: drop"


def _stereo_partners(
    left: list[_Timed], right: list[_Timed], roles: dict[str, str], cfg: ImportConfig, key: str
) -> tuple[np.ndarray, int]:
    """For each left image (N, stamp order), the index of its right partner in ``right`` (stamp
    order) or -1 (:func:`pair_stamps`), and how many right images have no partner.

    With ``unpaired: error`` an image of either side without a partner is an error naming it.
    """
    left_ns = np.array([m.stamp_ns for m in left], dtype=np.int64)
    right_ns = np.array([m.stamp_ns for m in right], dtype=np.int64)
    right_of = pair_stamps(left_ns, right_ns, _tolerance_ns(cfg))
    lonely_right = sorted(set(range(len(right))) - set(right_of[right_of >= 0].tolist()))
    if cfg.unpaired == "error":
        hint = _unpaired_hint(cfg, key)
        if np.any(right_of < 0):
            m = left[int(np.flatnonzero(right_of < 0)[0])]
            raise RecordingError(
                f"{m.where(roles['left'])}: no image on {roles['right']} within "
                f"{cfg.pair_tolerance_ms:g} ms (unpaired stereo frame; {hint})"
            )
        if lonely_right:
            m = right[lonely_right[0]]
            raise RecordingError(
                f"{m.where(roles['right'])}: no image on {roles['left']} within "
                f"{cfg.pair_tolerance_ms:g} ms (unpaired stereo frame; {hint})"
            )
    return right_of, len(lonely_right)


def _pose_partners(
    left: list[_Timed], poses: list[_Timed], paired: np.ndarray, roles: dict[str, str], cfg: ImportConfig, key: str
) -> tuple[np.ndarray, np.ndarray]:
    """For each left image (N, stamp order), the index of the pose nearest to its stamp in
    ``poses`` (stamp order), and whether that pose is farther than the tolerance (bool (N,)).

    With ``unpaired: error`` an image of a stereo pair (``paired``, bool (N,)) without a pose is
    an error naming it.
    """
    left_ns = np.array([m.stamp_ns for m in left], dtype=np.int64)
    pose_ns = np.array([m.stamp_ns for m in poses], dtype=np.int64)
    pose_of = nearest(pose_ns, left_ns)
    no_pose = np.abs(pose_ns[pose_of] - left_ns) > _tolerance_ns(cfg)
    if cfg.unpaired == "error" and np.any(no_pose & paired):
        m = left[int(np.flatnonzero(no_pose & paired)[0])]
        raise RecordingError(
            f"{m.where(roles['left'])}: no pose on {roles['pose']} within {cfg.pair_tolerance_ms:g} ms "
            f"({_unpaired_hint(cfg, key)})"
        )
    return pose_of, no_pose


def _reference_index(
    chosen: list[_Timed], markers: list[_Timed], roles: dict[str, str], cfg: ImportConfig, key: str, path: Path
) -> int:
    """Which of the ``chosen`` pairs' left images (stamp order) is the reference: the params'
    ``reference.index``, or the pair nearest the one message on ``reference.topic``."""
    if cfg.reference.index is not None:
        ref = cfg.reference.index
        if ref >= len(chosen):
            raise RecordingError(
                f"{path}: {key}.reference.index is {ref}, but the recording has {len(chosen)} stereo pairs"
            )
        return ref
    if len(markers) != 1:
        raise RecordingError(
            f"{path}: topic {roles['reference']} ({key}.reference.topic) has "
            f"{len(markers)} messages; the reference marker must be one"
        )
    chosen_ns = np.array([m.stamp_ns for m in chosen], dtype=np.int64)
    mark = markers[0].stamp_ns
    ref = int(nearest(chosen_ns, np.array([mark]))[0])
    if abs(int(chosen_ns[ref]) - mark) > _tolerance_ns(cfg):
        raise RecordingError(
            f"{markers[0].where(roles['reference'])}: no stereo pair within "
            f"{cfg.pair_tolerance_ms:g} ms of the reference marker"
        )
    return ref


def _splits_about(n_pairs: int, ref: int, cfg: ImportConfig, key: str, path: Path) -> list[str]:
    """'reference' at ``ref`` and a seeded 'train'/'test' split of the other ``n_pairs − 1``
    (:func:`split_labels`); at least one of each, else an error naming ``test_fraction``."""
    n_other = n_pairs - 1
    n_test = int(round(cfg.test_fraction * n_other))
    if n_test < 1 or n_other - n_test < 1:
        raise RecordingError(
            f"{path}: {n_pairs} stereo pairs leave {n_other - n_test} train and "
            f"{n_test} test samples at {key}.test_fraction {cfg.test_fraction:g}; "
            f"need at least one of each"
        )
    splits = split_labels(n_other, cfg.test_fraction, cfg.seed)
    splits.insert(ref, "reference")
    return splits


def _labelled_samples(
    images: list[dict[str, np.ndarray]],
    stamps_ns: list[int],
    tool_poses: list[Pose],
    ref: int,
    splits: list[str],
    wheres: list[str],
    cfg: ImportConfig,
) -> list[ImportedSample]:
    """The pairs as samples: each pair's images (by camera), left stamp, tool pose (T_w_tool,
    mm) and split; labelled with the rig pose in the reference pair's rig frame and its
    displacement about ``rotation_center_mm``. ``wheres`` names each pair's left image."""
    rig_in_tool = rig_in_tool_pose(cfg)
    rig_poses = [tool @ rig_in_tool for tool in tool_poses]
    to_ref = rig_poses[ref].inverse()
    samples = []
    for k, (views, stamp_ns) in enumerate(zip(images, stamps_ns)):
        rel = Pose.identity() if k == ref else to_ref @ rig_poses[k]
        d = np.zeros(6) if k == ref else pose_to_displacement(rel, cfg.rotation_center_mm)
        if not np.all(np.isfinite(d)):  # cannot happen with the checks above; never write NaN
            raise RecordingError(f"{wheres[k]}: displacement {d.tolist()} is not finite")
        samples.append(ImportedSample(k, splits[k], stamp_ns, views, rel, d))
    return samples


def _pair_and_label(
    cfg: ImportConfig,
    key: str,
    path: Path,
    files: list[Path],
    roles: dict[str, str],
    timed: dict[str, list[_Timed]],
) -> ImportedRecording:
    """Pair each left image with a right one and a pose, pick the reference, split and label."""
    left = _sorted_unique(timed["left"], roles["left"])
    dropped = dict.fromkeys(("left", "right", "pose"), 0)
    keep = np.ones(len(left), dtype=bool)
    right_of = np.full(len(left), -1, dtype=np.int64)
    right: list[_Timed] = []
    if "right" in roles:
        right = _sorted_unique(timed["right"], roles["right"])
        right_of, dropped["right"] = _stereo_partners(left, right, roles, cfg, key)
        keep &= right_of >= 0
        dropped["left"] = int(np.sum(right_of < 0))
    poses = sorted(timed["pose"], key=lambda m: (m.stamp_ns, m.index))
    pose_of, no_pose = _pose_partners(left, poses, keep, roles, cfg, key)
    dropped["pose"] = int(np.sum(no_pose & keep))
    keep &= ~no_pose
    chosen = np.flatnonzero(keep).tolist()
    if len(chosen) == 0:
        raise RecordingError(
            f"{path}: no image has a partner and a pose within {cfg.pair_tolerance_ms:g} ms ({key}.pair_tolerance_ms)"
        )
    ref = _reference_index([left[i] for i in chosen], timed.get("reference", []), roles, cfg, key, path)
    splits = _splits_about(len(chosen), ref, cfg, key, path)
    images = [
        {"left": left[i].value, **({"right": right[int(right_of[i])].value} if "right" in roles else {})}
        for i in chosen
    ]
    samples = _labelled_samples(
        images,
        [left[i].stamp_ns for i in chosen],
        [poses[int(pose_of[i])].value for i in chosen],
        ref,
        splits,
        [left[i].where(roles["left"]) for i in chosen],
        cfg,
    )
    return ImportedRecording(path, files, samples, dropped)
