"""convergence_domains.<name> (the domain stage): every controller from the same start poses
at each ratio, figures per ratio."""

import json
import os

import pytest
from conftest import tiny_params_dict

from pipeline.config import parse_params
from pipeline.errors import ParamsError
from pipeline.stages.build import build
from pipeline.stages.domain import domain


def _params(**entry):
    d = tiny_params_dict()
    d["convergence_domains"] = {
        "points4": {
            "experiments": ["table1", "table1_ibvs"],
            "ratios": [1, 4],
            "trials": 3,
            "seed": 5,
            "budgets": [2, 6],
            "best": None,
            **entry,
        }
    }
    return parse_params(d)


@pytest.fixture
def in_project(trained_points4):
    cwd = os.getcwd()
    os.chdir(trained_points4)
    params = _params()
    build(params, ["points4_ibvs"])
    yield params
    os.chdir(cwd)


def test_domain_runs_each_controller_at_each_ratio_and_is_deterministic(in_project):
    first = domain(in_project, "points4", progress=False, workers=1)
    raw = open("data/metrics/domain/points4.json", "rb").read()
    again = domain(in_project, "points4", progress=False, workers=2)
    assert open("data/metrics/domain/points4.json", "rb").read() == raw and first == again
    assert first["ratios"] == [1.0, 4.0] and first["scene"] == "points4"
    assert {e: v["positioner"] for e, v in first["experiments"].items()} == {"table1": "points", "table1_ibvs": "ibvs"}
    assert {e: v["peer"] for e, v in first["experiments"].items()} == {"table1": False, "table1_ibvs": True}
    for e in first["experiments"].values():
        for r in ("1", "4"):
            assert list(e["ratios"][r]["budgets"]) == ["2", "6", "convergence"]
            assert {k: v for k, v in e["ratios"][r].items() if k != "budgets"} == e["ratios"][r]["budgets"]["6"]
            for f in e["ratios"][r]["budgets"].values():
                assert f["trials"] == 3 and sum(f["outcomes"].values()) == 3
                assert f["converged_fraction"] == f["outcomes"]["converged"] / 3
                assert set(f["rms"]) == {"tx", "ty", "tz", "rx", "ry", "rz"} and 0 <= f["arrived_fraction"] <= 1
            # two moves are too few for the network from 4 × its range; six are not fewer than two
            by_budget = e["ratios"][r]["budgets"]
            assert by_budget["6"]["converged_fraction"] >= by_budget["2"]["converged_fraction"]
    assert json.loads(raw) == first


def test_every_controller_of_a_domain_starts_from_the_same_poses(in_project):
    """The entry's seed, not each experiment's own, draws the starts: the first move's true pose agrees."""
    from pipeline import runner
    from pipeline.stages.domain import _with_starts
    from pipeline.stages.setups import experiment_setup

    firsts = []
    for e in ("table1", "table1_ibvs"):
        s = experiment_setup(_with_starts(in_project, e, [1.0, 4.0], 3, 5), e)
        firsts.append([t.displacement.tolist() for t in runner.starts(s)])
    assert firsts[0] == firsts[1]


def test_a_domain_over_two_scenes_or_unknown_experiments_is_refused():
    with pytest.raises(ParamsError, match="convergence_domains.points4.experiments: unknown"):
        _params(experiments=["table1", "nope"])
    with pytest.raises(ParamsError, match="convergence_domains.points4.best: 'table1_pbvs' is not one of"):
        _params(best="table1_pbvs")
    with pytest.raises(ParamsError, match="budgets: must increase"):
        _params(budgets=[6, 2])
    with pytest.raises(ParamsError, match="of several scenes"):
        _params(experiments=["table1", "table2"])
