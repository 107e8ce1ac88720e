"""The sweep's task graph (pipeline/ablations/graph.py) and --scheduler's syntax: no Dask run here."""

from __future__ import annotations

import pytest
import yaml
from conftest import ROOT

from pipeline.ablations.cluster import parse_scheduler
from pipeline.ablations.definitions import load_plan
from pipeline.ablations.graph import load_stages, plan_builds, upstream
from pipeline.errors import AblationError


@pytest.fixture(scope="module")
def graph():
    plan, _ = load_plan(ROOT / "ablations.yaml", ROOT / "params.yaml")
    stages = load_stages(ROOT)
    base = yaml.safe_load((ROOT / "params.yaml").read_text())
    return plan, stages, plan_builds(stages, base, list(plan.variants))


def test_upstream_lists_each_stage_after_what_it_needs(graph):
    _, stages, _ = graph
    assert upstream(stages, "evaluate@table3_valve") == [
        "acquire@valve",
        "featurize@valve",
        "train@valve_moments",
        "evaluate@table3_valve",
    ]


def test_each_variant_reruns_what_its_overrides_touch(graph):
    _, _, builds = graph
    assert builds.reruns["hidden_valve-h10"] == ("train@valve_moments", "evaluate@table3_valve")
    assert builds.reruns["occlusion_valve-occ10"] == ("evaluate@table3_valve",)
    assert all(builds.reruns[e] for e in builds.reruns)  # every variant changes something


def test_variants_that_rerun_a_stage_alike_wait_for_one_build_of_it(graph):
    plan, _, builds = graph
    n = [v.exp_name for v in plan.of("training_set_valve")]
    acquisitions = [b for b in builds.shared.values() if b.stage == "acquire@valve" and n[0] in b.users]
    assert len(acquisitions) == 1 and set(acquisitions[0].users) == set(n)
    (features,) = [b for b in builds.shared.values() if b.stage == "featurize@valve" and n[0] in b.users]
    assert features.needs == (acquisitions[0].key,)  # built after the acquisition it reads
    assert set(builds.needs[n[0]]) == {acquisitions[0].key, features.key}
    assert not builds.needs["hidden_valve-h10"]  # its network is its own


@pytest.mark.parametrize(
    "text, parsed",
    [("local", ("local", None)), ("local:3", ("local", 3)), ("tcp://10.0.0.5:8786", ("tcp://10.0.0.5:8786", None))],
)
def test_scheduler_syntax(text, parsed):
    assert parse_scheduler(text) == parsed


@pytest.mark.parametrize("text", ["local:0", "local:x", "nonsense"])
def test_a_bad_scheduler_is_one_line(text):
    with pytest.raises(AblationError, match=f"--scheduler {text}: "):
        parse_scheduler(text)
