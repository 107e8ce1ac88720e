"""``servo``: the settings of the look-and-move loop (the top-level ``servo`` section of
params.yaml holds every default; an experiment's ``servo`` overrides some of them)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from pipeline.settings import Section


class ServoConfig(Section):
    """The look-and-move loop of section 2.3: gains, stopping rule, outcome checks, safety limits."""

    gain: float = Field(1.0, gt=0, le=2)
    # Frames captured at each pose, their commands averaged into the move (1: the paper's one
    # image a move): standing still, K frames divide the image noise's share of a move by √K.
    frames_per_move: int = Field(1, ge=1, le=64)
    max_moves: int = Field(50, ge=1, le=10_000)
    # mean_offset_change: the paper's rule; cost_change: the law's own cost (an analytic peer's
    # mean squared feature error) fell by less than cost_change_threshold of itself since the
    # previous image; max_moves: no rule, every trial makes max_moves.
    stop_rule: Literal["mean_offset_change", "cost_change", "max_moves"] = "mean_offset_change"
    stop_threshold: float = Field(0.001, gt=0, le=1000)  # the paper's 0.001 px
    cost_change_threshold: float = Field(0.01, gt=0, lt=1)  # relative decrease of the cost (cost_change)
    # Under sensor noise the change of the mean offset never settles below the paper's
    # 0.001 px; a trial also stops once that change has not decreased for stall_moves
    # consecutive moves ("no further convergence could be observed", paper §3.4).
    # 0 keeps the paper's rule alone.
    stall_moves: int = Field(1, ge=0, le=100)
    # The paper's real-robot trials made a fixed number of moves (10) whatever the rule said;
    # then the rule only marks when a trial settled, and the trial goes on to max_moves.
    run_to_max_moves: bool = False
    # Gain for the moves made after the rule fired (run_to_max_moves): below 1 the loop
    # averages successive noisy estimates instead of chasing each one.
    settle_gain: float = Field(1.0, gt=0, le=2)
    # "harmonic": the j-th move after settling uses settle_gain / (j + 1), so the final pose is
    # the running average of the estimates (a Robbins–Monro schedule); "constant": settle_gain.
    settle_schedule: Literal["constant", "harmonic"] = "constant"
    # Subtract the positioner's estimate at the reference itself, so that the loop's fixed
    # point is where the descriptors equal the reference's, not wherever the network happens
    # to output zero (false: the paper's servo).
    subtract_reference_estimate: bool = False
    divergence_factor: float = Field(4.0, gt=1, le=1e6)  # image error growth that counts as divergence
    # A settled trial is only "converged" if the network's final input lies among the inputs
    # it was trained on: its distance to the nearest training input (standardised inputs), in
    # units of the 99th percentile of that distance over the test split, is at most this.
    # Beyond, the network extrapolates and the loop has stalled at a false fixed point: the
    # trial ends as "extrapolated". null: no check (the paper's servo).
    max_input_distance_q99: float | None = Field(1.0, gt=0, le=1e6)
    # A settled trial whose positioner disagrees with itself (an ensemble's networks) more than
    # this × their usual disagreement about the reference (its 99th percentile, stored by train)
    # is "uncertain", not converged: the networks were not shown such images. null: no check.
    max_spread_q99: float | None = Field(2.0, gt=0, le=1e6)
    # A settled trial whose image residual is more than this × its 99th percentile at the
    # reference (a photometric law, stored by build) is "stalled": a local minimum of the law,
    # not the reference. null: no check.
    max_residual_q99: float | None = Field(3.0, gt=0, le=1e6)
    # A settled trial is "changed", not converged, when less than this share of the positioner's
    # reference features (a windows law's correlation windows) are still found, look like their
    # templates and agree with the others' motion: the scene no longer is the reference's, and
    # the positioner cannot say it reached it. null: no check.
    min_agreement: float | None = Field(None, gt=0, le=1)
    # A settled trial is "aliased", not converged, when less than this share of the windows that
    # agree have their best match over the whole image within global_match_px of where the
    # law's local search found them (pipeline/controllers/global_match.py): the law locked onto
    # a repeat of the part's pattern, not the reference. null: no check.
    min_global_match: float | None = Field(None, gt=0, le=1)
    global_match_px: float = Field(2.0, gt=0, le=64)
    # A settled trial that runs on (run_to_max_moves) is "unsettled", not converged, when the
    # law's estimates since its rule fired keep pointing one way: on some axis their mean is
    # more than this many standard errors from zero (a one-sample t statistic over at least
    # MIN_DRIFT_ESTIMATES of them). The pose was still moving when the trial ended, as where a
    # law reads a weakly seen direction's error several times too small and its gain decays
    # (settle_schedule harmonic) before it gets there. null: no check.
    max_drift_t: float | None = Field(None, gt=0, le=1e6)
    # A settled trial is also "unsettled" when its image error at the image it is judged at is
    # more than this (the law's unit: px for a windows law): the rule fired at a stall on the
    # way, and the trial is not at the law's fixed point whatever its estimates since then
    # average to (as ViSP's servo loops stop on ‖e‖ < ε). null: no check.
    max_end_image_error: float | None = Field(None, gt=0, le=1e6)
    max_step_mm: float = Field(400.0, gt=0, le=10_000)  # a commanded step beyond these is refused
    max_step_deg: float = Field(45.0, gt=0, le=180)
