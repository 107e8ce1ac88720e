"""report: rebuild each paper table from the evaluate metrics, the paper's values beside ours.

Writes ``data/tables/<table>.md`` for every experiment in params whose ``paper_table`` is set
(and a generic table for the others).
"""

from __future__ import annotations

import json
from pathlib import Path

from pipeline import paper, paths
from pipeline.config import Params
from pipeline.errors import PipelineError
from pipeline.io import outputs


def _load(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise PipelineError(f"{path}: metrics not found (run evaluate first)") from None


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _stop_rule(servo: dict) -> str:
    if servo["stop_rule"] == "max_moves":
        return "none (every trial makes the maximum number of moves)"
    rule = f"change of the mean image offset < {servo['stop_threshold']:g} (the paper's rule)"
    if servo.get("stall_moves"):
        rule += f", or not decreasing for {servo['stall_moves']} move(s)"
    return rule


def _settings(params: Params, experiment: str) -> dict:
    """What the report says about how an experiment ran, from params (metrics hold only metrics)."""
    exp = params.experiment(experiment)
    out = {"scene": exp.scene, "model": exp.model, "servo": exp.servo.model_dump(mode="json"),
           "sensor": params.sensor.model_dump(mode="json"),
           "robot_repeatability": {"mm": params.robot.repeatability_mm, "deg": params.robot.repeatability_deg}}
    if getattr(exp, "fine_model", None):
        out.update(fine_model=exp.fine_model, fine_servo=exp.fine_servo.model_dump(mode="json"))
    return out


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
        "",
    ])


AXIS_LABELS = {"tx": "Tx (mm)", "ty": "Ty (mm)", "tz": "Tz (mm)", "rx": "Rx (deg)", "ry": "Ry (deg)", "rz": "Rz (deg)"}


def axis_table(table: str, runs: list[tuple[str, dict]]) -> str:
    """Tables 2–4: signed mean and std of the final error per axis, the paper's beside ours."""
    paper_by_scene = paper.AXIS_TABLES[table]
    head = "| Axis |"
    sep = "|---|"
    for name, m in runs:
        scene = m["scene"]
        head += f" {scene} paper mean | paper std | ours mean | ours std | ours \\|error\\| |"
        sep += "---|---|---|---|---|"
        if "coarse_final_error" in m["ratios"]["1"]:
            head += " ours after the coarse stage: mean | std |"
            sep += "---|---|"
    rows = [head, sep]
    for axis, label in AXIS_LABELS.items():
        cells = []
        for name, m in runs:
            p = paper_by_scene.get(m["scene"], {}).get(axis)
            e = m["ratios"]["1"]["final_error"][axis]
            cells += [f"{p[0]:.1f}" if p else "–", f"{p[1]:.1f}" if p else "–",
                      _fmt(e["mean"]), _fmt(e["std"]), _fmt(e["abs_mean"])]
            coarse = m["ratios"]["1"].get("coarse_final_error")
            if coarse is not None:
                cells += [_fmt(coarse[axis]["mean"]), _fmt(coarse[axis]["std"])]
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    lines = [f"# {paper.AXIS_TABLE_TITLES[table]}", "",
             "Final pose minus the reference, per axis; the paper gives the signed mean and the std "
             "over its trials and uses the std as the positioning error. We add the mean absolute "
             "error and the fraction of trials that converged, which it could not measure.", "", *rows, ""]
    for name, m in runs:
        r = m["ratios"]["1"]
        servo = m["servo"]
        outcome = (f"{r['trials']} trials, converged {r['converged_fraction']:.0%} ({r['outcomes']['converged']} "
                   f"converged, {r['outcomes'].get('extrapolated', 0)} extrapolated, {r['outcomes']['max_moves']} not settled, "
                   f"{r['outcomes']['diverged']} diverged)")
        if "fine_model" in m:
            fine = m["fine_servo"]
            lines.append(
                f"- `{name}` ({m['scene']}): {outcome}. Coarse stage `{m['model']}` until its moves settle "
                f"(at most {servo['max_moves']}; it handed over at move {_fmt(r.get('switch_move', {}).get('mean'), 1)} "
                f"on average), then fine stage `{m['fine_model']}` for {fine['max_moves']} moves, its rule "
                f"({_stop_rule(fine)}) firing at move {_fmt(r.get('settled_move', {}).get('mean'), 1)} on average; "
                f"gain {fine['gain']:g}" + (f", {fine['settle_gain']:g} once settled"
                                              if fine.get("settle_gain", 1.0) != 1.0 else "") + ".")
            continue
        settled = r.get("settled_move", {}).get("mean")
        lines.append(
            f"- `{name}` ({m['scene']}, model `{m['model']}`): {outcome}; "
            f"{servo['max_moves']} moves a trial; stopping rule ({_stop_rule(servo)}) fired at move "
            f"{_fmt(settled, 1)} on average; gain {servo['gain']:g}"
            + (f", {servo['settle_gain']:g} once settled" if servo.get("settle_gain", 1.0) != 1.0 else "")
            + ".")
    sensor = runs[0][1]["sensor"]
    lines += ["", f"Sensor: read noise σ = {sensor['noise_std_grey']:g} grey levels, lighting gain σ = "
              f"{sensor['gain_std']:g}, offset σ = {sensor['offset_std_grey']:g}; robot repeatability σ = "
              f"{runs[0][1]['robot_repeatability']['mm']:g} mm, {runs[0][1]['robot_repeatability']['deg']:g}°.", ""]
    return "\n".join(lines)


def generic_table(experiment: str, metrics: dict) -> str:
    lines = [f"# `{experiment}`", "", "| ratio | axis | mean | std | abs mean |", "|---|---|---|---|---|"]
    for r, m in metrics["ratios"].items():
        for a, s in m["final_error"].items():
            lines.append(f"| {r} | {a} | {_fmt(s['mean'])} | {_fmt(s['std'])} | {_fmt(s['abs_mean'])} |")
    return "\n".join(lines) + "\n"


def report(params: Params) -> list[Path]:
    """Write one markdown table per paper table (experiments grouped by ``paper_table``)."""
    groups: dict[str, list[tuple[str, dict]]] = {}
    for name, exp in params.all_experiments().items():
        metrics = {**_load(paths.evaluate_metrics(name)), **_settings(params, name)}
        groups.setdefault(exp.paper_table or f"experiment:{name}", []).append((name, metrics))
    texts: dict[Path, str] = {}
    for table, runs in groups.items():
        if table == "table1":
            if len(runs) != 1:
                raise PipelineError(f"params: experiments {[n for n, _ in runs]} all claim paper_table table1")
            texts[paths.table("table1")] = table1(*runs[0])
        elif table in paper.AXIS_TABLES:
            texts[paths.table(table)] = axis_table(table, runs)
        else:
            name, metrics = runs[0]
            texts[paths.table(name)] = generic_table(name, metrics)
    with outputs() as out:
        for path, text in texts.items():
            out.write_text(path, text)
    return list(texts)
