"""Command line: ``python -m pipeline <stage> <name>`` (what ``dvc.yaml`` runs).

Every stage reads ``params.yaml`` (or ``--params``), each section as it first needs it (so it
imports the modules it uses and no other), and writes the outputs DESIGN.md fixes.
Errors caused by input print one line naming the file, key, topic or sample, and exit 2.
"""

from __future__ import annotations

import signal
import sys
from functools import wraps
from pathlib import Path
from typing import Callable

import typer

from pipeline.config import Params, load_params
from pipeline.errors import PipelineError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Neural visual robot positioning: acquire → featurize → train → evaluate → report.",
)

ParamsOpt = typer.Option(Path("params.yaml"), "--params", "-p", help="params file")
ProgressOpt = typer.Option(True, "--progress/--no-progress", help="show progress bars")


def read_params(path: Path) -> Params:
    """The params a stage reads: the file's own sections checked now, each other one when the stage first reads it."""
    return load_params(path, complete=False)


def _terminate(signum: int, frame: object) -> None:
    # SIGTERM (dvc, a timeout, kill) unwinds like Ctrl-C, so every output in progress is
    # discarded and its temporary files removed.
    raise SystemExit(128 + signum)


def _user_errors(fn: Callable) -> Callable:
    @wraps(fn)
    def run(*args, **kwargs):
        signal.signal(signal.SIGTERM, _terminate)
        try:
            return fn(*args, **kwargs)
        except PipelineError as err:
            typer.echo(f"error: {' '.join(str(err).split()) if chr(10) in str(err) else err}", err=True)
            raise typer.Exit(2) from None
        except OSError as err:  # an input that cannot be read: name it
            where = err.filename or "input/output"
            typer.echo(f"error: {where}: {err.strerror or type(err).__name__}", err=True)
            raise typer.Exit(2) from None

    return run


@app.command()
@_user_errors
def acquire(dataset: str, params: Path = ParamsOpt, progress: bool = ProgressOpt) -> None:
    """Record DATASET to MCAP: drive the robot (datasets.DATASET) or convert a ROS 2 recording (imports.DATASET)."""
    from pipeline.stages.acquire import acquire as run

    out = run(read_params(params), dataset, progress=progress)
    typer.echo(f"wrote {out}")


@app.command()
@_user_errors
def featurize(
    dataset: str,
    params: Path = ParamsOpt,
    progress: bool = ProgressOpt,
    workers: int = typer.Option(
        0, "--workers", "-j", min=0, help="processes computing descriptors (0: one a core): the same tables"
    ),
) -> None:
    """Compute the descriptor tables of DATASET's recording."""
    from pipeline.stages.featurize import featurize as run

    for out in run(read_params(params), dataset, progress=progress, workers=workers or None):
        typer.echo(f"wrote {out}")


@app.command()
@_user_errors
def train(model: str, params: Path = ParamsOpt, progress: bool = ProgressOpt) -> None:
    """Build MODEL: train a network (models.MODEL), or take a peer controller's reference (analytic_models.MODEL)."""
    p = read_params(params)
    if model in p.analytic_models:  # what the build stage does for every peer
        from pipeline.stages.build import build as run_build

        typer.echo(
            f"{model}: {run_build(p, [model])[model]['controller']} controller built from its dataset's reference frame"
        )
        return
    from pipeline.stages.train import train as run

    m = run(p, model, progress=progress)
    rms = ", ".join(f"{k} {v:.3f}" for k, v in m["test_rms"].items())
    epochs = ", ".join(str(n["best_epoch"]) for n in m["networks"])
    typer.echo(f"{model}: test RMS {rms} (mm, deg) of {len(m['networks'])} networks' mean; best epochs {epochs}")


