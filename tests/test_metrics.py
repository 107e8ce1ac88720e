"""Trial summaries: trials that could not start are counted apart from those that diverged."""

import polars as pl
import pytest

from pipeline.geometry import AXES
from pipeline.metrics import summarise_trials, summary


def _trials(statuses: list[str], finals: list[float]) -> pl.DataFrame:
    rows = []
    for trial, (status, final) in enumerate(zip(statuses, finals)):
        moves = 1 if status == "no_start" else 3  # a trial that could not start has its first image only
        for move in range(moves):
            row = {
                "trial": trial,
                "move": move,
                "stage": "coarse",
                "status": status,
                "settled_move": 2,
                "image_error_px": 0.1,
                "switch_move": None,
            }
            row.update({f"true_{a}": (final if move == moves - 1 else 10.0) for a in AXES})
            rows.append(row)
    return pl.DataFrame(rows)


def test_no_start_is_counted_apart_and_both_fractions_are_given():
    s = summarise_trials(
        _trials(["converged", "diverged", "no_start", "no_start", "converged"], [0.1, 5.0, 40.0, 40.0, -0.1])
    )
    assert s["trials"] == 5 and s["started"] == 3
    assert s["outcomes"] == {
        "converged": 2,
        "extrapolated": 0,
        "uncertain": 0,
        "stalled": 0,
        "changed": 0,
        "max_moves": 0,
        "diverged": 1,
        "no_start": 2,
    }
    assert s["converged_fraction"] == pytest.approx(2 / 5)
    assert s["converged_fraction_of_started"] == pytest.approx(2 / 3)
    assert s["final_error"]["tx"]["mean"] == pytest.approx(0.0)  # over the converged trials only
    assert summary(s)["no_start"] == 2 and summary(s)["converged"] == pytest.approx(0.4)


def test_when_no_trial_could_start():
    s = summarise_trials(_trials(["no_start", "no_start"], [40.0, 40.0]))
    assert s["started"] == 0 and s["converged_fraction"] == 0.0 and s["converged_fraction_of_started"] is None
    assert s["final_error"]["tx"]["mean"] is None
