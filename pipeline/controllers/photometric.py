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

Two features (``feature``):

- ``raw``: ``s = I``, ``L_s = L_I`` (Collewet & Marchand's, ViSP's ``vpFeatureLuminance``);
- ``normalised`` (the default): each camera's grey levels inside the border, zero mean and
  unit standard deviation, ``f = (I − m) / σ`` — the zero-mean normalised SSD of template
  registration (ViSP's ``vpTemplateTrackerZNCC`` family), so that a capture's lighting gain
  and offset (``sensor.gain_std``, ``offset_std_grey``), which the raw law reads as motion,
  cancel. Its interaction matrix follows from ``ṁ = mean(İ)`` and ``σ̇ = mean(f İ)``:

      L_f = (L_I − 1 · mean(L_I) − f* · mean(f* ⊙ L_I)) / σ*

  (column means over the pixels, at the reference image: ``f* = (I* − m*) / σ*``).

The law is the paper's Levenberg–Marquardt-like one, with the Hessian at the desired image
(constant, so the gain matrix is computed once), at λ = 1:

    v_rig = −(H + μ · diag(H))⁻¹ L_sᵀ W (s − s*),   H = L_sᵀ W L_s

``W`` is the pixels' weights: uniform here (:meth:`PhotometricServo.pixel_weights` returns
None), the place where an M-estimator's weights (ViSP's robust luminance) go. ViSP's
``photometricVisualServoingWithoutVpServo`` example starts at μ = 0.01 and lowers it to 1e-4
after 90 iterations; a look-and-move loop of a few tens of moves keeps one μ, chosen by the
sweep in docs/peers.md.

The law is local: from far away it settles in a minimum of the residual that is not the
reference. Whether the image is the reference's is judged, whatever the feature, on the
lighting-free residual: each camera's image brought to the reference's mean and std,
``((I − m)/σ − f*) σ*`` (a capture's global gain and offset, which the raw law does not model,
cancel; an image with nothing in view is as far from the reference as an image can be). The
model stores that residual's 99th percentile over simulated captures at the reference (read
noise, lighting; ``residual_q99``), and a settled trial whose residual is several times it is
``stalled`` (:mod:`pipeline.servo.outcome`), not converged. The law's cost (``Measurement.cost``) is the
mean square of ``s − s*``, what the ``cost_change`` stopping rule watches; the image error
(``image_error_rms_grey``, what the divergence check compares) is the RMS of ``I − I*``
(raw), or of ``(f − f*) σ*``, the normalised difference in the reference's grey levels.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
from pydantic import Field
from scipy.ndimage import correlate1d

from pipeline.camera import SensorModel, StereoRig
from pipeline.controllers.interface import CONTROLLERS, Command, Measurement, checked_cameras, checked_image
from pipeline.controllers.reference import (
    PeerInputs,
    peer_info,
    reference_depth_maps,
    reference_material,
    save_controller,
)
from pipeline.controllers.twist import screw_rad_to_deg, velocity_twist_matrix
from pipeline.errors import ControllerError, DescriptorError
from pipeline.geometry import displacement_to_pose
from pipeline.io import Outputs
from pipeline.marks import Mark
from pipeline.model_file import CameraName, ModelFile, left_camera_only
from pipeline.robots import StereoFrame
from pipeline.settings import Section

DERIVATIVE_FILTER_RADIUS_PX = 3
# ViSP's derivative filter: correlating with these weights gives
# (2047 (I[c+1] − I[c−1]) + 913 (I[c+2] − I[c−2]) + 112 (I[c+3] − I[c−3])) / 8418
VISP_DERIVATIVE_WEIGHTS = np.array([-112.0, -913.0, -2047.0, 0.0, 2047.0, 913.0, 112.0]) / 8418.0
DEFAULT_BORDER_PX = 10  # ViSP's vpFeatureLuminance::DEFAULT_BORDER
DEFAULT_MU = 0.01
PhotometricFeature = Literal["normalised", "raw"]
FEATURES = ("normalised", "raw")
MIN_STD_GREY = 1e-6  # a crop flatter than this has no normalised feature (nothing in view)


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


