"""``neural``: the paper's positioner — descriptor offsets from the reference through a trained MLP.

The estimate is the network's displacement ``p̂`` (mm, deg) for the current image's offsets
``descriptor(current) − descriptor(reference)``, per camera, in the model's input order; the
loop then commands the move toward ``(1 − gain)·p̂`` (section 2.3). With
``subtract_reference`` the network's output at zero offsets (the reference itself) is
subtracted, so that the loop's fixed point is where the descriptors equal the reference's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Annotated, Any, Literal

import numpy as np
import polars as pl
from pydantic import Field, model_validator

from pipeline import paths
from pipeline.controllers.interface import CONTROLLERS, Command, Measurement
from pipeline.dataset import feature_columns, network_arrays, read_features, read_reference, read_reference_image
from pipeline.descriptors import Descriptor, checked_values, checked_values_of, settings_key
from pipeline.errors import DescriptorError, PipelineError, TrainingError
from pipeline.io import Outputs
from pipeline.marks import Mark
from pipeline.model import PoseRegressor, nearest_distances
from pipeline.parallel import process_pool
from pipeline.provenance import differences
from pipeline.robots import StereoFrame
from pipeline.settings import MAX_SEED, Section

CameraName = Literal["left", "right"]


class NeuralModelConfig(Section):
    """``models.<name>`` of the paper's controller: one MLP, its training data, architecture and optimiser."""

    controller: Literal["neural"] = "neural"  # the paper's; or ibvs, pbvs, photometric (pipeline/controllers)
    dataset: str
    descriptor: str
    cameras: list[CameraName] = Field(default_factory=lambda: ["left"], min_length=1, max_length=2)
    hidden: list[Annotated[int, Field(ge=1, le=4096)]] = Field(default_factory=lambda: [30], max_length=16)
    activation: Literal["tanh", "relu", "sigmoid", "sine"] = "tanh"
    # quickprop: the paper's optimiser (section 4.6; pipeline/optim.py), full batch like lbfgs;
    # learning_rate is its gradient-descent ε, max_growth_factor its μ. lbfgsb: scipy's L-BFGS-B
    # on the same loss in float64 numpy (pipeline/lbfgsb.py), several times faster than lbfgs.
    optimizer: Literal["adam", "lbfgs", "lbfgsb", "sgd", "quickprop"] = "adam"
    learning_rate: float = Field(3e-3, gt=0, le=10)
    max_growth_factor: float = Field(1.75, gt=1, le=10)  # Quickprop's μ (Fahlman 1988); others ignore it
    epochs: int = Field(2000, ge=1, le=1_000_000)
    batch_size: int = Field(64, ge=1, le=1_000_000)
    weight_decay: float = Field(0.0, ge=0, le=10)
    validation_fraction: float = Field(0.1, ge=0, lt=1)
    train_samples: int | None = Field(None, ge=1, le=1_000_000)
    test_samples: int | None = Field(None, ge=1, le=1_000_000)
    seed: int = Field(0, ge=0, le=MAX_SEED)
    # networks trained from seeds seed, seed + 1, …: the estimate is their mean (an ensemble),
    # their disagreement the servo's own uncertainty
    networks: int = Field(3, ge=1, le=64)
    # the dataset's captures about the reference join the fitted samples, together weighing this
    # many times the training split (0: the paper's training set alone): the networks are then
    # fitted most closely where every trial ends (docs/ablations.md)
    reference_weight: float = Field(0.0, ge=0, le=100)
    # what each network's error at the reference (subtracted by the servo) is taken as, from the
    # captures about the reference: their mean error, or the intercept of a least-squares
    # quadratic in their displacement, which leaves out the curvature of the network's answer
    # over the captures' jitter (see error_at_reference)
    reference_bias: Literal["mean", "intercept"] = "mean"

    @model_validator(mode="after")
    def _unique_cameras(self) -> "NeuralModelConfig":
        if len(set(self.cameras)) != len(self.cameras):
            raise ValueError(f"cameras lists a camera twice: {self.cameras}")
        return self


