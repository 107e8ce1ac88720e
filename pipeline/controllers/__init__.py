"""Positioners the servo loop drives, one module a controller, all behind one interface
(:mod:`.interface`: ``measure(frame)`` then ``command(measurement)``):

- :mod:`.neural`: the paper's trained network on descriptor offsets (a displacement command);
- :mod:`.ibvs`: point IBVS, ``v = −L̂⁺ (s − s*)`` (a velocity command);
- :mod:`.pbvs`: PnP pose relative to the reference image's (a displacement command);
- :mod:`.photometric`: Collewet & Marchand's photometric law (a velocity command);
- :mod:`.windows`: robust point IBVS on many correlation windows, M-estimator weights (a velocity command).

Shared pieces: :mod:`.interaction` (the point interaction matrix), :mod:`.twist` (twist
transformation, screw → move), :mod:`.pnp` (pose from points), :mod:`.point_features` (dots
numbered as the 3-D points). :mod:`.loading` builds a positioner from its model file and
checks the file against params. A controller's module is imported when its name is first
asked for (:mod:`pipeline.registry`).

To add one: write ``pipeline/controllers/<name>.py`` (settings, the law, ``fit`` and
``from_model``; ``@CONTROLLERS.register``) and add its name to the table below.
"""

from __future__ import annotations

from typing import Any

from pipeline.registry import Registry

# Controllers by the name ``models.<name>.controller`` gives: each registers its class with its
# model settings (``settings=``); the class offers ``from_model`` (the controller from its model
# files) and, for a peer, ``fit(model, cfg, inputs, out)`` (its model files from the dataset;
# a network is fitted by :mod:`pipeline.fitting`).
CONTROLLERS: Registry[type] = Registry(
    "controller",
    {
        "ibvs": "pipeline.controllers.ibvs",
        "neural": "pipeline.controllers.neural",
        "pbvs": "pipeline.controllers.pbvs",
        "photometric": "pipeline.controllers.photometric",
        "windows": "pipeline.controllers.windows",
    },
)
PEERS: tuple[str, ...] = tuple(n for n in CONTROLLERS.names() if n != "neural")


def stage_label(stage: dict[str, Any]) -> str:
    """A servo stage's name in tables and plots: a network by its descriptor (the paper's
    names), a peer by its law. ``stage``: an evaluate metrics ``stages`` entry (or a model
    file's info), with ``controller`` and, for a network, ``descriptor``."""
    label: str = stage["descriptor"] if stage["controller"] == "neural" else stage["controller"]
    return label


__all__ = ["CONTROLLERS", "PEERS", "stage_label"]
