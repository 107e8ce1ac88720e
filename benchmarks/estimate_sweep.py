"""How smoothly an experiment's network reads the images near the reference: a pose sweep.

    python benchmarks/estimate_sweep.py EXPERIMENT [--axis ty] [--span 0.6] [--poses 25]
        [--captures 32] [--set scenes.valve.coverage_supersample=4]

Moves the simulated robot along one axis of the reference frame (``--span`` mm or degrees
either side, ``--poses`` poses), takes ``--captures`` captures at each pose (the sensor's
noise and lighting draws as in params) and prints the mean estimate of the experiment's
first-stage network (the reference subtraction as the experiment sets it), then its slope
along the axis and the RMS of the mean estimates about that straight line. With enough
captures the noise averages out, and what is left about the line is the renderer's and the
descriptor's fixed pattern — what no reference averaging removes. ``--set KEY=VALUE`` (a
``dvc exp run -S`` override) changes a params key for the images only (the network is the trained one): e.g. the
valve's ``coverage_supersample``. Not a test: docs/ablations.md quotes its figures.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.ablations.definitions import apply_overrides, parse_override
from pipeline.camera import StereoRig
from pipeline.config import parse_params
from pipeline.geometry import AXES
from pipeline.perturbations.scene import scene_for
from pipeline.robots.backends import RobotSettings, build_robot
from pipeline.servo.loop import place_robot
from pipeline.stages.setups import experiment_setup


def sweep(
    experiment: str, axis: str, span: float, poses: int, captures: int, assignments: list[str]
) -> tuple[np.ndarray, np.ndarray]:
    """The poses along ``axis`` and the mean estimate (poses, 6) at each."""
    data = yaml.safe_load(Path("params.yaml").read_text())
    params = parse_params(data)
    s = experiment_setup(params, experiment)  # the trained models, checked against params
    try:  # the same `-S` syntax and checks as ablations.yaml's variants
        changed = apply_overrides(data, [parse_override(a) for a in assignments])
    except ValueError as err:
        raise SystemExit(f"--set: {err}") from None
    images = parse_params(changed) if assignments else params
    exp = images.experiment(experiment)
    scene = (
        scene_for(
            images.scene(exp.scene),
            exp.perturbation,
            images.perturbation(exp.perturbation),
            StereoRig.from_config(images.camera),
            f"experiments.{experiment}",
        )
        if assignments
        else s.scene
    )
    positioner, center = s.models[0].controller, s.center_mm
    j = AXES.index(axis)
    values = np.linspace(-span, span, poses)
    means = []
    for k, value in enumerate(values):
        d = np.zeros(6)
        d[j] = value
        robot = build_robot(RobotSettings(images.robot, images.camera, images.sensor), k, scene)
        place_robot(robot, d, center)
        means.append(
            np.mean(
                [positioner.estimate(positioner.measure(robot.capture()).feature_error) for _ in range(captures)],
                axis=0,
            )
        )
    return values, np.array(means)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("experiment")
    ap.add_argument("--axis", default="ty", choices=AXES)
    ap.add_argument("--span", type=float, default=0.6, help="mm (tx, ty, tz) or degrees either side")
    ap.add_argument("--poses", type=int, default=25)
    ap.add_argument("--captures", type=int, default=32)
    ap.add_argument("--set", dest="assignments", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    values, means = sweep(args.experiment, args.axis, args.span, args.poses, args.captures, args.assignments)
    line = np.c_[np.ones_like(values), values]
    coef, *_ = np.linalg.lstsq(line, means, rcond=None)
    residual = means - line @ coef
    print(
        f"{args.experiment}, {args.axis} from {-args.span:g} to {args.span:g} ({args.poses} poses, "
        f"{args.captures} captures a pose{', ' + ', '.join(args.assignments) if args.assignments else ''})"
    )
    print("estimate axis:             " + "  ".join(f"{a:>6}" for a in AXES))
    print("slope d(estimate)/d(pose): " + "  ".join(f"{v:6.2f}" for v in coef[1]))
    print("RMS about the line:        " + "  ".join(f"{v:6.3f}" for v in residual.std(axis=0)))


if __name__ == "__main__":
    main()
