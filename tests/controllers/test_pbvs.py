import numpy as np
import pytest
from controllers_helpers import CENTER_MM, noise_free_robot, place, points4_scene, rig, servo

from pipeline.camera import PinholeCamera, StereoRig
from pipeline.controllers.pbvs import PointPBVS
from pipeline.errors import ControllerError
from pipeline.geometry import displacement_to_pose, pose_to_displacement
from pipeline.robots import StereoFrame

SCENE = points4_scene()
POINTS = SCENE.keypoints_mm()


@pytest.fixture(scope="module")
def reference():
    the_rig = rig()
    return the_rig, noise_free_robot(SCENE, the_rig).capture().images


def exact_points(the_rig: StereoRig, d) -> dict[str, np.ndarray]:
    obj_rig = displacement_to_pose(d, CENTER_MM)
    return {
        c: the_rig.camera.project((obj_rig @ the_rig.camera_in_rig(c)).inverse().apply(POINTS))
        for c in ("left", "right")
    }


@pytest.mark.parametrize("cameras", [("left",), ("left", "right")])
def test_pbvs_estimates_a_known_displacement(reference, cameras):
    the_rig, images = reference
    pbvs = PointPBVS(images, the_rig, POINTS, CENTER_MM, cameras=cameras)
    d = np.array([40.0, -30.0, 45.0, 2.5, -2.0, 2.8])
    robot = noise_free_robot(SCENE, the_rig)
    place(robot, d)
    m = pbvs.measure(robot.capture())
    command = pbvs.command(m)
    assert command.kind == "displacement"
    # exact projections give the displacement exactly
    _, exact = pbvs.displacement_from_points(exact_points(the_rig, d))
    _, reference_exact = pbvs.displacement_from_points(exact_points(the_rig, np.zeros(6)))
    np.testing.assert_allclose(pose_to_displacement(reference_exact.inverse() @ exact, CENTER_MM), d, atol=1e-6)
    # rendered dots have centroid errors of ~0.01 px, which weigh most on depth (45 mm changes
    # the pattern's scale by 6 %, 0.6 px) and, in mono, on rx, ry (a turn about the square's
    # centre moves only the back dot, by 0.03 px per 0.1°): within 1 mm and 0.25° of a
    # 45 mm, 2.8° displacement
    np.testing.assert_allclose(command.vector[:3], d[:3], atol=1.0)
    np.testing.assert_allclose(command.vector[3:], d[3:], atol=0.25)
    assert m.image_error_name == "image_error_px" and m.image_error > 5.0
    # the reference image itself is zero displacement, exactly
    at_ref = pbvs.measure(StereoFrame(images=images, stamp_ns=0))
    np.testing.assert_allclose(at_ref.feature_error, np.zeros(6), atol=1e-9)


def test_reference_relative_error_cancels_a_systematic_pnp_error():
    # Render with the true camera, estimate with a miscalibrated one (principal point 2 px off,
    # focal length 1 % long): each absolute PnP pose is millimetres off, the same way at
    # nearby poses, so the pose relative to the reference image's is nearly exact.
    true_rig = rig()
    images = noise_free_robot(SCENE, true_rig).capture().images
    c = true_rig.camera
    wrong = StereoRig(
        PinholeCamera(c.width_px, c.height_px, 1.01 * c.fx_px, 1.01 * c.fy_px, c.cx_px + 2.0, c.cy_px - 1.5),
        true_rig.baseline_mm,
    )
    pbvs = PointPBVS(images, wrong, POINTS, CENTER_MM)
    reference_error = pose_to_displacement(pbvs.reference_pose, CENTER_MM)
    assert np.abs(reference_error[:3]).max() > 5.0  # mm: the absolute PnP pose is far off
    d = np.array([4.0, -3.0, 5.0, 0.3, -0.2, 0.25])
    estimate, _ = pbvs.displacement_from_points(exact_points(true_rig, d))
    np.testing.assert_allclose(estimate, d, atol=0.05 * np.abs(d).max())


def test_pbvs_servo_reaches_the_reference(reference):
    the_rig, images = reference
    robot = noise_free_robot(SCENE, the_rig)
    place(robot, [-35.0, 40.0, -45.0, -2.8, 2.2, -2.5])
    seen = servo(robot, PointPBVS(images, the_rig, POINTS, CENTER_MM, cameras=("left", "right")), 4)
    assert np.abs(seen[-1][:3]).max() < 0.05 and np.abs(seen[-1][3:]).max() < 0.01, seen[-1]
    assert np.abs(seen[1][:3]).max() < 1.0  # one move does most of it: the estimate is a pose


def test_pbvs_bad_inputs(reference):
    the_rig, images = reference
    with pytest.raises(ControllerError, match="rotation_center_mm"):
        PointPBVS(images, the_rig, POINTS, float("nan"))
    with pytest.raises(ControllerError, match="no image from camera 'right'"):
        PointPBVS({"left": images["left"]}, the_rig, POINTS, CENTER_MM, cameras=("left", "right"))
    pbvs = PointPBVS(images, the_rig, POINTS, CENTER_MM, cameras=("left", "right"))
    with pytest.raises(ControllerError, match="no image points for camera"):
        pbvs.displacement_from_points({"left": exact_points(the_rig, np.zeros(6))["left"]})
    with pytest.raises(ControllerError, match="shape"):
        pbvs.measure(StereoFrame(images={"left": images["left"], "right": images["right"][:10]}, stamp_ns=0))
