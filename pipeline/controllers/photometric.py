"""``photometric``: direct visual servoing on pixel intensities (Collewet & Marchand, T-RO 2011).

The feature is the image itself: the grey levels ``I`` of every pixel at least ``border_px``
from the image edge (ViSP's ``vpFeatureLuminance``, whose default border is 10 px). Under
the brightness-constancy (Lambertian) assumption a pixel's intensity changes with the camera
screw as

    L_I = −(∇I_x · L_x + ∇I_y · L_y)   (one row a pixel)

with ``L_x, L_y`` the point interaction rows at that pixel's normalised coordinates and its
depth ``Z`` at the reference, and ``∇I = (fx ∂I/∂u, fy ∂I/∂v)`` the gradient of the
*reference* image in normalised units, by ViSP's 7-tap derivative filter
(``vpImageFilter::derivativeFilterX/Y``: (2047, 913, 112) / 8418 on the ±1, ±2, ±3
neighbours; scipy's ``correlate1d``). Each camera's rows are mapped to the rig frame by the
twist transformation of the rig in that camera, and stacked (stereo).

The law is the paper's Levenberg–Marquardt-like one, with the Hessian at the desired image
(constant, so the gain matrix is computed once), at λ = 1:

    v_rig = −(H + μ · diag(H))⁻¹ L_I^T (I − I*),   H = L_I^T L_I

``mu`` defaults to 0.01, the value of ViSP's ``photometricVisualServoingWithoutVpServo``
example of that paper's law (which lowers it to 1e-4 after 90 iterations, i.e. towards
Gauss–Newton once close; a look-and-move loop converging in a few moves keeps it fixed).

The law is local: from far away it settles in a minimum of the residual that is not the
reference. Whether the image is the reference's is judged on the residual left after the
best affine fit ``a · I* + b`` of the frame's lighting (a global gain and offset, which the
law itself does not model: at the default lighting spread they alone leave a few grey
levels RMS on a bright scene, over ten in the brightest captures). The model stores that
residual's 99th percentile over simulated captures at the reference (read noise, lighting;
``residual_q99``), and a settled trial
whose residual is several times it is ``stalled`` (:mod:`pipeline.servo.outcome`), not
converged.
"""

from __future__ import annotations

from typing import Any, Literal, Mapping

import numpy as np
from pydantic import Field
from scipy.ndimage import correlate1d

from pipeline.camera import SensorModel, StereoRig
from pipeline.controllers.interface import CONTROLLERS, Command, Measurement, checked_cameras, checked_image
from pipeline.controllers.reference import peer_info, reference_material, save_controller
from pipeline.controllers.twist import screw_rad_to_deg, velocity_twist_matrix
from pipeline.errors import ControllerError
from pipeline.geometry import displacement_to_pose
from pipeline.io import Outputs
from pipeline.marks import Mark
from pipeline.robots import StereoFrame
from pipeline.settings import Section

DERIVATIVE_FILTER_RADIUS_PX = 3
# ViSP's derivative filter: correlating with these weights gives
# (2047 (I[c+1] − I[c−1]) + 913 (I[c+2] − I[c−2]) + 112 (I[c+3] − I[c−3])) / 8418
VISP_DERIVATIVE_WEIGHTS = np.array([-112.0, -913.0, -2047.0, 0.0, 2047.0, 913.0, 112.0]) / 8418.0
DEFAULT_BORDER_PX = 10  # ViSP's vpFeatureLuminance::DEFAULT_BORDER
DEFAULT_MU = 0.01


