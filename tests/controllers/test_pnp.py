import numpy as np
import pytest
from controllers_helpers import points4_scene, rig

from pipeline.controllers.pnp import camera_pose_from_points, rig_pose_from_points
from pipeline.errors import ControllerError, DescriptorError
from pipeline.geometry import Pose, displacement_to_pose

POINTS = points4_scene().keypoints_mm()
RIG = rig()
K = RIG.camera.intrinsic_matrix()


def projections(obj_rig: Pose, camera: str) -> np.ndarray:
    cam_obj = (obj_rig @ RIG.camera_in_rig(camera)).inverse()
    return RIG.camera.project(cam_obj.apply(POINTS))


@pytest.mark.parametrize("d", [[0, 0, 0, 0, 0, 0], [40, -30, 45, 2.5, -2.0, 2.8], [-120, 80, -60, -8, 6, 9]])
def test_pnp_recovers_a_known_pose_from_exact_projections(d):
    obj_rig = displacement_to_pose(d, 750.0)
    cam_obj = (obj_rig @ RIG.camera_in_rig("left")).inverse()
    found = camera_pose_from_points(POINTS, projections(obj_rig, "left"), K)
    np.testing.assert_allclose(found.translation_mm, cam_obj.translation_mm, atol=1e-6)
    assert (found.rotation.inv() * cam_obj.rotation).magnitude() < 1e-9
    mono = rig_pose_from_points(POINTS, {"left": projections(obj_rig, "left")}, K, {"left": RIG.camera_in_rig("left")})
    np.testing.assert_allclose(mono.as_matrix(), obj_rig.as_matrix(), atol=1e-6)


def test_joint_stereo_fit_recovers_the_rig_pose_and_beats_one_camera_under_noise():
    obj_rig = displacement_to_pose([25, 10, -30, 1.0, -2.0, 1.5], 750.0)
    cams = {c: RIG.camera_in_rig(c) for c in ("left", "right")}
    exact = {c: projections(obj_rig, c) for c in cams}
    found = rig_pose_from_points(POINTS, exact, K, cams)
    np.testing.assert_allclose(found.as_matrix(), obj_rig.as_matrix(), atol=1e-6)
    rng = np.random.default_rng(5)
    mono_err, stereo_err = [], []
    for _ in range(40):
        noisy = {c: exact[c] + rng.normal(0, 0.05, exact[c].shape) for c in cams}
        mono_err.append(
            rig_pose_from_points(POINTS, {"left": noisy["left"]}, K, cams).translation_mm - obj_rig.translation_mm
        )
        stereo_err.append(rig_pose_from_points(POINTS, noisy, K, cams).translation_mm - obj_rig.translation_mm)
    # twice the views: the joint fit's translation scatter is clearly the smaller
    assert np.sqrt(np.mean(np.square(stereo_err))) < 0.85 * np.sqrt(np.mean(np.square(mono_err)))


def test_pnp_bad_inputs():
    with pytest.raises(ControllerError, match="same number"):
        camera_pose_from_points(POINTS, np.zeros((3, 2)), K)
    with pytest.raises(DescriptorError, match="not finite"):
        camera_pose_from_points(POINTS, np.full((4, 2), np.nan), K)
    with pytest.raises(ControllerError, match="poses in the rig"):
        rig_pose_from_points(POINTS, {"left": np.zeros((4, 2))}, K, {})
    good = projections(Pose.identity(), "left")
    with pytest.raises(ControllerError, match="image points for 4"):
        rig_pose_from_points(
            POINTS, {"left": good, "right": good[:3]}, K, {c: RIG.camera_in_rig(c) for c in ("left", "right")}
        )
