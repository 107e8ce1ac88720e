"""Fuzzing: the MCAP import, the project's reader and every descriptor, on random input.

The property everywhere: the code returns a well-formed result or raises the project's own
error (a ``PipelineError``); any other exception is a bug that would crash a stage with a
traceback. Hypothesis shrinks whatever it finds to a minimal input.

CI runs these briefly (profile ``ci``, the default: 40 examples a test, derandomised). The
longer run, random and 3000 examples a test (README, "Fuzzing"):

    HYPOTHESIS_PROFILE=long python -m pytest -m fuzz -q
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import ros2_bags as rb
from conftest import default_params_dict
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from mcap.writer import CompressionType

from pipeline.camera import StereoRig
from pipeline.config import parse_params
from pipeline.descriptors import DESCRIPTOR_NAMES
from pipeline.descriptors.base import checked_state, checked_values
from pipeline.errors import PipelineError
from pipeline.geometry import displacement_to_pose
from pipeline.recording.importer import read_foreign
from pipeline.recording.reader import read_recording
from pipeline.recording.writer import RecordingWriter
from pipeline.render import draw_disc
from pipeline.robots import StereoFrame
from pipeline.stages.featurize import _check_images, descriptor_table

pytestmark = pytest.mark.fuzz

SIZE = 16  # px: small images keep each example fast; the parsers do not care
STAMP0 = 1_700_000_000_000_000_000


def small_params(**import_changes) -> dict:
    d = copy.deepcopy(default_params_dict())
    d["camera"].update(width_px=SIZE, height_px=SIZE)
    d["imports"] = {
        "fz": {
            "path": "fuzz.mcap",
            "topics": dict(rb.TOPICS),
            "rotation_center_mm": 750.0,
            "descriptors": ["points"],
            **import_changes,
        }
    }
    return d


def import_only_our_errors(path: Path, **import_changes):
    d = small_params(**import_changes)
    d["imports"]["fz"]["path"] = str(path)
    p = parse_params(d)
    try:
        rec = read_foreign(p.imports["fz"], p.camera, "fz")
    except PipelineError:
        return None
    # What comes out is well formed.
    assert sum(s.split == "reference" for s in rec.samples) == 1
    for s in rec.samples:
        assert np.all(np.isfinite(s.displacement)) and s.split in ("reference", "train", "test")
        assert all(img.shape == (SIZE, SIZE) and img.dtype == np.uint8 for img in s.images.values())
    return rec


def valid_messages(n: int = 4) -> list[rb.Out]:
    rng = np.random.default_rng(0)
    out = []
    for i in range(n):
        t = STAMP0 + i * 100_000_000
        for cam, enc, dt in (("left", "mono8", 0), ("right", "bgr8", 2_000_000)):
            img = rng.integers(0, 256, (SIZE, SIZE), dtype=np.uint8)
            out.append(rb.Out(rb.TOPICS[cam], rb.IMAGE, rb.image(img, enc, t + dt), t + dt))
        pose = displacement_to_pose(rng.uniform(-50, 50, 6), 750.0)
        out.append(
            rb.Out(rb.TOPICS["pose"], rb.TRANSFORM_STAMPED, rb.transform_stamped(pose, t + 1_000_000), t + 1_000_000)
        )
    return out


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def seeds(work) -> Seeds:
    """Valid files to mutate: foreign ones with and without chunk CRCs (so mutations reach the
    CDR decoder instead of stopping at the checksum), and one of the project's own."""
    msgs = valid_messages()
    crc = rb.write_mcap(work / "crc.mcap", msgs).read_bytes()
    # Again without CRCs (and uncompressed), so that mutations reach the decoders.
    rb.write_mcap(work / "nocrc.mcap", msgs, compression=CompressionType.NONE, enable_crcs=False)
    for seed in ("crc", "nocrc"):
        assert import_only_our_errors(work / f"{seed}.mcap") is not None  # the seeds themselves import
    rig = StereoRig.from_config(parse_params(small_params()).camera)
    rng = np.random.default_rng(1)
    with RecordingWriter(work / "own.mcap", rig, {"dataset": "fz", "scene": "points4"}) as writer:
        for i in range(3):
            imgs = {c: rng.integers(0, 256, (SIZE, SIZE), dtype=np.uint8) for c in ("left", "right")}
            d = np.zeros(6) if i == 0 else rng.uniform(-5, 5, 6)
            writer.write_sample(
                i,
                ("reference", "train", "test")[i],
                d,
                750.0,
                StereoFrame(imgs, STAMP0 + i),
                displacement_to_pose(d, 750.0),
            )
    return Seeds(crc=crc, nocrc=(work / "nocrc.mcap").read_bytes(), own=(work / "own.mcap").read_bytes())


