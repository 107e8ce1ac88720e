"""The pose regressor: MLPs from descriptor offsets to the 6-dof displacement.

A regressor is an ensemble of K ≥ 1 networks of one architecture, trained on the same data
from different seeds (:class:`Network`): its estimate is their mean, their disagreement its
own uncertainty. A saved model is two files, neither of them a pickle:

- ``<name>.safetensors``: each network's weights and input/output normalisation
  (``member<k>.…``), the standardised training inputs (the extrapolation check's domain) and
  the reference images (uint8) the model was trained against;
- ``<name>.json``: the architecture, the exact input columns, the members (seed, best epoch,
  mean error about the reference), the descriptor and its settings and reference state, the
  scene and camera it was recorded with, the dataset's pose ranges and rotation centre: a
  :class:`~pipeline.model_file.ModelFile` of format ``pipeline-mlp/2``.

So a model file is everything a servo needs on a live robot besides the descriptor code.
:class:`NeuralModelConfig` is the ``models.<name>`` params section a network is made from.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import scipy.special
from pydantic import Field, model_validator
from safetensors.numpy import load_file, save

from pipeline.errors import ModelError
from pipeline.files import control_flow
from pipeline.io import Outputs
from pipeline.model_file import MLP_FORMAT, CameraName, ModelFile, left_camera_only, read_model_file
from pipeline.settings import MAX_SEED, Section


class NeuralModelConfig(Section):
    """``models.<name>`` of the paper's controller: one MLP, its training data, architecture and optimiser."""

    controller: Literal["neural"] = "neural"  # the paper's; or ibvs, pbvs, photometric (pipeline/controllers)
    dataset: str
    descriptor: str
    cameras: list[CameraName] = Field(default_factory=left_camera_only, min_length=1, max_length=2)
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
    def _unique_cameras(self) -> NeuralModelConfig:
        if len(set(self.cameras)) != len(self.cameras):
            raise ValueError(f"cameras lists a camera twice: {self.cameras}")
        return self


MAX_TENSOR_VALUE = 1e30  # no trained weight or normalisation comes near; products of two stay finite


def check_finite(tensors: dict[str, np.ndarray], path: Path) -> None:
    """Every float tensor of a model file is finite and below ``MAX_TENSOR_VALUE`` (a NaN weight
    turns every estimate into NaN; a huge one overflows the forward pass), every normalisation
    std positive."""
    for key, a in tensors.items():
        if a.dtype.kind != "f":
            continue
        if not np.all(np.isfinite(a)):
            raise ModelError(f"{path}: {key} has non-finite values; retrain the model")
        if a.size and np.abs(a).max() > MAX_TENSOR_VALUE:
            raise ModelError(f"{path}: {key} has values beyond {MAX_TENSOR_VALUE:g}; retrain the model")
        if key.endswith("_std") and np.any(a <= 0):
            raise ModelError(f"{path}: {key} is not positive everywhere; retrain the model")


# The hidden layers' activations (the output layer is linear), in numpy: the servo's forward
# pass needs no torch, which is the training library only (pipeline/training.py).
ACTIVATIONS: dict[str, Any] = {
    "tanh": np.tanh,
    "relu": lambda z: np.maximum(z, 0.0),
    "sigmoid": scipy.special.expit,
    "sine": np.sin,
}


