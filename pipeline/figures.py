"""Figures for the README: what the network sees, and how a trial converges.

    python -m pipeline figures [EXPERIMENT ...]

For each experiment, replays its first trial (the same start pose and robot seed as
``evaluate``) and writes ``docs/images/<experiment>.png``: the reference, initial and final
images of each camera, 2× enlarged, with the descriptor drawn on them — reference in red,
current in green (points as X and +, Fourier contours, inertia axes with the reference axes'
end points as circles).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from pipeline.config import Params
from pipeline.descriptors import build_descriptor
from pipeline.io import atomic_path
from pipeline.model import PoseRegressor
from pipeline.robots import robot_from_params
from pipeline.servo import Positioner, place_robot, run_trial, run_two_stage
from pipeline.stages import paths

OUT_DIR = Path("docs/images")
SCALE = 2
RED, GREEN = (60, 60, 255), (60, 220, 60)  # BGR


def _draw(img: np.ndarray, descriptor, values: np.ndarray, color, reference: bool) -> None:
    """Draw a descriptor vector on a BGR image enlarged by SCALE (OpenCV, anti-aliased)."""
    def pt(p):
        return (int(round((p[0] + 0.5) * SCALE * 16 - 8)), int(round((p[1] + 0.5) * SCALE * 16 - 8)))

    v = np.asarray(values, dtype=np.float64)
    if descriptor.name in ("points", "correlation"):
        for p in v.reshape(-1, 2):
            s = 4 * 16
            c = pt(p)
            arms = (((-s, -s), (s, s)), ((-s, s), (s, -s))) if reference else (((-s, 0), (s, 0)), ((0, -s), (0, s)))
            for (a, b) in arms:
                cv2.line(img, (c[0] + a[0], c[1] + a[1]), (c[0] + b[0], c[1] + b[1]), color, 1, cv2.LINE_AA, 4)
    elif descriptor.name == "fourier":
        curve = np.array([pt(p) for p in descriptor.contour_from_values(v)], np.int32)
        cv2.polylines(img, [curve], True, color, 1, cv2.LINE_AA, 4)
    elif descriptor.name.startswith("moments"):
        ends = descriptor.inertia_axes_px(v)
        if ends is not None:
            if reference:
                for p in ends:
                    cv2.circle(img, pt(p), 4 * 16, color, 1, cv2.LINE_AA, 4)
            else:
                cv2.line(img, pt(ends[0]), pt(ends[1]), color, 1, cv2.LINE_AA, 4)
                cv2.line(img, pt(ends[2]), pt(ends[3]), color, 1, cv2.LINE_AA, 4)
        cv2.circle(img, pt(v[:2]), 2 * 16, color, -1, cv2.LINE_AA, 4)


def _panel(gray: np.ndarray, label: str) -> np.ndarray:
    img = cv2.resize(gray, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
    img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    cv2.putText(img, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 0), 1, cv2.LINE_AA)
    return img


def trial_figure(params: Params, experiment: str) -> np.ndarray:
    """Reference / initial / final images (rows: cameras) of the experiment's first trial, BGR."""
    from pipeline.stages.evaluate import initial_displacements

    exp = params.experiment(experiment)
    reg = PoseRegressor.load(paths.model_prefix(exp.model))
    pos = Positioner.from_regressor(reg, build_descriptor(reg.info["descriptor"], params))
    starts, robot_seed = initial_displacements(exp, reg)
    center = float(reg.info["rotation_center_mm"])
    robot = robot_from_params(params, exp.scene, seed=robot_seed)
    place_robot(robot, starts[0][1][0], center)
    fine_model = getattr(exp, "fine_model", None)
    if fine_model is not None:  # show the fine stage: its points, from hand-over to the end
        fine_reg = PoseRegressor.load(paths.model_prefix(fine_model))
        fine = Positioner.from_regressor(fine_reg, build_descriptor(fine_reg.info["descriptor"], params), "fine")
        result = run_two_stage(robot, pos, fine, exp.servo, exp.fine_servo, center)
        pos = fine
        steps = [s for s in result.steps if s.stage == "fine"]
        first, last = steps[0], steps[-1]
    else:
        result = run_trial(robot, pos, exp.servo, center)
        first, last = result.steps[0], result.steps[-1]
    descriptor = pos.descriptor
    reference_images = reg.reference_images if fine_model is None else fine_reg.reference_images
    rows = []
    for cam in pos.cameras:
        ref = _panel(reference_images[cam], f"reference ({cam})")
        _draw(ref, descriptor, pos.reference_values[cam], RED, True)
        panels = [ref]
        start_label = "initial" if fine_model is None else f"fine stage, move {first.move}"
        for step, label in ((first, start_label), (last, f"after {last.move} moves")):
            p = _panel(step.frame.images[cam], label)
            _draw(p, descriptor, pos.reference_values[cam], RED, True)
            if step.measurement is not None:
                _draw(p, descriptor, step.measurement.values[cam], GREEN, False)
            panels.append(p)
        rows.append(np.hstack(panels))
    return np.vstack(rows)


def write_figures(params: Params, experiments: list[str] | None = None) -> list[Path]:
    written = []
    for name in experiments or list(params.all_experiments()):
        img = trial_figure(params, name)
        ok, png = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, 9])
        out = OUT_DIR / f"{name}.png"
        with atomic_path(out) as tmp:
            tmp.write_bytes(png.tobytes())
        written.append(out)
    return written
