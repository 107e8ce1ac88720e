"""A controller's free settings, swept on calibration starts: how the peers' settings are chosen.

    python benchmarks/peer_sweep.py EXPERIMENT [--vary KEY=[V1, V2, …] …] [--set KEY=VALUE …]
        [--trials 40] [--seed SEED] [--ratios 1] [--budgets 10 20 30] [--pick]

Runs the experiment's trials (the evaluate loop, :mod:`pipeline.runner`) for every
combination of the ``--vary`` values, on calibration starts: ``--trials`` start poses a ratio
drawn from ``--seed`` (default: the experiment's seed + 1000, so never its test starts), the
last stage allowed the largest budget's moves. Each row gives the figures at each budget and
at convergence (:func:`pipeline.metrics.stopped_at`, as the domain stage does): converged and
arrived (params' ``arrival`` box) fractions, T and R RMS of the converged, the worst axis's
RMS, the mean moves, and the controllers' compute a look (measure + command, this process,
one BLAS thread; wall clock, so a figure of the machine's load as much as of the law).

KEY is a params key as ``dvc exp run -S`` writes it: ``experiments.<e>.servo.gain``,
``two_stage_experiments.<e>.fine_servo.settle_gain``, ``servo.cost_change_threshold``, or a
peer's law option ``analytic_models.<m>.mu`` / ``.feature`` / ``.interaction`` (the peer is
rebuilt in memory from its model file; options that change what ``build`` stores are
refused: rebuild them with ``python -m pipeline build``). ``--pick`` names the setting the
rule of docs/peers.md prefers, on the first ratio: the most trials arrived, summed over the
budgets and at convergence (a law that gets there sooner, and whose rule stops it there,
scores more), every setting within two trials' worth of the most counted as tied; of those,
the smallest worst-axis RMS (mm and deg counted alike) averaged over the budgets and at
convergence, then the most converged, summed alike. ``--rescore FILE`` applies that rule to a table this script
printed; ``--summary FILE`` prints it a row a setting (arrived, converged and the worst axis
at each budget), the form docs/peers.md quotes.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline import paths, runner
from pipeline.config import parse_params, read_yaml
from pipeline.controllers import CONTROLLERS, LoadedModel
from pipeline.controllers.reference import load_controller_files
from pipeline.geometry import AXES
from pipeline.metrics import stopped_at, summarise_trials
from pipeline.stages.domain import _with_starts
from pipeline.stages.setups import experiment_setup

# law options a peer's model file does not depend on: the sweep rebuilds the peer in memory
IN_MEMORY = {"photometric": {"mu", "feature"}, "ibvs": {"interaction", "current_depth"}, "pbvs": set()}
CALIBRATION_SEED_OFFSET = 1000


class Timing:
    """A recorder for :func:`pipeline.runner.run_one` that keeps each look's compute time."""

    live = False
    parts = None

    def __init__(self) -> None:
        self.ms: list[float] = []

    def start_trial(self, **_: Any) -> None:
        pass

    def log_step(self, step: Any) -> None:
        if step.estimate is not None:
            self.ms.append(step.compute_ms)

    def end_trial(self, _: Any) -> None:
        pass


def set_key(data: dict, key: str, value: Any) -> None:
    """Set ``key`` (dotted) in the params mapping; its parent must exist (a missing leaf is added)."""
    *parents, leaf = key.split(".")
    node: Any = data
    for i, part in enumerate(parents):
        if not isinstance(node, dict) or part not in node:
            raise SystemExit(f"{key}: params.yaml has no {'.'.join(parents[: i + 1])}")
        node = node[part]
    if not isinstance(node, dict):
        raise SystemExit(f"{key}: params.yaml's {'.'.join(parents)} is not a mapping")
    node[leaf] = value


def _assignment(text: str) -> tuple[str, Any]:
    key, sep, raw = text.partition("=")
    if not sep or not key or not raw:
        raise SystemExit(f"{text!r}: expected KEY=VALUE")
    return key.strip(), yaml.safe_load(raw)


def peer_overrides(experiment: str, params: Any, assignments: dict[str, Any]) -> tuple[dict, dict]:
    """Split the assignments into those of the experiment's peers' law options and the rest."""
    exp = params.experiment(experiment)
    models = [exp.model] + ([exp.fine_model] if getattr(exp, "fine_model", None) else [])
    laws: dict[str, dict[str, Any]] = {}
    rest = {}
    for key, value in assignments.items():
        parts = key.split(".")
        if parts[0] == "analytic_models":
            if len(parts) != 3 or parts[1] not in models:
                raise SystemExit(f"{key}: not a law option of {experiment}'s models {models}")
            kind = params.model(parts[1]).controller
            if parts[2] not in IN_MEMORY[kind]:
                raise SystemExit(
                    f"{key}: {kind}'s {parts[2]} changes its model file; set it in params.yaml and "
                    f"rebuild (python -m pipeline build), the sweep varies only {sorted(IN_MEMORY[kind])}"
                )
            laws.setdefault(parts[1], {})[parts[2]] = value
        else:
            rest[key] = value
    return laws, rest


