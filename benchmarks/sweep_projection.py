"""The ablation sweep's projected wall time on N Dask workers, from its task graph (docs/sweeps.md).

    python benchmarks/sweep_projection.py --evaluate-s 20 --train-s 25 --overhead-s 8 --workers 1 2 8 32

Each task (the baseline, the shared builds, the variants: pipeline/ablations/graph.py) costs the
per-task overhead (clone, run-cache, DVC's start and push) plus its stages: an acquisition of n
poses n / --acquire-rate s, its features n / --featurize-rate s, a network --train-s, an
evaluation --evaluate-s (measured ones: a sweep's task times, e.g. `--scheduler local:1`). The
graph is then list-scheduled on N workers, each task as soon as its inputs exist and a worker
is free, in the driver's priority order; the critical path (the longest chain of tasks) bounds
any N from below. The baseline is taken as restored (--baseline-s).
"""

from __future__ import annotations

import argparse
import heapq
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.ablations.definitions import apply_overrides, load_plan  # noqa: E402
from pipeline.ablations.graph import load_stages, plan_builds  # noqa: E402


def stage_cost(stage: str, params: dict, a: argparse.Namespace) -> float:
    kind, _, name = stage.partition("@")
    if kind in ("acquire", "featurize"):
        ds = (params.get("datasets") or {}).get(name) or {}
        n = int(ds.get("train", 0)) + int(ds.get("test", 0))
        return n / (a.acquire_rate if kind == "acquire" else a.featurize_rate)
    if kind == "train":
        return a.train_s
    if kind.startswith("evaluate"):
        return a.evaluate_s
    return 0.0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--evaluate-s", type=float, required=True)
    p.add_argument("--train-s", type=float, required=True)
    p.add_argument("--overhead-s", type=float, required=True)
    p.add_argument("--baseline-s", type=float, default=30.0)
    p.add_argument("--acquire-rate", type=float, default=300.0, help="poses a second (one core)")
    p.add_argument("--featurize-rate", type=float, default=2000.0, help="samples a second (one core)")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2, 8, 32])
    a = p.parse_args()

    plan, _ = load_plan(ROOT / "ablations.yaml", ROOT / "params.yaml")
    base = yaml.safe_load((ROOT / "params.yaml").read_text())
    builds = plan_builds(load_stages(ROOT), base, list(plan.variants))
    by_name = {v.exp_name: v for v in plan.variants}
    cost: dict[str, float] = {"baseline": a.baseline_s}
    deps: dict[str, list[str]] = {"baseline": []}
    for k, b in builds.shared.items():
        vp = apply_overrides(base, list(b.variant.overrides))
        cost[k] = a.overhead_s + stage_cost(b.stage, vp, a)
        deps[k] = ["baseline", *b.needs]
    for e, stages in builds.reruns.items():
        vp = apply_overrides(base, list(by_name[e].overrides))
        mine = [s for s, sig in zip(stages, _sigs(builds, e)) if sig not in builds.shared]
        cost[e] = a.overhead_s + sum(stage_cost(s, vp, a) for s in mine)
        deps[e] = ["baseline", *builds.needs[e]]

    finish: dict[str, float] = {}

    def path(t: str) -> float:
        if t not in finish:
            finish[t] = max((path(d) for d in deps[t]), default=0.0) + cost[t]
        return finish[t]

    critical = max(path(t) for t in cost)
    work = sum(cost.values())
    print(f"{len(builds.reruns)} variants, {len(builds.shared)} shared builds; work {work / 60:.1f} min of one worker")
    print(f"critical path {critical / 60:.1f} min")
    order = list(cost)  # the driver's submission order: baseline, shared builds, variants
    for n in a.workers:
        print(f"{n:3d} workers: {schedule(order, cost, deps, n) / 60:.1f} min")


def _sigs(builds, e: str) -> list[str]:
    """The signatures of the stages experiment ``e`` reruns, in order (shared or not)."""
    shared_of = {b.stage: k for k, b in builds.shared.items() if e in b.users}
    return [shared_of.get(s, f"own:{s}") for s in builds.reruns[e]]


def schedule(order: list[str], cost: dict[str, float], deps: dict[str, list[str]], workers: int) -> float:
    """Makespan of list scheduling: a free worker takes the first ready task in ``order``."""
    done: dict[str, float] = {}
    running: list[tuple[float, str]] = []
    pending = list(order)
    now, free = 0.0, workers
    while pending or running:
        ready = [t for t in pending if all(d in done and done[d] <= now for d in deps[t])]
        while free and ready:
            t = ready.pop(0)
            pending.remove(t)
            heapq.heappush(running, (now + cost[t], t))
            free -= 1
        end, t = heapq.heappop(running)
        now, done[t], free = end, end, free + 1
    return now


if __name__ == "__main__":
    main()
