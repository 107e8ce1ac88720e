"""report: the paper's tables rebuilt from the evaluate statistics, the paper's figures beside ours.

Writes ``data/tables/<table>.md`` for every ``paper_table`` the experiments name (table1 to
table4; a table's experiments are its column groups: the paper's method, the refined one,
the analytic peers of the same trials), ``data/tables/controllers.md``: every experiment
side by side, and ``data/tables/domains.md``: every convergence domain at equal move budgets,
with its best positioner held against every analytic peer. Beside each outcome is the truth:
``arrived``, the share of trials whose true final pose is within params' ``arrival`` box.

Every per-axis figure is given as the signed mean, the std and ``RMS = sqrt(mean² + std²)``:
what a user's robot sees, an offset that is the same in every trial counted as error as much
as the spread. The paper's columns are (mean, std), so its RMS is computed alike. Where the
scene has a bounds entry (``data/metrics/bounds/<name>.json``), ``× bound`` is our RMS over
the floor that the robot's repeatability and the images set at the experiment's final gain
``g``: ``sqrt(floor(g)² + g/(2 − g) · crlb²)`` (the servo floor with an efficient estimator,
:mod:`pipeline.bounds`), with the CRLB of the cameras the final stage uses.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pipeline import paper, paths
from pipeline.config import Params, TwoStageExperimentConfig
from pipeline.controllers import stage_label
from pipeline.files import Named, interpreting, read_json
from pipeline.geometry import AXES
from pipeline.io import outputs

AXIS_LABELS = {"tx": "Tx (mm)", "ty": "Ty (mm)", "tz": "Tz (mm)", "rx": "Rx (deg)", "ry": "Ry (deg)", "rz": "Rz (deg)"}


def _load(path: Path) -> dict:
    """A stage's metrics; a missing key is named with the file when the report reaches it."""
    return Named(read_json(path, "run its stage first: dvc repro"), path, "run its stage again: dvc repro")


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _rms(mean: float, std: float) -> float:
    return math.hypot(mean, std)


def _stop_rule(servo: Any) -> str:
    if servo.stop_rule == "max_moves":
        return "none (every trial makes the maximum number of moves)"
    rule = f"change of the mean image offset < {servo.stop_threshold:g} (the paper's rule)"
    if servo.stall_moves:
        rule += f", or not decreasing for {servo.stall_moves} move(s)"
    return rule


def _final_gain(servo: Any) -> float:
    return servo.settle_gain if servo.run_to_max_moves and servo.stop_rule != "max_moves" else servo.gain


# --------------------------------------------------------------------------- what an experiment is


class Run:
    """One experiment's statistics and what the report says about how it ran."""

    def __init__(self, params: Params, name: str) -> None:
        self.name = name
        self.exp = params.experiment(name)
        self.metrics = _load(paths.evaluate_metrics(name))
        # the stages' models as evaluate loaded them: what ran, whatever params.models says now
        stages = self.metrics["stages"]
        self.models = [st["model"] for st in stages]
        self.controllers = [st["controller"] for st in stages]
        self.stages = [stage_label(st) for st in stages]
        if len(self.models) > 1:
            assert isinstance(self.exp, TwoStageExperimentConfig)  # its evaluate ran two stages
            self.final_servo = self.exp.fine_servo
        else:
            self.final_servo = self.exp.servo
        self.cameras = list(stages[-1]["cameras"])
        self.bound = _bound(params, self.exp.scene, self.final_servo, self.cameras)

    @property
    def label(self) -> str:
        """The positioner, stage by stage: ``points``, ``ibvs``, ``moments → correlation``."""
        return " → ".join(self.stages)

    def ratio(self, r: str = "1") -> dict:
        return self.metrics["ratios"][r]

    def axis(self, a: str, r: str = "1") -> dict:
        return self.ratio(r)["final_error"][a]

    def times_bound(self, a: str, r: str = "1") -> float | None:
        e = self.axis(a, r)
        if self.bound is None or e["rms"] is None:
            return None
        return e["rms"] / self.bound[a]


