import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from pipeline.controllers.twist import (
    screw_deg_to_rad,
    screw_rad_to_deg,
    screw_to_move,
    skew,
    velocity_twist_matrix,
)
from pipeline.errors import ControllerError
from pipeline.geometry import Pose

RNG = np.random.default_rng(7)


def twist_matrix(screw: np.ndarray) -> np.ndarray:
    m = np.zeros((4, 4))
    m[:3, :3] = skew(screw[3:])
    m[:3, 3] = screw[:3]
    return m


@pytest.mark.parametrize("angle_rad", [0.0, 1e-7, 1e-5, 1e-3, 0.05, 0.5, 2.5])
def test_screw_to_move_is_the_se3_exponential(angle_rad):
    for _ in range(5):
        axis = RNG.normal(size=3)
        screw = np.concatenate([RNG.normal(0, 30.0, 3), angle_rad * axis / np.linalg.norm(axis)])
        np.testing.assert_allclose(screw_to_move(screw).as_matrix(), expm(twist_matrix(screw)), atol=1e-10)


def test_velocity_twist_matrix_carries_a_motion_between_frames():
    # The motion exp(ξ_b) of a body expressed in frame b is exp(ᵃVᵦ ξ_b) expressed in frame a.
    for _ in range(5):
        a_b = Pose(Rotation.random(random_state=RNG), RNG.uniform(-200, 200, 3))
        screw_b = np.concatenate([RNG.normal(0, 5.0, 3), RNG.normal(0, 0.05, 3)])
        conjugated = a_b @ screw_to_move(screw_b) @ a_b.inverse()
        np.testing.assert_allclose(
            screw_to_move(velocity_twist_matrix(a_b) @ screw_b).as_matrix(), conjugated.as_matrix(), atol=1e-9
        )


def test_velocity_twist_matrix_of_a_translated_camera():
    # A camera 50 mm to the left of the rig origin (T_cam_rig = +50 mm in x): a rig rotation
    # about its y axis moves the camera along z: ω × r = (0, 0.01, 0) × (-50, 0, 0) = (0, 0, 0.5).
    v = velocity_twist_matrix(Pose.from_translation([50.0, 0.0, 0.0]))
    np.testing.assert_allclose(v @ [0, 0, 0, 0, 0.01, 0], [0, 0, 0.5, 0, 0.01, 0])


def test_unit_conversions_and_bad_screws():
    s = np.array([1.0, 2.0, 3.0, 90.0, -180.0, 45.0])
    np.testing.assert_allclose(screw_rad_to_deg(screw_deg_to_rad(s)), s)
    np.testing.assert_allclose(screw_deg_to_rad(s)[3:], [np.pi / 2, -np.pi, np.pi / 4])
    with pytest.raises(ControllerError, match="6 finite"):
        screw_to_move([1.0, 2.0, 3.0])
    with pytest.raises(ControllerError, match="6 finite"):
        screw_to_move([np.nan, 0, 0, 0, 0, 0])