def normalised_grey(values: np.ndarray, what: str) -> tuple[np.ndarray, float]:
    """``(f, σ)``: grey levels ``values`` (N,) at zero mean and unit std (population std σ).

    A flat crop (σ below :data:`MIN_STD_GREY`) has no normalised feature: a
    :class:`~pipeline.errors.DescriptorError` (nothing textured in view)."""
    v = np.asarray(values, dtype=np.float64)
    centred = v - v.mean()
    std = float(np.sqrt(np.mean(centred**2)))
    if not std > MIN_STD_GREY:
        raise DescriptorError(f"photometric: {what} is flat (grey-level std {std:.2g}); nothing textured in view")
    return centred / std, std


def normalised_interaction_matrix(l_raw: np.ndarray, f_ref: np.ndarray, std_ref: float) -> np.ndarray:
    """``L_f`` (N, 6) of the zero-mean unit-std feature from the raw ``L_I`` (N, 6) at the reference.

    ``f = (I − m) / σ`` moves as ``ḟ = (İ − mean(İ) − f · mean(f ⊙ İ)) / σ``: ``f_ref`` (N,) is
    ``f*``, ``std_ref`` is ``σ*`` (grey levels)."""
    f = np.asarray(f_ref, dtype=np.float64)[:, None]
    return (l_raw - l_raw.mean(axis=0) - f * (f * l_raw).mean(axis=0)) / std_ref


def damped_gauss_newton_gain(interaction: np.ndarray, mu: float, weights: np.ndarray | None = None) -> np.ndarray:
    """``(H + μ diag H)⁻¹ L_sᵀ W`` (6, N), ``H = L_sᵀ W L_s``: the law's gain on ``s − s*``.

    ``interaction``: ``L_s`` (N, 6); ``weights``: the pixels' weights ``W`` (N,), or None for
    uniform ones. Raises :class:`ControllerError` if ``H + μ diag H`` is singular."""
    weighted = interaction.T if weights is None else interaction.T * np.asarray(weights, dtype=np.float64)
    hessian = weighted @ interaction
    damped = hessian + mu * np.diag(np.diag(hessian))
    s = np.linalg.svd(damped, compute_uv=False)
    if s[-1] <= 1e-12 * s[0]:
        raise ControllerError(
            f"photometric: the reference images do not constrain all six axes "
            f"(singular values of H + μ diag H: {np.array2string(s, precision=3)}); "
            f"is the reference textured?"
        )
    return np.linalg.solve(damped, weighted)


class PhotometricModelConfig(Section):
    """``models.<name>`` of a photometric controller: its dataset's reference frame and the law's options."""

    controller: Literal["photometric"]
    dataset: str  # the reference frame, the pose ranges of the trials, the scene's depth at the reference
    cameras: list[CameraName] = Field(default_factory=left_camera_only, min_length=1, max_length=2)
    feature: PhotometricFeature = "normalised"  # each image at zero mean, unit std; raw: the grey levels
    mu: float = Field(DEFAULT_MU, ge=0, le=1e6)  # the Levenberg–Marquardt damping of H
    # pixels left out at the image edge
    border_px: int = Field(DEFAULT_BORDER_PX, ge=DERIVATIVE_FILTER_RADIUS_PX, le=2048)


