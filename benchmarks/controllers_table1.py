"""IBVS and PBVS on table1's trials, outside the pipeline: final pose errors and convergence.

    python benchmarks/controllers_table1.py [--ratios 1 2 3] [--trials 100] [--out results.json]

Same scene (points4), simulated robot, sensor noise and robot repeatability as ``params.yaml``;
the reference images are the acquisition's reference frame (``datasets.points4``: the robot
seeded as ``acquire`` seeds it, captured at the reference pose before any move), and the start
poses and robot seed are ``experiments.table1``'s (drawn as ``evaluate`` draws them, within
ratio × the dataset's ±50 mm, ±3°). Each controller runs with its own robot from that seed.

The loop is ``pipeline.servo.run_trial``'s, minus the network: gain ``servo.gain``, the paper's
stopping rule on the change of the mean pixel offset (``stop_threshold``) with ``stall_moves``,
``max_moves``, and divergence when a point is lost, the view is lost, the image error grows
beyond ``divergence_factor`` × its start, or a step exceeds the safety limits. Errors are the
simulator's ground truth at the last image, over converged trials, as in ``pipeline.metrics``:
T (R) error = per trial the mean over the three axes of |error|, then mean ± std over trials.
Not a test; the figures depend only on the params (deterministic).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from contextlib import closing
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.camera import StereoRig  # noqa: E402
from pipeline.config import ServoConfig, load_params  # noqa: E402
from pipeline.controllers import PointIBVS, PointPBVS  # noqa: E402
from pipeline.descriptors.points import PointsDescriptor  # noqa: E402
from pipeline.errors import ControllerError, DescriptorError, NoViewError  # noqa: E402
from pipeline.geometry import AXES, pose_to_displacement, random_displacements  # noqa: E402
from pipeline.robots import robot_from_params  # noqa: E402
from pipeline.scenes import build_scene  # noqa: E402
from pipeline.servo import place_robot  # noqa: E402

CONTROLLERS = {
    "ibvs": dict(law="ibvs", cameras=("left",)),
    "ibvs_stereo": dict(law="ibvs", cameras=("left", "right")),
    "ibvs_current_pnp": dict(law="ibvs", cameras=("left",), interaction="current", current_depth="pnp"),
    "ibvs_mean_pnp": dict(law="ibvs", cameras=("left",), interaction="mean", current_depth="pnp"),
    "ibvs_mean_triangulation": dict(law="ibvs", cameras=("left",), interaction="mean", current_depth="triangulation"),
    "pbvs": dict(law="pbvs", cameras=("left",)),
    "pbvs_stereo": dict(law="pbvs", cameras=("left", "right")),
}


def build(name: str, reference_images, rig, points_mm, center_mm, descriptor):
    spec = dict(CONTROLLERS[name])
    law = spec.pop("law")
    if law == "ibvs":
        return PointIBVS(reference_images, rig, points_mm, descriptor=descriptor, **spec)
    return PointPBVS(reference_images, rig, points_mm, center_mm, descriptor=descriptor, **spec)


def run_trial(robot, controller, cfg: ServoConfig, center_mm: float) -> dict:
    """One trial of pipeline.servo.run_trial's loop with a controller in place of the network."""
    prev_mean = None
    last_change = float("inf")
    stalled = 0
    initial_error = None
    move = 0
    while True:
        truth = pose_to_displacement(robot.true_pose, center_mm)
        try:
            m = controller.measure(robot.capture())
            command = controller.command(m)
        except (NoViewError, DescriptorError) as err:
            return dict(status="diverged", reason=str(err), moves=move, final=truth, image_error_px=np.nan)
        change = abs(m.mean_offset - prev_mean) if prev_mean is not None else float("nan")
        if prev_mean is not None:
            stalled = stalled + 1 if change >= last_change else 0
            last_change = change
        if initial_error is None:
            initial_error = m.image_error
        settled = prev_mean is not None and (change < cfg.stop_threshold
                                              or (cfg.stall_moves and stalled >= cfg.stall_moves))
        out = dict(moves=move, final=truth, image_error_px=m.image_error)
        if not np.all(np.isfinite(command.vector)):
            return dict(out, status="diverged", reason="command is not finite")
        if move >= 2 and m.image_error > cfg.divergence_factor * max(initial_error, 1.0):
            return dict(out, status="diverged", reason="image error grew")
        if settled:
            return dict(out, status="converged", reason="")
        if move >= cfg.max_moves:
            return dict(out, status="max_moves", reason="")
        step = cfg.gain * command.vector * (-1.0 if command.kind == "displacement" else 1.0)
        if np.abs(step[:3]).max() > cfg.max_step_mm or np.abs(step[3:]).max() > cfg.max_step_deg:
            return dict(out, status="diverged", reason="step beyond the safety limits")
        try:
            robot.move_relative(command.move(cfg.gain, center_mm))
        except ControllerError as err:
            return dict(out, status="diverged", reason=str(err))
        prev_mean = m.mean_offset
        move += 1


