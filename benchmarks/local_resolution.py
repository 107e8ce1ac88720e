"""How finely a model resolves displacements about the reference: its networks, and its descriptor.

    python benchmarks/local_resolution.py [MODEL …] [--params params.yaml] [--json FILE]

A servo ends where its positioner stops telling small displacements apart, so its final error
is set by how the positioner answers within a millimetre or so of the reference. Each dataset
records such captures (``reference_repeats``, split ``reference_repeat``: mirrored pairs
within ±``reference_jitter_mm`` / ``_deg``), and for each model (default: every neural model
whose dataset has them) this prints, per axis (mm, deg), over those captures:

- ``label``: the RMS of their displacements, the error of answering 0 every time;
- ``linear``: the two-fold cross-validated RMS error of a least-squares linear map from the
  descriptor offsets to the displacement, fitted on those captures: what the descriptor itself
  separates at this scale (sensor noise and any roughness of its response included);
- ``network``: the RMS error of the model's estimate (the networks' mean, each less its
  mean error about the reference, as the servo subtracts it); for a model trained with
  ``reference_weight`` > 0 these captures were fitted, so it is a training error (marked);
- ``slope``: the network's own-axis gain there, the least-squares slope of its estimate on
  the displacement (1: it answers in full; below 1 it under-answers).

``network`` near ``label`` and ``linear`` well below it: the networks leave information in the
descriptor unused. ``linear`` near ``label``: the descriptor does not resolve that axis at this
scale, whatever estimator reads it. Reads ``data/features`` and ``data/models`` (run ``dvc
repro`` first). Not a test: the figures are the current models'.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import paths  # noqa: E402
from pipeline.config import load_params  # noqa: E402
from pipeline.dataset import feature_columns, network_arrays, read_features  # noqa: E402
from pipeline.errors import PipelineError  # noqa: E402
from pipeline.geometry import AXES  # noqa: E402
from pipeline.io import write_json  # noqa: E402
from pipeline.model import PoseRegressor  # noqa: E402


def rms(errors: np.ndarray) -> np.ndarray:
    """Per-column RMS of ``errors (N, k)``."""
    return np.sqrt(np.mean(np.square(errors), axis=0))


def linear_cv_rms(x: np.ndarray, y: np.ndarray, folds: int = 2, seed: int = 0) -> np.ndarray | None:
    """Per-output RMS error (k,) of a least-squares affine map ``x (N, D) → y (N, k)``,
    ``folds``-fold cross-validated (each sample predicted by the map fitted without it); None
    when a fold's fit would have fewer than two samples an unknown (N < 2·folds·(D + 1))."""
    n = len(x)
    if n < 2 * folds * (x.shape[1] + 1):
        return None
    order = np.random.default_rng(seed).permutation(n)
    errors = np.empty_like(y, dtype=np.float64)
    for part in np.array_split(order, folds):
        fit = np.setdiff1d(order, part)
        mean, std = x[fit].mean(axis=0), x[fit].std(axis=0)
        std = np.where(std > 0, std, 1.0)
        design = lambda rows: np.c_[(x[rows] - mean) / std, np.ones(len(rows))]  # noqa: E731, B023 (used in this pass)
        coef = np.linalg.lstsq(design(fit), y[fit], rcond=None)[0]
        errors[part] = design(part) @ coef - y[part]
    return rms(errors)


def own_axis_slopes(estimate: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least-squares slope (k,) of each ``estimate[:, i]`` on ``y[:, i]`` (with an intercept)."""
    yc, ec = y - y.mean(axis=0), estimate - estimate.mean(axis=0)
    return np.sum(yc * ec, axis=0) / np.sum(yc * yc, axis=0)


def resolution(params, model: str) -> dict:
    """The figures of one model (see the module docstring), per axis."""
    cfg = params.models[model]
    table_path = paths.features(cfg.dataset, cfg.descriptor)
    columns = feature_columns(params.descriptor(cfg.descriptor).columns, cfg.cameras)
    x, y, _ = network_arrays(read_features(table_path), columns, "reference_repeat", None, table_path)
    if len(x) == 0:
        raise PipelineError(f"{table_path}: no captures about the reference (datasets.{cfg.dataset}.reference_repeats)")
    reg = PoseRegressor.load(paths.model_prefix(model))
    estimate = (reg.predict_members(x) - reg.reference_biases()[:, None, :]).mean(axis=0)
    figures = {
        "label": rms(y),
        "linear": linear_cv_rms(x, y),
        "network": rms(estimate - y),
        "slope": own_axis_slopes(estimate, y),
    }
    fitted = float(reg.info.get("settings", {}).get("reference_weight", 0.0)) > 0
    return {
        "model": model,
        "dataset": cfg.dataset,
        "descriptor": cfg.descriptor,
        "captures": len(x),
        "captures_fitted": fitted,
        **{
            k: None if vals is None else {a: round(float(v), 4) for a, v in zip(AXES, vals)}
            for k, vals in figures.items()
        },
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "models", nargs="*", help="models entries (default: every neural model with captures about its reference)"
    )
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    args = ap.parse_args()
    try:
        params = load_params(args.params)
        models = args.models or [
            m
            for m, c in params.models.items()
            if c.controller == "neural"
            and c.dataset in params.datasets
            and params.datasets[c.dataset].reference_repeats
        ]
        unknown = [m for m in models if m not in params.models]
        if unknown:
            raise PipelineError(f"{args.params}: no models entry {unknown[0]!r}")
        rows = [resolution(params, m) for m in models]
        if args.json:
            write_json(args.json, rows)  # whole or not at all; an I/O failure is an OutputError
    except PipelineError as err:
        print(f"error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    for r in rows:
        fitted = (
            ", fitted by the networks (reference_weight): `network` is a training error" if r["captures_fitted"] else ""
        )
        print(
            f"{r['model']} ({r['descriptor']} on {r['dataset']}, {r['captures']} captures about the reference{fitted})"
        )
        print("  axis      " + "".join(f"{a:>8}" for a in AXES))
        for k in ("label", "linear", "network", "slope"):
            print(
                f"  {k:<10}"
                + (
                    "".join(f"{r[k][a]:8.3f}" for a in AXES)
                    if r[k]
                    else "  too few captures for a fit of this many inputs"
                )
            )


if __name__ == "__main__":
    main()
