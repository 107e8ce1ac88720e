"""train: fit one network model (``models.<model>``) to its dataset's descriptor table.

Writes ``data/models/<model>.{safetensors,json}``, ``data/metrics/train/<model>.json`` and its
learning curve ``data/plots/train/<model>.csv`` — all of them, or none (:mod:`pipeline.fitting`).
The analytic peers learn nothing: the build stage makes their model files.
"""

from __future__ import annotations

from pipeline.config import Params
from pipeline.errors import ParamsError
from pipeline.fitting import fit
from pipeline.io import Outputs, outputs


def train(params: Params, model: str, progress: bool = True, out: Outputs | None = None) -> dict:
    """Fit ``model``; its files go into ``out`` (a caller's transaction) or a transaction of their own."""
    if model in params.analytic_models:
        raise ParamsError(f"analytic_models.{model}: a peer, not a network (python -m pipeline build {model})")
    cfg = params.network(model)
    with outputs(out) as out:
        return fit(model, cfg, params.source(cfg.dataset), out, progress=progress)
