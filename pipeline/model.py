"""The pose regressor: an MLP from descriptor offsets to the 6-dof displacement.

A saved model is two files, neither of them a pickle:

- ``<name>.safetensors``: the network weights, the input/output normalisation, and the
  reference images (uint8) the model was trained against;
- ``<name>.json``: the architecture, the exact input columns, the descriptor and its
  reference state, the dataset's pose ranges and rotation centre, and training facts.

So a model file is everything a servo needs on a live robot besides the descriptor code.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.special
from safetensors.numpy import load_file, save

from pipeline.errors import ModelError
from pipeline.io import Outputs

FORMAT = "pipeline-mlp/1"

# The hidden layers' activations (the output layer is linear), in numpy: the servo's forward
# pass needs no torch, which is the training library only (pipeline/training.py).
ACTIVATIONS: dict[str, Any] = {
    "tanh": np.tanh,
    "relu": lambda z: np.maximum(z, 0.0),
    "sigmoid": scipy.special.expit,
    "sine": np.sin,
}


@dataclass
class PoseRegressor:
    """Network plus normalisation: ``predict(offsets (N, D)) → displacements (N, 6)``.

    ``weights``: the network's layers as trained, ``[(weight (out, in), bias (out,)), …]``
    (float32), each but the last followed by ``activation``.
    """

    weights: list[tuple[np.ndarray, np.ndarray]]
    activation: str
    input_mean: np.ndarray
    input_std: np.ndarray
    output_mean: np.ndarray
    output_std: np.ndarray
    input_columns: list[str]
    info: dict[str, Any] = field(default_factory=dict)
    reference_images: dict[str, np.ndarray] = field(default_factory=dict)
    # The standardised training inputs (N, D), float32: the domain the network was fitted on.
    domain_inputs: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.activation not in ACTIVATIONS:
            raise ModelError(f"unknown activation {self.activation!r} (known: {', '.join(ACTIVATIONS)})")
        # The forward pass in float64, with the input and output normalisation folded into the
        # first and last layers: the servo asks for one estimate at a time, where a deep-learning
        # library's per-call overhead (~25 µs) is ten times the arithmetic.
        act = ACTIVATIONS[self.activation]
        layers = [(np.asarray(w, dtype=np.float64).T.copy(), np.asarray(b, dtype=np.float64), act)
                  for w, b in self.weights]
        layers[-1] = (*layers[-1][:2], None)
        in_mean, in_std, out_mean, out_std = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (
            self.input_mean, self.input_std, self.output_mean, self.output_std))
        w, b, f = layers[0]  # x ↦ ((x - mean) / std) @ w + b
        layers[0] = (w / in_std[:, None], b - (in_mean / in_std) @ w, f)
        w, b, f = layers[-1]  # ↦ (z @ w + b) * std + mean
        layers[-1] = (w * out_std, b * out_std + out_mean, f)
        self._numpy_layers = layers

    @property
    def n_inputs(self) -> int:
        return len(self.input_columns)

    def predict(self, offsets: np.ndarray) -> np.ndarray:
        """Displacements ``(N, 6)`` (mm, deg) for descriptor offsets ``(N, D)`` or ``(D,)``."""
        x = np.asarray(offsets, dtype=np.float64)
        if x.ndim not in (1, 2) or x.shape[-1] != self.n_inputs:
            got = x.shape[-1] if x.ndim else "a scalar"
            raise ModelError(
                f"model expects {self.n_inputs} inputs ({self.input_columns[:3]}…), got {got}"
            )
        z = x
        for weight, bias, activation in self._numpy_layers:
            z = z @ weight
            z += bias
            if activation is not None:
                z = activation(z)
        return z

    def standardise(self, offsets: np.ndarray) -> np.ndarray:
        """Network inputs ``(N, D)`` or ``(D,)`` as the network sees them (zero mean, unit std)."""
        return (np.asarray(offsets, dtype=np.float64) - self.input_mean) / self.input_std

    def input_distance_q99(self, offsets: np.ndarray) -> float | None:
        """How far ``offsets (D,)`` lie from the training inputs, relative to the test split.

        The Euclidean distance of the standardised input to the nearest standardised training
        input, divided by ``info["domain"]["nearest_distance_q99"]`` (the 99th percentile of that
        distance over the test split). Above 1 the input is farther from the training data
        than 99 % of the test inputs: the network extrapolates. None for a model without a
        domain.
        """
        q99 = (self.info.get("domain") or {}).get("nearest_distance_q99")
        if self.domain_inputs is None or not q99:
            return None
        return float(nearest_distances(self.standardise(offsets)[None, :], self.domain_inputs)[0] / q99)

    # -- files ---------------------------------------------------------------------------

    def save(self, prefix: Path, out: Outputs) -> None:
        """Stage ``prefix.safetensors`` and ``prefix.json`` in the output transaction ``out``."""
        f32 = lambda a: np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
        tensors: dict[str, np.ndarray] = {}
        for j, (w, b) in enumerate(self.weights):  # named as torch names an nn.Sequential's layers
            tensors[f"network.{2 * j}.weight"], tensors[f"network.{2 * j}.bias"] = f32(w), f32(b)
        for k in ("input_mean", "input_std", "output_mean", "output_std"):  # float64: the loaded model is this one
            tensors[f"norm.{k}"] = np.ascontiguousarray(getattr(self, k), dtype=np.float64)
        if self.domain_inputs is not None:
            tensors["domain.train_inputs"] = f32(self.domain_inputs)
        for cam, img in sorted(self.reference_images.items()):
            tensors[f"reference_image.{cam}"] = np.ascontiguousarray(img, dtype=np.uint8)
        out.write_bytes(prefix.with_suffix(".safetensors"), save(tensors, metadata={"format": FORMAT}))
        out.write_json(prefix.with_suffix(".json"), {"format": FORMAT, "input_columns": self.input_columns, **self.info})

    @staticmethod
    def load(prefix: Path) -> "PoseRegressor":
        """Read a model written by :meth:`save` (never unpickles)."""
        meta_path, weights_path = prefix.with_suffix(".json"), prefix.with_suffix(".safetensors")
        for p in (meta_path, weights_path):
            if not p.is_file():
                raise ModelError(f"{p}: model file not found (run train first)")
        try:
            info = json.loads(meta_path.read_text())
        except ValueError as err:
            raise ModelError(f"{meta_path}: not valid JSON ({err})") from None
        if info.get("format") != FORMAT:
            raise ModelError(f"{meta_path}: format {info.get('format')!r}, expected {FORMAT!r}")
        try:
            tensors = load_file(str(weights_path))
        except Exception as err:
            raise ModelError(f"{weights_path}: not a readable safetensors file ({err})") from None
        try:
            columns = list(info.pop("input_columns"))
            info.pop("format")
            arch = info["architecture"]
            widths = [len(columns), *arch["hidden"], 6]
            weights = [(tensors[f"network.{2 * j}.weight"], tensors[f"network.{2 * j}.bias"])
                       for j in range(len(widths) - 1)]
            for j, (w, b) in enumerate(weights):
                if w.shape != (widths[j + 1], widths[j]) or b.shape != (widths[j + 1],):
                    raise ValueError(f"layer {j} is {w.shape}, the architecture says {(widths[j + 1], widths[j])}")
            extra = sorted(k for k in tensors if k.startswith("network.")
                           and k not in {f"network.{2 * j}.{p}" for j in range(len(weights)) for p in ("weight", "bias")})
            if extra:
                raise ValueError(f"unexpected tensors {extra}")
            norm = {k: tensors[f"norm.{k}"].astype(np.float64)
                    for k in ("input_mean", "input_std", "output_mean", "output_std")}
        except (KeyError, TypeError, ValueError) as err:
            raise ModelError(f"{prefix}: model files do not match each other ({err})") from None
        if norm["input_mean"].shape != (len(columns),):
            raise ModelError(f"{prefix}: normalisation has {norm['input_mean'].shape[0]} inputs, "
                             f"columns list {len(columns)}")
        refs = {k.split(".", 1)[1]: v for k, v in tensors.items() if k.startswith("reference_image.")}
        domain = tensors.get("domain.train_inputs")
        if domain is not None and (domain.ndim != 2 or domain.shape[1] != len(columns)):
            raise ModelError(f"{weights_path}: domain.train_inputs has shape {tuple(domain.shape)}, "
                             f"expected (N, {len(columns)})")
        return PoseRegressor(weights, arch["activation"], input_columns=columns, info=info, reference_images=refs,
                             domain_inputs=domain, **norm)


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
        d2 = ((q[i:i + chunk, None, :] - p[None, :, :]) ** 2).sum(axis=2)
        out[i:i + chunk] = np.sqrt(d2.min(axis=1))
    return out
