"""Augmented datasets (issue 29): each sample's own perturbation, drawn from spans that leave out
everything the ablation entries test, so that no tested perturbation is in a training set."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import yaml
from conftest import ROOT

from pipeline.camera import StereoRig
from pipeline.config import load_params
from pipeline.perturbations.augment import AugmentationConfig, draw_from, draw_plan
from pipeline.perturbations.lighting import Light
from pipeline.scenes import build_scene

PARAMS = load_params(ROOT / "params.yaml")
RIG = StereoRig.from_config(PARAMS.camera)
# what a tested plate must stay clear of, in distance or in grey, and a tested light in direction
PLATE_CLEAR_MM, PLATE_CLEAR_GREY, LIGHT_CLEAR_DEG = 10.0, 10.0, 8.0  # azimuth gaps of ±15° at elevation ≤ 55°


def entry_perturbations() -> set[str]:
    """Every perturbation an ablation entry or an experiment's trials run under, or a dataset is
    acquired under (its reference), by name."""
    names = {e.perturbation for e in PARAMS.all_experiments().values()} | {
        d.perturbation for d in PARAMS.datasets.values()
    }
    entries = yaml.safe_load((ROOT / "ablations.yaml").read_text())["ablations"]
    for entry in entries.values():
        for overrides in entry["variants"].values():
            for o in overrides:
                m = re.fullmatch(r"\+*[\w.]+\.perturbation=(\w+)", o)
                if m:
                    names.add(m.group(1))
    return names - {"unperturbed"}


def _angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(float(np.clip(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)), -1, 1))))


def test_spans_are_drawn_from_uniformly_over_their_union():
    rng = np.random.default_rng(0)
    x = np.array([draw_from(rng, [[0.0, 1.0], [3.0, 5.0]]) for _ in range(3000)])
    assert ((x >= 0) & (x <= 1) | (x >= 3) & (x <= 5)).all()
    assert abs((x <= 1).mean() - 1 / 3) < 0.04  # by length
    assert draw_from(rng, [[2.0, 2.0]]) == 2.0


def test_a_plan_is_its_seeds_and_each_component_draws_alone():
    cfg = PARAMS.augmentation("robust_valve")
    scene = build_scene(PARAMS.scene("valve"))
    a = draw_plan(cfg, 41, 60, scene, RIG, "t")
    b = draw_plan(cfg, 41, 60, scene, RIG, "t")
    assert [d.light.key if d.light else None for d in a.draws] == [d.light.key if d.light else None for d in b.draws]
    assert a.occluder_configs == b.occluder_configs and a.defects == b.defects
    # without the occluders, the other components draw exactly the same
    c = draw_plan(AugmentationConfig.model_validate({**cfg.model_dump(), "occluder": None}), 41, 60, scene, RIG, "t")
    assert [d.defects for d in c.draws] == [d.defects for d in a.draws]
    assert [d.outside_fraction for d in c.draws] == [d.outside_fraction for d in a.draws]
    shares = {k: np.mean([getattr(d, k) is not None for d in a.draws]) for k in ("occluder", "defects", "light")}
    assert 0.2 < shares["occluder"] < 0.8 and 0.05 < shares["light"] < 0.6
    assert draw_plan(cfg, 42, 60, scene, RIG, "t").occluder_configs != a.occluder_configs  # another dataset


@pytest.mark.parametrize("dataset", sorted(n for n, d in PARAMS.datasets.items() if d.augment != "none"))
def test_no_augmented_sample_is_drawn_under_what_an_entry_tests(dataset):
    ds = PARAMS.datasets[dataset]
    cfg = PARAMS.augmentation(ds.augment)
    plan = draw_plan(cfg, ds.seed, ds.train + ds.test, build_scene(PARAMS.scene(ds.scene)), RIG, dataset)
    tested = [PARAMS.perturbation(n) for n in sorted(entry_perturbations())]
    plates = [p.occluder for p in tested if p.occluder is not None]
    lights = [p.lighting for p in tested if p.lighting is not None]
    flaws = [p.defects for p in tested if p.defects is not None]
    assert plates and lights and flaws  # the entries do test each kind
    drawn = [o for o in plan.occluder_configs if o is not None]
    assert drawn
    for o in drawn:
        for t in plates:
            assert abs(o.distance_mm - t.distance_mm) >= PLATE_CLEAR_MM or abs(o.grey - t.grey) >= PLATE_CLEAR_GREY, (
                o,
                t,
            )
            assert o.seed != t.seed
    directions = [d.light.direction for d in plan.draws if d.light is not None]
    assert directions
    for t in lights:
        toward = Light.from_angles(t.azimuth_deg, t.elevation_deg, t.ambient, t.diffuse).direction
        assert min(_angle_deg(d, toward) for d in directions) >= LIGHT_CLEAR_DEG, t
    assert plan.defects and {d.seed for d in plan.defects}.isdisjoint({f.seed for f in flaws})
    # and the seeds the augmentation draws from are none of the tested components'
    seeds = {c.seed for p in tested for c in (p.occluder, p.defects, p.lighting, p.start) if c is not None}
    assert cfg.seed not in seeds


def _span_fields() -> list[tuple[str, str]]:
    """Every (component, field) of ``AugmentationConfig`` that holds a span list."""
    cfg = PARAMS.augmentation("robust_valve").model_dump()
    return [
        (component, name)
        for component, fields in cfg.items()
        if isinstance(fields, dict)
        for name, value in fields.items()
        if isinstance(value, list) and value and isinstance(value[0], list)
    ]


@pytest.mark.parametrize(("component", "name"), _span_fields())
def test_every_span_refuses_a_reversed_interval(component, name):
    cfg = PARAMS.augmentation("robust_valve").model_dump()
    lo, hi = cfg[component][name][0]
    assert lo < hi
    cfg[component][name] = [[hi, lo]]
    with pytest.raises(ValueError, match=rf"{component}\.{name}\.0\n.*has lo > hi"):
        AugmentationConfig.model_validate(cfg)
