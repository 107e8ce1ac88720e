"""Rerun logging of servo trials: every trial is one Rerun recording, replayable move by move.

``recordings/trials/<experiment>.rrd`` holds the experiment's layout (:mod:`.layout`) and one
recording per trial (application id = the experiment; recording id
``<experiment>-ratio<r>-trial<nnn>``; name ``r<ratio> · <nnn> · <outcome>``), in trial order.
Each recording has a ``move`` timeline (the image after that many moves) and

- ``world/rig/<camera>/image``: the current image, under a pinhole camera that moves with the
  rig in the 3-D view (``world``: the reference frame, OpenCV axes, mm), and
  ``world/rig/<camera>/marks/<stage>/…``: the active stage's marks on it (:func:`overlay`:
  red ``X`` reference points, green ``+`` matched ones, Fourier contours, inertia axes);
- ``reference/<camera>/image`` with the active stage's reference marks;
- ``outcome``: the outcome, its reason and the final error (markdown, static); ``moves``: one
  line per image (stage, image error, error norms), the hand-over and the outcome;
- ``plots/<quantity>/<stage>``: commanded move and true error per axis (mm, deg; paper Figs.
  6 and 9), log₁₀ |true error| per axis, log₁₀ image error;
- ``world/trajectory``: the rig's path; recording properties ``trial:*`` (outcome, ratio,
  trial, moves, final error): the columns of the viewer's catalogue of the experiment's trials.

Each trial is written to its own file (:class:`TrialRecording`) in a directory beside the
output and normalised there (:mod:`.rrd`: no random ids, no wall clock); :meth:`TrialRecorder.close`
merges them in trial order, so the output's bytes depend on the params alone, whichever
process recorded which trial, and a crash never leaves a half-written ``.rrd`` behind. A file
gets a trial's time series in one ``send_columns`` call an entity at the trial's end (the
SDK's cost is per call), a live viewer each row as it happens: the same rows either way.
"""

from __future__ import annotations

import functools
import shutil
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from pipeline import portable_math
from pipeline.camera import StereoRig
from pipeline.errors import PipelineError
from pipeline.geometry import displacement_to_pose
from pipeline.io import temporary_beside
from pipeline.metrics import rotation_angles_deg
from pipeline.servo.loop import Step, TrialResult
from pipeline.viz import layout, rrd
from pipeline.viz.glyphs import drawable
from pipeline.viz.overlay import archetype, marks_columns, overlay
from pipeline.viz.rig import log_cameras, log_reference_pose
from pipeline.viz.style import (
    AXIS_COLORS,
    CURRENT_COLOR,
    HANDOVER_LEVEL,
    IMAGE_ERROR_UNITS,
    OUTCOME_LEVEL,
    OUTCOME_MARKS,
    SCENE_COLOR,
    STAGE_MARKERS,
    TRAJECTORY_COLOR,
)

PROPERTY = "trial"  # recording properties trial:outcome, trial:ratio, … (catalogue columns)


@dataclass(frozen=True)
class TrialLayout:
    """What an experiment's layout depends on: the same for all its trials (picklable)."""

    application_id: str
    stages: tuple[str, ...]
    cameras: tuple[str, ...]  # those the stages' controllers use, in rig order
    image_error_names: tuple[str, ...]
    image_size_px: tuple[int, int]  # width, height
    spread: bool = False  # a stage is an ensemble: its spread is plotted

    @staticmethod
    def of(application_id: str, positioners: Sequence[Any], rig: StereoRig) -> TrialLayout:
        cameras = tuple(c for c in ("left", "right") if any(c in p.cameras for p in positioners))
        names = tuple(dict.fromkeys(p.image_error_name for p in positioners))
        spread = any(getattr(p, "ensemble_size", 1) > 1 for p in positioners)
        return TrialLayout(
            application_id,
            tuple(p.stage for p in positioners),
            cameras,
            names,
            (rig.camera.width_px, rig.camera.height_px),
            spread,
        )

    def blueprint(self) -> rrb.Blueprint:
        return layout.trial_blueprint(
            self.application_id, self.stages, self.cameras, self.image_error_names, self.image_size_px, self.spread
        )

    def series_name(self, axis: str, stage: str) -> str:
        return axis if len(self.stages) == 1 else f"{axis} {stage}"


