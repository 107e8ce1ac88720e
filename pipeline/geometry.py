"""Rigid poses and the project's one pose-displacement convention.

Frames follow the OpenCV camera convention everywhere: x right, y down, z forward along the
optical axis. Lengths are millimetres, angles degrees at every public boundary.

**Displacement.** ``p = (tx, ty, tz, rx, ry, rz)`` (mm, deg) is the pose of the camera rig
relative to the reference pose, expressed in the reference rig frame. Rotations turn about a
centre of rotation ``C = (0, 0, rotation_center_mm)`` on the optical axis in front of the rig:

    T_ref_rig(p) = Trans(t) · Trans(C) · R(r) · Trans(-C)

with ``R(r) = Rz(rz) · Ry(ry) · Rx(rx)``, i.e. scipy's extrinsic ``"xyz"`` Euler sequence
(rotate about the reference x axis first, then y, then z). ``EULER_SEQUENCE`` is the only place
this order is written.

**Move.** A move is what a real robot executes: a relative cartesian motion ``M`` of the tool
(here, the rig), expressed in the current tool frame, so that ``T_new = T_current · M``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

EULER_SEQUENCE = "xyz"  # extrinsic x, then y, then z: R = Rz @ Ry @ Rx
AXES = ("tx", "ty", "tz", "rx", "ry", "rz")
AXIS_UNITS = {"tx": "mm", "ty": "mm", "tz": "mm", "rx": "deg", "ry": "deg", "rz": "deg"}

# scipy's as_euler calls an angle "in gimbal lock" within this of ±90° (rad) and sets the third one to zero
_GIMBAL_LOCK_RAD = 1e-7


def _is_rotation(r: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether ``r`` (3, 3) is orthonormal with determinant +1, to ``tol``."""
    (a, b, c), (d, e, f), (g, h, i) = r.tolist()
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return float(np.abs(r.T @ r - np.eye(3)).max()) <= tol and abs(det - 1.0) <= tol


_THREE_HALVES_I = 1.5 * np.eye(3)


def _polished(r: np.ndarray) -> np.ndarray:
    """A product of rotation matrices (3, 3) made orthonormal again to rounding.

    One Newton–Schulz step towards the nearest rotation, ``R (3I - RᵀR) / 2``, which squares
    the deviation ``RᵀR - I``. Without it, the robot's ``T_new = T · (T⁻¹ · T_target)``
    (the inverse taken as a transpose) doubles that deviation at every move: scipy's
    quaternions were renormalised at each product, bare matrices must be too.
    """
    return r @ (_THREE_HALVES_I - 0.5 * (r.T @ r))