@CONTROLLERS.register("photometric", settings=PhotometricModelConfig)
class PhotometricServo:
    """Photometric visual servoing; ``command`` gives a ``"velocity"`` command (rig screw at λ = 1).

    ``reference_images``: the reference frame's 8-bit images by camera; ``depth_maps_mm``: per
    camera, the depth ``Z`` (mm, along the optical axis) of the scene at each pixel of the
    reference image, an array (H, W); ``inf`` marks a pixel at infinity, NaN or ``Z ≤ 0`` is an
    error. ``cameras``: ``("left",)`` or ``("left", "right")``; ``feature``: ``"normalised"``
    or ``"raw"`` (the module's docstring).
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
        feature: PhotometricFeature = "normalised",
    ) -> None:
        self.cameras = checked_cameras(cameras, "photometric")
        self.stage = stage
        h, w = rig.camera.shape
        if not (np.isfinite(mu) and mu >= 0):
            raise ControllerError(f"photometric: mu must be ≥ 0, got {mu}")
        if feature not in FEATURES:
            raise ControllerError(f"photometric: feature must be one of {FEATURES}, got {feature!r}")
        self.feature = feature
        if not (int(border_px) >= DERIVATIVE_FILTER_RADIUS_PX and 2 * int(border_px) < min(h, w)):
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
        self._reference: dict[str, np.ndarray] = {}  # I* inside the border, per camera
        self._reference_feature: dict[str, np.ndarray] = {}  # s*: I* or f*
        self._reference_std: dict[str, float] = {}  # σ* per camera (normalised feature)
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
            grey = ref[b : h - b, b : w - b].ravel()
            self._reference[c] = grey
            if feature == "normalised":
                try:
                    f_ref, std_ref = normalised_grey(grey, f"the reference image of camera {c!r}")
                except DescriptorError as err:
                    raise ControllerError(f"{err}: is the reference textured?") from None
                l_cam = normalised_interaction_matrix(l_cam, f_ref, std_ref)
                self._reference_feature[c] = f_ref
                self._reference_std[c] = std_ref
            else:
                self._reference_feature[c] = grey
            rows.append(l_cam @ velocity_twist_matrix(rig.camera_in_rig(c).inverse()))
        self.interaction_matrix = np.vstack(rows)  # L_s (N, 6) in the rig frame, per mm and rad
        self._gain_matrix = damped_gauss_newton_gain(self.interaction_matrix, self.mu)  # uniform weights

    image_error_name = "image_error_rms_grey"

    @classmethod
    def fit(cls, model: str, cfg: PhotometricModelConfig, inputs: PeerInputs, out: Outputs) -> dict[str, Any]:
        """The model files: the reference images and the scene's depth at every reference pixel."""
        from pipeline.camera import CameraConfig

        ref = reference_material(cfg.dataset, cfg.cameras)
        scene, depths = reference_depth_maps(ref, cfg.cameras, f"models.{model}")
        rig = StereoRig.from_config(CameraConfig.model_validate(ref.camera))
        # refuse a degenerate law now
        cls(ref.images, rig, depths, tuple(cfg.cameras), cfg.mu, cfg.border_px, feature=cfg.feature)
        residual = reference_residual_q99(
            scene,
            rig,
            ref.images,
            cfg.cameras,
            cfg.border_px,
            ref.rotation_center_mm,
            SensorModel.from_config(inputs.sensor),
        )
        save_controller(
            out,
            model,
            {**peer_info("photometric", cfg, inputs.datasets, ref), "residual_q99": residual},
            ref.images,
            {f"depth_mm.{c}": d for c, d in depths.items()},
        )
        return {"model": model, "controller": "photometric"}

    @classmethod
    def from_model(
        cls, info: ModelFile, arrays: dict[str, np.ndarray], descriptor: Any, stage: str
    ) -> PhotometricServo:
        cfg = PhotometricModelConfig.model_validate(info.settings)
        images: dict[str, np.ndarray] = {c: arrays[f"reference_image.{c}"] for c in info.cameras}
        depths: dict[str, np.ndarray] = {c: arrays[f"depth_mm.{c}"].astype(np.float64) for c in info.cameras}
        servo = cls(
            images,
            StereoRig.from_config(info.camera),
            depths,
            tuple(cfg.cameras),
            cfg.mu,
            cfg.border_px,
            stage,
            cfg.feature,
        )
        servo.reference_residual_q99 = info.residual_q99
        return servo

    def input_distance_q99(self, measurement: Measurement) -> None:
        return None  # an analytic law has no training data to leave

    def spread_q99(self, command: Command) -> None:
        return None

    def residual_q99(self, measurement: Measurement) -> float | None:
        if not self.reference_residual_q99:
            return None
        grey = measurement.details["grey"]
        residual = lighting_free_rms([grey[c] for c in self.cameras], [self._reference[c] for c in self.cameras])
        return residual / self.reference_residual_q99

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return []  # the law's feature is the image itself

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        return []

    def measure(self, frame: StereoFrame) -> Measurement:
        h, w = self.rig.camera.shape
        b = self.border_px
        grey = {
            c: checked_image(frame.images, c, self.rig, "photometric frame")[b : h - b, b : w - b]
            .astype(np.float64)
            .ravel()
            for c in self.cameras
        }
        grey_error = np.concatenate([grey[c] - self._reference[c] for c in self.cameras])  # I − I*
        if self.feature == "normalised":
            parts = [
                normalised_grey(grey[c], f"camera {c!r}'s image")[0] - self._reference_feature[c] for c in self.cameras
            ]
            error = np.concatenate(parts)
            # the image error in the reference's grey levels, the capture's lighting taken out:
            # what the divergence check compares (the raw difference is mostly lighting near the reference)
            in_grey = np.concatenate([e * self._reference_std[c] for e, c in zip(parts, self.cameras)])
        else:
            error = in_grey = grey_error
        return Measurement(
            feature_error=error,
            image_error=float(np.sqrt(np.mean(in_grey**2))),
            image_error_unit="grey",
            mean_offset=float(grey_error.mean()),
            cost=float(np.mean(error**2)),
            details={"grey": grey},
        )

    def pixel_weights(self, measurement: Measurement) -> np.ndarray | None:
        """The pixels' weights ``W`` (N,) in the law, or None: every pixel alike (Collewet &
        Marchand's law). An M-estimator's weights of the residual go here."""
        return None

    def command(self, measurement: Measurement) -> Command:
        e = np.asarray(measurement.feature_error, dtype=np.float64)
        if e.shape != (self._gain_matrix.shape[1],):
            raise ControllerError(
                f"photometric: the feature error has {e.size} entries, the law {self._gain_matrix.shape[1]} pixels"
            )
        weights = self.pixel_weights(measurement)
        if weights is None:
            gain = self._gain_matrix
        else:
            gain = damped_gauss_newton_gain(self.interaction_matrix, self.mu, weights)
        return Command("velocity", screw_rad_to_deg(-gain @ e))


