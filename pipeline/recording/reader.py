"""Read the project's MCAP recordings back into labelled stereo samples.

The file is read in one streaming pass (``mcap.stream_reader.StreamReader``, CRCs checked),
so a truncated or corrupt file fails with a :class:`~pipeline.errors.RecordingError` that
names the file and says how far the read got, never with a library traceback.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from pipeline.errors import RecordingError
from pipeline.recording.topics import (
    METADATA_NAME,
    SPLITS,
    TOPIC_IMAGE,
    TOPIC_KEYPOINTS,
    TOPIC_SAMPLE,
)

CAMERAS = ("left", "right")


@dataclass(frozen=True)
class RecordedSample:
    """One labelled capture: displacement (tx..rz, mm/deg) and images by camera name."""

    index: int
    split: str
    displacement: np.ndarray
    stamp_ns: int
    images: dict[str, np.ndarray]
    keypoints_px: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class Recording:
    path: Path
    metadata: dict[str, Any]
    samples: list[RecordedSample]
    rotation_center_mm: float

    @property
    def cameras(self) -> tuple[str, ...]:
        return tuple(c for c in CAMERAS if self.samples and c in self.samples[0].images)

    @property
    def reference(self) -> RecordedSample:
        return next(s for s in self.samples if s.split == "reference")


def _decode_image(path: Path, topic: str, msg: Any) -> np.ndarray:
    try:
        return _mono8(path, topic, msg)
    except RecordingError:
        raise
    except (AttributeError, TypeError, ValueError) as err:  # not an Image, or nonsense fields
        raise RecordingError(f"{path}: topic {topic}: not a readable image ({err})") from None


def _mono8(path: Path, topic: str, msg: Any) -> np.ndarray:
    if msg.encoding != "mono8":
        raise RecordingError(
            f"{path}: topic {topic}: image encoding {msg.encoding!r} is not supported here (expected 'mono8')"
        )
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if step < w or data.size != h * step:
        raise RecordingError(
            f"{path}: topic {topic}: image data has {data.size} bytes, expected "
            f"{h} rows × step {step} for a {w}×{h} mono8 image"
        )
    return data.reshape(h, step)[:, :w].copy()


def read_recording(path: Path | str) -> Recording:
    """Read a recording made by :class:`~pipeline.recording.writer.RecordingWriter`."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: recording not found")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    decoders: dict[int, Any] = {}
    factory = DecoderFactory()
    metadata: dict[str, Any] | None = None
    by_topic: dict[str, dict[int, Any]] = {}
    n_messages = 0
    try:
        with open(path, "rb") as f:
            for record in StreamReader(f, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                    metadata = dict(record.metadata)
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    dec = decoders.get(record.channel_id)
                    if dec is None:
                        dec = factory.decoder_for(channel.message_encoding, schemas.get(channel.schema_id))
                        if dec is None:
                            raise RecordingError(
                                f"{path}: topic {channel.topic}: cannot decode message encoding "
                                f"{channel.message_encoding!r}"
                            )
                        decoders[record.channel_id] = dec
                    messages = by_topic.setdefault(channel.topic, {})
                    if record.log_time in messages:  # samples are keyed by stamp
                        raise RecordingError(
                            f"{path}: topic {channel.topic}: two messages at stamp {record.log_time} ns"
                        )
                    messages[record.log_time] = dec(record.data)
                    n_messages += 1
    except RecordingError:
        raise
    except Exception as err:  # truncated, bad magic, CRC mismatch, undecodable CDR, ...
        raise RecordingError(
            f"{path}: not a complete, readable MCAP recording (read {n_messages} messages "
            f"before: {type(err).__name__}: {err})"
        ) from None

    if metadata is None:
        raise RecordingError(
            f"{path}: no '{METADATA_NAME}' metadata record; not a pipeline recording "
            f"(a recording made elsewhere is read through imports.<name>)"
        )
    samples_by_stamp = by_topic.get(TOPIC_SAMPLE)
    if not samples_by_stamp:
        raise RecordingError(f"{path}: missing topic {TOPIC_SAMPLE} (the sample labels)")
    cameras = [c for c in CAMERAS if TOPIC_IMAGE.format(camera=c) in by_topic]
    if "left" not in cameras:
        raise RecordingError(f"{path}: missing topic {TOPIC_IMAGE.format(camera='left')}")

    samples = []
    centers = set()
    for stamp, s in sorted(samples_by_stamp.items()):
        try:
            d = np.array([s.tx_mm, s.ty_mm, s.tz_mm, s.rx_deg, s.ry_deg, s.rz_deg], dtype=np.float64)
            index, split, center = int(s.index), str(s.split), float(s.rotation_center_mm)
        except (AttributeError, TypeError, ValueError) as err:
            raise RecordingError(
                f"{path}: topic {TOPIC_SAMPLE} at stamp {stamp} ns: not a sample label ({err})"
            ) from None
        if split not in SPLITS:
            raise RecordingError(f"{path}: sample {index}: split {split!r} is not one of {SPLITS}")
        if not (np.all(np.isfinite(d)) and np.isfinite(center)):
            raise RecordingError(f"{path}: sample {index}: displacement {d.tolist()} is not finite")
        images = {}
        keypoints = {}
        for cam in cameras:
            topic = TOPIC_IMAGE.format(camera=cam)
            msg = by_topic[topic].get(stamp)
            if msg is None:
                raise RecordingError(f"{path}: sample {index}: no {topic} message at stamp {stamp} ns")
            images[cam] = _decode_image(path, f"{topic} (sample {index})", msg)
            kp = by_topic.get(TOPIC_KEYPOINTS.format(camera=cam), {}).get(stamp)
            if kp is not None:
                try:
                    u, v = np.asarray(kp.u, dtype=np.float64), np.asarray(kp.v, dtype=np.float64)
                except (AttributeError, TypeError, ValueError) as err:
                    raise RecordingError(f"{path}: sample {index}: not a keypoints message ({err})") from None
                if u.shape != v.shape or u.ndim != 1:
                    raise RecordingError(f"{path}: sample {index}: keypoints u and v differ in length")
                keypoints[cam] = np.stack([u, v], axis=1)
        centers.add(center)
        samples.append(RecordedSample(index, split, d, int(stamp), images, keypoints))
    if sum(s.split == "reference" for s in samples) != 1:
        raise RecordingError(f"{path}: expected exactly one reference sample")
    if len(centers) != 1:
        raise RecordingError(f"{path}: samples disagree on rotation_center_mm: {sorted(centers)}")
    parsed = {k: _maybe_json(v) for k, v in metadata.items()}
    return Recording(path, parsed, samples, centers.pop())


def _maybe_json(text: str) -> Any:
    try:
        return json.loads(text)
    except (ValueError, TypeError):
        return text
