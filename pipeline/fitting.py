"""A network model fitted to a dataset's descriptor table: the train stage's work.

:func:`fit` trains ``networks`` MLPs (:mod:`pipeline.training`, a process each) on the
descriptor offsets featurize wrote, measures each network's error at the reference and the
networks' disagreement there from the captures about it, and stages the model files
(:class:`pipeline.model.PoseRegressor`), the metrics and the learning curve. The law that
drives the servo with the model is :mod:`pipeline.controllers.neural`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from pipeline import paths
from pipeline.config import DatasetConfig, ImportConfig
from pipeline.dataset import feature_columns, network_arrays, read_features, read_reference, read_reference_image
from pipeline.errors import PipelineError, TrainingError
from pipeline.io import Outputs
from pipeline.model import NeuralModelConfig, PoseRegressor, nearest_distances
from pipeline.model_file import MLP_FORMAT, ModelFile
from pipeline.parallel import process_pool


def fit(
    model: str,
    cfg: NeuralModelConfig,
    source: DatasetConfig | ImportConfig,
    out: Outputs,
    progress: bool = True,
    workers: int | None = None,
) -> dict:
    """Train ``cfg.networks`` networks on the descriptor table of ``source`` (the dataset
    ``cfg.dataset``; a process a network) and stage the model files, the metrics and the
    learning curve in ``out``."""
    from pipeline.training import rms_per_axis  # torch: only where a network is trained

    data = _TrainingData.of(model, cfg, source)
    if cfg.reference_weight > 0 and not len(data.x_about):
        raise PipelineError(
            f"models.{model}.reference_weight is {cfg.reference_weight:g}, but dataset "
            f"{cfg.dataset!r} has no usable captures about the reference (its reference_repeats)"
        )
    seeds = [cfg.seed + k for k in range(cfg.networks)]
    # Fitted captures cannot tell how much the networks disagree near the reference (they were
    # pulled to the same targets): with reference_weight, every fourth mirrored pair is held
    # out of the fit, and the disagreement scale (spread_q99) is measured on those alone.
    held = held_out_pairs(data.about_samples) if cfg.reference_weight > 0 else None
    fitted = data if held is None else replace(data, x_about=data.x_about[~held], y_about=data.y_about[~held])
    # one process a network, even beyond the cores: three networks on two cores finish in
    # 1.5 networks' time where two at a time take two (each network's bits are its own)
    try:
        fits = _train_networks(cfg, seeds, fitted, workers or len(seeds), progress, f"train {model}")
    except TrainingError as err:
        raise TrainingError(f"models.{model}: {err}") from None
    reg = PoseRegressor([f.network for f in fits], data.columns)
    about = _about_reference(reg, data, held, cfg.reference_bias)
    reg.reference_images = data.reference_images
    # The domain the networks were fitted on, for the servo's check that a settled trial is
    # not a false fixed point of their extrapolation (servo.max_input_distance_q99): the
    # training inputs and the captures about the reference (where every trial should end,
    # inside the domain by definition).
    reg.domain_inputs = reg.standardise(np.concatenate([data.x_train, data.x_about])).astype(np.float32)
    test_distances = nearest_distances(reg.standardise(data.x_test), reg.domain_inputs)
    reg.info = ModelFile.model_validate(
        {
            "format": MLP_FORMAT,
            "model": model,
            "dataset": cfg.dataset,
            "scene": source.scene,
            "descriptor": cfg.descriptor,
            "controller": "neural",
            "settings": cfg.model_dump(mode="json"),
            "descriptor_settings": data.reference["descriptor_settings"],
            "source": data.reference["source"],
            "scene_settings": data.reference.get("scene_settings"),
            "camera": data.reference["camera"],
            "cameras": list(cfg.cameras),
            "input_columns": list(data.columns),
            "networks": len(reg.networks),
            "architecture": {"hidden": list(cfg.hidden), "activation": cfg.activation, "outputs": 6},
            "rotation_center_mm": data.reference["rotation_center_mm"],
            "ranges": data.ranges(source),
            "reference": {c: data.reference["cameras"][c] for c in cfg.cameras},
            "members": [
                {"seed": seed, "best_epoch": f.best_epoch, "reference_bias": [round(float(b), 9) for b in bias]}
                for seed, f, bias in zip(seeds, fits, about["biases"])
            ],
            "reference_captures": about["captures"],
            "spread_captures": about["spread_captures"],
            "spread_q99": about["spread_q99"],
            "domain": {
                "train_inputs": len(data.x_train),
                "reference_captures": len(data.x_about),
                "nearest_distance_q99": round(float(np.quantile(test_distances, 0.99)), 6),
            },
        }
    )
    pred_test, pred_train = reg.predict(data.x_test), reg.predict(data.x_train)
    out_std = reg.networks[0].output_std
    n_val = int(round(cfg.validation_fraction * len(data.x_train)))
    test_rms = {k: round(v, 6) for k, v in rms_per_axis(pred_test, data.y_test).items()}
    metrics = {
        "model": model,
        "test_rms": test_rms,
        "train_rms": {k: round(v, 6) for k, v in rms_per_axis(pred_train, data.y_train).items()},
        "test_rms_normalised": round(float(np.sqrt(np.mean(((pred_test - data.y_test) / out_std) ** 2))), 6),
        "networks": [
            {
                "seed": seed,
                "best_epoch": f.best_epoch,
                "test_rms": {k: round(v, 6) for k, v in rms_per_axis(n.predict(data.x_test), data.y_test).items()},
            }
            for seed, f, n in zip(seeds, fits, reg.networks)
        ],
        "samples": {
            "fit": len(data.x_train) - n_val,
            "validation": n_val,
            "test": len(data.x_test),
            "reference_captures": len(data.x_about),
            "unusable": int(data.table.filter(pl.col("error").is_not_null()).height),
        },
    }
    # Everything is computed: only now is anything written.
    # the first network's learning curve (the others' best epochs and test RMS are in the metrics)
    curve = pl.DataFrame(fits[0].curve).with_columns(pl.col("epoch").cast(pl.Int64))
    reg.save(paths.model_prefix(model), out)
    out.write_json(paths.train_metrics(model), metrics)
    # the test split's pose error, under the names the trials' summaries use (one narrow table)
    out.write_json(
        paths.train_summary(model),
        {
            "T_rms_mm": round(float(np.sqrt(sum(test_rms[a] ** 2 for a in ("tx", "ty", "tz")))), 6),
            "R_rms_deg": round(float(np.sqrt(sum(test_rms[a] ** 2 for a in ("rx", "ry", "rz")))), 6),
        },
    )
    out.write_text(paths.learning_curve(model), curve.write_csv(float_precision=6))
    return metrics


@dataclass
class _TrainingData:
    """A model's feature table as the networks see it: offsets from the reference, and labels."""

    table: pl.DataFrame
    reference: dict[str, Any]
    reference_images: dict[str, np.ndarray]
    columns: list[str]
    x_train: np.ndarray
    y_train: np.ndarray
    x_test: np.ndarray
    y_test: np.ndarray
    x_about: np.ndarray  # the captures about the reference, and their labels
    y_about: np.ndarray
    dataset: str
    about_samples: np.ndarray  # the captures' sample numbers (1, 2 a mirrored pair, 3, 4 the next, …)

    @staticmethod
    def of(model: str, cfg: NeuralModelConfig, source: DatasetConfig | ImportConfig) -> _TrainingData:
        """The table of ``cfg.descriptor`` that featurize wrote for ``cfg.dataset``, and its
        reference JSON: the descriptor's columns and settings come from there, not from params
        (featurize computed them; evaluate checks them against params)."""
        table_path = paths.features(cfg.dataset, cfg.descriptor)
        table = read_features(table_path, *expected_splits(source, cfg.dataset, table_path))
        ref_path = paths.feature_reference(cfg.dataset, cfg.descriptor)
        reference = read_reference(ref_path, cfg.dataset)
        if not isinstance(reference, dict) or not isinstance(reference.get("columns"), list):
            raise PipelineError(f"{ref_path}: no descriptor columns (run featurize again)")
        missing = [c for c in cfg.cameras if c not in reference["cameras"]]
        if missing:
            raise PipelineError(f"models.{model}.cameras: {missing} not in the recording of dataset {cfg.dataset!r}")
        images: dict[str, np.ndarray] = {}
        for cam in cfg.cameras:
            png = paths.features_dir(cfg.dataset) / f"reference_{cam}.png"
            images[cam] = read_reference_image(png, reference["camera"], cfg.dataset)
        columns = feature_columns(reference["columns"], cfg.cameras)
        x_train, y_train, _ = network_arrays(table, columns, "train", cfg.train_samples, table_path)
        x_test, y_test, _ = network_arrays(table, columns, "test", cfg.test_samples, table_path)
        x_about, y_about, about_samples = network_arrays(table, columns, "reference_repeat", None, table_path)
        if len(x_train) < 10 or len(x_test) < 1:
            raise PipelineError(f"{table_path}: too few usable samples ({len(x_train)} train, {len(x_test)} test)")
        return _TrainingData(
            table,
            reference,
            images,
            columns,
            x_train,
            y_train,
            x_test,
            y_test,
            x_about,
            y_about,
            cfg.dataset,
            np.asarray(about_samples),
        )

    def ranges(self, source: DatasetConfig | ImportConfig) -> dict[str, float]:
        """The pose ranges the trials' start poses scale: the dataset's, or for an import the
        range its training labels cover."""
        if isinstance(source, ImportConfig):
            return {
                "translation_mm": round(float(np.abs(self.y_train[:, :3]).max()), 6),
                "rotation_deg": round(float(np.abs(self.y_train[:, 3:]).max()), 6),
            }
        return {"translation_mm": source.translation_mm, "rotation_deg": source.rotation_deg}


