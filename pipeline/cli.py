"""Command line: ``python -m pipeline <stage> <name>`` (what ``dvc.yaml`` runs).

Every stage reads ``params.yaml`` (or ``--params``), each section as it first needs it (so it
imports the modules it uses and no other), and writes the outputs DESIGN.md fixes. Every error
prints one line naming the file, key, topic or sample, and exits 2; a bug says so and where its
traceback is (:mod:`pipeline.boundary`). A stage holds the lock of the outputs it writes while it
runs (:func:`pipeline.runs.stage_lock`): a second run of it refuses at once.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable
from functools import wraps
from pathlib import Path

import typer

from pipeline.boundary import OneLineGroup, command
from pipeline.config import Params, load_params
from pipeline.errors import PipelineError
from pipeline.runs import stage_lock

app = typer.Typer(
    cls=OneLineGroup,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Neural visual robot positioning: acquire → featurize → train → evaluate → report.",
)

ParamsOpt = typer.Option(Path("params.yaml"), "--params", "-p", help="params file")
ProgressOpt = typer.Option(True, "--progress/--no-progress", help="show progress bars")


@app.callback()
def _options(
    debug: bool = typer.Option(False, "--debug", help="print a bug's traceback (also PIPELINE_DEBUG=1)"),
) -> None:
    if debug:
        os.environ["PIPELINE_DEBUG"] = "1"


def read_params(path: Path) -> Params:
    """The params a stage reads: the file's own sections checked now, each other one when the stage first reads it."""
    return load_params(path, complete=False)


def _records_environment(fn: Callable) -> Callable:
    """A stage command that, once its outputs are written, writes the environment it ran in beside
    the metrics (``data/metrics/environment/<stage>.json``, pipeline/fingerprint.py): no stage
    depends on that file, so no output's bytes depend on the machine."""

    @wraps(fn)
    def run(*args, **kwargs):
        result = fn(*args, **kwargs)
        from pipeline import fingerprint  # not at module level: it is no stage's dependency

        first = next(iter(inspect.signature(fn).parameters), None)  # the entry the stage ran, if any
        entry = kwargs.get(first) if first else None
        names = [entry] if isinstance(entry, str) else list(entry) if isinstance(entry, list) else []
        fingerprint.record_stage(
            fn.__name__ + "".join(f"@{n}" for n in names[:1]) + "".join(f"+{n}" for n in names[1:])
        )
        return result

    return run


@app.command()
@command()
@_records_environment
def acquire(dataset: str, params: Path = ParamsOpt, progress: bool = ProgressOpt) -> None:
    """Record DATASET to MCAP: drive the robot (datasets.DATASET) or convert a ROS 2 recording (imports.DATASET)."""
    from pipeline.stages.acquire import acquire as run

    p = read_params(params)
    with stage_lock(f"acquire@{dataset}"):
        out = run(p, dataset, progress=progress)
    typer.echo(f"wrote {out}")


@app.command()
@command()
@_records_environment
def featurize(
    dataset: str,
    params: Path = ParamsOpt,
    progress: bool = ProgressOpt,
    workers: int = typer.Option(
        0, "--workers", "-j", min=0, max=256, help="processes computing descriptors (0: one a core): the same tables"
    ),
) -> None:
    """Compute the descriptor tables of DATASET's recording."""
    from pipeline.stages.featurize import featurize as run

    p = read_params(params)
    with stage_lock(f"featurize@{dataset}"):
        written = run(p, dataset, progress=progress, workers=workers or None)
    for out in written:
        typer.echo(f"wrote {out}")


@app.command()
@command()
@_records_environment
def train(model: str, params: Path = ParamsOpt, progress: bool = ProgressOpt) -> None:
    """Build MODEL: train a network (models.MODEL), or take a peer controller's reference (analytic_models.MODEL)."""
    p = read_params(params)
    if model in p.analytic_models:  # what the build stage does for every peer
        from pipeline.stages.build import build as run_build

        with stage_lock(f"train@{model}"):
            built = run_build(p, [model])
        typer.echo(f"{model}: {built[model]['controller']} controller built from its dataset's reference frame")
        return
    from pipeline.stages.train import train as run

    with stage_lock(f"train@{model}"):
        m = run(p, model, progress=progress)
    rms = ", ".join(f"{k} {v:.3f}" for k, v in m["test_rms"].items())
    epochs = ", ".join(str(n["best_epoch"]) for n in m["networks"])
    typer.echo(f"{model}: test RMS {rms} (mm, deg) of {len(m['networks'])} networks' mean; best epochs {epochs}")


