"""Benchmark the control-loop hot paths; prints the median (and p90) of repeated runs.

    python benchmarks/bench.py [--repeat 500] [--json FILE]

Timed on one core (torch and OpenCV are pinned to one thread, as in training). ``--json``
also writes ``{"<operation>": {"median_ms": x, "p90_ms": y}, ..., "machine": {...}}`` (the CPU,
the cores, the library versions, the load average at the end); the servo moves also
carry ``ratio_to_floor`` (and ``ratio_to_floor_with_noise_floor``), their median over their
primitives floor's, measured in the same run. Not a test: numbers depend on the
machine; the README quotes them for the 2-core CI machine.

Operations (the JSON keys):

- ``servo_move_moments_stereo``: what one stereo-moments servo move computes on a captured
  cylinder-head pair, through the servo's own code (``NeuralPositioner.measure`` + ``command``):
  the moments descriptor of the left and right 128 × 128 images and the ensemble of K
  20-50-6 networks (``networks`` in params, the spread included);
  ``servo_move_moments_stereo_valve`` the same on a valve pair (20-30-6);
- ``primitives_floor_moments_stereo``: the OpenCV / numpy primitives such a move needs, timed
  in the same run, call for call in turn with the move (so that both see the same load): for
  each image its float32 conversion, a Prewitt gradient (two
  ``cv2.filter2D``), its magnitude (``cv2.magnitude``), its normalisation by its mean
  (``cv2.mean``, an in-place scaling) and ``cv2.moments``; then a 20-50-6 tanh MLP forward
  in plain numpy (float64, as ``PoseRegressor.predict``), the model's K networks stacked
  into one forward and averaged;
  ``primitives_floor_moments_stereo_noise_floor`` adds the noise floor's median
  (``np.partition``) and subtraction, which the default params ask for;
  ``servo_move_moments_stereo_no_noise_floor`` is the move with ``descriptors.moments.noise_floor``
  0, whose ``ratio_to_floor`` compares like with like (neither has the noise floor), as the
  default move's ``ratio_to_floor_with_noise_floor`` does;
- ``pose_algebra_move``: the pose algebra the servo loop does per move
  (``pose_to_displacement`` of the true pose, ``geometry.servo_move``);
  ``sim_robot_move_algebra`` what the simulated robot adds (executing the move with its
  repeatability error, and the two camera poses of the next capture);
- ``trial_<experiment>``: one whole servo trial of the experiment (its first start pose: the
  robot placed, every capture, descriptor, estimate and move, the outcome), on one core;
  ``trial_recorded_<experiment>`` the same trial with its Rerun recording written to a part
  file, as evaluate writes it (``pipeline.viz.trials``), timed in turn with the first, which
  also carries ``recording_share`` (the recording's part of the recorded trial). Each is
  repeated ``--repeat`` / 25 times (at least 5): a trial takes tens of milliseconds;
- ``render_<scene>_stereo``, ``capture_<scene>_stereo``, ``descriptor_<name>_<dataset>``,
  ``network_<model>``, ``extrapolation_check_<n>x<d>``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import torch
from threadpoolctl import threadpool_info, threadpool_limits

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import runner  # noqa: E402
from pipeline.camera import StereoRig  # noqa: E402
from pipeline.config import load_params  # noqa: E402
from pipeline.controllers.neural import NeuralPositioner  # noqa: E402
from pipeline.descriptors.moments import PREWITT_X, PREWITT_Y  # noqa: E402
from pipeline.geometry import displacement_to_pose, pose_to_displacement, servo_move  # noqa: E402
from pipeline.model import Network, PoseRegressor, nearest_distances  # noqa: E402
from pipeline.robots.backends import RobotSettings, build_robot  # noqa: E402
from pipeline.scenes import build_scene  # noqa: E402
from pipeline.stages.setups import experiment_setup  # noqa: E402
from pipeline.training import build_mlp, layer_weights  # noqa: E402
from pipeline.viz.trials import TrialRecorder  # noqa: E402

POSE = [12, -7, 20, 1.0, -1.5, 2.0]  # a typical displacement of the ±25 mm, ±15° range (mm, deg)


def machine() -> dict[str, object]:
    """What the figures were taken on: the CPU, the cores, and the libraries whose kernels they time.

    numpy's partition (the noise floor's median) and sorts, OpenCV's filters and the BLAS pick
    their SIMD kernels by CPU at run time: the same code on another CPU of as many cores can
    differ by a few times in one primitive (docs/speed.md).
    """
    cpu = platform.processor() or platform.machine()
    try:  # Linux: the first core's name, family and model (a virtual machine's name may be generic)
        info: dict[str, str] = {}
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if not key.strip():
                break
            info.setdefault(key.strip(), value.strip())
        if "model name" in info:
            cpu = f"{info['model name']} (family {info.get('cpu family')}, model {info.get('model')}" + (
                ", avx512f)" if "avx512f" in info.get("flags", "").split() else ")"
            )
    except OSError:
        pass
    blas = [
        f"{i.get('internal_api')} {i.get('version')} ({i.get('architecture')})"
        for i in threadpool_info()
        if i.get("user_api") == "blas"
    ]
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "opencv": cv2.__version__,
        "torch": torch.__version__,
        "blas": ", ".join(blas) or None,
    }


def timeit(fn: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Median and 90th percentile (ms) of ``repeat`` calls, after a warm-up."""
    for _ in range(min(20, repeat)):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return statistics.median(times), times[int(0.9 * (len(times) - 1))]


