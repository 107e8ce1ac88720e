"""``data/tables/ablations.md`` and the README plots, from the measurements (no DVC here).

The summary gives per ablation the paper's claim, our figures (each judged condition with its
bound and ✓/✗) and the verdict; the details give every variant's final error per axis.
"""

from __future__ import annotations

import io
from pathlib import Path

from pipeline.ablations.definitions import BASELINE, REDUCED_OVER_AXES, Ablation, Condition, Plan, Plot
from pipeline.ablations.rules import ConditionResult, Measurement, Verdict, axes_figure, scalar_figure
from pipeline.geometry import AXES
from pipeline.io import write_bytes, write_text

IMAGES_DIR = Path("docs/images")
LABELS = {
    "axis_std": "std",
    "axis_rms": "RMS",
    "paper_ratio": "max std / paper's std",
    "paper_rms": "RMS / paper's RMS",
    "translation_mm": "T error",
    "rotation_deg": "R error",
    "image_px": "2D error",
    "converged": "converged",
    "arrived": "arrived",
    "converged_started": "converged of those that started",
    "no_start": "could not start",
    "final_t_mm": "final T RMS",
    "final_r_deg": "final R RMS",
    "moves": "moves",
    "test_rms": "test RMS",
}
UNITS = {"translation_mm": " mm", "rotation_deg": "°", "image_px": " px", "final_t_mm": " mm", "final_r_deg": "°"}
FRACTIONS = ("converged", "arrived", "converged_started", "no_start")

AXES_WORDS = {"mean": " (mean over axes)", "min": " (best axis)", "max": " (worst axis)", "median": " (median axis)"}


