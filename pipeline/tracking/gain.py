"""The continuous law's gain λ (``tracking.gain``), per second.

- ``constant``: ``λ = lambda_per_s``; the error decays as ``e^{−λ t}``;
- ``adaptive``: ViSP's ``vpAdaptiveGain``, ``λ(x) = (λ₀ − λ∞) e^{−λ'₀ x / (λ₀ − λ∞)} + λ∞``
  of the error's infinity norm ``x``: ``λ₀`` at zero error, ``λ∞`` far away, slope ``λ'₀`` at
  zero; here ``x`` is the error's largest axis in units of ``error_scale_mm`` and
  ``error_scale_deg`` (the rig error mixes mm and deg). A high gain where the error is small
  holds the lock; a lower one far away keeps the first moves within the robot's limits.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import Field

from pipeline.settings import Section


class GainConfig(Section):
    """``tracking.gain``: the law's λ (1/s)."""

    kind: Literal["constant", "adaptive"] = "constant"
    lambda_per_s: float = Field(3.0, gt=0, le=1000)  # constant: λ; adaptive: λ₀ (at zero error)
    at_infinity_per_s: float = Field(1.0, gt=0, le=1000)  # adaptive: λ∞
    slope_at_zero_per_s: float = Field(5.0, ge=0, le=1e6)  # adaptive: λ'₀ (per unit of x)
    error_scale_mm: float = Field(1.0, gt=0, le=1000)  # adaptive: x = max(|t| / this, |r| / error_scale_deg)
    error_scale_deg: float = Field(1.0, gt=0, le=180)


def gain_per_s(cfg: GainConfig, error_mm_deg: np.ndarray) -> float:
    """λ (1/s) at the rig error ``error_mm_deg`` (6,: mm, deg)."""
    if cfg.kind == "constant":
        return cfg.lambda_per_s
    e = np.asarray(error_mm_deg, dtype=np.float64).reshape(6)
    x = max(float(np.abs(e[:3]).max()) / cfg.error_scale_mm, float(np.abs(e[3:]).max()) / cfg.error_scale_deg)
    a = cfg.lambda_per_s - cfg.at_infinity_per_s
    if a == 0.0:
        return cfg.at_infinity_per_s
    return a * math.exp(-cfg.slope_at_zero_per_s / a * x) + cfg.at_infinity_per_s