def timeit_interleaved(fns: list[Callable[[], object]], repeat: int) -> list[tuple[float, float]]:
    """:func:`timeit` of several calls taken in turn, so that they share the machine's load."""
    for _ in range(min(20, repeat)):
        for fn in fns:
            fn()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeat):
        for fn, ts in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            ts.append((time.perf_counter() - t0) * 1e3)
    out = []
    for ts in times:
        ts.sort()
        out.append((statistics.median(ts), ts[int(0.9 * (len(ts) - 1))]))
    return out


def regressor(n_in: int, hidden: list[int], activation: str, networks: int = 1) -> PoseRegressor:
    """An ensemble of the model's shape (weights from a fixed seed: the timing does not depend on them)."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    members = [
        Network(
            layer_weights(build_mlp(n_in, hidden, 6, activation)),
            activation,
            rng.normal(size=n_in),
            rng.uniform(0.5, 2, n_in),
            rng.normal(size=6),
            rng.uniform(0.5, 2, 6),
        )
        for _ in range(networks)
    ]
    return PoseRegressor(members, input_columns=[str(i) for i in range(n_in)])


def stereo_positioner(params, model: str) -> tuple[NeuralPositioner, object]:
    """The servo's positioner for ``model`` and a stereo frame of its scene at :data:`POSE`."""
    cfg = params.models[model]
    ds = params.datasets[cfg.dataset]
    desc = params.descriptor(cfg.descriptor)
    robot = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 0, scene_settings=params.scene(ds.scene)
    )
    ref = robot.capture()
    states = {c: desc.reference(ref.images[c]) for c in cfg.cameras}
    values = {c: desc.compute(ref.images[c], states[c]) for c in cfg.cameras}
    robot.move_relative(displacement_to_pose(POSE, ds.rotation_center_mm))
    frame = robot.capture()
    n_in = len(desc.columns) * len(cfg.cameras)
    positioner = NeuralPositioner(
        regressor(n_in, list(cfg.hidden), cfg.activation, cfg.networks),
        desc,
        tuple(cfg.cameras),
        states,
        values,
        subtract_reference=False,
    )
    return positioner, frame


