"""acquire: drive the robot to random poses around the reference and record each view.

Writes ``recordings/acquire/<dataset>.mcap``: the reference frame (sample 0), then
``train`` and ``test`` samples at displacements uniform within ``±translation_mm`` and
``±rotation_deg`` per axis (paper section 2.2: 1000 / 250 within ±50 mm, ±3°).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tqdm import tqdm

from pipeline.camera import StereoRig
from pipeline.config import Params
from pipeline.geometry import displacement_to_pose, move_between, pose_to_displacement, random_displacements
from pipeline.recording import RecordingWriter
from pipeline.robots import robot_from_params
from pipeline.stages import paths


def acquire(params: Params, dataset: str, out: Path | None = None, progress: bool = True) -> Path:
    ds = params.dataset(dataset)
    out = out or paths.recording(dataset)
    pose_seq, robot_seq = np.random.SeedSequence(ds.seed).spawn(2)
    rng = np.random.default_rng(pose_seq)
    train = random_displacements(rng, ds.train, ds.translation_mm, ds.rotation_deg)
    test = random_displacements(rng, ds.test, ds.translation_mm, ds.rotation_deg)
    plan = [("reference", np.zeros(6))] + [("train", d) for d in train] + [("test", d) for d in test]

    robot_seed = int(robot_seq.generate_state(1)[0])
    robot = robot_from_params(params, ds.scene, seed=robot_seed)
    rig = StereoRig.from_config(params.camera)
    center = ds.rotation_center_mm
    metadata = {
        "dataset": dataset,
        "scene": ds.scene,
        "params": {
            "dataset": ds.model_dump(mode="json"),
            "scene": params.scene(ds.scene).model_dump(mode="json"),
            "camera": params.camera.model_dump(mode="json"),
            "sensor": params.sensor.model_dump(mode="json"),
            "robot": params.robot.model_dump(mode="json"),
        },
    }
    commanded = displacement_to_pose(np.zeros(6), center)
    with RecordingWriter(out, rig, metadata) as writer:
        for index, (split, d) in enumerate(tqdm(plan, desc=f"acquire {dataset}", unit="pose",
                                                disable=not progress, mininterval=0.5)):
            target = displacement_to_pose(d, center)
            if index > 0:
                current = robot.pose() or commanded
                robot.move_relative(move_between(current, target))
                commanded = target
            frame = robot.capture()
            reported = robot.pose()
            label = pose_to_displacement(reported, center) if reported is not None else d
            if split == "reference":
                label = np.zeros(6)
            writer.write_sample(index, split, label, center, frame, reported)
    return out
