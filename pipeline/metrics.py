"""Summaries of servo trials in the DESIGN.md metrics shape.

Final-error statistics are over the *converged* trials (the stopping rule fired before the
move limit and the trial did not diverge); ``converged_fraction`` says how many those are of
all the trials, and ``outcomes`` counts every trial by status so nothing is hidden. A trial
that could not start (``no_start``: no usable view or no measurement at its start pose) is
counted apart: ``started`` is how many could, ``converged_fraction_of_started`` the share of
those that converged.

- ``final_error.<axis>``: true final pose minus the reference (mm, deg): signed mean, std
  (the paper's Tables 2–4 use the std as the error), mean absolute value, and
  ``rms = sqrt(mean² + std²)`` — what a user's robot sees: the offset that is the same in
  every trial counts as much as the spread;
- ``translation_error_mm`` / ``rotation_error_deg``: per trial the mean over the three axes
  of the absolute final error, then mean and std over trials (our reading of the paper's
  Table 1 "averages for the three coordinate axes");
- ``translation_norm_mm`` / ``rotation_angle_deg``: per trial the length of the final
  translation error and the angle of the final rotation error, then mean and std;
- ``final_spread.<axis>``: for an ensemble, the networks' disagreement (std of their
  estimates) at the final image, mean over the converged trials;
- ``image_error_px`` (``image_error_rms_grey`` for photometric servoing): the image error at
  the final image;
- ``movements``: moves made; ``settled_move``: the move at which the stopping rule fired
  (the same, unless the experiment runs every trial to ``max_moves`` as the paper's
  real-robot trials did);
- ``arrived_fraction`` (of all trials): the true final pose within params' ``arrival`` box
  (:mod:`pipeline.arrival`), whatever the outcome; ``gate``: the outcome against that truth —
  ``converged_arrived``, ``converged_not_arrived`` (the gate passed a trial that is not
  there), ``arrived_not_converged`` (it failed one that is).

:func:`stopped_at` replays a trials table at a smaller move budget, or stopped where each
trial's rule first fired (at convergence): equal budgets for every controller, from one run.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import polars as pl
from scipy.spatial.transform import Rotation

from pipeline.geometry import AXES
from pipeline.servo.outcome import NO_START, OUTCOMES, SETTLED_OUTCOMES


def _mean_std(x: np.ndarray) -> dict[str, Any]:
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return {"mean": None, "std": None}
    return {"mean": round(float(x.mean()), 6), "std": round(float(x.std(ddof=1)) if x.size > 1 else 0.0, 6)}


def _axis_stats(err: np.ndarray) -> dict[str, Any]:
    out = {}
    for i, a in enumerate(AXES):
        col = err[:, i] if len(err) else np.array([])
        stats = _mean_std(col)
        stats["abs_mean"] = round(float(np.abs(col).mean()), 6) if len(col) else None
        stats["rms"] = round(float(np.hypot(stats["mean"], stats["std"])), 6) if stats["mean"] is not None else None
        out[a] = stats
    return out


def rotation_angles_deg(rotations_deg: np.ndarray) -> np.ndarray:
    """The angle (deg) of each rotation ``(rx, ry, rz)`` (N, 3) of the displacement convention."""
    from pipeline.geometry import EULER_SEQUENCE

    if not len(rotations_deg):
        return np.array([])
    return np.degrees(Rotation.from_euler(EULER_SEQUENCE, rotations_deg, degrees=True).magnitude())


def summarise_trials(trials: pl.DataFrame) -> dict[str, Any]:
    """Metrics of one group of trials (one generalisation ratio): ``trials`` is the per-move table.

    Two-stage trials (a ``stage`` column with coarse and fine rows) also get
    ``coarse_final_error``: the error where the coarse stage handed over, per axis.
    """
    ordered = trials.with_columns((pl.col("stage") == "fine").cast(pl.Int8).alias("_fine")).sort(
        ["trial", "move", "_fine"]
    )
    final = ordered.group_by("trial", maintain_order=True).last()
    n = final.height
    ok = final.filter(pl.col("status") == "converged")
    err = ok.select([f"true_{a}" for a in AXES]).to_numpy()
    outcomes = {s: int(final.filter(pl.col("status") == s).height) for s in OUTCOMES}
    started = n - outcomes[NO_START]
    out: dict[str, Any] = {
        "trials": n,
        "converged_fraction": round(ok.height / n, 6) if n else 0.0,
        "started": started,
        "converged_fraction_of_started": round(ok.height / started, 6) if started else None,
        "outcomes": outcomes,
    }
    if "arrived" in final.columns:  # the truth beside the gate's verdict
        there = final["arrived"].fill_null(False).to_numpy().astype(bool)
        passed = (final["status"] == "converged").to_numpy()
        out["arrived_fraction"] = round(float(there.sum()) / n, 6) if n else 0.0
        out["gate"] = {
            "converged_arrived": int((passed & there).sum()),
            "converged_not_arrived": int((passed & ~there).sum()),
            "arrived_not_converged": int((~passed & there).sum()),
        }
    out["final_error"] = _axis_stats(err)
    spread_cols = [f"spread_{a}" for a in AXES]
    if (
        ok.height
        and all(c in ok.columns for c in spread_cols)
        and ok.select(spread_cols).null_count().sum_horizontal()[0] == 0
    ):
        # an ensemble's networks' disagreement at the final image: the figure's spread across networks
        spread = ok.select(spread_cols).to_numpy()
        out["final_spread"] = {a: round(float(spread[:, i].mean()), 6) for i, a in enumerate(AXES)}
    if ordered.filter(pl.col("stage") == "fine").height:
        ok_trials = ok["trial"].to_list()
        handover = (
            ordered.filter((pl.col("stage") == "coarse") & pl.col("trial").is_in(ok_trials))
            .group_by("trial", maintain_order=True)
            .last()
        )
        out["coarse_final_error"] = _axis_stats(handover.select([f"true_{a}" for a in AXES]).to_numpy())
        out["switch_move"] = _mean_std(ok["switch_move"].to_numpy().astype(float) if ok.height else np.array([]))
    out["translation_error_mm"] = _mean_std(np.abs(err[:, :3]).mean(axis=1) if len(err) else np.array([]))
    out["rotation_error_deg"] = _mean_std(np.abs(err[:, 3:]).mean(axis=1) if len(err) else np.array([]))
    out["translation_norm_mm"] = _mean_std(np.linalg.norm(err[:, :3], axis=1) if len(err) else np.array([]))
    out["rotation_angle_deg"] = _mean_std(rotation_angles_deg(err[:, 3:]))
    for key in ("translation_norm_mm", "rotation_angle_deg"):
        sq = np.linalg.norm(err[:, :3], axis=1) if key.startswith("translation") else rotation_angles_deg(err[:, 3:])
        out[key]["rms"] = round(float(np.sqrt(np.mean(sq**2))), 6) if len(err) else None
    for name in ("image_error_px", "image_error_rms_grey"):  # points and descriptors, or photometric
        if name in ok.columns:
            out[name] = _mean_std(ok[name].to_numpy() if ok.height else np.array([]))
    out["movements"] = _mean_std(ok["move"].to_numpy() if ok.height else np.array([]))
    # the move at which the stopping rule fired (equals movements unless trials ran on)
    out["settled_move"] = _mean_std(ok["settled_move"].to_numpy().astype(float) if ok.height else np.array([]))
    return out


def summary(stats: dict[str, Any]) -> dict[str, Any]:
    """The few figures of one ratio's statistics that ``dvc metrics show`` lists.

    ``converged`` (fraction of all trials), ``no_start`` (trials that could not start),
    ``T_rms_mm`` and ``R_rms_deg`` (root mean square over the
    converged trials of the final translation's length and rotation's angle: the offset that
    is the same in every trial counted as much as the spread) and ``moves`` (mean).
    """
    out = {
        "converged": stats["converged_fraction"],
        "no_start": stats["outcomes"][NO_START],
        "T_rms_mm": stats["translation_norm_mm"]["rms"],
        "R_rms_deg": stats["rotation_angle_deg"]["rms"],
        "moves": stats["movements"]["mean"],
    }
    if "arrived_fraction" in stats:
        out["arrived"] = stats["arrived_fraction"]
    return out


def stopped_at(trials: pl.DataFrame, budget: int | None, at_convergence: bool = False) -> pl.DataFrame | None:
    """The trials table as it would read had every trial stopped after at most ``budget``
    moves (counted from the start, whatever the stage; None: no budget) and, with
    ``at_convergence``, where its last stage's stopping rule first fired (no running on);
    None if some trial cannot be replayed so (it ended at its own, smaller move limit).

    Each trial's rows up to the move it stops at are kept and its ``status`` re-decided as the
    loop would have: a trial that ended there keeps its outcome; one cut short is its
    ``verdict`` at that image if its last stage's rule had fired by then, else ``max_moves``.
    Needs the columns the evaluate stage writes (``verdict``, ``move_limit``).
    """
    ordered = trials.with_columns((pl.col("stage") == "fine").cast(pl.Int8).alias("_fine")).sort(
        ["trial", "move", "_fine"]
    )
    parts = []
    for _, rows in ordered.group_by(["trial"], maintain_order=True):
        moves = rows["move"].to_list()
        last = rows.row(rows.height - 1, named=True)
        settled, end = last["settled_move"], moves[-1]
        stop = settled if at_convergence and settled is not None and settled < end else end
        if budget is not None:
            if stop > budget:
                stop = budget
            elif stop == end and end < budget and last["move_limit"]:
                return None  # it stopped at its own, smaller limit: what it would do next is not known
        if stop == end:
            parts.append(rows)
            continue
        kept = rows.head(sum(1 for m in moves if m <= stop))
        row = kept.row(kept.height - 1, named=True)
        fired = settled is not None and settled <= stop and row["stage"] == last["stage"]
        status = row["verdict"] if fired and row["verdict"] in SETTLED_OUTCOMES else "max_moves"
        parts.append(kept.with_columns(pl.lit(status).alias("status")))
    if not parts:
        return trials.head(0)
    return pl.concat(parts, how="vertical_relaxed").drop("_fine")
