"""train: fit one MLP from descriptor offsets to displacements (``models.<model>``).

Writes ``data/models/<model>.{safetensors,json}``, the test RMS per axis to
``data/metrics/train/<model>.json`` and the learning curve to ``data/plots/train/<model>.csv``.
"""

from __future__ import annotations

import json

import cv2
import numpy as np
import polars as pl

from pipeline import paths
from pipeline.config import ImportConfig, Params
from pipeline.dataset import feature_columns, network_arrays, read_features
from pipeline.descriptors import settings_key
from pipeline.errors import PipelineError
from pipeline.io import outputs
from pipeline.model import nearest_distances
from pipeline.provenance import differences
from pipeline.training import rms_per_axis, train_regressor


def train(params: Params, model: str, progress: bool = True) -> dict:
    cfg = params.model(model)
    ds = params.source(cfg.dataset)
    table_path = paths.features(cfg.dataset, cfg.descriptor)
    table = read_features(table_path)
    ref_path = paths.feature_reference(cfg.dataset, cfg.descriptor)
    try:
        reference = json.loads(ref_path.read_text())
    except FileNotFoundError:
        raise PipelineError(f"{ref_path}: reference state not found (run featurize first)") from None
    except ValueError as err:
        raise PipelineError(f"{ref_path}: not valid JSON ({err})") from None
    missing = [c for c in cfg.cameras if c not in reference["cameras"]]
    if missing:
        raise PipelineError(f"models.{model}.cameras: {missing} not in the recording of dataset {cfg.dataset!r}")
    key = settings_key(cfg.descriptor)
    desc = params.descriptor(cfg.descriptor)
    stale = differences(reference.get("descriptor_settings", {}).get("values"), desc.settings.model_dump(mode="json"),
                        f"descriptors.{key}")
    if stale:
        raise PipelineError(f"{ref_path}: the features were computed with other settings: "
                            f"{stale[0].replace('in the model', 'in the features')}; run featurize "
                            f"(dvc repro featurize@{cfg.dataset})")
    columns = feature_columns(desc.columns, cfg.cameras)
    x_train, y_train, _ = network_arrays(table, columns, "train", cfg.train_samples, table_path)
    x_test, y_test, _ = network_arrays(table, columns, "test", cfg.test_samples, table_path)
    if len(x_train) < 10 or len(x_test) < 1:
        raise PipelineError(f"{table_path}: too few usable samples ({len(x_train)} train, {len(x_test)} test)")

    if isinstance(ds, ImportConfig):
        # An imported dataset's pose range is what the recording covers (evaluate draws its
        # initial poses within ratio × this range).
        ranges = {"translation_mm": round(float(np.abs(y_train[:, :3]).max()), 6),
                  "rotation_deg": round(float(np.abs(y_train[:, 3:]).max()), 6)}
    else:
        ranges = {"translation_mm": ds.translation_mm, "rotation_deg": ds.rotation_deg}

    result = train_regressor(cfg, x_train, y_train, x_test, y_test, columns, progress=progress,
                             label=f"train {model}")
    reg = result.regressor
    reg.info = {
        "model": model,
        "dataset": cfg.dataset,
        "scene": ds.scene,
        "descriptor": cfg.descriptor,
        "descriptor_settings": reference["descriptor_settings"],
        "source": reference["source"],
        "scene_settings": reference.get("scene_settings"),
        "camera": reference["camera"],
        "cameras": list(cfg.cameras),
        "architecture": {"hidden": list(cfg.hidden), "activation": cfg.activation, "outputs": 6},
        "rotation_center_mm": reference["rotation_center_mm"],
        "ranges": ranges,
        "reference": {c: reference["cameras"][c] for c in cfg.cameras},
        "best_epoch": result.best_epoch,
    }
    for cam in cfg.cameras:
        png = paths.features_dir(cfg.dataset) / f"reference_{cam}.png"
        img = cv2.imread(str(png), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise PipelineError(f"{png}: reference image not found (run featurize first)")
        reg.reference_images[cam] = img

    # The domain the network was fitted on, for the servo's check that a settled trial is not
    # a false fixed point of the network's extrapolation (servo.max_input_distance_q99).
    reg.domain_inputs = reg.standardise(x_train).astype(np.float32)
    test_distances = nearest_distances(reg.standardise(x_test), reg.domain_inputs)
    reg.info["domain"] = {"train_inputs": len(x_train),
                          "nearest_distance_q99": round(float(np.quantile(test_distances, 0.99)), 6)}
    pred_test, pred_train = reg.predict(x_test), reg.predict(x_train)
    n_val = int(round(cfg.validation_fraction * len(x_train)))
    metrics = {
        "model": model,
        "test_rms": {k: round(v, 6) for k, v in rms_per_axis(pred_test, y_test).items()},
        "train_rms": {k: round(v, 6) for k, v in rms_per_axis(pred_train, y_train).items()},
        "test_rms_normalised": round(float(np.sqrt(np.mean(((pred_test - y_test) / reg.output_std) ** 2))), 6),
        "best_epoch": result.best_epoch,
        "samples": {"fit": len(x_train) - n_val, "validation": n_val, "test": len(x_test),
                    "unusable": int(table.filter(pl.col("error").is_not_null()).height)},
    }
    # Everything is computed: only now is anything written.
    curve = pl.DataFrame(result.curve).with_columns(pl.col("epoch").cast(pl.Int64)).write_csv(float_precision=6)
    with outputs() as out:
        reg.save(paths.model_prefix(model), out)
        out.write_json(paths.train_metrics(model), metrics)
        out.write_text(paths.learning_curve(model), curve)
    return metrics
