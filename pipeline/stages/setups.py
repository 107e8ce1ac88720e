"""What the trial stages share, built from params: each part gets the sections it uses.

evaluate, domain and the report's figures run servo trials. The runner
(:mod:`pipeline.runner`), the positioners, the robot and the perturbed scene take typed
sections; this module picks them out of :class:`Params`. The positioners come from
:mod:`pipeline.stages.positioners`; track builds its own setup the same way.
"""

from __future__ import annotations

from functools import partial

from pipeline.camera import StereoRig
from pipeline.config import Params, TwoStageExperimentConfig
from pipeline.errors import ModelError, ParamsError
from pipeline.perturbations.scene import scene_for
from pipeline.robots.backends import RobotSettings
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
    # The scene's 3-D points are drawn in the viewer; only the simulator is known to show them.
    return Setup(
        experiment,
        exp,
        models,
        configs,
        scene,
        rig,
        scene.keypoints_mm() if scene is not None else None,
        RobotSettings(params.robot, params.camera, params.sensor),
        params.arrival,
        perturbation,
        getattr(exp, "hand_over", "converged"),
        partial(experiment_setup, params, experiment),
    )
