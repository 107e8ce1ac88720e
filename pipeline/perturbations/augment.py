"""``augmentations.<name>``: a dataset's samples each under a perturbation of their own (issue 29).

A dataset with ``augment: <name>`` records its reference frame and its captures about the
reference under its own ``perturbation``, as any dataset does; each of its ``train`` and
``test`` samples then gets a draw of its own from this entry's seed (with the dataset's seed:
two datasets draw apart), each component independently with its ``probability``:

- ``occluder``: a plate fixed in the world (:mod:`.occluder`), its ``fraction`` of the object's
  image, ``shape``, ``distance_mm`` and ``grey`` drawn from the spans given, its place from a
  seed of its own;
- ``defects``: one of ``draws`` flawed parts (:mod:`.defects`), each a random non-empty subset
  of ``items`` with sizes drawn from the spans (a pool: a flawed cylinder head takes a
  second to build);
- ``lighting``: a directional light (:mod:`.lighting`), its ``azimuth_deg``,
  ``elevation_deg``, ``ambient`` and ``diffuse`` drawn from the spans;
- ``start``: the sample's pose pushed sideways until ``outside_fraction`` of the object's
  image is out of view (:mod:`.starts`), along a direction of its own.

A span list ``[[a, b], [c, d], …]`` is drawn from uniformly over the union of its intervals:
gaps keep out the values the ablation entries test (docs/robustness.md says which; a test
checks them), so that no tested perturbation is in a training set. ``none`` (every component
null) is the default: the paper's training data.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, Field

from pipeline.camera import StereoRig
from pipeline.perturbations.defects import DefectKind, DefectsConfig
from pipeline.perturbations.lighting import Light
from pipeline.perturbations.occluder import Occluder, OccluderConfig, ReferenceView, place_occluder
from pipeline.settings import MAX_SEED, Section

MAX_SPANS = 16  # intervals a span list may give


def _ordered(interval: list[float]) -> list[float]:
    lo, hi = interval
    if lo > hi:
        raise ValueError(f"interval [{lo:g}, {hi:g}] has lo > hi")
    return interval


_PAIR = Field(min_length=2, max_length=2)  # one interval [lo, hi]
_ORDERED = AfterValidator(_ordered)

# the spans of each drawn value: within the bounds of the perturbation it is drawn for
Fraction = Annotated[list[Annotated[float, Field(gt=0, le=0.95)]], _PAIR, _ORDERED]  # of the object's image
DistanceMm = Annotated[list[Annotated[float, Field(gt=10, le=10_000)]], _PAIR, _ORDERED]
Grey = Annotated[list[Annotated[float, Field(ge=0, le=255)]], _PAIR, _ORDERED]
ScratchLengthMm = Annotated[list[Annotated[float, Field(gt=0, le=500)]], _PAIR, _ORDERED]
ScratchWidthMm = Annotated[list[Annotated[float, Field(gt=0, le=20)]], _PAIR, _ORDERED]
ChipMm = Annotated[list[Annotated[float, Field(gt=0, le=100)]], _PAIR, _ORDERED]
StainDiameterMm = Annotated[list[Annotated[float, Field(gt=0, le=500)]], _PAIR, _ORDERED]
StainContrast = Annotated[list[Annotated[float, Field(gt=0, le=1)]], _PAIR, _ORDERED]
AzimuthDeg = Annotated[list[Annotated[float, Field(ge=-180, le=180)]], _PAIR, _ORDERED]
ElevationDeg = Annotated[list[Annotated[float, Field(ge=5, le=90)]], _PAIR, _ORDERED]
Ambient = Annotated[list[Annotated[float, Field(ge=0, le=2)]], _PAIR, _ORDERED]
Diffuse = Annotated[list[Annotated[float, Field(ge=0, le=4)]], _PAIR, _ORDERED]


def draw_from(rng: np.random.Generator, spans: list[list[float]]) -> float:
    """A value uniform over the union of the intervals ``spans`` (a point interval: that value)."""
    lengths = np.array([hi - lo for lo, hi in spans], dtype=np.float64)
    total = lengths.sum()
    k = int(rng.choice(len(spans), p=lengths / total)) if total > 0 else int(rng.integers(len(spans)))
    lo, hi = spans[k]
    return float(lo + (hi - lo) * rng.random())


class _Component(Section):
    probability: float = Field(ge=0, le=1)  # of a sample having this component


class OccluderDraws(_Component):
    # of the object's image (left camera, reference pose)
    fraction: list[Fraction] = Field(min_length=1, max_length=MAX_SPANS)
    shapes: list[Literal["disc", "square"]] = Field(min_length=1, max_length=2)
    distance_mm: list[DistanceMm] = Field(min_length=1, max_length=MAX_SPANS)  # from the reference pose
    grey: list[Grey] = Field(min_length=1, max_length=MAX_SPANS)


class DefectDraws(_Component):
    draws: int = Field(ge=1, le=64)  # flawed parts in the pool
    items: list[DefectKind] = Field(min_length=1, max_length=64)
    scratch_length_mm: list[ScratchLengthMm] = Field(min_length=1, max_length=MAX_SPANS)
    scratch_width_mm: list[ScratchWidthMm] = Field(min_length=1, max_length=MAX_SPANS)
    chip_mm: list[ChipMm] = Field(min_length=1, max_length=MAX_SPANS)
    stain_diameter_mm: list[StainDiameterMm] = Field(min_length=1, max_length=MAX_SPANS)
    stain_contrast: list[StainContrast] = Field(min_length=1, max_length=MAX_SPANS)


class LightDraws(_Component):
    azimuth_deg: list[AzimuthDeg] = Field(min_length=1, max_length=MAX_SPANS)
    elevation_deg: list[ElevationDeg] = Field(min_length=1, max_length=MAX_SPANS)
    ambient: list[Ambient] = Field(min_length=1, max_length=MAX_SPANS)
    diffuse: list[Diffuse] = Field(min_length=1, max_length=MAX_SPANS)


class StartDraws(_Component):
    outside_fraction: list[Fraction] = Field(min_length=1, max_length=MAX_SPANS)


class AugmentationConfig(Section):
    """``augmentations.<name>``: what each augmented sample may be drawn under (module docstring)."""

    seed: int = Field(ge=0, le=MAX_SEED)
    occluder: OccluderDraws | None
    defects: DefectDraws | None
    lighting: LightDraws | None
    start: StartDraws | None

    @property
    def empty(self) -> bool:
        return self.occluder is None and self.defects is None and self.lighting is None and self.start is None


@dataclass(frozen=True)
class SampleDraw:
    """One sample's own perturbation: a plate, a flawed part (index into the pool), a light, a push."""

    occluder: Occluder | None = None
    defects: int | None = None
    light: Light | None = None
    outside_fraction: float | None = None  # the start push
    push_direction_rad: float = 0.0

    @property
    def empty(self) -> bool:
        return self.occluder is None and self.defects is None and self.light is None and self.outside_fraction is None