def _bound(params: Params, scene: str, servo: Any, cameras: list[str]) -> dict[str, float] | None:
    """The per-axis floor (mm, deg) of the robot and the images at the servo's final gain."""
    entries = [n for n, b in params.bounds.items() if b.scene == scene]
    if not entries:
        return None
    b = _load(paths.bounds_metrics(entries[0]))
    g, g0 = _final_gain(servo), b["check"]["servo_gain"]
    crlb = b["crlb"]["left+right" if len(cameras) > 1 else "left"]
    # floor² = 2 Σε / (2 − g): rescale from the gain the bounds entry was computed at
    return {a: math.sqrt(b["servo_floor"][a] ** 2 * (2 - g0) / (2 - g) + g / (2 - g) * crlb[a] ** 2) for a in AXES}


def _outcomes(r: dict) -> str:
    o = r["outcomes"]
    parts = [f"{o['converged']} converged"] + [f"{o[k]} {k.replace('_', ' ')}" for k in o if k != "converged" and o[k]]
    text = f"{r['trials']} trials: " + ", ".join(parts)
    if "arrived_fraction" in r:
        g = r["gate"]
        text += (
            f"; {round(r['arrived_fraction'] * r['trials'])} arrived (within the arrival box), "
            f"{g['converged_not_arrived']} converged but not arrived, {g['arrived_not_converged']} arrived "
            f"but not converged"
        )
    return text


def _arrived(m: dict) -> str:
    return "–" if "arrived_fraction" not in m else f"{m['arrived_fraction']:.0%}"


def _settings(params: Params, run: Run) -> list[str]:
    servo, sensor, robot = run.exp.servo, params.sensor, params.robot
    lines = []
    for m, c, cfg in zip(run.models, run.controllers, [run.exp.servo, run.final_servo][: len(run.models)]):
        lines.append(
            f"- `{run.name}`: `{m}` ({c}), at most {cfg.max_moves} moves, gain "
            f"{cfg.gain:g}"
            + (
                f" ({cfg.settle_gain:g} once settled, every trial making its {cfg.max_moves} moves)"
                if cfg.run_to_max_moves
                else ""
            )
            + f"; stopping rule: {_stop_rule(cfg)}."
        )
    del servo
    lines.append(
        f"- Sensor: read noise σ = {sensor.noise_std_grey:g} grey levels, lighting gain σ = "
        f"{sensor.gain_std:g}, offset σ = {sensor.offset_std_grey:g}; robot repeatability σ = "
        f"{robot.repeatability_mm:g} mm, {robot.repeatability_deg:g}° per axis."
    )
    return lines


# --------------------------------------------------------------------------- table 1


