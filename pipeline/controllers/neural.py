"""``neural``: the paper's positioner — descriptor offsets from the reference through a trained MLP.

The estimate is the network's displacement ``p̂`` (mm, deg) for the current image's offsets
``descriptor(current) − descriptor(reference)``, per camera, in the model's input order; the
loop then commands the move toward ``(1 − gain)·p̂`` (section 2.3). With
``subtract_reference`` the network's output at zero offsets (the reference itself) is
subtracted, so that the loop's fixed point is where the descriptors equal the reference's.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.controllers.interface import Command, Measurement
from pipeline.descriptors import Descriptor, checked_values
from pipeline.errors import DescriptorError
from pipeline.marks import Mark
from pipeline.model import PoseRegressor
from pipeline.robots import StereoFrame


@dataclass
class NeuralPositioner:
    """A trained regressor with its descriptor and reference: frame → displacement estimate."""

    regressor: PoseRegressor
    descriptor: Descriptor
    cameras: tuple[str, ...]
    reference_states: dict[str, dict[str, Any]]
    reference_values: dict[str, np.ndarray]
    source: str = "image"  # or "projection": the simulator's exact keypoint projections
    stage: str = "coarse"
    subtract_reference: bool = False
    image_error_name: str = "image_error_px"
    _zero_estimate: np.ndarray | None = field(default=None, repr=False)

    @staticmethod
    def from_regressor(regressor: PoseRegressor, descriptor: Descriptor, stage: str = "coarse",
                       subtract_reference: bool = False) -> "NeuralPositioner":
        info = regressor.info
        ref = info["reference"]
        cams = tuple(info["cameras"])
        return NeuralPositioner(
            regressor=regressor,
            descriptor=descriptor,
            cameras=cams,
            reference_states={c: ref[c]["state"] for c in cams},
            reference_values={c: np.asarray(ref[c]["values"], dtype=np.float64) for c in cams},
            source=info.get("source", "image"),
            stage=stage,
            subtract_reference=subtract_reference,
        )

    def measure(self, frame: StereoFrame) -> Measurement:
        values: dict[str, np.ndarray] = {}
        errors = []
        for cam in self.cameras:
            if self.source == "projection":
                if cam not in frame.keypoints_px:
                    raise DescriptorError(f"camera {cam}: no exact projections in this frame")
                v = self.descriptor.compute_from_points(frame.keypoints_px[cam], self.reference_states[cam])
            else:
                v = self.descriptor.compute(frame.images[cam], self.reference_states[cam])
            values[cam] = v = checked_values(self.descriptor, v)
            errors.append(self.descriptor.image_error_px(v, self.reference_values[cam]))
        offsets = np.concatenate([values[c] - self.reference_values[c] for c in self.cameras])
        if not np.all(np.isfinite(offsets)):
            raise DescriptorError("descriptor offsets are not finite")
        return Measurement(feature_error=offsets, image_error=float(np.mean(errors)), image_error_unit="px",
                           mean_offset=float(offsets.mean()), details={"values": values})

    def estimate(self, offsets: np.ndarray) -> np.ndarray:
        """The displacement estimate (mm, deg) for network inputs ``offsets (D,)``."""
        estimate = self.regressor.predict(offsets)
        if self.subtract_reference:
            if self._zero_estimate is None:
                self._zero_estimate = self.regressor.predict(np.zeros_like(offsets))
            estimate = estimate - self._zero_estimate
        return estimate

    def command(self, measurement: Measurement) -> Command:
        return Command("displacement", self.estimate(measurement.feature_error))

    def input_distance_q99(self, measurement: Measurement) -> float | None:
        return self.regressor.input_distance_q99(measurement.feature_error)

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return self.descriptor.marks(self.reference_values[camera], reference=True)

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        return self.descriptor.marks(measurement.details["values"][camera], reference=False)