def image_gradient(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(∂I/∂u, ∂I/∂v)`` (grey levels per px) by ViSP's derivative filter; edges replicate."""
    img = np.asarray(image, dtype=np.float64)
    return (
        correlate1d(img, VISP_DERIVATIVE_WEIGHTS, axis=1, mode="nearest"),
        correlate1d(img, VISP_DERIVATIVE_WEIGHTS, axis=0, mode="nearest"),
    )


def luminance_interaction_matrix(
    gradient_u: np.ndarray,
    gradient_v: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    inverse_depth_per_mm: np.ndarray,
    fx_px: float,
    fy_px: float,
) -> np.ndarray:
    """``L_I`` (N, 6) of N pixels: image gradients (grey/px), normalised coordinates, 1/Z (1/mm).

    ``1/Z = 0`` is a pixel at infinity (only rotations move it). Columns per mm and per rad.
    """
    ix, iy = fx_px * gradient_u, fy_px * gradient_v  # gradients in grey levels per normalised unit
    return np.stack(
        [
            ix * inverse_depth_per_mm,
            iy * inverse_depth_per_mm,
            -(x * ix + y * iy) * inverse_depth_per_mm,
            -ix * x * y - (1.0 + y * y) * iy,
            (1.0 + x * x) * ix + iy * x * y,
            iy * x - ix * y,
        ],
        axis=1,
    )


class PhotometricModelConfig(Section):
    """``models.<name>`` of a photometric controller: its dataset's reference frame and the law's options."""

    controller: Literal["photometric"]
    dataset: str  # the reference frame, the pose ranges of the trials, the scene's depth at the reference
    cameras: list[Literal["left", "right"]] = Field(default_factory=lambda: ["left"], min_length=1, max_length=2)
    mu: float = Field(DEFAULT_MU, ge=0, le=1e6)  # the Levenberg–Marquardt damping of H
    # pixels left out at the image edge
    border_px: int = Field(DEFAULT_BORDER_PX, ge=DERIVATIVE_FILTER_RADIUS_PX, le=2048)


@CONTROLLERS.register("photometric", settings=PhotometricModelConfig)
class PhotometricServo:
    """Photometric visual servoing; ``command`` gives a ``"velocity"`` command (rig screw at λ = 1).

    ``reference_images``: the reference frame's 8-bit images by camera; ``depth_maps_mm``: per
    camera, the depth ``Z`` (mm, along the optical axis) of the scene at each pixel of the
    reference image, an array (H, W); ``inf`` marks a pixel at infinity, NaN or ``Z ≤ 0`` is an
    error. ``cameras``: ``("left",)`` or ``("left", "right")``.
    """

    kind = "velocity"
    reference_residual_q99: float | None = None  # grey levels (RMS), from the model file

    def __init__(
        self,
        reference_images: Mapping[str, np.ndarray],
        rig: StereoRig,
        depth_maps_mm: Mapping[str, np.ndarray],
        cameras: tuple[str, ...] = ("left",),
        mu: float = DEFAULT_MU,
        border_px: int = DEFAULT_BORDER_PX,
        stage: str = "coarse",
    ) -> None:
        self.cameras = checked_cameras(cameras, "photometric")
        self.stage = stage
        h, w = rig.camera.shape
        if not (np.isfinite(mu) and mu >= 0):
            raise ControllerError(f"photometric: mu must be ≥ 0, got {mu}")
        if not (DERIVATIVE_FILTER_RADIUS_PX <= int(border_px) and 2 * int(border_px) < min(h, w)):
            raise ControllerError(
                f"photometric: border_px must be in [{DERIVATIVE_FILTER_RADIUS_PX}, "
                f"{(min(h, w) - 1) // 2}] for {w} × {h} images (the derivative filter "
                f"reaches {DERIVATIVE_FILTER_RADIUS_PX} px), got {border_px}"
            )
        self.rig, self.mu, self.border_px = rig, float(mu), int(border_px)
        cam = rig.camera
        b = self.border_px
        v_idx, u_idx = np.mgrid[b : h - b, b : w - b]
        k = cam.intrinsic_matrix()
        x = ((u_idx - k[0, 2]) / k[0, 0]).ravel()
        y = ((v_idx - k[1, 2]) / k[1, 1]).ravel()
        self._reference: dict[str, np.ndarray] = {}
        rows = []
        for c in self.cameras:
            ref = checked_image(reference_images, c, rig, "photometric reference").astype(np.float64)
            if c not in depth_maps_mm:
                raise ControllerError(f"photometric: no depth map for camera {c!r} (have {sorted(depth_maps_mm)})")
            depth = np.asarray(depth_maps_mm[c], dtype=np.float64)
            if depth.shape != (h, w):
                raise ControllerError(
                    f"photometric: camera {c!r} depth map has shape {depth.shape}, the images {(h, w)}"
                )
            inner = depth[b : h - b, b : w - b].ravel()
            if np.isnan(inner).any() or (inner <= 0).any():
                bad = int(np.isnan(inner).sum() + (inner <= 0).sum())
                raise ControllerError(
                    f"photometric: camera {c!r} depth map has {bad} NaN or non-positive "
                    f"depths inside the {b}-px border (use inf for a pixel at infinity)"
                )
            gu, gv = image_gradient(ref)
            l_cam = luminance_interaction_matrix(
                gu[b : h - b, b : w - b].ravel(),
                gv[b : h - b, b : w - b].ravel(),
                x,
                y,
                1.0 / inner,
                cam.fx_px,
                cam.fy_px,
            )
            rows.append(l_cam @ velocity_twist_matrix(rig.camera_in_rig(c).inverse()))
            self._reference[c] = ref[b : h - b, b : w - b].ravel()
        self._reference_stack = np.concatenate([self._reference[c] for c in self.cameras])  # I*, camera order
        l_i = np.vstack(rows)
        hessian = l_i.T @ l_i
        damped = hessian + self.mu * np.diag(np.diag(hessian))
        s = np.linalg.svd(damped, compute_uv=False)
        if s[-1] <= 1e-12 * s[0]:
            raise ControllerError(
                f"photometric: the reference images do not constrain all six axes "
                f"(singular values of H + μ diag H: {np.array2string(s, precision=3)}); "
                f"is the reference textured?"
            )
        self.interaction_matrix = l_i
        self._gain_matrix = np.linalg.solve(damped, l_i.T)  # (6, N): (H + μ diag H)⁻¹ L_Iᵀ

    image_error_name = "image_error_rms_grey"

    @classmethod
    def fit(cls, model: str, cfg: PhotometricModelConfig, params: Any, out: Outputs) -> dict[str, Any]:
        """The model files: the reference images and the scene's depth at every reference pixel."""
        from pipeline.camera import CameraConfig
        from pipeline.scenes import build_scene, scene_settings

        ref = reference_material(cfg.dataset, cfg.cameras)
        if not ref.scene_settings:
            raise ControllerError(
                f"models.{model}: dataset {cfg.dataset!r} has no simulated scene to take the "
                f"depth at the reference from"
            )
        rig = StereoRig.from_config(CameraConfig.model_validate(ref.camera))
        if ref.perturbation:  # the scene as it was acquired: an occluder or a flaw has its own depth
            from pipeline.perturbations import PerturbationConfig
            from pipeline.perturbations.scene import perturbed_scene

            fields = set(PerturbationConfig.model_fields)
            perturbation = PerturbationConfig.model_validate({k: v for k, v in ref.perturbation.items() if k in fields})
            scene = perturbed_scene(scene_settings(ref.scene_settings), perturbation, rig, f"datasets.{cfg.dataset}")
        else:
            scene = build_scene(scene_settings(ref.scene_settings))
        if not hasattr(scene, "depth_mm"):
            raise ControllerError(f"models.{model}: scene {ref.scene!r} cannot render its depth")
        depths = {c: scene.depth_mm(rig.camera, rig.camera_in_rig(c)) for c in cfg.cameras}
        cls(ref.images, rig, depths, tuple(cfg.cameras), cfg.mu, cfg.border_px)  # refuse a degenerate law now
        residual = reference_residual_q99(
            scene,
            rig,
            ref.images,
            cfg.cameras,
            cfg.border_px,
            ref.rotation_center_mm,
            SensorModel.from_config(params.sensor),
        )
        save_controller(
            out,
            model,
            {**peer_info("photometric", cfg, params, ref), "residual_q99": residual},
            ref.images,
            {f"depth_mm.{c}": d for c, d in depths.items()},
        )
        return {"model": model, "controller": "photometric"}

    @classmethod
    def from_model(
        cls, info: dict[str, Any], arrays: dict[str, np.ndarray], descriptor: Any, stage: str
    ) -> "PhotometricServo":
        from pipeline.camera import CameraConfig

        cfg = PhotometricModelConfig.model_validate(info["settings"])
        images = {c: arrays[f"reference_image.{c}"] for c in info["cameras"]}
        depths = {c: arrays[f"depth_mm.{c}"].astype(np.float64) for c in info["cameras"]}
        servo = cls(
            images,
            StereoRig.from_config(CameraConfig.model_validate(info["camera"])),
            depths,
            tuple(cfg.cameras),
            cfg.mu,
            cfg.border_px,
            stage,
        )
        servo.reference_residual_q99 = info.get("residual_q99")
        return servo

    def input_distance_q99(self, measurement: Measurement) -> None:
        return None  # an analytic law has no training data to leave

    def spread_q99(self, command: Command) -> None:
        return None

    def residual_q99(self, measurement: Measurement) -> float | None:
        if not self.reference_residual_q99:
            return None
        # computed here, at the settle decision only: a least-squares fit over every pixel
        residual = lighting_compensated_rms(
            np.asarray(measurement.feature_error, dtype=np.float64), self._reference_stack
        )
        return residual / self.reference_residual_q99

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return []  # the law's feature is the image itself

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        return []

    def measure(self, frame: StereoFrame) -> Measurement:
        h, w = self.rig.camera.shape
        b = self.border_px
        error = np.concatenate(
            [
                checked_image(frame.images, c, self.rig, "photometric frame")[b : h - b, b : w - b]
                .astype(np.float64)
                .ravel()
                - self._reference[c]
                for c in self.cameras
            ]
        )
        return Measurement(
            feature_error=error,
            image_error=float(np.sqrt(np.mean(error**2))),
            image_error_unit="grey",
            mean_offset=float(error.mean()),
        )

    def command(self, measurement: Measurement) -> Command:
        e = np.asarray(measurement.feature_error, dtype=np.float64)
        if e.shape != (self._gain_matrix.shape[1],):
            raise ControllerError(
                f"photometric: the feature error has {e.size} entries, the law {self._gain_matrix.shape[1]} pixels"
            )
        return Command("velocity", screw_rad_to_deg(-self._gain_matrix @ e))


REFERENCE_CAPTURES = 64  # simulated captures at the reference for the residual's 99th percentile


def reference_residual_q99(
    scene: Any,
    rig: StereoRig,
    images: Mapping[str, np.ndarray],
    cameras: list[str],
    border_px: int,
    rotation_center_mm: float,
    sensor: SensorModel,
    seed: int = 0,
) -> float:
    """The 99th percentile (grey levels) of the lighting-compensated RMS residual of captures at
    the reference pose (:func:`lighting_compensated_rms`), over the pixels the law uses: what
    the residual is where the law should end (read noise and lighting of ``sensor``;
    ``images``: the reference images ``I*``)."""
    rng = np.random.default_rng(seed)
    pose = displacement_to_pose(np.zeros(6), rotation_center_mm)
    radiance = {c: scene.render(rig.camera, pose @ rig.camera_in_rig(c)) for c in cameras}
    h, w = rig.camera.shape
    b = border_px
    reference = np.concatenate([images[c][b : h - b, b : w - b].astype(np.float64).ravel() for c in cameras])
    rms = []
    for _ in range(REFERENCE_CAPTURES):
        lighting = sensor.draw_lighting(rng)
        e = (
            np.concatenate(
                [
                    sensor.expose(radiance[c], lighting, rng)[b : h - b, b : w - b].astype(np.float64).ravel()
                    for c in cameras
                ]
            )
            - reference
        )
        rms.append(lighting_compensated_rms(e, reference))
    return round(float(np.quantile(rms, 0.99)), 6)


def lighting_compensated_rms(error: np.ndarray, reference: np.ndarray) -> float:
    """RMS (grey levels) of ``error = I − I*`` (N,) after the least-squares fit ``a · I* + b``
    of it (``reference``: I* (N,)): what a global lighting gain and offset do not explain."""
    design = np.stack([reference, np.ones_like(reference)], axis=1)
    coef, *_ = np.linalg.lstsq(design, error, rcond=None)
    return float(np.sqrt(np.mean((error - design @ coef) ** 2)))
