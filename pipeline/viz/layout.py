"""The default layouts (Rerun blueprints) of a trial recording and of an acquisition, and the
entity paths they show. A blueprint belongs to an application (an experiment), so one layout
serves every trial of the experiment; view and container ids are fixed (:func:`fix_ids`), so the
same experiment always gets the same blueprint bytes.

Trial layout, left to right: the images (current over reference, one column a camera: a mono
model shows only its camera); the outcome with its reason, the move-by-move log (stage, image
error, error norms, the hand-over) and the rig in 3-D; the plots (commanded moves and true
error, translation in mm and rotation in deg apart, then log₁₀ |error| of each axis, which
shows the last moves' sub-millimetre convergence that a linear axis set by move 0 flattens,
then the image error). Every plot shares one time axis (``LinkToGlobal``) and draws an axis in
the same colour (:data:`~pipeline.viz.style.AXIS_COLORS`); the stages of a two-stage trial are
separate series with their own marker.
"""

from __future__ import annotations

import uuid
from dataclasses import dataclass

import rerun.blueprint as rrb

from pipeline.viz.style import IMAGE_ERROR_UNITS

# --- entity paths -------------------------------------------------------------------------
WORLD = "world"
RIG = "world/rig"
TRAJECTORY = "world/trajectory"
REFERENCE_POSE = "world/reference_pose"
SCENE = "world/scene"
OUTCOME = "outcome"  # TextDocument: status, reason, final error (static)
MOVES_LOG = "moves"  # TextLog: one line per image, the hand-over, the outcome
PLOTS = "plots"
SAMPLES_LOG = "samples"  # acquisition: one line per sample (index, split, displacement)
DISPLACEMENT_T = "displacement/T_mm"  # acquisition: the sample's displacement, per axis
DISPLACEMENT_R = "displacement/R_deg"


def camera_entity(camera: str) -> str:
    """The pinhole of ``camera`` (moves with the rig in the 3-D view); its image is ``…/image``."""
    return f"{RIG}/{camera}"


def reference_entity(camera: str) -> str:
    return f"reference/{camera}"


def marks_entity(parent: str, stage: str) -> str:
    """Where a stage's marks are drawn on an image entity (cleared when the stage ends)."""
    return f"{parent}/marks/{stage}"


@dataclass(frozen=True)
class Plot:
    """One time-series quantity: ``plots/<key>/<stage>`` holds each stage's series."""

    key: str
    title: str
    axes: tuple[str, ...]  # series names (tx …) or () for a single unnamed series


TRANSLATION, ROTATION = ("tx", "ty", "tz"), ("rx", "ry", "rz")
MOVE_T = Plot("move_T_mm", "commanded move T (mm)", TRANSLATION)
MOVE_R = Plot("move_R_deg", "commanded move R (deg)", ROTATION)
ERROR_T = Plot("error_T_mm", "true error T (mm)", TRANSLATION)
ERROR_R = Plot("error_R_deg", "true error R (deg)", ROTATION)
LOG_ERROR_T = Plot("log10_abs_error_T_mm", "log₁₀ |true error| T (mm)", TRANSLATION)
LOG_ERROR_R = Plot("log10_abs_error_R_deg", "log₁₀ |true error| R (deg)", ROTATION)
AXIS_PLOTS = (MOVE_T, MOVE_R, ERROR_T, ERROR_R, LOG_ERROR_T, LOG_ERROR_R)
# an ensemble's disagreement (std of its networks' estimates) at each image: the servo's own uncertainty
SPREAD_T = Plot("spread_T_mm", "ensemble spread T (mm)", TRANSLATION)
SPREAD_R = Plot("spread_R_deg", "ensemble spread R (deg)", ROTATION)
SPREAD_PLOTS = (SPREAD_T, SPREAD_R)


def image_error_plot(image_error_name: str) -> Plot:
    """The log₁₀ image error plot of a controller whose trials-table column is ``image_error_name``."""
    unit = IMAGE_ERROR_UNITS.get(image_error_name, image_error_name)
    return Plot(f"log10_{image_error_name}", f"log₁₀ image error ({unit})", ())


def plot_entity(plot: Plot, stage: str) -> str:
    return f"{PLOTS}/{plot.key}/{stage}"


# --- blueprints ---------------------------------------------------------------------------
def fix_ids(blueprint: rrb.Blueprint, namespace: str) -> rrb.Blueprint:
    """Replace the random ids of the blueprint's containers and views by ids derived from
    ``namespace`` and their place in the tree (UUIDv5), so the blueprint's bytes are stable."""
    base = uuid.uuid5(uuid.NAMESPACE_URL, f"pipeline.viz.layout/{namespace}")

    def walk(node, where: str) -> None:
        node.id = uuid.uuid5(base, where)
        if isinstance(node, rrb.Container):
            for i, child in enumerate(node.contents):
                walk(child, f"{where}/{i}")

    walk(blueprint.root_container, "root")
    return blueprint


