"""What a simulated scene is, and the registry that finds one by its ``kind``.

A scene module defines its settings (a :class:`pipeline.settings.Section` with a
``kind: Literal["<name>"]`` field: one ``scenes.<name>`` entry of params.yaml) and the scene
itself, and registers it::

    @SCENES.register("points4", settings=Points4Scene)
    class Points4: ...   # with from_config(settings), render(camera, pose), keypoints_mm()
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pipeline.camera import PinholeCamera
from pipeline.geometry import Pose
from pipeline.registry import Registry


class Scene(Protocol):
    """What the simulator needs of a scene."""

    def render(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Ideal radiance ``float32 (H, W)`` seen by ``camera`` at ``camera_pose`` (T_ref_cam)."""
        ...

    def keypoints_mm(self) -> np.ndarray | None:
        """3-D points (N, 3) in the reference frame whose projections are ground truth, or None."""
        ...


SCENES: Registry[type] = Registry("scene")
