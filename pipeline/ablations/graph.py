"""Which stages each variant reruns, and which of them several variants share (built once).

A stage computes the same thing in two variants when its params (the keys ``dvc.yaml`` lists
for it, read from each variant's params) and, recursively, the stages it depends on are the
same: its *signature*. A variant reruns the stages up to its target whose signature differs from
the baseline's; a signature several variants rerun is a *shared build*, one task that the
variants wait for (the others restore it from DVC's run-cache). Signatures only decide what is
built first: whatever they say, each variant's own ``dvc exp run`` decides what runs, so a wrong
guess costs time, never bytes.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.ablations.definitions import Plan, Variant, apply_overrides


@dataclass(frozen=True)
class StageInfo:
    """One stage of ``dvc.yaml`` (foreach entries resolved): its params keys, deps and outs (paths)."""

    name: str
    params: tuple[str, ...]
    deps: tuple[str, ...]
    outs: tuple[str, ...]


def load_stages(root: Path) -> dict[str, StageInfo]:
    """Every stage of the repository at ``root``, as DVC resolves ``dvc.yaml`` against its params."""
    from dvc.dependency.param import ParamsDependency
    from dvc.repo import Repo

    repo = Repo(str(root))
    try:
        out = {}
        for s in repo.index.stages:
            params = tuple(p for d in s.deps if isinstance(d, ParamsDependency) for p in (d.params or []))
            deps = tuple(str(d.def_path) for d in s.deps if not isinstance(d, ParamsDependency))
            out[s.addressing] = StageInfo(s.addressing, params, deps, tuple(str(o.def_path) for o in s.outs))
        return out
    finally:
        repo.close()


def _inside(path: str, out: str) -> bool:
    return path == out or path.startswith(out.rstrip("/") + "/") or out.startswith(path.rstrip("/") + "/")


def upstream(stages: dict[str, StageInfo], target: str) -> list[str]:
    """``target`` and every stage it depends on, each after the stages it depends on."""
    order: list[str] = []

    def visit(name: str, seen: frozenset[str]) -> None:
        if name in order:
            return
        if name in seen:
            raise ValueError(f"dvc.yaml: a cycle through {name}")
        for dep in stages[name].deps:
            for producer in stages.values():
                if producer.name != name and any(_inside(dep, o) for o in producer.outs):
                    visit(producer.name, seen | {name})
        order.append(name)

    visit(target, frozenset())
    return order


def _value(params: dict, key: str) -> Any:
    node: Any = params
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return "<absent>"
        node = node[part]
    return node


def signatures(stages: dict[str, StageInfo], params: dict, names: list[str]) -> dict[str, str]:
    """Each stage of ``names`` (in dependency order, as :func:`upstream` gives) → its signature."""
    out: dict[str, str] = {}
    for name in names:
        s = stages[name]
        ups = sorted(out[p] for p in out if p != name and any(_inside(d, o) for d in s.deps for o in stages[p].outs))
        blob = json.dumps([name, [(k, _value(params, k)) for k in s.params], ups], sort_keys=True, default=str)
        out[name] = hashlib.sha256(blob.encode()).hexdigest()[:16]
    return out


@dataclass(frozen=True)
class SharedBuild:
    """A stage several variants rerun alike: built once, with the first such variant's overrides."""

    key: str  # its signature
    stage: str
    variant: Variant  # whose overrides build it (any of them would)
    needs: tuple[str, ...]  # the shared builds upstream of it, built first
    users: tuple[str, ...]  # the experiments that wait for it


@dataclass(frozen=True)
class Builds:
    shared: dict[str, SharedBuild]  # key -> build, each after its needs
    needs: dict[str, tuple[str, ...]]  # experiment name -> the shared builds it waits for
    reruns: dict[str, tuple[str, ...]] = field(default_factory=dict)  # experiment name -> stages it reruns


def plan_builds(stages: dict[str, StageInfo], base_params: dict, variants: list[Variant]) -> Builds:
    """The shared builds of ``variants`` and what each variant waits for (see the module docstring)."""
    reruns: dict[str, list[tuple[str, str]]] = {}  # exp -> [(stage, signature)] in dependency order
    for v in variants:
        names = upstream(stages, v.target)
        base = signatures(stages, base_params, names)
        mine = signatures(stages, apply_overrides(base_params, list(v.overrides)), names)
        reruns[v.exp_name] = [(n, mine[n]) for n in names if mine[n] != base[n]]
    users: dict[str, list[str]] = {}
    first: dict[str, tuple[str, Variant]] = {}
    for v in variants:
        for stage, sig in reruns[v.exp_name]:
            users.setdefault(sig, []).append(v.exp_name)
            first.setdefault(sig, (stage, v))
    shared_keys = {sig for sig, u in users.items() if len(u) > 1}
    shared: dict[str, SharedBuild] = {}
    for v in variants:  # in dependency order within each variant, so needs come first
        seen: list[str] = []
        for _, sig in reruns[v.exp_name]:
            if sig in shared_keys:
                if sig not in shared:
                    s_stage, s_variant = first[sig]
                    shared[sig] = SharedBuild(sig, s_stage, s_variant, tuple(seen), tuple(users[sig]))
                seen.append(sig)
    needs = {v.exp_name: tuple(sig for _, sig in reruns[v.exp_name] if sig in shared_keys) for v in variants}
    return Builds(shared, needs, {e: tuple(n for n, _ in r) for e, r in reruns.items()})


def builds_for(plan: Plan, stages: dict[str, StageInfo], base_params: dict, only: set[str] | None) -> Builds:
    return plan_builds(stages, base_params, [v for v in plan.variants if only is None or v.ablation in only])


def critical_path(builds: Builds, seconds: dict[str, float], baseline_s: float) -> float:
    """The longest chain of the task graph (baseline → shared builds → variant), in seconds, from
    measured task times (``seconds``: experiment name or shared key → wall time)."""
    done: dict[str, float] = {}

    def finish(key: str) -> float:
        if key not in done:
            b = builds.shared[key]
            done[key] = max([baseline_s, *(finish(n) for n in b.needs)]) + seconds.get(key, 0.0)
        return done[key]

    return max(
        (max([baseline_s, *(finish(k) for k in ks)]) + seconds.get(e, 0.0) for e, ks in builds.needs.items()),
        default=baseline_s,
    )
