"""``pbvs``: position-based visual servoing from PnP on the four points (Chaumette & Hutchinson 2006).

The rig pose is estimated from the detected points and their known 3-D layout
(:mod:`pipeline.controllers.pnp`: ``cv2.solvePnP`` refined by Levenberg–Marquardt on the
left camera, or a joint fit over both cameras). The command is the pose of the current
estimate relative to the *reference image's* estimate,

    p̂ = pose_to_displacement(T̂_ref⁻¹ · T̂_cur, rotation_center_mm)

so that the systematic part of the PnP error (dot centroids are not the projections of the
disc centres, calibration) is the same in both and cancels; ``p̂`` is the rig's displacement
from the reference in the project's convention (mm, deg, about ``rotation_center_mm``), and
the loop moves to ``(1 − gain) · p̂``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import numpy as np
from pydantic import Field

from pipeline.camera import StereoRig
from pipeline.controllers.ibvs import _points_descriptor, _rig
from pipeline.controllers.interface import CONTROLLERS, Command, Measurement, PointMarks, checked_cameras, checked_image
from pipeline.controllers.pnp import rig_pose_from_points
from pipeline.controllers.point_features import PointTracker
from pipeline.controllers.reference import (
    PeerInputs,
    peer_info,
    reference_material,
    save_controller,
    scene_keypoints_mm,
)
from pipeline.descriptors.points import PointsDescriptor
from pipeline.errors import ControllerError
from pipeline.geometry import Pose, pose_to_displacement
from pipeline.io import Outputs
from pipeline.model_file import CameraName, ModelFile, left_camera_only
from pipeline.robots import StereoFrame
from pipeline.settings import Section


class PbvsModelConfig(Section):
    """``models.<name>`` of a PnP PBVS controller: its dataset's reference frame and cameras."""

    controller: Literal["pbvs"]
    dataset: str  # the reference frame, the pose ranges of the trials, the scene's 3-D layout
    cameras: list[CameraName] = Field(default_factory=left_camera_only, min_length=1, max_length=2)


@CONTROLLERS.register("pbvs", settings=PbvsModelConfig)
class PointPBVS(PointMarks):
    """PnP-based PBVS; ``command`` gives a ``"displacement"`` command (the estimate ``p̂``).

    ``reference_images``: the reference frame's 8-bit images by camera name; ``points_mm``:
    the scene's 3-D points (N, 3) in the reference rig frame; ``cameras``: ``("left",)``
    (mono) or ``("left", "right")`` (joint stereo fit).
    """

    kind = "displacement"

    def __init__(
        self,
        reference_images: Mapping[str, np.ndarray],
        rig: StereoRig,
        points_mm: np.ndarray,
        rotation_center_mm: float,
        cameras: tuple[str, ...] = ("left",),
        descriptor: PointsDescriptor | None = None,
        stage: str = "coarse",
    ) -> None:
        self.cameras = checked_cameras(cameras, "pbvs")
        self.stage = stage
        if not np.isfinite(rotation_center_mm):
            raise ControllerError(f"pbvs: rotation_center_mm must be finite, got {rotation_center_mm}")
        self.rig = rig
        self.rotation_center_mm = float(rotation_center_mm)
        self.points_mm = np.asarray(points_mm, dtype=np.float64)
        self._k = rig.camera.intrinsic_matrix()
        self._trackers = {
            c: PointTracker(
                c, checked_image(reference_images, c, rig, "pbvs reference"), rig, self.points_mm, descriptor
            )
            for c in self.cameras
        }
        self._cameras_in_rig = {c: rig.camera_in_rig(c) for c in self.cameras}
        self.reference_pose = self._rig_pose({c: t.reference_px for c, t in self._trackers.items()})

    @classmethod
    def fit(cls, model: str, cfg: PbvsModelConfig, inputs: PeerInputs, out: Outputs) -> dict[str, Any]:
        """The model files: the reference images, the 3-D layout, the points descriptor's settings."""
        ref = reference_material(cfg.dataset, cfg.cameras)
        points_mm = scene_keypoints_mm(ref, f"models.{model}")
        info = {
            **peer_info("pbvs", cfg, inputs.datasets, ref),
            "points_mm": points_mm.tolist(),
            "descriptor": "points",
            "descriptor_settings": {"key": "points", "values": inputs.descriptors.points.model_dump(mode="json")},
        }
        cls(
            ref.images,
            _rig(ref.camera),
            points_mm,
            ref.rotation_center_mm,
            tuple(cfg.cameras),
            _points_descriptor(inputs),
        )  # refuse a reference the law cannot work from, now
        save_controller(out, model, info, ref.images)
        return {"model": model, "controller": "pbvs"}

    @classmethod
    def from_model(cls, info: ModelFile, arrays: dict[str, np.ndarray], descriptor: Any, stage: str) -> PointPBVS:
        cfg = PbvsModelConfig.model_validate(info.settings)
        images: dict[str, np.ndarray] = {c: arrays[f"reference_image.{c}"] for c in info.cameras}
        return cls(
            images,
            StereoRig.from_config(info.camera),
            np.asarray(info.points_mm),
            info.rotation_center_mm,
            tuple(cfg.cameras),
            descriptor,
            stage,
        )

    def _rig_pose(self, points_px: Mapping[str, np.ndarray]) -> Pose:
        return rig_pose_from_points(self.points_mm, points_px, self._k, self._cameras_in_rig)

    def displacement_from_points(self, points_px: Mapping[str, np.ndarray]) -> tuple[np.ndarray, Pose]:
        """``(p̂, T̂_obj_rig)`` from numbered image points (N, 2) per camera of this law.

        ``p̂`` (mm, deg) is the estimated pose relative to the reference image's estimate.
        """
        missing = [c for c in self.cameras if c not in points_px]
        if missing:
            raise ControllerError(f"pbvs: no image points for camera(s) {missing}")
        current = self._rig_pose({c: points_px[c] for c in self.cameras})
        return pose_to_displacement(self.reference_pose.inverse() @ current, self.rotation_center_mm), current

    def measure(self, frame: StereoFrame) -> Measurement:
        points = {
            c: t.detect(checked_image(frame.images, c, self.rig, "pbvs frame")) for c, t in self._trackers.items()
        }
        estimate, current = self.displacement_from_points(points)
        offsets_px = np.concatenate([points[c] - self._trackers[c].reference_px for c in self.cameras])
        return Measurement(
            feature_error=estimate,
            image_error=float(np.linalg.norm(offsets_px, axis=1).mean()),
            image_error_unit="px",
            mean_offset=float(offsets_px.mean()),
            cost=float(np.mean(offsets_px**2)),
            points_px=points,
            details={"rig_pose": current},
        )

    def command(self, measurement: Measurement) -> Command:
        return Command("displacement", measurement.feature_error)
