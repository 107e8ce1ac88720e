"""The rendered scenes are 3-D: perspective, parallax and occlusion, not flat cut-outs."""

import cv2
import numpy as np
import pytest

from pipeline.camera import CameraConfig, StereoRig
from pipeline.descriptors.fourier import FourierDescriptor
from pipeline.descriptors.moments import MomentsDescriptor
from pipeline.geometry import displacement_to_pose
from pipeline.render import plane_homography
from pipeline.scenes.cylinder_head import CylinderHead, CylinderHeadScene
from pipeline.scenes.valve import Valve, ValveScene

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
    flat = Valve.from_config(
        ValveScene(kind="valve", wheel_height_mm=1.0, pipe_height_mm=1.0, body_diameter_mm=1.0, scale=1.0)
    )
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


def test_valve_finer_coverage_is_closer_to_the_continuous_image_and_smoother_in_the_pose():
    """coverage_supersample: 4 draws edges in quarter-pixel steps, so a sub-pixel
    move leaves the image unchanged or jumps it; a finer grid is nearer the image of 32 × 32
    samples a pixel (the continuous coverage to 1/1024 of a pixel) and changes with the pose in
    smaller steps."""
    scenes = {k: Valve.from_config(ValveScene(kind="valve", coverage_supersample=k)) for k in (4, 16, 32)}
    assert Valve.from_config(ValveScene(kind="valve")).supersample == 16  # the default
    steps = [np.array([0.0, t, 0, 0, 0, 0]) for t in np.linspace(0.0, 0.2, 21)]  # 0.01 mm apart
    images = {k: np.stack([view(sc, d)[0] for d in steps]) for k, sc in scenes.items()}
    error = {k: float(np.abs(images[k] - images[32]).mean()) for k in (4, 16)}
    assert error[16] < 0.5 * error[4]
    # roughness along the sweep: the image's second difference, over its first
    rough = {
        k: float(np.abs(np.diff(images[k], 2, axis=0)).sum() / np.abs(np.diff(images[k], 1, axis=0)).sum())
        for k in (4, 16)
    }
    assert rough[16] < rough[4]


def test_cylinder_head_has_parallax_between_depths():
    """Warping by the deck plane's homography explains the deck, not the raised ribs or the chambers."""
    relief = CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
    flat = CylinderHead.from_config(
        CylinderHeadScene(kind="cylinder_head", rib_heights_mm=[0.01, 0.01, 0.01], chamber_depth_mm=0.01)
    )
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
    fd, md = FourierDescriptor(), MomentsDescriptor()  # iso-line contour, noise floor 3: the defaults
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


# --------------------------------------------------------------------------- depth maps


def _pixel(point_ref, pose):
    """The pixel (u, v) nearest the projection of a reference-frame point, and its depth (mm)."""
    p = pose.inverse().apply(np.atleast_2d(point_ref))
    u, v = CAM.project(p)[0]
    return int(round(u)), int(round(v)), float(p[0, 2])


def _back_project(depth, pose):
    """Reference-frame points (H, W, 3) of a depth map's pixels."""
    from pipeline.render import pixel_rays

    return pose.translation_mm + (pixel_rays(CAM) * depth[..., None].astype(np.float64)) @ pose.rotation_matrix.T


def test_points4_depth_is_each_dots_distance_and_inf_around_them():
    from pipeline.scenes.points4 import Points4, Points4Scene

    scene = Points4.from_config(Points4Scene(kind="points4"))
    pose = RIG.camera_in_rig("left")
    depth = scene.depth_mm(CAM, pose)
    assert depth.dtype == np.float32 and depth.shape == CAM.shape
    for point in scene.points_mm:
        u, v, z = _pixel(point, pose)
        assert depth[v, u] == pytest.approx(z)
    assert sorted(np.unique(depth[np.isfinite(depth)]).tolist()) == [750.0, 850.0]  # dot 0 is 100 mm back
    assert np.isinf(depth).mean() > 0.99  # the background is at infinity
    img = scene.render(CAM, pose)
    assert np.all(img[np.isfinite(depth)] > 125)  # a pixel with a depth shows a dot (covered ≥ ½)


