"""``ibvs``: classic image-based visual servoing on four points (Chaumette & Hutchinson 2006).

Feature ``s``: the normalised image coordinates ``(x, y)`` of the points in each camera used
(pixel positions from the points descriptor, through K⁻¹). Law, at λ = 1:

    v_rig = −L̂⁺ (s − s*),   L̂ = [L_left · ᶜVᵣ(left); L_right · ᶜVᵣ(right)]

each camera's point interaction matrices (:mod:`pipeline.controllers.interaction`) mapped to
the rig frame by the twist transformation of the rig in that camera (the rig's screw seen
from the camera), ``L̂⁺`` the Moore–Penrose pseudo-inverse. ``L̂`` is taken

- ``"desired"`` (default): at the reference features ``s*`` and the desired depths ``Z*``
  (the known 3-D layout at the reference pose); constant, so its pseudo-inverse is computed
  once;
- ``"current"``: at the current features and current depths;
- ``"mean"``: the mean of the two (Chaumette & Hutchinson 2006, section IV-A.2).

The points (``points``) are the scene's four dots (``"dots"``, :mod:`.point_features`, with the
known 3-D layout), or the four windows that table 4's correlation network matches in each
camera (``"correlation"``, :mod:`.window_features`): their reference positions the dataset's
reference values, their depths the scene's at the reference (no 3-D layout, so only
``interaction: desired``).

Current depths come from the current image points: ``"pnp"`` (the rig pose from PnP on the
known layout, mono or joint stereo, :mod:`pipeline.controllers.pnp`, then each point's depth
in each camera) or ``"triangulation"`` (``cv2.triangulatePoints`` of the left and right
points; needs both cameras' images even for a mono law).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any, Literal

import cv2
import numpy as np
from pydantic import Field

from pipeline import paths
from pipeline.camera import StereoRig
from pipeline.controllers.interaction import normalised_coordinates, point_interaction_matrix
from pipeline.controllers.interface import CONTROLLERS, Command, Measurement, PointMarks, checked_cameras, checked_image
from pipeline.controllers.pnp import rig_pose_from_points
from pipeline.controllers.point_features import PointTracker
from pipeline.controllers.reference import (
    PeerInputs,
    ReferenceMaterial,
    peer_info,
    reference_depth_maps,
    reference_material,
    save_controller,
    scene_keypoints_mm,
)
from pipeline.controllers.twist import screw_rad_to_deg, velocity_twist_matrix
from pipeline.controllers.window_features import WindowTracker, window_depths_mm
from pipeline.descriptors.points import PointsDescriptor
from pipeline.errors import ControllerError, DescriptorError
from pipeline.io import Outputs
from pipeline.model_file import CameraName, CameraReference, ModelFile, left_camera_only
from pipeline.robots import StereoFrame
from pipeline.settings import Section

InteractionAt = Literal["desired", "current", "mean"]
DepthSource = Literal["pnp", "triangulation"]
PointSource = Literal["dots", "correlation"]
MIN_SINGULAR_RATIO = 1e-9  # σ_min / σ_max below which L̂ is treated as rank-deficient


class IbvsModelConfig(Section):
    """``models.<name>`` of a point-IBVS controller: its dataset's reference frame and the law's options."""

    controller: Literal["ibvs"]
    dataset: str  # the reference frame, the pose ranges of the trials, the scene's 3-D layout
    cameras: list[CameraName] = Field(default_factory=left_camera_only, min_length=1, max_length=2)
    interaction: InteractionAt = "desired"  # where L̂ is taken
    current_depth: DepthSource = "pnp"  # how current depths are estimated (interaction current or mean)
    points: PointSource = "dots"  # the scene's dots, or the correlation descriptor's windows (desired L̂ only)


@CONTROLLERS.register("ibvs", settings=IbvsModelConfig)
class PointIBVS(PointMarks):
    """Point IBVS; ``command`` gives a ``"velocity"`` command (rig-frame screw at λ = 1).

    ``reference_images``: the reference frame's 8-bit images by camera name; ``points_mm``:
    the scene's 3-D points (N, 3) in the reference rig frame; ``cameras``: ``("left",)`` for
    mono, ``("left", "right")`` for stereo. ``windows``: instead of dots, per camera a
    :class:`~pipeline.controllers.window_features.WindowTracker` and the windows' depths at the
    reference (mm, (4,)); then ``points_mm`` is unused and ``interaction`` must be ``"desired"``.
    """

    kind = "velocity"

    def __init__(
        self,
        reference_images: Mapping[str, np.ndarray],
        rig: StereoRig,
        points_mm: np.ndarray | None,
        cameras: tuple[str, ...] = ("left",),
        interaction: InteractionAt = "desired",
        current_depth: DepthSource = "pnp",
        descriptor: PointsDescriptor | None = None,
        stage: str = "coarse",
        windows: Mapping[str, tuple[WindowTracker, np.ndarray]] | None = None,
    ) -> None:
        self.cameras = checked_cameras(cameras, "ibvs")
        self.stage = stage
        if interaction not in ("desired", "current", "mean"):
            raise ControllerError(f"ibvs: interaction must be 'desired', 'current' or 'mean', got {interaction!r}")
        if current_depth not in ("pnp", "triangulation"):
            raise ControllerError(f"ibvs: current_depth must be 'pnp' or 'triangulation', got {current_depth!r}")
        self.rig = rig
        self.interaction = interaction
        self.current_depth = current_depth
        self._k = rig.camera.intrinsic_matrix()
        self._trackers: dict[str, WindowTracker | PointTracker]
        self.points_mm: np.ndarray | None
        if windows is not None:
            if interaction != "desired":
                raise ControllerError(
                    f"ibvs: on correlation windows the law has no 3-D layout for current depths; "
                    f"interaction must be 'desired', got {interaction!r}"
                )
            missing = [c for c in self.cameras if c not in windows]
            if missing:
                raise ControllerError(f"ibvs: no correlation windows for camera(s) {missing}")
            self.points_mm = None
            self._trackers = {c: windows[c][0] for c in self.cameras}
            self._cam_rig = {c: rig.camera_in_rig(c).inverse() for c in self.cameras}
            desired_depths = {c: np.asarray(windows[c][1], dtype=np.float64) for c in self.cameras}
        else:
            self.points_mm = np.asarray(points_mm, dtype=np.float64)
            tracked = self.cameras
            if interaction != "desired" and current_depth == "triangulation":
                tracked = tuple(dict.fromkeys(("left", "right") + self.cameras))
            self._trackers = {
                c: PointTracker(
                    c, checked_image(reference_images, c, rig, "ibvs reference"), rig, self.points_mm, descriptor
                )
                for c in tracked
            }
            self._cam_rig = {c: rig.camera_in_rig(c).inverse() for c in tracked}  # T_cam_rig
            # At the reference the rig frame is the layout's frame: Z* is each point's depth there.
            desired_depths = {c: self._cam_rig[c].apply(self.points_mm)[:, 2] for c in self.cameras}
        self._twist = {c: velocity_twist_matrix(self._cam_rig[c]) for c in self.cameras}
        self._desired_xy = {c: normalised_coordinates(t.reference_px, self._k) for c, t in self._trackers.items()}
        self._desired_l = self._stacked({c: (self._desired_xy[c], desired_depths[c]) for c in self.cameras})
        self._desired_pinv = _checked_pinv(self._desired_l, "at the desired features")

    @classmethod
    def fit(cls, model: str, cfg: IbvsModelConfig, inputs: PeerInputs, out: Outputs) -> dict[str, Any]:
        """The model files: the reference images and the 3-D layout and the points descriptor's
        settings (dots), or the windows' reference state and depths and the correlation
        descriptor's settings (correlation)."""
        ref = reference_material(cfg.dataset, cfg.cameras)
        if cfg.points == "correlation":
            return cls._fit_windows(model, cfg, inputs, out, ref)
        points_mm = scene_keypoints_mm(ref, f"models.{model}")
        info = {
            **peer_info("ibvs", cfg, inputs.datasets, ref),
            "points_mm": points_mm.tolist(),
            "descriptor": "points",
            "descriptor_settings": {"key": "points", "values": inputs.descriptors.points.model_dump(mode="json")},
        }
        cls(
            ref.images,
            _rig(ref.camera),
            points_mm,
            tuple(cfg.cameras),
            cfg.interaction,
            cfg.current_depth,
            _points_descriptor(inputs),
        )  # refuse a reference the law cannot work from, now
        save_controller(out, model, info, ref.images)
        return {"model": model, "controller": "ibvs"}

    @classmethod
    def _fit_windows(
        cls, model: str, cfg: IbvsModelConfig, inputs: PeerInputs, out: Outputs, ref: ReferenceMaterial
    ) -> dict[str, Any]:
        what = f"models.{model}"
        path = paths.features_dir(cfg.dataset) / "correlation.reference.json"
        try:
            recorded = json.loads(path.read_text())["cameras"]
            states = {
                c: (recorded[c]["state"], np.asarray(recorded[c]["values"], dtype=np.float64)) for c in cfg.cameras
            }
        except FileNotFoundError:
            raise ControllerError(
                f"{what}: {path} not found (dataset {cfg.dataset!r} has no correlation descriptor: add it to "
                f"datasets.{cfg.dataset}.descriptors)"
            ) from None
        except (ValueError, KeyError, TypeError) as err:
            raise ControllerError(f"{path}: not a correlation reference state ({type(err).__name__}: {err})") from None
        _, depth_maps = reference_depth_maps(ref, cfg.cameras, what)
        depths: dict[str, np.ndarray] = {
            c: window_depths_mm(depth_maps[c], states[c][1].reshape(-1, 2), c) for c in cfg.cameras
        }
        descriptor = inputs.descriptor("correlation")
        windows = {c: CameraReference(state=states[c][0], values=states[c][1].tolist()) for c in cfg.cameras}
        info = {
            **peer_info("ibvs", cfg, inputs.datasets, ref),
            "windows": windows,
            "descriptor": "correlation",
            "descriptor_settings": {
                "key": "correlation",
                "values": inputs.descriptors.correlation.model_dump(mode="json"),
            },
        }
        cls._from_windows(ref.images, _rig(ref.camera), cfg, windows, depths, descriptor, "coarse")
        save_controller(out, model, info, ref.images, {f"window_depth_mm.{c}": depths[c] for c in cfg.cameras})
        return {"model": model, "controller": "ibvs"}

    @classmethod
    def _from_windows(
        cls,
        images: Mapping[str, np.ndarray],
        rig: StereoRig,
        cfg: IbvsModelConfig,
        windows: Mapping[CameraName, CameraReference],
        depths: Mapping[str, np.ndarray],
        descriptor: Any,
        stage: str,
    ) -> PointIBVS:
        trackers: dict[str, tuple[WindowTracker, np.ndarray]] = {
            c: (WindowTracker(c, windows[c].state, np.asarray(windows[c].values), descriptor), depths[c])
            for c in cfg.cameras
        }
        return cls(
            images, rig, None, tuple(cfg.cameras), cfg.interaction, cfg.current_depth, None, stage, windows=trackers
        )

    @classmethod
    def from_model(cls, info: ModelFile, arrays: dict[str, np.ndarray], descriptor: Any, stage: str) -> PointIBVS:
        cfg = IbvsModelConfig.model_validate(info.settings)
        images: dict[str, np.ndarray] = {c: arrays[f"reference_image.{c}"] for c in info.cameras}
        rig = StereoRig.from_config(info.camera)
        if cfg.points == "correlation":
            depths: dict[str, np.ndarray] = {c: arrays[f"window_depth_mm.{c}"].astype(np.float64) for c in cfg.cameras}
            return cls._from_windows(images, rig, cfg, info.windows or {}, depths, descriptor, stage)
        return cls(
            images,
            rig,
            np.asarray(info.points_mm),
            tuple(cfg.cameras),
            cfg.interaction,
            cfg.current_depth,
            descriptor,
            stage,
        )

    def _stacked(self, xy_depth: Mapping[str, tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
        """``L̂`` (2N·cameras, 6) in the rig frame from each camera's features and depths."""
        return np.vstack([point_interaction_matrix(*xy_depth[c]) @ self._twist[c] for c in self.cameras])

    def measure(self, frame: StereoFrame) -> Measurement:
        points = {
            c: t.detect(checked_image(frame.images, c, self.rig, "ibvs frame")) for c, t in self._trackers.items()
        }
        xy = {c: normalised_coordinates(points[c], self._k) for c in points}
        error = np.concatenate([(xy[c] - self._desired_xy[c]).ravel() for c in self.cameras])
        offsets_px = np.concatenate([points[c] - self._trackers[c].reference_px for c in self.cameras])
        details = {"xy": {c: xy[c] for c in self.cameras}}
        if self.interaction != "desired":
            details["depths_mm"] = self._current_depths(points)
        return Measurement(
            feature_error=error,
            image_error=float(np.linalg.norm(offsets_px, axis=1).mean()),
            image_error_unit="px",
            mean_offset=float(offsets_px.mean()),
            cost=float(np.mean(offsets_px**2)),
            points_px={c: points[c] for c in self.cameras},
            details=details,
        )

    def _current_depths(self, points: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        # only dots have current depths: on windows the interaction is "desired" (__init__)
        assert self.points_mm is not None
        if self.current_depth == "pnp":
            obj_rig = rig_pose_from_points(
                self.points_mm,
                {c: points[c] for c in self.cameras},
                self._k,
                {c: self.rig.camera_in_rig(c) for c in self.cameras},
            )
            in_rig = obj_rig.inverse().apply(self.points_mm)
        else:
            proj = {c: self._k @ self._cam_rig[c].as_matrix()[:3] for c in ("left", "right")}
            hom = cv2.triangulatePoints(proj["left"], proj["right"], points["left"].T.copy(), points["right"].T.copy())
            in_rig = (hom[:3] / hom[3]).T
        depths = {c: self._cam_rig[c].apply(in_rig)[:, 2] for c in self.cameras}
        for c, z in depths.items():
            if not (np.all(np.isfinite(z)) and np.all(z > 0)):
                raise DescriptorError(
                    f"ibvs: camera {c!r}: current depths {np.round(z, 1).tolist()} mm "
                    f"({self.current_depth}) are not all in front of the camera"
                )
        return depths

    def command(self, measurement: Measurement) -> Command:
        e = np.asarray(measurement.feature_error, dtype=np.float64)
        if e.shape != (self._desired_l.shape[0],):
            raise ControllerError(
                f"ibvs: the feature error has {e.size} entries, the law "
                f"{self._desired_l.shape[0]} ({len(self.cameras)} camera(s))"
            )
        if self.interaction == "desired":
            pinv = self._desired_pinv
        else:
            xy, depths = measurement.details["xy"], measurement.details["depths_mm"]
            current = self._stacked({c: (xy[c], depths[c]) for c in self.cameras})
            l_hat = current if self.interaction == "current" else 0.5 * (current + self._desired_l)
            try:
                pinv = _checked_pinv(l_hat, f"at the {self.interaction} features")
            except ControllerError as err:  # degenerate current points: the trial diverges
                raise DescriptorError(str(err)) from None
        return Command("velocity", screw_rad_to_deg(-pinv @ e))


def _checked_pinv(l_hat: np.ndarray, where: str) -> np.ndarray:
    s = np.linalg.svd(l_hat, compute_uv=False)
    if s.size < 6 or s[-1] <= MIN_SINGULAR_RATIO * s[0]:
        raise ControllerError(
            f"ibvs: the interaction matrix {where} has rank < 6 (singular values {np.array2string(s, precision=3)})"
        )
    return np.linalg.pinv(l_hat)


def _points_descriptor(inputs: PeerInputs) -> PointsDescriptor:
    """The points descriptor with its settings from ``descriptors.points``."""
    descriptor = inputs.descriptor("points")
    assert isinstance(descriptor, PointsDescriptor)  # the registry's "points" is this class
    return descriptor


def _rig(camera: dict[str, Any]) -> StereoRig:
    from pipeline.camera import CameraConfig

    return StereoRig.from_config(CameraConfig.model_validate(camera))
