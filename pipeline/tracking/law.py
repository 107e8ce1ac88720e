"""The continuous law: a rig twist at camera rate from any positioner's estimate.

Every positioner gives, from one image, an estimate of the rig's pose error relative to the
reference as a body screw ``ε̂ = log(T_ref_rig)`` (mm, rad; :func:`estimate_screw`):

- a displacement command (the paper's network, PBVS) estimates ``p̂`` itself:
  ``ε̂ = log(displacement_to_pose(p̂, C))``;
- a velocity command (IBVS, photometric) is the law's screw at λ = 1, ``−L̂⁺ e``, the first-order
  displacement to the reference: ``ε̂ = L̂⁺ e``.

``compensation: none`` is the plain law at camera rate, ``ξ = −λ ε̂`` (Chaumette & Hutchinson,
"Visual servo control, Part I", IEEE RAM 2006, eq. 4; Corke's ``p_servo``): for a target moving
at a constant speed it trails by ``v/λ`` and more with latency. ``compensation: kalman`` adds
target-motion compensation in the scheme of ViSP's ``servoViper850Point2DCamVelocityKalman``
(the error's rate not explained by the robot's own motion, Kalman-filtered with a constant
velocity model, fed forward: ``v = −λ L⁺ e − L⁺ ∂ê/∂t``; Chaumette & Hutchinson, Part II, IEEE RAM
2007, "Target tracking"), here on the pose, so that
one filter serves every positioner:

1. the target's measured pose is the robot's reported pose composed with the estimate,
   ``Ẑ_k = T_W_rig,k · exp(ε̂_k)⁻¹``; the robot's own motion is in ``T_W_rig``, not in ``Ẑ``;
2. :class:`~pipeline.tracking.filter.ConstantVelocityFilter` takes it (as a displacement in W);
3. both are predicted to the frame the command will take effect at, ``latency_frames`` ahead:
   the target by the filter's velocity, the rig by the twists already sent and not yet in
   effect (a Smith predictor of the known delay);
4. the twist follows the predicted reference and closes the predicted error,
   ``ξ = Ad(E⁻¹) ξ_ref − λ log(E)`` with ``E = T̂_W_ref⁻¹ · T̂_W_rig`` and ``ξ_ref`` the
   reference's own body twist (:func:`~pipeline.tracking.screw.displacement_body_jacobian`);
   then ``E(t) = exp(log(E) e^{−λ t})`` while the prediction holds.

The plain law uses one image's estimate, noise and all; the compensated one the filtered pose.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipeline.controllers.interface import Command
from pipeline.controllers.twist import screw_deg_to_rad, screw_rad_to_deg
from pipeline.geometry import Pose, displacement_to_pose, pose_to_displacement
from pipeline.tracking.filter import ConstantVelocityFilter, FilterConfig
from pipeline.tracking.gain import GainConfig, gain_per_s
from pipeline.tracking.screw import adjoint, displacement_body_jacobian, exp_screw, screw_of_pose

Compensation = Literal["none", "kalman"]
COMPENSATIONS: tuple[Compensation, ...] = ("kalman", "none")


def estimate_screw(command: Command, rotation_center_mm: float) -> np.ndarray:
    """``ε̂ = log(T_ref_rig)`` (6,: mm, rad) that the positioner's command estimates."""
    if command.kind == "displacement":
        return screw_of_pose(displacement_to_pose(command.vector, rotation_center_mm))
    return -screw_deg_to_rad(command.vector)


def screw_as_displacement(screw_mm_rad: np.ndarray, rotation_center_mm: float) -> np.ndarray:
    """The displacement (mm, deg) of the pose ``exp(ξ)``: an error screw in the trials' units."""
    return pose_to_displacement(exp_screw(screw_mm_rad), rotation_center_mm)


@dataclass(frozen=True)
class LawOutput:
    """One frame's command and what it was made of (mm, deg; per second)."""

    twist: np.ndarray  # the rig twist sent (mm/s, deg/s)
    feedforward: np.ndarray  # its target-motion part, Ad(E⁻¹) ξ_ref (zeros without compensation)
    gain_per_s: float
    target_measured: np.ndarray | None = None  # Ẑ as a displacement in W (mm, deg)
    target_estimate: np.ndarray | None = None  # the filter's position at the image
    target_rate: np.ndarray | None = None  # the filter's velocity (mm/s, deg/s)


class ContinuousLaw:
    """One trial's law: ``command(ε̂, T_W_rig)`` at each frame, in order.

    ``period_s`` and ``latency_frames``: the robot's (its velocity interface reports them);
    ``rotation_center_mm``: the displacement convention's C.
    """

    def __init__(
        self,
        compensation: Compensation,
        gain: GainConfig,
        filter_cfg: FilterConfig,
        period_s: float,
        latency_frames: int,
        rotation_center_mm: float,
    ) -> None:
        if compensation not in COMPENSATIONS:
            raise ValueError(f"compensation must be one of {COMPENSATIONS}, got {compensation!r}")
        self.compensation = compensation
        self.gain = gain
        self.period_s = float(period_s)
        self.latency_frames = int(latency_frames)
        self.center_mm = float(rotation_center_mm)
        self.filter = ConstantVelocityFilter(filter_cfg)
        # the twists sent and not yet in effect at the next image (mm/s, rad/s), oldest first
        self._in_flight: deque[np.ndarray] = deque(maxlen=self.latency_frames or None)

    def command(self, estimate: np.ndarray, rig_pose: Pose) -> LawOutput:
        """The twist from the error screw ``estimate`` (mm, rad) of the image taken at ``rig_pose``
        (the robot's reported ``T_W_rig``)."""
        eps = np.asarray(estimate, dtype=np.float64).reshape(6)
        if self.compensation == "none":
            lam = gain_per_s(self.gain, screw_rad_to_deg(eps))
            return LawOutput(screw_rad_to_deg(-lam * eps), np.zeros(6), lam)
        measured = pose_to_displacement(rig_pose @ exp_screw(eps).inverse(), self.center_mm)
        if self.filter.started:
            self.filter.predict(self.period_s)
            self.filter.update(measured)
        else:
            self.filter.start(measured)
        position, rate = self.filter.ahead(0.0)
        ahead, ahead_rate = self.filter.ahead(self.latency_frames * self.period_s)
        rig_ahead = rig_pose
        for twist in list(self._in_flight)[-self.latency_frames :] if self.latency_frames else []:
            rig_ahead = rig_ahead @ exp_screw(twist * self.period_s)
        error = displacement_to_pose(ahead, self.center_mm).inverse() @ rig_ahead
        error_screw = screw_of_pose(error)
        reference_twist = displacement_body_jacobian(ahead, ahead_rate, self.center_mm)
        feedforward = adjoint(error.inverse()) @ reference_twist
        lam = gain_per_s(self.gain, screw_rad_to_deg(error_screw))
        twist = feedforward - lam * error_screw
        if self.latency_frames:
            self._in_flight.append(twist)
        return LawOutput(screw_rad_to_deg(twist), screw_rad_to_deg(feedforward), lam, measured, position, rate)