@dataclass
class Network:
    """One MLP with its normalisation: ``predict(offsets (N, D)) → displacements (N, 6)``.

    ``weights``: the layers as trained, ``[(weight (out, in), bias (out,)), …]`` (float32),
    each but the last followed by ``activation``.
    """

    weights: list[tuple[np.ndarray, np.ndarray]]
    activation: str
    input_mean: np.ndarray
    input_std: np.ndarray
    output_mean: np.ndarray
    output_std: np.ndarray

    def __post_init__(self) -> None:
        if self.activation not in ACTIVATIONS:
            raise ModelError(f"unknown activation {self.activation!r} (known: {', '.join(ACTIVATIONS)})")
        # The forward pass in float64, with the input and output normalisation folded into the
        # first and last layers: the servo asks for one estimate at a time, where a deep-learning
        # library's per-call overhead (~25 µs) is ten times the arithmetic.
        act = ACTIVATIONS[self.activation]
        layers = [
            (np.asarray(w, dtype=np.float64).T.copy(), np.asarray(b, dtype=np.float64), act) for w, b in self.weights
        ]
        layers[-1] = (*layers[-1][:2], None)
        in_mean, in_std, out_mean, out_std = (
            np.asarray(a, dtype=np.float64).reshape(-1)
            for a in (self.input_mean, self.input_std, self.output_mean, self.output_std)
        )
        w, b, f = layers[0]  # x ↦ ((x - mean) / std) @ w + b
        layers[0] = (w / in_std[:, None], b - (in_mean / in_std) @ w, f)
        w, b, f = layers[-1]  # ↦ (z @ w + b) * std + mean
        layers[-1] = (w * out_std, b * out_std + out_mean, f)
        self._layers = layers

    def predict(self, offsets: np.ndarray) -> np.ndarray:
        z = np.asarray(offsets, dtype=np.float64)
        for weight, bias, activation in self._layers:
            z = z @ weight
            z += bias
            if activation is not None:
                z = activation(z)
        return z

    def standardise(self, offsets: np.ndarray) -> np.ndarray:
        """Network inputs ``(N, D)`` or ``(D,)`` as the network sees them (zero mean, unit std)."""
        return (np.asarray(offsets, dtype=np.float64) - self.input_mean) / self.input_std

    def tensors(self, prefix: str) -> dict[str, np.ndarray]:
        out: dict[str, np.ndarray] = {}
        for j, (w, b) in enumerate(self.weights):  # named as torch names an nn.Sequential's layers
            out[f"{prefix}network.{2 * j}.weight"] = np.ascontiguousarray(w, dtype=np.float32)
            out[f"{prefix}network.{2 * j}.bias"] = np.ascontiguousarray(b, dtype=np.float32)
        for k in ("input_mean", "input_std", "output_mean", "output_std"):  # float64: the loaded model is this one
            out[f"{prefix}norm.{k}"] = np.ascontiguousarray(getattr(self, k), dtype=np.float64)
        return out

    @staticmethod
    def from_tensors(tensors: dict[str, np.ndarray], prefix: str, widths: list[int], activation: str) -> Network:
        weights = [
            (tensors[f"{prefix}network.{2 * j}.weight"], tensors[f"{prefix}network.{2 * j}.bias"])
            for j in range(len(widths) - 1)
        ]
        for j, (w, b) in enumerate(weights):
            if w.shape != (widths[j + 1], widths[j]) or b.shape != (widths[j + 1],):
                raise ValueError(f"{prefix}layer {j} is {w.shape}, the architecture says {(widths[j + 1], widths[j])}")
        norm = {
            k: tensors[f"{prefix}norm.{k}"].astype(np.float64)
            for k in ("input_mean", "input_std", "output_mean", "output_std")
        }
        if norm["input_mean"].shape != (widths[0],):
            raise ValueError(f"{prefix}normalisation has {norm['input_mean'].shape[0]} inputs, the columns {widths[0]}")
        return Network(weights, activation, **norm)