@app.command()
@_user_errors
def evaluate(
    experiment: str,
    params: Path = ParamsOpt,
    progress: bool = ProgressOpt,
    live: bool = typer.Option(False, "--live", help="stream trials to a spawned Rerun viewer instead of the .rrd"),
    connect: str = typer.Option(
        None,
        "--connect",
        metavar="URL",
        help="stream trials to a running Rerun viewer or server, e.g. "
        "rerun+http://127.0.0.1:9876/proxy (implies --live)",
    ),
    workers: int = typer.Option(
        0, "--workers", "-j", min=0, help="processes running trials (0: one a core); the results are the same"
    ),
) -> None:
    """Run the servo trials of EXPERIMENT."""
    from pipeline.stages.evaluate import evaluate as run

    m = run(read_params(params), experiment, live=live, progress=progress, connect_url=connect, workers=workers or None)
    for r, s in m["ratios"].items():
        t, rot = s["translation_error_mm"]["mean"], s["rotation_error_deg"]["mean"]
        converged = f"converged {s['converged_fraction']:.0%}"
        if s["started"] < s["trials"]:  # trials that could not start, counted apart
            of_started = s["converged_fraction_of_started"]
            converged += (
                f" of all, {'–' if of_started is None else format(of_started, '.0%')} of the "
                f"{s['started']} that could start ({s['trials'] - s['started']} could not)"
            )
        typer.echo(
            f"{experiment} ratio {r}: {converged}, "
            f"T {t if t is None else round(t, 3)} mm, R {rot if rot is None else round(rot, 3)}°, "
            f"moves {s['movements']['mean']}"
        )


@app.command()
@_user_errors
def report(params: Path = ParamsOpt) -> None:
    """Write the paper tables with our figures beside them."""
    from pipeline.stages.report import report as run

    for out in run(read_params(params)):
        typer.echo(f"wrote {out}")


@app.command()
@_user_errors
def build(
    models: list[str] = typer.Argument(None, help="analytic_models entries (default: all)"), params: Path = ParamsOpt
) -> None:
    """Build the analytic peers' model files from their datasets' reference frames (analytic_models), all or none."""
    from pipeline.stages.build import build as run

    for model, m in run(read_params(params), models or None).items():
        typer.echo(f"{model}: {m['controller']} controller built from its dataset's reference frame")


@app.command()
@_user_errors
def bounds(
    names: list[str] = typer.Argument(None, help="bounds entries (default: all)"), params: Path = ParamsOpt
) -> None:
    """Write data/metrics/bounds/NAME.json for each NAME (bounds.NAME), all or none: one capture's
    Cramér–Rao bound and the robot's servo floor."""
    from pipeline.io import outputs
    from pipeline.stages.bounds import bounds as run

    p = read_params(params)
    with outputs() as out:
        for name in names or sorted(p.bounds):
            m = run(p, name, out)
            rows = (*((f"CRLB {k}", v) for k, v in m["crlb"].items()), ("servo floor", m["servo_floor"]))
            for label, figures in rows:
                typer.echo(f"{name} {label}: " + ", ".join(f"{a} {v:.3g}" for a, v in figures.items()) + " (mm, deg)")


@app.command()
@_user_errors
def domain(
    names: list[str] = typer.Argument(None, help="convergence_domains entries (default: all)"),
    params: Path = ParamsOpt,
    progress: bool = ProgressOpt,
) -> None:
    """Write data/metrics/domain/NAME.json: converged fraction against the start offset per controller, all or none."""
    from pipeline.io import outputs
    from pipeline.stages.domain import domain as run

    p = read_params(params)
    with outputs() as out:
        for name in names or sorted(p.convergence_domains):
            m = run(p, name, progress=progress, out=out)
            for experiment, e in m["experiments"].items():
                fractions = ", ".join(f"{r}× {v['converged_fraction']:.0%}" for r, v in e["ratios"].items())
                typer.echo(f"{name} {experiment} ({e['positioner']}): converged {fractions}")


@app.command()
@_user_errors
def figures(
    experiments: list[str] = typer.Argument(None, help="experiments (default: all)"), params: Path = ParamsOpt
) -> None:
    """Write docs/images/<experiment>.png (the first trial: reference, initial and final images) and,
    for all experiments, docs/images/learning_curves.png and convergence_domain_<name>.png; each
    noted in docs/images/manifest.json."""
    from pipeline.figures import write_domain_figures, write_figures, write_learning_curves

    p = read_params(params)
    for out in write_figures(p, experiments or None):
        typer.echo(f"wrote {out}")
    if not experiments:
        typer.echo(f"wrote {write_learning_curves(p)}")
        for out in write_domain_figures(p):
            typer.echo(f"wrote {out}")