def primitives_floor(
    images: list[np.ndarray], hidden: int, n_in: int, noise_floor: float = 0.0, networks: int = 1
) -> Callable[[], object]:
    """The OpenCV / numpy primitives of one stereo-moments move (see the module docstring).

    ``noise_floor > 0`` adds what the project's ``descriptors.moments.noise_floor`` asks for:
    the median of every other pixel's magnitude (``np.partition``) and ``max(g - floor, 0)``.
    """
    rng = np.random.default_rng(0)
    w1, b1 = rng.normal(size=(n_in, hidden)), rng.normal(size=hidden)
    w2, b2 = rng.normal(size=(hidden, 6)), rng.normal(size=6)
    in_mean, in_std, out_mean, out_std = rng.normal(size=n_in), np.ones(n_in), rng.normal(size=6), np.ones(6)
    x = rng.normal(size=n_in)
    # an ensemble's K networks as one stacked forward (the least a K-network estimate costs)
    w1k, b1k = np.tile(w1, (1, networks)), np.tile(b1, networks)
    w2k = np.kron(np.eye(networks), w2)

    def run() -> object:
        out = []
        for img in images:
            f = img.astype(np.float32)
            gx = cv2.filter2D(f, cv2.CV_32F, PREWITT_X, borderType=cv2.BORDER_REPLICATE)
            gy = cv2.filter2D(f, cv2.CV_32F, PREWITT_Y, borderType=cv2.BORDER_REPLICATE)
            g = cv2.magnitude(gx, gy)
            if noise_floor > 0:
                sub = g[::2, ::2].reshape(-1)  # a copy
                sub.partition(sub.size // 2)
                np.subtract(g, np.float32(noise_floor * sub[sub.size // 2]), out=g)
                np.maximum(g, np.float32(0.0), out=g)
            g *= np.float32(1.0 / cv2.mean(g)[0])
            out.append(cv2.moments(g))
        z = (x - in_mean) / in_std
        y = (np.tanh(z @ w1k + b1k) @ w2k).reshape(networks, 6) + b2
        return out, (y * out_std + out_mean).mean(axis=0)

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=500)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures to this JSON file")
    ap.add_argument("--only", default=None, help="time only the operations whose key contains this")
    args = ap.parse_args()
    torch.set_num_threads(1)
    cv2.setNumThreads(1)  # "one core": OpenCV would otherwise spread a warp over both
    threadpool_limits(1)  # and numpy's BLAS, as in the pipeline's worker processes
    params = load_params(args.params)
    rig = StereoRig.from_config(params.camera)
    rows: list[tuple[str, str, float, float]] = []

    def row(key: str, label: str, fn: Callable[[], object]) -> None:
        if args.only is None or args.only in key:
            rows.append((key, label, *timeit(fn, args.repeat)))

    # -- the stereo-moments servo move and its primitives floor, side by side -----------------
    # The move and its floors are timed in turn, call by call, so that their ratio holds under load.
    # The default descriptor subtracts a noise floor, which the plain floor leaves out: the same
    # move without it (descriptors.moments.noise_floor 0, the paper literally) is timed beside it.
    moments = params.descriptors.moments
    no_noise_floor = params.model_copy(
        update={
            "descriptors": params.descriptors.model_copy(
                update={"moments": moments.model_copy(update={"noise_floor": 0.0})}
            )
        }
    )
    for model, suffix in (("cylinder_head_moments", ""), ("valve_moments", "_valve")):
        positioner, frame = stereo_positioner(params, model)
        plain, _ = stereo_positioner(no_noise_floor, model)
        cfg = params.models[model]
        images = [frame.images[c] for c in positioner.cameras]
        trio = [
            (
                f"servo_move_moments_stereo{suffix}",
                f"servo move {model}: 2 descriptors + {cfg.networks} networks ({20}-{cfg.hidden[0]}-6)",
                lambda p=positioner, f=frame: p.command(p.measure(f)),
            ),
            (
                f"servo_move_moments_stereo_no_noise_floor{suffix}",
                "  the same move without the noise floor (noise_floor: 0)",
                lambda p=plain, f=frame: p.command(p.measure(f)),
            ),
            (
                f"primitives_floor_moments_stereo{suffix}",
                "  its primitives floor (OpenCV gradient, moments; numpy MLP)",
                primitives_floor(images, cfg.hidden[0], 20, networks=cfg.networks),
            ),
            (
                f"primitives_floor_moments_stereo_noise_floor{suffix}",
                "  the same with the noise floor's median and subtraction",
                primitives_floor(images, cfg.hidden[0], 20, params.descriptors.moments.noise_floor, cfg.networks),
            ),
        ]
        trio = [t for t in trio if args.only is None or args.only in t[0]]
        for (key, label, _), stats in zip(trio, timeit_interleaved([t[2] for t in trio], args.repeat)):
            rows.append((key, label, *stats))

    # -- pose algebra ---------------------------------------------------------------------------
    center = 550.0
    truth = displacement_to_pose(POSE, center)
    estimate = np.array(POSE, dtype=np.float64) * 0.9

    def pose_algebra_move() -> object:
        return pose_to_displacement(truth, center), servo_move(estimate, center, 1.0)

    row("pose_algebra_move", "servo loop pose algebra per move (truth, move command)", pose_algebra_move)
    sim = build_robot(
        RobotSettings(params.robot, params.camera, params.sensor), 0, scene_settings=params.scene("cylinder_head")
    )
    motion = servo_move(estimate, center, 1.0)
    back = motion.inverse()

    def sim_move() -> object:
        sim.move_relative(motion)
        sim.move_relative(back)  # stay near the same pose whatever the repeat count
        return [sim.true_pose @ rig.camera_in_rig(c) for c in ("left", "right")]

    row("sim_robot_move_algebra", "sim robot: execute 2 moves + camera poses of a capture", sim_move)

    # -- a whole servo trial, with and without its recording ------------------------------------
    for experiment in ("table1", "table3_valve", "table4"):
        keys = (f"trial_{experiment}", f"trial_recorded_{experiment}")
        if args.only is not None and not any(args.only in k for k in keys):
            continue
        s = experiment_setup(params, experiment)
        start = runner.starts(s)[0]
        with tempfile.TemporaryDirectory() as parts:
            recorder = TrialRecorder.in_worker(Path(parts), experiment, [m.controller for m in s.models], s.rig)
            pair = [
                lambda s=s, t=start: runner.run_one(s, t, None),
                lambda s=s, t=start, r=recorder: runner.run_one(s, t, r),
            ]
            stats = timeit_interleaved(pair, max(5, args.repeat // 25))
        moves = len(runner.run_one(s, start, None))
        rows.append((keys[0], f"servo trial {experiment} ({moves} captures), not recorded", *stats[0]))
        rows.append((keys[1], "  the same trial with its Rerun recording (a part file)", *stats[1]))

    # -- rendering and capture ------------------------------------------------------------------
    pose = displacement_to_pose(POSE, 750.0)
    for scene_name in params.scenes:
        scene = build_scene(params.scene(scene_name))
        robot = build_robot(
            RobotSettings(params.robot, params.camera, params.sensor), 0, scene_settings=params.scene(scene_name)
        )
        scene_pose = displacement_to_pose(POSE, 750.0 if scene_name == "points4" else 550.0)
        row(
            f"render_{scene_name}_stereo",
            f"render {scene_name}, stereo pair (radiance only)",
            lambda s=scene, p=scene_pose: [s.render(rig.camera, p @ rig.camera_in_rig(c)) for c in ("left", "right")],
        )
        robot.move_relative(scene_pose)
        row(f"capture_{scene_name}_stereo", f"capture {scene_name}, stereo pair (render + sensor)", robot.capture)

    # -- descriptors, networks, the extrapolation check ---------------------------------------------
    for dataset, ds in params.datasets.items():
        robot = build_robot(
            RobotSettings(params.robot, params.camera, params.sensor), 0, scene_settings=params.scene(ds.scene)
        )
        ref = robot.capture().images["left"]
        robot.move_relative(pose)
        img = robot.capture().images["left"]
        for name in ds.descriptors:
            desc = params.descriptor(name)
            state = desc.reference(ref)
            row(
                f"descriptor_{name}_{dataset}",
                f"descriptor {name} on {dataset}, one image",
                lambda d=desc, s=state, i=img: d.compute(i, s),
            )

    for model, cfg in params.models.items():
        desc = params.descriptor(cfg.descriptor)
        n_in = len(desc.columns) * len(cfg.cameras)
        reg = regressor(n_in, list(cfg.hidden), cfg.activation, cfg.networks)
        x = np.random.default_rng(0).normal(size=n_in)
        row(
            f"network_{model}",
            f"ensemble {model} ({cfg.networks} × {n_in}-{'-'.join(map(str, cfg.hidden))}-6), one estimate",
            lambda r=reg, v=x: r.predict(v),
        )
    # The extrapolation check, once per settled trial: nearest of N standardised training inputs.
    for n_train, n_in in ((750, 20), (10_000, 20)):
        pts = np.random.default_rng(1).normal(size=(n_train, n_in)).astype(np.float32)
        q = np.random.default_rng(2).normal(size=(1, n_in))
        row(
            f"extrapolation_check_{n_train}x{n_in}",
            f"extrapolation check, nearest of {n_train} training inputs ({n_in} wide)",
            lambda p=pts, v=q: nearest_distances(v, p),
        )

    width = max(len(r[1]) for r in rows)
    print(f"{'operation':<{width}}  median ms  p90 ms")
    for _, label, med, p90 in rows:
        print(f"{label:<{width}}  {med:9.3f}  {p90:6.3f}")
    out: dict[str, dict[str, float]] = {
        key: {"median_ms": round(med, 5), "p90_ms": round(p90, 5)} for key, _, med, p90 in rows
    }
    for suffix, scene in (("", "cylinder head"), ("_valve", "valve")):
        move = out.get(f"servo_move_moments_stereo{suffix}")
        floor = out.get(f"primitives_floor_moments_stereo{suffix}")
        with_nf = out.get(f"primitives_floor_moments_stereo_noise_floor{suffix}")
        plain = out.get(f"servo_move_moments_stereo_no_noise_floor{suffix}")
        if move and floor:
            move["ratio_to_floor"] = round(move["median_ms"] / floor["median_ms"], 3)
            line = f"servo move ({scene}) / its primitives floor: {move['ratio_to_floor']:.2f}"
            if with_nf:
                move["ratio_to_floor_with_noise_floor"] = round(move["median_ms"] / with_nf["median_ms"], 3)
                line += f" (with the noise floor's primitives: {move['ratio_to_floor_with_noise_floor']:.2f})"
            print(line)
        if plain and floor:  # like for like: neither has the noise floor
            plain["ratio_to_floor"] = round(plain["median_ms"] / floor["median_ms"], 3)
            print(f"servo move ({scene}) without the noise floor / the primitives floor: {plain['ratio_to_floor']:.2f}")
    for key in [k for k in out if k.startswith("trial_recorded_")]:
        plain = out.get("trial_" + key.removeprefix("trial_recorded_"))
        if plain:
            share = 1.0 - plain["median_ms"] / out[key]["median_ms"]
            out[key]["recording_share"] = round(share, 3)
            experiment = key.removeprefix("trial_recorded_")
            print(f"{experiment}: the recording is {100 * share:.0f} % of a recorded trial")
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    about = machine()
    print("machine: " + ", ".join(f"{k} {v}" for k, v in about.items()))
    if args.json:  # "machine" is the one key that is not an operation
        args.json.write_text(
            json.dumps({**out, "machine": {**about, "load_average_1min": round(os.getloadavg()[0], 2)}}, indent=2)
            + "\n"
        )


if __name__ == "__main__":
    main()
