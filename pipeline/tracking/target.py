"""How the object moves during a tracking trial (``targets.<name>``), each trajectory seeded.

The object's pose in the world frame W (the reference rig frame at the trial's start, where
the object's own frame was then: OpenCV axes, mm) is a displacement in the project's
convention (:mod:`pipeline.geometry`), ``p_o(t) = (tx, ty, tz, rx, ry, rz)`` (mm, deg) about
the rotation centre ``C`` on the optical axis (the object's centre), so that

    T_W_o(t) = displacement_to_pose(p_o(t), C),   p_o(0) = 0.

The reference pose is defined relative to the object (the scene is drawn in the object's
frame), so the goal moves with it: the rig's tracking error is ``T_W_o(t)⁻¹ · T_W_rig(t)``.

Every kind is scaled by the experiment's target speed ``s`` (mm/s: the peak speed of the
object's centre), so a speed sweep runs the same paths faster:

- ``conveyor``: a constant velocity ``s`` along a heading in the table plane (the reference
  x–y plane, the optical axis at the reference being its normal), seeded within
  ``± heading_spread_deg``; the part is on a running belt from ``t = 0``;
- ``sinusoid``: ``A sin(2π t / T + φ)`` along a seeded direction (uniform on the sphere) with
  ``A = s T / 2π``, and a rotation of ``A · rotation_deg_per_mm`` degrees amplitude about a
  seeded axis (its own phase), period ``T = period_s``;
- ``stop_and_go``: along a seeded heading as the conveyor, accelerating from rest at
  ``accel_mm_s2`` to ``s``, cruising for a seeded time in ``go_s``, braking to rest and
  standing for a seeded time in ``stop_s``, over again.

A trajectory's draws come from ``SeedSequence([seed, trial])``: trial ``i`` follows the same
path at every speed, for every positioner and with or without compensation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator
from scipy.spatial.transform import Rotation

from pipeline.geometry import EULER_SEQUENCE, Pose, displacement_to_pose
from pipeline.settings import MAX_SEED, Section


class ConveyorTarget(Section):
    """``targets.<name>`` of ``kind: conveyor``: constant velocity in the table plane."""

    kind: Literal["conveyor"]
    seed: int = Field(0, ge=0, lt=MAX_SEED)
    heading_deg: float = Field(0.0, ge=-180, le=180)  # 0: along +x (image right), 90: along +y (down)
    heading_spread_deg: float = Field(0.0, ge=0, le=180)  # each trial's heading uniform within ± this


class SinusoidTarget(Section):
    """``targets.<name>`` of ``kind: sinusoid``: a sinusoid in translation and in rotation."""

    kind: Literal["sinusoid"]
    seed: int = Field(0, ge=0, lt=MAX_SEED)
    period_s: float = Field(2.0, gt=0, le=3600)
    rotation_deg_per_mm: float = Field(0.1, ge=0, le=10)  # rotation amplitude per mm of translation amplitude


class StopAndGoTarget(Section):
    """``targets.<name>`` of ``kind: stop_and_go``: a belt that starts and stops."""

    kind: Literal["stop_and_go"]
    seed: int = Field(0, ge=0, lt=MAX_SEED)
    heading_deg: float = Field(0.0, ge=-180, le=180)
    heading_spread_deg: float = Field(0.0, ge=0, le=180)
    accel_mm_s2: float = Field(200.0, gt=0, le=1e6)  # of the belt, starting and braking
    go_s: list[Annotated[float, Field(gt=0, le=3600)]] = Field(
        default_factory=lambda: [1.0, 2.0], min_length=2, max_length=2
    )
    stop_s: list[Annotated[float, Field(gt=0, le=3600)]] = Field(
        default_factory=lambda: [0.5, 1.0], min_length=2, max_length=2
    )

    @model_validator(mode="after")
    def _ordered(self) -> StopAndGoTarget:
        for key in ("go_s", "stop_s"):
            low, high = getattr(self, key)
            if low > high:
                raise ValueError(f"{key}: [min, max] with min ≤ max, got {[low, high]}")
        return self


TARGET_CLASSES: dict[str, type[Section]] = {
    "conveyor": ConveyorTarget,
    "sinusoid": SinusoidTarget,
    "stop_and_go": StopAndGoTarget,
}
TARGET_KINDS = tuple(TARGET_CLASSES)
TargetConfig = Annotated[ConveyorTarget | SinusoidTarget | StopAndGoTarget, Field(discriminator="kind")]


def target_class(kind: str) -> type[Section]:
    """The settings class of ``targets.<name>`` of this ``kind``; LookupError naming the known ones."""
    if kind not in TARGET_CLASSES:
        raise LookupError(f"unknown target kind {kind!r} (known: {', '.join(TARGET_KINDS)})")
    return TARGET_CLASSES[kind]


class Trajectory:
    """The object's displacement ``p_o(t)`` (mm, deg) in W, and its pose, from ``t = 0``."""

    kind: str
    speed_mm_s: float
    rotation_center_mm: float

    def displacement_at(self, t_s: float) -> np.ndarray:
        """``p_o(t)`` (6,), mm and deg; 0 at t = 0 (and before)."""
        raise NotImplementedError

    def pose_at(self, t_s: float) -> Pose:
        """``T_W_o(t)``: the object's (and so the reference's) pose in W."""
        return displacement_to_pose(self.displacement_at(t_s), self.rotation_center_mm)

    def rate_at(self, t_s: float, step_s: float = 1e-3) -> np.ndarray:
        """``ṗ_o(t)`` (6,), mm/s and deg/s, by a central difference (for plots and checks, not the law)."""
        return (self.displacement_at(t_s + step_s) - self.displacement_at(max(t_s - step_s, 0.0))) / (
            t_s + step_s - max(t_s - step_s, 0.0)
        )

    def describe(self) -> dict:
        """What a driver of a real conveyor, or a table, needs: the kind, the speed and the draws."""
        raise NotImplementedError


