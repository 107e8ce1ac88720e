"""A model file as the controller the servo drives, checked against params.

:func:`load_positioner` reads ``data/models/<model>.*`` (a network's or a peer's), imports
its controller's module (:data:`pipeline.controllers.CONTROLLERS`) and its descriptor's, and
refuses a file whose controller, descriptor settings, scene settings, camera or input
columns disagree with params, naming the key, the model's value and params' value.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from pipeline import paths
from pipeline.controllers import CONTROLLERS
from pipeline.controllers.interface import Controller
from pipeline.controllers.reference import load_controller_files
from pipeline.dataset import feature_columns
from pipeline.descriptors import DESCRIPTOR_NAMES, build_descriptor, settings_class, settings_key
from pipeline.errors import ModelError
from pipeline.files import read_json, validated
from pipeline.model import ModelRecord, PoseRegressor
from pipeline.provenance import differences

if TYPE_CHECKING:
    from pipeline.camera import CameraConfig
    from pipeline.config import DescriptorsSettings
    from pipeline.descriptors.base import Descriptor


@dataclass(frozen=True)
class ModelParams:
    """What params say a model file must agree with."""

    settings: Any  # models.<name> or analytic_models.<name>
    camera: CameraConfig
    scene: str  # the scene the trials run in
    scene_settings: Any  # scenes.<scene>
    descriptors: DescriptorsSettings  # descriptors.<key>, each read when asked for


@dataclass(frozen=True)
class LoadedModel:
    """A model file as the servo uses it: the controller, and what the file says about its data."""

    name: str
    controller: Controller
    info: dict[str, Any]  # the model file's JSON: dataset, ranges, rotation centre, scene, settings, …
    reference_images: dict[str, np.ndarray]  # uint8 (H, W) per camera of the controller

    @property
    def rotation_center_mm(self) -> float:
        return float(self.info["rotation_center_mm"])

    @property
    def ranges(self) -> tuple[float, float]:
        """The dataset's pose ranges (mm, deg) that the trials' start poses scale."""
        return float(self.info["ranges"]["translation_mm"]), float(self.info["ranges"]["rotation_deg"])


def load_positioner(
    model: str, expected: ModelParams, stage: str = "coarse", subtract_reference: bool = False
) -> LoadedModel:
    """The model ``data/models/<model>.*`` as a controller for trials in ``expected.scene``.

    The model file carries everything the controller needs (its settings, the descriptor and
    its settings, cameras, reference state, the scene and camera it was recorded with); it
    must agree with params, or a ModelError names the key, the model's value and params' value.
    """
    prefix = paths.model_prefix(model)
    meta = prefix.with_suffix(".json")
    kind = (
        read_json(meta, f"rebuild the model (dvc repro train@{model})", ModelError).get("controller", "neural")
        if meta.is_file()
        else "neural"
    )
    if kind not in CONTROLLERS:
        raise ModelError(f"{meta}: controller {kind!r} is not one of {', '.join(CONTROLLERS.names())}")
    if kind != expected.settings.controller:
        raise ModelError(
            f"{meta}: the controller is {kind!r} in the model, {expected.settings.controller!r} in "
            f"params; rebuild the model (dvc repro train@{model})"
        )
    cls = CONTROLLERS[kind].target
    if kind == "neural":
        reg = PoseRegressor.load(prefix)
        descriptor = _check_model(reg.info, reg.input_columns, expected, model, meta)
        _check_images(
            reg.reference_images, reg.info["cameras"], expected.camera, prefix.with_suffix(".safetensors"), model
        )
        ctl = cls.from_model(reg, descriptor, stage, subtract_reference)
        return LoadedModel(model, ctl, reg.info, dict(reg.reference_images))
    info, arrays = load_controller_files(prefix)
    descriptor = _check_model(info, None, expected, model, meta)
    refs = {k.split(".", 1)[1]: v for k, v in arrays.items() if k.startswith("reference_image.")}
    _check_images(refs, info["cameras"], expected.camera, prefix.with_suffix(".safetensors"), model)
    try:
        ctl = cls.from_model(info, arrays, descriptor, stage)
        images = {c: arrays[f"reference_image.{c}"] for c in info["cameras"]}
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(
            f"{meta}: incomplete model file ({type(err).__name__}: {err}); rebuild the model (dvc repro build)"
        ) from None
    return LoadedModel(model, ctl, info, images)


def _check_images(
    images: dict[str, np.ndarray], cameras: list[str], camera: CameraConfig, path: Path, model: str
) -> None:
    """A model's reference images: one a camera it uses, 8-bit grey of the params camera's size."""
    want = (camera.height_px, camera.width_px)
    for cam in cameras:
        img = images.get(cam)
        if img is None:
            raise ModelError(f"{path}: no reference_image.{cam}; retrain the model (dvc repro train@{model})")
        if img.dtype != np.uint8 or img.shape != want:
            raise ModelError(
                f"{path}: reference_image.{cam} is {img.dtype} {tuple(img.shape)}, the camera's is uint8 {want}; "
                f"retrain the model (dvc repro train@{model})"
            )


def _check_model(
    info: dict, input_columns: list[str] | None, expected: ModelParams, model: str, meta: Path
) -> Descriptor | None:
    """Check a model file against params; the descriptor it uses (None for one without)."""
    retrain = f"retrain the model (dvc repro train@{model})"
    if info.get("model") != model:
        raise ModelError(f"{meta}: model file is for {info.get('model')!r}, not {model!r}")
    network = input_columns is not None
    validated(ModelRecord, info, meta, retrain, ModelError)  # its numbers: finite, in bounds
    try:
        cameras = [str(c) for c in info["cameras"]]
        float(info["rotation_center_mm"]), float(info["ranges"]["translation_mm"])
        float(info["ranges"]["rotation_deg"])
        camera = info["camera"]
        settings_recorded = info["settings"]
        name = str(info["descriptor"]) if network or "descriptor" in info else None
        if name is not None:
            recorded = info["descriptor_settings"]
            recorded_key, recorded_values = recorded["key"], recorded["values"]
        if network:
            for c in cameras:
                info["reference"][c]["state"], info["reference"][c]["values"]
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"{meta}: incomplete model file ({type(err).__name__}: {err}); {retrain}") from None
    scene = expected.scene
    problems = differences(settings_recorded, expected.settings.model_dump(mode="json"), f"models.{model}")
    problems += differences(camera, expected.camera.model_dump(mode="json"), "camera")
    trained_scene = info.get("scene")
    if trained_scene:  # an import of a real robot's recording has no simulated scene
        if trained_scene != scene:
            problems.append(f"the scene is {trained_scene!r} in the model, {scene!r} in the experiment")
        else:
            problems += differences(
                info.get("scene_settings"), expected.scene_settings.model_dump(mode="json"), f"scenes.{scene}"
            )
    if name is None:
        if problems:
            more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
            raise ModelError(f"{meta}: {problems[0]}{more}; {retrain}")
        return None
    if name not in DESCRIPTOR_NAMES:
        raise ModelError(f"{meta}: descriptor {name!r} is not one of {', '.join(DESCRIPTOR_NAMES)}")
    key = settings_key(name)
    if recorded_key != key:
        raise ModelError(
            f"{meta}: descriptor settings are for descriptors.{recorded_key}, {name} reads descriptors.{key}; {retrain}"
        )
    try:
        settings = settings_class(name).model_validate(recorded_values)
    except Exception as err:
        raise ModelError(
            f"{meta}: descriptor settings do not validate ({' '.join(str(err).split())[:300]}); {retrain}"
        ) from None
    problems = (
        differences(
            settings.model_dump(mode="json"),
            getattr(expected.descriptors, key).model_dump(mode="json"),
            f"descriptors.{key}",
        )
        + problems
    )
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise ModelError(f"{meta}: {problems[0]}{more}; {retrain}")
    descriptor = build_descriptor(name, settings)
    if not network:
        return descriptor
    columns = feature_columns(descriptor.columns, cameras)
    if input_columns != columns:
        raise ModelError(
            f"{meta}: input columns {input_columns} do not match the {name} features of "
            f"cameras {cameras} ({columns}); {retrain}"
        )
    for c in cameras:
        if len(info["reference"][c]["values"]) != len(descriptor.columns):
            raise ModelError(
                f"{meta}: reference values of camera {c} have {len(info['reference'][c]['values'])} "
                f"entries, the {name} descriptor {len(descriptor.columns)}; {retrain}"
            )
    return descriptor
