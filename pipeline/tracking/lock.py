"""When a tracking trial has locked on, and when it has lost the object (``tracking.lock``).

Scored on the rig's true error relative to the moving reference (the simulator's ground
truth), frame by frame:

- **lost**: the positioner had no measurement (no view, a lost descriptor), its command was
  not finite, or the error left ``lost_ratio`` × the positioner's training ranges on some axis
  (beyond them a network extrapolates, and nothing brings a trial back from there); the trial
  ends at that frame;
- **in the band**: every translation axis within ``± lock_mm`` and every rotation axis within
  ``± lock_deg``;
- the **lock time** is the first frame time from which the error stays in the band to the
  trial's end (none if it is out at the end);
- **locked**: not lost, and in the band over the whole steady window ``[transient_s, end]``
  (so locked within ``transient_s``); **trailing**: followed to the end without being lost, but
  not locked (e.g. the plain law's lag behind a fast conveyor).

The steady window is where ``steady_rms`` is taken (:mod:`.metrics`).
"""

from __future__ import annotations

from typing import cast

import numpy as np
from pydantic import Field

from pipeline.settings import Section

LOCKED, TRAILING, LOST = "locked", "trailing", "lost"
OUTCOMES = (LOCKED, TRAILING, LOST)


class LockConfig(Section):
    """``tracking.lock``: the steady window, the lock band and the loss bound."""

    transient_s: float = Field(2.0, ge=0, le=3600)  # the steady window starts here
    lock_mm: float = Field(3.0, gt=0, le=1000)  # the lock band, per axis
    lock_deg: float = Field(1.5, gt=0, le=180)
    lost_ratio: float = Field(3.0, gt=0, le=20)  # × the positioner's training ranges, per axis


def lost_reason(cfg: LockConfig, error: np.ndarray, ranges: tuple[float, float]) -> str | None:
    """Why the rig error ``error`` (6,: mm, deg) means the object is lost, or None.

    ``ranges``: the positioner's training ranges (± mm, ± deg)."""
    e = np.asarray(error, dtype=np.float64)
    if not np.all(np.isfinite(e)):
        return "the error is not finite"
    limit_mm, limit_deg = cfg.lost_ratio * ranges[0], cfg.lost_ratio * ranges[1]
    if np.abs(e[:3]).max() > limit_mm or np.abs(e[3:]).max() > limit_deg:
        return (
            f"the error {np.round(e, 2).tolist()} left {cfg.lost_ratio:g} × the positioner's ranges "
            f"(± {limit_mm:g} mm, ± {limit_deg:g}°)"
        )
    return None


def in_band(cfg: LockConfig, errors: np.ndarray) -> np.ndarray:
    """Whether each error (N, 6: mm, deg) is within the lock band, (N,) bool."""
    e = np.abs(np.asarray(errors, dtype=np.float64).reshape(-1, 6))
    return cast(np.ndarray, (e[:, :3] <= cfg.lock_mm).all(axis=1) & (e[:, 3:] <= cfg.lock_deg).all(axis=1))


def lock_time_s(cfg: LockConfig, times_s: np.ndarray, errors: np.ndarray) -> float | None:
    """The first time (s) from which every later error is in the band; None if the last is not."""
    ok = in_band(cfg, errors)
    if not len(ok) or not ok[-1]:
        return None
    out = np.flatnonzero(~ok)
    first = 0 if not len(out) else int(out[-1]) + 1
    return float(np.asarray(times_s, dtype=np.float64)[first])


def outcome(cfg: LockConfig, lost: bool, lock_s: float | None) -> str:
    """``lost``, ``locked`` (in the band over the steady window) or ``trailing``."""
    if lost:
        return LOST
    return LOCKED if lock_s is not None and lock_s <= cfg.transient_s else TRAILING
