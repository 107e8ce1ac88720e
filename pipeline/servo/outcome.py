"""How a trial ends: the outcome vocabulary and the decisions that pick one.

- ``converged``: the stopping rule fired (before the move limit, or earlier in a trial that
  runs on to it) and the positioner's final input lies on its training data;
- ``extrapolated``: the rule fired, but the network's input is off its training data: the loop
  stalled at a false fixed point of the network's extrapolation, not at the reference;
- ``uncertain``: the rule fired on the training data, but the ensemble's networks disagree
  there far more than they do about the reference: images like none they were shown;
- ``stalled``: the rule fired, but the image is still far from the reference image (the
  residual several times what it is at the reference): a local minimum of an analytic law;
- ``changed``: the rule fired, but too few of the positioner's reference features (its
  correlation windows) are still seen alike and agree with the others: the scene is not the
  one the reference shows (an occluder over most of it, a part changed), so the positioner
  cannot vouch for the pose it settled at;
- ``aliased``: the rule fired and enough features agree, but too few of those that agree have
  their best match over the whole image where the law found them: the law locked onto a repeat
  of the part's pattern (a period away), not the reference;
- ``unsettled``: the rule fired and the trial ran on, but the law's estimates since then keep
  pointing one way (their mean many standard errors from zero on some axis), or its image
  error at the end is far above the law's noise: the pose was still moving, toward the
  reference or away from it, when the trial ended;
- ``max_moves``: the rule never fired;
- ``diverged``: the object was lost, the estimate was not finite, a step exceeded the safety
  limits, the image error grew past ``divergence_factor`` × its initial value, or the robot
  had no view after a move;
- ``no_start``: the trial could not start: at its start pose the robot had no usable view, or
  the positioner no measurement (no descriptor, lost features) — before any move was made.
  It is counted apart from ``diverged``, which a trial reaches while servoing.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from pipeline.servo.settings import ServoConfig

CONVERGED, EXTRAPOLATED, UNCERTAIN, STALLED, MAX_MOVES, DIVERGED = (
    "converged",
    "extrapolated",
    "uncertain",
    "stalled",
    "max_moves",
    "diverged",
)
NO_START = "no_start"
CHANGED = "changed"
ALIASED = "aliased"
UNSETTLED = "unsettled"
OUTCOMES = (CONVERGED, EXTRAPOLATED, UNCERTAIN, STALLED, CHANGED, ALIASED, UNSETTLED, MAX_MOVES, DIVERGED, NO_START)
# The outcomes of a trial whose rule fired: converged, or a check that failed there.
SETTLED_OUTCOMES = (CONVERGED, EXTRAPOLATED, UNCERTAIN, STALLED, CHANGED, ALIASED, UNSETTLED)
# The estimates since the rule fired that the drift check needs: fewer say nothing.
MIN_DRIFT_ESTIMATES = 5
AXES = ("tx", "ty", "tz", "rx", "ry", "rz")


def growth_reason(
    cfg: ServoConfig, moves_made: int, image_error: float, initial_error: float, unit: str = "px"
) -> str | None:
    """Why the trial diverged by image-error growth, or None (checked from the second move on).

    An initial error below 1 (px, or grey level) counts as 1, so noise at the reference is not
    divergence."""
    if moves_made >= 2 and image_error > cfg.divergence_factor * max(initial_error, 1.0):
        return f"image error grew to {image_error:.1f} {unit} from {initial_error:.1f} {unit}"
    return None


def settled_outcome(
    cfg: ServoConfig,
    input_distance_q99: float | None,
    settled: str,
    spread_q99: float | None = None,
    residual_q99: float | None = None,
    agreement: float | None = None,
    global_match: float | None = None,
    drift: tuple[float, int] | None = None,
    image_error: tuple[float, str] | None = None,
) -> tuple[str, str]:
    """A settled trial's outcome: converged, unless the network's input is off its training data
    or its networks disagree.

    ``input_distance_q99`` is the positioner's distance from its training inputs in units of
    the test split's 99th percentile; ``spread_q99`` its networks' disagreement in units of its
    99th percentile about the reference (either None: a positioner without one);
    ``residual_q99`` an analytic law's image residual over its 99th percentile at the
    reference; ``agreement`` the share of its reference features still seen alike and agreeing;
    ``global_match`` the share of those whose best match over the whole image is where they
    were found; ``drift`` the largest one-sample t statistic of the law's estimates since
    the rule fired, and its axis (0–5, :func:`drift_t`); ``image_error`` the law's image
    error at this image and its unit.
    """
    limit = cfg.max_input_distance_q99
    if limit is not None and input_distance_q99 is not None and input_distance_q99 > limit:
        return EXTRAPOLATED, (
            f"settled where the network extrapolates: its input is {input_distance_q99:.2f} × "
            f"the test split's 99th-percentile distance from the training inputs "
            f"(limit {limit:g}); {settled}"
        )
    limit = cfg.max_spread_q99
    if limit is not None and spread_q99 is not None and spread_q99 > limit:
        return UNCERTAIN, (
            f"settled where the networks disagree: {spread_q99:.2f} × their 99th-percentile "
            f"disagreement about the reference (limit {limit:g}); {settled}"
        )
    limit = cfg.max_residual_q99
    if limit is not None and residual_q99 is not None and residual_q99 > limit:
        return STALLED, (
            f"settled far from the reference image: its residual is {residual_q99:.2f} × its "
            f"99th percentile at the reference (limit {limit:g}); {settled}"
        )
    limit = cfg.min_agreement
    if limit is not None and agreement is not None and agreement < limit:
        return CHANGED, (
            f"settled where {agreement:.0%} of the reference's features are seen alike and agree "
            f"(at least {limit:.0%}): the scene is not the reference's; {settled}"
        )
    limit = cfg.min_global_match
    if limit is not None and global_match is not None and global_match < limit:
        return ALIASED, (
            f"settled where {global_match:.0%} of the features that agree are found there again "
            f"when searched over the whole image (at least {limit:.0%}): the law locked onto a "
            f"repeat of the part's pattern; {settled}"
        )
    limit = cfg.max_drift_t
    if limit is not None and drift is not None and drift[0] > limit:
        return UNSETTLED, (
            f"settled, but the law's estimates since then keep pointing one way: their mean on "
            f"{AXES[drift[1]]} is {drift[0]:.1f} standard errors from zero (at most {limit:g}); "
            f"the pose was still moving; {settled}"
        )
    limit = cfg.max_end_image_error
    if limit is not None and image_error is not None and image_error[0] > limit:
        return UNSETTLED, (
            f"settled, but its image error here is {image_error[0]:.2f} {image_error[1]} (at most "
            f"{limit:g}): not at the law's fixed point; {settled}"
        )
    return CONVERGED, settled


def drift_t(estimates) -> tuple[float, int] | None:
    """The largest |t| of a one-sample t test that the estimates' mean is zero, axis by axis,
    and its axis, over ``estimates`` (K, 6), the law's estimates at the images since its rule
    fired; None for fewer than :data:`MIN_DRIFT_ESTIMATES`. An axis whose estimates do not vary
    counts as 0 if they are all zero, else as an infinite t."""
    e = np.asarray(estimates, dtype=np.float64)
    if len(e) < MIN_DRIFT_ESTIMATES:
        return None
    varies = np.ptp(e, axis=0) > 0
    t = np.where(np.all(e == 0, axis=0), 0.0, np.inf)  # the axes whose estimates do not vary
    if varies.any():
        t[varies] = np.abs(stats.ttest_1samp(e[:, varies], 0.0, axis=0).statistic)
    axis = int(np.argmax(t))
    return float(t[axis]), axis


def finite(values) -> bool:
    return all(math.isfinite(float(v)) for v in values)
