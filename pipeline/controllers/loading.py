"""A model file as the controller the servo drives, checked against params.

:func:`load_positioner` reads ``data/models/<model>.*`` (a network's or a peer's), imports
its controller's module (:data:`pipeline.controllers.CONTROLLERS`) and its descriptor's, and
refuses a file whose controller, descriptor settings, scene settings, camera or input
columns disagree with params, naming the key, the model's value and params' value.
"""

from __future__ import annotations

from collections.abc import Sequence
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
from pipeline.model import PoseRegressor
from pipeline.model_file import ModelFile, read_model_file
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
    info: ModelFile  # dataset, ranges, rotation centre, scene, settings, …
    reference_images: dict[str, np.ndarray]  # uint8 (H, W) per camera of the controller

    @property
    def rotation_center_mm(self) -> float:
        return self.info.rotation_center_mm

    @property
    def ranges(self) -> tuple[float, float]:
        """The dataset's pose ranges (mm, deg) that the trials' start poses scale."""
        return self.info.ranges.translation_mm, self.info.ranges.rotation_deg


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
    retrain = f"retrain the model (dvc repro train@{model})"
    # the controller first: a file of another kind than params ask for is named as such
    kind = read_model_file(meta, retrain).controller if meta.is_file() else expected.settings.controller
    if kind not in CONTROLLERS:
        raise ModelError(f"{meta}: controller {kind!r} is not one of {', '.join(CONTROLLERS.names())}")
    if kind != expected.settings.controller:
        raise ModelError(
            f"{meta}: the controller is {kind!r} in the model, {expected.settings.controller!r} in params; {retrain}"
        )
    cls: Any = CONTROLLERS[kind].target  # each controller's from_model takes what its kind needs
    if kind == "neural":
        reg = PoseRegressor.load(prefix, retrain)
        assert reg.info is not None  # load reads it
        descriptor = _check_model(reg.info, expected, model, meta)
        _check_images(
            reg.reference_images, reg.info.cameras, expected.camera, prefix.with_suffix(".safetensors"), model
        )
        ctl = cls.from_model(reg, descriptor, stage, subtract_reference)
        return LoadedModel(model, ctl, reg.info, dict(reg.reference_images))
    info, arrays = load_controller_files(prefix, retrain)
    descriptor = _check_model(info, expected, model, meta)
    refs = {k.split(".", 1)[1]: v for k, v in arrays.items() if k.startswith("reference_image.")}
    _check_images(refs, info.cameras, expected.camera, prefix.with_suffix(".safetensors"), model)
    try:
        ctl = cls.from_model(info, arrays, descriptor, stage)
        images: dict[str, np.ndarray] = {c: arrays[f"reference_image.{c}"] for c in info.cameras}
    except (KeyError, TypeError, ValueError) as err:
        raise ModelError(f"{meta}: incomplete model file ({type(err).__name__}: {err}); {retrain}") from None
    return LoadedModel(model, ctl, info, images)


def _check_images(
    images: dict[str, np.ndarray], cameras: Sequence[str], camera: CameraConfig, path: Path, model: str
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


def _check_model(info: ModelFile, expected: ModelParams, model: str, meta: Path) -> Descriptor | None:
    """Check a model file (valid by its schema) against params; the descriptor it uses (None for one without)."""
    retrain = f"retrain the model (dvc repro train@{model})"
    if info.model != model:
        raise ModelError(f"{meta}: model file is for {info.model!r}, not {model!r}")
    scene = expected.scene
    problems = differences(info.settings, expected.settings.model_dump(mode="json"), f"models.{model}")
    problems += differences(info.camera.model_dump(mode="json"), expected.camera.model_dump(mode="json"), "camera")
    if info.scene:  # an import of a real robot's recording has no simulated scene
        if info.scene != scene:
            problems.append(f"the scene is {info.scene!r} in the model, {scene!r} in the experiment")
        else:
            problems += differences(
                info.scene_settings, expected.scene_settings.model_dump(mode="json"), f"scenes.{scene}"
            )
    name, recorded = info.descriptor, info.descriptor_settings
    if name is None or recorded is None:
        if problems:
            more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
            raise ModelError(f"{meta}: {problems[0]}{more}; {retrain}")
        return None
    if name not in DESCRIPTOR_NAMES:
        raise ModelError(f"{meta}: descriptor {name!r} is not one of {', '.join(DESCRIPTOR_NAMES)}")
    key = settings_key(name)
    if recorded.key != key:
        raise ModelError(
            f"{meta}: descriptor settings are for descriptors.{recorded.key}, {name} reads descriptors.{key}; {retrain}"
        )
    try:
        settings = settings_class(name).model_validate(recorded.values)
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
    if info.input_columns is None or info.reference is None:  # a peer's
        return descriptor
    cameras: list[str] = list(info.cameras)
    columns = feature_columns(descriptor.columns, cameras)
    if info.input_columns != columns:
        raise ModelError(
            f"{meta}: input columns {info.input_columns} do not match the {name} features of "
            f"cameras {cameras} ({columns}); {retrain}"
        )
    for c, ref in info.reference.items():
        values = ref.values
        if len(values) != len(descriptor.columns):
            raise ModelError(
                f"{meta}: reference values of camera {c} have {len(values)} "
                f"entries, the {name} descriptor {len(descriptor.columns)}; {retrain}"
            )
    return descriptor
