"""The stereo rig as every recording logs it: each camera's pinhole under the moving rig, and
the box that marks the reference pose."""

from __future__ import annotations

from collections.abc import Iterable

import rerun as rr

from pipeline.camera import StereoRig
from pipeline.viz import layout, rrd
from pipeline.viz.style import REFERENCE_POSE_COLOR

IMAGE_PLANE_DISTANCE_MM = 100.0  # how far from its centre the 3-D view draws a camera's image


def log_cameras(rec: rr.RecordingStream | rrd.StoreWriter, rig: StereoRig, cameras: Iterable[str]) -> None:
    """Log each of ``cameras`` (static): its offset in the rig (mm) and its pinhole model."""
    cam = rig.camera
    for c in cameras:
        entity = layout.camera_entity(c)
        rec.log(entity, rr.Transform3D(translation=rig.camera_in_rig(c).translation_mm), static=True)
        rec.log(
            entity,
            rr.Pinhole(
                image_from_camera=cam.intrinsic_matrix(),
                resolution=[cam.width_px, cam.height_px],
                image_plane_distance=IMAGE_PLANE_DISTANCE_MM,
            ),
            static=True,
        )


def log_reference_pose(
    rec: rr.RecordingStream | rrd.StoreWriter, rig: StereoRig, entity: str = layout.REFERENCE_POSE
) -> None:
    """Log the reference pose (static) at ``entity`` as a box a little wider than the rig's baseline."""
    rec.log(
        entity,
        rr.Boxes3D(half_sizes=[[rig.baseline_mm / 2 + 20, 15, 15]], colors=REFERENCE_POSE_COLOR),
        static=True,
    )
