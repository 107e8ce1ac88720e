"""The rendered scenes are 3-D: perspective, parallax and occlusion, not flat cut-outs."""

import cv2
import numpy as np
import pytest

from pipeline.camera import StereoRig
from pipeline.camera import CameraConfig
from pipeline.scenes.cylinder_head import CylinderHeadScene
from pipeline.scenes.valve import ValveScene
from pipeline.descriptors.fourier import FourierDescriptor
from pipeline.descriptors.moments import MomentsDescriptor
from pipeline.geometry import displacement_to_pose
from pipeline.render import plane_homography
from pipeline.scenes.cylinder_head import CylinderHead
from pipeline.scenes.valve import Valve

RIG = StereoRig.from_config(CameraConfig())
CAM = RIG.camera


def view(scene, displacement, camera="left"):
    pose = displacement_to_pose(displacement, 550.0) @ RIG.camera_in_rig(camera)
    return scene.render(CAM, pose), pose


def table_homography(pose_a, pose_b, depth_mm=550.0):
    """Image-to-image homography a → b induced by the plane z = depth (the table or the deck)."""
    ha = plane_homography(CAM, pose_a, [0, 0, depth_mm], [1, 0, 0], [0, 1, 0], 1.0)
    hb = plane_homography(CAM, pose_b, [0, 0, depth_mm], [1, 0, 0], [0, 1, 0], 1.0)
    return hb @ np.linalg.inv(ha)


def silhouette(img, level=130.0):
    return (img < level).astype(np.uint8)


def test_valve_silhouette_is_not_a_flat_cut_out():
    """A homography explains a flat object between two views; the valve's silhouette it does not."""
    valve = Valve.from_config(ValveScene(kind="valve"))
    flat = Valve.from_config(ValveScene(kind="valve", wheel_height_mm=1.0, pipe_height_mm=1.0,
                                        body_diameter_mm=1.0, scale=1.0))
    d = [0, 0, 0, 14.0, -12.0, 0]
    residual = {}
    for name, scene in (("valve", valve), ("flattened", flat)):
        ref, pose_ref = view(scene, np.zeros(6))
        cur, pose_cur = view(scene, d)
        H = table_homography(pose_ref, pose_cur, 550.0)
        predicted = cv2.warpPerspective(silhouette(ref), H, (128, 128), flags=cv2.INTER_NEAREST)
        residual[name] = int(np.logical_xor(predicted, silhouette(cur)).sum())
    assert residual["valve"] > 100  # pixels: the raised wheel moves against the pipes
    assert residual["valve"] > 4 * residual["flattened"]


def test_cylinder_head_has_parallax_between_depths():
    """Warping by the deck plane's homography explains the deck, not the raised ribs or the chambers."""
    relief = CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
    flat = CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head", rib_heights_mm=[0.01, 0.01, 0.01],
                                                      chamber_depth_mm=0.01))
    d = [0, 0, 0, 12.0, 10.0, 0]
    err = {}
    for name, scene in (("relief", relief), ("flat", flat)):
        ref, pose_ref = view(scene, np.zeros(6))
        cur, pose_cur = view(scene, d)
        H = table_homography(pose_ref, pose_cur, 550.0)
        predicted = cv2.warpPerspective(ref, H, (128, 128), flags=cv2.INTER_LINEAR)
        inner = (slice(20, 108), slice(20, 108))
        err[name] = float(np.abs(predicted - cur)[inner].mean())
    assert err["flat"] < 2.0  # grey levels: the deck warps onto itself
    assert err["relief"] > 2 * err["flat"]


def test_cylinder_head_fills_the_view():
    ch = CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
    for d in ([0] * 6, [25, -25, 25, 15, -15, 15], [-25, 25, -25, -15, 15, -15]):
        img, _ = view(ch, d)
        assert (np.abs(img - 25.0) < 1.0).mean() < 0.05  # little or no background


def test_texture_seed_makes_a_new_part():
    a, _ = view(CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head", texture_seed=1)), np.zeros(6))
    b, _ = view(CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head", texture_seed=2)), np.zeros(6))
    assert np.abs(a - b).mean() > 5.0


@pytest.mark.parametrize("axis,sign", [(0, 1), (0, -1), (1, 1), (1, -1)])
def test_camera_translation_moves_the_centroid_the_other_way(axis, sign):
    """Moving the camera +x (right) moves the scene left in the image, by f·t/Z."""
    valve = Valve.from_config(ValveScene(kind="valve"))
    fd, md = FourierDescriptor(), MomentsDescriptor()  # upsample 2, noise floor 3: the defaults
    ref, _ = view(valve, np.zeros(6))
    d = np.zeros(6)
    d[axis] = 10.0 * sign
    cur, _ = view(valve, d)
    ref8, cur8 = np.rint(ref).astype(np.uint8), np.rint(cur).astype(np.uint8)
    # D0 of the contour and the gradient centroid both move by about -f·t/Z ≈ 2.3–2.7 px
    d0 = fd.compute(cur8, {})[32 + axis] - fd.compute(ref8, {})[32 + axis]
    dc = md.compute(cur8, {})[axis] - md.compute(ref8, {})[axis]
    for moved in (d0, dc):
        assert -sign * moved == pytest.approx(150.0 * 10.0 / 500.0, rel=0.25)
    ch = CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
    r, _ = view(ch, np.zeros(6))
    c, _ = view(ch, d)
    moved = md.compute(np.rint(c).astype(np.uint8), {})[axis] - md.compute(np.rint(r).astype(np.uint8), {})[axis]
    assert -sign * moved > 0.2  # a view-filling texture moves its gradient centroid less


def test_valve_body_covers_the_pipe_through_it():
    """The body sphere and the pipe share their centre: the body, which reaches nearer, is drawn over it.

    Seen on the pipe's axis 28 mm from the centre, on the side of the camera (the raised hub
    shifts the other way), the sphere (radius 35 mm) is above the pipe (radius 18 mm).
    """
    cfg = ValveScene(kind="valve")
    valve = Valve.from_config(cfg)
    rng = np.random.default_rng(5)
    for d in [np.zeros(6), *rng.uniform(-1, 1, (20, 6)) * [10, 10, 10, 5, 5, 5]]:
        for camera, side in (("left", -1.0), ("right", 1.0)):
            img, pose = view(valve, d, camera)
            on_axis = np.array([[28.0 * side, 0.0, cfg.distance_mm - cfg.pipe_height_mm]])
            u, v = np.round(CAM.project(pose.inverse().apply(on_axis))[0]).astype(int)
            assert img[v, u] == pytest.approx(cfg.object_grey), (d, camera)  # not the pipe's object_grey + 8
    # ... and not by chance of rounding: a pose a nanometre away renders the same
    img, _ = view(valve, [3, -2, 1, 2.0, -1.0, 4.0])
    img2, _ = view(valve, [3 + 1e-6, -2, 1, 2.0, -1.0, 4.0])
    assert np.abs(img - img2).max() < 1e-3
