import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.geometry import (
    Pose, displacement_to_pose, move_between, pose_to_displacement, random_displacements, servo_move,
)

RNG = np.random.default_rng(0)


def random_pose() -> Pose:
    return Pose(Rotation.random(random_state=RNG), RNG.uniform(-500, 500, 3))


def test_compose_with_inverse_is_identity():
    for _ in range(20):
        a = random_pose()
        np.testing.assert_allclose((a @ a.inverse()).as_matrix(), np.eye(4), atol=1e-9)
        np.testing.assert_allclose((a.inverse() @ a).as_matrix(), np.eye(4), atol=1e-9)


def test_compose_matches_matrix_product():
    a, b, c = random_pose(), random_pose(), random_pose()
    np.testing.assert_allclose((a @ b).as_matrix(), a.as_matrix() @ b.as_matrix(), atol=1e-9)
    np.testing.assert_allclose(((a @ b) @ c).as_matrix(), (a @ (b @ c)).as_matrix(), atol=1e-9)
    pts = RNG.uniform(-100, 100, (5, 3))
    np.testing.assert_allclose((a @ b).apply(pts), a.apply(b.apply(pts)), atol=1e-9)


def test_displacement_round_trip():
    for d in random_displacements(RNG, 50, 150.0, 30.0):
        back = pose_to_displacement(displacement_to_pose(d, 550.0), 550.0)
        np.testing.assert_allclose(back, d, atol=1e-9)


def test_rotation_turns_about_the_centre():
    centre = np.array([0.0, 0.0, 550.0])
    pose = displacement_to_pose([0, 0, 0, 10.0, -7.0, 25.0], 550.0)
    # The centre of rotation, a point of the reference frame, stays where it was.
    np.testing.assert_allclose(pose.apply(centre), centre, atol=1e-9)
    # ... and the rig, 550 mm behind it, swings on a sphere around it.
    assert np.linalg.norm(pose.translation_mm - centre) == pytest.approx(550.0)
    assert np.linalg.norm(pose.translation_mm) > 50.0


def test_euler_order_is_x_then_y_then_z():
    pose = displacement_to_pose([0, 0, 0, 90.0, 90.0, 0.0], 0.0)
    # Extrinsic x then y: R = Ry(90) @ Rx(90), so the x axis goes to -z.
    expected = Rotation.from_euler("y", 90, degrees=True) * Rotation.from_euler("x", 90, degrees=True)
    np.testing.assert_allclose(pose.rotation.as_matrix(), expected.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(pose.rotation.apply([1, 0, 0]), [0, 0, -1], atol=1e-12)


def test_pure_translation_displacement():
    pose = displacement_to_pose([10, -20, 30, 0, 0, 0], 550.0)
    np.testing.assert_allclose(pose.translation_mm, [10, -20, 30])
    np.testing.assert_allclose(pose.rotation.as_matrix(), np.eye(3), atol=1e-15)


def test_move_between_reaches_the_target():
    a, b = random_pose(), random_pose()
    np.testing.assert_allclose((a @ move_between(a, b)).as_matrix(), b.as_matrix(), atol=1e-9)


def test_servo_move_with_exact_estimate_returns_to_reference():
    d = np.array([12.0, -30.0, 8.0, 2.0, -1.5, 3.0])
    here = displacement_to_pose(d, 750.0)
    after = here @ servo_move(d, 750.0, gain=1.0)
    np.testing.assert_allclose(after.as_matrix(), np.eye(4), atol=1e-9)
    half = here @ servo_move(d, 750.0, gain=0.5)
    np.testing.assert_allclose(pose_to_displacement(half, 750.0), d / 2, atol=1e-9)


def test_random_displacements_stay_in_range():
    d = random_displacements(np.random.default_rng(1), 1000, 50.0, 3.0)
    assert d.shape == (1000, 6)
    assert np.abs(d[:, :3]).max() <= 50.0 and np.abs(d[:, 3:]).max() <= 3.0
    assert np.abs(d[:, :3]).max() > 45.0  # fills the range
