from dataclasses import replace

import numpy as np
import pytest
from controllers_helpers import noise_free_robot, place, points4_scene, rig, servo

from pipeline.controllers.ibvs import PointIBVS
from pipeline.controllers.interaction import normalised_coordinates
from pipeline.errors import ControllerError, DescriptorError
from pipeline.robots import StereoFrame

SCENE = points4_scene()


@pytest.fixture(scope="module")
def reference():
    the_rig = rig()
    return the_rig, noise_free_robot(SCENE, the_rig).capture().images


def test_small_displacement_gives_the_opposite_velocity(reference):
    # To first order, one IBVS step from a small displacement d is the screw of the move back.
    # (A Tx/Ry or Ty/Rx mix would not do: with one point 100 mm off the plane of the other three,
    # those combinations move the image by hundredths of a pixel, and second-order terms
    # dominate; the servo test below covers them.)
    the_rig, images = reference
    robot = noise_free_robot(SCENE, the_rig)
    d = np.array([0.0, 0.0, 3.0, 0.0, 0.0, 0.2])  # mm, deg: about the optical axis
    place(robot, d)
    ibvs = PointIBVS(images, the_rig, SCENE.keypoints_mm())
    frame = robot.capture()
    # the law on the exact projections: 3 mm in depth moves the dots by only 0.04 px, so the
    # renderer's centroid errors (~0.01 px) would dominate
    k = the_rig.camera.intrinsic_matrix()
    exact = normalised_coordinates(frame.keypoints_px["left"], k) - normalised_coordinates(
        noise_free_robot(SCENE, the_rig).capture().keypoints_px["left"], k
    )
    command = ibvs.command(replace(ibvs.measure(frame), feature_error=exact.ravel()))
    assert command.kind == "velocity"
    np.testing.assert_allclose(command.vector, -d, atol=0.01 * np.abs(d).max())
    # and on the detected dots, a few percent off
    np.testing.assert_allclose(ibvs.command(ibvs.measure(frame)).vector, -d, atol=0.05 * np.abs(d).max())


def test_one_move_cuts_the_image_error_tenfold(reference):
    the_rig, images = reference
    robot = noise_free_robot(SCENE, the_rig)
    place(robot, [1.5, -1.0, 2.0, 0.1, -0.08, 0.12])
    ibvs = PointIBVS(images, the_rig, SCENE.keypoints_mm())
    before = ibvs.measure(robot.capture())
    robot.move_relative(ibvs.command(before).move(1.0, 750.0))
    assert ibvs.measure(robot.capture()).image_error < 0.1 * before.image_error


@pytest.mark.parametrize(
    "interaction, depth", [("desired", "pnp"), ("current", "pnp"), ("mean", "pnp"), ("current", "triangulation")]
)
def test_ibvs_drives_a_known_displacement_to_zero_in_a_few_moves(reference, interaction, depth):
    the_rig, images = reference
    robot = noise_free_robot(SCENE, the_rig)
    place(robot, [30.0, -25.0, 40.0, 2.0, -2.5, 1.5])
    ibvs = PointIBVS(images, the_rig, SCENE.keypoints_mm(), interaction=interaction, current_depth=depth)
    seen = servo(robot, ibvs, 5)
    assert np.abs(seen[-1][:3]).max() < 0.05, seen[-1]  # mm, from ~50 mm
    assert np.abs(seen[-1][3:]).max() < 0.01, seen[-1]  # deg, from ~3°
    assert ibvs.measure(robot.capture()).image_error < 0.01  # px


def test_stereo_stacking_equals_mono_at_zero_baseline():
    the_rig = rig(baseline_mm=0.0)
    robot = noise_free_robot(SCENE, the_rig)
    images = robot.capture().images
    place(robot, [10.0, 5.0, -20.0, 1.0, 0.5, -1.0])
    frame = robot.capture()
    mono = PointIBVS(images, the_rig, SCENE.keypoints_mm(), cameras=("left",))
    stereo = PointIBVS(images, the_rig, SCENE.keypoints_mm(), cameras=("left", "right"))
    m_mono, m_stereo = mono.measure(frame), stereo.measure(frame)
    assert m_stereo.feature_error.shape == (16,)
    np.testing.assert_allclose(m_stereo.feature_error, np.tile(m_mono.feature_error, 2))
    np.testing.assert_allclose(stereo.command(m_stereo).vector, mono.command(m_mono).vector, atol=1e-9)


def test_stereo_ibvs_maps_each_camera_to_the_rig(reference):
    # With the 100 mm baseline each camera's rows go through its own twist transformation;
    # a wrong mapping would leave an error after a few moves.
    the_rig, images = reference
    robot = noise_free_robot(SCENE, the_rig)
    place(robot, [-20.0, 30.0, 25.0, -2.0, 1.5, 2.5])
    seen = servo(robot, PointIBVS(images, the_rig, SCENE.keypoints_mm(), cameras=("left", "right")), 5)
    assert np.abs(seen[-1][:3]).max() < 0.05 and np.abs(seen[-1][3:]).max() < 0.01, seen[-1]