class Seeds(dict):
    """The seed files by name (a short repr: hypothesis prints its arguments on failure)."""

    def __repr__(self) -> str:
        return f"Seeds({', '.join(f'{k}: {len(v)} bytes' for k, v in self.items())})"


@st.composite
def mutated(draw, data: bytes) -> bytes:
    """``data`` with a few bytes overwritten, a stretch cut out or inserted, or truncated."""
    out = bytearray(data)
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.sampled_from(["set", "cut", "insert", "truncate"]))
        if not out:
            break
        at = draw(st.integers(0, len(out) - 1))
        if kind == "set":
            out[at] = draw(st.integers(0, 255))
        elif kind == "cut":
            del out[at : at + draw(st.integers(1, 64))]
        elif kind == "insert":
            out[at:at] = draw(st.binary(min_size=1, max_size=16))
        else:
            del out[at:]
    return bytes(out)


@pytest.mark.parametrize("seed_name", ["crc", "nocrc"])
@given(data=st.data())
def test_import_of_mutated_bytes(work, seeds, seed_name, data):
    path = work / f"mutant_{seed_name}.mcap"
    path.write_bytes(data.draw(mutated(seeds[seed_name])))
    import_only_our_errors(path)


@given(data=st.data())
def test_reading_and_featurizing_a_mutated_project_recording(work, seeds, data):
    path = work / "mutant_own.mcap"
    path.write_bytes(data.draw(mutated(seeds["own"])))
    params = parse_params(small_params())
    try:
        rec = read_recording(path)
        _check_images(rec, params)
        descriptor_table(rec, "points", params, progress=False)
    except PipelineError:
        pass


# -- structurally valid files with random content -----------------------------------------

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
small_floats = st.one_of(st.floats(-2.0, 2.0), floats)


@st.composite
def image_message(draw, stamp_ns: int):
    enc = draw(st.sampled_from(["mono8", "rgb8", "bgr8", "mono16", "yuv422", "", "8UC1"]))
    h = draw(st.sampled_from([SIZE, SIZE, SIZE, 0, 1, SIZE + 1]))
    w = draw(st.sampled_from([SIZE, SIZE, SIZE, 0, 3]))
    bpp = {"rgb8": 3, "bgr8": 3, "mono16": 2}.get(enc, 1)
    step = draw(st.sampled_from([w * bpp, w * bpp + 4, max(w * bpp - 1, 0), 0]))
    size = draw(st.sampled_from([h * step, h * step, 0, h * step + 1, max(h * step - 1, 0)]))
    data = (
        np.frombuffer(draw(st.binary(min_size=size, max_size=size)), dtype=np.uint8)
        if size < 64
        else np.random.default_rng(draw(st.integers(0, 2**32 - 1))).integers(0, 256, size, dtype=np.uint8)
    )
    return rb.T[rb.IMAGE](
        header=rb.header(stamp_ns, "cam"),
        height=h,
        width=w,
        encoding=enc,
        is_bigendian=draw(st.integers(0, 1)),
        step=step,
        data=data,
    )


@st.composite
def pose_message(draw, stamp_ns: int):
    vec = rb.T["geometry_msgs/msg/Vector3"](x=draw(small_floats), y=draw(small_floats), z=draw(small_floats))
    q = [draw(small_floats) for _ in range(4)]
    if draw(st.booleans()):  # mostly unit quaternions, so pairing and labelling run too
        n = np.linalg.norm(q) if np.all(np.abs(q) < 1e100) else 0.0
        q = list(np.array(q) / n) if n > 1e-6 else [0.0, 0.0, 0.0, 1.0]
    rot = rb.T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])
    return rb.T[rb.TRANSFORM_STAMPED](
        header=rb.header(stamp_ns, "base"),
        child_frame_id="tool",
        transform=rb.T["geometry_msgs/msg/Transform"](translation=vec, rotation=rot),
    )