def _heading(rng: np.random.Generator, heading_deg: float, spread_deg: float) -> float:
    return math.radians(heading_deg + (rng.uniform(-spread_deg, spread_deg) if spread_deg > 0 else 0.0))


@dataclass
class ConveyorTrajectory(Trajectory):
    speed_mm_s: float
    rotation_center_mm: float
    heading_rad: float
    kind: str = "conveyor"

    def displacement_at(self, t_s: float) -> np.ndarray:
        d = self.speed_mm_s * max(t_s, 0.0)
        return np.array([d * math.cos(self.heading_rad), d * math.sin(self.heading_rad), 0.0, 0.0, 0.0, 0.0])

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "speed_mm_s": self.speed_mm_s,
            "heading_deg": round(math.degrees(self.heading_rad), 9),
        }


@dataclass
class SinusoidTrajectory(Trajectory):
    speed_mm_s: float
    rotation_center_mm: float
    period_s: float
    direction: np.ndarray  # unit (3,)
    axis: np.ndarray  # unit (3,)
    phase_rad: float
    rotation_phase_rad: float
    rotation_deg_per_mm: float
    kind: str = "sinusoid"

    @property
    def amplitude_mm(self) -> float:
        return self.speed_mm_s * self.period_s / (2 * math.pi)

    def displacement_at(self, t_s: float) -> np.ndarray:
        t = max(t_s, 0.0)
        w = 2 * math.pi / self.period_s
        # each term is 0 at t = 0: sin(w t + φ) − sin(φ)
        trans = self.amplitude_mm * (math.sin(w * t + self.phase_rad) - math.sin(self.phase_rad)) * self.direction
        angle = math.radians(self.amplitude_mm * self.rotation_deg_per_mm) * (
            math.sin(w * t + self.rotation_phase_rad) - math.sin(self.rotation_phase_rad)
        )
        euler = Rotation.from_rotvec(angle * self.axis).as_euler(EULER_SEQUENCE, degrees=True)
        return np.concatenate([trans, euler])

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "speed_mm_s": self.speed_mm_s,
            "period_s": self.period_s,
            "amplitude_mm": round(self.amplitude_mm, 9),
            "rotation_amplitude_deg": round(self.amplitude_mm * self.rotation_deg_per_mm, 9),
            "direction": [round(float(v), 9) for v in self.direction],
            "axis": [round(float(v), 9) for v in self.axis],
        }


