"""acquire: record a dataset to ``recordings/acquire/<name>.mcap``, from a robot or a file.

- ``datasets.<name>``: drive the robot (``robot.backend``) to random poses around the
  reference and record each view: the reference frame (sample 0), ``reference_repeats``
  captures about the reference (split ``reference_repeat``), then ``train`` and ``test``
  samples at displacements uniform within ``±translation_mm`` and ``±rotation_deg``
  per axis (paper section 2.2: 1000 / 250 within ±50 mm, ±3°). Each sample is labelled with
  the pose the robot reports, or with the commanded displacement if it reports none.
- ``imports.<name>``: convert a ROS 2 recording made elsewhere
  (:mod:`pipeline.recording.importer`) into the same format, so featurize and train cannot
  tell the two apart.
"""

from __future__ import annotations

from contextlib import closing
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from pipeline import paths
from pipeline.camera import StereoRig
from pipeline.config import NO_AUGMENTATION, DatasetConfig, Params
from pipeline.geometry import displacement_to_pose, move_between, pose_to_displacement, random_displacements
from pipeline.perturbations.augment import AugmentedScene, augmented_scene, draw_plan
from pipeline.perturbations.scene import PerturbedScene, pushed_starts, scene_for, summary
from pipeline.perturbations.starts import ObjectPoints, pushed_out
from pipeline.recording.importer import read_foreign
from pipeline.recording.writer import RecordingWriter
from pipeline.robots.backends import RobotSettings, build_robot
from pipeline.robots.base import StereoFrame


def acquire(params: Params, dataset: str, out: Path | None = None, progress: bool = True) -> Path:
    if dataset in params.imports:
        return import_recording(params, dataset, out)
    ds = params.source(dataset)  # names both sections when the name is in neither
    assert isinstance(ds, DatasetConfig)  # an import returned above
    out = out or paths.recording(dataset)
    # spawn(3)[:2] are the children spawn(2) gives: the third, for the reference repeats, leaves
    # the training and test poses and the robot's seed as they are without repeats
    pose_seq, robot_seq, repeat_seq = np.random.SeedSequence(ds.seed).spawn(3)
    rng = np.random.default_rng(pose_seq)
    train: np.ndarray | list[np.ndarray] = random_displacements(rng, ds.train, ds.translation_mm, ds.rotation_deg)
    test: np.ndarray | list[np.ndarray] = random_displacements(rng, ds.test, ds.translation_mm, ds.rotation_deg)
    params.perturbation_for("datasets", dataset)  # its scene can draw it
    sim = params.robot.backend == "sim"
    rig = StereoRig.from_config(params.camera)
    perturbation = params.perturbation(ds.perturbation)
    scene = (
        scene_for(params.scene(ds.scene), ds.perturbation, perturbation, rig, f"datasets.{dataset}") if sim else None
    )
    if sim:  # a perturbation may push part of the object out of view in every sample (not the reference)
        moved = pushed_starts(perturbation, scene, rig, [*train, *test], ds.rotation_center_mm)
        train, test = moved[: len(train)], moved[len(train) :]
    augmentation = params.augmentation_for(dataset)
    draws: list = []
    augmented: AugmentedScene | None = None  # the scene whose draw each sample selects
    if scene is not None and not augmentation.empty:  # each train and test sample under a draw of its own
        plain = scene.base if isinstance(scene, PerturbedScene) else scene
        drawn = draw_plan(augmentation, ds.seed, len(train) + len(test), plain, rig, f"augmentations.{ds.augment}")
        points = ObjectPoints(plain, rig) if augmentation.start is not None else None
        moved = [
            d
            if points is None or a.outside_fraction is None
            else pushed_out(points, d, a.push_direction_rad, a.outside_fraction, ds.rotation_center_mm)
            for d, a in zip([*train, *test], drawn.draws)
        ]
        train, test = moved[: len(train)], moved[len(train) :]
        scene = augmented = augmented_scene(params.scene(ds.scene), scene, drawn)
        draws = drawn.draws
    plan = (
        [("reference", np.zeros(6))]
        + [("reference_repeat", d) for d in reference_repeats(ds, repeat_seq)]
        + [("train", d) for d in train]
        + [("test", d) for d in test]
    )
    first_drawn = len(plan) - len(draws)  # the samples with a draw: train and test

    robot_seed = int(robot_seq.generate_state(1)[0])
    center = ds.rotation_center_mm
    metadata: dict[str, Any] = {
        "dataset": dataset,
        "scene": ds.scene,
        "params": {
            # (an unaugmented recording stays as it was before augmentations: the fixtures' bytes)
            "dataset": ds.model_dump(mode="json", exclude={"augment"} if ds.augment == NO_AUGMENTATION else None),
            "scene": params.scene(ds.scene).model_dump(mode="json"),
            "camera": params.camera.model_dump(mode="json"),
            "sensor": params.sensor.model_dump(mode="json"),
            "robot": params.robot.model_dump(mode="json"),
        },
    }
    if not params.perturbation(ds.perturbation).empty:  # (unperturbed recordings stay as they were)
        metadata["params"]["perturbation"] = {
            **summary(scene.base if isinstance(scene, AugmentedScene) else scene, ds.perturbation),
            **params.perturbation(ds.perturbation).model_dump(mode="json"),
        }
    if draws:  # (and recordings without augmentation too)
        metadata["params"]["augmentation"] = {"name": ds.augment, **augmentation.model_dump(mode="json")}
    commanded = displacement_to_pose(np.zeros(6), center)
    with (
        closing(build_robot(RobotSettings(params.robot, params.camera, params.sensor), robot_seed, scene)) as robot,
        RecordingWriter(out, rig, metadata) as writer,
    ):
        for index, (split, d) in enumerate(
            tqdm(plan, desc=f"acquire {dataset}", unit="pose", disable=not progress, mininterval=0.5)
        ):
            if augmented is not None:
                augmented.select(draws[index - first_drawn] if index >= first_drawn else None)
            target = displacement_to_pose(d, center)
            if split != "reference" and np.any(d):  # a repeat at the reference itself: standing still
                reported = robot.pose()
                current = reported if reported is not None else commanded  # open loop without a pose
                robot.move_relative(move_between(current, target))
                commanded = target
            frame = robot.capture()  # both cameras, checked against params camera
            reported = robot.pose()
            label = pose_to_displacement(reported, center) if reported is not None else d
            if not np.any(d):  # at the reference pose, not moved: exactly there
                label = np.zeros(6)
            writer.write_sample(index, split, label, center, frame, reported)
    return out