@dataclass(frozen=True)
class Plan:
    """The draws of an augmented dataset: the pool of flawed parts, and one draw a sample."""

    defects: list[DefectsConfig]
    draws: list[SampleDraw]
    occluder_configs: list[OccluderConfig | None]  # what each draw's plate was placed from (the tests read them)


def draw_plan(cfg: AugmentationConfig, dataset_seed: int, n: int, scene: Any, rig: StereoRig, where: str) -> Plan:
    """``n`` samples' draws for ``scene`` (the unperturbed scene: the plates are placed on its
    object's image at the reference view). Each component draws from a stream of its own, so
    that adding one leaves the others' draws as they were."""
    occ_seq, pool_seq, def_seq, light_seq, start_seq = np.random.SeedSequence([cfg.seed, dataset_seed]).spawn(5)
    pool: list[DefectsConfig] = []
    if cfg.defects is not None:
        rng = np.random.default_rng(pool_seq)
        d = cfg.defects
        for _ in range(d.draws):
            chosen = [k for k in d.items if rng.random() < 0.5] or [d.items[int(rng.integers(len(d.items)))]]
            pool.append(
                DefectsConfig(
                    seed=int(rng.integers(2**31)),
                    items=chosen,
                    scratch_length_mm=draw_from(rng, d.scratch_length_mm),
                    scratch_width_mm=draw_from(rng, d.scratch_width_mm),
                    chip_mm=draw_from(rng, d.chip_mm),
                    stain_diameter_mm=draw_from(rng, d.stain_diameter_mm),
                    stain_contrast=draw_from(rng, d.stain_contrast),
                )
            )
    occ_rng, def_rng = np.random.default_rng(occ_seq), np.random.default_rng(def_seq)
    light_rng, start_rng = np.random.default_rng(light_seq), np.random.default_rng(start_seq)
    view = ReferenceView.of(scene, rig) if cfg.occluder is not None else None
    draws, occluders = [], []
    for _ in range(n):
        occluder = occ_cfg = defects = light = outside = None
        direction = 0.0
        # every component draws the same numbers whether or not it applies: a sample's draw
        # does not depend on the others'
        if cfg.occluder is not None:
            o = cfg.occluder
            applies = occ_rng.random() < o.probability
            occ_cfg = OccluderConfig(
                seed=int(occ_rng.integers(2**31)),
                fraction=draw_from(occ_rng, o.fraction),
                shape=o.shapes[int(occ_rng.integers(len(o.shapes)))],
                distance_mm=draw_from(occ_rng, o.distance_mm),
                grey=draw_from(occ_rng, o.grey),
                motion="fixed",
                move_start_s=1.0,
                move_duration_s=1.0,
            )
            if applies:
                occluder = place_occluder(occ_cfg, scene, rig, f"{where}.occluder", view)
            else:
                occ_cfg = None
        if cfg.defects is not None:
            applies = def_rng.random() < cfg.defects.probability
            k = int(def_rng.integers(len(pool)))
            defects = k if applies else None
        if cfg.lighting is not None:
            li = cfg.lighting
            applies = light_rng.random() < li.probability
            values = [draw_from(light_rng, s) for s in (li.azimuth_deg, li.elevation_deg, li.ambient, li.diffuse)]
            light = Light.from_angles(*values) if applies else None
        if cfg.start is not None:
            applies = start_rng.random() < cfg.start.probability
            fraction = draw_from(start_rng, cfg.start.outside_fraction)
            direction = float(start_rng.uniform(0.0, 2.0 * np.pi))
            outside = fraction if applies else None
        draws.append(SampleDraw(occluder, defects, light, outside, direction))
        occluders.append(occ_cfg)
    return Plan(pool, draws, occluders)


