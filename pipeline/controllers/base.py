"""What the servo loop drives: a positioner that measures a frame and commands a move.

A positioner is built from a model file (a trained network, or a peer controller's
reference) and offers

- ``measure(frame) -> Measurement``: the feature error against the reference, the image error
  (px) and the mean offset that the paper's stopping rule watches;
- ``command(measurement) -> Command``: what to do about it — either an estimate ``p̂`` of the
  current displacement (position-based: the loop moves toward ``(1 − gain)·p̂``), or a
  rig-frame velocity screw for one look-and-move step at gain 1 (image-based);
- ``input_distance_q99(measurement)``: how far the input lies from the training data (the
  extrapolation check), or None for positioners without one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from pipeline.geometry import Pose
from pipeline.robots import StereoFrame

DISPLACEMENT, VELOCITY = "displacement", "velocity"


@dataclass
class Measurement:
    """What a positioner sees in one frame."""

    values: dict[str, np.ndarray]  # feature vector per camera
    offsets: np.ndarray  # values − reference values, in the positioner's input order
    image_error_px: float
    mean_offset: float


@dataclass(frozen=True)
class Command:
    """A positioner's answer to a measurement (mm and degrees).

    ``kind == "displacement"``: ``value`` is the estimate p̂ of the rig's displacement from the
    reference; ``kind == "velocity"``: ``value`` is the rig-frame screw (v mm, ω deg) of one
    step at gain 1. ``spread`` (optional, same units) is the per-axis disagreement of an
    ensemble's members: the positioner's own uncertainty.
    """

    kind: Literal["displacement", "velocity"]
    value: np.ndarray
    spread: np.ndarray | None = None


class Positioner(Protocol):
    stage: str  # "coarse" or "fine" in a two-stage trial
    cameras: tuple[str, ...]

    def measure(self, frame: StereoFrame) -> Measurement: ...

    def command(self, measurement: Measurement) -> Command: ...

    def input_distance_q99(self, measurement: Measurement) -> float | None: ...


def velocity_move(screw: np.ndarray) -> Pose:
    """The relative move (tool frame) of a rig-frame velocity screw held for one step.

    ``screw = (vx, vy, vz, ωx, ωy, ωz)`` in mm and degrees per step. The exact SE(3)
    exponential: ``R = exp([ω]×)``, ``t = V·v`` with
    ``V = I + (1 − cos θ)/θ² [ω]× + (θ − sin θ)/θ³ [ω]×²`` (θ = |ω|, radians).
    """
    from scipy.spatial.transform import Rotation

    s = np.asarray(screw, dtype=np.float64).reshape(6)
    v, w = s[:3], np.radians(s[3:])
    theta = float(np.linalg.norm(w))
    wx = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if theta < 1e-9:  # series limits: V → I + [ω]×/2
        V = np.eye(3) + 0.5 * wx
    else:
        V = np.eye(3) + (1 - np.cos(theta)) / theta**2 * wx + (theta - np.sin(theta)) / theta**3 * (wx @ wx)
    return Pose(Rotation.from_rotvec(w), V @ v)
