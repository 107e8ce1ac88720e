"""Rerun recordings of tracking trials: one recording a trial, replayable frame by frame.

``recordings/tracking/<experiment>.rrd`` holds the experiment's layout and one recording per
trial (application id = the experiment; recording id
``<positioner>-<compensation>-v<speed>-trial<nnn>``), in the experiment's order, written as
the look-and-move trials' are (:mod:`.trials`, :mod:`.rrd`: no random ids, no wall clock; a
part file a trial, merged in order). Every row is on two timelines, ``time`` (the trial's
clock, s; the one the viewer opens on) and ``frame``, and shows

- ``world/object``: the object's pose (it moves; the scene's points and the reference pose
  are drawn in its frame, so the goal moves with it) and ``world/object_path``, the path of
  the reference; ``world/rig``: the rig's executed pose, its cameras with the current images,
  and ``world/rig_path`` (the 3-D view, the reference frame at the start, mm);
- ``reference/<camera>/image`` and the current images (one frame in ``image_every_frames``),
  with the positioner's marks (red the reference's, green the current's);
- ``plots/…``: the true error and the positioner's estimate of it per axis (mm, deg), the
  target's velocity and the filter's estimate of it (mm/s, deg/s), the twist sent and its
  feed-forward part (mm/s, deg/s), and the image error (log₁₀);
- ``outcome`` (locked, trailing or lost, the steady RMS, the lag, the lock time) and
  ``events`` (the lock, the loss); recording properties ``trial:*`` for the catalogue.

Axes keep the look-and-move views' colours (x red, y green, z blue).
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from pipeline.camera import StereoRig
from pipeline.errors import PipelineError
from pipeline.geometry import AXES
from pipeline.io import temporary_beside
from pipeline.tracking import lock
from pipeline.viz import layout, rrd
from pipeline.viz.glyphs import drawable
from pipeline.viz.overlay import marks_columns, overlay
from pipeline.viz.rig import log_cameras, log_reference_pose
from pipeline.viz.style import (
    AXIS_COLORS,
    CURRENT_COLOR,
    IMAGE_ERROR_UNITS,
    SCENE_COLOR,
    TRAJECTORY_COLOR,
)
from pipeline.viz.trials import _log10_abs, _png_bytes, _reference_png

PROPERTY = "trial"
OBJECT = "world/object"
OBJECT_PATH = "world/object_path"
RIG_PATH = "world/rig_path"
EVENTS = "events"
OBJECT_PATH_COLOR = (255, 120, 40)
TIMELINE = "time"
OUTCOME_MARKS = {lock.LOCKED: "✓", lock.TRAILING: "…", lock.LOST: "✗"}
OUTCOME_LEVELS = {lock.LOCKED: "INFO", lock.TRAILING: "WARN", lock.LOST: "ERROR"}


@dataclass(frozen=True)
class Series:
    """A plot's group of series: ``plots/<plot>/<group>`` with one line an axis."""

    plot: str
    group: str
    axes: tuple[str, ...]
    suffix: str = ""  # after the axis in the legend: "tx true", "tx filtered"
    width: float = 1.5

    @property
    def entity(self) -> str:
        return f"{layout.PLOTS}/{self.plot}/{self.group}"


T, R = ("tx", "ty", "tz"), ("rx", "ry", "rz")
PLOTS = (  # (key, title) in the layout's order, translation then rotation
    ("error_T_mm", "true error T (mm)"),
    ("error_R_deg", "true error R (deg)"),
    ("estimate_T_mm", "estimated error T (mm)"),
    ("estimate_R_deg", "estimated error R (deg)"),
    ("target_rate_T_mm_s", "target velocity T (mm/s): true, filtered"),
    ("target_rate_R_deg_s", "target velocity R (deg/s): true, filtered"),
    ("twist_T_mm_s", "twist sent T (mm/s), feed-forward"),
    ("twist_R_deg_s", "twist sent R (deg/s), feed-forward"),
)
SERIES = {
    "error": (Series("error_T_mm", "true", T), Series("error_R_deg", "true", R)),
    "estimate": (Series("estimate_T_mm", "estimate", T), Series("estimate_R_deg", "estimate", R)),
    "target_rate": (
        Series("target_rate_T_mm_s", "true", T, " true", 2.5),
        Series("target_rate_R_deg_s", "true", R, " true", 2.5),
    ),
    "target_rate_filtered": (
        Series("target_rate_T_mm_s", "filtered", T, " filtered"),
        Series("target_rate_R_deg_s", "filtered", R, " filtered"),
    ),
    "twist": (Series("twist_T_mm_s", "sent", T, " sent"), Series("twist_R_deg_s", "sent", R, " sent")),
    "feedforward": (
        Series("twist_T_mm_s", "feedforward", T, " feed-forward", 2.5),
        Series("twist_R_deg_s", "feedforward", R, " feed-forward", 2.5),
    ),
}


