"""Descriptor tables: parquet files written by featurize and read by train.

``data/features/<dataset>/<descriptor>.parquet`` has one row per recorded sample:

- ``sample`` (u32), ``split`` ('reference', 'train' or 'test'),
- ``tx ty tz rx ry rz`` (f64, mm and deg): the sample's displacement from the reference pose,
- ``error`` (str, null when fine): why the descriptor could not be computed for this sample
  (e.g. an object that left the view); its descriptor columns are then null,
- ``<camera>_<column>`` (f64): the raw descriptor values per camera, e.g. ``left_u0``.

The reference sample is a row like any other. The network's inputs are a row's descriptor
columns minus the reference row's (:func:`network_arrays`).

Beside each table, ``<descriptor>.reference.json`` holds the descriptor's reference state per
camera (what the servo needs to compute the same descriptor on a live image).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Annotated

import numpy as np
import polars as pl
from pydantic import BaseModel, ConfigDict, Field

from pipeline.errors import ModelError, PipelineError
from pipeline.files import control_flow, read_json, validated
from pipeline.geometry import AXES

LABEL_COLUMNS = ("sample", "split", *AXES, "error")


def feature_columns(columns: Sequence[str], cameras: Sequence[str]) -> list[str]:
    """Table column names of a descriptor's entries for the given cameras, camera-major."""
    return [f"{cam}_{c}" for cam in cameras for c in columns]


def features_path(dataset: str, descriptor: str, root: Path = Path("data/features")) -> Path:
    return root / dataset / f"{descriptor}.parquet"


SPLITS = ("reference", "reference_repeat", "train", "test")


class _Lenient(BaseModel):
    """What a reader relies on in a file the pipeline wrote; other keys are left alone."""

    model_config = ConfigDict(extra="allow", allow_inf_nan=False, strict=True)


DescriptorValue = Annotated[float, Field(ge=-1e9, le=1e9)]  # px, grey levels, normalised moments: far below


class CameraReference(_Lenient):
    state: dict
    values: list[DescriptorValue] = Field(min_length=1)


class DescriptorSettingsRecord(_Lenient):
    key: str
    values: dict


class FeatureReference(_Lenient):
    """``<descriptor>.reference.json``, as train, build and evaluate read it."""

    descriptor: str
    source: str
    columns: list[str] = Field(min_length=1)
    cameras: dict[str, CameraReference] = Field(min_length=1)
    reference_repeats: int = Field(ge=0)
    rotation_center_mm: float = Field(ge=0, le=10_000)
    recording: str
    dataset: dict
    scene: str | None
    scene_settings: dict | None
    camera: dict | None
    descriptor_settings: DescriptorSettingsRecord


def read_reference(path: Path, dataset: str) -> dict:
    """A feature table's reference state (``<descriptor>.reference.json``), checked."""
    rerun = f"featurize it again (python -m pipeline featurize {dataset})"
    data = read_json(path, rerun)
    validated(FeatureReference, data, path, rerun)
    return data