REFERENCE_CAPTURES = 64  # simulated captures at the reference for the residual's 99th percentile


def reference_residual_q99(
    scene: Any,
    rig: StereoRig,
    images: Mapping[str, np.ndarray],
    cameras: Sequence[str],
    border_px: int,
    rotation_center_mm: float,
    sensor: SensorModel,
    seed: int = 0,
) -> float:
    """The 99th percentile (grey levels) of the lighting-free residual of captures at the
    reference pose (:func:`lighting_free_rms`), over the pixels the law uses: what the residual
    is where the law should end (read noise and lighting of ``sensor``; ``images``: the
    reference images ``I*``)."""
    rng = np.random.default_rng(seed)
    pose = displacement_to_pose(np.zeros(6), rotation_center_mm)
    radiance = {c: scene.render(rig.camera, pose @ rig.camera_in_rig(c)) for c in cameras}
    h, w = rig.camera.shape
    b = border_px
    reference = [images[c][b : h - b, b : w - b].astype(np.float64).ravel() for c in cameras]
    rms = []
    for _ in range(REFERENCE_CAPTURES):
        lighting = sensor.draw_lighting(rng)
        current = [
            sensor.expose(radiance[c], lighting, rng)[b : h - b, b : w - b].astype(np.float64).ravel() for c in cameras
        ]
        rms.append(lighting_free_rms(current, reference))
    return round(float(np.quantile(rms, 0.99)), 6)


def lighting_free_rms(current: Sequence[np.ndarray], reference: Sequence[np.ndarray]) -> float:
    """RMS (grey levels) over every camera's pixels of ``((I − m)/σ − (I* − m*)/σ*) · σ*``:
    each current image ``I`` (N,) brought to its reference's ``I*`` (N,) mean and std, so that a
    capture's global lighting gain and offset leave it alone. A flat image (nothing in view)
    counts as zero everywhere after normalising: its residual is σ*, as far as an image can be.

    (A least-squares fit ``a I* + b`` of the difference would let the gain go to zero and call
    a flat image the reference's.)"""
    total, count = 0.0, 0
    for i, r in zip(current, reference):
        i = np.asarray(i, dtype=np.float64)
        r = np.asarray(r, dtype=np.float64)
        r_c = r - r.mean()
        std_r = float(np.sqrt(np.mean(r_c**2)))
        i_c = i - i.mean()
        std_i = float(np.sqrt(np.mean(i_c**2)))
        f = i_c / std_i if std_i > MIN_STD_GREY else np.zeros_like(i_c)
        d = f * std_r - r_c
        total += float(d @ d)
        count += d.size
    return float(np.sqrt(total / count))
