"""The default layouts (pipeline/viz/layout.py): stable ids, the views a user needs, units."""

from __future__ import annotations

import rerun.blueprint as rrb

from pipeline.viz import layout
from pipeline.viz.style import AXIS_COLORS


def _trials(app="table4", stages=("coarse", "fine"), cameras=("left", "right")):
    return layout.trial_blueprint(app, stages, cameras, ("image_error_px",), (128, 128))


def test_ids_are_fixed_by_the_experiment_and_place_in_the_tree():
    ids = [v.id for v in layout.views(_trials())]
    assert ids == [v.id for v in layout.views(_trials())]
    assert len(set(ids)) == len(ids)
    assert not set(ids) & {v.id for v in layout.views(_trials(app="table1"))}


def test_outcome_moves_log_and_plots_are_in_the_default_layout():
    views = {v.class_identifier: [] for v in layout.views(_trials())}
    for v in layout.views(_trials()):
        views[v.class_identifier].append(str(v.origin))
    assert views["TextDocument"] == [layout.OUTCOME] and views["TextLog"] == [layout.MOVES_LOG]
    assert views["3D"] == [layout.WORLD]
    assert sorted(views["2D"]) == ["reference/left", "reference/right", "world/rig/left", "world/rig/right"]
    plots = {p.split("/", 1)[1] for p in views["TimeSeries"]}
    assert plots == {p.key for p in layout.AXIS_PLOTS} | {"log10_image_error_px"}


def test_translation_and_rotation_are_apart_with_units_and_one_time_axis():
    for v in layout.views(_trials()):
        if v.class_identifier != "TimeSeries":
            continue
        title = str(v.name)
        assert ("(mm)" in title) != ("(deg)" in title) or "image error" in title, title
        link = v.properties["TimeAxis"].link.as_arrow_array().to_pylist()
        assert link == [rrb.components.LinkAxis.LinkToGlobal.value]  # one x-range for all plots
    for plot in layout.AXIS_PLOTS:
        assert plot.axes in (layout.TRANSLATION, layout.ROTATION)
        assert ("_T_" in plot.key) == (plot.axes == layout.TRANSLATION)


def test_axis_colours_are_distinct_within_translation_and_within_rotation():
    assert len({AXIS_COLORS[a] for a in layout.TRANSLATION}) == 3
    assert len({AXIS_COLORS[a] for a in layout.ROTATION}) == 3


def test_a_mono_layout_gives_its_camera_the_whole_image_column():
    views = layout.views(_trials(app="table1", stages=("coarse",), cameras=("left",)))
    assert [str(v.origin) for v in views if v.class_identifier == "2D"] == ["world/rig/left", "reference/left"]
    assert "stage" not in str(next(v.name for v in views if v.class_identifier == "TextLog"))


def test_the_acquisition_layout_shows_images_poses_and_labels():
    views = layout.views(layout.acquisition_blueprint("acquisition points4", ("left", "right"), (128, 128)))
    assert {(v.class_identifier, str(v.origin)) for v in views} == {
        ("2D", "world/rig/left"),
        ("2D", "world/rig/right"),
        ("3D", "world"),
        ("TextLog", layout.SAMPLES_LOG),
        ("TimeSeries", layout.DISPLACEMENT_T),
        ("TimeSeries", layout.DISPLACEMENT_R),
    }
