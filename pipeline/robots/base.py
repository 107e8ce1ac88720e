"""The Robot protocol and the frame it captures: what the pipeline needs of any backend."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from pipeline.geometry import Pose


@dataclass(frozen=True)
class StereoFrame:
    """One capture: 8-bit grey images by camera name, and when they were taken.

    ``keypoints_px`` holds, for simulated scenes with identifiable points, the exact
    projections ``(N, 2)`` of those points per camera (ground truth; never used by the servo).
    """

    images: dict[str, np.ndarray]
    stamp_ns: int
    keypoints_px: dict[str, np.ndarray] = field(default_factory=dict)


@runtime_checkable
class Robot(Protocol):
    """What the pipeline needs of a robot with a wrist-mounted stereo rig."""

    def move_relative(self, motion: Pose) -> None:
        """Execute a relative cartesian motion of the tool, expressed in the current tool frame."""
        ...

    def capture(self, cameras: Sequence[str] = ("left", "right")) -> StereoFrame:
        """Capture images from the named cameras, with one timestamp."""
        ...

    def pose(self) -> Pose | None:
        """The tool pose relative to the reference pose (the pose when the backend was
        created) as the robot reports it, or None if it cannot tell.

        Without a pose, acquire labels each sample with the commanded displacement, and
        evaluate cannot place its trials (a :class:`~pipeline.errors.RobotError`).
        """
        ...
