"""Positioners the servo loop drives, one module a controller, all behind one interface
(:mod:`.interface`: ``measure(frame)`` then ``command(measurement)``):

- :mod:`.neural`: the paper's trained network on descriptor offsets (a displacement command);
- :mod:`.ibvs`: point IBVS, ``v = −L̂⁺ (s − s*)`` (a velocity command);
- :mod:`.pbvs`: PnP pose relative to the reference image's (a displacement command);
- :mod:`.photometric`: Collewet & Marchand's photometric law (a velocity command).

Shared pieces: :mod:`.interaction` (the point interaction matrix), :mod:`.twist` (twist
transformation, screw → move), :mod:`.pnp` (pose from points), :mod:`.point_features` (dots
numbered as the 3-D points). :func:`load_positioner` builds a positioner from its model file
and checks the file against params.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pipeline import paths
from pipeline.controllers.ibvs import PointIBVS
from pipeline.controllers.interface import Command, Controller, Measurement
from pipeline.controllers.neural import NeuralPositioner
from pipeline.controllers.pbvs import PointPBVS
from pipeline.controllers.photometric import PhotometricServo
from pipeline.dataset import feature_columns
from pipeline.descriptors import DESCRIPTOR_NAMES, build_descriptor, settings_class, settings_key
from pipeline.errors import ModelError
from pipeline.model import PoseRegressor
from pipeline.provenance import differences

__all__ = ["Command", "Controller", "Measurement", "NeuralPositioner", "PhotometricServo", "PointIBVS", "PointPBVS",
           "load_positioner"]
def load_positioner(params: Any, model: str, scene: str, stage: str = "coarse",
                    subtract_reference: bool = False) -> NeuralPositioner:
    """The model ``data/models/<model>.*`` as a positioner for trials in ``scene``.

    The model file carries everything the positioner needs (the descriptor and its settings,
    cameras, reference state, the scene and camera it was recorded with); it must agree with
    params, or a ModelError names the key, the model's value and params' value.
    """
    prefix = paths.model_prefix(model)
    reg = PoseRegressor.load(prefix)
    meta = prefix.with_suffix(".json")
    descriptor = _check_model(reg.info, reg.input_columns, params, model, scene, meta)
    return NeuralPositioner.from_regressor(reg, descriptor, stage=stage, subtract_reference=subtract_reference)


def _check_model(info: dict, input_columns: list[str], params: Any, model: str, scene: str, meta: Path):
    retrain = f"retrain the model (dvc repro train@{model})"
    if info.get("model") != model:
        raise ModelError(f"{meta}: model file is for {info.get('model')!r}, not {model!r}")
    try:
        name = str(info["descriptor"])
        cameras = [str(c) for c in info["cameras"]]
        float(info["rotation_center_mm"]), float(info["ranges"]["translation_mm"])
        float(info["ranges"]["rotation_deg"])
        recorded = info["descriptor_settings"]
        recorded_key, recorded_values = recorded["key"], recorded["values"]
        camera = info["camera"]
        for c in cameras:
            info["reference"][c]["state"], info["reference"][c]["values"]
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"{meta}: incomplete model file ({type(err).__name__}: {err}); {retrain}") from None
    if name not in DESCRIPTOR_NAMES:
        raise ModelError(f"{meta}: descriptor {name!r} is not one of {', '.join(DESCRIPTOR_NAMES)}")
    key = settings_key(name)
    if recorded_key != key:
        raise ModelError(f"{meta}: descriptor settings are for descriptors.{recorded_key}, {name} reads "
                         f"descriptors.{key}; {retrain}")
    try:
        settings = settings_class(name).model_validate(recorded_values)
    except Exception as err:
        raise ModelError(f"{meta}: descriptor settings do not validate ({' '.join(str(err).split())[:300]}); "
                         f"{retrain}") from None
    problems = differences(settings.model_dump(mode="json"),
                           getattr(params.descriptors, key).model_dump(mode="json"), f"descriptors.{key}")
    problems += differences(camera, params.camera.model_dump(mode="json"), "camera")
    trained_scene = info.get("scene")
    if trained_scene:  # an import of a real robot's recording has no simulated scene
        if trained_scene != scene:
            problems.append(f"the scene is {trained_scene!r} in the model, {scene!r} in the experiment")
        else:
            problems += differences(info.get("scene_settings"), params.scene(scene).model_dump(mode="json"),
                                    f"scenes.{scene}")
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise ModelError(f"{meta}: {problems[0]}{more}; {retrain}")
    descriptor = build_descriptor(name, settings)
    expected = feature_columns(descriptor.columns, cameras)
    if input_columns != expected:
        raise ModelError(f"{meta}: input columns {input_columns} do not match the {name} features of "
                         f"cameras {cameras} ({expected}); {retrain}")
    for c in cameras:
        if len(info["reference"][c]["values"]) != len(descriptor.columns):
            raise ModelError(f"{meta}: reference values of camera {c} have {len(info['reference'][c]['values'])} "
                             f"entries, the {name} descriptor {len(descriptor.columns)}; {retrain}")
    return descriptor