def reference_repeats(ds, seq: np.random.SeedSequence) -> list[np.ndarray]:
    """The displacements (mm, deg) of the captures about the reference: mirrored pairs (d, −d),
    d uniform within ``±reference_jitter_*`` (zeros without jitter)."""
    n = ds.reference_repeats
    if not (ds.reference_jitter_mm or ds.reference_jitter_deg):
        return [np.zeros(6)] * n
    half = random_displacements(
        np.random.default_rng(seq), (n + 1) // 2, ds.reference_jitter_mm, ds.reference_jitter_deg
    )
    return [x for d in half for x in (d, -d)][:n]


def import_recording(params: Params, name: str, out: Path | None = None) -> Path:
    """Convert ``imports.<name>`` into ``recordings/acquire/<name>.mcap``."""
    cfg = params.imports[name]
    out = out or paths.recording(name)
    foreign = read_foreign(cfg, params.camera, name)
    dropped = {k: v for k, v in foreign.dropped.items() if v}
    if dropped:
        print(f"acquire {name}: left out unpaired messages ({', '.join(f'{k} {v}' for k, v in dropped.items())})")
    metadata = {
        "dataset": name,
        "scene": cfg.scene or "",
        "params": {
            "dataset": cfg.model_dump(mode="json"),
            "camera": params.camera.model_dump(mode="json"),
        },
        "source": {"files": [str(f) for f in foreign.files], "dropped": foreign.dropped},
    }
    with RecordingWriter(out, StereoRig.from_config(params.camera), metadata) as writer:
        for s in foreign.samples:
            writer.write_sample(
                s.index, s.split, s.displacement, cfg.rotation_center_mm, StereoFrame(s.images, s.stamp_ns), s.rig_pose
            )
    return out