def summarise(results: list[dict]) -> dict:
    ok = [r for r in results if r["status"] == "converged"]
    err = np.array([r["final"] for r in ok]).reshape(-1, 6)
    t = np.abs(err[:, :3]).mean(axis=1)
    r = np.abs(err[:, 3:]).mean(axis=1)

    def ms(x):
        return {"mean": round(float(np.mean(x)), 4), "std": round(float(np.std(x, ddof=1)), 4)} if len(x) > 1 else None

    return {
        "trials": len(results),
        "converged_fraction": len(ok) / len(results),
        "outcomes": {s: sum(x["status"] == s for x in results) for s in ("converged", "max_moves", "diverged")},
        "translation_error_mm": ms(t),
        "rotation_error_deg": ms(r),
        "image_error_px": ms([x["image_error_px"] for x in ok]),
        "movements": ms([x["moves"] for x in ok]),
        "final_error": {a: {"mean": round(float(err[:, i].mean()), 4),
                            "std": round(float(err[:, i].std(ddof=1)), 4),
                            "rms": round(float(np.sqrt(np.mean(err[:, i] ** 2))), 4)}
                        for i, a in enumerate(AXES)},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--ratios", type=float, nargs="+", default=None, help="default: table1's")
    ap.add_argument("--trials", type=int, default=None, help="default: table1's")
    ap.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=list(CONTROLLERS))
    ap.add_argument("--reference-seed", type=int, default=None,
                    help="seed the reference capture's robot with this instead of the acquisition's "
                         "(another one-off reference noise, to see how much of the error it sets)")
    ap.add_argument("--out", type=Path, default=None, help="write the summaries as JSON")
    args = ap.parse_args()

    params = load_params(args.params)
    exp = params.experiments["table1"]
    ds = params.datasets[params.models[exp.model].dataset]
    ratios = args.ratios or exp.ratios
    trials = args.trials or exp.trials
    center = ds.rotation_center_mm
    rig = StereoRig.from_config(params.camera)
    points_mm = build_scene(params.scene(exp.scene)).keypoints_mm()
    descriptor = PointsDescriptor.from_config(params.descriptors.points)

    # the acquisition's reference frame: acquire seeds its robot so, and captures before moving
    _, acquire_robot_seq = np.random.SeedSequence(ds.seed).spawn(2)
    reference_seed = (int(acquire_robot_seq.generate_state(1)[0]) if args.reference_seed is None
                      else args.reference_seed)
    reference = robot_from_params(params, ds.scene, seed=reference_seed).capture()
    # evaluate's start poses (all of table1's ratios, drawn in order) and robot seed
    pose_seq, robot_seq = np.random.SeedSequence(exp.seed).spawn(2)
    rng = np.random.default_rng(pose_seq)
    starts = {float(r): random_displacements(rng, exp.trials, r * ds.translation_mm, r * ds.rotation_deg)
              for r in exp.ratios}
    for r in ratios:
        if r not in starts:
            starts[r] = random_displacements(rng, exp.trials, r * ds.translation_mm, r * ds.rotation_deg)
    robot_seed = int(robot_seq.generate_state(1)[0])

    summary = {"params": str(args.params), "reference_robot_seed": reference_seed, "sensor": params.sensor.model_dump(mode="json"),
               "robot_repeatability": {"mm": params.robot.repeatability_mm, "deg": params.robot.repeatability_deg},
               "servo": exp.servo.model_dump(mode="json"), "controllers": {}}
    print(f"{'controller':26s} ratio  conv   T mm (mean ± std)   R deg (mean ± std)  moves   per-axis RMS "
          f"tx ty tz (mm) rx ry rz (deg)")
    for name in args.controllers:
        controller = build(name, reference.images, rig, points_mm, center, descriptor)
        summary["controllers"][name] = {}
        t0 = time.perf_counter()
        with closing(robot_from_params(params, exp.scene, seed=robot_seed)) as robot:
            for ratio in ratios:
                results = []
                for start in starts[float(ratio)][:trials]:
                    place_robot(robot, start, center)
                    results.append(run_trial(robot, controller, exp.servo, center))
                s = summarise(results)
                summary["controllers"][name][f"{ratio:g}"] = s
                t, rr, mv = s["translation_error_mm"], s["rotation_error_deg"], s["movements"]
                rms = " ".join(f"{s['final_error'][a]['rms']:.3f}" for a in AXES)
                print(f"{name:26s} {ratio:5g} {100 * s['converged_fraction']:5.0f}%  "
                      f"{t['mean']:.3f} ± {t['std']:.3f}      {rr['mean']:.4f} ± {rr['std']:.4f}   "
                      f"{mv['mean']:4.1f}   {rms}", flush=True)
        summary["controllers"][name]["seconds"] = round(time.perf_counter() - t0, 1)
    if args.out:
        args.out.write_text(json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    main()