@CONTROLLERS.register("neural", settings=NeuralModelConfig)
@dataclass
class NeuralPositioner:
    """A trained regressor with its descriptor and reference: frame → displacement estimate."""

    regressor: PoseRegressor
    descriptor: Descriptor
    cameras: tuple[str, ...]
    reference_states: dict[str, dict[str, Any]]
    reference_values: dict[str, np.ndarray]
    source: str = "image"  # or "projection": the simulator's exact keypoint projections
    stage: str = "coarse"
    subtract_reference: bool = False
    image_error_name: str = "image_error_px"
    _biases: np.ndarray | None = field(default=None, repr=False)
    # What every measure needs, arranged once: the reference states and values in camera order.
    _states: list[dict[str, Any]] = field(init=False, repr=False)
    _reference_rows: np.ndarray = field(init=False, repr=False)  # (cameras, D)

    def __post_init__(self) -> None:
        self._states = [self.reference_states[c] for c in self.cameras]
        self._reference_rows = np.stack([np.asarray(self.reference_values[c], dtype=np.float64) for c in self.cameras])

    @staticmethod
    def from_regressor(
        regressor: PoseRegressor, descriptor: Descriptor, stage: str = "coarse", subtract_reference: bool = False
    ) -> "NeuralPositioner":
        info = regressor.info
        ref = info["reference"]
        cams = tuple(info["cameras"])
        return NeuralPositioner(
            regressor=regressor,
            descriptor=descriptor,
            cameras=cams,
            reference_states={c: ref[c]["state"] for c in cams},
            reference_values={c: np.asarray(ref[c]["values"], dtype=np.float64) for c in cams},
            source=info.get("source", "image"),
            stage=stage,
            subtract_reference=subtract_reference,
        )

    def measure(self, frame: StereoFrame) -> Measurement:
        if self.source == "projection":
            for cam in self.cameras:
                if cam not in frame.keypoints_px:
                    raise DescriptorError(f"camera {cam}: no exact projections in this frame")
            values = np.stack(
                [
                    checked_values(self.descriptor, self.descriptor.compute_from_points(frame.keypoints_px[cam], state))
                    for cam, state in zip(self.cameras, self._states)
                ]
            )
        else:  # every camera's image in one call: moments computes them in one pass
            values = checked_values_of(self.descriptor, [frame.images[c] for c in self.cameras], self._states)
        offsets = (values - self._reference_rows).reshape(-1)  # the cameras' offsets, concatenated
        total = float(np.add.reduce(offsets))  # .mean()'s sum; not finite if an offset is not
        if not math.isfinite(total) and not np.isfinite(offsets).all():
            raise DescriptorError("descriptor offsets are not finite")
        errors = [self.descriptor.image_error_px(v, r) for v, r in zip(values, self._reference_rows)]
        # sum / len is np.mean's arithmetic for one or two cameras, total / size is .mean()'s
        return Measurement(
            feature_error=offsets,
            image_error=sum(errors) / len(errors),
            image_error_unit="px",
            mean_offset=total / offsets.size,
            details={"values": dict(zip(self.cameras, values))},
        )

    @property
    def ensemble_size(self) -> int:
        """How many networks the estimate is the mean of."""
        return len(self.regressor.networks)

    def estimates(self, offsets: np.ndarray) -> np.ndarray:
        """Every network's displacement estimate (K, 6) (mm, deg) for inputs ``offsets (D,)``.

        With ``subtract_reference`` each network's mean error about the reference (stored by
        train) is subtracted, so the loop's fixed point is the reference pose itself.
        """
        each = self.regressor.predict_members(offsets)
        if self.subtract_reference:
            if self._biases is None:
                self._biases = self.regressor.reference_biases()
            each = each - self._biases
        return each

    def estimate(self, offsets: np.ndarray) -> np.ndarray:
        """The displacement estimate (mm, deg): the networks' mean."""
        return self.estimates(offsets).mean(axis=0)

    def command(self, measurement: Measurement) -> Command:
        each = self.estimates(measurement.feature_error)
        k = len(each)
        # each.mean(axis=0) and, below, .std(axis=0, ddof=1): numpy's own arithmetic, the same
        # bits, without their Python wrappers (a tenth of the move's budget)
        estimate = np.add.reduce(each, axis=0) / k
        spread = None
        if k > 1:
            # the disagreement train measured (spread_q99) is of the bias-corrected networks:
            # compare like with like whether or not the bias is subtracted from the estimate
            if self.subtract_reference:
                d = each - estimate
            else:
                if self._biases is None:
                    self._biases = self.regressor.reference_biases()
                centred = each - self._biases
                d = centred - np.add.reduce(centred, axis=0) / k
            np.multiply(d, d, out=d)
            spread = np.sqrt(np.add.reduce(d, axis=0) / (k - 1))
        return Command("displacement", estimate, spread)

    def spread_q99(self, command: Command) -> float | None:
        """The networks' disagreement, per axis over its 99th percentile about the reference, at
        its worst axis (None for one network)."""
        q99 = self.regressor.info.get("spread_q99")
        if command.spread is None or not q99:
            return None
        return float(np.max(command.spread / np.maximum(np.asarray(q99, dtype=np.float64), 1e-12)))

    def input_distance_q99(self, measurement: Measurement) -> float | None:
        return self.regressor.input_distance_q99(measurement.feature_error)

    def residual_q99(self, measurement: Measurement) -> None:
        return None  # the domain and spread checks say where the networks' fixed point can be trusted

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return self.descriptor.marks(self.reference_values[camera], reference=True)

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        return self.descriptor.marks(measurement.details["values"][camera], reference=False)

    @classmethod
    def fit(
        cls,
        model: str,
        cfg: NeuralModelConfig,
        params: Any,
        out: Outputs,
        progress: bool = True,
        workers: int | None = None,
    ) -> dict:
        """Train ``cfg.networks`` networks on the dataset's descriptor table (a process each) and
        stage the model files, the metrics and the learning curve in ``out``."""
        from pipeline.training import rms_per_axis  # torch: only where a network is trained

        data = _TrainingData.of(model, cfg, params)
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
        ds = params.source(cfg.dataset)
        reg.info = {
            "model": model,
            "dataset": cfg.dataset,
            "scene": ds.scene,
            "descriptor": cfg.descriptor,
            "controller": "neural",
            "settings": cfg.model_dump(mode="json"),
            "descriptor_settings": data.reference["descriptor_settings"],
            "source": data.reference["source"],
            "scene_settings": data.reference.get("scene_settings"),
            "camera": data.reference["camera"],
            "cameras": list(cfg.cameras),
            "architecture": {"hidden": list(cfg.hidden), "activation": cfg.activation, "outputs": 6},
            "rotation_center_mm": data.reference["rotation_center_mm"],
            "ranges": data.ranges(params),
            "reference": {c: data.reference["cameras"][c] for c in cfg.cameras},
            "members": [
                {"seed": seed, "best_epoch": f.best_epoch, "reference_bias": [round(float(b), 9) for b in bias]}
                for seed, f, bias in zip(seeds, fits, about["biases"])
            ],
            "reference_captures": about["captures"],
            "spread_captures": about["spread_captures"],
            "spread_q99": about["spread_q99"],
        }
        reg.reference_images = data.reference_images
        # The domain the networks were fitted on, for the servo's check that a settled trial is
        # not a false fixed point of their extrapolation (servo.max_input_distance_q99): the
        # training inputs and the captures about the reference (where every trial should end,
        # inside the domain by definition).
        reg.domain_inputs = reg.standardise(np.concatenate([data.x_train, data.x_about])).astype(np.float32)
        test_distances = nearest_distances(reg.standardise(data.x_test), reg.domain_inputs)
        reg.info["domain"] = {
            "train_inputs": len(data.x_train),
            "reference_captures": len(data.x_about),
            "nearest_distance_q99": round(float(np.quantile(test_distances, 0.99)), 6),
        }
        pred_test, pred_train = reg.predict(data.x_test), reg.predict(data.x_train)
        out_std = reg.networks[0].output_std
        n_val = int(round(cfg.validation_fraction * len(data.x_train)))
        metrics = {
            "model": model,
            "test_rms": {k: round(v, 6) for k, v in rms_per_axis(pred_test, data.y_test).items()},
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
                "T_rms_mm": round(float(np.sqrt(sum(metrics["test_rms"][a] ** 2 for a in ("tx", "ty", "tz")))), 6),
                "R_rms_deg": round(float(np.sqrt(sum(metrics["test_rms"][a] ** 2 for a in ("rx", "ry", "rz")))), 6),
            },
        )
        out.write_text(paths.learning_curve(model), curve.write_csv(float_precision=6))
        return metrics

    @classmethod
    def from_model(
        cls, regressor: PoseRegressor, descriptor: Descriptor, stage: str, subtract_reference: bool
    ) -> "NeuralPositioner":
        return cls.from_regressor(regressor, descriptor, stage, subtract_reference)


