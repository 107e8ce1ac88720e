"""The SE(3) logarithm and the displacement's body Jacobian: what the continuous law needs.

A body screw ``ξ = (v, ω)`` (mm, rad; or per second, a twist) is the motion of a frame
expressed in that frame (:mod:`pipeline.controllers.twist`, whose ``screw_to_move`` is the
exponential). Here:

- :func:`screw_of_pose`: the logarithm, ``T = exp(ξ)`` → ``ξ``: the rig's pose error as a
  screw. Moving with the body twist ``−λ ξ`` makes the error ``exp(ξ e^{−λ t})``: it decays
  along the screw's geodesic, as Corke's PBVS steps along ``T_Δ.interp1(λ)``
  (machinevision-toolbox-python, ``VisualServo.PBVS.step``);
- :func:`displacement_body_jacobian`: the body twist of ``T(p) = displacement_to_pose(p, C)``
  when the displacement changes at ``ṗ``: ``ξ_b = J_b(p) ṗ`` (the rotation rates in deg/s
  become rad/s in ``ω``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from pipeline.controllers.twist import skew
from pipeline.geometry import Pose, rotation_matrix_from_euler_deg

_SMALL_ANGLE_RAD = 1e-4  # below it the closed forms lose digits: their Taylor series instead
_NEAR_PI_RAD = 3.0  # above it the rotation's axis is taken from the matrix by scipy


def exp_screw(screw_mm_rad: np.ndarray) -> Pose:
    """``exp(ξ)``: the pose of the body screw ``ξ = (v, ω)`` (mm, rad), as
    :func:`pipeline.controllers.twist.screw_to_move` computes it (Rodrigues' rotation and the
    left Jacobian of SO(3), their Taylor series below θ = 1e-4 rad), without a scipy
    ``Rotation`` a call: the simulated robot and the law take a dozen a frame."""
    xi = np.asarray(screw_mm_rad, dtype=np.float64)
    w = xi[3:]
    theta = math.sqrt(float(w @ w))
    wx = skew(w)
    wx2 = wx @ wx
    if theta < _SMALL_ANGLE_RAD:
        sin_over, one_minus_cos, rest = 1.0 - theta**2 / 6.0, 0.5 - theta**2 / 24.0, 1.0 / 6.0 - theta**2 / 120.0
    else:
        sin_over = math.sin(theta) / theta
        one_minus_cos = (1.0 - math.cos(theta)) / theta**2
        rest = (theta - math.sin(theta)) / theta**3
    rotation = np.eye(3) + sin_over * wx + one_minus_cos * wx2
    left_jacobian = np.eye(3) + one_minus_cos * wx + rest * wx2
    return Pose._of(rotation, left_jacobian @ xi[:3])


def screw_of_pose(pose: Pose) -> np.ndarray:
    """``ξ = log(T)`` (6,), mm and rad: the body screw with ``exp(ξ) == T``.

    ``ω`` is the rotation vector of ``R`` (|ω| ≤ π; the angle by ``atan2`` of the sine and
    cosine the matrix holds, accurate at every angle; scipy's ``as_rotvec`` near π, where the
    axis is no longer in the skew part) and ``v = J(ω)⁻¹ t`` with the inverse left Jacobian of
    SO(3), ``J⁻¹ = I − ½ [ω]× + (1/θ² − (1 + cos θ) / (2 θ sin θ)) [ω]×²`` (ViSP's
    ``vpExponentialMap::inverse``).
    """
    r = pose.rotation_matrix
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])  # 2 sin θ · axis
    sine = 0.5 * math.sqrt(float(vee @ vee))
    cosine = 0.5 * (float(np.trace(r)) - 1.0)
    theta = math.atan2(sine, cosine)
    if theta > _NEAR_PI_RAD:
        w = Rotation.from_matrix(r).as_rotvec()
    elif theta < _SMALL_ANGLE_RAD:
        w = 0.5 * (1.0 + theta**2 / 6.0) * vee
    else:
        w = (0.5 * theta / sine) * vee
    wx = skew(w)
    if theta < _SMALL_ANGLE_RAD:
        c = 1.0 / 12.0 + theta**2 / 720.0
    else:
        c = 1.0 / theta**2 - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
    v = (np.eye(3) - 0.5 * wx + c * (wx @ wx)) @ pose.translation_mm
    return np.concatenate([v, w])


def angular_velocity_body(rotation_deg: ArrayLike, rates_deg_s: ArrayLike) -> np.ndarray:
    """``ω_b`` (3,), rad/s, of ``R = Rz(γ) Ry(β) Rx(α)`` whose angles (deg) change at ``rates`` (deg/s).

    The space angular velocity is ``α̇ Rz Ry x̂ + β̇ Rz ŷ + γ̇ ẑ`` (each angle turns about its
    axis as the extrinsic sequence places it); the body one is ``Rᵀ`` of it.
    """
    rx, ry, rz = np.asarray(rotation_deg, dtype=np.float64).reshape(3).tolist()
    ax, ay, az = np.radians(np.asarray(rates_deg_s, dtype=np.float64).reshape(3))
    rot_z = rotation_matrix_from_euler_deg([0.0, 0.0, rz])
    rot_zy = rotation_matrix_from_euler_deg([0.0, ry, rz])
    space = ax * rot_zy[:, 0] + ay * rot_z[:, 1] + az * np.array([0.0, 0.0, 1.0])
    r = rotation_matrix_from_euler_deg([rx, ry, rz])
    return r.T @ space


def displacement_body_jacobian(displacement: ArrayLike, rates: ArrayLike, rotation_center_mm: float) -> np.ndarray:
    """The body twist ``ξ_b = (v, ω)`` (mm/s, rad/s) of ``T(p)`` as ``p`` (mm, deg) changes at
    ``rates = ṗ`` (mm/s, deg/s).

    ``T(p) = [R, d + C − R C]``, so ``Rᵀ ṫ = Rᵀ ḋ − [ω_b]× C``: ``v = Rᵀ ḋ − ω_b × C``.
    """
    p = np.asarray(displacement, dtype=np.float64).reshape(6)
    q = np.asarray(rates, dtype=np.float64).reshape(6)
    w = angular_velocity_body(p[3:], q[3:])
    r = rotation_matrix_from_euler_deg(p[3:])
    c = np.array([0.0, 0.0, float(rotation_center_mm)])
    return np.concatenate([r.T @ q[:3] - np.cross(w, c), w])


def adjoint(pose: Pose) -> np.ndarray:
    """``Ad(T)`` (6, 6) of ``T = T_a_b``: a body screw of frame b as the same motion seen in frame a,
    ``ξ_a = Ad(T) ξ_b`` (:func:`pipeline.controllers.twist.velocity_twist_matrix`, ViSP's
    ``vpVelocityTwistMatrix``)."""
    from pipeline.controllers.twist import velocity_twist_matrix

    return velocity_twist_matrix(pose)