class Pose:
    """A rigid transform ``T_a_b`` mapping coordinates in frame b to frame a (mm).

    ``Pose(rotation, translation_mm)`` takes a scipy ``Rotation`` or a 3 × 3 rotation matrix.
    It is held as the matrix ``rotation_matrix`` (3, 3) and ``translation_mm`` (3,): the
    servo loop composes a handful of poses a move, and 3 × 3 products take a microsecond
    where scipy ``Rotation`` objects built per call took tens. ``rotation`` gives the scipy
    ``Rotation`` for callers that want one. ``Pose`` composes with ``@`` like 4 × 4 matrices:
    ``T_a_c = T_a_b @ T_b_c``. Immutable.
    """

    __slots__ = ("rotation_matrix", "translation_mm")
    rotation_matrix: np.ndarray
    translation_mm: np.ndarray

    def __init__(self, rotation: Rotation | ArrayLike, translation_mm: ArrayLike) -> None:
        if isinstance(rotation, Rotation):
            r = rotation.as_matrix()
            if r.shape != (3, 3):
                raise ValueError(f"expected a single rotation, got {len(rotation)}")
        else:
            r = np.array(rotation, dtype=np.float64)
            if r.shape != (3, 3):
                raise ValueError(f"expected a Rotation or a 3x3 rotation matrix, got shape {r.shape}")
            if np.all(np.isfinite(r)):
                if not _is_rotation(r):
                    raise ValueError(f"not a rotation matrix (orthonormal, determinant 1): {r.tolist()}")
                r = _polished(_polished(r))  # a deviation of 1e-6 → 1e-12 → rounding
        t = np.array(translation_mm, dtype=np.float64).reshape(3)
        object.__setattr__(self, "rotation_matrix", r)
        object.__setattr__(self, "translation_mm", t)

    @classmethod
    def _of(cls, r: np.ndarray, t: np.ndarray) -> Pose:
        """A pose of a float64 matrix (3, 3) and translation (3,) that nobody else holds (no copy)."""
        pose = object.__new__(cls)
        object.__setattr__(pose, "rotation_matrix", r)
        object.__setattr__(pose, "translation_mm", t)
        return pose

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"Pose is immutable (cannot set {name!r})")

    def __reduce__(self):  # pickle and copy: the same bits back (attributes cannot be set)
        return (_pose_of_arrays, (self.rotation_matrix, self.translation_mm))

    def __repr__(self) -> str:
        return f"Pose(rotation_matrix={self.rotation_matrix.tolist()}, translation_mm={self.translation_mm.tolist()})"

    @property
    def rotation(self) -> Rotation:
        """The rotation as a scipy ``Rotation`` (built on each access)."""
        return Rotation.from_matrix(self.rotation_matrix)

    @staticmethod
    def identity() -> Pose:
        return Pose._of(np.eye(3), np.zeros(3))

    @staticmethod
    def from_translation(translation_mm: ArrayLike) -> Pose:
        return Pose._of(np.eye(3), np.array(translation_mm, dtype=np.float64).reshape(3))

    @staticmethod
    def from_matrix(matrix: ArrayLike) -> Pose:
        """The pose of a 4 × 4 rigid transform; its rotation block is made exactly orthonormal."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4):
            raise ValueError(f"expected a 4x4 matrix, got shape {m.shape}")
        return Pose(Rotation.from_matrix(m[:3, :3]), m[:3, 3])

    def as_matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.rotation_matrix
        m[:3, 3] = self.translation_mm
        return m

    def __matmul__(self, other: Pose) -> Pose:
        r = self.rotation_matrix
        return Pose._of(_polished(r @ other.rotation_matrix), r @ other.translation_mm + self.translation_mm)

    def inverse(self) -> Pose:
        rt = self.rotation_matrix.T.copy()
        return Pose._of(rt, -(rt @ self.translation_mm))

    def apply(self, points_mm: ArrayLike) -> np.ndarray:
        """Map points (N, 3) or (3,) from frame b to frame a."""
        return np.asarray(points_mm, dtype=np.float64) @ self.rotation_matrix.T + self.translation_mm

    def quaternion_xyzw(self) -> np.ndarray:
        """Unit quaternion (x, y, z, w) with w ≥ 0, as ROS messages carry it."""
        q = self.rotation.as_quat()
        return -q if q[3] < 0 else q

    def angle_deg(self) -> float:
        """Rotation angle of this transform (deg)."""
        return float(np.degrees(self.rotation.magnitude()))


def _pose_of_arrays(rotation_matrix: np.ndarray, translation_mm: np.ndarray) -> Pose:
    """Unpickle a :class:`Pose` exactly (no check, no polish)."""
    return Pose._of(np.array(rotation_matrix, dtype=np.float64), np.array(translation_mm, dtype=np.float64))


# Euler angles <-> matrices by hand, not through scipy: the servo loop converts a few a move,
# and a scipy Rotation built per call cost ~20 µs where these take ~2 µs. They implement
# exactly scipy's extrinsic "xyz" (R = Rz · Ry · Rx), angles in (-180, 180], ry in [-90, 90],
# and its gimbal-lock rule; tests/test_geometry.py checks both against scipy.


def _euler_rows(rx: float, ry: float, rz: float) -> list[list[float]]:
    """Rows of ``Rz(rz) · Ry(ry) · Rx(rx)`` (3 × 3) of angles in radians."""
    ca, sa = math.cos(rx), math.sin(rx)
    cb, sb = math.cos(ry), math.sin(ry)
    cg, sg = math.cos(rz), math.sin(rz)
    return [
        [cb * cg, sa * sb * cg - ca * sg, ca * sb * cg + sa * sg],
        [cb * sg, sa * sb * sg + ca * cg, ca * sb * sg - sa * cg],
        [-sb, sa * cb, ca * cb],
    ]


def _euler_deg_from_matrix(r: np.ndarray) -> tuple[float, float, float]:
    """``(rx, ry, rz)`` (deg) of a rotation matrix, inverse of :func:`_euler_rows`."""
    (_r00, r01, r02), (_r10, r11, r12), (r20, r21, r22) = r.tolist()
    ry = math.atan2(-r20, math.hypot(r21, r22))  # atan2, not asin: accurate near ±90°
    if abs(abs(ry) - math.pi / 2) <= _GIMBAL_LOCK_RAD:
        # rx and rz turn about the same axis: scipy sets the third angle (rz) to zero
        return math.degrees(math.atan2(-r12, r11)), math.degrees(ry), 0.0
    rx = math.atan2(r21, r22)
    # rz from Rx(rx)'s columns removed, not atan2(r10, r00): near the lock rx is ill-conditioned,
    # and this rz makes up for its error, so that the angles still give back the matrix
    sa, ca = math.sin(rx), math.cos(rx)
    rz = math.atan2(sa * r02 - ca * r01, ca * r11 - sa * r12)
    return math.degrees(rx), math.degrees(ry), math.degrees(rz)


def rotation_from_euler_deg(r_deg: ArrayLike) -> Rotation:
    """``R(rx, ry, rz)`` of the displacement convention."""
    return Rotation.from_euler(EULER_SEQUENCE, np.asarray(r_deg, dtype=np.float64), degrees=True)


def rotation_matrix_from_euler_deg(r_deg: ArrayLike) -> np.ndarray:
    """The matrix (3, 3) of ``R(rx, ry, rz)`` (deg), as :func:`rotation_from_euler_deg` gives it."""
    rx, ry, rz = np.asarray(r_deg, dtype=np.float64).reshape(3).tolist()
    return np.array(_euler_rows(math.radians(rx), math.radians(ry), math.radians(rz)))


def euler_deg_from_rotation_matrix(matrix: ArrayLike) -> np.ndarray:
    """``(rx, ry, rz)`` (deg) of a rotation matrix (3, 3), as scipy's ``as_euler("xyz")`` gives them."""
    return np.array(_euler_deg_from_matrix(np.asarray(matrix, dtype=np.float64)))


