"""What every controller offers the look-and-move loop: ``measure(frame)`` then ``command(m)``.

A controller is built once from the reference frame (an 8-bit image per camera) and what its
law needs (the rig with its intrinsics, the scene's 3-D points or depth maps, options). At
each image the loop calls

    measurement = controller.measure(frame)      # may raise DescriptorError: a lost feature
    command = controller.command(measurement)
    robot.move_relative(command.move(gain, rotation_center_mm))

A :class:`Command` is either a *displacement* (an estimate ``p̂`` of the rig's current
displacement from the reference, mm and deg in the project's convention; the loop moves to
``(1 − gain) · p̂`` as it does for the network's estimate) or a *velocity* (the rig-frame body
screw of the law at λ = 1, mm and deg per move; the loop scales it by its gain and executes it
for one move, :func:`~pipeline.controllers.twist.screw_to_move`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np

from pipeline.camera import CAMERA_NAMES, StereoRig
from pipeline.controllers import CONTROLLERS  # noqa: F401  (re-exported: the controllers register with it)
from pipeline.controllers.twist import screw_deg_to_rad, screw_to_move
from pipeline.errors import ControllerError
from pipeline.geometry import Pose, servo_move
from pipeline.marks import Crosses, Mark
from pipeline.robots.base import StereoFrame

CommandKind = Literal["displacement", "velocity"]

IMAGE_ERROR_NAMES = {"px": "image_error_px", "grey": "image_error_rms_grey"}


@dataclass(frozen=True)
class Measurement:
    """What a controller saw in one frame.

    - ``feature_error``: the law's error vector ``s − s*`` (IBVS: normalised point coordinates
      of every camera, stacked; PBVS: the pose error ``p̂``, mm and deg; photometric: grey
      levels of every pixel used, stacked).
    - ``image_error``: a 2-D error in ``image_error_unit``: ``"px"`` (points: mean distance of
      the matched points to the reference points) or ``"grey"`` (photometric: RMS grey-level
      difference to the reference image); ``image_error_name`` is the column name to log it as.
    - ``mean_offset``: the mean of the image offsets, in the same unit (points: of the pixel
      offsets ``(u, v) − (u*, v*)``, so the paper's 0.001 px rule means what it means for the
      network's points descriptor; photometric: of ``I − I*``), for the stopping rule on its
      change between moves.
    - ``cost``: the law's own cost, the mean square of ``feature_error`` in its units (points:
      px² of the image offsets; photometric: of ``s − s*``), for the ``cost_change`` stopping
      rule; None for a positioner without one (the network).
    - ``points_px``: points controllers' matched image points per camera (N, 2), for overlays.
    - ``details``: what this controller's ``command`` needs beyond the error (e.g. current
      depths, the PnP pose).
    """

    feature_error: np.ndarray
    image_error: float
    image_error_unit: Literal["px", "grey"]
    mean_offset: float
    cost: float | None = None
    points_px: dict[str, np.ndarray] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def image_error_name(self) -> str:
        return IMAGE_ERROR_NAMES[self.image_error_unit]


@dataclass(frozen=True)
class Command:
    """A controller's output for one image.

    ``vector`` is ``(tx, ty, tz, rx, ry, rz)`` in mm and deg: for ``"displacement"`` the
    estimate ``p̂`` of the current displacement from the reference; for ``"velocity"`` the
    rig-frame body screw ``(v, ω)`` at λ = 1, per move. ``spread`` (same units, optional) is
    the per-axis disagreement of an ensemble's members: the controller's own uncertainty.
    """

    kind: CommandKind
    vector: np.ndarray
    spread: np.ndarray | None = None

    def __post_init__(self) -> None:
        v = np.asarray(self.vector, dtype=np.float64).reshape(-1)
        if self.kind not in ("displacement", "velocity"):
            raise ControllerError(f"command kind must be 'displacement' or 'velocity', got {self.kind!r}")
        if v.shape != (6,):
            raise ControllerError(f"a command is 6 numbers (mm, deg), got {v.size}")
        object.__setattr__(self, "vector", v)

    def move(self, gain: float, rotation_center_mm: float) -> Pose:
        """The relative tool move ``M`` (``T_new = T_current · M``) of this command at ``gain``.

        Displacement: from ``p̂`` to ``(1 − gain) · p̂`` (:func:`pipeline.geometry.servo_move`);
        velocity: ``exp(gain · ξ)``. A non-finite command raises :class:`ControllerError`.
        """
        if not np.all(np.isfinite(self.vector)):
            raise ControllerError(f"{self.kind} command is not finite: {self.vector.tolist()}")
        if self.kind == "displacement":
            return servo_move(self.vector, rotation_center_mm, gain)
        return screw_to_move(gain * screw_deg_to_rad(self.vector))

    def commanded(self, gain: float) -> np.ndarray:
        """What the trials table records of the move sent: the change of displacement
        ``−gain·p̂`` (displacement), or the screw ``gain·ξ`` (velocity), mm and deg."""
        return -gain * self.vector if self.kind == "displacement" else gain * self.vector


@runtime_checkable
class Controller(Protocol):
    """A visual servoing law: image → measurement → command, and how to draw what it sees."""

    cameras: tuple[str, ...]
    stage: str  # "coarse" or "fine" in a two-stage trial
    image_error_name: str  # the trials table's column for its image error: image_error_px, image_error_rms_grey

    def measure(self, frame: StereoFrame) -> Measurement: ...

    def command(self, measurement: Measurement) -> Command: ...

    def input_distance_q99(self, measurement: Measurement) -> float | None:
        """How far the input lies from training data (the extrapolation check); None: no check."""
        ...

    def spread_q99(self, command: Command) -> float | None:
        """The command's own uncertainty (an ensemble's disagreement) over its usual level at the
        reference, worst axis; None for a controller without one."""
        ...

    def residual_q99(self, measurement: Measurement) -> float | None:
        """The image residual over its 99th percentile at the reference (a law that settles in a
        local minimum far from the reference image); None: no check."""
        ...

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        """What the reference looks like to the law, drawn on the reference image."""
        ...

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        """What the law saw in the current image."""
        ...


def checked_cameras(cameras: Sequence[str], what: str) -> tuple[str, ...]:
    cams = tuple(cameras)
    if not cams or len(set(cams)) != len(cams) or any(c not in CAMERA_NAMES for c in cams):
        raise ControllerError(f"{what}: cameras must be distinct names among {CAMERA_NAMES}, got {list(cams)}")
    return cams


def checked_image(images: Mapping[str, np.ndarray], camera: str, rig: StereoRig, what: str) -> np.ndarray:
    """The grey image of ``camera``, checked against the rig's image shape."""
    if camera not in images:
        raise ControllerError(f"{what}: no image from camera {camera!r} (have {sorted(images)})")
    img = np.asarray(images[camera])
    if img.shape != rig.camera.shape:
        raise ControllerError(
            f"{what}: camera {camera!r} image has shape {img.shape}, the rig's camera {rig.camera.shape}"
        )
    return img


class PointMarks:
    """Marks of the point laws: ``X`` at the reference points, ``+`` at the matched ones (Fig. 8)."""

    image_error_name = "image_error_px"

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return [("points", Crosses(self._trackers[camera].reference_px, diagonal=True))]  # type: ignore[attr-defined]

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        return [("points", Crosses(measurement.points_px[camera], diagonal=False))]

    def input_distance_q99(self, measurement: Measurement) -> None:
        return None  # an analytic law has no training data to leave

    def spread_q99(self, command: Command) -> None:
        return None

    def residual_q99(self, measurement: Measurement) -> None:
        return None  # the points' error itself is the law's residual: it settles at zero
