"""The tracking figure: steady error and converged fraction against the target's speed.

One column an experiment; in each, a line a positioner (its colour) and compensation (solid:
``kalman``, dashed: ``none``): the worst translation axis's steady RMS (mm), the worst
rotation axis's (deg), both on log scales with the spread of the trials' own worst axes as
bars, and the share of trials locked. A line stops at the speed where the positioner loses
the object (more than half its trials lost), marked ✗ at the top of the error panels.
"""

from __future__ import annotations

import io
from typing import Any

LINESTYLES = {"kalman": "-", "none": "--"}


def tracking_figure(experiments: list[dict[str, Any]]) -> bytes:
    """PNG of the ``data/metrics/tracking/<experiment>.json`` contents given, one column each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = len(experiments)
    fig, axes = plt.subplots(3, cols, figsize=(max(5.2 * cols, 7.0), 9.0), squeeze=False, constrained_layout=True)
    for col, m in enumerate(experiments):
        t_ax, r_ax, c_ax = axes[:, col]
        positioners = list(dict.fromkeys(run["positioner"] for run in m["runs"].values()))
        colours = {p: f"C{i}" for i, p in enumerate(positioners)}
        for _name, run in m["runs"].items():
            ordered = sorted(run["speeds"].items(), key=lambda item: float(item[0]))  # JSON keys sort as text
            speeds = [float(k) for k, _ in ordered]
            lost = run["lost_at_mm_s"]
            shown = [(v, s) for v, (_, s) in zip(speeds, ordered) if lost is None or v < lost]
            style = {
                "color": colours[run["positioner"]],
                "linestyle": LINESTYLES.get(run["compensation"], ":"),
                "marker": "o",
            }
            label = f"{run['positioner']}, {run['compensation']}"
            for ax, unit in ((t_ax, "mm"), (r_ax, "deg")):
                xs = [v for v, s in shown if s["steady_rms_worst"][unit] is not None]
                ys = [s["steady_rms_worst"][unit] for v, s in shown if s["steady_rms_worst"][unit] is not None]
                lows = [
                    s["steady_rms_worst_trials"][unit]["min"]
                    for v, s in shown
                    if s["steady_rms_worst"][unit] is not None
                ]
                highs = [
                    s["steady_rms_worst_trials"][unit]["max"]
                    for v, s in shown
                    if s["steady_rms_worst"][unit] is not None
                ]
                ax.errorbar(
                    xs,
                    ys,
                    yerr=[[y - lo for y, lo in zip(ys, lows)], [hi - y for y, hi in zip(ys, highs)]],
                    capsize=2,
                    markersize=4,
                    label=label if ax is t_ax else None,
                    **style,
                )
                if lost is not None:
                    ax.plot(
                        [lost],
                        [1.0],
                        marker="x",
                        markersize=9,
                        color=style["color"],
                        transform=ax.get_xaxis_transform(),
                        clip_on=False,
                    )
            c_ax.plot(speeds, [100 * s["converged_fraction"] for _, s in ordered], markersize=4, **style)
        target = m["target"]
        t_ax.set_title(
            f"{m['experiment']}: {target['kind']}\n{m['robot']['rate_hz']:g} frames/s, "
            f"latency {m['robot']['latency_frames']} frames, {m['trials']} trials a speed",
            fontsize=9,
        )
        t_ax.set_ylabel("worst T axis, steady RMS (mm)")
        r_ax.set_ylabel("worst R axis, steady RMS (deg)")
        c_ax.set_ylabel("locked (% of the trials)")
        c_ax.set_ylim(-3, 103)
        for ax in (t_ax, r_ax):
            ax.set_yscale("log")
        top = max(float(k) for run in m["runs"].values() for k in run["speeds"])
        for ax in (t_ax, r_ax, c_ax):
            ax.set_xscale("symlog", linthresh=10.0)
            ax.set_xlim(-1.0, 1.4 * max(top, 10.0))
            ax.set_xlabel("target speed (mm/s)")
            ax.grid(True, alpha=0.3, which="both")
        t_ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(
        "tracking a moving object: error after the transient, and locked trials, against the target's speed\n"
        "solid: target-motion compensation (kalman), dashed: none; bars: the trials' spread; ✗: lost from there",
        fontsize=10,
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()
