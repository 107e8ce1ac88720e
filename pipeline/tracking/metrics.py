"""Tracking metrics: per trial (lag) and per positioner, compensation and target speed.

Per speed, over the trials of one positioner with one compensation (``tracking.lock`` sets
the steady window and the band, :mod:`.lock`):

- ``converged_fraction``: the share of trials ``locked`` (in the lock band over the whole
  steady window); ``outcomes`` counts ``locked``, ``trailing`` and ``lost``;
- ``steady_rms`` per axis (mm, deg): the root mean square of the true error over the steady
  window's frames of every trial not lost, pooled — the offset counts as error,
  ``√(mean² + std²)``; ``steady_mean`` and ``steady_std`` are its two parts;
  ``steady_rms_worst``: the worst translation axis (mm) and rotation axis (deg), and
  ``steady_rms_worst_trials`` the lowest and highest of the trials' own RMS on those two axes
  (the spread across trials, about the pooled figure);
- ``lag_s``: per trial the time shift ``τ`` that best lays the rig's path on the reference's,
  ``min_τ Σ |o_rig(t) − o_ref(t − τ)|²`` over the steady window (o: the frames' origins in W;
  none for a target at rest); mean and std over the trials not lost;
- ``lock_time_s``: per trial the time from which the error stays in the band (:mod:`.lock`);
  mean, std and max over the locked trials.

``lost_at_mm_s``: the lowest speed at which more than half the trials lost the object (none
if no speed did): the speed at which tracking is lost.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl
from scipy.optimize import minimize_scalar

from pipeline.geometry import AXES
from pipeline.tracking import lock
from pipeline.tracking.lock import LockConfig

LAG_BOUNDS_S = (-1.0, 2.0)


def speed_key(speed_mm_s: float) -> str:
    """A speed as it names a metrics entry (``0``, ``20``, ``12.5``)."""
    return f"{speed_mm_s:g}"


def lag_s(times_s: np.ndarray, rig_origins_mm: np.ndarray, trajectory: Any, transient_s: float) -> float | None:
    """The rig's lag (s) behind the reference over the steady window (None: a still target, or no window).

    ``rig_origins_mm`` (N, 3): the rig frame's origin in W at ``times_s`` (N,); ``trajectory``
    gives the reference's pose at any time (:mod:`pipeline.tracking.target`).
    """
    t = np.asarray(times_s, dtype=np.float64)
    keep = t >= transient_s
    if trajectory.speed_mm_s <= 0 or keep.sum() < 2:
        return None
    t, rig = t[keep], np.asarray(rig_origins_mm, dtype=np.float64)[keep]

    def cost(tau: float) -> float:
        ref = np.array([trajectory.pose_at(float(u)).translation_mm for u in t - tau])
        return float(np.mean(np.sum((rig - ref) ** 2, axis=1)))

    found = minimize_scalar(cost, bounds=LAG_BOUNDS_S, method="bounded", options={"xatol": 1e-4})
    return round(float(found.x), 6)


def _stats(values: list[float]) -> dict[str, float | None]:
    x = np.asarray([v for v in values if v is not None and np.isfinite(v)], dtype=np.float64)
    if not x.size:
        return {"mean": None, "std": None}
    return {"mean": round(float(x.mean()), 6), "std": round(float(x.std(ddof=1)) if x.size > 1 else 0.0, 6)}


def summarise_speed(frames: pl.DataFrame, trials: pl.DataFrame, cfg: LockConfig) -> dict[str, Any]:
    """One speed of one run: ``frames`` its per-frame rows, ``trials`` one row a trial
    (``trial, status, lock_time_s, lag_s``)."""
    n = trials.height
    outcomes = {o: int(trials.filter(pl.col("status") == o).height) for o in lock.OUTCOMES}
    kept = trials.filter(pl.col("status") != lock.LOST)["trial"].to_list()
    steady = frames.filter(pl.col("trial").is_in(kept) & (pl.col("time_s") >= cfg.transient_s))
    out: dict[str, Any] = {
        "trials": n,
        "converged_fraction": round(outcomes[lock.LOCKED] / n, 6) if n else 0.0,
        "outcomes": outcomes,
        "steady_frames": steady.height,
    }
    if steady.height:
        e = steady.select([f"error_{a}" for a in AXES]).to_numpy()
        mean, std = e.mean(axis=0), e.std(axis=0)
        rms = np.sqrt(np.mean(e**2, axis=0))
        out["steady_rms"] = {a: round(float(v), 6) for a, v in zip(AXES, rms)}
        out["steady_mean"] = {a: round(float(v), 6) for a, v in zip(AXES, mean)}
        out["steady_std"] = {a: round(float(v), 6) for a, v in zip(AXES, std)}
        worst = (int(np.argmax(rms[:3])), 3 + int(np.argmax(rms[3:])))
        out["steady_rms_worst"] = {
            "mm": round(float(rms[worst[0]]), 6),
            "deg": round(float(rms[worst[1]]), 6),
            "axes": [AXES[worst[0]], AXES[worst[1]]],
        }
        # each trial's RMS on those two axes: the spread of the trials about the pooled figure
        per_trial = [
            np.sqrt(np.mean(g.select([f"error_{AXES[i]}" for i in worst]).to_numpy() ** 2, axis=0))
            for _, g in steady.group_by("trial", maintain_order=True)
        ]
        out["steady_rms_worst_trials"] = {
            unit: {
                "min": round(float(min(t[j] for t in per_trial)), 6),
                "max": round(float(max(t[j] for t in per_trial)), 6),
            }
            for j, unit in enumerate(("mm", "deg"))
        }
    else:
        out["steady_rms"] = out["steady_mean"] = out["steady_std"] = dict.fromkeys(AXES)
        out["steady_rms_worst"] = {"mm": None, "deg": None, "axes": None}
        out["steady_rms_worst_trials"] = {u: {"min": None, "max": None} for u in ("mm", "deg")}
    kept_trials = trials.filter(pl.col("status") != lock.LOST)
    out["lag_s"] = _stats(kept_trials["lag_s"].to_list())
    locked = trials.filter(pl.col("status") == lock.LOCKED)["lock_time_s"].to_list()
    out["lock_time_s"] = {**_stats(locked), "max": round(float(max(locked)), 6) if locked else None}
    return out


def lost_at(speeds: dict[str, dict[str, Any]]) -> float | None:
    """The lowest speed (mm/s) at which more than half the trials were lost, or None."""
    for key, s in sorted(speeds.items(), key=lambda item: float(item[0])):
        if s["outcomes"][lock.LOST] * 2 > s["trials"]:
            return float(key)
    return None