@app.command()
@command()
@_records_environment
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
        0, "--workers", "-j", min=0, max=256, help="processes running trials (0: one a core); the results are the same"
    ),
) -> None:
    """Run the servo trials of EXPERIMENT."""
    from pipeline.stages.evaluate import evaluate as run

    p = read_params(params)
    with stage_lock(f"evaluate@{experiment}"):
        m = run(p, experiment, live=live, progress=progress, connect_url=connect, workers=workers or None)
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
@command()
@_records_environment
def track(
    experiment: str,
    params: Path = ParamsOpt,
    progress: bool = ProgressOpt,
    workers: int = typer.Option(
        0, "--workers", "-j", min=0, max=256, help="processes running trials (0: one a core); the results are the same"
    ),
) -> None:
    """Run the tracking trials of EXPERIMENT (tracking_experiments.EXPERIMENT): follow a moving object."""
    from pipeline.stages.track import track as run

    p = read_params(params)
    with stage_lock(f"track@{experiment}"):
        m = run(p, experiment, progress=progress, workers=workers or None)
    for name, r in m["runs"].items():
        figures = ", ".join(
            f"{v} mm/s {s['converged_fraction']:.0%} locked, "
            f"{'–' if s['steady_rms_worst']['mm'] is None else format(s['steady_rms_worst']['mm'], '.2f')} mm / "
            f"{'–' if s['steady_rms_worst']['deg'] is None else format(s['steady_rms_worst']['deg'], '.2f')}°"
            for v, s in r["speeds"].items()
        )
        lost = "never lost" if r["lost_at_mm_s"] is None else f"lost from {r['lost_at_mm_s']:g} mm/s"
        typer.echo(f"{experiment} {name}: {figures}; {lost}")


@app.command()
@command()
@_records_environment
def report(params: Path = ParamsOpt) -> None:
    """Write the paper tables with our figures beside them."""
    from pipeline.stages.report import report as run

    p = read_params(params)
    with stage_lock("report"):
        written = run(p)
    for out in written:
        typer.echo(f"wrote {out}")


@app.command()
@command()
@_records_environment
def build(
    models: list[str] = typer.Argument(None, help="analytic_models entries (default: all)"), params: Path = ParamsOpt
) -> None:
    """Build the analytic peers' model files from their datasets' reference frames (analytic_models), all or none."""
    from pipeline.stages.build import build as run

    p = read_params(params)
    with stage_lock(*(f"train@{m}" for m in models or p.analytic_models)):
        built = run(p, models or None)
    for model, m in built.items():
        typer.echo(f"{model}: {m['controller']} controller built from its dataset's reference frame")


@app.command()
@command()
@_records_environment
def bounds(
    names: list[str] = typer.Argument(None, help="bounds entries (default: all)"), params: Path = ParamsOpt
) -> None:
    """Write data/metrics/bounds/NAME.json for each NAME (bounds.NAME), all or none: one capture's
    Cramér–Rao bound and the robot's servo floor."""
    from pipeline.io import outputs
    from pipeline.stages.bounds import bounds as run

    p = read_params(params)
    with stage_lock(*(f"bounds@{n}" for n in names or p.bounds)), outputs() as out:
        for name in names or sorted(p.bounds):
            m = run(p, name, out)
            rows = (*((f"CRLB {k}", v) for k, v in m["crlb"].items()), ("servo floor", m["servo_floor"]))
            for label, figures in rows:
                typer.echo(f"{name} {label}: " + ", ".join(f"{a} {v:.3g}" for a, v in figures.items()) + " (mm, deg)")


