"""Trial summaries: trials that could not start are counted apart from those that diverged."""

import numpy as np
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
        "aliased": 0,
        "unsettled": 0,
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


def test_arrived_and_the_gate_beside_the_outcomes():
    t = _trials(["converged", "converged", "stalled", "max_moves"], [0.1, 5.0, 0.1, 9.0])
    t = t.with_columns((pl.col("true_tx").abs() < 1.0).alias("arrived"))
    s = summarise_trials(t)
    assert s["arrived_fraction"] == pytest.approx(0.5)
    assert s["gate"] == {"converged_arrived": 1, "converged_not_arrived": 1, "arrived_not_converged": 1}
    assert summary(s)["arrived"] == pytest.approx(0.5)


def test_a_run_replayed_at_a_smaller_budget_is_the_run_made_with_it(tmp_path):
    """``stopped_at``: a run allowed 12 moves, cut at 4 (or stopped where its rule fired), gives
    the same final rows and outcomes as runs made with those limits."""
    from controllers_helpers import noise_free_robot, points4_scene, rig

    from pipeline.camera import SensorModel
    from pipeline.controllers.ibvs import PointIBVS
    from pipeline.metrics import stopped_at
    from pipeline.robots.sim import SimRobot
    from pipeline.servo.loop import place_robot, run_trial, step_row
    from pipeline.servo.settings import ServoConfig

    the_rig, scene = rig(), points4_scene()
    ibvs = PointIBVS(noise_free_robot(scene, the_rig).capture().images, the_rig, scene.keypoints_mm())

    def table(cfg: ServoConfig) -> pl.DataFrame:
        rows = []
        for trial, start in enumerate([[20.0, -10.0, 30.0, 1.0, -2.0, 1.5], [-30.0, 25.0, -20.0, -2.0, 1.0, -1.0]]):
            robot = SimRobot(scene, the_rig, SensorModel(2.0, 0.02, 2.0), 0.02, 0.005, seed=trial)
            place_robot(robot, np.array(start), 750.0)
            r = run_trial(robot, ibvs, cfg, 750.0)
            for step in r.steps:
                rows.append(
                    {"trial": trial, **step_row(step), "arrived": False, "status": r.status}
                    | {"settled_move": r.settled_move, "switch_move": None, "move_limit": r.move_limit}
                )
        return pl.DataFrame(rows, infer_schema_length=None)

    def finals(t: pl.DataFrame) -> list[tuple]:
        last = t.sort(["trial", "move"]).group_by("trial", maintain_order=True).last()
        return list(zip(last["move"], last["status"], last["true_tx"], last["true_rz"]))

    run_on = ServoConfig(gain=0.5, run_to_max_moves=True, settle_gain=0.5, max_moves=12)
    long = table(run_on)
    assert finals(stopped_at(long, 4)) == finals(table(run_on.model_copy(update={"max_moves": 4})))
    stopped = run_on.model_copy(update={"run_to_max_moves": False})
    assert finals(stopped_at(long, 12, at_convergence=True)) == finals(table(stopped))
    short = table(run_on.model_copy(update={"max_moves": 4}))
    assert stopped_at(short, 12) is None  # what it would have done after its own limit is not known
