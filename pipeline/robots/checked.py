"""A guard around any backend: what it returns is checked, what it raises is named.

acquire and evaluate talk to the robot through :class:`CheckedRobot`, so that a plugin that
returns a colour image, the wrong size, a stamp that goes backwards or a pose that is not a
:class:`~pipeline.geometry.Pose` fails with a :class:`~pipeline.errors.RobotError` naming the
backend and the call, instead of surfacing later as a wrong descriptor or a library
traceback. Exceptions raised inside the driver are re-raised as ``RobotError`` too (the
original is kept as ``__cause__``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, TypeVar

import numpy as np

from pipeline.errors import PipelineError, RobotError
from pipeline.geometry import Pose
from pipeline.robots.base import StereoFrame

T = TypeVar("T")


class CheckedRobot:
    """Implements the Robot protocol over ``robot``, checking frames against ``(H, W)``."""

    def __init__(self, robot: Any, backend: str, image_shape: tuple[int, int]) -> None:
        self.robot = robot
        self.backend = backend
        self.image_shape = image_shape
        self._last_stamp_ns: int | None = None

    def _call(self, what: str, fn: Callable[..., T], *args: Any) -> T:
        try:
            return fn(*args)
        except PipelineError:
            raise
        except Exception as err:  # a driver's own failure: say whose and where
            raise RobotError(f"robot backend {self.backend!r}: {what} failed: {type(err).__name__}: {err}") from err

    def move_relative(self, motion: Pose) -> None:
        self._call("move_relative", self.robot.move_relative, motion)

    def capture(self, cameras: Sequence[str] = ("left", "right")) -> StereoFrame:
        frame = self._call("capture", self.robot.capture, tuple(cameras))
        where = f"robot backend {self.backend!r}: capture"
        images = getattr(frame, "images", None)
        stamp = getattr(frame, "stamp_ns", None)
        if not isinstance(images, dict) or not isinstance(stamp, (int, np.integer)):
            raise RobotError(
                f"{where} returned {type(frame).__name__}, expected a StereoFrame (images by camera, integer stamp_ns)"
            )
        for cam in cameras:
            img = images.get(cam)
            if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.shape != self.image_shape:
                got = f"{img.dtype} {img.shape}" if isinstance(img, np.ndarray) else type(img).__name__
                raise RobotError(
                    f"{where}: camera {cam!r} gave {got}; expected an 8-bit grey image of shape "
                    f"{self.image_shape} (camera.height_px, camera.width_px)"
                )
        if self._last_stamp_ns is not None and int(stamp) <= self._last_stamp_ns:
            raise RobotError(
                f"{where}: stamp_ns {int(stamp)} does not follow the previous "
                f"frame's {self._last_stamp_ns}; stamps must increase"
            )
        self._last_stamp_ns = int(stamp)
        return frame

    def pose(self) -> Pose | None:
        pose = self._call("pose", self.robot.pose)
        if pose is not None and not isinstance(pose, Pose):
            raise RobotError(
                f"robot backend {self.backend!r}: pose() returned "
                f"{type(pose).__name__}, expected a pipeline.geometry.Pose or None"
            )
        if pose is not None and not (
            np.all(np.isfinite(pose.translation_mm)) and np.all(np.isfinite(pose.rotation_matrix))
        ):
            raise RobotError(f"robot backend {self.backend!r}: pose() is not finite")
        return pose

    @property
    def true_pose(self) -> Pose | None:
        """The backend's ground truth, if it has one (the simulator does; robots do not)."""
        return getattr(self.robot, "true_pose", None)

    def close(self) -> None:
        """Release the backend (its optional ``close()``)."""
        close = getattr(self.robot, "close", None)
        if callable(close):
            self._call("close", close)