def with_laws(s: runner.Setup, laws: dict[str, dict[str, Any]]) -> runner.Setup:
    """The setup with each named peer rebuilt from its model file with the given law options."""
    for i, m in enumerate(s.models):
        if m.name not in laws:
            continue
        info, arrays = load_controller_files(paths.model_prefix(m.name))
        info = {**info, "settings": {**info["settings"], **laws[m.name]}}
        descriptor = getattr(m.controller, "descriptor", None)
        trackers = getattr(m.controller, "_trackers", None)
        if descriptor is None and trackers:
            descriptor = next(iter(trackers.values())).descriptor
        controller = CONTROLLERS[info["controller"]].target.from_model(info, arrays, descriptor, m.controller.stage)
        if hasattr(m.controller, "reference_residual_q99"):
            controller.reference_residual_q99 = m.controller.reference_residual_q99
        s.models[i] = LoadedModel(m.name, controller, m.info, m.reference_images)
    return s


def figures(table: pl.DataFrame) -> dict[str, Any]:
    st = summarise_trials(table)
    rms = [st["final_error"][a]["rms"] for a in AXES]
    return {
        "converged": st["converged_fraction"],
        "arrived": st["arrived_fraction"],
        "T": st["translation_norm_mm"]["rms"],
        "R": st["rotation_angle_deg"]["rms"],
        "worst": max((v for v in rms if v is not None), default=None),
        "moves": st["movements"]["mean"],
        "outcomes": {k: v for k, v in st["outcomes"].items() if v},
    }


def run_point(
    experiment: str, data: dict, assignments: dict[str, Any], trials: int, seed: int, ratios, budgets
) -> dict[str, Any]:
    from threadpoolctl import threadpool_limits

    base = parse_params(data)
    laws, rest = peer_overrides(experiment, base, assignments)
    changed = yaml.safe_load(yaml.safe_dump(data))
    for key, value in rest.items():
        set_key(changed, key, value)
    params = parse_params(changed)
    s = with_laws(
        experiment_setup(_with_starts(params, experiment, ratios, trials, seed, max(budgets)), experiment), laws
    )
    timing = Timing()
    rows: list[dict] = []
    t0 = time.perf_counter()
    with threadpool_limits(1):
        for start in runner.starts(s):
            rows += runner.run_one(s, start, timing)
    table = pl.DataFrame(rows, infer_schema_length=None)
    out: dict[str, Any] = {"wall_s": time.perf_counter() - t0, "ms_per_look": float(np.mean(timing.ms))}
    for r in ratios:
        t = table.filter(pl.col("ratio") == float(r))
        out[r] = {str(b): figures(stopped_at(t, b)) for b in budgets}
        out[r]["convergence"] = figures(stopped_at(t, max(budgets), at_convergence=True))
    return out


