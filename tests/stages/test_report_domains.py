"""report: the best positioner of a convergence domain held against its single-law peers."""

from pipeline.stages.report import best_verdict

AXES = ("tx", "ty", "tz", "rx", "ry", "rz")


def _figures(converged: float, rms: float | None) -> dict:
    return {
        "converged_fraction": converged,
        "arrived_fraction": converged,
        "T_rms_mm": rms,
        "rms": dict.fromkeys(AXES, rms),
        "moves": 10.0,
    }


def _experiment(peer: bool, by_ratio: dict[str, tuple[float, float | None]]) -> dict:
    return {
        "positioner": "law" if peer else "net → law",
        "peer": peer,
        "ratios": {
            r: {"budgets": {b: _figures(c, rms) for b in ("10", "convergence")}} for r, (c, rms) in by_ratio.items()
        },
    }


def _result(best_at_3: float, best_rms: float) -> dict:
    return {
        "budgets": [10],
        "best": "best",
        "experiments": {
            "best": _experiment(
                False, {"1": (1.0, best_rms), "2": (0.9, 0.2), "3": (best_at_3, 0.2), "5": (0.0, None)}
            ),
            "photometric": _experiment(True, {"1": (1.0, 0.1), "2": (0.5, 0.1), "3": (0.3, 0.1), "5": (0.4, 0.1)}),
            "network": _experiment(False, {"1": (1.0, 2.0), "2": (1.0, 2.0), "3": (0.9, 2.0), "5": (0.8, 2.0)}),
        },
    }


def test_the_best_positioner_holds_against_the_peers_from_one_to_three_times_the_range():
    rows = best_verdict(_result(best_at_3=0.4, best_rms=0.105))
    assert "`photometric`" in rows[0] and "`network`" not in rows[0]  # only single-law peers are judged
    assert rows[-2] == "| 10 moves | +0% (ratio 1) | 1.05 (tx) | yes |"  # the smallest margin: a tie at 1 ×
    # 5 × the range is not judged: the peer's 40 % there against the best's 0 % does not count


def test_it_fails_on_a_lower_converged_fraction_or_a_larger_rms():
    assert best_verdict(_result(best_at_3=0.2, best_rms=0.105))[-2].endswith("| no |")
    assert best_verdict(_result(best_at_3=0.4, best_rms=0.12))[-2].endswith("| 1.20 (tx) | no |")


def test_an_entry_without_a_best_or_without_peers_has_no_verdict():
    result = _result(0.4, 0.1)
    assert best_verdict({**result, "best": None}) == []
    result["experiments"]["photometric"]["peer"] = False
    assert best_verdict(result) == []