def read_features(path: Path, splits: dict[str, int] | None = None, said_by: str = "the dataset") -> pl.DataFrame:
    """Read and check a descriptor table: its columns' types, one row a sample, finite labels,
    and (``splits``) the rows of each split that ``said_by`` (a params key) says it has."""
    if not path.is_file():
        raise PipelineError(f"{path}: feature table not found (run featurize first)")
    try:
        table = pl.read_parquet(path)
    except BaseException as err:  # polars' errors, and its panics on some corrupt files
        if control_flow(err):
            raise
        raise PipelineError(f"{path}: not a readable parquet file ({' '.join(str(err).split())[:300]})") from None
    missing = [c for c in LABEL_COLUMNS if c not in table.columns]
    if missing:
        raise PipelineError(f"{path}: missing columns {missing}")
    kinds = {
        "sample": lambda d: d.is_integer(),
        "split": lambda d: d == pl.String,
        "error": lambda d: d in (pl.String, pl.Null),
        **{a: lambda d: d.is_float() for a in AXES},
    }
    for c in table.columns:
        if not kinds.get(c, lambda d: d.is_float() or d == pl.Null)(table.schema[c]):
            want = {"sample": "integers", "split": "strings", "error": "strings"}.get(c, "floats")
            raise PipelineError(f"{path}: column {c} holds {table.schema[c]}, not {want}")
    unknown = sorted(set(table["split"].drop_nulls().unique().to_list()) - set(SPLITS))
    if unknown or table["split"].null_count():
        raise PipelineError(f"{path}: unknown split {unknown[:3] or [None]} (known: {', '.join(SPLITS)})")
    if table["sample"].null_count() or table["sample"].n_unique() != table.height:
        raise PipelineError(f"{path}: the sample column is not one distinct number a row")
    labels = table.select(AXES).to_numpy().astype(np.float64)
    bad = ~np.all(np.isfinite(labels), axis=1)  # null is NaN here
    if bad.any():
        samples = table["sample"].to_numpy()[bad][:10].tolist()
        raise PipelineError(f"{path}: non-finite or missing labels ({', '.join(AXES)}) in samples {samples}")
    n_ref = table.filter(pl.col("split") == "reference").height
    if n_ref != 1:
        raise PipelineError(f"{path}: expected one reference row, found {n_ref}")
    for split, n in (splits or {}).items():
        have = table.filter(pl.col("split") == split).height
        if have != n:
            raise PipelineError(
                f"{path}: {have} {split} rows, {said_by} says {n} (a table of another recording, or cut "
                f"short): acquire and featurize it again"
            )
    return table


def network_arrays(
    table: pl.DataFrame, columns: list[str], split: str, limit: int | None = None, path: Path | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(inputs, targets, samples)`` of a split: descriptor offsets from the reference row.

    Rows whose descriptor failed (``error`` not null) are left out. ``limit`` keeps the first
    ``limit`` usable rows in sample order.
    """
    where = path or "feature table"
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ModelError(f"{where}: the model's input columns {missing} are not in the table")
    ref = table.filter(pl.col("split") == "reference")
    if ref["error"][0] is not None:
        raise PipelineError(f"{where}: the reference sample has no descriptor: {ref['error'][0]}")
    rows = table.filter((pl.col("split") == split) & pl.col("error").is_null()).sort("sample")
    if limit is not None:
        rows = rows.head(limit)
    x = rows.select(columns).to_numpy().astype(np.float64) - ref.select(columns).to_numpy().astype(np.float64)
    y = rows.select(list(AXES)).to_numpy().astype(np.float64)
    if not np.all(np.isfinite(x)):
        bad = rows["sample"].to_numpy()[~np.all(np.isfinite(x), axis=1)]
        raise PipelineError(f"{where}: non-finite descriptor values in samples {bad[:10].tolist()}")
    return x, y, rows["sample"].to_numpy()


def read_reference_image(path: Path, camera: dict | None, dataset: str) -> np.ndarray:
    """A reference image featurize wrote (``reference_<camera>.png``): 8-bit grey, of the size of
    the camera the recording was made with (``camera``: its recorded settings, if known)."""
    import cv2

    rerun = f"featurize it again (python -m pipeline featurize {dataset})"
    if not path.is_file():
        raise PipelineError(f"{path}: reference image not found; {rerun}")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise PipelineError(f"{path}: not a readable PNG image; {rerun}")
    if img.dtype != np.uint8 or img.ndim != 2:
        raise PipelineError(f"{path}: {img.dtype} image of shape {img.shape}, not 8-bit grey; {rerun}")
    if camera and (img.shape[1], img.shape[0]) != (camera.get("width_px"), camera.get("height_px")):
        raise PipelineError(
            f"{path}: {img.shape[1]}×{img.shape[0]} px, the recording's camera "
            f"{camera.get('width_px')}×{camera.get('height_px')}; {rerun}"
        )
    return img
