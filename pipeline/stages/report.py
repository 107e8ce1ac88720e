"""report: rebuild each paper table from the evaluate metrics, the paper's values beside ours.

Writes ``data/tables/<table>.md`` for every experiment in params whose ``paper_table`` is set
(and a generic table for the others).
"""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl

from pipeline import paper
from pipeline.config import Params
from pipeline.errors import PipelineError
from pipeline.io import write_text
from pipeline.stages import paths


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise PipelineError(f"{path}: metrics not found (run evaluate first)") from None


def _median_ms(experiment: str) -> float | None:
    p = paths.timing(experiment)
    if not p.is_file():
        return None
    return float(pl.read_csv(p)["compute_ms"].median())


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _stop_rule(servo: dict) -> str:
    if servo["stop_rule"] == "max_moves":
        return "none (every trial makes the maximum number of moves)"
    rule = f"change of the mean image offset < {servo['stop_threshold']:g} (the paper's rule)"
    if servo.get("stall_moves"):
        rule += f", or not decreasing for {servo['stall_moves']} move(s)"
    return rule


def table1(experiment: str, metrics: dict) -> str:
    ratios = list(metrics["ratios"])
    head = "| Generalisation ratio | " + " | ".join(f"{r} paper | {r} ours" for r in ratios) + " |"
    sep = "|---|" + "---|---|" * len(ratios)
    rows = [head, sep]
    labels = [("2D error (pixels)", "image_error_px", 2), ("3D T error (mm)", "translation_error_mm", 2),
              ("3D R error (deg)", "rotation_error_deg", 3), ("Movements", "movements", 1)]
    for label, key, digits in labels:
        cells = []
        for r in ratios:
            p = paper.TABLE1.get(r, {}).get(key)
            ours = metrics["ratios"][r][key]
            cells.append(f"{p[0]} ± {p[1]}" if p else "–")
            cells.append(f"{_fmt(ours['mean'], digits)} ± {_fmt(ours['std'], digits)}")
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    cells = []
    for r in ratios:
        m = metrics["ratios"][r]
        cells += ["–", f"{m['converged_fraction']:.0%} ({m['outcomes']['converged']}/{m['trials']})"]
    rows.append("| Converged | " + " | ".join(cells) + " |")
    ms = _median_ms(experiment)
    servo = metrics["servo"]
    sensor = metrics["sensor"]
    return "\n".join([
        f"# Table 1 — generalisation test results for 4-point images (`{experiment}`)",
        "",
        "Mean ± std over the converged trials; the paper's values from its Table 1 "
        "(100 trials per column, noise-free simulated points).",
        "",
        *rows,
        "",
        f"- Stopping rule: {_stop_rule(servo)}; at most {servo['max_moves']} moves; gain {servo['gain']:g}.",
        f"- Sensor: read noise σ = {sensor['noise_std_grey']:g} grey levels, lighting gain σ = "
        f"{sensor['gain_std']:g}, offset σ = {sensor['offset_std_grey']:g} grey levels; robot "
        f"repeatability σ = {metrics['robot_repeatability']['mm']:g} mm, "
        f"{metrics['robot_repeatability']['deg']:g}°.",
        f"- Compute per move (descriptor + network), median: {_fmt(ms, 3)} ms.",
        "",
    ])


def generic_table(experiment: str, metrics: dict) -> str:
    lines = [f"# `{experiment}`", "", "| ratio | axis | mean | std | abs mean |", "|---|---|---|---|---|"]
    for r, m in metrics["ratios"].items():
        for a, s in m["final_error"].items():
            lines.append(f"| {r} | {a} | {_fmt(s['mean'])} | {_fmt(s['std'])} | {_fmt(s['abs_mean'])} |")
    return "\n".join(lines) + "\n"


RENDERERS = {"table1": table1}


def report(params: Params) -> list[Path]:
    written = []
    for name, exp in params.experiments.items():
        metrics = _load(paths.evaluate_metrics(name))
        render = RENDERERS.get(exp.paper_table or "", generic_table)
        out = paths.table(exp.paper_table if exp.paper_table in RENDERERS else name)
        write_text(out, render(name, metrics))
        written.append(out)
    return written
