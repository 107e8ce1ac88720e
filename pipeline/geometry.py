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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

EULER_SEQUENCE = "xyz"  # extrinsic x, then y, then z: R = Rz @ Ry @ Rx
AXES = ("tx", "ty", "tz", "rx", "ry", "rz")
AXIS_UNITS = {"tx": "mm", "ty": "mm", "tz": "mm", "rx": "deg", "ry": "deg", "rz": "deg"}


@dataclass(frozen=True)
class Pose:
    """A rigid transform ``T_a_b`` mapping coordinates in frame b to frame a (mm).

    ``Pose`` composes with ``@`` like 4 × 4 matrices: ``T_a_c = T_a_b @ T_b_c``.
    """

    rotation: Rotation
    translation_mm: np.ndarray  # (3,)

    def __post_init__(self) -> None:
        t = np.asarray(self.translation_mm, dtype=np.float64).reshape(3)
        object.__setattr__(self, "translation_mm", t)

    @staticmethod
    def identity() -> "Pose":
        return Pose(Rotation.identity(), np.zeros(3))

    @staticmethod
    def from_translation(translation_mm: ArrayLike) -> "Pose":
        return Pose(Rotation.identity(), np.asarray(translation_mm, dtype=np.float64))

    @staticmethod
    def from_matrix(matrix: ArrayLike) -> "Pose":
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape != (4, 4):
            raise ValueError(f"expected a 4x4 matrix, got shape {m.shape}")
        return Pose(Rotation.from_matrix(m[:3, :3]), m[:3, 3])

    def as_matrix(self) -> np.ndarray:
        m = np.eye(4)
        m[:3, :3] = self.rotation.as_matrix()
        m[:3, 3] = self.translation_mm
        return m

    def __matmul__(self, other: "Pose") -> "Pose":
        return Pose(
            self.rotation * other.rotation,
            self.rotation.apply(other.translation_mm) + self.translation_mm,
        )

    def inverse(self) -> "Pose":
        inv = self.rotation.inv()
        return Pose(inv, -inv.apply(self.translation_mm))

    def apply(self, points_mm: ArrayLike) -> np.ndarray:
        """Map points (N, 3) or (3,) from frame b to frame a."""
        return self.rotation.apply(np.asarray(points_mm, dtype=np.float64)) + self.translation_mm

    def quaternion_xyzw(self) -> np.ndarray:
        """Unit quaternion (x, y, z, w) with w ≥ 0, as ROS messages carry it."""
        q = self.rotation.as_quat()
        return -q if q[3] < 0 else q

    def angle_deg(self) -> float:
        """Rotation angle of this transform (deg)."""
        return float(np.degrees(self.rotation.magnitude()))


def rotation_from_euler_deg(r_deg: ArrayLike) -> Rotation:
    """``R(rx, ry, rz)`` of the displacement convention."""
    return Rotation.from_euler(EULER_SEQUENCE, np.asarray(r_deg, dtype=np.float64), degrees=True)


def displacement_to_pose(displacement: ArrayLike, rotation_center_mm: float) -> Pose:
    """Rig pose in the reference frame ``T_ref_rig`` of displacement ``(tx..rz)`` (mm, deg)."""
    d = np.asarray(displacement, dtype=np.float64).reshape(6)
    rot = rotation_from_euler_deg(d[3:])
    c = np.array([0.0, 0.0, rotation_center_mm])
    return Pose(rot, d[:3] + c - rot.apply(c))


def pose_to_displacement(pose: Pose, rotation_center_mm: float) -> np.ndarray:
    """Inverse of :func:`displacement_to_pose`: ``(tx, ty, tz, rx, ry, rz)`` (mm, deg)."""
    c = np.array([0.0, 0.0, rotation_center_mm])
    t = pose.translation_mm - c + pose.rotation.apply(c)
    r = pose.rotation.as_euler(EULER_SEQUENCE, degrees=True)
    return np.concatenate([t, r])


def move_between(current: Pose, target: Pose) -> Pose:
    """The tool-frame move ``M`` with ``current @ M == target``."""
    return current.inverse() @ target


def servo_move(estimate: ArrayLike, rotation_center_mm: float, gain: float = 1.0) -> Pose:
    """The move that would bring the rig from displacement ``estimate`` to ``(1 - gain) · estimate``.

    With ``gain = 1`` this is the move back to the reference if the estimate were exact
    (paper section 2.3: the camera is moved "in the negative direction of these coordinates").
    """
    p = np.asarray(estimate, dtype=np.float64).reshape(6)
    here = displacement_to_pose(p, rotation_center_mm)
    there = displacement_to_pose((1.0 - gain) * p, rotation_center_mm)
    return move_between(here, there)


def random_displacements(
    rng: np.random.Generator, n: int, translation_mm: float, rotation_deg: float
) -> np.ndarray:
    """``n`` displacements uniform in ``±translation_mm`` and ``±rotation_deg`` per axis, (n, 6)."""
    limits = np.array([translation_mm] * 3 + [rotation_deg] * 3)
    return rng.uniform(-1.0, 1.0, size=(n, 6)) * limits