@dataclass
class StopAndGoTrajectory(Trajectory):
    speed_mm_s: float
    rotation_center_mm: float
    heading_rad: float
    accel_mm_s2: float
    phases: list[tuple[float, float]]  # (go cruise s, stop s), from t = 0 on
    kind: str = "stop_and_go"

    def distance_at(self, t_s: float) -> float:
        """The belt's travel (mm) at ``t_s``: trapezoids of speed, each followed by a stop."""
        s, a = self.speed_mm_s, self.accel_mm_s2
        if s <= 0:
            return 0.0
        ramp = s / a  # s to reach the speed, and to brake from it
        ramp_mm = 0.5 * s * ramp
        t, travelled = max(t_s, 0.0), 0.0
        for cruise, stop in self.phases:
            if t < ramp:
                return travelled + 0.5 * a * t * t
            if t < ramp + cruise:
                return travelled + ramp_mm + s * (t - ramp)
            if t < 2 * ramp + cruise:
                u = t - ramp - cruise
                return travelled + ramp_mm + s * cruise + s * u - 0.5 * a * u * u
            travelled += 2 * ramp_mm + s * cruise
            t -= 2 * ramp + cruise
            if t < stop:
                return travelled
            t -= stop
        return travelled  # beyond the drawn phases: at rest

    def displacement_at(self, t_s: float) -> np.ndarray:
        d = self.distance_at(t_s)
        return np.array([d * math.cos(self.heading_rad), d * math.sin(self.heading_rad), 0.0, 0.0, 0.0, 0.0])

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            "speed_mm_s": self.speed_mm_s,
            "heading_deg": round(math.degrees(self.heading_rad), 9),
            "accel_mm_s2": self.accel_mm_s2,
            "phases_s": [[round(c, 9), round(p, 9)] for c, p in self.phases],
        }


def _unit(rng: np.random.Generator) -> np.ndarray:
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v)


def trajectory(
    cfg: ConveyorTarget | SinusoidTarget | StopAndGoTarget,
    speed_mm_s: float,
    trial: int,
    rotation_center_mm: float,
    duration_s: float,
) -> Trajectory:
    """Trial ``trial``'s path of the object at ``speed_mm_s``, long enough for ``duration_s``.

    ``rotation_center_mm``: the centre ``C`` the object's rotations turn about (the models').
    """
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, trial]))
    s, c = float(speed_mm_s), float(rotation_center_mm)
    if cfg.kind == "conveyor":
        return ConveyorTrajectory(s, c, _heading(rng, cfg.heading_deg, cfg.heading_spread_deg))
    if cfg.kind == "sinusoid":
        direction, axis = _unit(rng), _unit(rng)
        phase, rotation_phase = rng.uniform(0, 2 * math.pi, size=2)
        return SinusoidTrajectory(
            s, c, cfg.period_s, direction, axis, float(phase), float(rotation_phase), cfg.rotation_deg_per_mm
        )
    heading = _heading(rng, cfg.heading_deg, cfg.heading_spread_deg)
    phases: list[tuple[float, float]] = []
    covered = 0.0
    while covered <= duration_s:  # the drawn phases cover the trial, whatever the speed
        cruise, stop = float(rng.uniform(cfg.go_s[0], cfg.go_s[1])), float(rng.uniform(cfg.stop_s[0], cfg.stop_s[1]))
        phases.append((cruise, stop))
        covered += cruise + stop
    return StopAndGoTrajectory(s, c, heading, cfg.accel_mm_s2, phases)
