"""``perturbations.<name>.lighting``: a directional light that shades the 3-D relief.

The default scenes have baked illumination (the valve: back-lit, flat dark parts; the cylinder
head: a ceiling light, so walls and floors are darker than faces turned up). With a lighting
perturbation a directional light replaces that: each surface's radiance is its albedo times

    ambient + diffuse · max(0, n · l) · lit

with ``n`` the surface's normal, ``l`` the unit vector toward the light and ``lit`` 0 where the
relief casts its shadow (the cylinder head: ribs onto the deck and onto lower rib tops, the
chambers' rims onto their floors). The light stands at ``azimuth_deg`` (in the reference
frame's x-y plane, from +x toward +y) and ``elevation_deg`` above the object's plane, on the
camera's side. ``jitter_deg`` moves it at every capture (std of its direction, drawn from a
stream of ``seed`` and the robot's seed: each trial its own); ``0`` is a fixed light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field

from pipeline.settings import MAX_SEED, Section


class LightingConfig(Section):
    """A directional light on the scene's relief (see the module's docstring)."""

    seed: int = Field(ge=0, le=MAX_SEED)  # of the per-capture jitter of the light's direction
    azimuth_deg: float = Field(ge=-180, le=180)
    elevation_deg: float = Field(ge=5, le=90)  # above the object's plane; 90: from the camera's side, straight on
    ambient: float = Field(ge=0, le=2)  # the share of the albedo every surface gets
    diffuse: float = Field(ge=0, le=4)  # the directional light's share on a surface facing it
    jitter_deg: float = Field(ge=0, le=30)  # per-capture std of the light's direction


@dataclass(frozen=True)
class Light:
    """One capture's light: the unit vector toward it (reference frame, (3,)), and its two shares."""

    direction: np.ndarray
    ambient: float
    diffuse: float

    @staticmethod
    def from_angles(azimuth_deg: float, elevation_deg: float, ambient: float, diffuse: float) -> Light:
        az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
        # the object's plane faces the camera, -z: a light above it has a negative z component
        return Light(np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el)]), ambient, diffuse)

    @property
    def key(self) -> tuple[float, ...]:
        """What identifies the light (a cache key for baked shading)."""
        return (*np.round(self.direction, 12).tolist(), self.ambient, self.diffuse)

    def shade(self, normals: np.ndarray) -> np.ndarray:
        """``ambient + diffuse · max(0, n · l)`` of unit normals (..., 3), without shadows."""
        return self.ambient + self.diffuse * np.maximum(np.asarray(normals) @ self.direction, 0.0)

    def shadow_shift(self) -> np.ndarray:
        """How far (mm, object-plane x, y) a point's shadow falls per mm of height above its
        receiving plane (the plane parallel to the object's, toward the camera is up)."""
        up = -self.direction[2]  # the light's height component
        return -self.direction[:2] / up


def nominal_light(cfg: LightingConfig) -> Light:
    return Light.from_angles(cfg.azimuth_deg, cfg.elevation_deg, cfg.ambient, cfg.diffuse)


class LightStream:
    """The light of each capture of one robot: the nominal light turned by a random small rotation."""

    def __init__(self, cfg: LightingConfig, robot_seed: int) -> None:
        self.cfg = cfg
        self._nominal = nominal_light(cfg)
        self._rng = np.random.default_rng([cfg.seed, robot_seed])

    def next(self) -> Light:
        if self.cfg.jitter_deg == 0:
            return self._nominal
        # a direction drawn about the nominal one: tilt it by a 2-D normal offset (deg) in its tangent plane
        d = self._nominal.direction
        helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = np.cross(d, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(d, e1)
        a, b = np.radians(self.cfg.jitter_deg) * self._rng.standard_normal(2)
        tilt = float(np.hypot(a, b))
        turned = d + math.tan(tilt) * (a * e1 + b * e2) / max(tilt, 1e-12)  # math: the same bits on every CPU
        turned /= np.linalg.norm(turned)
        if turned[2] > -np.sin(np.radians(5.0)):  # kept above the object's plane
            turned = d
        return Light(turned, self._nominal.ambient, self._nominal.diffuse)
