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

from pathlib import Path

import numpy as np
import polars as pl

from pipeline.errors import ModelError, PipelineError
from pipeline.geometry import AXES

LABEL_COLUMNS = ("sample", "split", *AXES, "error")


def feature_columns(columns: tuple[str, ...] | list[str], cameras: list[str] | tuple[str, ...]) -> list[str]:
    """Table column names of a descriptor's entries for the given cameras, camera-major."""
    return [f"{cam}_{c}" for cam in cameras for c in columns]


def features_path(dataset: str, descriptor: str, root: Path = Path("data/features")) -> Path:
    return root / dataset / f"{descriptor}.parquet"


def read_features(path: Path) -> pl.DataFrame:
    """Read and check a descriptor table."""
    if not path.is_file():
        raise PipelineError(f"{path}: feature table not found (run featurize first)")
    try:
        table = pl.read_parquet(path)
    except Exception as err:
        raise PipelineError(f"{path}: not a readable parquet file ({err})") from None
    missing = [c for c in LABEL_COLUMNS if c not in table.columns]
    if missing:
        raise PipelineError(f"{path}: missing columns {missing}")
    n_ref = table.filter(pl.col("split") == "reference").height
    if n_ref != 1:
        raise PipelineError(f"{path}: expected one reference row, found {n_ref}")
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
