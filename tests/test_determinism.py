"""Bit-for-bit determinism of the hot paths, whatever the memory alignment of their inputs.

SIMD code paths can depend on where an array starts in memory (OpenCV's ``cv2.magnitude``
did, and changed descriptor values in the 8th digit between two runs of the same stage).
Each descriptor and scene must give the same bytes for the same input at any alignment.
"""

import numpy as np
import pytest
from conftest import ROOT, default_params_dict

from pipeline.camera import StereoRig
from pipeline.config import parse_params
from pipeline.descriptors import DESCRIPTOR_NAMES
from pipeline.geometry import displacement_to_pose
from pipeline.recording.reader import read_recording
from pipeline.scenes import build_scene

FIXTURES = ROOT / "recordings" / "fixtures"


def misaligned_copies(image: np.ndarray, offsets=range(0, 64, 4)):
    """Copies of ``image`` that start at different byte offsets inside larger buffers."""
    for off in offsets:
        buf = np.zeros(image.nbytes + 128, np.uint8)
        start = (-buf.ctypes.data) % 64 + off
        view = buf[start : start + image.nbytes].view(image.dtype).reshape(image.shape)
        view[...] = image
        yield view


def scene_image(name: str) -> np.ndarray:
    recording = {"points4": "points4_fixture", "valve": "valve_fixture", "cylinder_head": "cylinder_head_fixture"}
    return read_recording(FIXTURES / f"{recording[name]}.mcap").samples[1].images["left"]


@pytest.mark.parametrize("name", DESCRIPTOR_NAMES)
def test_descriptors_are_bitwise_stable_across_alignments(name):
    params = parse_params(default_params_dict())
    desc = params.descriptor(name)
    scene = {"points": "points4", "fourier": "valve"}.get(name, "cylinder_head")
    image = scene_image(scene)
    state = desc.reference(image)
    results = {desc.compute(copy, state).tobytes() for copy in misaligned_copies(image)}
    assert len(results) == 1


@pytest.mark.parametrize("scene_name", ["points4", "valve", "cylinder_head"])
def test_renders_are_bitwise_repeatable(scene_name):
    params = parse_params(default_params_dict())
    rig = StereoRig.from_config(params.camera)
    pose = displacement_to_pose([12, -7, 20, 1.0, -1.5, 2.0], 550.0) @ rig.camera_in_rig("left")
    renders = {build_scene(params.scene(scene_name)).render(rig.camera, pose).tobytes() for _ in range(3)}
    assert len(renders) == 1


HASH_SCRIPT = """
import hashlib, sys
sys.path.insert(0, {root!r})
sys.path.insert(0, {tests!r})
from test_determinism import scene_image
from conftest import default_params_dict
from pipeline.config import parse_params
from pipeline.descriptors import DESCRIPTOR_NAMES
params = parse_params(default_params_dict())
for name in DESCRIPTOR_NAMES:
    desc = params.descriptor(name)
    for scene in ("points4", "valve", "cylinder_head"):
        image = scene_image(scene)
        try:
            state = desc.reference(image)
            print(name, scene, hashlib.md5(desc.compute(image, state).tobytes()).hexdigest())
        except Exception as err:
            print(name, scene, type(err).__name__)
"""


def test_descriptors_are_bitwise_stable_across_processes():
    """The same image gives the same bytes in separate runs (cv2.magnitude did not)."""
    import subprocess
    import sys

    script = HASH_SCRIPT.format(root=str(ROOT), tests=str(ROOT / "tests"))
    outputs = {
        subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
        for _ in range(4)
    }
    assert len(outputs) == 1, outputs