@app.command("acquisition-rrd")
@_user_errors
def acquisition_rrd(
    dataset: str,
    params: Path = ParamsOpt,
    out: Path = typer.Option(None, "--out", "-o", help="default: recordings/acquire/DATASET.rrd"),
) -> None:
    """Write DATASET's acquisition as a Rerun recording (grey images, camera models, sampled rig poses)."""
    from pipeline.viz.acquisition import write_acquisition_rrd

    typer.echo(f"wrote {write_acquisition_rrd(read_params(params), dataset, out)}")


@app.command()
@_user_errors
def screenshot(
    rrd: Path = typer.Argument(..., help="a Rerun file (.rrd, .mcap)"),
    out: Path = typer.Argument(..., help="the PNG to write"),
    recording: str = typer.Option(
        None, "--recording", help="recording id, e.g. table4-ratio1-trial000 (default: the one the viewer opens)"
    ),
    at: int = typer.Option(
        None, "--at", help="put the time cursor here: a move of a trial, a sample of an acquisition"
    ),
    catalogue: bool = typer.Option(False, "--catalogue", help="show the catalogue of the file's recordings"),
) -> None:
    """Save a screenshot of the Rerun viewer showing RRD (headless: no display needed)."""
    from pipeline import images
    from pipeline.viz.screenshot import screenshot as shoot

    stages = images.producing_stages(rrd) if out.parent.resolve() == images.IMAGES_DIR.resolve() else None
    shown = shoot(rrd, out, recording=recording, at=at, catalogue=catalogue)
    if stages is not None:  # a docs image: noted in the manifest with what it shows
        command = " ".join(
            ["python -m pipeline screenshot", str(rrd), str(out)]
            + ([f"--recording {recording}"] if recording else [])
            + ([f"--at {at}"] if at is not None else [])
            + (["--catalogue"] if catalogue else [])
        )
        images.record(out, command, stages, ["pipeline/viz/screenshot.py"])
    typer.echo(f"wrote {out} ({shown})")


ablations_app = typer.Typer(
    no_args_is_help=True, help="The paper's ablations as DVC experiments (ablations.yaml → data/tables/ablations.md)."
)
app.add_typer(ablations_app, name="ablations")
DefinitionsOpt = typer.Option(Path("ablations.yaml"), "--definitions", "-d", help="ablation definitions")
OnlyOpt = typer.Option(None, "--only", help="run only this ablation (repeatable)")


@ablations_app.command("run")
@_user_errors
def ablations_run(
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, help="experiments run in parallel (dvc queue start -j)"),
    rerun: bool = typer.Option(False, "--rerun", help="run every variant again, even one already stored for HEAD"),
    only: list[str] = OnlyOpt,
    dry_run: bool = typer.Option(False, "--dry-run", help="print the dvc exp run commands, run nothing"),
    definitions: Path = DefinitionsOpt,
) -> None:
    """dvc repro, queue every ablation variant (dvc exp run --queue -S …), run the queue, write the report."""
    from pipeline.ablations import command

    if dry_run:
        command.dry_run(definitions, only, echo=typer.echo)
    else:
        command.run(definitions, jobs=jobs, rerun=rerun, only=only, echo=typer.echo)


@ablations_app.command("report")
@_user_errors
def ablations_report(
    definitions: Path = DefinitionsOpt,
    rev: str = typer.Option(None, "--rev", help="baseline commit the experiments ran from (default: HEAD)"),
) -> None:
    """Write data/tables/ablations.md and docs/images/ablations_*.png from the stored experiments."""
    from pipeline.ablations import command

    command.report(definitions, echo=typer.echo, rev=rev)


def main() -> None:  # pragma: no cover
    app(prog_name="pipeline")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
