import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pipeline.geometry import (
    Pose,
    displacement_to_pose,
    euler_deg_from_rotation_matrix,
    move_between,
    pose_to_displacement,
    random_displacements,
    rotation_matrix_from_euler_deg,
    servo_move,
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


# -- the hand-written Euler conversions and matrix poses against scipy ----------------------------


def euler_angles_deg(n: int, rng: np.random.Generator) -> np.ndarray:
    """Random (rx, ry, rz) over the whole range, and near and at gimbal lock (ry = ±90°)."""
    anywhere = rng.uniform([-180, -90, -180], [180, 90, 180], (n, 3))
    near_lock = anywhere.copy()
    near_lock[:, 1] = rng.choice([-90.0, 90.0], n) + rng.choice([-1, 1], n) * 10.0 ** rng.uniform(-9, -1, n)
    at_lock = anywhere[: n // 4].copy()
    at_lock[:, 1] = rng.choice([-90.0, 90.0], len(at_lock))
    small = rng.uniform(-15, 15, (n, 3))  # the servo's range
    return np.vstack([anywhere, near_lock, at_lock, small, np.zeros((1, 3))])


def test_euler_to_matrix_matches_scipy():
    angles = euler_angles_deg(2000, np.random.default_rng(10))
    want = Rotation.from_euler("xyz", angles, degrees=True).as_matrix()
    got = np.stack([rotation_matrix_from_euler_deg(a) for a in angles])
    np.testing.assert_allclose(got, want, atol=1e-15, rtol=0)
    assert np.allclose(displacement_to_pose(np.r_[0, 0, 0, angles[5]], 550.0).rotation_matrix, want[5], atol=1e-15)


def test_matrix_to_euler_matches_scipy():
    angles = euler_angles_deg(2000, np.random.default_rng(11))
    rot = Rotation.from_euler("xyz", angles, degrees=True)
    with pytest.warns(UserWarning, match="Gimbal lock"):  # scipy warns for the angles at the lock
        want = rot.as_euler("xyz", degrees=True)
    got = np.stack([euler_deg_from_rotation_matrix(m) for m in rot.as_matrix()])
    ry_from_lock_rad = np.radians(np.abs(90.0 - np.abs(angles[:, 1])))  # some are past ±90°
    off = ry_from_lock_rad > 2e-7  # outside scipy's gimbal-lock tolerance (1e-7 rad)
    locked = ry_from_lock_rad < 0.5e-7  # inside it
    assert off.sum() > 4000 and locked.sum() > 800

    def rebuilt(e):
        return Rotation.from_euler("xyz", e, degrees=True).as_matrix()

    # The same matrix, whatever the angles (at the lock, to within what setting rz = 0 drops) ...
    np.testing.assert_allclose(rebuilt(got[off]), rot[off].as_matrix(), atol=1e-13, rtol=0)
    np.testing.assert_allclose(rebuilt(got[locked]), rot[locked].as_matrix(), atol=2e-7, rtol=0)
    # ... and the same angles as scipy's: to 1e-9° where rx and rz are well defined, and at the
    # lock itself, where both set rz = 0 and put the turn in rx.
    d = (got - want + 180.0) % 360.0 - 180.0  # ±180° are the same angle
    assert np.abs(d[ry_from_lock_rad > 1e-4]).max() < 1e-9
    assert np.abs(got[locked, 2]).max() == 0.0 and np.abs(want[locked, 2]).max() == 0.0
    assert np.abs(d[locked]).max() < 1e-6
    # Near the lock rx and rz alone are ill-conditioned, but rx ∓ rz (the turn about the one axis) is not.
    sign = np.sign(angles[:, 1])

    def combined(e):
        return e[:, 0] - sign * e[:, 2]  # rx - rz at ry = +90°, rx + rz at ry = -90°

    dc = (combined(got) - combined(want) + 180.0) % 360.0 - 180.0
    assert np.abs(dc[ry_from_lock_rad < 1e-2]).max() < 1e-6


def test_pose_matches_scipy_rotations():
    rots = Rotation.random(50, random_state=3)
    ts = RNG.uniform(-500, 500, (50, 3))
    pts = RNG.uniform(-100, 100, (7, 3))
    for i in range(49):
        a, b = Pose(rots[i], ts[i]), Pose(rots[i + 1].as_matrix(), ts[i + 1])
        np.testing.assert_allclose((a @ b).rotation_matrix, (rots[i] * rots[i + 1]).as_matrix(), atol=1e-14)
        np.testing.assert_allclose((a @ b).translation_mm, rots[i].apply(ts[i + 1]) + ts[i], atol=1e-12)
        np.testing.assert_allclose(a.inverse().rotation_matrix, rots[i].inv().as_matrix(), atol=1e-15)
        np.testing.assert_allclose(a.apply(pts), rots[i].apply(pts) + ts[i], atol=1e-12)
        q = a.quaternion_xyzw()
        assert q[3] >= 0 and np.allclose(Rotation.from_quat(q).as_matrix(), rots[i].as_matrix(), atol=1e-14)
        assert a.angle_deg() == pytest.approx(np.degrees(rots[i].magnitude()), abs=1e-9)
        np.testing.assert_allclose(a.rotation.as_matrix(), rots[i].as_matrix(), atol=1e-15)


def test_pose_to_displacement_matches_scipy():
    for d in random_displacements(np.random.default_rng(12), 200, 25.0, 15.0):
        pose = displacement_to_pose(d, 550.0)
        rot = Rotation.from_euler("xyz", d[3:], degrees=True)
        c = np.array([0.0, 0.0, 550.0])
        np.testing.assert_allclose(pose.translation_mm, d[:3] + c - rot.apply(c), atol=1e-12)
        want = np.r_[pose.translation_mm - c + rot.apply(c), rot.as_euler("xyz", degrees=True)]
        np.testing.assert_allclose(pose_to_displacement(pose, 550.0), want, atol=1e-12)


def test_moves_computed_from_the_reported_pose_do_not_drift():
    """``T ← T · (T⁻¹ · target)``, thousands of times (every acquisition and every trial's placement)."""
    rng = np.random.default_rng(13)
    pose = Pose.identity()
    for d in random_displacements(rng, 5000, 50.0, 30.0):
        target = displacement_to_pose(d, 550.0)
        pose = pose @ move_between(pose, target)
        pose = pose @ pose.inverse() @ pose
    r = pose.rotation_matrix
    assert np.abs(r.T @ r - np.eye(3)).max() < 1e-14
    np.testing.assert_allclose(pose.as_matrix(), target.as_matrix(), atol=1e-12)


def test_pose_is_immutable_and_picklable():
    import copy
    import pickle

    a = random_pose()
    with pytest.raises(AttributeError):
        a.translation_mm = np.zeros(3)
    for b in (pickle.loads(pickle.dumps(a)), copy.deepcopy(a)):
        np.testing.assert_array_equal(b.as_matrix(), a.as_matrix())


def test_pose_rejects_a_matrix_that_is_not_a_rotation():
    with pytest.raises(ValueError, match="not a rotation"):
        Pose(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(ValueError, match="not a rotation"):
        Pose(2.0 * np.eye(3), np.zeros(3))
    nearly = Rotation.random(random_state=4).as_matrix() + 1e-8  # e.g. read from a file, 8 digits
    r = Pose(nearly, np.zeros(3)).rotation_matrix
    assert np.abs(r.T @ r - np.eye(3)).max() < 1e-15 and np.abs(r - nearly).max() < 1e-7
    with pytest.raises(ValueError, match="3x3"):
        Pose(np.eye(4), np.zeros(3))
