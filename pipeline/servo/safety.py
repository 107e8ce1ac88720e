"""Safety limits on a commanded move."""

from __future__ import annotations

import numpy as np

from pipeline.servo.settings import ServoConfig


def step_limit_reason(cfg: ServoConfig, commanded: np.ndarray) -> str | None:
    """Why a commanded step (6,) (mm, deg) is refused, or None if it is within the limits."""
    if np.abs(commanded[:3]).max() > cfg.max_step_mm or np.abs(commanded[3:]).max() > cfg.max_step_deg:
        return f"commanded step {np.round(commanded, 1).tolist()} exceeds the safety limits"
    return None
