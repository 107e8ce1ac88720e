"""The four-point feature of one camera: dots detected and numbered as the scene's 3-D points.

Detection is the project's points descriptor (:mod:`pipeline.descriptors.points`: blob
centroids matched to the reference dots). The point-based laws also need to know which
3-D point each dot is (for the desired depths and PnP), so the reference dots are assigned
once to the projections of the known 3-D layout at the reference pose (the rig frame at the
reference *is* the frame the layout is given in), by the assignment of least squared
distance. A dot further than a third of the smallest separation of the projections from
its point is a bad reference or a wrong layout, not noise.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from pipeline.camera import StereoRig
from pipeline.descriptors.points import PointsDescriptor
from pipeline.errors import ControllerError


class PointTracker:
    """Numbered dot positions (px) in one camera's images, in the order of ``points_mm``."""

    def __init__(
        self,
        camera: str,
        reference_image: np.ndarray,
        rig: StereoRig,
        points_mm: np.ndarray,
        descriptor: PointsDescriptor | None = None,
    ) -> None:
        pts = np.asarray(points_mm, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 4 or not np.all(np.isfinite(pts)):
            raise ControllerError(f"points_mm must be at least 4 finite 3-D points (N, 3), got shape {pts.shape}")
        self.descriptor = descriptor or PointsDescriptor(n_points=pts.shape[0])
        if self.descriptor.n_points != pts.shape[0]:
            raise ControllerError(
                f"the points descriptor looks for {self.descriptor.n_points} dots, the "
                f"scene has {pts.shape[0]} 3-D points"
            )
        self.camera = camera
        self.points_mm = pts
        self.state: dict[str, Any] = self.descriptor.reference(reference_image)
        found = np.asarray(self.state["points_px"], dtype=np.float64)  # descriptor order
        projected = rig.camera.project(rig.camera_in_rig(camera).inverse().apply(pts))
        if not np.all(np.isfinite(projected)):
            raise ControllerError(f"camera {camera!r}: some 3-D points are behind the camera at the reference")
        cost = ((projected[:, None, :] - found[None, :, :]) ** 2).sum(axis=2)
        rows, cols = linear_sum_assignment(cost)
        self._order = cols[np.argsort(rows)]  # descriptor index of each 3-D point
        gaps = np.linalg.norm(projected[:, None] - projected[None], axis=2)[np.triu_indices(len(pts), 1)]
        worst = float(np.sqrt(cost[rows, cols].max()))
        if worst > gaps.min() / 3.0:
            raise ControllerError(
                f"camera {camera!r}: the reference dots do not match the 3-D points' "
                f"projections at the reference pose (a dot is {worst:.1f} px from its "
                f"point, the points are {gaps.min():.1f} px apart)"
            )
        self.reference_px = found[self._order]

    def detect(self, image: np.ndarray) -> np.ndarray:
        """The dots of ``image`` (N, 2) px, row i the image of 3-D point i.

        Raises :class:`~pipeline.errors.DescriptorError` when a dot is lost.
        """
        matched = self.descriptor.compute(image, self.state).reshape(-1, 2)
        return matched[self._order]