def expected_splits(source: DatasetConfig | ImportConfig, dataset: str, table_path: Path) -> tuple[dict[str, int], str]:
    """The rows of each split the feature table of ``dataset`` (configured by ``source``) has,
    and the params key that says so.

    A simulated dataset's counts are its params' (one reference, ``reference_repeats``,
    ``train``, ``test``). An import's depend on its recording; only the split between train and
    test is its params' (``test_fraction`` of the pairs besides the reference).
    """
    if isinstance(source, DatasetConfig):
        counts = {
            "reference": 1,
            "reference_repeat": source.reference_repeats,
            "train": source.train,
            "test": source.test,
        }
        return counts, f"datasets.{dataset}"
    try:
        table = pl.read_parquet(table_path, columns=["split"])
    except Exception:
        return {}, f"imports.{dataset}"  # read_features names what is wrong with the file
    others = int((table["split"] != "reference").sum())
    n_test = int(round(source.test_fraction * others))
    return {"reference": 1, "train": others - n_test, "test": n_test}, f"imports.{dataset}.test_fraction"


def _train_one(cfg: NeuralModelConfig, seed: int, data: _TrainingData, progress: bool, label: str):
    from pipeline.training import train_network

    return train_network(
        cfg,
        seed,
        data.x_train,
        data.y_train,
        data.x_test,
        data.y_test,
        progress=progress,
        label=label,
        x_extra=data.x_about,
        y_extra=data.y_about,
        extra_weight=cfg.reference_weight,
    )


