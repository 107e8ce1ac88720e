"""What an analytic controller is built from, and its model files.

A peer controller (IBVS, PBVS, photometric) learns nothing, but like the network it is built
once from a dataset by ``train@<model>`` (``python -m pipeline train <model>``): from the
dataset's reference frame (the images the robot saw at the reference pose, written by
featurize as ``data/features/<dataset>/reference_<camera>.png``) and what its law needs of the
scene (the 3-D layout of the points, or the depth at every reference pixel). Its model files,
``data/models/<model>.{safetensors,json}``, hold all of that, so evaluate needs nothing else,
and they record the scene, camera and settings they were made with, which evaluate checks
against params as it does for a network.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from safetensors.numpy import load_file, save

from pipeline import paths
from pipeline.dataset import read_reference, read_reference_image
from pipeline.errors import ControllerError, ModelError, PipelineError
from pipeline.files import control_flow
from pipeline.io import Outputs
from pipeline.model import check_finite
from pipeline.model_file import CONTROLLER_FORMAT, ModelFile, read_model_file

if TYPE_CHECKING:
    from pipeline.camera import SensorConfig
    from pipeline.config import DatasetConfig, DescriptorsSettings
    from pipeline.descriptors.base import Descriptor
    from pipeline.perturbations.augment import AugmentationConfig


@dataclass
class ReferenceMaterial:
    """A dataset's reference frame and what the recording says about how it was made."""

    dataset: str
    images: dict[str, np.ndarray]  # uint8 (H, W) per camera
    scene: str | None
    scene_settings: dict[str, Any] | None
    camera: dict[str, Any]
    rotation_center_mm: float
    perturbation: dict[str, Any] | None = None  # what the dataset was acquired under (pipeline/perturbations)


def reference_material(dataset: str, cameras: Sequence[str]) -> ReferenceMaterial:
    """The reference frame of ``dataset`` as featurize wrote it (``data/features/<dataset>/``)."""
    folder = paths.features_dir(dataset)
    refs = sorted(folder.glob("*.reference.json"))
    if not refs:
        raise PipelineError(f"{folder}: no reference state (run featurize first: dvc repro featurize@{dataset})")
    ref = read_reference(refs[0], dataset)
    images = {}
    for cam in cameras:
        png = folder / f"reference_{cam}.png"
        if not png.is_file():
            raise PipelineError(f"{png}: reference image not found (the recording has no camera {cam!r}?)")
        images[cam] = read_reference_image(png, ref["camera"], dataset)
    return ReferenceMaterial(
        dataset,
        images,
        ref.get("scene"),
        ref.get("scene_settings"),
        ref["camera"],
        float(ref["rotation_center_mm"]),
        ref.get("perturbation"),
    )


def save_controller(
    out: Outputs,
    model: str,
    info: dict[str, Any],
    images: dict[str, np.ndarray],
    arrays: dict[str, np.ndarray] | None = None,
) -> None:
    """Stage ``data/models/<model>.{safetensors,json}`` of a peer controller in ``out``
    (``info``: the keys of its :class:`~pipeline.model_file.ModelFile` but format and model)."""
    prefix = paths.model_prefix(model)
    file = ModelFile.model_validate({"format": CONTROLLER_FORMAT, "model": model, **info})
    tensors = {f"reference_image.{c}": np.ascontiguousarray(img, dtype=np.uint8) for c, img in sorted(images.items())}
    for k, v in sorted((arrays or {}).items()):
        tensors[k] = np.ascontiguousarray(v, dtype=np.float32)
    out.write_bytes(prefix.with_suffix(".safetensors"), save(tensors, metadata={"format": CONTROLLER_FORMAT}))
    out.write_bytes(prefix.with_suffix(".json"), file.json_bytes())


def load_controller_files(prefix: Path, rerun: str) -> tuple[ModelFile, dict[str, np.ndarray]]:
    """The model file and the arrays of a peer controller (never unpickled); ``rerun``: what writes them again."""
    meta, weights = prefix.with_suffix(".json"), prefix.with_suffix(".safetensors")
    for p in (meta, weights):
        if not p.is_file():
            raise ModelError(f"{p}: model file not found (run train first)")
    info = read_model_file(meta, rerun, (CONTROLLER_FORMAT,))
    try:
        tensors = load_file(str(weights))
    except BaseException as err:  # its errors, and its panics on some corrupt files
        if control_flow(err):
            raise
        raise ModelError(f"{weights}: not a readable safetensors file ({err})") from None
    check_finite(tensors, weights)
    return info, tensors


