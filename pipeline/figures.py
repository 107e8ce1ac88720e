"""Figures for the README: what the network sees, and how a trial converges.

    python -m pipeline figures [EXPERIMENT ...]

For each experiment, replays its first trial (the same start pose and robot seed as
``evaluate``) and writes ``docs/images/<experiment>.png``: the reference, initial and final
images of each camera, 2× enlarged, with the descriptor drawn on them — reference in red,
current in green (points as X and +, Fourier contours, inertia axes with the reference axes'
end points as circles).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from pipeline import images, paths, runner
from pipeline.config import Params
from pipeline.errors import PipelineError
from pipeline.files import Named, interpreting, read_json
from pipeline.io import write_bytes
from pipeline.marks import Circles, Crosses, Dots, Polyline
from pipeline.robots.backends import build_robot
from pipeline.servo.loop import place_robot, run_stages
from pipeline.stages.setups import experiment_setup

OUT_DIR = images.IMAGES_DIR
SCALE = 2
RED, GREEN = (60, 60, 255), (60, 220, 60)  # BGR


def _draw(img: np.ndarray, marks, color) -> None:
    """Draw a controller's marks (:mod:`pipeline.marks`) on a BGR image enlarged by SCALE."""

    def pt(p):  # 4 fractional bits: OpenCV's sub-pixel drawing
        return (int(round((p[0] + 0.5) * SCALE * 16 - 8)), int(round((p[1] + 0.5) * SCALE * 16 - 8)))

    for _, mark in marks:
        if isinstance(mark, Crosses):
            s = int(round(mark.size_px * SCALE * 16 * 4 / 6))
            arms = (((-s, -s), (s, s)), ((-s, s), (s, -s))) if mark.diagonal else (((-s, 0), (s, 0)), ((0, -s), (0, s)))
            for p in mark.points_px:
                c = pt(p)
                for a, b in arms:
                    cv2.line(img, (c[0] + a[0], c[1] + a[1]), (c[0] + b[0], c[1] + b[1]), color, 1, cv2.LINE_AA, 4)
        elif isinstance(mark, Polyline):
            curve = np.array([pt(p) for p in mark.points_px], np.int32)
            cv2.polylines(img, [curve], mark.closed, color, 1, cv2.LINE_AA, 4)
        elif isinstance(mark, Circles):
            for p in mark.centers_px:
                cv2.circle(img, pt(p), int(round(mark.radius_px * SCALE * 16)), color, 1, cv2.LINE_AA, 4)
        elif isinstance(mark, Dots):
            for p in mark.centers_px:
                cv2.circle(img, pt(p), int(round(mark.radius_px * SCALE * 16)), color, -1, cv2.LINE_AA, 4)


def _panel(gray: np.ndarray, label: str) -> np.ndarray:
    img = cv2.resize(gray, None, fx=SCALE, fy=SCALE, interpolation=cv2.INTER_NEAREST)
    img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    cv2.putText(img, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 0), 1, cv2.LINE_AA)
    return img


def trial_figure(params: Params, experiment: str) -> np.ndarray:
    """Reference / initial / final images (rows: cameras) of the experiment's first trial, BGR."""
    exp = params.experiment(experiment)
    fine_model = getattr(exp, "fine_model", None)
    s = experiment_setup(params, experiment)
    loaded, positioners = s.models, [m.controller for m in s.models]
    first_trial = runner.starts(s)[0]
    robot = build_robot(s.robot, first_trial.robot_seed, s.scene)
    place_robot(robot, first_trial.displacement, s.center_mm)
    result = run_stages(robot, positioners, s.configs, s.center_mm, hand_over=s.hand_over)
    pos = positioners[-1]  # a two-stage trial shows its fine stage, from hand-over to the end
    # a step without a view (a refused command ends a trial there) has no frame to show
    steps = [s for s in result.steps if s.stage == pos.stage and s.frame is not None]
    if not steps:
        raise PipelineError(f"figures {experiment}: the first trial's {pos.stage} stage captured no frame")
    first, last = steps[0], steps[-1]
    reference_images = loaded[-1].reference_images
    rows = []
    for cam in pos.cameras:
        ref = _panel(reference_images[cam], f"reference ({cam})")
        _draw(ref, pos.reference_marks(cam), RED)
        panels = [ref]
        start_label = "initial" if fine_model is None else f"fine stage, move {first.move}"
        for step, label in ((first, start_label), (last, f"after {last.move} moves")):
            assert step.frame is not None  # kept above
            p = _panel(step.frame.images[cam], label)
            _draw(p, pos.reference_marks(cam), RED)
            if step.measurement is not None:
                _draw(p, pos.marks(step.measurement, cam), GREEN)
            panels.append(p)
        rows.append(np.hstack(panels))
    return np.vstack(rows)


FIGURE_CODE = ["pipeline/figures.py", "pipeline/marks.py"]


def write_figures(params: Params, experiments: list[str] | None = None) -> list[Path]:
    """``docs/images/<experiment>.png`` for each experiment, each noted in the images' manifest."""
    written = []
    for name in experiments or list(params.all_experiments()):
        img = trial_figure(params, name)
        _ok, png = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, 9])
        out = OUT_DIR / f"{name}.png"
        write_bytes(out, png.tobytes())
        stage = "evaluate_two_stage" if name in params.two_stage_experiments else "evaluate"
        images.record(out, f"python -m pipeline figures {name}", [f"{stage}@{name}"], FIGURE_CODE)
        written.append(out)
    return written