class AugmentedScene:
    """The scene an augmented dataset's robot sees: the dataset's own (perturbed) scene, or for
    the sample selected (:meth:`select`) that scene under the sample's draw.

    A draw's flawed part replaces the scene's object, its light the scene's light, and its
    plate is drawn over everything (in front of the dataset's own plate, if it has one).
    """

    def __init__(self, base: Any, pool: list[Any]) -> None:
        from pipeline.perturbations.scene import PerturbedScene

        self.base = base
        self.pool = pool
        self._perturbed = base if isinstance(base, PerturbedScene) else None
        self._draw: SampleDraw | None = None

    def select(self, draw: SampleDraw | None) -> None:
        self._draw = draw

    def conditions(self, robot_seed: int) -> Any:
        from pipeline.perturbations.scene import Conditions

        if self._perturbed is not None:
            return self._perturbed.conditions(robot_seed)
        return _Clock(Conditions)

    def keypoints_mm(self) -> np.ndarray | None:
        return self.base.keypoints_mm()

    def render(self, camera: Any, camera_pose: Any, conditions: Any = None) -> np.ndarray:
        d = self._draw
        base = self._perturbed
        if d is None or (d.occluder is None and d.defects is None and d.light is None):
            if base is not None:
                return base.render(camera, camera_pose, conditions)
            return self.base.render(camera, camera_pose)
        plain = base.base if base is not None else self.base
        part = self.pool[d.defects] if d.defects is not None else plain
        light = d.light
        if light is None and base is not None:
            light = base._light(conditions)
        img = part.render(camera, camera_pose) if light is None else part.render(camera, camera_pose, light)
        if base is not None and base.occluder is not None:
            base.occluder.draw(img, camera, camera_pose, None if conditions is None else conditions.time_s)
        if d.occluder is not None:
            d.occluder.draw(img, camera, camera_pose)
        return img


class _Clock:
    """The capture conditions of a scene with nothing of its own to vary: the clock only."""

    def __init__(self, conditions: Any) -> None:
        self._conditions = conditions

    def at(self, time_s: float) -> Any:
        return self._conditions(time_s, None)


def augmented_scene(scene_settings: Any, scene: Any, plan: Plan) -> AugmentedScene:
    """``scene`` (the dataset's scene of ``scene_settings``, a ``scenes.<name>`` entry, under its
    own perturbation) with ``plan``'s pool of flawed parts built."""
    from pipeline.scenes import build_scene

    return AugmentedScene(scene, [build_scene(scene_settings, defects=d) for d in plan.defects])


__all__ = [
    "AugmentationConfig",
    "AugmentedScene",
    "Plan",
    "SampleDraw",
    "augmented_scene",
    "draw_from",
    "draw_plan",
]
