"""bounds: what the images and the robot allow in one scene (``bounds.<name>``).

Writes ``data/metrics/bounds/<name>.json`` (mm, deg)::

    {"crlb": {"left": {"tx": …, …, "rz": …}, "left+right": {…}},
     "servo_floor": {"tx": …, …, "rz": …},
     "check": {"step": {…}, "linearity": {…}, "linearity_tolerance": …, "saturated_pixels": {…},
               "rotation_center_mm": …, "servo_gain": …}}

``crlb``: the Cramér–Rao std bound of one capture's displacement at the reference, from the
left image and from the stereo pair (one lighting gain and offset shared by the pair);
``servo_floor``: the std that the robot's repeatability leaves at the experiment's final gain
with a perfect estimator. See :mod:`pipeline.bounds`.
"""

from __future__ import annotations

from pipeline import paths
from pipeline.bounds import axis_dict, final_servo_gain, pose_fisher_information, servo_floor
from pipeline.camera import StereoRig
from pipeline.config import Params
from pipeline.errors import BoundsError
from pipeline.geometry import AXES
from pipeline.io import Outputs, outputs
from pipeline.scenes import build_scene


def bounds(params: Params, name: str, out: Outputs | None = None) -> dict:
    """Write ``bounds.<name>``'s figures, into ``out`` (a caller's transaction) or on their own."""
    cfg = params.bound(name)
    center_mm = params.dataset(cfg.dataset).rotation_center_mm
    robot = params.robot
    try:
        gain = final_servo_gain(params.experiment(cfg.experiment).servo)
        floor = servo_floor(robot.repeatability_mm, robot.repeatability_deg, center_mm, gain)
    except BoundsError as err:
        raise BoundsError(f"bounds.{name}: experiments.{cfg.experiment}.{err}") from None
    try:
        info = pose_fisher_information(
            build_scene(params.scene(cfg.scene)),
            StereoRig.from_config(params.camera),
            params.sensor.noise_std_grey,
            center_mm,
            [getattr(cfg.steps, a) for a in AXES],
            cfg.linearity_tolerance,
        )
    except BoundsError as err:
        raise BoundsError(f"bounds.{name} (scene {cfg.scene!r}): {err}") from None
    result = {
        "crlb": {"left": axis_dict(info.std(["left"])), "left+right": axis_dict(info.std(["left", "right"]))},
        "servo_floor": axis_dict(floor),
        "check": {
            "step": axis_dict(info.steps),
            "linearity": axis_dict(info.linearity),
            "linearity_tolerance": cfg.linearity_tolerance,
            "saturated_pixels": info.saturated_pixels,
            "rotation_center_mm": center_mm,
            "servo_gain": gain,
        },
    }
    with outputs(out) as out:
        out.write_json(paths.bounds_metrics(name), result)
    return result
