"""Benchmark the control-loop hot paths; prints the median (and p90) of repeated runs.

    python benchmarks/bench.py [--repeat 500]

Timed on one core (torch is pinned to one thread, as in training). Not a test: numbers
depend on the machine; the README quotes them for the 2-core CI machine.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

import cv2
import numpy as np
import torch

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.camera import StereoRig  # noqa: E402
from pipeline.config import load_params  # noqa: E402
from pipeline.descriptors import build_descriptor  # noqa: E402
from pipeline.geometry import displacement_to_pose, servo_move  # noqa: E402
from pipeline.model import nearest_distances, PoseRegressor, build_mlp  # noqa: E402
from pipeline.robots import robot_from_params  # noqa: E402
from pipeline.scenes import build_scene  # noqa: E402


def timeit(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    for _ in range(min(20, repeat)):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return statistics.median(times), times[int(0.9 * (len(times) - 1))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=500)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    args = ap.parse_args()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)  # "one core": OpenCV would otherwise spread a warp over both
    params = load_params(args.params)
    rig = StereoRig.from_config(params.camera)
    pose = displacement_to_pose([12, -7, 20, 1.0, -1.5, 2.0], 750.0)
    rows = []

    for scene_name in params.scenes:
        scene = build_scene(params.scene(scene_name))
        robot = robot_from_params(params, scene_name, seed=0)
        rows.append((f"render {scene_name}, stereo pair (radiance only)",
                     *timeit(lambda: [scene.render(rig.camera, pose @ rig.camera_in_rig(c)) for c in ("left", "right")],
                             args.repeat)))
        rows.append((f"capture {scene_name}, stereo pair (render + sensor)", *timeit(robot.capture, args.repeat)))

    for dataset, ds in params.datasets.items():
        robot = robot_from_params(params, ds.scene, seed=0)
        ref = robot.capture().images["left"]
        robot.move_relative(pose)
        img = robot.capture().images["left"]
        for name in ds.descriptors:
            desc = build_descriptor(name, params)
            state = desc.reference(ref)
            rows.append((f"descriptor {name} on {dataset}, one image", *timeit(lambda: desc.compute(img, state), args.repeat)))

    for model, cfg in params.models.items():
        desc = build_descriptor(cfg.descriptor, params)
        n_in = len(desc.columns) * len(cfg.cameras)
        reg = PoseRegressor(build_mlp(n_in, list(cfg.hidden), 6, cfg.activation), np.zeros(n_in), np.ones(n_in),
                            np.zeros(6), np.ones(6), input_columns=[str(i) for i in range(n_in)])
        x = np.random.default_rng(0).normal(size=n_in)
        rows.append((f"network {model} ({n_in}-{'-'.join(map(str, cfg.hidden))}-6), one estimate",
                     *timeit(lambda: reg.predict(x), args.repeat)))
    # The extrapolation check, once per settled trial: nearest of N standardised training inputs.
    for n_train, n_in in ((750, 20), (10_000, 20)):
        pts = np.random.default_rng(1).normal(size=(n_train, n_in)).astype(np.float32)
        q = np.random.default_rng(2).normal(size=(1, n_in))
        rows.append((f"extrapolation check, nearest of {n_train} training inputs ({n_in} wide)",
                     *timeit(lambda: nearest_distances(q, pts), args.repeat)))
    rows.append(("servo move command (pose algebra)",
                 *timeit(lambda: servo_move(np.array([1.0, 2, 3, 0.1, 0.2, 0.3]), 750.0), args.repeat)))

    width = max(len(r[0]) for r in rows)
    print(f"{'operation':<{width}}  median ms  p90 ms")
    for name, med, p90 in rows:
        print(f"{name:<{width}}  {med:9.3f}  {p90:6.3f}")


if __name__ == "__main__":
    main()
