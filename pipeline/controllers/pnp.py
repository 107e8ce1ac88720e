"""The rig's pose from image points of a known 3-D layout: PnP per camera, jointly in stereo.

- One camera: ``cv2.solvePnP`` with ``SOLVEPNP_SQPNP`` (globally optimal for any N ≥ 3 and
  non-coplanar layouts; ``SOLVEPNP_ITERATIVE`` would need 6 non-coplanar points for its DLT
  start, P3P/AP3P use only 3 of the 4 points to solve), then ``cv2.solvePnPRefineLM``
  (Levenberg–Marquardt on the reprojection error).
- Several cameras: the rig pose minimising the reprojection error in all of them at once
  (``scipy.optimize.least_squares``, Levenberg–Marquardt), started from the first camera's
  PnP pose carried to the rig through the camera's pose in the rig.
"""

from __future__ import annotations

from collections.abc import Mapping

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from pipeline.errors import ControllerError, DescriptorError
from pipeline.geometry import Pose


def camera_pose_from_points(points_mm: np.ndarray, image_px: np.ndarray, intrinsic_matrix: np.ndarray) -> Pose:
    """``T_cam_obj``: the pose that maps the layout ``points_mm`` (N, 3) onto ``image_px`` (N, 2)."""
    obj = np.ascontiguousarray(points_mm, dtype=np.float64).reshape(-1, 1, 3)
    img = np.ascontiguousarray(image_px, dtype=np.float64).reshape(-1, 1, 2)
    if obj.shape[0] != img.shape[0] or obj.shape[0] < 4:
        raise ControllerError(
            f"PnP needs the same number (≥ 4) of 3-D and image points, got {obj.shape[0]} and {img.shape[0]}"
        )
    if not np.all(np.isfinite(img)):
        raise DescriptorError("PnP: image points are not finite")
    k = np.asarray(intrinsic_matrix, dtype=np.float64)
    ok, rvec, tvec = cv2.solvePnP(obj, img, k, None, flags=cv2.SOLVEPNP_SQPNP)
    if not ok:
        raise DescriptorError("PnP: cv2.solvePnP found no pose for the detected points")
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, k, None, rvec, tvec)
    if not (np.all(np.isfinite(rvec)) and np.all(np.isfinite(tvec))):
        raise DescriptorError("PnP: the refined pose is not finite")
    return Pose(Rotation.from_rotvec(rvec.reshape(3)), tvec.reshape(3))


def _project(intrinsic_matrix: np.ndarray, points_cam_mm: np.ndarray) -> np.ndarray:
    p = points_cam_mm
    uvw = p @ intrinsic_matrix.T
    return uvw[:, :2] / uvw[:, 2:3]


def rig_pose_from_points(
    points_mm: np.ndarray,
    image_px: Mapping[str, np.ndarray],
    intrinsic_matrix: np.ndarray,
    cameras_in_rig: Mapping[str, Pose],
) -> Pose:
    """``T_obj_rig``: the rig's pose in the layout's frame from the points seen by each camera.

    ``image_px[c]`` (N, 2) are the images of ``points_mm`` (N, 3) in camera ``c``, whose pose
    in the rig is ``cameras_in_rig[c]`` (``T_rig_cam``). With one camera this is its PnP pose;
    with several, the joint least-squares reprojection fit over all of them.
    """
    names = list(image_px)
    if not names or any(c not in cameras_in_rig for c in names):
        raise ControllerError(f"rig pose: cameras {names} need poses in the rig (have {sorted(cameras_in_rig)})")
    pts = np.asarray(points_mm, dtype=np.float64)
    k = np.asarray(intrinsic_matrix, dtype=np.float64)
    first = names[0]
    cam_obj = camera_pose_from_points(pts, image_px[first], k)
    obj_rig = cam_obj.inverse() @ cameras_in_rig[first].inverse()
    if len(names) == 1:
        return obj_rig

    cam_rig = {c: cameras_in_rig[c].inverse() for c in names}
    observed = {c: np.asarray(image_px[c], dtype=np.float64) for c in names}
    for c in names:
        if observed[c].shape != (pts.shape[0], 2):
            raise ControllerError(
                f"rig pose: camera {c!r} gives {observed[c].shape} image points for {pts.shape[0]} 3-D points"
            )
        if not np.all(np.isfinite(observed[c])):
            raise DescriptorError(f"rig pose: camera {c!r} image points are not finite")

    def residuals(x: np.ndarray) -> np.ndarray:
        rig_obj = Pose(Rotation.from_rotvec(x[:3]), x[3:])
        return np.concatenate([(_project(k, (cam_rig[c] @ rig_obj).apply(pts)) - observed[c]).ravel() for c in names])

    start = obj_rig.inverse()
    x0 = np.concatenate([start.rotation.as_rotvec(), start.translation_mm])
    fit = least_squares(residuals, x0, method="lm", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    if not np.all(np.isfinite(fit.x)):
        raise DescriptorError("rig pose: the joint stereo fit diverged")
    return Pose(Rotation.from_rotvec(fit.x[:3]), fit.x[3:]).inverse()