def learning_curves_figure(params: Params) -> bytes:
    """PNG: every network's learning curve (RMS of the standardised outputs against the epoch)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import polars as pl

    models = list(params.models)
    cols = min(3, len(models))
    rows = -(-len(models) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False, constrained_layout=True)
    for ax, model in zip(axes.flat, models):
        path = paths.learning_curve(model)
        if not path.is_file():
            raise PipelineError(f"{path}: not found (run train first: dvc repro train@{model})")
        with interpreting(path, f"train it again: dvc repro train@{model}", also=(pl.exceptions.PolarsError,)):
            curve = pl.read_csv(path)
            for column, style in (("train_rms", "-"), ("validation_rms", "--"), ("test_rms", ":")):
                ax.plot(curve["epoch"], curve[column].cast(pl.Float64), style, label=column.removesuffix("_rms"))
        ax.set_yscale("log")
        ax.set_title(f"{model} ({params.models[model].descriptor}, {params.models[model].optimizer})", fontsize=9)
        ax.set_xlabel("epoch")
        ax.grid(True, alpha=0.3, which="both")
    axes.flat[0].set_ylabel("RMS, standardised outputs")
    axes.flat[0].legend(fontsize=8)
    for ax in list(axes.flat)[len(models) :]:
        ax.set_visible(False)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write_learning_curves(params: Params) -> Path:
    out = OUT_DIR / "learning_curves.png"
    write_bytes(out, learning_curves_figure(params))
    images.record(out, "python -m pipeline figures", [f"train@{m}" for m in params.models], ["pipeline/figures.py"])
    return out


def domain_figure(result: dict) -> bytes:
    """PNG: at each move budget and at convergence (a column each), the converged (solid) and
    arrived (dashed) fractions of all trials and the final T RMS of the converged (log scale)
    against the start offset, a line a controller."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    budgets = [*map(str, result["budgets"]), "convergence"]
    fig, axes = plt.subplots(
        2, len(budgets), figsize=(3.4 * len(budgets), 6.0), sharex=True, sharey="row", constrained_layout=True
    )
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (experiment, e) in enumerate(result["experiments"].items()):
        ratios = [float(r) for r in e["ratios"]]
        colour = colours[k % len(colours)]
        label = f"{e['positioner']} ({experiment})"
        for j, budget in enumerate(budgets):
            figures = [v["budgets"][budget] for v in e["ratios"].values()]
            conv, err = axes[0, j], axes[1, j]
            conv.plot(ratios, [100 * f["converged_fraction"] for f in figures], "o-", color=colour, label=label)
            conv.plot(ratios, [100 * f["arrived_fraction"] for f in figures], "x--", color=colour, alpha=0.7)
            err.plot(
                ratios,
                [f["T_rms_mm"] if f["T_rms_mm"] is not None else float("nan") for f in figures],
                "o-",
                color=colour,
            )
    for j, budget in enumerate(budgets):
        title = f"{budget} moves" if budget != "convergence" else f"at convergence (≤ {max(result['budgets'])})"
        axes[0, j].set_title(title, fontsize=10)
        axes[1, j].set_xlabel("start offset (× the training ranges)")
        axes[1, j].set_yscale("log")
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3, which="both")
    axes[0, 0].set_ylim(-3, 103)
    axes[0, 0].set_ylabel("converged (o, solid), arrived (x, dashed), %")
    axes[1, 0].set_ylabel("final T RMS of the converged (mm)")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"convergence domain, {result['scene']}: {result['trials']} trials a ratio, the same starts and move "
        f"budget for every controller",
        fontsize=10,
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def write_domain_figures(params: Params) -> list[Path]:
    """``docs/images/convergence_domain_<name>.png`` for each ``convergence_domains`` entry."""
    written = []
    for name in params.convergence_domains:
        path = paths.domain_metrics(name)
        rerun = "run dvc repro domain"
        out = OUT_DIR / f"convergence_domain_{name}.png"
        with interpreting(path, rerun):
            png = domain_figure(Named(read_json(path, rerun), path, rerun))
        write_bytes(out, png)
        images.record(out, "python -m pipeline figures", ["domain"], ["pipeline/figures.py"])
        written.append(out)
    return written


TRACKING_FIGURE = OUT_DIR / "tracking.png"


def write_tracking_figure(params: Params) -> Path | None:
    """``docs/images/tracking.png``: every tracking experiment's error and locked fraction against
    the target's speed (:mod:`pipeline.tracking.figure`), a column each; None without any."""
    import json

    from pipeline.tracking.figure import tracking_figure

    if not params.tracking_experiments:
        return None
    results = []
    for name in params.tracking_experiments:
        path = paths.tracking_metrics(name)
        if not path.is_file():
            raise PipelineError(f"{path}: not found (run dvc repro track@{name})")
        results.append(json.loads(path.read_text()))
    write_bytes(TRACKING_FIGURE, tracking_figure(results))
    images.record(
        TRACKING_FIGURE,
        "python -m pipeline figures",
        [f"track@{name}" for name in params.tracking_experiments],
        ["pipeline/figures.py", "pipeline/tracking/figure.py"],
    )
    return TRACKING_FIGURE