def views(blueprint: rrb.Blueprint) -> list[rrb.View]:
    """Every view of the blueprint, depth first."""
    out: list[rrb.View] = []

    def walk(node) -> None:
        if isinstance(node, rrb.View):
            out.append(node)
        else:
            for child in node.contents:
                walk(child)

    walk(blueprint.root_container)
    return out


def _log_columns(timeline: str) -> rrb.TextLogColumns:
    """The time, the level (coloured: a hand-over WARN, a divergence ERROR) and the text; not
    the entity path, the same on every line."""
    enc = rrb.encodings
    return rrb.TextLogColumns(
        timeline_columns=[enc.TimelineColumn(timeline)],
        text_log_columns=[
            enc.TextLogColumn("EntityPath", visible=False),
            enc.TextLogColumn("LogLevel"),
            enc.TextLogColumn("Body"),
        ],
    )


def _time_series(plot: Plot) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        origin=f"{PLOTS}/{plot.key}",
        name=plot.title,
        axis_x=rrb.TimeAxis(link="LinkToGlobal"),
        plot_legend=rrb.PlotLegend("LeftBottom" if plot.key.startswith("log10") else "RightTop"),
    )


def _image(origin: str, name: str, size_px: tuple[int, int]) -> rrb.Spatial2DView:
    w, h = size_px
    return rrb.Spatial2DView(origin=origin, name=name, visual_bounds=rrb.VisualBounds2D(x_range=[0, w], y_range=[0, h]))


def trial_blueprint(
    application_id: str,
    stages: tuple[str, ...],
    cameras: tuple[str, ...],
    image_error_names: tuple[str, ...],
    image_size_px: tuple[int, int],
    spread: bool = False,
) -> rrb.Blueprint:
    """The default layout of the trials of ``application_id`` (an experiment).

    ``stages``: the servo stages (coarse, fine); ``cameras``: those the experiment's controllers
    use (a mono model: one); ``image_error_names``: their image-error columns (one plot each);
    ``image_size_px``: (width, height); ``spread``: a stage is an ensemble (its spread plots).
    """
    columns = [
        rrb.Vertical(
            _image(camera_entity(c), f"current {c}", image_size_px),
            _image(reference_entity(c), f"reference {c}", image_size_px),
            name=f"{c} camera",
        )
        for c in cameras
    ]
    images = columns[0] if len(columns) == 1 else rrb.Horizontal(*columns, name="cameras")
    middle = rrb.Vertical(
        rrb.TextDocumentView(origin=OUTCOME, name="outcome"),
        rrb.TextLogView(
            origin=MOVES_LOG,
            name="moves: " + ("stage, " if len(stages) > 1 else "") + "image error, error",
            columns=_log_columns("move"),
        ),
        rrb.Spatial3DView(origin=WORLD, name="rig in 3-D (reference frame, mm)"),
        row_shares=[1.4, 2.0, 2.0],
    )
    plots = rrb.Vertical(
        *(rrb.Horizontal(_time_series(t), _time_series(r)) for t, r in zip(AXIS_PLOTS[::2], AXIS_PLOTS[1::2])),
        *([rrb.Horizontal(_time_series(SPREAD_T), _time_series(SPREAD_R))] if spread else []),
        rrb.Horizontal(*(_time_series(image_error_plot(n)) for n in image_error_names)),
        name="plots",
    )
    image_share = 0.9 * len(cameras)
    blueprint = rrb.Blueprint(
        rrb.Horizontal(images, middle, plots, column_shares=[image_share, 1.5, 1.9]),
        rrb.TimePanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        collapse_panels=False,
    )
    return fix_ids(blueprint, f"trials/{application_id}")


def acquisition_blueprint(
    application_id: str, cameras: tuple[str, ...], image_size_px: tuple[int, int]
) -> rrb.Blueprint:
    """The default layout of an acquisition: its images, the rig in 3-D, the sampled displacements."""
    images = [_image(camera_entity(c), f"{c} camera", image_size_px) for c in cameras]
    blueprint = rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(*images),
            rrb.Vertical(
                rrb.Spatial3DView(origin=WORLD, name="sampled rig poses (reference frame, mm)"),
                rrb.TextLogView(
                    origin=SAMPLES_LOG, name="samples: split, displacement", columns=_log_columns("sample")
                ),
                row_shares=[2.0, 1.0],
            ),
            rrb.Vertical(
                *(
                    rrb.TimeSeriesView(origin=p, name=t, axis_x=rrb.TimeAxis(link="LinkToGlobal"))
                    for p, t in ((DISPLACEMENT_T, "displacement T (mm)"), (DISPLACEMENT_R, "displacement R (deg)"))
                )
            ),
            column_shares=[1.0, 1.4, 1.4],
        ),
        rrb.SelectionPanel(state="collapsed"),
        collapse_panels=False,
    )
    return fix_ids(blueprint, f"acquisition/{application_id}")
