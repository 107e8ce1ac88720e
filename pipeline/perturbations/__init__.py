"""Perturbations of the simulator, the paper's robustness claims made testable (issue 11).

A ``perturbations.<name>`` entry of params.yaml combines up to four, each with its own seed:

- ``occluder`` (:mod:`.occluder`): an opaque plate between the camera and the object,
  covering a chosen fraction of the object's image, fixed in the world or entering the view;
- ``defects`` (:mod:`.defects`): flaws of the object, drawn by its scene's renderer;
- ``lighting`` (:mod:`.lighting`): a directional light shading the scene's relief;
- ``start`` (:mod:`.starts`): start poses with part of the object outside the image.

A dataset (``datasets.<d>.perturbation``) is acquired under its perturbation, an experiment's
trials (``experiments.<e>.perturbation``) run under theirs, independently: a model trained on
unperturbed data can be tried on perturbed trials without retraining, since the scene a model
records (``scenes.<name>``) holds none of this. ``unperturbed`` (every component null) is the
default. :mod:`.scene` builds the perturbed scene the simulated robot looks at.
"""

from __future__ import annotations

from pipeline.perturbations.defects import DefectsConfig
from pipeline.perturbations.lighting import LightingConfig
from pipeline.perturbations.occluder import OccluderConfig
from pipeline.perturbations.starts import StartConfig
from pipeline.settings import Section


class PerturbationConfig(Section):
    """``perturbations.<name>``: the perturbations applied together (null: none of that kind)."""

    occluder: OccluderConfig | None
    defects: DefectsConfig | None
    lighting: LightingConfig | None
    start: StartConfig | None

    @property
    def empty(self) -> bool:
        return self.occluder is None and self.defects is None and self.lighting is None and self.start is None


__all__ = ["DefectsConfig", "LightingConfig", "OccluderConfig", "PerturbationConfig", "StartConfig"]