@app.command()
@command()
@_records_environment
def domain(
    names: list[str] = typer.Argument(None, help="convergence_domains entries (default: all)"),
    params: Path = ParamsOpt,
    progress: bool = ProgressOpt,
) -> None:
    """Write data/metrics/domain/NAME.json: converged fraction against the start offset per controller, all or none."""
    from pipeline.io import outputs
    from pipeline.stages.domain import domain as run

    p = read_params(params)
    with stage_lock(*(f"domain@{n}" for n in names or p.convergence_domains)), outputs() as out:
        for name in names or sorted(p.convergence_domains):
            m = run(p, name, progress=progress, out=out)
            for experiment, e in m["experiments"].items():
                fractions = ", ".join(f"{r}× {v['converged_fraction']:.0%}" for r, v in e["ratios"].items())
                typer.echo(f"{name} {experiment} ({e['positioner']}): converged {fractions}")


@app.command()
@command()
def figures(
    experiments: list[str] = typer.Argument(None, help="experiments (default: all)"), params: Path = ParamsOpt
) -> None:
    """Write docs/images/<experiment>.png (the first trial: reference, initial and final images) and,
    for all experiments, docs/images/learning_curves.png, convergence_domain_<name>.png and
    tracking.png; each noted in docs/images/manifest.json."""
    from pipeline.figures import write_domain_figures, write_figures, write_learning_curves, write_tracking_figure

    p = read_params(params)
    with stage_lock("figures"):  # docs/images and its manifest
        for out in write_figures(p, experiments or None):
            typer.echo(f"wrote {out}")
        if not experiments:
            typer.echo(f"wrote {write_learning_curves(p)}")
            for out in write_domain_figures(p):
                typer.echo(f"wrote {out}")
            tracking = write_tracking_figure(p)
            if tracking is not None:
                typer.echo(f"wrote {tracking}")


@app.command("acquisition-rrd")
@command()
def acquisition_rrd(
    dataset: str,
    params: Path = ParamsOpt,
    out: Path = typer.Option(None, "--out", "-o", help="default: recordings/acquire/DATASET.rrd"),
) -> None:
    """Write DATASET's acquisition as a Rerun recording (grey images, camera models, sampled rig poses)."""
    from pipeline.viz.acquisition import write_acquisition_rrd

    p = read_params(params)
    with stage_lock(f"acquisition-rrd@{dataset}"):
        written = write_acquisition_rrd(p.camera, dataset, out)
    typer.echo(f"wrote {written}")


@app.command()
@command()
def screenshot(
    rrd: Path = typer.Argument(..., help="a Rerun file (.rrd, .mcap)"),
    out: Path = typer.Argument(..., help="the PNG to write"),
    recording: str = typer.Option(
        None, "--recording", help="recording id, e.g. table4-ratio1-trial000 (default: the one the viewer opens)"
    ),
    at: int = typer.Option(
        None, "--at", min=0, max=10**9, help="put the time cursor here: a move of a trial, a sample of an acquisition"
    ),
    catalogue: bool = typer.Option(False, "--catalogue", help="show the catalogue of the file's recordings"),
) -> None:
    """Save a screenshot of the Rerun viewer showing RRD (headless: no display needed)."""
    from pipeline import images
    from pipeline.viz.screenshot import screenshot as shoot

    stages = images.producing_stages(rrd) if out.parent.resolve() == images.IMAGES_DIR.resolve() else None
    with stage_lock("figures" if stages is not None else "screenshot"):
        shown = shoot(rrd, out, recording=recording, at=at, catalogue=catalogue)
        if stages is not None:  # a docs image: noted in the manifest with what it shows
            _record(rrd, out, recording, at, catalogue, stages)
    typer.echo(f"wrote {out} ({shown})")


def _record(rrd: Path, out: Path, recording: str | None, at: int | None, catalogue: bool, stages: list[str]) -> None:
    """Note a docs image in the manifest with the command that made it and what it shows."""
    from pipeline import images

    line = " ".join(
        ["python -m pipeline screenshot", str(rrd), str(out)]
        + ([f"--recording {recording}"] if recording else [])
        + ([f"--at {at}"] if at is not None else [])
        + (["--catalogue"] if catalogue else [])
    )
    images.record(out, line, stages, ["pipeline/viz/screenshot.py"])