# Lossless, as any PNG: Huffman coding alone, as small as deflate's default here (the sensor noise
# leaves deflate no repeats to find) at half its cost.
PNG_OPTIONS = [cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY]


def _png_bytes(image: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", image, PNG_OPTIONS)
    assert ok
    return buf.tobytes()


def _png(image: np.ndarray) -> rr.EncodedImage:
    return rr.EncodedImage(contents=_png_bytes(image), media_type="image/png")


def _reference_png(image: np.ndarray) -> rr.EncodedImage:
    """:func:`_png` of a reference image: the same few images start every trial of an experiment."""
    return rr.EncodedImage(contents=_png_of(image.tobytes(), image.shape, image.dtype.str), media_type="image/png")


@functools.lru_cache(maxsize=16)
def _png_of(raw: bytes, shape: tuple[int, ...], dtype: str) -> bytes:
    return _png_bytes(np.frombuffer(raw, dtype=dtype).reshape(shape))


def _log_static(
    rec: rr.RecordingStream | rrd.StoreWriter,
    trial_layout: TrialLayout,
    rig: StereoRig,
    stages: dict[str, Any],
    scene_points_mm: np.ndarray | None,
) -> None:
    """What every trial logs first, static: the rig's cameras, the scene, the plots' styles."""
    rec.log(layout.WORLD, rr.ViewCoordinates.RDF, static=True)
    log_cameras(rec, rig, trial_layout.cameras)
    if scene_points_mm is not None:
        rec.log(layout.SCENE, rr.Points3D(scene_points_mm, radii=4.0, colors=SCENE_COLOR), static=True)
    log_reference_pose(rec, rig)
    for stage in trial_layout.stages:
        marker = STAGE_MARKERS.get(stage, "Circle")
        for plot in layout.AXIS_PLOTS + (layout.SPREAD_PLOTS if trial_layout.spread else ()):
            names = [trial_layout.series_name(a, stage) for a in plot.axes]
            colors = [AXIS_COLORS[a] for a in plot.axes]
            rec.log(
                layout.plot_entity(plot, stage),
                rr.SeriesLines(names=names, colors=colors, widths=1.5),
                rr.SeriesPoints(names=names, colors=colors, markers=[marker] * len(names), marker_sizes=3.0),
                static=True,
            )
        name = trial_layout.series_name("image error", stage)
        plot = layout.image_error_plot(stages[stage].image_error_name)
        rec.log(
            layout.plot_entity(plot, stage),
            rr.SeriesLines(names=name, colors=(220, 220, 220), widths=1.5),
            rr.SeriesPoints(names=name, colors=(220, 220, 220), markers=marker, marker_sizes=3.0),
            static=True,
        )


def _fmt(x: float, digits: int = 3) -> str:
    return "—" if not np.isfinite(x) else f"{x:.{digits}g}"


def _norms(displacement: np.ndarray) -> tuple[float, float]:
    """|T| (mm) and the rotation angle (deg) of a displacement, NaN if unknown."""
    if not np.all(np.isfinite(displacement)):
        return float("nan"), float("nan")
    return float(np.linalg.norm(displacement[:3])), float(rotation_angles_deg(displacement[None, 3:])[0])


def _significant(x: float, digits: int = 4) -> float:
    """``x`` to ``digits`` significant digits: what a catalogue column should show."""
    return float(f"{x:.{digits}g}") if np.isfinite(x) else float("nan")


def recording_name(ratio_label: str, trial: int, status: str) -> str:
    """A trial's name in the viewer's list: short enough to fit (``r2 017 ✓``)."""
    return drawable(f"r{ratio_label} {trial:03d} {OUTCOME_MARKS.get(status, status)}")


def _log10_abs(values: np.ndarray) -> np.ndarray:
    """log₁₀ |v|, NaN (a gap in the plot) where v is 0 or not finite."""
    a = np.abs(np.asarray(values, dtype=np.float64))
    out = np.full(a.shape, np.nan)
    ok = np.isfinite(a) & (a > 0)
    out[ok] = portable_math.log10(a[ok])  # the same bits on every CPU (numpy's AVX-512 log10 rounds otherwise)
    return out


class _Rows:
    """One entity's rows of one kind (``scalars``, ``image``, a mark type, …), kept for one
    ``send_columns`` at the end of a trial.

    A file recording is read only once the trial is over, and the SDK's cost is per call, so
    a trial's plots, images, marks, rig poses and move log go out in one call an entity instead
    of one a move: the same rows, at the same times, in the same order.
    """

    def __init__(self) -> None:
        self.moves: list[int] = []
        self.values: list[Any] = []

    def add(self, move: int, value: Any) -> None:
        self.moves.append(move)
        self.values.append(value)

    def columns(self, kind: str) -> list[Any]:
        """The rows as the component columns of the archetype that ``kind`` names."""
        values = self.values
        if kind == "scalars":
            return list(rr.Scalars.columns(scalars=np.stack(values)))
        if kind == "rig":
            translations, rotations = zip(*values)
            return list(rr.Transform3D.columns(translation=np.stack(translations), mat3x3=np.stack(rotations)))
        if kind == "text":
            texts, levels = zip(*values)
            return list(rr.TextLog.columns(text=list(texts), level=list(levels)))
        if kind == "image":
            return list(rr.EncodedImage.columns(blob=values, media_type=["image/png"] * len(values)))
        if kind in ("clear", "stage_clear"):
            return list(rr.Clear.columns(is_recursive=[kind == "stage_clear"] * len(values)))
        if kind.startswith("marks:"):
            return marks_columns(values, CURRENT_COLOR)
        raise ValueError(f"no columns for rows of kind {kind!r}")


class TrialRecording:
    """One trial as one Rerun recording, on ``stream``: a :class:`rrd.StoreWriter` for a file, an SDK
    stream for a live viewer.

    Holds only this trial's state, so trials can be recorded in any process: build it with
    :meth:`to_file` and :meth:`finish` writes the normalised part file the merge expects. A live
    stream gets every row as it happens; a file gets the time series at the end (:class:`_Rows`).
    """

    def __init__(
        self,
        stream: rr.RecordingStream | rrd.StoreWriter,
        trial_layout: TrialLayout,
        rig: StereoRig,
        positioners: Sequence[Any],
        reference_images: dict[str, dict[str, np.ndarray]],
        rotation_center_mm: float,
        ratio: float,
        trial: int,
        ratio_label: str,
        scene_points_mm: np.ndarray | None = None,
        static_logged: bool = False,
    ) -> None:
        self.rec = stream
        self.layout = trial_layout
        self.rig = rig
        self.stages = {p.stage: p for p in positioners}
        self.reference_images = reference_images  # by stage, then camera
        self.center_mm = rotation_center_mm
        self.ratio, self.trial, self.ratio_label = ratio, trial, ratio_label
        self._part: Path | None = None
        self._store_index = 0
        self._stage: str | None = None
        self._drawn: dict[str, set[str]] = {}  # the current marks' parts drawn at the last image, per camera
        self._recording_id = ""
        self._trajectory: list[np.ndarray] = []
        self._batched = False  # set by :meth:`to_file`
        self._move = 0
        self._rows: dict[tuple[str, str], _Rows] = {}  # a file recording's time series, by (entity, kind)
        if not static_logged:  # else ``stream`` is a copy of :meth:`static_rows`' writer
            _log_static(stream, trial_layout, rig, self.stages, scene_points_mm)

    @staticmethod
    def to_file(
        part: Path,
        store_index: int,
        recording_id: str,
        batched: bool = True,
        static: rrd.StoreWriter | None = None,
        **kwargs: Any,
    ) -> TrialRecording:
        """A trial recorded to ``part`` (normalised at :meth:`finish`); ``store_index`` ≥ 1 is its
        place in the merged file (0 is the layout). ``batched=False`` logs every row as it comes,
        as a live stream does (the same rows). ``static``: :meth:`static_rows` of the same
        arguments, made once for many trials (what every trial logs first)."""
        writer = rrd.StoreWriter() if static is None else static.copy()
        recording = TrialRecording(writer, static_logged=static is not None, **kwargs)
        recording._part, recording._store_index = part, store_index
        recording._recording_id = recording_id
        recording._batched = batched
        return recording

    # --- the time series: logged as they come (live) or sent at the trial's end (a file) ----
    def _put(self, entity: str, kind: str, value: Any, archetype: Callable[[], Any]) -> None:
        """Row ``value`` of ``entity`` at the current move; ``archetype()`` logs it live."""
        if self._batched:
            key = (entity, kind)
            rows = self._rows.get(key)
            if rows is None:
                rows = self._rows[key] = _Rows()
            rows.add(self._move, value)
        else:
            self.rec.log(entity, archetype())

    def _send_rows(self) -> None:
        """Send what :meth:`_put` kept, one call an entity and kind. The hand-overs' recursive
        clears go last: a clear removes what was logged before it at its move, as when logged live."""
        keys = sorted(self._rows, key=lambda key: key[1] == "stage_clear")  # stable: first-use order
        for entity, kind in keys:
            rows = self._rows[(entity, kind)]
            self.rec.send_columns(
                entity, indexes=[rr.TimeColumn("move", sequence=rows.moves)], columns=rows.columns(kind)
            )
        self._rows = {}

    # --- what every trial logs ------------------------------------------------------------
    @staticmethod
    def static_rows(
        trial_layout: TrialLayout, rig: StereoRig, positioners: Sequence[Any], scene_points_mm: np.ndarray | None = None
    ) -> rrd.StoreWriter:
        """A writer that has logged what a trial of these arguments logs first, for :meth:`to_file`'s ``static``."""
        writer = rrd.StoreWriter()
        _log_static(writer, trial_layout, rig, {p.stage: p for p in positioners}, scene_points_mm)
        return writer

    def _start_stage(self, stage: str, move: int) -> None:
        """Show ``stage``'s reference (image and marks) from this move on, and only its marks."""
        rec = self.rec
        previous = self._stage
        if previous is not None:
            for c in self.layout.cameras:
                for parent in (layout.camera_entity(c), layout.reference_entity(c)):
                    self._put(
                        layout.marks_entity(parent, previous), "stage_clear", True, lambda: rr.Clear(recursive=True)
                    )
            text = drawable(f"HAND-OVER: {previous} stage → {stage} stage")
            self._put(layout.MOVES_LOG, "text", (text, HANDOVER_LEVEL), lambda: rr.TextLog(text, level=HANDOVER_LEVEL))
        self._stage = stage
        self._drawn = {}
        positioner = self.stages[stage]
        for c in self.layout.cameras:
            image = self.reference_images.get(stage, {}).get(c)
            if image is not None:
                rec.log(f"{layout.reference_entity(c)}/image", _reference_png(image))
            if c not in positioner.cameras:
                continue
            for part, drawing in overlay(positioner.reference_marks(c), reference=True):
                for parent in (layout.camera_entity(c), layout.reference_entity(c)):
                    rec.log(f"{layout.marks_entity(parent, stage)}/reference/{part}", drawing)

    def log_step(self, step: Step) -> None:
        rec = self.rec
        rec.set_time("move", sequence=step.move)
        self._move = step.move
        if step.stage != self._stage:
            self._start_stage(step.stage, step.move)
        truth = step.true_displacement
        if np.all(np.isfinite(truth)):
            pose = displacement_to_pose(truth, self.center_mm).as_matrix()
            translation, rotation = pose[:3, 3].copy(), pose[:3, :3].copy()
            self._put(
                layout.RIG,
                "rig",
                (translation, rotation),
                lambda: rr.Transform3D(translation=translation, mat3x3=rotation),
            )
            self._trajectory.append(pose[:3, 3].copy())
        if step.frame is not None:
            for c in self.layout.cameras:
                if c in step.frame.images:
                    png = _png_bytes(step.frame.images[c])
                    self._put(
                        f"{layout.camera_entity(c)}/image",
                        "image",
                        png,
                        lambda: rr.EncodedImage(contents=png, media_type="image/png"),  # noqa: B023 (called at once)
                    )
        positioner = self.stages[step.stage]
        for c in positioner.cameras:
            current = f"{layout.marks_entity(layout.camera_entity(c), step.stage)}/current"
            marks = positioner.marks(step.measurement, c) if step.measurement else []
            for part in self._drawn.get(c, set()) - {part for part, _ in marks}:  # not measured here: not drawn
                self._put(f"{current}/{part}", "clear", False, lambda: rr.Clear(recursive=False))
            for part, mark in marks:
                self._put(
                    f"{current}/{part}",
                    f"marks:{type(mark).__name__}",
                    mark,
                    functools.partial(archetype, mark, CURRENT_COLOR),
                )
            self._drawn[c] = {part for part, _ in marks}
        for plot, values in (
            (layout.MOVE_T, step.commanded),
            (layout.MOVE_R, step.commanded),
            (layout.ERROR_T, truth),
            (layout.ERROR_R, truth),
            (layout.LOG_ERROR_T, truth),
            (layout.LOG_ERROR_R, truth),
        ):
            if values is None or not np.all(np.isfinite(values)):
                continue
            half = np.asarray(values[:3] if plot.axes == layout.TRANSLATION else values[3:], dtype=np.float64)
            self._put_scalars(
                layout.plot_entity(plot, step.stage), _log10_abs(half) if plot.key.startswith("log10") else half
            )
        if self.layout.spread and step.spread is not None and np.all(np.isfinite(step.spread)):
            for plot in layout.SPREAD_PLOTS:
                half = step.spread[:3] if plot.axes == layout.TRANSLATION else step.spread[3:]
                self._put_scalars(layout.plot_entity(plot, step.stage), np.asarray(half, dtype=np.float64))
        if np.isfinite(step.image_error):
            plot = layout.image_error_plot(step.image_error_name)
            self._put_scalars(layout.plot_entity(plot, step.stage), _log10_abs(np.array([step.image_error])))
        t_mm, r_deg = _norms(truth)
        unit = IMAGE_ERROR_UNITS.get(step.image_error_name, step.image_error_name)
        seen = f"image error {_fmt(step.image_error)} {unit}" if np.isfinite(step.image_error) else "no measurement"
        stage = f"{step.stage} · " if len(self.layout.stages) > 1 else ""
        text = drawable(f"{stage}{seen} · |T| {_fmt(t_mm)} mm · |R| {_fmt(r_deg)}°")
        self._put(layout.MOVES_LOG, "text", (text, "INFO"), lambda: rr.TextLog(text, level="INFO"))

    def _put_scalars(self, entity: str, values: np.ndarray) -> None:
        self._put(entity, "scalars", values, lambda: rr.Scalars(values))

    def end(self, result: TrialResult) -> None:
        """Log the outcome and the recording properties, and close the stream."""
        rec = self.rec
        last = result.steps[-1] if result.steps else None
        if last is not None:
            rec.set_time("move", sequence=last.move)
            self._move = last.move
            text = drawable(f"{result.status.upper()}: {result.reason}")
            level = OUTCOME_LEVEL.get(result.status, "WARN")
            self._put(layout.MOVES_LOG, "text", (text, level), lambda: rr.TextLog(text, level=level))
        self._send_rows()
        if self._trajectory:
            rec.log(
                layout.TRAJECTORY, rr.LineStrips3D([np.array(self._trajectory)], colors=TRAJECTORY_COLOR), static=True
            )
        final = last.true_displacement if last is not None else np.full(6, np.nan)
        t_mm, r_deg = _norms(final)
        rec.log(
            layout.OUTCOME,
            rr.TextDocument(drawable(self._summary(result, final, t_mm, r_deg)), media_type="text/markdown"),
            static=True,
        )
        props: dict[str, Any] = {
            "outcome": result.status,
            "ratio": float(self.ratio),
            "trial": int(self.trial),
            "moves": int(result.movements),
            "translation_error_mm": _significant(t_mm),
            "rotation_error_deg": _significant(r_deg),
            "reason": drawable(result.reason),
        }
        if len(self.layout.stages) > 1:
            props["handover_move"] = -1 if result.switch_move is None else int(result.switch_move)
        rec.send_property(PROPERTY, rr.AnyValues(**props))
        rec.send_recording_name(recording_name(self.ratio_label, self.trial, result.status))

    def _summary(self, result: TrialResult, final: np.ndarray, t_mm: float, r_deg: float) -> str:
        axes = ", ".join(f"{a} {_fmt(v, 3)}" for a, v in zip(("tx", "ty", "tz"), final[:3]))
        rot = ", ".join(f"{a} {_fmt(v, 3)}" for a, v in zip(("rx", "ry", "rz"), final[3:]))
        lines = [
            f"## {result.status} after {result.movements} moves",
            f"ratio {self.ratio_label}, trial {self.trial:03d}",
            "",
            f"**why:** {result.reason}",
            "",
            f"**final true error:** |T| {_fmt(t_mm)} mm ({axes}); |R| {_fmt(r_deg)}° ({rot})",
        ]
        if len(self.layout.stages) > 1:
            first, last = self.layout.stages[0], self.layout.stages[-1]
            if result.switch_move is not None and any(s.stage == last for s in result.steps):
                lines += [
                    "",
                    f"**stages:** {first} moves 0–{result.switch_move}, {last} moves "
                    f"{result.switch_move}–{result.movements}",
                ]
            else:
                lines += ["", f"**stages:** {first} only (the {last} stage never started)"]
        return "\n".join(lines)

    def finish(self) -> None:
        """Write a file recording's part file, normalised; flush and close a live stream."""
        if isinstance(self.rec, rrd.StoreWriter):
            assert self._part is not None
            self.rec.write(self._part, self.layout.application_id, self._recording_id, self._store_index)
            return
        try:
            self.rec.flush()
        finally:
            self.rec.disconnect()


class TrialRecorder:
    """Streams trials to Rerun: to ``out_path`` (merged at :meth:`close`) or live to a viewer.

    For trials recorded in other processes: each writes ``parts / f"{index:06d}.rrd"`` with
    :meth:`TrialRecording.to_file` (``store_index = index + 1``) and :meth:`close` merges every
    part in index order.
    """

    def __init__(
        self,
        out_path: Path | None,
        trial_layout: TrialLayout,
        rig: StereoRig,
        live: bool = False,
        connect_url: str | None = None,
        parts: Path | None = None,
    ) -> None:
        self.out_path = out_path
        self.layout = trial_layout
        self.rig = rig
        self.live = live or connect_url is not None
        self.connect_url = connect_url  # stream to this viewer or server; None: spawn a local viewer
        # A worker process records into the directory its stage made (``parts``) and leaves it to
        # the stage; the stage makes its own at the first trial, beside the output.
        self._owner = parts is None
        self._parts = parts
        self._current: TrialRecording | None = None
        self._blueprint_sent = False
        self._static: dict[tuple, rrd.StoreWriter] = {}  # TrialRecording.static_rows, by what they show

    @classmethod
    def in_worker(
        cls, parts: Path | None, experiment: str, positioners: Sequence[Any], rig: StereoRig
    ) -> TrialRecorder:
        """A worker process's recorder: its trials into the stage's ``parts`` directory."""
        return cls(None, TrialLayout.of(experiment, positioners, rig), rig, parts=parts)

    def in_workers(self) -> Callable[[str, Sequence[Any], StereoRig], TrialRecorder]:
        """What each worker process records its trials with: :meth:`in_worker` into :attr:`parts`."""
        return functools.partial(TrialRecorder.in_worker, self.parts)

    @property
    def parts(self) -> Path | None:
        """Where the per-trial files go: a directory beside the output, swept by the next run if
        this one is killed (None when streaming live)."""
        if self._parts is None and self._owner and self.out_path is not None and not self.live:
            self._parts = temporary_beside(self.out_path, suffix=".parts", directory=True)
        return self._parts

    @staticmethod
    def part_path(parts: Path, index: int) -> Path:
        return parts / f"{index:06d}.rrd"

    def start_trial(
        self,
        index: int,
        recording_id: str,
        ratio: float,
        ratio_label: str,
        trial: int,
        positioners: Sequence[Any],
        reference_images: dict[str, dict[str, np.ndarray]],
        rotation_center_mm: float,
        scene_points_mm: np.ndarray | None = None,
    ) -> None:
        """Open the recording of trial ``index`` (0, 1, … in the experiment's order);
        ``positioners``: one per servo stage; ``reference_images``: by stage, then camera."""
        kwargs: dict[str, Any] = {
            "trial_layout": self.layout,
            "rig": self.rig,
            "positioners": positioners,
            "reference_images": reference_images,
            "rotation_center_mm": rotation_center_mm,
            "ratio": ratio,
            "trial": trial,
            "ratio_label": ratio_label,
            "scene_points_mm": scene_points_mm,
        }
        if self.live:
            stream = rr.RecordingStream(self.layout.application_id, recording_id=recording_id, send_properties=False)
            blueprint = None if self._blueprint_sent else self.layout.blueprint()
            self._blueprint_sent = True
            if self.connect_url is not None:
                stream.connect_grpc(self.connect_url, default_blueprint=blueprint)
            else:
                stream.spawn(default_blueprint=blueprint)
            self._current = TrialRecording(stream, **kwargs)
        else:
            assert self.parts is not None
            key = (
                tuple((p.stage, p.image_error_name) for p in positioners),
                None
                if scene_points_mm is None
                else (np.shape(scene_points_mm), np.asarray(scene_points_mm, dtype=np.float64).tobytes()),
            )
            static = self._static.get(key)
            if static is None:
                static = self._static[key] = TrialRecording.static_rows(
                    self.layout, self.rig, positioners, scene_points_mm
                )
            self._current = TrialRecording.to_file(
                self.part_path(self.parts, index), index + 1, recording_id, static=static, **kwargs
            )

    def log_step(self, step: Step) -> None:
        assert self._current is not None
        self._current.log_step(step)

    def end_trial(self, result: TrialResult) -> None:
        current = self._current
        assert current is not None
        self._current = None
        current.end(result)
        try:
            current.finish()
        except RuntimeError as err:  # live streaming with no viewer to take it
            if not self.live:
                raise
            target = self.connect_url or "a spawned local viewer"
            raise PipelineError(
                f"could not stream the trial to {target} ({err}); a spawned viewer needs a display — "
                f"on a headless machine run `rerun --serve-grpc` (or `rerun --serve-web`) and pass "
                f"--connect rerun+http://127.0.0.1:9876/proxy, or leave out --live to write the .rrd"
            ) from None

    def discard(self) -> None:
        """Drop what was recorded (the stage failed): nothing is written to ``out_path``."""
        if self._current is not None:
            if not isinstance(self._current.rec, rrd.StoreWriter):  # a file's rows are only in memory
                self._current.rec.disconnect()
            self._current = None
        if self._parts is not None and self._owner:
            shutil.rmtree(self._parts, ignore_errors=True)
            self._parts = None

    def close(self, target: Path) -> None:
        """Merge the layout and the per-trial files, in trial order, into ``target`` (a staged
        output path), and clean up."""
        parts = self.parts
        if parts is None:
            return
        try:
            layout_part = parts / "layout.rbl"
            rrd.write_blueprint(self.layout.blueprint(), self.layout.application_id, layout_part)
            trials = sorted(parts.glob("[0-9]*.rrd"))
            rrd.merge([layout_part, *trials], target, self.out_path or target)
        finally:
            shutil.rmtree(parts, ignore_errors=True)
            self._parts = None