@dataclass(frozen=True)
class TrackingLayout:
    """What an experiment's layout depends on (picklable): the same for all its trials."""

    application_id: str
    cameras: tuple[str, ...]  # those its positioners use, in rig order
    image_error_names: tuple[str, ...]
    image_size_px: tuple[int, int]
    image_every_frames: int

    def blueprint(self) -> rrb.Blueprint:
        columns = [
            rrb.Vertical(
                layout._image(layout.camera_entity(c), f"current {c}", self.image_size_px),
                layout._image(layout.reference_entity(c), f"reference {c}", self.image_size_px),
                name=f"{c} camera",
            )
            for c in self.cameras
        ]
        images = columns[0] if len(columns) == 1 else rrb.Horizontal(*columns, name="cameras")
        middle = rrb.Vertical(
            rrb.TextDocumentView(origin=layout.OUTCOME, name="outcome"),
            rrb.TextLogView(origin=EVENTS, name="events: lock, loss", columns=layout._log_columns(TIMELINE)),
            rrb.Spatial3DView(origin=layout.WORLD, name="object and rig in 3-D (start reference frame, mm)"),
            row_shares=[1.4, 0.8, 2.6],
        )
        plots = rrb.Vertical(
            *(rrb.Horizontal(_series_view(*PLOTS[i]), _series_view(*PLOTS[i + 1])) for i in range(0, len(PLOTS), 2)),
            rrb.Horizontal(*(_series_view(*_image_error_plot(n)) for n in self.image_error_names)),
            name="plots",
        )
        blueprint = rrb.Blueprint(
            rrb.Horizontal(images, middle, plots, column_shares=[0.9 * len(self.cameras), 1.5, 1.9]),
            rrb.TimePanel(state="collapsed", timeline=TIMELINE),
            rrb.SelectionPanel(state="collapsed"),
            collapse_panels=False,
        )
        return layout.fix_ids(blueprint, f"tracking/{self.application_id}")


def _series_view(key: str, title: str) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        origin=f"{layout.PLOTS}/{key}",
        name=title,
        axis_x=rrb.TimeAxis(link="LinkToGlobal"),
        plot_legend=rrb.PlotLegend("RightTop"),
    )


def _image_error_plot(name: str) -> tuple[str, str]:
    return f"log10_{name}", f"log₁₀ image error ({IMAGE_ERROR_UNITS.get(name, name)})"


def tracking_layout(s: Any) -> TrackingLayout:
    """The layout of a :class:`pipeline.tracking.runner.TrackingSetup`'s trials."""
    positioners = [m.controller for m in s.models.values()]
    return TrackingLayout(
        s.experiment,
        tuple(c for c in ("left", "right") if any(c in p.cameras for p in positioners)),
        tuple(dict.fromkeys(p.image_error_name for p in positioners)),
        (s.rig.camera.width_px, s.rig.camera.height_px),
        s.config.tracking.image_every_frames,
    )


class _Columns:
    """One entity's rows of one kind, kept for one ``send_columns`` at the trial's end."""

    def __init__(self) -> None:
        self.frames: list[int] = []
        self.times: list[float] = []
        self.values: list[Any] = []

    def add(self, frame: int, time_s: float, value: Any) -> None:
        self.frames.append(frame)
        self.times.append(time_s)
        self.values.append(value)