def _fmt(x: float | None, digits: int = 3) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def main() -> None:
    if sys.argv[1:2] in (["--rescore"], ["--summary"]) and len(sys.argv) == 3:
        (rescore if sys.argv[1] == "--rescore" else summary)(Path(sys.argv[2]))
        return
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("experiment")
    ap.add_argument("--vary", action="append", default=[], metavar="KEY=[V1, V2]")
    ap.add_argument("--set", dest="fixed", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--seed", type=int, default=None, help="default: the experiment's seed + 1000")
    ap.add_argument("--ratios", type=float, nargs="+", default=[1.0])
    ap.add_argument("--budgets", type=int, nargs="+", default=[10, 20, 30])
    ap.add_argument("--pick", action="store_true", help="name the preferred row (arrived, converged, worst axis)")
    args = ap.parse_args()
    data = read_yaml(Path("params.yaml"))
    params = parse_params(data)
    seed = params.experiment(args.experiment).seed + CALIBRATION_SEED_OFFSET if args.seed is None else args.seed
    fixed = dict(_assignment(a) for a in args.fixed)
    grid = [_assignment(a) for a in args.vary]
    for key, values in grid:
        if not isinstance(values, list) or not values:
            raise SystemExit(f"--vary {key}: expected a YAML list of values, got {values!r}")
    names = [k.split(".", 2)[-1] if k.count(".") > 1 else k for k, _ in grid]
    budgets = sorted(args.budgets)
    print(
        f"# {args.experiment}: {args.trials} calibration starts a ratio from seed {seed}, ratios "
        f"{args.ratios}, budgets {budgets} (fixed: {fixed or 'none'})\n"
    )
    head = (
        "| " + " | ".join(names) + " | ratio | budget | converged | arrived | T RMS mm | R RMS ° | worst axis | moves |"
    )
    print(head + " ms a look |")
    print("|" + "---|" * (len(names) + 9))
    scored = []
    for combo in itertools.product(*[values for _, values in grid]):
        assignments = {**fixed, **{k: v for (k, _), v in zip(grid, combo)}}
        res = run_point(args.experiment, data, assignments, args.trials, seed, args.ratios, budgets)
        for r in args.ratios:
            for b in [*map(str, budgets), "convergence"]:
                f = res[r][b]
                print(
                    "| "
                    + " | ".join(str(v) for v in combo)
                    + f" | {r:g} | {b} | {f['converged']:.0%} | {f['arrived']:.0%} | {_fmt(f['T'])} | "
                    f"{_fmt(f['R'])} | {_fmt(f['worst'])} | {_fmt(f['moves'], 1)} | {res['ms_per_look']:.2f} |",
                    flush=True,
                )
        first = res[args.ratios[0]]
        scored.append(({b: first[b] for b in [*map(str, budgets), "convergence"]}, combo))
    if args.pick and grid:
        best = pick(scored, args.trials)
        print("\npicked: " + ", ".join(f"{k}={v}" for (k, _), v in zip(grid, best)))


def pick(scored: list[tuple[dict[str, dict[str, Any]], tuple]], trials: int) -> tuple:
    """The pick rule: of the settings (combos) whose arrived fraction summed over the budgets
    is within two trials' worth of the most, the smallest worst-axis RMS averaged over the
    budgets, then the most converged (summed alike)."""

    def arrived(f: dict[str, dict[str, Any]]) -> float:
        return sum(v["arrived"] for v in f.values())

    most = max(arrived(f) for f, _ in scored)
    tied = [(f, c) for f, c in scored if arrived(f) >= most - 2.0 / trials - 1e-9]

    def key(item: tuple[dict[str, dict[str, Any]], tuple]) -> tuple[float, float]:
        f = item[0]
        worst = [v["worst"] for v in f.values()]
        mean_worst = np.inf if any(w is None for w in worst) else float(np.mean(worst))
        return (mean_worst, -sum(v["converged"] for v in f.values()))

    return min(tied, key=key)[1]


def read_table(path: Path) -> tuple[int, list[str], dict[tuple, dict[str, dict[str, Any]]]]:
    """``(trials, setting names, {setting: {budget: figures}})`` of a table this script printed
    (its first ratio)."""
    text = path.read_text()
    trials = int(text.split(" calibration starts")[0].rsplit(" ", 1)[-1])
    rows: dict[tuple, dict[str, dict[str, Any]]] = {}
    names: list[str] = []
    first_ratio = None
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if "ratio" in cells and "budget" in cells:
            names = cells[: cells.index("ratio")]
            continue
        if not names or len(cells) < len(names) + 8 or cells[0].startswith("---"):
            continue
        combo, ratio, budget = tuple(cells[: len(names)]), cells[len(names)], cells[len(names) + 1]
        first_ratio = first_ratio or ratio
        if ratio != first_ratio:
            continue
        conv, arr, _, _, worst, _, ms = cells[len(names) + 2 : len(names) + 9]
        rows.setdefault(combo, {})[budget] = {
            "converged": float(conv.rstrip("%")) / 100,
            "arrived": float(arr.rstrip("%")) / 100,
            "worst": None if worst == "–" else float(worst),
            "ms": float(ms),
        }
    return trials, names, rows


def rescore(path: Path) -> None:
    """Apply the pick rule to a table this script printed."""
    trials, names, rows = read_table(path)
    best = pick([(f, c) for c, f in rows.items()], trials)
    print("picked: " + ", ".join(f"{k}={v}" for k, v in zip(names, best)))


def summary(path: Path) -> None:
    """A table this script printed, a row a setting: arrived, converged, worst axis by budget."""
    trials, names, rows = read_table(path)
    best = pick([(f, c) for c, f in rows.items()], trials)
    budgets = list(next(iter(rows.values())))
    head = "/".join(b if b != "convergence" else "conv." for b in budgets)
    print(f"| {' | '.join(names)} | arrived ({head}) | converged | worst axis RMS | ms a look |")
    print("|" + "---|" * (len(names) + 4))
    for combo, f in rows.items():
        cells = [
            " / ".join(f"{f[b]['arrived']:.0%}" for b in budgets),
            " / ".join(f"{f[b]['converged']:.0%}" for b in budgets),
            " / ".join(_fmt(f[b]["worst"], 2) for b in budgets),
            f"{f[budgets[0]]['ms']:.2f}",
        ]
        mark = "**" if combo == best else ""
        print("| " + " | ".join(f"{mark}{c}{mark}" for c in combo) + " | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
