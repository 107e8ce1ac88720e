"""One camera model: a pinhole camera, the parallel stereo rig, and the sensor's noise.

Pixel coordinates follow OpenCV: ``(u, v)`` with the centre of the top-left pixel at
``(0, 0)``, u to the right, v down. The principal point of a ``W × H`` image is
``((W - 1) / 2, (H - 1) / 2)``. The rig frame sits midway between the two cameras; the left
camera is at ``x = -baseline/2``, the right at ``x = +baseline/2``, both looking along +z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field

from pipeline.geometry import Pose
from pipeline.settings import Section

CAMERA_NAMES = ("left", "right")


class CameraConfig(Section):
    """One pinhole camera model, used by both cameras of the parallel stereo rig."""

    width_px: int = Field(128, ge=16, le=4096)
    height_px: int = Field(128, ge=16, le=4096)
    focal_length_px: float = Field(150.0, gt=0, le=100_000)
    stereo_baseline_mm: float = Field(100.0, ge=0, le=10_000)


class SensorConfig(Section):
    """Simulated image sensor: what makes a rendered image look like a camera's."""

    noise_std_grey: float = Field(2.0, ge=0, le=64)
    gain_std: float = Field(0.02, ge=0, le=0.5)
    offset_std_grey: float = Field(2.0, ge=0, le=64)


@dataclass(frozen=True)
class PinholeCamera:
    """Ideal pinhole projection (no distortion): ``u = fx·x/z + cx``, ``v = fy·y/z + cy``."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    @staticmethod
    def from_config(cfg: CameraConfig) -> PinholeCamera:
        return PinholeCamera(
            width_px=cfg.width_px,
            height_px=cfg.height_px,
            fx_px=cfg.focal_length_px,
            fy_px=cfg.focal_length_px,
            cx_px=(cfg.width_px - 1) / 2.0,
            cy_px=(cfg.height_px - 1) / 2.0,
        )

    @property
    def shape(self) -> tuple[int, int]:
        """Image shape ``(H, W)``."""
        return (self.height_px, self.width_px)

    def intrinsic_matrix(self) -> np.ndarray:
        """The 3 × 3 matrix K."""
        return np.array([[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]])

    def project(self, points_cam_mm: ArrayLike) -> np.ndarray:
        """Project points (N, 3) in the camera frame (mm) to pixels (N, 2).

        Points at or behind the camera plane give NaN.
        """
        p = np.atleast_2d(np.asarray(points_cam_mm, dtype=np.float64))
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = self.fx_px * p[:, 0] / z + self.cx_px
            v = self.fy_px * p[:, 1] / z + self.cy_px
        uv = np.stack([u, v], axis=1)
        uv[z <= 0] = np.nan
        return uv

    def in_view(self, uv: np.ndarray, margin_px: float = 0.0) -> np.ndarray:
        """Boolean mask of pixel positions (N, 2) inside the image by at least ``margin_px``."""
        u, v = uv[:, 0], uv[:, 1]
        return (
            (u >= -0.5 + margin_px)
            & (u <= self.width_px - 0.5 - margin_px)
            & (v >= -0.5 + margin_px)
            & (v <= self.height_px - 0.5 - margin_px)
        )


@dataclass(frozen=True)
class StereoRig:
    """Two identical parallel cameras ``baseline_mm`` apart; mono experiments use the left."""

    camera: PinholeCamera
    baseline_mm: float

    @staticmethod
    def from_config(cfg: CameraConfig) -> StereoRig:
        return StereoRig(PinholeCamera.from_config(cfg), cfg.stereo_baseline_mm)

    def camera_in_rig(self, name: str) -> Pose:
        """Pose ``T_rig_camera`` of camera ``name`` ('left' or 'right')."""
        if name == "left":
            return Pose.from_translation([-self.baseline_mm / 2.0, 0.0, 0.0])
        if name == "right":
            return Pose.from_translation([self.baseline_mm / 2.0, 0.0, 0.0])
        raise ValueError(f"unknown camera {name!r}; expected one of {CAMERA_NAMES}")


@dataclass(frozen=True)
class SensorModel:
    """Turns an ideal radiance image into an 8-bit camera frame.

    ``frame = quantise(clip(gain · radiance + offset + noise, 0, 255))`` where ``gain`` and
    ``offset`` are drawn once per capture (a lighting change is seen by both cameras of the
    pair) and ``noise`` per pixel, independently per camera.
    """

    noise_std_grey: float
    gain_std: float
    offset_std_grey: float

    @staticmethod
    def from_config(cfg: SensorConfig) -> SensorModel:
        return SensorModel(cfg.noise_std_grey, cfg.gain_std, cfg.offset_std_grey)

    def draw_lighting(self, rng: np.random.Generator) -> tuple[float, float]:
        """Per-capture lighting ``(gain, offset_grey)``."""
        gain = 1.0 + self.gain_std * rng.standard_normal()
        offset = self.offset_std_grey * rng.standard_normal()
        return float(gain), float(offset)

    def expose(
        self,
        radiance: np.ndarray,
        lighting: tuple[float, float],
        rng: np.random.Generator,
    ) -> np.ndarray:
        """Apply lighting, read noise and 8-bit quantisation to a float image (H, W) → uint8."""
        gain, offset = lighting
        img = radiance.astype(np.float32) * np.float32(gain) + np.float32(offset)
        if self.noise_std_grey > 0:
            img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(self.noise_std_grey)
        np.clip(img, 0.0, 255.0, out=img)
        return np.rint(img).astype(np.uint8)