def _log_static(rec: rrd.StoreWriter, tl: TrackingLayout, rig: StereoRig, model: Any, points: Any) -> None:
    """What a trial of ``model`` logs first: the cameras, the object's points and reference pose,
    the reference images and marks, the plots' styles."""
    controller = model.controller
    rec.log(layout.WORLD, rr.ViewCoordinates.RDF, static=True)
    for c in tl.cameras:
        log_cameras(rec, rig, [c])  # camera by camera, each with its reference images
        image = model.reference_images.get(c)
        if image is not None:
            rec.log(f"{layout.reference_entity(c)}/image", _reference_png(image), static=True)
        if c in controller.cameras:
            for part, drawing in overlay(controller.reference_marks(c), reference=True):
                for parent in (layout.camera_entity(c), layout.reference_entity(c)):
                    rec.log(f"{parent}/marks/reference/{part}", drawing, static=True)
    if points is not None:
        rec.log(f"{OBJECT}/scene", rr.Points3D(points, radii=4.0, colors=SCENE_COLOR), static=True)
    log_reference_pose(rec, rig, f"{OBJECT}/reference_pose")
    for group in SERIES.values():
        for s in group:
            names = [f"{a}{s.suffix}" for a in s.axes]
            rec.log(
                s.entity,
                rr.SeriesLines(names=names, colors=[AXIS_COLORS[a] for a in s.axes], widths=s.width),
                static=True,
            )
    for name in tl.image_error_names:
        key, _ = _image_error_plot(name)
        rec.log(f"{layout.PLOTS}/{key}/image", rr.SeriesLines(names="image error", colors=(220, 220, 220)), static=True)