def _train_networks(
    cfg: NeuralModelConfig, seeds: list[int], data: _TrainingData, workers: int, progress: bool, label: str
) -> list:
    """One network a seed, in worker processes when there are several (the same weights either way)."""
    if workers <= 1 or len(seeds) == 1:
        return [_train_one(cfg, seed, data, progress, f"{label} #{k}") for k, seed in enumerate(seeds)]
    with process_pool(min(workers, len(seeds)), ["pipeline.training"]) as pool:
        return list(
            pool.map(
                _train_one, [cfg] * len(seeds), seeds, [data] * len(seeds), [False] * len(seeds), [label] * len(seeds)
            )
        )


def held_out_pairs(samples: np.ndarray, every: int = 4) -> np.ndarray:
    """Which captures about the reference (``samples``: their sample numbers, the mirrored pair
    ``d, −d`` being samples ``2k + 1, 2k + 2``) belong to every ``every``-th pair: a bool mask."""
    return (np.asarray(samples, dtype=np.int64) - 1) // 2 % every == every - 1


def error_at_reference(errors: np.ndarray, displacements: np.ndarray) -> np.ndarray:
    """Each network's error at zero displacement (K, 6), from its errors ``(K, N, 6)`` at the
    captures about the reference, displaced by ``displacements (N, 6)`` (mm, deg).

    The intercept of a least-squares quadratic in the displacement (1, the 6 axes and their 21
    products). The errors' plain mean also holds the curvature of the network's answer over
    the captures' jitter (½ Q : Σ, which mirrored pairs do not cancel), and subtracting that
    moves the servo's fixed point off the reference by about as much. Captures that all sit at
    the reference (no jitter) give the mean.
    """
    k, n, _ = errors.shape
    scale = np.abs(displacements).max(axis=0)
    u = displacements / np.where(scale > 0, scale, 1.0)  # for conditioning: the intercept does not change
    i, j = np.triu_indices(u.shape[1])
    design = np.hstack([np.ones((n, 1)), u, u[:, i] * u[:, j]])
    coef = np.linalg.lstsq(design, errors.transpose(1, 0, 2).reshape(n, -1), rcond=None)[0]
    return coef[0].reshape(k, -1)


def _about_reference(
    reg: PoseRegressor, data: _TrainingData, spread_rows: np.ndarray | None = None, bias: str = "mean"
) -> dict[str, Any]:
    """Each network's error at the reference from the captures about it (what the servo
    subtracts to settle at the reference: their ``mean`` error or the ``intercept`` of
    :func:`error_at_reference`), and the 99th percentile of the networks' disagreement there
    (over ``spread_rows`` of them when given: the captures the networks were not fitted on).

    Without captures, the output for the reference itself (zero offsets): a network's error at
    one capture, which carries that capture's own noise. With ``reference_weight`` the captures
    were fitted too, so this is their fit's residual mean.
    """
    if not len(data.x_about):
        return {
            "biases": reg.predict_members(np.zeros(reg.n_inputs)),
            "captures": 0,
            "spread_captures": 0,
            "spread_q99": None,
        }
    errors = reg.predict_members(data.x_about) - data.y_about[None]  # (K, N, 6)
    biases = errors.mean(axis=1) if bias == "mean" else error_at_reference(errors, data.y_about)
    rows = np.ones(len(data.x_about), dtype=bool) if spread_rows is None else np.asarray(spread_rows, dtype=bool)
    spread = None
    if len(reg.networks) > 1 and rows.any():
        corrected = errors[:, rows] - biases[:, None, :]
        spread = [round(float(v), 9) for v in np.quantile(corrected.std(axis=0, ddof=1), 0.99, axis=0)]
    return {"biases": biases, "captures": len(data.x_about), "spread_captures": int(rows.sum()), "spread_q99": spread}
