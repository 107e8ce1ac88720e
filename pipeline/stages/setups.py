"""What the trial stages share, built from params: each part gets the sections it uses.

evaluate, domain and the report's figures run servo trials. The runner
(:mod:`pipeline.runner`), the positioners, the robot and the perturbed scene take typed
sections; this module picks them out of :class:`Params`. The positioners come from
:mod:`pipeline.stages.positioners`; track builds its own setup the same way.
"""

from __future__ import annotations

from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np

from pipeline.camera import StereoRig
from pipeline.config import Params, TwoStageExperimentConfig
from pipeline.controllers.loading import LoadedModel
from pipeline.errors import ModelError, ParamsError
from pipeline.perturbations.scene import scene_for
from pipeline.robots.backends import RobotSettings, build_robot
from pipeline.runner import Setup
from pipeline.stages.positioners import checked_positioner


def experiment_setup(params: Params, experiment: str) -> Setup:
    """Load the experiment's models (checked against params) and build its scene."""
    exp = params.experiment(experiment)
    fine_model = getattr(exp, "fine_model", None)
    names = [exp.model] + ([fine_model] if fine_model else [])
    configs = [exp.servo]
    if fine_model:
        assert isinstance(exp, TwoStageExperimentConfig)  # only a two-stage experiment has a fine model
        configs.append(exp.fine_servo)
    stages = ["coarse", "fine"] if fine_model else ["coarse"]
    models = [
        checked_positioner(params, m, exp.scene, stage=s, subtract_reference=c.subtract_reference_estimate)
        for m, s, c in zip(names, stages, configs)
    ]
    for m in models[1:]:
        if m.rotation_center_mm != models[0].rotation_center_mm:
            raise ModelError(
                f"two_stage_experiments.{experiment}: models {names[0]} and {m.name} turn about "
                f"different centres ({models[0].rotation_center_mm} and {m.rotation_center_mm} mm)"
            )
    section = "two_stage_experiments" if fine_model else "experiments"
    perturbation = params.perturbation_for(section, experiment)
    for m, c, key in zip(models, configs, ("servo", "fine_servo")):
        if c.stop_rule == "cost_change" and m.info.controller == "neural":
            raise ParamsError(
                f"{section}.{experiment}.{key}.stop_rule: cost_change needs a law with a cost of its "
                f"own; {m.name} is a network (use mean_offset_change)"
            )
    sim = params.robot.backend == "sim"
    rig = StereoRig.from_config(params.camera)
    where = f"experiments.{experiment}"
    scene = scene_for(params.scene(exp.scene), exp.perturbation, perturbation, rig, where) if sim else None
    robot = RobotSettings(params.robot, params.camera, params.sensor)
    if exp.reference == "scene":
        frames = scene_reference_frames(robot, exp.seed, scene, experiment)
        models = [_with_scene_reference(m, frames, experiment) for m in models]
    # The scene's 3-D points are drawn in the viewer; only the simulator is known to show them.
    return Setup(
        experiment,
        exp,
        models,
        configs,
        scene,
        rig,
        scene.keypoints_mm() if scene is not None else None,
        robot,
        params.arrival,
        perturbation,
        hand_over=getattr(exp, "hand_over", "converged"),
        hand_over_agreement=getattr(exp, "hand_over_agreement", None),
        rebuild=partial(experiment_setup, params, experiment),
    )


REFERENCE_FRAMES = 16  # captures at the reference pose an experiment's scene reference is taken from


def scene_reference_frames(robot: RobotSettings, seed: int, scene: Any, experiment: str) -> list[dict[str, np.ndarray]]:
    """``REFERENCE_FRAMES`` stereo captures at the reference pose in the trials' scene, by a robot
    of their own (a third stream of the experiment's ``seed``): what ``reference: scene`` takes
    the positioners' references from."""
    if robot.robot.backend != "sim":
        raise ModelError(
            f"experiments.{experiment}.reference: 'scene' is taken by the simulator; a real robot's "
            f"reference is its dataset's (reference: model)"
        )
    robot_seed = int(np.random.SeedSequence(seed).spawn(3)[2].generate_state(1)[0])
    device = build_robot(robot, robot_seed, scene)
    try:
        return [dict(device.capture().images) for _ in range(REFERENCE_FRAMES)]
    finally:
        device.close()


def _with_scene_reference(m: LoadedModel, frames: list[dict[str, np.ndarray]], experiment: str) -> LoadedModel:
    take = getattr(m.controller, "with_reference", None)
    if take is None:
        raise ModelError(
            f"experiments.{experiment}.reference: the {m.info.controller} controller of {m.name} "
            f"cannot take its reference from the scene"
        )
    return replace(m, controller=take(frames), reference_images={c: frames[0][c] for c in m.reference_images})
