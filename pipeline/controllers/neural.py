"""``neural``: the paper's positioner — descriptor offsets from the reference through a trained MLP.

The estimate is the network's displacement ``p̂`` (mm, deg) for the current image's offsets
``descriptor(current) − descriptor(reference)``, per camera, in the model's input order; the
loop then commands the move toward ``(1 − gain)·p̂`` (section 2.3). With
``subtract_reference`` the network's output at zero offsets (the reference itself) is
subtracted, so that the loop's fixed point is where the descriptors equal the reference's.
The networks are fitted by :mod:`pipeline.fitting` (the train stage).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pipeline.controllers.interface import CONTROLLERS, Command, Measurement
from pipeline.descriptors.base import Descriptor, checked_values, checked_values_of
from pipeline.descriptors.points import PointsDescriptor
from pipeline.errors import DescriptorError, ModelError, PipelineError
from pipeline.marks import Mark
from pipeline.model import NeuralModelConfig, PoseRegressor
from pipeline.robots.base import StereoFrame


@CONTROLLERS.register("neural", settings=NeuralModelConfig)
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
    _biases: np.ndarray | None = field(default=None, repr=False)
    # What every measure needs, arranged once: the reference states and values in camera order.
    _states: list[dict[str, Any]] = field(init=False, repr=False)
    _reference_rows: np.ndarray = field(init=False, repr=False)  # (cameras, D)

    def __post_init__(self) -> None:
        self._states = [self.reference_states[c] for c in self.cameras]
        self._reference_rows = np.stack([np.asarray(self.reference_values[c], dtype=np.float64) for c in self.cameras])

    @staticmethod
    def from_regressor(
        regressor: PoseRegressor, descriptor: Descriptor, stage: str = "coarse", subtract_reference: bool = False
    ) -> NeuralPositioner:
        info = regressor.info
        if info is None or info.reference is None:
            raise ModelError("a network without its model file has no reference to servo to")
        ref = info.reference
        cams = tuple(info.cameras)
        return NeuralPositioner(
            regressor=regressor,
            descriptor=descriptor,
            cameras=cams,
            reference_states={c: ref[c].state for c in cams},
            reference_values={c: np.asarray(ref[c].values, dtype=np.float64) for c in cams},
            source=info.source or "image",
            stage=stage,
            subtract_reference=subtract_reference,
        )

    def with_reference(self, frames: Sequence[Mapping[str, np.ndarray]]) -> NeuralPositioner:
        """The positioner for trials whose reference is ``frames`` (captures at the reference
        pose in the trials' scene): the descriptor's reference state taken from the first, its
        reference values the mean over all (as featurize takes them over the captures about the
        reference). The networks and their error at the reference stay the model's."""
        if self.source == "projection":
            raise PipelineError("a reference from the trials' scene needs image descriptors, not exact projections")
        states, values = {}, {}
        for cam in self.cameras:
            states[cam] = self.descriptor.reference(np.asarray(frames[0][cam]))
            rows = checked_values_of(self.descriptor, [np.asarray(f[cam]) for f in frames], [states[cam]] * len(frames))
            values[cam] = rows.mean(axis=0)
        return replace(self, reference_states=states, reference_values=values)

    def measure(self, frame: StereoFrame) -> Measurement:
        if self.source == "projection":
            points = self.descriptor
            assert isinstance(points, PointsDescriptor)  # the one descriptor with a projection source
            for cam in self.cameras:
                if cam not in frame.keypoints_px:
                    raise DescriptorError(f"camera {cam}: no exact projections in this frame")
            values = np.stack(
                [
                    checked_values(points, points.compute_from_points(frame.keypoints_px[cam], state))
                    for cam, state in zip(self.cameras, self._states)
                ]
            )
        else:  # every camera's image in one call: moments computes them in one pass
            values = checked_values_of(self.descriptor, [frame.images[c] for c in self.cameras], self._states)
        offsets = (values - self._reference_rows).reshape(-1)  # the cameras' offsets, concatenated
        total = float(np.add.reduce(offsets))  # .mean()'s sum; not finite if an offset is not
        if not math.isfinite(total) and not np.isfinite(offsets).all():
            raise DescriptorError("descriptor offsets are not finite")
        errors = [self.descriptor.image_error_px(v, r) for v, r in zip(values, self._reference_rows)]
        # sum / len is np.mean's arithmetic for one or two cameras, total / size is .mean()'s
        return Measurement(
            feature_error=offsets,
            image_error=sum(errors) / len(errors),
            image_error_unit="px",
            mean_offset=total / offsets.size,
            details={"values": dict(zip(self.cameras, values))},
        )

    @property
    def ensemble_size(self) -> int:
        """How many networks the estimate is the mean of."""
        return len(self.regressor.networks)

    def estimates(self, offsets: np.ndarray) -> np.ndarray:
        """Every network's displacement estimate (K, 6) (mm, deg) for inputs ``offsets (D,)``.

        With ``subtract_reference`` each network's mean error about the reference (stored by
        train) is subtracted, so the loop's fixed point is the reference pose itself.
        """
        each = self.regressor.predict_members(offsets)
        if self.subtract_reference:
            if self._biases is None:
                self._biases = self.regressor.reference_biases()
            each = each - self._biases
        return each

    def estimate(self, offsets: np.ndarray) -> np.ndarray:
        """The displacement estimate (mm, deg): the networks' mean."""
        return self.estimates(offsets).mean(axis=0)

    def command(self, measurement: Measurement) -> Command:
        each = self.estimates(measurement.feature_error)
        k = len(each)
        # each.mean(axis=0) and, below, .std(axis=0, ddof=1): numpy's own arithmetic, the same
        # bits, without their Python wrappers (a tenth of the move's budget)
        estimate = np.add.reduce(each, axis=0) / k
        spread = None
        if k > 1:
            # the disagreement train measured (spread_q99) is of the bias-corrected networks:
            # compare like with like whether or not the bias is subtracted from the estimate
            if self.subtract_reference:
                d = each - estimate
            else:
                if self._biases is None:
                    self._biases = self.regressor.reference_biases()
                centred = each - self._biases
                d = centred - np.add.reduce(centred, axis=0) / k
            np.multiply(d, d, out=d)
            spread = np.sqrt(np.add.reduce(d, axis=0) / (k - 1))
        return Command("displacement", estimate, spread)

    def spread_q99(self, command: Command) -> float | None:
        """The networks' disagreement, per axis over its 99th percentile about the reference, at
        its worst axis (None for one network)."""
        q99 = self.regressor.info.spread_q99 if self.regressor.info else None
        if command.spread is None or not q99:
            return None
        return float(np.max(command.spread / np.maximum(np.asarray(q99, dtype=np.float64), 1e-12)))

    def input_distance_q99(self, measurement: Measurement) -> float | None:
        return self.regressor.input_distance_q99(measurement.feature_error)

    def residual_q99(self, measurement: Measurement) -> None:
        return None  # the domain and spread checks say where the networks' fixed point can be trusted

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return self.descriptor.marks(self.reference_values[camera], reference=True)

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        return self.descriptor.marks(measurement.details["values"][camera], reference=False)

    @classmethod
    def from_model(
        cls, regressor: PoseRegressor, descriptor: Descriptor, stage: str, subtract_reference: bool
    ) -> NeuralPositioner:
        return cls.from_regressor(regressor, descriptor, stage, subtract_reference)
