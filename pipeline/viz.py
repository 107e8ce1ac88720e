"""Rerun logging of servo trials: every trial is one Rerun recording, replayable move by move.

``recordings/trials/<experiment>.rrd`` holds one recording per trial (application id = the
experiment, recording name ``table1 · ratio 2 · trial 017``), each with a ``move`` timeline:

- ``world/rig/<camera>/image``: the current image, under a pinhole camera that moves with the
  rig in the 3-D view (``world``, reference frame, OpenCV axes: x right, y down, z forward);
- ``world/rig/<camera>/current_*`` and ``.../reference_*``: descriptor overlays drawn on the
  image (:func:`overlay`): points as ``+`` and ``X`` (Fig. 8), Fourier contours (Fig. 4),
  inertia axes with the reference axes' end points as circles (Fig. 5);
- ``reference/<camera>``: the reference image with its overlay;
- ``moves/translation`` (tx, ty, tz) and ``moves/rotation`` (rx, ry, rz): the commanded move
  per axis (mm, deg; paper Figs. 6 and 9); ``error/...``: the true pose error per axis;
  ``image_error_px``; ``world/trajectory``: the rig's path; ``status``: the outcome.

Trials are written to one file per trial and merged with ``rerun rrd merge`` at the end, so
a crash never leaves a half-written ``.rrd`` behind.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from pipeline.camera import StereoRig
from pipeline.errors import OutputError, PipelineError
from pipeline.geometry import AXES, displacement_to_pose
from pipeline.io import temporary_beside
from pipeline.marks import Circles, Crosses, Dots, Mark, Polyline
from pipeline.servo.loop import Step, TrialResult

REFERENCE_COLOR = (255, 64, 64)
CURRENT_COLOR = (64, 255, 64)


def crosses(points_px: np.ndarray, size_px: float, diagonal: bool) -> list[np.ndarray]:
    """Line strips drawing an ``X`` (diagonal) or ``+`` marker at each point (N, 2)."""
    s = size_px
    arms = ([(-s, -s), (s, s)], [(-s, s), (s, -s)]) if diagonal else ([(-s, 0), (s, 0)], [(0, -s), (0, s)])
    return [np.asarray(p) + np.asarray(a, dtype=np.float64) for p in points_px for a in arms]


def archetype(mark: Mark, color: tuple[int, int, int]) -> Any:
    """The Rerun archetype that draws one descriptor mark (:mod:`pipeline.marks`)."""
    if isinstance(mark, Crosses):
        return rr.LineStrips2D(crosses(mark.points_px, mark.size_px, mark.diagonal), colors=color, radii=0.3)
    if isinstance(mark, Polyline):
        pts = np.vstack([mark.points_px, mark.points_px[:1]]) if mark.closed else mark.points_px
        return rr.LineStrips2D([pts], colors=color, radii=0.4)
    if isinstance(mark, Circles):
        return rr.Points2D(mark.centers_px, colors=color, radii=mark.radius_px)
    if isinstance(mark, Dots):
        return rr.Points2D(mark.centers_px, colors=color, radii=mark.radius_px)
    raise TypeError(f"no Rerun drawing for {type(mark).__name__}")


def overlay(marks: list[tuple[str, Mark]], reference: bool) -> list[tuple[str, Any]]:
    """Rerun archetypes that draw a controller's marks on its image, as ``(name, archetype)``:
    red for the reference, green for the current image."""
    color = REFERENCE_COLOR if reference else CURRENT_COLOR
    return [(name, archetype(mark, color)) for name, mark in marks]


def _png(image: np.ndarray) -> rr.EncodedImage:
    ok, buf = cv2.imencode(".png", image)
    assert ok
    return rr.EncodedImage(contents=buf.tobytes(), media_type="image/png")


def _blueprint(cameras: tuple[str, ...]) -> rrb.Blueprint:
    images = [rrb.Spatial2DView(origin=f"world/rig/{c}", name=f"current {c}") for c in ("left", "right")]
    refs = [rrb.Spatial2DView(origin=f"reference/{c}", name=f"reference {c}") for c in cameras]
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Horizontal(*images), rrb.Horizontal(*refs)),
            rrb.Vertical(
                rrb.Spatial3DView(origin="world", name="rig poses"),
                rrb.TimeSeriesView(origin="moves/translation", name="moves T (mm)"),
                rrb.TimeSeriesView(origin="moves/rotation", name="moves R (deg)"),
                rrb.TimeSeriesView(origin="error", name="true error"),
            ),
        ),
        collapse_panels=False,
    )


class TrialRecorder:
    """Streams trials to Rerun: to ``out_path`` (merged at :meth:`close`) or live to a viewer."""

    def __init__(self, out_path: Path | None, application_id: str, rig: StereoRig, live: bool = False,
                 connect_url: str | None = None, parts_dir: Path | None = None) -> None:
        self.out_path = out_path
        self.application_id = application_id
        self.rig = rig
        self.live = live or connect_url is not None
        self.connect_url = connect_url  # stream to this viewer or server; None: spawn a local viewer
        # per-trial files in a directory beside the output (swept by the next run if this one is killed)
        # (a worker process is given the directory its stage made; the stage makes it at the first trial)
        self._owner = parts_dir is None
        self._tmp = parts_dir
        self._rec: rr.RecordingStream | None = None
        self._trajectory: list[np.ndarray] = []
        self._stages: dict[str, Any] = {}
        self._last_stage: str | None = None
        self._current_parts: dict[str, list[str]] = {}
        self._center_mm = 0.0

    @property
    def parts_dir(self) -> Path | None:
        """Where the per-trial files go: a directory beside the output, swept by the next run if
        this one is killed (None when streaming live)."""
        if self._tmp is None and self.out_path is not None and not self.live:
            self._tmp = temporary_beside(self.out_path, suffix=".parts", directory=True)
        return self._tmp

    def start_trial(
        self,
        name: str,
        recording_id: str,
        positioners: list[Any],
        reference_images: dict[str, np.ndarray],
        rotation_center_mm: float,
        scene_points_mm: np.ndarray | None = None,
        index: int = 0,
    ) -> None:
        """Open the recording of one trial; ``positioners``: one per servo stage (coarse, fine);
        ``index``: the trial's place in the experiment (its file's name, the merge order)."""
        cameras = tuple(dict.fromkeys(c for p in positioners for c in p.cameras))
        rec = rr.RecordingStream(self.application_id, recording_id=recording_id, send_properties=False)
        # The layout belongs to the application: sent with the first trial only.
        blueprint = _blueprint(cameras) if index == 0 else None
        if self.live and self.connect_url is not None:
            rec.connect_grpc(self.connect_url, default_blueprint=blueprint)
        elif self.live:
            rec.spawn(default_blueprint=blueprint)
        else:
            assert self.parts_dir is not None
            rec.save(self.parts_dir / f"{index:06d}.rrd", default_blueprint=blueprint)
        rec.send_recording_name(name)
        self._rec = rec
        self._stages = {p.stage: p for p in positioners}
        self._last_stage: str | None = None
        self._current_parts: dict[str, list[str]] = {}  # what the current overlay drew, per camera
        self._center_mm = rotation_center_mm
        self._trajectory = []
        rec.log("world", rr.ViewCoordinates.RDF, static=True)
        cam = self.rig.camera
        for c in ("left", "right"):
            rec.log(f"world/rig/{c}", rr.Transform3D(translation=self.rig.camera_in_rig(c).translation_mm), static=True)
            rec.log(f"world/rig/{c}", rr.Pinhole(image_from_camera=cam.intrinsic_matrix(),
                                                  resolution=[cam.width_px, cam.height_px],
                                                  image_plane_distance=100.0), static=True)
            if c in reference_images:
                rec.log(f"reference/{c}/image", _png(reference_images[c]), static=True)
        for p in positioners:
            for c in p.cameras:
                for part, drawing in overlay(p.reference_marks(c), reference=True):
                    rec.log(f"reference/{c}/reference_{p.stage}_{part}", drawing, static=True)
                    rec.log(f"world/rig/{c}/reference_{p.stage}_{part}", drawing, static=True)
        if scene_points_mm is not None:
            rec.log("world/scene", rr.Points3D(scene_points_mm, radii=4.0, colors=(255, 255, 255)), static=True)
        rec.log("world/reference_pose", rr.Boxes3D(half_sizes=[[self.rig.baseline_mm / 2 + 20, 15, 15]],
                                                     colors=(255, 64, 64)), static=True)
        for group, names in (("translation", AXES[:3]), ("rotation", AXES[3:])):
            for kind in ("moves", "error"):
                rec.log(f"{kind}/{group}", rr.SeriesLines(names=list(names)), static=True)

    def log_step(self, step: Step) -> None:
        rec = self._rec
        assert rec is not None
        rec.set_time("move", sequence=step.move)
        if np.all(np.isfinite(step.true_displacement)):
            true_pose_matrix = displacement_to_pose(step.true_displacement, self._center_mm).as_matrix()
            rec.log("world/rig", rr.Transform3D(translation=true_pose_matrix[:3, 3], mat3x3=true_pose_matrix[:3, :3]))
            self._trajectory.append(true_pose_matrix[:3, 3].copy())
        if step.frame is not None:
            for c, image in step.frame.images.items():
                rec.log(f"world/rig/{c}/image", _png(image))
        positioner = self._stages.get(step.stage)
        if self._last_stage is not None and self._last_stage != step.stage:
            # The previous stage's overlay would stay on screen (latest-at): clear it.
            previous = self._stages[self._last_stage]
            for c in previous.cameras:
                for part in self._current_parts.pop(c, []):
                    rec.log(f"world/rig/{c}/current_{previous.stage}_{part}", rr.Clear(recursive=False))
            rec.log("status", rr.TextLog(f"move {step.move}: {self._last_stage} stage → {step.stage} stage"))
        self._last_stage = step.stage
        if step.measurement is not None and positioner is not None:
            for c in positioner.cameras:
                drawn = overlay(positioner.marks(step.measurement, c), reference=False)
                for part, drawing in drawn:
                    rec.log(f"world/rig/{c}/current_{step.stage}_{part}", drawing)
                self._current_parts[c] = [part for part, _ in drawn]
        for group, axes in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
            if step.commanded is not None:
                rec.log(f"moves/{group}", rr.Scalars(step.commanded[axes]))
            if np.all(np.isfinite(step.true_displacement)):
                rec.log(f"error/{group}", rr.Scalars(step.true_displacement[axes]))
        if np.isfinite(step.image_error):
            rec.log(step.image_error_name, rr.Scalars(step.image_error))

    def end_trial(self, result: TrialResult) -> None:
        rec = self._rec
        assert rec is not None
        if self._trajectory:
            rec.log("world/trajectory", rr.LineStrips3D([np.array(self._trajectory)], colors=(255, 200, 0)),
                    static=True)
        level = "INFO" if result.converged else "WARN"
        rec.log("status", rr.TextLog(f"{result.status}: {result.reason}", level=level))
        try:
            rec.flush()
        except RuntimeError as err:  # live streaming with no viewer to take it
            target = self.connect_url or "a spawned local viewer"
            raise PipelineError(
                f"could not stream the trial to {target} ({err}); a spawned viewer needs a display — "
                f"on a headless machine run `rerun --serve-grpc` (or `rerun --serve-web`) and pass "
                f"--connect rerun+http://127.0.0.1:9876/proxy, or leave out --live to write the .rrd") from None
        finally:
            rec.disconnect()
            self._rec = None

    def discard(self) -> None:
        """Drop what was recorded (the stage failed): nothing is written to ``out_path``."""
        if self._rec is not None:
            self._rec.disconnect()
            self._rec = None
        if self._tmp is not None and self._owner:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    def close(self, target: Path) -> None:
        """Merge the per-trial files into ``target`` (a staged output path) and clean up."""
        if self._tmp is None:
            return
        try:
            _merge_rrd(sorted(self._tmp.glob("*.rrd")), target, self.out_path or target)
        finally:
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None


def _merge_rrd(files: list[Path], out: Path, name: Path) -> None:
    cmd = [sys.executable, "-m", "rerun", "rrd", "merge", "-o", str(out), *map(str, files)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:  # e.g. a full disk: name the output, one line
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        raise OutputError(f"{name}: rerun rrd merge failed ({last[-300:]})")
