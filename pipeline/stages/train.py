"""train: build one model (``models.<model>``): train a network, or take a peer controller's reference.

A ``neural`` model is an MLP fitted to the dataset's descriptor table
(:class:`pipeline.controllers.neural.NeuralPositioner`); an analytic peer (``ibvs``, ``pbvs``,
``photometric``) learns nothing and is built from the dataset's reference frame and the
scene's geometry (:mod:`pipeline.controllers.reference`). Writes
``data/models/<model>.{safetensors,json}``, ``data/metrics/train/<model>.json`` and, for a
network, its learning curve ``data/plots/train/<model>.csv`` — all of them, or none.
"""

from __future__ import annotations

from pipeline.config import Params
from pipeline.controllers import CONTROLLERS
from pipeline.io import Outputs, outputs


def train(params: Params, model: str, progress: bool = True, out: Outputs | None = None) -> dict:
    """Fit ``model``; its files go into ``out`` (a caller's transaction) or a transaction of their own."""
    cfg = params.model(model)
    fit = CONTROLLERS[cfg.controller].target.fit
    with outputs(out) as out:
        if cfg.controller == "neural":
            return fit(model, cfg, params, out, progress=progress)
        return fit(model, cfg, params, out)