def test_valve_table_is_a_plane_at_its_distance_at_any_pose():
    valve = Valve.from_config(ValveScene(kind="valve"))
    ref = RIG.camera_in_rig("left")
    depth = valve.depth_mm(CAM, ref)
    table = ~valve.object_mask(CAM, ref)
    assert table.mean() > 0.8 and np.all(depth[table] == pytest.approx(550.0))  # facing the table, 550 mm above
    d = [12.0, -8.0, 20.0, 9.0, -11.0, 6.0]
    _img, pose = view(valve, d)
    depth = valve.depth_mm(CAM, pose)
    table = ~valve.object_mask(CAM, pose)
    points = _back_project(depth, pose)
    assert np.abs(points[table][:, 2] - 550.0).max() < 1e-3  # every table pixel back-projects onto z = 550
    assert depth[table].min() < 530.0 < 570.0 < depth[table].max()  # tilted: the depth varies over the view


def test_valve_depth_table_versus_body_and_wheel():
    cfg = ValveScene(kind="valve")
    valve = Valve.from_config(cfg)
    img, pose = view(valve, np.zeros(6))
    depth = valve.depth_mm(CAM, pose)
    hub_top = cfg.distance_mm - (cfg.wheel_height_mm + 6.0)  # the hub's top face, 6 mm above the wheel
    u, v, _ = _pixel([0.0, 0.0, hub_top], pose)
    assert depth[v, u] == pytest.approx(hub_top, abs=0.5)
    # the body sphere 28 mm off-centre across the pipes (the drain plug side is +y): its surface
    # is 21 mm above the pipe axis there; the hull of its points is within 1.5 mm of the sphere
    body_r, pipe_h = cfg.body_diameter_mm / 2, cfg.pipe_height_mm
    on_body = [0.0, -28.0, cfg.distance_mm - pipe_h - np.sqrt(body_r**2 - 28.0**2)]
    u, v, z = _pixel(on_body, pose)
    assert depth[v, u] == pytest.approx(z, abs=1.5)
    u, v, _ = _pixel([0.0, -200.0, cfg.distance_mm], pose)
    assert depth[v, u] == pytest.approx(cfg.distance_mm)  # the table beside the valve
    # the depth map and the image agree on what is valve: they differ only on partly covered edge pixels
    mask = valve.object_mask(CAM, pose)
    dark = img < (cfg.object_grey + cfg.table_grey) / 2
    assert mask.sum() > 1000 and (mask ^ dark).sum() < 0.06 * mask.sum()
    edge = (img > cfg.object_grey + 30) & (img < 0.9 * cfg.table_grey)
    assert np.all(edge[mask ^ dark])


def test_cylinder_head_depth_deck_chamber_floor_and_rib_tops():
    cfg = CylinderHeadScene(kind="cylinder_head")
    ch = CylinderHead.from_config(cfg)
    _, pose = view(ch, np.zeros(6))
    depth = ch.depth_mm(CAM, pose)
    d = cfg.distance_mm
    cases = [
        ((-50.0, 100.0), d),  # the deck between a chamber and the rib beside it
        ((-50.0, -15.0), d + cfg.chamber_depth_mm),  # a chamber's floor
        ((0.0, 152.0), d - cfg.rib_heights_mm[0]),  # the long rib's top
        ((-231.0, 20.0), d - cfg.rib_heights_mm[1]),  # the short cross rib's
        ((-210.0, 105.0), d - cfg.rib_heights_mm[2]),
    ]  # a boss
    for (x, y), z in cases:
        u, v, _ = _pixel([x, y, z], pose)
        assert depth[v, u] == pytest.approx(z, abs=1e-3), (x, y, z)
    assert np.isfinite(depth).all()  # the part fills the view
    assert set(np.unique(np.round(depth)).tolist()) >= {510.0, 522.0, 534.0, 550.0, 572.0}