@st.composite
def foreign_recording(draw):
    msgs = []
    stamps = st.integers(0, 20).map(lambda k: STAMP0 + k * 1_000_000)  # 1 ms grid: collisions happen
    for role in ("left", "right", "pose"):
        for _ in range(draw(st.integers(0 if role != "left" else 1, 6))):
            t = draw(stamps)
            msg = draw(pose_message(t) if role == "pose" else image_message(t))
            msgs.append(
                rb.Out(
                    rb.TOPICS[role],
                    rb.TRANSFORM_STAMPED if role == "pose" else rb.IMAGE,
                    msg,
                    t + draw(st.integers(0, 3_000_000)),
                )
            )
    if draw(st.booleans()):
        t = draw(stamps)
        msgs.append(rb.Out("/marker", "std_msgs/msg/String", rb.T["std_msgs/msg/String"](data="ref"), t))
    changes = {
        "pair_tolerance_ms": draw(st.sampled_from([0.0, 1.0, 5.0])),
        "unpaired": draw(st.sampled_from(["error", "drop"])),
        "stamp": draw(st.sampled_from(["header", "log_time"])),
        "reference": draw(st.sampled_from([{"index": 0}, {"index": 2}, {"topic": "/marker"}])),
        "test_fraction": draw(st.sampled_from([0.2, 0.5])),
        "pose_type": draw(st.sampled_from(["auto", "TransformStamped", "PoseStamped"])),
    }
    if draw(st.booleans()):
        changes["topics"] = {"left": rb.TOPICS["left"], "pose": rb.TOPICS["pose"]}  # mono
    return msgs, changes


@given(case=foreign_recording())
def test_import_of_structurally_valid_random_recordings(work, case):
    msgs, changes = case
    path = rb.write_mcap(work / "random.mcap", msgs)
    import_only_our_errors(path, **changes)


# -- descriptors ---------------------------------------------------------------------------


@st.composite
def images(draw, shape: tuple[int, int]) -> np.ndarray:
    """Images a camera might see, and some it should never: blobs anywhere (partly or wholly
    off the image), noise, flat fields, stripes, or raw random bytes."""
    h, w = shape
    kind = draw(st.sampled_from(["blobs", "blobs", "blobs", "noise", "flat", "stripes", "raw"]))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if kind == "raw" and h * w <= 32 * 32:
        return draw(arrays(np.uint8, shape))
    if kind == "flat":
        return np.full(shape, draw(st.integers(0, 255)), np.uint8)
    if kind == "noise":
        return rng.integers(0, 256, shape, dtype=np.uint8)
    img = np.full(shape, draw(st.floats(0, 255)), np.float32)
    if kind == "stripes":
        img[:, :: draw(st.integers(1, 8))] = draw(st.floats(0, 255))
    else:
        for _ in range(draw(st.integers(0, 8))):
            centre = (draw(st.floats(-0.5 * w, 1.5 * w)), draw(st.floats(-0.5 * h, 1.5 * h)))
            draw_disc(img, centre, draw(st.floats(0.1, max(h, w) / 2)), draw(st.floats(0, 255)))
    img += rng.normal(0, draw(st.floats(0, 20)), shape).astype(np.float32)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@pytest.mark.parametrize("name", DESCRIPTOR_NAMES)
@given(data=st.data())
def test_descriptors_on_random_images(name, data):
    shape = data.draw(st.sampled_from([(16, 16), (48, 64), (128, 128)]), label="shape")
    d = copy.deepcopy(default_params_dict())
    d["camera"].update(height_px=shape[0], width_px=shape[1])
    desc = parse_params(d).descriptor(name)
    reference, current = data.draw(images(shape), label="reference"), data.draw(images(shape), label="current")
    try:
        state = checked_state(desc, desc.reference(reference))
        ref_values = checked_values(desc, desc.compute(reference, state))
    except PipelineError:
        return
    try:
        values = checked_values(desc, desc.compute(current, state))
    except PipelineError:
        return
    error = desc.image_error_px(values, ref_values)
    assert np.isfinite(error) and error >= 0