def displacement_to_pose(displacement: ArrayLike, rotation_center_mm: float) -> Pose:
    """Rig pose in the reference frame ``T_ref_rig`` of displacement ``(tx..rz)`` (mm, deg)."""
    tx, ty, tz, rx, ry, rz = np.asarray(displacement, dtype=np.float64).reshape(6).tolist()
    rows = _euler_rows(math.radians(rx), math.radians(ry), math.radians(rz))
    c = float(rotation_center_mm)
    # t = d + C - R·C with C = (0, 0, c): only R's last column enters
    t = np.array([tx - c * rows[0][2], ty - c * rows[1][2], tz + c - c * rows[2][2]])
    return Pose._of(np.array(rows), t)


def pose_to_displacement(pose: Pose, rotation_center_mm: float) -> np.ndarray:
    """Inverse of :func:`displacement_to_pose`: ``(tx, ty, tz, rx, ry, rz)`` (mm, deg)."""
    r = pose.rotation_matrix
    c = float(rotation_center_mm)
    tx, ty, tz = pose.translation_mm.tolist()
    rx, ry, rz = _euler_deg_from_matrix(r)
    return np.array([tx + c * r[0, 2], ty + c * r[1, 2], tz - c + c * r[2, 2], rx, ry, rz])


def move_between(current: Pose, target: Pose) -> Pose:
    """The tool-frame move ``M`` with ``current @ M == target``."""
    rt = current.rotation_matrix.T
    return Pose._of(_polished(rt @ target.rotation_matrix), rt @ (target.translation_mm - current.translation_mm))


def servo_move(estimate: ArrayLike, rotation_center_mm: float, gain: float = 1.0) -> Pose:
    """The move that would bring the rig from displacement ``estimate`` to ``(1 - gain) · estimate``.

    With ``gain = 1`` this is the move back to the reference if the estimate were exact
    (paper section 2.3: the camera is moved "in the negative direction of these coordinates").
    """
    p = np.asarray(estimate, dtype=np.float64).reshape(6)
    here = displacement_to_pose(p, rotation_center_mm)
    there = displacement_to_pose((1.0 - gain) * p, rotation_center_mm)
    return move_between(here, there)


def random_displacements(rng: np.random.Generator, n: int, translation_mm: float, rotation_deg: float) -> np.ndarray:
    """``n`` displacements uniform in ``±translation_mm`` and ``±rotation_deg`` per axis, (n, 6)."""
    limits = np.array([translation_mm] * 3 + [rotation_deg] * 3)
    return rng.uniform(-1.0, 1.0, size=(n, 6)) * limits