@dataclass
class PoseRegressor:
    """An ensemble of networks: ``predict(offsets (N, D)) → displacements (N, 6)``, their mean.

    ``info`` is its model file (:class:`~pipeline.model_file.ModelFile`; None for one not yet
    described): ``info.members`` describes each network (its seed, best epoch and
    ``reference_bias``: its mean error over the captures about the reference, which the servo
    can subtract). The extrapolation check uses the first network's standardisation of the inputs.
    """

    networks: list[Network]
    input_columns: list[str]
    info: ModelFile | None = None
    reference_images: dict[str, np.ndarray] = field(default_factory=dict)
    # The standardised training inputs (N, D), float32: the domain the networks were fitted on.
    domain_inputs: np.ndarray | None = None

    # The members' layers stacked, [(weight (K, in, out), bias (K, 1, out), activation), …], when
    # they share one architecture: one matmul a layer for the whole ensemble, where a call a
    # network costs three times as much (numpy multiplies each slice as it would alone, so
    # the bits are the members' own: tests/test_model.py).
    _stacked: list[tuple[np.ndarray, np.ndarray, Any]] | None = field(init=False, repr=False, default=None)

    def __post_init__(self) -> None:
        if not self.networks:
            raise ModelError("a regressor needs at least one network")
        layers = [n._layers for n in self.networks]
        shapes = {tuple((w.shape, b.shape, act) for w, b, act in ls) for ls in layers}
        if len(shapes) == 1:
            self._stacked = [
                (
                    np.stack([ls[j][0] for ls in layers]),
                    np.stack([ls[j][1] for ls in layers])[:, None, :],
                    layers[0][j][2],
                )
                for j in range(len(layers[0]))
            ]

    @property
    def n_inputs(self) -> int:
        return len(self.input_columns)

    def _checked(self, offsets: np.ndarray) -> np.ndarray:
        x = np.asarray(offsets, dtype=np.float64)
        if x.ndim not in (1, 2) or x.shape[-1] != self.n_inputs:
            got = x.shape[-1] if x.ndim else "a scalar"
            raise ModelError(f"model expects {self.n_inputs} inputs ({self.input_columns[:3]}…), got {got}")
        return x

    def predict_members(self, offsets: np.ndarray) -> np.ndarray:
        """Every network's displacements: ``(K, 6)`` for offsets ``(D,)``, ``(K, N, 6)`` for ``(N, D)``."""
        x = self._checked(offsets)
        if self._stacked is None:
            return np.stack([n.predict(x) for n in self.networks])
        z = x if x.ndim == 2 else x[None, :]  # (N, D), broadcast over the K networks
        for weight, bias, activation in self._stacked:
            z = np.matmul(z, weight)  # (K, N, out)
            z += bias
            if activation is not None:
                z = activation(z)
        return z if x.ndim == 2 else z[:, 0, :]

    def predict(self, offsets: np.ndarray) -> np.ndarray:
        """Displacements ``(N, 6)`` (mm, deg) for descriptor offsets ``(N, D)`` or ``(D,)``: the members' mean."""
        x = self._checked(offsets)
        if len(self.networks) == 1:
            return self.networks[0].predict(x)
        return self.predict_members(x).mean(axis=0)

    def reference_biases(self) -> np.ndarray:
        """Each network's mean error about the reference (K, 6), or its output at zero offsets
        for a model trained without captures about the reference."""
        members = (self.info.members if self.info else None) or []
        biases = [m.reference_bias for m in members]
        if len(members) == len(self.networks) and all(b is not None for b in biases):
            return np.array(biases, dtype=np.float64)
        return self.predict_members(np.zeros(self.n_inputs))

    def standardise(self, offsets: np.ndarray) -> np.ndarray:
        return self.networks[0].standardise(offsets)

    def input_distance_q99(self, offsets: np.ndarray) -> float | None:
        """How far ``offsets (D,)`` lie from the training inputs, relative to the test split.

        The Euclidean distance of the standardised input to the nearest standardised training
        input, divided by ``info.domain.nearest_distance_q99`` (the 99th percentile of that
        distance over the test split). Above 1 the input is farther from the training data
        than 99 % of the test inputs: the network extrapolates. None for a model without a
        domain.
        """
        domain = self.info.domain if self.info else None
        q99 = domain.nearest_distance_q99 if domain else None
        if self.domain_inputs is None or not q99:
            return None
        return float(nearest_distances(self.standardise(offsets)[None, :], self.domain_inputs)[0] / q99)

    # -- files ---------------------------------------------------------------------------

    def save(self, prefix: Path, out: Outputs) -> None:
        """Stage ``prefix.safetensors`` and ``prefix.json`` (``info``, which must describe these
        networks) in the output transaction ``out``."""
        info = self.info
        if info is None or info.input_columns != self.input_columns or info.networks != len(self.networks):
            raise ModelError(f"{prefix}: the model file does not describe these networks; describe them first")
        tensors: dict[str, np.ndarray] = {}
        for k, network in enumerate(self.networks):
            tensors.update(network.tensors(f"member{k}."))
        if self.domain_inputs is not None:
            tensors["domain.train_inputs"] = np.ascontiguousarray(self.domain_inputs, dtype=np.float32)
        for cam, img in sorted(self.reference_images.items()):
            tensors[f"reference_image.{cam}"] = np.ascontiguousarray(img, dtype=np.uint8)
        out.write_bytes(prefix.with_suffix(".safetensors"), save(tensors, metadata={"format": MLP_FORMAT}))
        out.write_bytes(prefix.with_suffix(".json"), info.json_bytes())

    @staticmethod
    def load(prefix: Path, rerun: str = "retrain the model") -> PoseRegressor:
        """Read a model written by :meth:`save` (never unpickles); ``rerun``: what writes it again."""
        meta_path, weights_path = prefix.with_suffix(".json"), prefix.with_suffix(".safetensors")
        for p in (meta_path, weights_path):
            if not p.is_file():
                raise ModelError(f"{p}: model file not found (run train first)")
        info = read_model_file(meta_path, rerun, (MLP_FORMAT,))
        try:
            tensors = load_file(str(weights_path))
        except BaseException as err:  # its errors, and its panics on some corrupt files
            if control_flow(err):
                raise
            raise ModelError(f"{weights_path}: not a readable safetensors file ({err})") from None
        check_finite(tensors, weights_path)
        try:
            columns, count, arch = list(info.input_columns or ()), info.networks or 0, info.architecture
            assert arch is not None  # a network's file has them (ModelFile's validation)
            widths = [len(columns), *arch.hidden, 6]
            networks = [Network.from_tensors(tensors, f"member{k}.", widths, arch.activation) for k in range(count)]
            known = {key for n in networks for key in n.tensors("")}  # names without the member prefix
            extra = sorted(
                key
                for key in tensors
                if key.startswith("member")
                and (int(key[6 : key.index(".")]) >= count or key.split(".", 1)[1] not in known)
            )
            if extra:
                raise ValueError(f"unexpected tensors {extra[:4]}")
        except (KeyError, TypeError, ValueError) as err:
            raise ModelError(f"{prefix}: model files do not match each other ({err})") from None
        refs = {k.split(".", 1)[1]: v for k, v in tensors.items() if k.startswith("reference_image.")}
        for cam, img in refs.items():
            if img.dtype != np.uint8 or img.ndim != 2:
                raise ModelError(
                    f"{weights_path}: reference_image.{cam} is {img.dtype} {tuple(img.shape)}, not an 8-bit grey image"
                )
        domain = tensors.get("domain.train_inputs")
        if domain is not None and (domain.ndim != 2 or domain.shape[1] != len(columns)):
            raise ModelError(
                f"{weights_path}: domain.train_inputs has shape {tuple(domain.shape)}, expected (N, {len(columns)})"
            )
        return PoseRegressor(networks, columns, info=info, reference_images=refs, domain_inputs=domain)


def nearest_distances(queries: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Euclidean distance ``(M,)`` from each of ``queries (M, D)`` to its nearest of ``points (N, D)``.

    Brute force in float64, in chunks of queries of about 2·10⁶ differences: exact and
    deterministic, and for the servo's one query against 10⁴ training inputs under a millisecond.
    """
    q = np.asarray(queries, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    chunk = max(1, 2_000_000 // max(1, p.size))
    out = np.empty(len(q))
    for i in range(0, len(q), chunk):
        d2 = ((q[i : i + chunk, None, :] - p[None, :, :]) ** 2).sum(axis=2)
        out[i : i + chunk] = np.sqrt(d2.min(axis=1))
    return out