class TrackingRecording:
    """One trial as one Rerun recording, kept in memory (:class:`rrd.StoreWriter`) and written at its end."""

    def __init__(
        self,
        writer: rrd.StoreWriter,
        tl: TrackingLayout,
        task: Any,
        model: Any,
        path: Any,
        transient_s: float,
        period_s: float,
        part: Path,
    ) -> None:
        self.rec, self.layout, self.task, self.model = writer, tl, task, model
        self.path = path  # the object's trajectory: its true velocity in the plots
        self._transient, self._period = transient_s, period_s
        self.part = part
        self._rows: dict[tuple[str, str], _Columns] = {}
        self._rig_path: list[np.ndarray] = []
        self._object_path: list[np.ndarray] = []
        self._last: Any = None
        self._in_band_since: float | None = None

    def _put(self, entity: str, kind: str, frame: int, time_s: float, value: Any) -> None:
        rows = self._rows.get((entity, kind))
        if rows is None:
            rows = self._rows[(entity, kind)] = _Columns()
        rows.add(frame, time_s, value)

    def log_frame(self, f: Any) -> None:
        k, t = f.frame, f.time_s
        for name, pose in ((OBJECT, f.target), (layout.RIG, f.rig)):
            if pose is not None:
                self._put(name, "pose", k, t, (pose.translation_mm.copy(), pose.rotation_matrix.copy()))
        if f.rig is not None:
            self._rig_path.append(f.rig.translation_mm.copy())
        if f.target is not None:
            self._object_path.append(f.target.translation_mm.copy())
        law = f.law
        values = {
            "error": f.error if np.all(np.isfinite(f.error)) else None,
            "estimate": f.estimate,
            "target_rate": self.path.rate_at(t),
            "target_rate_filtered": None if law is None else law.target_rate,
            "twist": None if law is None else law.twist,
            "feedforward": None if law is None or self.task.compensation == "none" else law.feedforward,
        }
        for key, vector in values.items():
            if vector is None:
                continue
            for series in SERIES[key]:
                part = np.asarray(vector[:3] if series.axes == T else vector[3:], dtype=np.float64)
                self._put(series.entity, "scalars", k, t, part)
        if np.isfinite(f.image_error):
            key, _ = _image_error_plot(f.image_error_name)
            self._put(f"{layout.PLOTS}/{key}/image", "scalars", k, t, _log10_abs(np.array([f.image_error])))
        if f.images is not None and k % self.layout.image_every_frames == 0:
            controller = self.model.controller
            for c in self.layout.cameras:
                if c in f.images.images:
                    self._put(f"{layout.camera_entity(c)}/image", "image", k, t, _png_bytes(f.images.images[c]))
                if c in controller.cameras and f.measurement is not None:
                    for part, mark in controller.marks(f.measurement, c):
                        self._put(
                            f"{layout.camera_entity(c)}/marks/current/{part}",
                            f"marks:{type(mark).__name__}",
                            k,
                            t,
                            mark,
                        )
        self._last = f

    def end(self, result: Any, lag: float | None) -> None:
        """Send the rows, the paths, the outcome and the properties; write the part file."""
        rec = self.rec
        last = result.frames[-1] if result.frames else None
        if last is not None:
            if result.lock_time_s is not None:
                lock_frame = int(round(result.lock_time_s / self._period))
                self._put(EVENTS, "text", lock_frame, result.lock_time_s, ("in the lock band from here on", "INFO"))
            level = OUTCOME_LEVELS.get(result.status, "WARN")
            self._put(EVENTS, "text", last.frame, last.time_s, (f"{result.status.upper()}: {result.reason}", level))
        for (entity, kind), rows in sorted(self._rows.items(), key=lambda item: item[0][0] == EVENTS):
            order = np.argsort(rows.times, kind="stable")  # the lock line goes back in time
            frames = [rows.frames[i] for i in order]
            times = [rows.times[i] for i in order]
            values = [rows.values[i] for i in order]
            indexes = [rr.TimeColumn(TIMELINE, duration=times), rr.TimeColumn("frame", sequence=frames)]
            rec.send_columns(entity, indexes=indexes, columns=_columns(kind, values))
        self._rows = {}
        if self._rig_path:
            rec.log(RIG_PATH, rr.LineStrips3D([np.array(self._rig_path)], colors=TRAJECTORY_COLOR), static=True)
        if self._object_path:
            rec.log(OBJECT_PATH, rr.LineStrips3D([np.array(self._object_path)], colors=OBJECT_PATH_COLOR), static=True)
        rms = _steady_rms(result, self._transient)
        rec.log(
            layout.OUTCOME, rr.TextDocument(self._summary(result, lag, rms), media_type="text/markdown"), static=True
        )
        task = self.task
        rec.send_property(
            PROPERTY,
            rr.AnyValues(
                outcome=result.status,
                positioner=task.positioner,
                compensation=task.compensation,
                speed_mm_s=float(task.speed_mm_s),
                trial=int(task.trial),
                steady_rms_mm=float("nan") if rms is None else _significant(float(np.max(rms[:3]))),
                steady_rms_deg=float("nan") if rms is None else _significant(float(np.max(rms[3:]))),
                lock_time_s=float("nan") if result.lock_time_s is None else float(result.lock_time_s),
                lag_s=float("nan") if lag is None else _significant(lag),
                reason=drawable(result.reason),
            ),
        )
        mark = OUTCOME_MARKS.get(result.status, result.status)
        rec.send_recording_name(
            drawable(f"{task.positioner} {task.compensation} v{task.speed_mm_s:g} {task.trial:03d} {mark}")
        )
        rec.write(self.part, self.layout.application_id, task.recording_id, task.index + 1)

    def _summary(self, result: Any, lag: float | None, rms: np.ndarray | None) -> str:
        task = self.task
        lines = [
            f"## {result.status}: {task.positioner}, compensation {task.compensation}",
            f"target at {task.speed_mm_s:g} mm/s, trial {task.trial:03d}",
            "",
            f"**why:** {result.reason}",
        ]
        if rms is not None:
            axes = ", ".join(f"{a} {v:.3g}" for a, v in zip(AXES, rms))
            lines += ["", f"**steady RMS** (from {self._transient:g} s; mm, deg): {axes}"]
        if lag is not None:
            lines += ["", f"**lag:** {lag:.3f} s"]
        if result.lock_time_s is not None:
            lines += ["", f"**in the lock band from** {result.lock_time_s:.2f} s"]
        return drawable("\n".join(lines))