def test_measurement_reports_pixel_errors(reference):
    the_rig, images = reference
    ibvs = PointIBVS(images, the_rig, SCENE.keypoints_mm())
    at_reference = ibvs.measure(StereoFrame(images=images, stamp_ns=0))
    assert at_reference.image_error == 0.0 and at_reference.mean_offset == 0.0
    assert at_reference.image_error_name == "image_error_px"
    np.testing.assert_array_equal(ibvs.command(at_reference).vector, np.zeros(6))
    shifted = np.roll(images["left"], 3, axis=1)  # every dot 3 px to the right
    m = ibvs.measure(StereoFrame(images={"left": shifted}, stamp_ns=0))
    assert m.image_error == pytest.approx(3.0, abs=1e-6)
    assert m.mean_offset == pytest.approx(1.5, abs=1e-6)  # mean of (+3, 0) offsets
    np.testing.assert_allclose(m.feature_error[0::2], 3.0 / 150.0, atol=1e-9)  # normalised x


def test_bad_inputs_are_clear_errors(reference):
    the_rig, images = reference
    pts = SCENE.keypoints_mm()
    with pytest.raises(ControllerError, match="shape"):
        PointIBVS({"left": images["left"][:64]}, the_rig, pts)
    with pytest.raises(ControllerError, match="no image from camera 'right'"):
        PointIBVS({"left": images["left"]}, the_rig, pts, cameras=("left", "right"))
    with pytest.raises(ControllerError, match="cameras"):
        PointIBVS(images, the_rig, pts, cameras=("centre",))
    with pytest.raises(ControllerError, match="interaction"):
        PointIBVS(images, the_rig, pts, interaction="average")
    with pytest.raises(ControllerError, match="3-D points"):
        PointIBVS(images, the_rig, pts[:, :2])
    with pytest.raises(ControllerError, match="do not match"):
        PointIBVS(images, the_rig, pts + [60.0, 0.0, 0.0])  # a layout that is not the scene's
    ibvs = PointIBVS(images, the_rig, pts)
    with pytest.raises(ControllerError, match="shape"):
        ibvs.measure(StereoFrame(images={"left": images["left"][:, :100]}, stamp_ns=0))
    m = ibvs.measure(StereoFrame(images=images, stamp_ns=0))
    stereo = PointIBVS(images, the_rig, pts, cameras=("left", "right"))
    with pytest.raises(ControllerError, match="8 entries"):
        stereo.command(m)


def test_a_lost_point_is_a_descriptor_error(reference):
    the_rig, images = reference
    ibvs = PointIBVS(images, the_rig, SCENE.keypoints_mm())
    blank = np.full_like(images["left"], 30)
    with pytest.raises(DescriptorError):
        ibvs.measure(StereoFrame(images={"left": blank}, stamp_ns=0))


def test_ibvs_on_the_correlation_windows_converges_on_the_cylinder_head():
    """``points: correlation``: the four windows table 4's network matches, their depths the
    scene's at the reference; from a few mm and tenths of a degree the law brings a noise-free
    robot back to well within the pixel's worth of pose."""
    from pipeline.camera import CameraConfig, SensorModel, StereoRig
    from pipeline.controllers.window_features import WindowTracker, window_depths_mm
    from pipeline.descriptors.correlation import CorrelationDescriptor
    from pipeline.geometry import pose_to_displacement
    from pipeline.robots.sim import SimRobot
    from pipeline.scenes.cylinder_head import CylinderHead, CylinderHeadScene
    from pipeline.servo.loop import place_robot

    scene = CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
    the_rig = StereoRig.from_config(CameraConfig())
    images = SimRobot(scene, the_rig, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0).capture().images
    descriptor = CorrelationDescriptor()
    windows = {}
    for c in ("left", "right"):
        state = descriptor.reference(images[c])
        values = descriptor.compute(images[c], state)
        depth = scene.depth_mm(the_rig.camera, the_rig.camera_in_rig(c))
        windows[c] = (WindowTracker(c, state, values, descriptor), window_depths_mm(depth, values.reshape(-1, 2), c))
    ibvs = PointIBVS(images, the_rig, None, ("left", "right"), windows=windows)
    robot = SimRobot(scene, the_rig, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0)
    place_robot(robot, np.array([2.0, -1.5, 1.5, 0.4, -0.3, 0.5]), 550.0)
    for _ in range(8):
        m = ibvs.measure(robot.capture())
        robot.move_relative(ibvs.command(m).move(1.0, 550.0))
    final = pose_to_displacement(robot.true_pose, 550.0)
    assert np.abs(final[:3]).max() < 0.1 and np.abs(final[3:]).max() < 0.05, final
    with pytest.raises(ControllerError, match="interaction must be 'desired'"):
        PointIBVS(images, the_rig, None, ("left", "right"), interaction="current", windows=windows)
