"""Velocity screws: moving them between frames, and executing one for a look-and-move step.

A velocity screw ``ξ = (v, ω)`` is the rig's (or a camera's) linear velocity ``v`` and angular
velocity ``ω``, both expressed in that moving frame (the "body" screw that the interaction
matrices of Chaumette & Hutchinson, "Visual servo control, Part I", IEEE RAM 2006, relate to
the feature velocity). Inside this package the units are mm and rad per move; the public
:class:`~pipeline.controllers.interface.Command` carries mm and deg per move.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial.transform import Rotation

from pipeline.errors import ControllerError
from pipeline.geometry import Pose


def skew(w: ArrayLike) -> np.ndarray:
    """The 3 × 3 cross-product matrix ``[w]×`` with ``[w]× a = w × a``."""
    x, y, z = np.asarray(w, dtype=np.float64).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def velocity_twist_matrix(pose: Pose) -> np.ndarray:
    """The 6 × 6 twist transformation ``ᵃVᵦ`` of ``pose = T_a_b`` (rotation R, translation t, mm).

    It maps a velocity screw of a rigid body expressed in frame b to the same motion expressed
    in frame a, ``ξ_a = ᵃVᵦ ξ_b``, with ``ᵃVᵦ = [[R, [t]× R], [0, R]]`` (ViSP's
    ``vpVelocityTwistMatrix``). Translation columns are mm, rotation columns rad.
    """
    r = pose.rotation.as_matrix()
    v = np.zeros((6, 6))
    v[:3, :3] = r
    v[3:, 3:] = r
    v[:3, 3:] = skew(pose.translation_mm) @ r
    return v


def screw_to_move(screw_mm_rad: ArrayLike) -> Pose:
    """The relative move ``M = exp(ξ)`` of a body screw held constant for one move.

    ``screw_mm_rad = (vx, vy, vz, ωx, ωy, ωz)`` in mm and rad per move, expressed in the frame
    being moved; the robot then does ``T_new = T_current · M``. The exact SE(3) exponential:
    rotation ``exp([ω]×)`` (scipy's ``Rotation.from_rotvec``) and translation ``J(ω) v`` with
    the left Jacobian of SO(3) ``J = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×²``
    (ViSP's ``vpExponentialMap::direct``); scipy has no SE(3) type, so J is written here, with
    its Taylor series below θ = 1e-4 rad where the closed form loses digits.
    """
    xi = np.asarray(screw_mm_rad, dtype=np.float64)
    if xi.shape != (6,) or not np.all(np.isfinite(xi)):
        raise ControllerError(f"a velocity screw is 6 finite numbers (mm, rad), got {xi.tolist()}")
    v, w = xi[:3], xi[3:]
    theta = float(np.linalg.norm(w))
    if theta < 1e-4:
        a, b = 0.5 - theta**2 / 24.0, 1.0 / 6.0 - theta**2 / 120.0
    else:
        a, b = (1.0 - np.cos(theta)) / theta**2, (theta - np.sin(theta)) / theta**3
    wx = skew(w)
    left_jacobian = np.eye(3) + a * wx + b * (wx @ wx)
    return Pose(Rotation.from_rotvec(w), left_jacobian @ v)


def screw_deg_to_rad(screw_mm_deg: ArrayLike) -> np.ndarray:
    """``(v mm, ω deg)`` → ``(v mm, ω rad)``."""
    s = np.asarray(screw_mm_deg, dtype=np.float64).reshape(6).copy()
    s[3:] = np.radians(s[3:])
    return s


def screw_rad_to_deg(screw_mm_rad: ArrayLike) -> np.ndarray:
    """``(v mm, ω rad)`` → ``(v mm, ω deg)``."""
    s = np.asarray(screw_mm_rad, dtype=np.float64).reshape(6).copy()
    s[3:] = np.degrees(s[3:])
    return s