def table1(params: Params, runs: list[Run]) -> str:
    main = next((r for r in runs if r.controllers == ["neural"]), runs[0])
    ratios = list(main.metrics["ratios"])
    head = "| Generalisation ratio | " + " | ".join(f"{r} paper | {r} ours" for r in ratios) + " |"
    rows = [head, "|---|" + "---|---|" * len(ratios)]
    labels = [
        ("2D error (pixels)", "image_error_px", 2),
        ("3D T error (mm)", "translation_error_mm", 2),
        ("3D R error (deg)", "rotation_error_deg", 3),
        ("Movements", "movements", 1),
    ]
    for label, key, digits in labels:
        cells = []
        for r in ratios:
            p = paper.TABLE1.get(r, {}).get(key)
            ours = main.ratio(r).get(key) or {"mean": None, "std": None}
            cells += [f"{p[0]} ± {p[1]}" if p else "–", f"{_fmt(ours['mean'], digits)} ± {_fmt(ours['std'], digits)}"]
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    cells = []
    for r in ratios:
        m = main.ratio(r)
        cells += ["–", f"{m['converged_fraction']:.0%} ({m['outcomes']['converged']}/{m['trials']})"]
    rows.append("| Converged | " + " | ".join(cells) + " |")

    peers = [r for r in runs if r is not main]
    per_axis = [
        "| Axis, ratio 1 | ours mean | std | RMS | "
        + " | ".join(f"{p.label} RMS" for p in peers)
        + " | bound | ours × bound |",
        "|---|" + "---|" * (5 + len(peers)),
    ]
    for a, label in AXIS_LABELS.items():
        e = main.axis(a)
        per_axis.append(
            f"| {label} | {_fmt(e['mean'], 3)} | {_fmt(e['std'], 3)} | {_fmt(e['rms'], 3)} | "
            + " | ".join(_fmt(p.axis(a)["rms"], 3) for p in peers)
            + f" | {_fmt(main.bound[a] if main.bound else None, 3)} | {_fmt(main.times_bound(a), 1)} |"
        )
    compare = [
        "| Controller | experiment | "
        + " | ".join(f"ratio {r}: T, R error, converged, arrived" for r in ratios)
        + " |",
        "|---|---|" + "---|" * len(ratios),
    ]
    for run in [main, *peers]:
        cells = []
        for r in ratios:
            at_r = run.ratio(r) if r in run.metrics["ratios"] else None
            cells.append(
                "–"
                if at_r is None
                else f"{_fmt(at_r['translation_error_mm']['mean'], 3)} mm, "
                f"{_fmt(at_r['rotation_error_deg']['mean'], 3)}°, {at_r['converged_fraction']:.0%}, {_arrived(at_r)}"
            )
        compare.append(f"| {run.label} | `{run.name}` | " + " | ".join(cells) + " |")
    return "\n".join(
        [
            f"# Table 1 — generalisation test results for 4-point images (`{main.name}`)",
            "",
            "Mean ± std over the converged trials; the paper's values from its Table 1 (100 trials per column, "
            "noise-free simulated points). T and R error: per trial the mean over the three axes of the absolute "
            'final error (our reading of the paper\'s "averages for the three coordinate axes").',
            "",
            *rows,
            "",
            "## Per axis (RMS = √(mean² + std²), the offset counted as error)",
            "",
            *per_axis,
            "",
            "## The network and its analytic peers, on the same start poses and robot",
            "",
            *compare,
            "",
            *_settings(params, main),
            "",
        ]
    )


# --------------------------------------------------------------------------- tables 2–4


def axis_table(params: Params, table: str, runs: list[Run]) -> str:
    """Tables 2–4: per axis the paper's mean, std and RMS beside ours, and ours over the bound."""
    paper_by_scene = paper.AXIS_TABLES[table]
    head, sep = "| Axis |", "|---|"
    for run in runs:
        head += f" {run.name}: paper mean | std | RMS | ours mean | std | RMS | ours / paper RMS | × bound |"
        sep += "---|" * 8
    rows = [head, sep]
    for a, label in AXIS_LABELS.items():
        cells = []
        for run in runs:
            p = paper_by_scene.get(run.exp.scene, {}).get(a)
            e = run.axis(a)
            ratio = e["rms"] / _rms(*p) if p and e["rms"] is not None else None
            cells += ([f"{p[0]:.1f}", f"{p[1]:.1f}", f"{_rms(*p):.2f}"] if p else ["–"] * 3) + [
                _fmt(e["mean"]),
                _fmt(e["std"]),
                _fmt(e["rms"]),
                _fmt(ratio),
                _fmt(run.times_bound(a), 0),
            ]
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    notes = []
    for run in runs:
        paper_axes = paper_by_scene.get(run.exp.scene, {})
        r = run.ratio()
        ratios = {
            a: run.axis(a)["rms"] / _rms(*paper_axes[a])
            for a in AXES
            if a in paper_axes and run.axis(a)["rms"] is not None
        }
        behind = [f"{a} ({v:.2f} ×)" for a, v in ratios.items() if v > 1]
        verdict = (
            f"ahead of the paper's RMS on every axis (worst {max(ratios, key=ratios.__getitem__)}: "
            f"{max(ratios.values()):.2f} ×, median {sorted(ratios.values())[len(ratios) // 2]:.2f} ×)"
            if ratios and not behind
            else f"behind the paper's RMS on {', '.join(behind)}"
            if behind
            else ""
        )
        notes.append(
            f"- `{run.name}` ({run.exp.scene}, {run.label}): {_outcomes(r)}" + (f"; {verdict}" if verdict else "") + "."
        )
        if "coarse_final_error" in r:
            c = r["coarse_final_error"]
            notes.append(
                "  Where the coarse stage handed over (move "
                f"{_fmt(r.get('switch_move', {}).get('mean'), 1)} on average), RMS per axis: "
                + ", ".join(f"{a} {_fmt(c[a]['rms'])}" for a in AXES)
                + "."
            )
    settings = [line for run in runs for line in _settings(params, run)[:-1]] + _settings(params, runs[0])[-1:]
    return "\n".join(
        [
            f"# {paper.AXIS_TABLE_TITLES[table]}",
            "",
            "Final pose minus the reference, per axis, over the converged trials. The paper gives the signed "
            "mean and the std over its trials; RMS = √(mean² + std²) is what a robot is off by, the offset "
            "that is the same in every trial counted as error. × bound: our RMS over the floor the robot's "
            "repeatability and the images set (see data/metrics/bounds).",
            "",
            *rows,
            "",
            *notes,
            "",
            *settings,
            "",
        ]
    )


