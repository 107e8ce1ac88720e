"""The gain schedule: how much of the estimated error each move corrects."""

from __future__ import annotations

from pipeline.servo.settings import ServoConfig


def gain_at(cfg: ServoConfig, move: int, settled_move: int | None) -> float:
    """The gain of the move made from image ``move``.

    ``gain`` until the stopping rule has fired; after it (trials that run on to
    ``max_moves``), ``settle_gain``, or ``settle_gain / (j + 1)`` for the j-th move since
    settling with the ``harmonic`` schedule (then the final pose is the running average of
    the estimates, a Robbins–Monro schedule).
    """
    if settled_move is None:
        return cfg.gain
    if cfg.settle_schedule == "harmonic":
        return cfg.settle_gain / (move - settled_move + 1)
    return cfg.settle_gain
