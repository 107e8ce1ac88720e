"""featurize: compute each descriptor of every recorded image into a parquet table.

Reads ``recordings/acquire/<dataset>.mcap`` and writes, per descriptor listed in
``datasets.<dataset>.descriptors``, ``data/features/<dataset>/<descriptor>.parquet`` (layout
in :mod:`pipeline.dataset`) and ``<descriptor>.reference.json`` (the reference state per
camera), plus the reference images as ``reference_<camera>.png``.

A sample whose descriptor cannot be computed (object out of view, say, or values that are
not finite) keeps its row with the reason in ``error``; train leaves it out. A failure on the
reference frame is an error. The output directory is replaced as a whole, only once every
table is computed, so a failure leaves the previous one (or none) in place.
"""

from __future__ import annotations

from contextlib import ExitStack
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import polars as pl
from tqdm import tqdm

from pipeline import paths
from pipeline.config import Params
from pipeline.dataset import feature_columns
from pipeline.descriptors import settings_key
from pipeline.descriptors.base import checked_state, checked_values
from pipeline.errors import DescriptorError, PipelineError, RecordingError
from pipeline.geometry import AXES
from pipeline.io import atomic_dir, json_bytes, parquet_bytes
from pipeline.parallel import default_workers, process_pool
from pipeline.recording.reader import Recording, read_recording


def _check_images(rec: Recording, params: Params) -> None:
    want = (params.camera.height_px, params.camera.width_px)
    for s in rec.samples:
        for cam, img in s.images.items():
            if img.shape != want:
                raise RecordingError(
                    f"{rec.path}: sample {s.index}: /camera/{cam}/image_raw is "
                    f"{img.shape[1]}×{img.shape[0]}, params camera is {want[1]}×{want[0]} "
                    f"(camera.width_px, camera.height_px)"
                )


def _compute(desc: Any, name: str, rec_path: Path, sample: Any, cam: str, state: Any = None) -> Any:
    """One camera's descriptor state (``state`` None: from this image, as for the reference)
    or values of ``sample``."""
    if getattr(desc, "source", "image") == "projection":
        if cam not in sample.keypoints_px:
            raise RecordingError(
                f"{rec_path}: sample {sample.index}: descriptors.{name}.source is 'projection' "
                f"but the recording has no /camera/{cam}/keypoints_gt"
            )
        pts = sample.keypoints_px[cam]
        if state is None:
            return checked_state(desc, desc.reference_from_points(pts))
        return checked_values(desc, desc.compute_from_points(pts, state))
    if state is None:
        return checked_state(desc, desc.reference(sample.images[cam]))
    return checked_values(desc, desc.compute(sample.images[cam], state))


def _values(
    descs: dict[str, Any], states: dict[str, dict[str, Any]], cams: tuple[str, ...], rec_path: Path, samples: list
) -> dict[str, tuple[np.ndarray, list[str | None]]]:
    """Each descriptor's values ``(len(samples), D)`` of ``samples`` (NaN where it failed) and
    the reasons it failed (None where it did not)."""
    out = {}
    for name, desc in descs.items():
        values = np.full((len(samples), len(desc.columns) * len(cams)), np.nan)
        errors: list[str | None] = []
        for i, s in enumerate(samples):
            try:
                values[i] = np.concatenate([_compute(desc, name, rec_path, s, cam, states[name][cam]) for cam in cams])
                errors.append(None)
            except DescriptorError as err:
                errors.append(str(err))
        out[name] = (values, errors)
    return out


# fewer samples than this are computed in this process: a pool's start would cost more
MIN_SAMPLES_PER_POOL = 64
_WORKER: dict[str, Any] = {}


def _init_worker(params: Params, names: list[str], states: dict, cams: tuple[str, ...], rec_path: Path) -> None:
    _WORKER.update(descs={n: params.descriptor(n) for n in names}, states=states, cams=cams, rec_path=rec_path)


