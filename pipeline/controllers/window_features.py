"""The correlation windows of one camera as image points: table 4's fine-stage matches (section 5).

The correlation descriptor (:mod:`pipeline.descriptors.correlation`) finds four reference
windows again in each image; their matched centres are four image points. Their reference
positions are the dataset's reference values (featurize's mean over the captures about the
reference, what the correlation network's offsets are taken from), and their depths at the
reference are the scene's depth at those positions (:func:`window_depths_mm`): what point
IBVS on the same matches needs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.ndimage import map_coordinates

from pipeline.descriptors.correlation import N_WINDOWS, CorrelationDescriptor
from pipeline.errors import ControllerError


class WindowTracker:
    """The matched window centres (px) in one camera's images, in the descriptor's window order."""

    def __init__(
        self, camera: str, state: Mapping[str, Any], reference_values: np.ndarray, descriptor: CorrelationDescriptor
    ) -> None:
        values = np.asarray(reference_values, dtype=np.float64).reshape(-1)
        if values.shape != (2 * N_WINDOWS,) or not np.all(np.isfinite(values)):
            raise ControllerError(
                f"camera {camera!r}: the correlation reference values must be {2 * N_WINDOWS} finite numbers, "
                f"got {values.tolist()}"
            )
        self.camera = camera
        self.descriptor = descriptor
        self.state = dict(state)
        self.reference_px = values.reshape(N_WINDOWS, 2)

    def detect(self, image: np.ndarray) -> np.ndarray:
        """The window centres of ``image`` (4, 2) px; a lost window raises DescriptorError."""
        return self.descriptor.compute(image, self.state).reshape(N_WINDOWS, 2)


def window_depths_mm(depth_mm: np.ndarray, points_px: np.ndarray, camera: str) -> np.ndarray:
    """The depth map (H, W) mm bilinear at the points (N, 2) px; a point on a pixel at
    infinity (or off the map) is a :class:`ControllerError`."""
    pts = np.asarray(points_px, dtype=np.float64)
    z = map_coordinates(np.asarray(depth_mm, dtype=np.float64), [pts[:, 1], pts[:, 0]], order=1, mode="nearest")
    if not (np.all(np.isfinite(z)) and np.all(z > 0)):
        raise ControllerError(
            f"camera {camera!r}: the scene has no finite depth at the reference windows "
            f"{np.round(pts, 1).tolist()} (depths {np.round(z, 1).tolist()} mm)"
        )
    return z
