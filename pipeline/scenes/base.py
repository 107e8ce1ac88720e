"""What a simulated scene is.

A scene module defines its settings (a :class:`pipeline.settings.Section` with a
``kind: Literal["<name>"]`` field: one ``scenes.<name>`` entry of params.yaml) and the scene
itself, registers it and adds its kind to the table in :mod:`pipeline.scenes`::

    @SCENES.register("points4", settings=Points4Scene)
    class Points4: ...   # with from_config(settings), render(camera, pose), depth_mm(camera, pose),
                         # object_mask(camera, pose), keypoints_mm()
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pipeline.camera import PinholeCamera
from pipeline.geometry import Pose


class Scene(Protocol):
    """What the simulator needs of a scene."""

    def render(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Ideal radiance ``float32 (H, W)`` seen by ``camera`` at ``camera_pose`` (T_ref_cam)."""
        ...

    def keypoints_mm(self) -> np.ndarray | None:
        """3-D points (N, 3) in the reference frame whose projections are ground truth, or None."""
        ...

    def depth_mm(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """Depth ``float32 (H, W)``, mm along the optical axis, of the surface each pixel centre
        shows in :meth:`render` (the same draw order); ``inf`` where nothing is."""
        ...

    def object_mask(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        """``bool (H, W)``: the pixels whose centre shows the object (not its background or table)."""
        ...
