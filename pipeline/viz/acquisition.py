"""An acquisition as a Rerun recording, for looking at what the network learns from.

    python -m pipeline acquisition-rrd points4        # → recordings/acquire/points4.rrd
    rerun recordings/acquire/points4.rrd

Rerun opens the MCAP itself too (``rerun recordings/acquire/points4.mcap``: cameras placed by
``/tf_static`` and ``/tf``), but its ROS 2 importer treats every single-channel image, mono8
included, as a depth image: false colours, and a point cloud in 3-D. This recording has, on a
``sample`` timeline (the sample's index):

- ``world/rig/<camera>/image``: the grey image (PNG), under the camera's pinhole, which moves with the
  rig (``world``: the reference frame, OpenCV axes, mm); ``…/keypoints``: the exact projections
  of a simulated scene's keypoints, if recorded;
- ``world/sampled_rig_positions``: every sample's rig position, coloured by split (reference
  red, train blue, test orange); ``world/reference_pose``;
- ``displacement/T_mm``, ``displacement/R_deg``: the sample's label per axis; ``samples``: one
  line per sample (index, split, label); recording properties ``acquisition:*``.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import cv2
import rerun as rr

from pipeline import paths
from pipeline.camera import CameraConfig, StereoRig
from pipeline.errors import RecordingError
from pipeline.geometry import displacement_to_pose
from pipeline.io import outputs, temporary_beside
from pipeline.recording.reader import read_recording
from pipeline.viz import layout, rrd
from pipeline.viz.glyphs import drawable
from pipeline.viz.rig import log_cameras, log_reference_pose
from pipeline.viz.style import AXIS_COLORS

SPLIT_COLORS = {"reference": (255, 64, 64), "train": (90, 150, 255), "test": (255, 170, 60)}
KEYPOINT_COLOR = (64, 255, 64)


def _png(image) -> rr.EncodedImage:
    """A grey image as PNG: lossless, and the viewer shows a one-channel PNG in grey."""
    ok, buf = cv2.imencode(".png", image)
    assert ok
    return rr.EncodedImage(contents=buf.tobytes(), media_type="image/png")


def default_output(dataset: str) -> Path:
    """Beside the acquisition: ``recordings/acquire/<dataset>.rrd``."""
    return paths.recording(dataset).with_suffix(".rrd")


def write_acquisition_rrd(camera: CameraConfig, dataset: str, out: Path | None = None) -> Path:
    """Write the acquisition of ``dataset`` (``datasets.<name>`` or ``imports.<name>``) as a Rerun
    recording to ``out`` (default :func:`default_output`), its images checked against params'
    ``camera``; the same recording, the same bytes."""
    source = paths.recording(dataset)
    out = Path(out) if out is not None else default_output(dataset)
    recording = read_recording(source)
    rig = StereoRig.from_config(camera)
    cameras = recording.cameras
    shape = recording.samples[0].images[cameras[0]].shape
    if shape != rig.camera.shape:
        raise RecordingError(
            f"{source}: images are {shape[1]}×{shape[0]} px, params camera is "
            f"{rig.camera.width_px}×{rig.camera.height_px} (camera.width_px, camera.height_px)"
        )
    application_id = f"acquisition {dataset}"
    parts = temporary_beside(out, suffix=".parts", directory=True)
    try:
        blueprint = layout.acquisition_blueprint(application_id, cameras, (rig.camera.width_px, rig.camera.height_px))
        rrd.write_blueprint(blueprint, application_id, parts / "layout.rbl")
        raw = parts / "recording.raw"
        rec = rrd.recording_stream(application_id, dataset)
        rec.save(raw)
        _log(rec, recording, rig, dataset)
        rec.flush()
        rec.disconnect()
        rrd.write_store(raw, parts / "recording.rrd", application_id, dataset, store_index=1)
        with outputs() as staged:
            rrd.merge([parts / "layout.rbl", parts / "recording.rrd"], staged.path(out), out)
    finally:
        shutil.rmtree(parts, ignore_errors=True)
    return out


def _log(rec: rr.RecordingStream, recording, rig: StereoRig, dataset: str) -> None:
    center = recording.rotation_center_mm
    rec.log(layout.WORLD, rr.ViewCoordinates.RDF, static=True)
    log_reference_pose(rec, rig)
    log_cameras(rec, rig, recording.cameras)
    for entity, axes in ((layout.DISPLACEMENT_T, ("tx", "ty", "tz")), (layout.DISPLACEMENT_R, ("rx", "ry", "rz"))):
        rec.log(
            entity,
            rr.SeriesPoints(
                names=list(axes), colors=[AXIS_COLORS[a] for a in axes], markers=["Circle"] * 3, marker_sizes=2.0
            ),
            static=True,
        )
    positions = []
    for s in recording.samples:
        pose = displacement_to_pose(s.displacement, center).as_matrix()
        positions.append((pose[:3, 3], SPLIT_COLORS.get(s.split, (200, 200, 200))))
    rec.log(
        "world/sampled_rig_positions",
        rr.Points3D([p for p, _ in positions], colors=[c for _, c in positions], radii=rr.Radius.ui_points(3.0)),
        static=True,
    )
    for s in recording.samples:
        rec.set_time("sample", sequence=s.index)
        pose = displacement_to_pose(s.displacement, center).as_matrix()
        rec.log(layout.RIG, rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
        for c in recording.cameras:
            rec.log(f"{layout.camera_entity(c)}/image", _png(s.images[c]))
            if c in s.keypoints_px:
                rec.log(
                    f"{layout.camera_entity(c)}/keypoints",
                    rr.Points2D(s.keypoints_px[c], colors=KEYPOINT_COLOR, radii=1.0),
                )
        d = s.displacement
        rec.log(layout.DISPLACEMENT_T, rr.Scalars(d[:3]))
        rec.log(layout.DISPLACEMENT_R, rr.Scalars(d[3:]))
        label = ", ".join(f"{a} {v:+.2f}" for a, v in zip(("tx", "ty", "tz", "rx", "ry", "rz"), d))
        rec.log(layout.SAMPLES_LOG, rr.TextLog(f"{s.split} · {label} (mm, deg)", level="INFO"))
    counts = {split: sum(s.split == split for s in recording.samples) for split in SPLIT_COLORS}
    samples: dict[str, Any] = {f"{k}_samples": int(v) for k, v in counts.items()}
    rec.send_property(
        "acquisition",
        rr.AnyValues(
            dataset=drawable(dataset),
            scene=drawable(str(recording.metadata.get("scene", ""))),
            rotation_center_mm=float(center),
            cameras=" ".join(recording.cameras),
            **samples,
        ),
    )
    rec.send_recording_name(drawable(dataset))