def _num(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _value(metric: str, v: float, ratio: bool) -> str:
    if ratio:
        return f"{v:.2f}"
    if metric in FRACTIONS:
        return f"{v:.0%}"
    digits = 3 if metric in ("image_px", "rotation_deg", "test_rms", "paper_ratio", "final_r_deg") else 2
    return f"{v:.{digits}f}{UNITS.get(metric, '')}"


def _bound(c: Condition) -> str:
    parts = []
    if c.at_least is not None:
        parts.append(f"≥ {c.at_least:g}")
    if c.at_most is not None:
        parts.append(f"≤ {c.at_most:g}")
    return " and ".join(parts)


def describe(c: Condition) -> str:
    """A condition in words, e.g. ``test RMS h20 / baseline ≥ 1``."""
    subject = f"{LABELS[c.metric]} {'|'.join(c.of)}"
    if c.over:
        subject += f" / {'|'.join(c.over)}"
    if c.metric in REDUCED_OVER_AXES:  # (a per-axis ratio always has `over`: the schema says so)
        subject += AXES_WORDS[c.axes]
    if c.at_ratio != "1" or c.over_ratio != c.at_ratio:
        subject += f", start range ×{c.at_ratio}" + (f" over ×{c.over_ratio}" if c.over_ratio != c.at_ratio else "")
    return subject + (f" {_bound(c)}" if c.bounded else "")


def _result_text(r: ConditionResult) -> str:
    c = r.condition
    items = []
    for p in r.pairs:
        name = LABELS[c.metric] + " " + (f"{p.of} / {p.over}" if p.over else p.of)
        if c.metric in REDUCED_OVER_AXES and c.axes != "mean":
            name += AXES_WORDS[c.axes]
        if c.at_ratio != "1" or c.over_ratio != c.at_ratio:
            name += f" at ×{c.at_ratio}" + (f" over ×{c.over_ratio}" if p.over and c.over_ratio != c.at_ratio else "")
        if p.value is None:
            items.append(f"{name}: not measured")
            continue
        text = f"{name}: {_value(c.metric, p.value, p.over is not None)}"
        if c.bounded:
            text += f" ({_bound(c)} {'✓' if p.holds else '✗'})"
        items.append(text)
    return "; ".join(items)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _display_ratio(m: Measurement | None) -> str | None:
    if m is None or m.evaluate is None:
        return None
    ratios = m.evaluate.get("ratios", {})
    return "1" if "1" in ratios else next(iter(ratios), None)


def _variant_row(name: str, overrides: str, m: Measurement | None, base: Measurement | None) -> str:
    at = _display_ratio(m)
    label = f"`{name}`" + (f" (start range ×{at})" if at not in (None, "1") else "")
    if at is None:
        return f"| {label} | {overrides} | " + " | ".join(["not measured"] + ["–"] * 12) + " |"
    stds = axes_figure("axis_std", m, at)
    base_stds = axes_figure("axis_std", base, at) if _display_ratio(base) == at else None
    cells = [_num(stds[a]) if stds else "–" for a in AXES[:3]] + [_num(stds[a], 3) if stds else "–" for a in AXES[3:]]
    rel = "–"
    if isinstance(stds, dict) and isinstance(base_stds, dict) and name != BASELINE:
        rel = f"{sum(stds[a] / base_stds[a] if base_stds[a] else 1.0 for a in AXES) / 6:.2f}"
    conv, arrived = scalar_figure("converged", m, at), scalar_figure("arrived", m, at)
    cells += [
        rel,
        _num(scalar_figure("translation_mm", m, at)),
        _num(scalar_figure("rotation_deg", m, at), 3),
        _num(scalar_figure("test_rms", m, at), 4),
        "–" if conv is None else f"{conv:.0%}",
        "–" if arrived is None else f"{arrived:.0%}",
        _num(scalar_figure("moves", m, at), 1),
    ]
    return f"| {label} | {overrides} | " + " | ".join(cells) + " |"


def render_markdown(
    plan: Plan,
    results: dict[str, dict[str, Measurement | None]],
    verdicts: dict[str, Verdict],
    head: str,
    scenes: dict[str, str],
) -> str:
    """The whole ``ablations.md``; ``scenes`` maps each ablation's experiment to its scene."""
    defs = plan.definitions
    counts = {k: sum(v.verdict == k for v in verdicts.values()) for k in ("agree", "disagree", "not measured")}
    refs = [a for a, ab in defs.ablations.items() if ab.is_reference]
    lines = [
        "# Ablations",
        "",
        f"Measured by `python -m pipeline ablations run` at commit `{head[:7]}` from `ablations.yaml`: "
        "each variant is a DVC experiment named `<ablation>-<variant>` (`dvc exp show`), the default "
        "params with the overrides shown, reproduced up to `evaluate@<experiment>`; `baseline` is "
        "HEAD's own metrics. *std* is the std over the converged trials of the final pose error per "
        "axis (mm, degrees; the paper's measure in tables 2–4); *T / R error* the mean absolute final "
        "error over the three axes (table 1's measure); *test RMS* the network's test-set RMS of the "
        "standardised outputs (the paper's training figures); a ratio of stds is taken axis by axis "
        "and averaged over the six axes unless it says otherwise. The verdict is computed from the "
        "figures by the rule in `ablations.yaml`: *agree* when every condition holds.",
        "",
        f"{counts['agree']} agree, {counts['disagree']} disagree"
        + (f", {counts['not measured']} not measured" if counts["not measured"] else "")
        + (
            f"; {', '.join(f'`{a}`' for a in refs)} are references, not claims: figures "
            "without a verdict, each described in its row"
            if refs
            else ""
        )
        + ".",
        "",
        "| ablation | § | the paper's claim | our figure | verdict |",
        "|---|---|---|---|---|",
    ]
    for a_name, ab in defs.ablations.items():
        v = verdicts[a_name]
        figs = "; ".join(_result_text(r) for r in [*v.judged, *v.shown])
        verdict = {"not measured": "not measured", "reference": "–"}.get(v.verdict, f"**{v.verdict}**")
        claim = ab.claim if ab.claim is not None else f"*(reference, no claim)* {ab.why}"
        lines.append(
            f"| `{a_name}` ({scenes[ab.experiment]}, `{ab.experiment}`) | {ab.section} | "
            f"{_cell(claim)} | {_cell(figs)} | {verdict} |"
        )
    lines += ["", "## Per variant", ""]
    for a_name, ab in defs.ablations.items():
        lines += _details(a_name, ab, plan, results[a_name], verdicts[a_name])
    return "\n".join(lines) + "\n"


def _details(a_name: str, ab: Ablation, plan: Plan, res: dict[str, Measurement | None], v: Verdict) -> list[str]:
    if ab.is_reference:
        out = [f"### `{a_name}` — `{ab.experiment}`: reference (no claim)", "", " ".join((ab.why or "").split())]
    else:
        rule = " and ".join(describe(c) for c in ab.agree_if if c.bounded)
        out = [
            f"### `{a_name}` — §{ab.section}, `{ab.experiment}`: {v.verdict}",
            "",
            f"> {' '.join((ab.claim or '').split())}",
            "",
            f"Agree if {rule}.",
        ]
        if ab.why:
            out[-1] += f" {' '.join(ab.why.split())}"
    out += [
        "",
        "| variant | overrides | std Tx (mm) | Ty | Tz | std Rx (deg) | Ry | Rz | std / baseline | "
        "T error (mm) | R error (deg) | test RMS | converged | arrived | moves |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    base = res.get(BASELINE)
    out.append(_variant_row(BASELINE, "(params.yaml)", base, base))
    for var in plan.of(a_name):
        ov = "<br>".join(f"`{_cell(o.arg)}`" for o in var.overrides)
        out.append(_variant_row(var.name, ov, res.get(var.name), base))
    return out + [""]


# ------------------------------------------------------------------------------------------ plots


PANEL_TITLES = {
    "axis_std_t": "final error std, mean of Tx Ty Tz (mm)",
    "axis_std_r": "final error std, mean of Rx Ry Rz (deg)",
    "test_rms": "network test RMS (standardised)",
    "final_t_mm": "final translation error, RMS (mm)",
    "final_r_deg": "final rotation error, RMS (deg)",
    "converged": "converged: all (solid), of started (dashed);\narrived (dotted, ground truth)",
}


def panel_value(panel: str, m: Measurement | None) -> float | tuple[float | None, ...] | None:
    """One panel's figure of a variant (``converged``: of all, of those that started, and arrived)."""
    if panel in ("axis_std_t", "axis_std_r"):
        stds = axes_figure("axis_std", m)
        if not isinstance(stds, dict):
            return None
        axes = AXES[:3] if panel == "axis_std_t" else AXES[3:]
        return sum(stds[a] for a in axes) / 3
    if panel == "converged":
        return scalar_figure("converged", m), scalar_figure("converged_started", m), scalar_figure("arrived", m)
    return scalar_figure(panel, m)


def _x_of(plot: Plot, x: float, m: Measurement | None) -> float:
    if plot.x_from == "occluded_fraction" and m is not None and m.evaluate is not None:
        return float((m.evaluate.get("perturbation") or {}).get("occluded_fraction", 0.0))
    return float(x)


def _series_points(plot: Plot, xs: dict[str, float], res: dict[str, Measurement | None]) -> list[tuple[float, dict]]:
    """(x, {panel: figure}) of each measured variant, by x."""
    pts = []
    for name, x in xs.items():
        m = res.get(name)
        if m is None or m.evaluate is None:
            continue
        pts.append((_x_of(plot, x, m), {p: panel_value(p, m) for p in plot.panels}))
    return sorted(pts, key=lambda pt: pt[0])


def _missing(plot: Plot, a: str, v: str, res: dict[str, Measurement | None]) -> bool:
    """A point not measured: no experiment, or (the std panels) no converged trial to take a std over."""
    m = res.get(v)
    if m is None or m.evaluate is None:
        return True
    values = [panel_value(p, m) for p in plot.panels]
    return all(val is None or (isinstance(val, tuple) and all(x is None for x in val)) for val in values)


def plot_figure(plot: Plot, plan: Plan, results: dict[str, dict[str, Measurement | None]], scenes: dict[str, str]):
    """A matplotlib figure: one panel per ``plot.panels`` against x, a line per ablation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(plot.panels)
    fig, axes = plt.subplots(1, n, figsize=(4.4 * n, 4.6), constrained_layout=True, squeeze=False)
    axes = axes[0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    every_x: set[float] = set()  # each measured point's x, whether or not a panel has a figure there
    # per panel, each series' x without a figure there (a std or RMS needs converged trials)
    unplotted: dict[str, dict[str, set[float]]] = {panel: {} for panel in plot.panels}
    for k, (a_name, xs) in enumerate(plot.series.items()):
        ab = plan.definitions.ablations[a_name]
        pts = _series_points(plot, xs, results.get(a_name, {}))
        label = f"{scenes[ab.experiment]} ({ab.experiment})"
        colour = colours[k % len(colours)]
        base_x = _x_of(plot, xs[BASELINE], results.get(a_name, {}).get(BASELINE)) if BASELINE in xs else None
        every_x.update(x for x, _ in pts)
        for panel in plot.panels:
            missing = {x for x, v in pts if v[panel] is None}
            if missing:
                unplotted[panel][ab.experiment] = missing
        for ax, panel in zip(axes, plot.panels):
            if panel == "converged":
                for j, style in ((0, "-"), (1, "--"), (2, ":")):
                    p = [(x, v[panel][j]) for x, v in pts if v[panel] is not None and v[panel][j] is not None]
                    if p:
                        ax.plot(
                            [q[0] for q in p],
                            [q[1] for q in p],
                            style,
                            marker="o",
                            color=colour,
                            label=label if j == 0 else None,
                        )
                continue
            p = [(x, v[panel]) for x, v in pts if v[panel] is not None]
            if p:
                ax.plot([q[0] for q in p], [q[1] for q in p], marker="o", color=colour, label=label)
            b = [q for q in p if base_x is not None and q[0] == base_x]
            if b:  # the default params: an open circle around their point
                ax.plot([b[0][0]], [b[0][1]], marker="o", markersize=12, fillstyle="none", color="k")
    lo, hi = (min(every_x), max(every_x)) if every_x else (0.0, 1.0)
    for ax, panel in zip(axes, plot.panels):
        ax.set_title(PANEL_TITLES[panel], fontsize=10)
        if not plot.log_x and hi > lo:  # every panel over every measured x, also where only one has a figure
            pad = 0.05 * (hi - lo)
            ax.set_xlim(lo - pad, hi + pad)
        if unplotted[panel] and panel != "converged":  # a std or RMS needs converged trials
            lines = [
                f"{name}: " + ", ".join(f"{x:g}" for x in sorted({round(x, 2) for x in xs}))
                for name, xs in unplotted[panel].items()
            ]
            ax.text(
                0.5,
                0.5,
                "no converged trial\n" + "\n".join(lines),
                transform=ax.transAxes,
                ha="center",
                va="center",
                fontsize=8,
                color="0.4",
            )
        ax.set_ylim(bottom=0, top=1.05 if panel == "converged" else None)
        ax.grid(True, alpha=0.3)
        if plot.log_x:
            ax.set_xscale("log")
        if plot.x_from == "series":
            ticks = sorted({float(x) for s in plot.series.values() for x in s.values()})
            ax.set_xticks(ticks, [f"{x:g}" for x in ticks], fontsize=8)
            ax.minorticks_off()
    axes[n // 2].set_xlabel(plot.x_label, fontsize=10)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:  # below the panels: inside one it hides points and the panels' notes
        fig.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4), fontsize=8)
    fig.suptitle(
        plot.title + (" (circled: the default params)" if any(BASELINE in s for s in plot.series.values()) else ""),
        fontsize=11,
    )
    return fig


def write_plots(
    plan: Plan, results: dict[str, dict[str, Measurement | None]], scenes: dict[str, str], out_dir: Path = IMAGES_DIR
) -> list[Path]:
    import matplotlib.pyplot as plt

    written = []
    for p_name, plot in plan.definitions.plots.items():
        out = Path(out_dir) / f"ablations_{p_name}.png"
        missing = [f"{a}.{v}" for a, xs in plot.series.items() for v in xs if _missing(plot, a, v, results.get(a, {}))]
        if missing:  # a committed image is never replaced by a plot with points missing
            print(
                f"ablations: {out} not drawn, {len(missing)} point(s) not measured ({', '.join(missing[:4])}"
                f"{', …' if len(missing) > 4 else ''}); the existing image is kept"
            )
            continue
        fig = plot_figure(plot, plan, results, scenes)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
        plt.close(fig)
        write_bytes(out, buf.getvalue())
        written.append(out)
    return written


def write_markdown(path: Path, text: str) -> Path:
    write_text(path, text)
    return path