@app.command("check-recordings")
@command()
def check_recordings(
    paths: list[Path] = typer.Argument(None, help=".rrd files or folders (default: recordings/)"),
) -> None:
    """Check that every .rrd opens in the Rerun viewer: text its fonts draw, no view in error (headless)."""
    from tqdm import tqdm

    from pipeline.viz.check import check_file, rrd_files

    files = list(rrd_files(paths or [Path("recordings")]))
    if not files:
        raise PipelineError(f"no .rrd files under {', '.join(map(str, paths or [Path('recordings')]))}")
    failed = 0
    for path in tqdm(files, desc="check-recordings", unit="file", leave=False):
        problems = check_file(path)
        failed += bool(problems)
        tqdm.write(f"{'FAIL' if problems else 'ok  '} {path}")
        for problem in problems:
            tqdm.write(f"     {problem}")
    if failed:
        raise PipelineError(f"{failed} of {len(files)} recordings would not open cleanly in the viewer (above)")
    typer.echo(f"all {len(files)} recordings open in the viewer with no view in error")


@app.command()
@command()
def environment(
    json_out: bool = typer.Option(False, "--json", help="print this machine's fingerprint as JSON"),
    write: Path = typer.Option(None, "--write", metavar="PATH", help="write this machine's fingerprint to PATH"),
) -> None:
    """Say what differs between this machine and the one the committed dvc.lock was made in
    (environment.json): packages, Python, C library, BLAS kernels, CPU flags (docs/environment.md)."""
    from pipeline import fingerprint

    for line in fingerprint.report_lines(json_out=json_out, write_to=write):
        typer.echo(line)


ablations_app = typer.Typer(
    no_args_is_help=True, help="The paper's ablations as DVC experiments (ablations.yaml → data/tables/ablations.md)."
)
app.add_typer(ablations_app, name="ablations")
DefinitionsOpt = typer.Option(Path("ablations.yaml"), "--definitions", "-d", help="ablation definitions")
OnlyOpt = typer.Option(None, "--only", help="run only this ablation (repeatable)")


@ablations_app.command("run")
@command(isolate=False)
def ablations_run(
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, max=64, help="experiments run in parallel (dvc queue start -j)"),
    rerun: bool = typer.Option(False, "--rerun", help="run every variant again, even one already stored for HEAD"),
    only: list[str] = OnlyOpt,
    dry_run: bool = typer.Option(False, "--dry-run", help="print the dvc exp run commands, run nothing"),
    definitions: Path = DefinitionsOpt,
    scheduler: str = typer.Option(
        None,
        "--scheduler",
        metavar="ADDRESS",
        help="run the variants as Dask tasks: local[:N] (an embedded cluster of N workers) or a scheduler's "
        "address (tcp://host:8786); default: DVC's local queue (docs/sweeps.md)",
    ),
    remote: str = typer.Option(
        None,
        "--remote",
        metavar="URL",
        help="the DVC remote the tasks share outputs through (default: .dvc/tmp/sweeps/remote)",
    ),
    repo: str = typer.Option(
        None, "--repo", metavar="URL", help="what the workers `git clone` (default: this repository's path)"
    ),
) -> None:
    """Run every ablation variant not yet stored for HEAD (DVC's local queue, or Dask: --scheduler), then report."""
    from pipeline.ablations import command as ablations

    if dry_run:
        ablations.dry_run(definitions, only, echo=typer.echo)
    else:
        with stage_lock("ablations"):
            ablations.run(
                definitions,
                jobs=jobs,
                rerun=rerun,
                only=only,
                echo=typer.echo,
                scheduler=scheduler,
                remote=remote,
                repo=repo,
            )


@ablations_app.command("report")
@command(isolate=False)
def ablations_report(
    definitions: Path = DefinitionsOpt,
    rev: str = typer.Option(None, "--rev", help="baseline commit the experiments ran from (default: HEAD)"),
) -> None:
    """Write data/tables/ablations.md and docs/images/ablations_*.png from the stored experiments."""
    from pipeline.ablations import command as ablations

    with stage_lock("ablations"):
        ablations.report(definitions, echo=typer.echo, rev=rev)


def main() -> None:  # pragma: no cover
    app(prog_name="python -m pipeline")


if __name__ == "__main__":  # pragma: no cover
    main()