# --------------------------------------------------------------------------- training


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
    def of(model: str, cfg: NeuralModelConfig, params: Any) -> "_TrainingData":
        table_path = paths.features(cfg.dataset, cfg.descriptor)
        table = read_features(table_path, *expected_splits(params, cfg.dataset, table_path))
        ref_path = paths.feature_reference(cfg.dataset, cfg.descriptor)
        reference = read_reference(ref_path, cfg.dataset)
        missing = [c for c in cfg.cameras if c not in reference["cameras"]]
        if missing:
            raise PipelineError(f"models.{model}.cameras: {missing} not in the recording of dataset {cfg.dataset!r}")
        key = settings_key(cfg.descriptor)
        desc = params.descriptor(cfg.descriptor)
        stale = differences(
            reference.get("descriptor_settings", {}).get("values"),
            desc.settings.model_dump(mode="json"),
            f"descriptors.{key}",
        )
        if stale:
            raise PipelineError(
                f"{ref_path}: the features were computed with other settings: "
                f"{stale[0].replace('in the model', 'in the features')}; run featurize "
                f"(dvc repro featurize@{cfg.dataset})"
            )
        images = {}
        for cam in cfg.cameras:
            png = paths.features_dir(cfg.dataset) / f"reference_{cam}.png"
            images[cam] = read_reference_image(png, reference["camera"], cfg.dataset)
        columns = feature_columns(desc.columns, cfg.cameras)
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

    def ranges(self, params: Any) -> dict[str, float]:
        """The pose ranges the trials' start poses scale: the dataset's, or for an import the
        range its training labels cover."""
        if self.dataset in params.imports:
            return {
                "translation_mm": round(float(np.abs(self.y_train[:, :3]).max()), 6),
                "rotation_deg": round(float(np.abs(self.y_train[:, 3:]).max()), 6),
            }
        ds = params.datasets[self.dataset]
        return {"translation_mm": ds.translation_mm, "rotation_deg": ds.rotation_deg}


def expected_splits(params: Any, dataset: str, table_path: Any) -> tuple[dict[str, int], str]:
    """The rows of each split a dataset's feature table has, and the params key that says so.

    A simulated dataset's counts are its params' (one reference, ``reference_repeats``,
    ``train``, ``test``). An import's depend on its recording; only the split between train and
    test is its params' (``test_fraction`` of the pairs besides the reference).
    """
    if dataset in params.datasets:
        ds = params.datasets[dataset]
        counts = {"reference": 1, "reference_repeat": ds.reference_repeats, "train": ds.train, "test": ds.test}
        return counts, f"datasets.{dataset}"
    cfg = params.imports[dataset]
    try:
        table = pl.read_parquet(table_path, columns=["split"])
    except Exception:
        return {}, f"imports.{dataset}"  # read_features names what is wrong with the file
    others = int((table["split"] != "reference").sum())
    n_test = int(round(cfg.test_fraction * others))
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
