"""build: every analytic peer (``analytic_models``) in one stage — all their model files, or none.

The peers (``ibvs``, ``pbvs``, ``photometric``) learn nothing: each is built from its dataset's
reference frame and the scene's geometry (:mod:`pipeline.controllers.reference`) in about a
second, less than DVC's own bookkeeping for a stage of its own, so one stage builds them all.
Writes ``data/models/<model>.{safetensors,json}`` and ``data/metrics/train/<model>.json`` for
each, as ``train`` does for a network.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol, cast

from pipeline.config import Params
from pipeline.controllers import CONTROLLERS
from pipeline.controllers.reference import PeerInputs
from pipeline.errors import ParamsError
from pipeline.io import Outputs, outputs


class _Peer(Protocol):
    """An analytic peer's class: its model files from its settings and the datasets."""

    def fit(self, model: str, cfg: Any, inputs: PeerInputs, out: Outputs) -> dict[str, Any]: ...


def build(params: Params, models: Sequence[str] | None = None) -> dict[str, dict]:
    """Build ``models`` (default: every ``analytic_models`` entry, sorted) in one transaction."""
    names = list(models) if models else sorted(params.analytic_models)
    for name in names:
        if name in params.models:
            raise ParamsError(f"models.{name}: a network, not an analytic peer (python -m pipeline train {name})")
        params.model(name)  # an unknown name: one line naming it
    inputs = PeerInputs(params.datasets, params.descriptors, params.sensor, params.augmentations)
    with outputs() as out:
        results = {}
        for name in names:
            cfg = params.model(name)
            peer = cast(_Peer, CONTROLLERS[cfg.controller].target)
            results[name] = peer.fit(name, cfg, inputs, out)
        return results