@dataclass(frozen=True)
class PeerInputs:
    """The params a peer's ``fit`` reads beside its own entry."""

    datasets: Mapping[str, DatasetConfig]  # datasets: the pose ranges its trials scale
    descriptors: DescriptorsSettings  # descriptors.<key>: the settings it records and uses
    sensor: SensorConfig  # sensor: the noise a photometric peer's residual is measured under
    # augmentations: the lights a windows law's reference windows must be found alike under
    augmentations: Mapping[str, AugmentationConfig]

    def descriptor(self, name: str) -> Descriptor:
        """The descriptor ``name`` with its settings from ``descriptors.<key>``."""
        from pipeline.descriptors import build_descriptor, settings_key

        return build_descriptor(name, self.descriptors[settings_key(name)])


def peer_info(
    controller: str, cfg: Any, datasets: Mapping[str, DatasetConfig], ref: ReferenceMaterial
) -> dict[str, Any]:
    """What every peer controller's model file records: its settings and what it was made from."""
    ds = datasets.get(cfg.dataset)
    if ds is None:
        raise PipelineError(
            f"models: a {controller} controller needs a simulated dataset's pose ranges; {cfg.dataset!r} is an import"
        )
    return {
        "controller": controller,
        "settings": cfg.model_dump(mode="json"),
        "dataset": cfg.dataset,
        "scene": ref.scene,
        "scene_settings": ref.scene_settings,
        "camera": ref.camera,
        "cameras": list(cfg.cameras),
        "rotation_center_mm": ref.rotation_center_mm,
        "ranges": {"translation_mm": ds.translation_mm, "rotation_deg": ds.rotation_deg},
    }


def scene_keypoints_mm(ref: ReferenceMaterial, what: str) -> np.ndarray:
    """The 3-D points (N, 3) of the dataset's scene in the reference rig frame (its known layout)."""
    from pipeline.scenes import build_scene, scene_settings

    if not ref.scene_settings:
        raise PipelineError(f"{what}: dataset {ref.dataset!r} has no simulated scene to take the 3-D layout from")
    points = build_scene(scene_settings(ref.scene_settings)).keypoints_mm()
    if points is None:
        raise PipelineError(f"{what}: scene {ref.scene!r} has no identifiable 3-D points (a point law needs them)")
    return np.asarray(points, dtype=np.float64)


def reference_scene(ref: ReferenceMaterial, what: str) -> Any:
    """The dataset's scene as it was acquired (an occluder or a flaw has its own depth)."""
    from pipeline.camera import CameraConfig, StereoRig
    from pipeline.scenes import build_scene, scene_settings

    if not ref.scene_settings:
        raise ControllerError(
            f"{what}: dataset {ref.dataset!r} has no simulated scene to take the depth at the reference from"
        )
    if ref.perturbation:
        from pipeline.perturbations import PerturbationConfig
        from pipeline.perturbations.scene import perturbed_scene

        rig = StereoRig.from_config(CameraConfig.model_validate(ref.camera))
        fields = set(PerturbationConfig.model_fields)
        perturbation = PerturbationConfig.model_validate({k: v for k, v in ref.perturbation.items() if k in fields})
        return perturbed_scene(scene_settings(ref.scene_settings), perturbation, rig, f"datasets.{ref.dataset}")
    return build_scene(scene_settings(ref.scene_settings))


def reference_depth_maps(
    ref: ReferenceMaterial, cameras: Sequence[str], what: str
) -> tuple[Any, dict[str, np.ndarray]]:
    """``(scene, {camera: depth (H, W) mm})``: the scene's depth at every reference pixel."""
    from pipeline.camera import CameraConfig, StereoRig

    scene = reference_scene(ref, what)
    if not hasattr(scene, "depth_mm"):
        raise ControllerError(f"{what}: scene {ref.scene!r} cannot render its depth")
    rig = StereoRig.from_config(CameraConfig.model_validate(ref.camera))
    return scene, {c: scene.depth_mm(rig.camera, rig.camera_in_rig(c)) for c in cameras}