# --------------------------------------------------------------------------- every experiment


def controllers_table(runs: list[Run]) -> str:
    rows = [
        "| experiment | scene | positioner | ratio | converged | arrived | T RMS (mm) | R RMS (deg) | "
        "worst axis × bound | moves |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run in runs:
        for r, m in run.metrics["ratios"].items():
            tb = [run.times_bound(a, r) for a in AXES]
            worst = max((v for v in tb if v is not None), default=None)
            worst_axis = AXES[tb.index(worst)] if worst is not None else ""
            rows.append(
                f"| `{run.name}` | {run.exp.scene} | {run.label} | {r} | {m['converged_fraction']:.0%} | "
                f"{_arrived(m)} | "
                f"{_fmt(m['translation_norm_mm']['rms'], 3)} | {_fmt(m['rotation_angle_deg']['rms'], 3)} | "
                f"{_fmt(worst, 0)} {worst_axis} | {_fmt(m['movements']['mean'], 1)} |"
            )
    return "\n".join(
        [
            "# Every experiment side by side",
            "",
            "The same start poses and robot for every positioner of a scene (each experiment's seed); "
            "T RMS and R RMS: the root mean square of the final translation's length and rotation's angle "
            "over the converged trials; arrived: the share of all trials whose true final pose is within the "
            "arrival box, whatever the outcome.",
            "",
            *rows,
            "",
        ]
    )


# --------------------------------------------------------------------------- convergence domains

RATIOS_JUDGED = (1.0, 2.0, 3.0)  # the best positioner is held against the peers from 1 to 3 × the range
RMS_MARGIN = 1.1  # ... and its RMS on every axis at ratio 1 against the best peer's


def _cell(f: dict) -> str:
    t = "–" if f["T_rms_mm"] is None else f"{f['T_rms_mm']:.3f}"
    return f"{f['converged_fraction']:.0%} / {f['arrived_fraction']:.0%} · {t}"


def best_verdict(result: dict) -> list[str]:
    """The entry's best positioner against its single-law analytic peers, budget by budget:
    converged fraction at every ratio 1–3 at least each peer's, and per-axis RMS at ratio 1
    at most 1.1 × the smallest peer RMS of that axis (over the peers with converged trials)."""
    best = result.get("best")
    peers = [e for e, v in result["experiments"].items() if v.get("peer") and e != best]
    if best is None or not peers:
        return []
    exps = result["experiments"]
    ratios = [k for k in exps[best]["ratios"] if float(k) in RATIOS_JUDGED]
    rows = [
        f"Best positioner `{best}` ({exps[best]['positioner']}) against the peers "
        + ", ".join(f"`{p}` ({exps[p]['positioner']})" for p in peers)
        + f": converged ≥ every peer's at ratios {', '.join(ratios)} and RMS on every axis at ratio 1 ≤ "
        f"{RMS_MARGIN:g} × the best peer's, at the same budget.",
        "",
        "| budget | converged: best − best peer, worst ratio | RMS at ratio 1: best / best peer, worst axis | holds |",
        "|---|---|---|---|",
    ]
    for budget in [*map(str, result["budgets"]), "convergence"]:
        gaps = {
            r: exps[best]["ratios"][r]["budgets"][budget]["converged_fraction"]
            - max(exps[p]["ratios"][r]["budgets"][budget]["converged_fraction"] for p in peers)
            for r in ratios
        }
        worst_r = min(gaps, key=gaps.__getitem__)
        mine = exps[best]["ratios"]["1"]["budgets"][budget]["rms"]
        factors = {}
        for a in AXES:
            theirs = [exps[p]["ratios"]["1"]["budgets"][budget]["rms"][a] for p in peers]
            theirs = [v for v in theirs if v is not None]
            if theirs and mine[a] is not None:
                factors[a] = mine[a] / min(theirs)
        worst_a = max(factors, key=factors.__getitem__) if factors else None
        holds = gaps[worst_r] >= 0 and (worst_a is None or factors[worst_a] <= RMS_MARGIN) and mine["tx"] is not None
        label = f"{budget} moves" if budget != "convergence" else "at convergence"
        rows.append(
            f"| {label} | {gaps[worst_r]:+.0%} (ratio {worst_r}) | "
            + ("–" if worst_a is None else f"{factors[worst_a]:.2f} ({worst_a})")
            + f" | {'yes' if holds else 'no'} |"
        )
    return rows


def domains_table(params: Params) -> str:
    """Every convergence domain entry at equal move budgets: converged / arrived · T RMS."""
    parts = [
        "# Convergence domains at equal move budgets",
        "",
        "Every controller of an entry from the same start poses, its last stage allowed the same number of "
        "moves; each cell: converged / arrived (true final pose within the arrival box) · final T RMS (mm) of "
        "the converged, at each budget and at convergence (every trial stopped where its rule first fired).",
    ]
    for name in params.convergence_domains:
        result = _load(paths.domain_metrics(name))
        ratios = [f"{r:g}" for r in result["ratios"]]
        parts += ["", f"## `{name}` ({result['scene']}, {result['trials']} trials a ratio, seed {result['seed']})"]
        for budget in [*map(str, result["budgets"]), "convergence"]:
            title = (
                f"{budget} moves"
                if budget != "convergence"
                else f"at convergence (within {max(result['budgets'])} moves)"
            )
            parts += [
                "",
                f"### {title}",
                "",
                "| experiment | positioner | " + " | ".join(f"ratio {r}" for r in ratios) + " | moves at ratio 1 |",
                "|---|---|" + "---|" * (len(ratios) + 1),
            ]
            for e, v in result["experiments"].items():
                cells = [_cell(v["ratios"][r]["budgets"][budget]) for r in ratios]
                moves = v["ratios"][ratios[0]]["budgets"][budget]["moves"]
                parts.append(f"| `{e}` | {v['positioner']} | " + " | ".join(cells) + f" | {_fmt(moves, 1)} |")
        verdict = best_verdict(result)
        if verdict:
            parts += ["", *verdict]
    return "\n".join(parts) + "\n"


def report(params: Params) -> list[Path]:
    """Write one markdown table per paper table, and the side-by-side table of every experiment."""
    runs = {name: Run(params, name) for name in params.all_experiments()}
    groups: dict[str, list[Run]] = {}
    for _name, run in runs.items():
        if run.exp.paper_table:
            groups.setdefault(run.exp.paper_table, []).append(run)
    texts: dict[Path, str] = {}
    # a value of the wrong kind (a string for a number, say) in one of the metrics they read
    with interpreting("data/metrics/evaluate/*.json", "run evaluate again: dvc repro"):
        for table, members in groups.items():
            texts[paths.table(table)] = (
                table1(params, members) if table == "table1" else axis_table(params, table, members)
            )
        texts[paths.table("controllers")] = controllers_table(list(runs.values()))
    if params.convergence_domains:
        with interpreting("data/metrics/domain/*.json", "run the domain stage again: dvc repro domain"):
            texts[paths.table("domains")] = domains_table(params)
    with outputs() as out:
        for path, text in texts.items():
            out.write_text(path, text)
    # data/tables is `persist` (for ablations.md, not this stage's): remove the tables this
    # stage wrote once and no longer does, or they would stay in its output hash for ever
    folder = paths.table("controllers").parent
    for stale in sorted(set(folder.glob("*.md")) - set(texts) - {paths.table("ablations")}):
        stale.unlink()
    return list(texts)