def _values_in_worker(samples: list) -> dict[str, tuple[np.ndarray, list[str | None]]]:
    w = _WORKER
    return _values(w["descs"], w["states"], w["cams"], w["rec_path"], samples)


def descriptor_table(
    rec: Recording, name: str, params: Params, progress: bool = True, workers: int = 1
) -> tuple[pl.DataFrame, dict[str, Any]]:
    """The descriptor table of one recording, and the reference state per camera (see
    :func:`descriptor_tables`)."""
    return descriptor_tables(rec, [name], params, progress, workers)[name]


def descriptor_tables(
    rec: Recording, names: list[str], params: Params, progress: bool = True, workers: int = 1
) -> dict[str, tuple[pl.DataFrame, dict[str, Any]]]:
    """Each descriptor's table of one recording, and its reference state per camera.

    The state comes from the reference image. If the recording has captures about the
    reference (split ``reference_repeat``), the reference row's values (and the reference
    JSON's ``values``) are their mean: the reference descriptor without one capture's noise
    (the reference image gives the state only: measured against its own state it is no typical
    capture, e.g. correlation's exact self-match). The samples are computed in ``workers``
    processes, in chunks put back in order: the same tables whatever the count.
    """
    descs = {name: params.descriptor(name) for name in names}
    cams = rec.cameras
    ref = rec.reference
    states: dict[str, dict[str, Any]] = {}
    ref_values: dict[str, dict[str, list[float]]] = {}
    for name, desc in descs.items():
        states[name], ref_values[name] = {}, {}
        for cam in cams:
            try:
                states[name][cam] = _compute(desc, name, rec.path, ref, cam)
                ref_values[name][cam] = _compute(desc, name, rec.path, ref, cam, states[name][cam]).tolist()
            except DescriptorError as err:
                raise PipelineError(f"{rec.path}: reference sample {ref.index}, camera {cam}: {err}") from None

    samples = rec.samples
    size = -(-len(samples) // (8 * max(1, workers)))
    chunks = [samples[i : i + size] for i in range(0, len(samples), size)]
    parts = []
    with (
        tqdm(
            total=len(samples),
            desc=f"featurize {', '.join(names)}",
            unit="sample",
            disable=not progress,
            mininterval=0.5,
        ) as bar,
        ExitStack() as stack,
    ):
        if workers > 1 and len(samples) >= MIN_SAMPLES_PER_POOL:
            pool = stack.enter_context(
                process_pool(
                    min(workers, len(chunks)),
                    ["pipeline.stages.featurize"],
                    _init_worker,
                    (params, list(names), states, cams, rec.path),
                )
            )
            results = pool.map(_values_in_worker, chunks)
        else:
            results = (_values(descs, states, cams, rec.path, chunk) for chunk in chunks)
        for chunk, part in zip(chunks, results):
            parts.append(part)
            bar.update(len(chunk))
    out = {}
    for name, desc in descs.items():
        values = np.concatenate([p[name][0] for p in parts])
        errors = [e for p in parts for e in p[name][1]]
        out[name] = _table(rec, name, desc, states[name], ref_values[name], values, errors)
    return out


def _table(
    rec: Recording,
    name: str,
    desc: Any,
    states: dict[str, Any],
    ref_values: dict[str, list[float]],
    values: np.ndarray,
    errors: list[str | None],
) -> tuple[pl.DataFrame, dict[str, Any]]:
    """One descriptor's table and reference JSON from its values and errors of every sample."""
    cams = rec.cameras
    columns = feature_columns(desc.columns, cams)
    values, ref_values, n_repeats = _average_reference(rec, values, errors, cams, len(desc.columns), ref_values)
    data: dict[str, Any] = {
        "sample": pl.Series([s.index for s in rec.samples], dtype=pl.UInt32),
        "split": [s.split for s in rec.samples],
    }
    disp = np.stack([s.displacement for s in rec.samples])
    for j, a in enumerate(AXES):
        data[a] = disp[:, j]
    data["error"] = pl.Series(errors, dtype=pl.Utf8)
    for j, c in enumerate(columns):
        data[c] = pl.Series(values[:, j]).fill_nan(None)
    made_with = rec.metadata.get("params")  # the params the recording was made with
    reference = {
        "descriptor": name,
        "source": getattr(desc, "source", "image"),
        "columns": list(desc.columns),
        "cameras": {cam: {"state": states[cam], "values": ref_values[cam]} for cam in cams},
        "reference_repeats": n_repeats,  # captures about the reference averaged into "values" (0: none)
        "rotation_center_mm": rec.rotation_center_mm,
        "recording": str(rec.path),
        "dataset": made_with.get("dataset", {}) if isinstance(made_with, dict) else {},
        "scene": rec.metadata.get("scene") or None,
        # what the recording was made with, for the model file (evaluate checks it against params)
        "scene_settings": made_with.get("scene") if isinstance(made_with, dict) else None,
        "camera": made_with.get("camera") if isinstance(made_with, dict) else None,
        "descriptor_settings": {"key": settings_key(name), "values": desc.settings.model_dump(mode="json")},
    }
    if isinstance(made_with, dict) and made_with.get("perturbation"):  # acquired perturbed (pipeline/perturbations)
        reference["perturbation"] = made_with["perturbation"]
    return pl.DataFrame(data), reference


def _average_reference(
    rec: Recording,
    values: np.ndarray,
    errors: list[str | None],
    cams: tuple[str, ...],
    n_columns: int,
    ref_values: dict[str, list[float]],
) -> tuple[np.ndarray, dict[str, list[float]], int]:
    """Put the mean over the captures about the reference into the reference row of ``values (N, D)``.

    Returns the values, the reference vector per camera, and how many captures it averages
    (0: the reference image's own values, unchanged).
    """
    repeats = [i for i, s in enumerate(rec.samples) if s.split == "reference_repeat"]
    if not repeats:
        return values, ref_values, 0
    for i in repeats:
        if errors[i] is not None:
            raise PipelineError(f"{rec.path}: capture about the reference (sample {rec.samples[i].index}): {errors[i]}")
    row = next(i for i, s in enumerate(rec.samples) if s.split == "reference")
    values[row] = values[repeats].mean(axis=0)
    per_camera = {cam: values[row, k * n_columns : (k + 1) * n_columns].tolist() for k, cam in enumerate(cams)}
    return values, per_camera, len(repeats)


def featurize(
    params: Params, dataset: str, recording: Path | None = None, progress: bool = True, workers: int | None = None
) -> list[Path]:
    ds = params.source(dataset)
    rec = read_recording(recording or paths.recording(dataset))
    _check_images(rec, params)
    pngs: dict[str, bytes] = {}
    for cam in rec.cameras:
        ok, png = cv2.imencode(".png", rec.reference.images[cam])
        if not ok:
            raise PipelineError(f"{rec.path}: could not encode the reference image of {cam} as PNG")
        pngs[cam] = png.tobytes()
    tables = descriptor_tables(rec, list(ds.descriptors), params, progress, workers or default_workers())
    for name, (table, _) in tables.items():
        bad = table.filter(pl.col("error").is_not_null())
        if bad.height:
            print(
                f"featurize {dataset}/{name}: {bad.height} of {table.height} samples have no "
                f"descriptor (first: sample {bad['sample'][0]}: {bad['error'][0]})"
            )
    out_dir = paths.features_dir(dataset)
    with atomic_dir(out_dir) as tmp:
        for cam, encoded in pngs.items():
            (tmp / f"reference_{cam}.png").write_bytes(encoded)
        for name, (table, reference) in tables.items():
            (tmp / paths.features(dataset, name).name).write_bytes(parquet_bytes(table))
            (tmp / paths.feature_reference(dataset, name).name).write_bytes(json_bytes(reference))
    return [paths.features(dataset, name) for name in tables]
