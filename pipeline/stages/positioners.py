"""A model file as a positioner, checked against the params sections it must agree with."""

from __future__ import annotations

from pipeline.config import Params
from pipeline.controllers.loading import LoadedModel, ModelParams, load_positioner


def model_params(params: Params, model: str, scene: str) -> ModelParams:
    """What ``data/models/<model>.*`` must agree with for trials in ``scene``."""
    return ModelParams(params.model(model), params.camera, scene, params.scene(scene), params.descriptors)


def checked_positioner(
    params: Params, model: str, scene: str, stage: str = "coarse", subtract_reference: bool = False
) -> LoadedModel:
    """The model ``model`` as a controller for trials in ``scene``, checked against params."""
    return load_positioner(model, model_params(params, model, scene), stage, subtract_reference)
