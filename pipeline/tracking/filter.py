"""A constant-velocity Kalman filter of the target's pose (``tracking.filter``).

Each of the six displacement axes of the target's pose in the world frame (mm, deg: the
object's ``p_o``, :mod:`pipeline.tracking.target`) is a position and a velocity,

    x_{k+1} = F x_k + w_k,   F = [[1, Δ], [0, 1]],   Q = σ_Q² [[Δ³/3, Δ²/2], [Δ²/2, Δ]],
    z_k = [1, 0] x_k + r_k,  R = σ_R²,

a white-noise acceleration of density σ_Q² (ViSP's ``vpLinearKalmanFilterInstantiation``,
``stateConstVel_MeasurePos``; Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to
Tracking and Navigation*, 2001, §6.2.2). The measurement ``z`` is the positioner's estimate
of where the reference is, composed with the robot's reported pose (:mod:`.law`); the axes
are independent (the filter is six of these, side by side). It starts at its first
measurement with velocity 0 and a velocity std of ``initial_speed_*``: a prior on how fast
targets go, so the first differences of noisy estimates are not taken for the target's speed.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from pipeline.settings import Section


class FilterConfig(Section):
    """``tracking.filter``: the target's motion model and the estimates' noise, per axis group."""

    # σ_Q: the white acceleration's density (mm/s² and deg/s² per √s): how fast the target may
    # change its velocity; small: a steady conveyor, its speed averaged over many frames
    process_noise_mm_s2: float = Field(2.0, gt=0, le=1e6)
    process_noise_deg_s2: float = Field(0.2, gt=0, le=1e5)
    # σ_R: one estimate's noise (mm, deg)
    measurement_noise_mm: float = Field(1.0, gt=0, le=1000)
    measurement_noise_deg: float = Field(0.3, gt=0, le=180)
    # the prior on the target's velocity (std, mm/s and deg/s) at the first measurement
    initial_speed_mm_s: float = Field(200.0, gt=0, le=10_000)
    initial_speed_deg_s: float = Field(20.0, gt=0, le=3600)


class ConstantVelocityFilter:
    """Six independent constant-velocity Kalman filters (one an axis), in mm and deg."""

    def __init__(self, cfg: FilterConfig) -> None:
        three = np.ones(3)
        self.q = np.concatenate([three * cfg.process_noise_mm_s2**2, three * cfg.process_noise_deg_s2**2])
        self.r = np.concatenate([three * cfg.measurement_noise_mm**2, three * cfg.measurement_noise_deg**2])
        self.v0 = np.concatenate([three * cfg.initial_speed_mm_s**2, three * cfg.initial_speed_deg_s**2])
        self.x: np.ndarray | None = None  # (6, 2): position, velocity per axis
        self.p: np.ndarray | None = None  # (6, 2, 2)

    @property
    def started(self) -> bool:
        return self.x is not None

    def start(self, z: np.ndarray) -> None:
        """The state at the first measurement ``z`` (6,): there, at rest, with the velocity prior."""
        self.x = np.stack([np.asarray(z, dtype=np.float64), np.zeros(6)], axis=1)
        self.p = np.zeros((6, 2, 2))
        self.p[:, 0, 0] = self.r
        self.p[:, 1, 1] = self.v0

    def predict(self, dt_s: float) -> None:
        """Propagate the state ``dt_s`` seconds ahead."""
        assert self.x is not None and self.p is not None
        f = np.array([[1.0, dt_s], [0.0, 1.0]])
        q = np.array([[dt_s**3 / 3, dt_s**2 / 2], [dt_s**2 / 2, dt_s]])
        self.x = self.x @ f.T
        self.p = f @ self.p @ f.T + self.q[:, None, None] * q

    def update(self, z: np.ndarray) -> None:
        """Take the measurement ``z`` (6,) of the positions."""
        assert self.x is not None and self.p is not None
        innovation = np.asarray(z, dtype=np.float64) - self.x[:, 0]
        s = self.p[:, 0, 0] + self.r
        gain = self.p[:, :, 0] / s[:, None]  # (6, 2): P Hᵀ S⁻¹
        self.x = self.x + gain * innovation[:, None]
        # Joseph form, (I − K H) P (I − K H)ᵀ + K R Kᵀ: symmetric and positive whatever the rounding
        i_kh = np.eye(2)[None] - gain[:, :, None] * np.array([1.0, 0.0])[None, None, :]
        self.p = i_kh @ self.p @ i_kh.transpose(0, 2, 1) + self.r[:, None, None] * (gain[:, :, None] * gain[:, None, :])

    def ahead(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """The positions and velocities ``dt_s`` seconds ahead of the state, (6,) each (mm, deg; per s)."""
        assert self.x is not None
        return self.x[:, 0] + dt_s * self.x[:, 1], self.x[:, 1].copy()

    def position_std(self) -> np.ndarray:
        assert self.p is not None
        return np.sqrt(self.p[:, 0, 0])