def test_depth_keeps_the_occlusion_order():
    """A pixel whose ray passes a nearer surface on its way to a farther one has the nearer depth."""
    cfg = CylinderHeadScene(kind="cylinder_head")
    ch = CylinderHead.from_config(cfg)
    _, pose = view(ch, [0, 0, 0, 12.0, -10.0, 0])
    c = pose.translation_mm
    centre = np.array([-210.0, 105.0])  # the 40 mm boss (radius 19 mm): a point of its top near the far rim
    away = (centre - c[:2]) / np.linalg.norm(centre - c[:2])
    boss = np.array([*(centre + 15.0 * away), cfg.distance_mm - cfg.rib_heights_mm[2]])
    behind = c + (boss - c) * (cfg.distance_mm - c[2]) / (boss[2] - c[2])  # the deck point behind it
    assert np.linalg.norm(behind[:2] - centre) > 19.0 + 3.0  # outside the boss: on the deck
    u, v, z_boss = _pixel(boss, pose)
    assert _pixel(behind, pose)[:2] == (u, v)
    # (the pixel centre is within half a pixel of the point: the tilted top's depth varies by ~1 mm a pixel)
    assert ch.depth_mm(CAM, pose)[v, u] == pytest.approx(z_boss, abs=1.5)
    assert _pixel(behind, pose)[2] > z_boss + 30.0  # the deck point behind it is far deeper
    # the valve: the hand wheel's rim passes over the pipe, 100 mm below it
    vc = ValveScene(kind="valve")
    valve = Valve.from_config(vc)
    _, pose = view(valve, np.zeros(6))
    rim = [vc.wheel_diameter_mm / 2, 0.0, vc.distance_mm - vc.wheel_height_mm]
    u, v, z_rim = _pixel(rim, pose)
    assert valve.depth_mm(CAM, pose)[v, u] == pytest.approx(z_rim, abs=vc.wheel_rim_mm)
    # points4: seen along the line through dot 1 and dot 0 (100 mm behind it), dot 1 hides dot 0
    from pipeline.geometry import Pose
    from pipeline.scenes.points4 import Points4, Points4Scene

    dots = Points4.from_config(Points4Scene(kind="points4"))
    near, far = dots.points_mm[1], dots.points_mm[0]
    axis = (far - near) / np.linalg.norm(far - near)
    x = np.cross([0.0, 1.0, 0.0], axis)
    x /= np.linalg.norm(x)
    pose = Pose(np.stack([x, np.cross(axis, x), axis], axis=1), near - 400.0 * axis)
    depth = dots.depth_mm(CAM, pose)
    u, v, z = _pixel(near, pose)
    assert depth[v, u] == pytest.approx(z) and z == pytest.approx(400.0)


@pytest.mark.parametrize("scene_name", ["valve", "cylinder_head"])
def test_depth_predicts_where_each_pixel_moves(scene_name):
    """The reference image, carried through its depth map to another pose, is that pose's image.

    Each reference pixel is back-projected at its depth and projected into the other view; the
    other image sampled there matches the reference where the surface is seen in both views,
    far better than a single plane at 550 mm predicts it (the relief's parallax).
    """
    scene = (
        Valve.from_config(ValveScene(kind="valve"))
        if scene_name == "valve"
        else CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
    )
    ref, pose_ref = view(scene, np.zeros(6))
    cur, pose_cur = view(scene, [15.0, -10.0, 10.0, 10.0, 12.0, 4.0])
    depth = scene.depth_mm(CAM, pose_ref)
    depth_cur = scene.depth_mm(CAM, pose_cur)

    def carry(z):
        """The current image at each reference pixel's place in it, and that place's depth (mm)."""
        p = pose_cur.inverse().apply(_back_project(z, pose_ref).reshape(-1, 3))
        maps = CAM.project(p).reshape(*CAM.shape, 2).astype(np.float32)
        carried = cv2.remap(cur, maps[..., 0], maps[..., 1], cv2.INTER_LINEAR, borderValue=-1.0)
        there = cv2.remap(depth_cur, maps[..., 0], maps[..., 1], cv2.INTER_NEAREST, borderValue=np.inf)
        return carried, p[:, 2].reshape(CAM.shape), there

    carried, z_there, depth_there = carry(depth)
    # seen in both views: in the image, and not hidden there by a nearer surface
    seen = (carried >= 0) & (np.abs(z_there - depth_there) < 2.0)
    assert seen.mean() > 0.7
    plane, _, _ = carry(np.full(CAM.shape, 550.0, np.float32))
    err_depth, err_plane = np.abs(carried - ref)[seen], np.abs(plane - ref)[seen & (plane >= 0)]
    assert np.median(err_depth) < 1.0  # grey levels
    assert np.mean(err_depth) < 0.5 * np.mean(err_plane), (np.mean(err_depth), np.mean(err_plane))