def _significant(x: float, digits: int = 4) -> float:
    return float(f"{x:.{digits}g}") if np.isfinite(x) else float("nan")


def _steady_rms(result: Any, transient_s: float) -> np.ndarray | None:
    if result.lost:
        return None
    e = np.array([f.error for f in result.frames if f.time_s >= transient_s]).reshape(-1, 6)
    if not len(e) or not np.all(np.isfinite(e)):
        return None
    return np.sqrt(np.mean(e**2, axis=0))


def _columns(kind: str, values: list[Any]) -> list[Any]:
    if kind == "scalars":
        return list(rr.Scalars.columns(scalars=np.stack(values)))
    if kind == "pose":
        translations, rotations = zip(*values)
        return list(rr.Transform3D.columns(translation=np.stack(translations), mat3x3=np.stack(rotations)))
    if kind == "image":
        return list(rr.EncodedImage.columns(blob=values, media_type=["image/png"] * len(values)))
    if kind == "text":
        texts, levels = zip(*values)
        return list(rr.TextLog.columns(text=[drawable(t) for t in texts], level=list(levels)))
    if kind.startswith("marks:"):
        return marks_columns(values, CURRENT_COLOR)
    raise ValueError(f"no columns for rows of kind {kind!r}")


class TrackingRecorder:
    """Writes tracking trials to ``out_path`` (merged at :meth:`close`), a part file a trial.

    Trials recorded in other processes write ``parts / f"{index:06d}.rrd"`` (``parts``: the
    directory the stage's recorder made), and :meth:`close` merges every part in order.
    """

    def __init__(self, out_path: Path | None, tl: TrackingLayout, rig: StereoRig, parts: Path | None = None) -> None:
        self.out_path = out_path
        self.layout = tl
        self.rig = rig
        self._owner = parts is None
        self._parts = parts
        self._current: TrackingRecording | None = None
        self._static: dict[str, rrd.StoreWriter] = {}

    @property
    def parts(self) -> Path | None:
        if self._parts is None and self._owner and self.out_path is not None:
            self._parts = temporary_beside(self.out_path, suffix=".parts", directory=True)
        return self._parts

    def start_trial(self, task: Any, model: Any, path: Any, points: Any, transient_s: float, period_s: float) -> None:
        """Open trial ``task``'s recording (``model``: its LoadedModel; ``path``: the object's
        trajectory; ``points``: the scene's 3-D points, if drawn)."""
        static = self._static.get(task.positioner)
        if static is None:
            static = self._static[task.positioner] = rrd.StoreWriter()
            _log_static(static, self.layout, self.rig, model, points)
        assert self.parts is not None
        part = self.parts / f"{task.index:06d}.rrd"
        self._current = TrackingRecording(static.copy(), self.layout, task, model, path, transient_s, period_s, part)

    def log_frame(self, frame: Any) -> None:
        assert self._current is not None
        self._current.log_frame(frame)

    def end_trial(self, result: Any, lag: float | None) -> None:
        current, self._current = self._current, None
        assert current is not None
        current.end(result, lag)

    def discard(self) -> None:
        """Drop what was recorded (the stage failed): nothing is written to ``out_path``."""
        self._current = None
        if self._parts is not None and self._owner:
            shutil.rmtree(self._parts, ignore_errors=True)
            self._parts = None

    def close(self, target: Path) -> None:
        """Merge the layout and the trials' parts, in order, into ``target`` (a staged output)."""
        parts = self.parts
        if parts is None:
            raise PipelineError("tracking recorder: no parts to merge")
        try:
            layout_part = parts / "layout.rbl"
            rrd.write_blueprint(self.layout.blueprint(), self.layout.application_id, layout_part)
            rrd.merge([layout_part, *sorted(parts.glob("[0-9]*.rrd"))], target, self.out_path or target)
        finally:
            shutil.rmtree(parts, ignore_errors=True)
            self._parts = None
