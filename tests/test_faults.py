"""Bad input and faults, by class (docs/bad-input.md, "The classes"), each with generated cases.

1. the error boundary: every command, every usage error, any bug: one line, exit 2;
2. values checked for what they mean: numbers within bounds, names that are file names, YAML
   that is a tree, feature tables, reference states and model files that are what they say,
   imported bags whose stamps keep their order;
3. runs that cannot break each other: stage locks, temporaries swept only when their owner is gone;
4. nothing left behind: the run's temporary directory (worker pools', torch's) removed on every exit.

Stage runs that need a process of their own (kills, the temporary directory) are in the slow
part at the end.
"""

from __future__ import annotations

import copy
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import typing
import warnings
from pathlib import Path

import annotated_types
import numpy as np
import polars as pl
import pytest
import ros2_bags as rb
import yaml
from conftest import ROOT, default_params_dict, files_under, tiny_params_dict
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import BaseModel
from recording.test_importer import displacements, lab_params
from test_params import NUMBERS, _set
from typer.testing import CliRunner

from pipeline import paths, runs
from pipeline.cli import ablations_app, app
from pipeline.config import load_params, parse_params
from pipeline.dataset import read_features, read_reference
from pipeline.errors import BusyError, ParamsError, PipelineError, RecordingError
from pipeline.io import sweep_stale_temporaries, temporary_beside
from pipeline.recording.importer import read_foreign
from pipeline.settings import is_name
from pipeline.stages.positioners import checked_positioner

CENTER = 750.0


def cli(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(app, list(args))
    assert "Traceback" not in result.output, result.output
    return result.exit_code, result.stderr.strip()


def one_line_error(code: int, err: str) -> str:
    assert code == 2, err
    assert len(err.splitlines()) == 1 and err.startswith("error: "), err
    return err


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def write_params(d: dict, path: Path = Path("params.yaml")) -> None:
    path.write_text(yaml.safe_dump(d, sort_keys=False))


# =========================================================================== 1. the error boundary


def _commands():
    for info in app.registered_commands:
        yield info.name or info.callback.__name__, info.callback
    for info in ablations_app.registered_commands:
        yield f"ablations {info.name}", info.callback


def test_every_command_is_inside_the_error_boundary():
    names = [name for name, callback in _commands() if not getattr(callback, "inside_boundary", False)]
    assert not names, f"commands outside pipeline.boundary.command: {names}"
    assert len(list(_commands())) >= 12


# The arguments each command needs to reach its params file (or its own input).
COMMAND_ARGS = {
    "acquire": ["acquire", "points4"],
    "featurize": ["featurize", "points4"],
    "train": ["train", "points4_points"],
    "evaluate": ["evaluate", "table1"],
    "report": ["report"],
    "build": ["build"],
    "bounds": ["bounds"],
    "domain": ["domain"],
    "figures": ["figures"],
    "acquisition-rrd": ["acquisition-rrd", "points4"],
    "screenshot": ["screenshot", "missing.rrd", "out.png"],
    "check-recordings": ["check-recordings", "missing.rrd"],
    "track": ["track", "tracking_points4"],
    "ablations run": ["ablations", "run", "--dry-run"],
    "ablations report": ["ablations", "report"],
}


# Commands that need no input: without one they still succeed (environment compares this
# machine with an environment.json, if there is one).
NEEDS_NO_INPUT = {"environment"}


def test_every_command_has_a_case_here():
    assert {name for name, _ in _commands()} == set(COMMAND_ARGS) | NEEDS_NO_INPUT


@pytest.mark.parametrize("command", sorted(COMMAND_ARGS))
def test_every_command_without_its_input_is_one_line(root, command):
    """No params file (or, for screenshot, no recording): one line naming the file, nothing written."""
    err = one_line_error(*cli(*COMMAND_ARGS[command]))
    assert "params.yaml" in err or "missing.rrd" in err, err
    assert files_under(root) == []


@pytest.mark.parametrize(
    "argv",
    [
        ["frobnicate"],
        ["train"],
        ["train", "points4_points", "--bogus"],
        ["featurize", "points4", "--workers", "-1"],
        ["featurize", "points4", "--workers", "many"],
        ["evaluate", "table1", "--params"],
        ["ablations", "frobnicate"],
        ["ablations", "run", "--jobs", "0"],
        ["screenshot", "a.rrd"],
        ["featurize", "points4", "--workers", "100000"],
        ["evaluate", "table1", "--workers", str(2**64)],
        ["screenshot", "a.rrd", "b.png", "--at", "-1"],
    ],
)
def test_usage_errors_are_one_line(root, argv):
    err = one_line_error(*cli(*argv))
    assert "--help" in err


TOKENS = [
    *(args[0] for args in COMMAND_ARGS.values()),
    "run",
    "report",
    "points4",
    "table1",
    "--params",
    "-p",
    "--workers",
    "-j",
    "--no-progress",
    "--live",
    "--debug",
    "--at",
    "-1",
    "0",
    "999999999999999999999",
    "../x",
    "",
    "ä",
    "--",
]


@given(argv=st.lists(st.one_of(st.sampled_from(TOKENS), st.text(max_size=8)), max_size=5))
@settings(max_examples=60)
def test_any_command_line_ends_in_at_most_one_error_line(tmp_path_factory, monkeypatch, argv):
    """Whatever is typed (in a folder without params.yaml): its help, or one error line, status 2."""
    monkeypatch.chdir(tmp_path_factory.mktemp("argv"))
    monkeypatch.setenv("PIPELINE_DEBUG", "0")  # --debug sets it; restored after the test
    result = CliRunner().invoke(app, argv)
    os.environ["PIPELINE_DEBUG"] = "0"  # for the next example
    assert "Traceback" not in result.output
    assert result.exit_code in (0, 2), (argv, result.exit_code, result.output)
    if result.exit_code:
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), (argv, result.stderr)


def test_an_unknown_command_is_one_line_from_the_shell(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "pipeline", "frobnicate"],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        "error: python -m pipeline: No such command 'frobnicate'. (see python -m pipeline --help)"
    ]


BUGS = [
    ZeroDivisionError("division by zero"),
    KeyError("ratios"),
    AttributeError("x"),
    RecursionError(),
    AssertionError(),
]


@given(bug=st.sampled_from(BUGS), debug=st.booleans())
@settings(max_examples=10)
def test_a_bug_is_one_line_naming_the_command_and_its_log(tmp_path_factory, monkeypatch, bug, debug):
    root = tmp_path_factory.mktemp("bug")
    monkeypatch.chdir(root)
    monkeypatch.setenv("PIPELINE_DEBUG", "0")  # --debug sets it; restored after the test
    write_params(tiny_params_dict())

    def broken(params):
        raise bug

    monkeypatch.setattr("pipeline.stages.report.report", broken)
    result = CliRunner().invoke(app, [*(["--debug"] if debug else []), "report"])
    os.environ["PIPELINE_DEBUG"] = "0"  # for the next example
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    line = lines[-1]
    assert line.startswith(f"error: bug: `report` failed with {type(bug).__name__}") and "please report it" in line
    log = Path(line.split("the traceback is in ", 1)[1].split(";", 1)[0])
    assert log.parent == Path(".pipeline/logs") and "Traceback" in log.read_text()
    assert ("Traceback" in result.stderr) == debug  # on the terminal only when asked
    assert [f for f in files_under(root) if not f.startswith(".pipeline/logs/")] == ["params.yaml"]


def test_a_library_that_exits_is_a_bug_not_a_silent_exit(root, monkeypatch):
    write_params(tiny_params_dict())

    def exits(params):
        sys.exit(3)

    monkeypatch.setattr("pipeline.stages.report.report", exits)
    code, err = cli("report")
    assert one_line_error(code, err).startswith("error: bug: `report` failed with SystemExit: 3")


@pytest.mark.parametrize(
    "content",
    [b"", b"garbage" * 100, b"RRF", b"\x89MCA", b"PK\x03\x04zipped"],
    ids=["empty", "text", "cut", "mcap?", "zip"],
)
def test_a_file_to_screenshot_that_is_no_recording_is_one_line(root, content):
    (root / "x.rrd").write_bytes(content)
    err = one_line_error(*cli("screenshot", "x.rrd", "out.png"))
    assert "x.rrd: not a Rerun recording (.rrd) or an MCAP file" in err
    assert files_under(root) == ["x.rrd"]


def test_a_warning_of_a_failed_command_is_kept_back(root, monkeypatch):
    write_params(tiny_params_dict())

    def noisy(params):
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        raise PipelineError("data/x.json: broken")

    monkeypatch.setattr("pipeline.stages.report.report", noisy)
    result = CliRunner().invoke(app, ["report"])
    assert result.exit_code == 2 and result.stderr.strip() == "error: data/x.json: broken"


# =========================================================================== 2. values, for what they mean

BEYOND = [1e308, -1e308, 2**64, -(2**64), "nan", ".inf", "1e308", "NaN"]


@given(leaf=st.sampled_from(NUMBERS), bad=st.sampled_from(BEYOND))
@settings(max_examples=100)
def test_every_number_in_params_refuses_values_beyond_its_bounds(leaf, bad):
    """Any number of params.yaml at ±1e308, ±2**64 or a NaN-ish string: one line naming it
    (every field has bounds on both sides: the schema test below; test_params.py tries every
    number with NaN and ±inf)."""
    dotted, keys = leaf
    d = copy.deepcopy(default_params_dict())
    _set(d, keys, bad)
    with pytest.raises(ParamsError) as err:
        parse_params(d)
    assert dotted in str(err.value) and "\n" not in str(err.value), str(err.value)


@given(
    leaf=st.sampled_from(NUMBERS),
    text=st.sampled_from([".nan", ".inf", "-.inf", "1e308", "-1e308", "1e400", "18446744073709551616", "'12'"]),
)
def test_every_number_read_from_yaml_text_is_named(tmp_path_factory, leaf, text):
    dotted, keys = leaf
    d = copy.deepcopy(default_params_dict())
    _set(d, keys, "__BAD__")
    path = tmp_path_factory.mktemp("yaml") / "params.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False).replace("__BAD__", text))
    with pytest.raises(ParamsError) as err:
        load_params(path)
    assert dotted in str(err.value) and "\n" not in str(err.value), str(err.value)


def _numeric_fields(cls: type[BaseModel], seen: set) -> typing.Iterator[tuple[str, list]]:
    """(where, metadata) of every int and float field and list item of a section, recursively."""
    if cls in seen:
        return
    seen.add(cls)

    def walk(tp, where, metadata):
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        if origin is typing.Annotated:
            inner = [m for a in args[1:] for m in getattr(a, "metadata", [a])]
            yield from walk(args[0], where, [*metadata, *inner])
        elif isinstance(tp, type) and issubclass(tp, BaseModel):
            yield from _numeric_fields(tp, seen)
        elif tp in (int, float):
            yield where, metadata
        elif args:
            for a in args:
                yield from walk(
                    a, f"{where}[]" if origin in (list, dict) else where, metadata if origin not in (list, dict) else []
                )

    for name, f in cls.model_fields.items():
        yield from walk(f.annotation, f"{cls.__name__}.{name}", list(f.metadata))


def _list_fields(cls: type[BaseModel], seen: set) -> typing.Iterator[tuple[str, list]]:
    """(where, metadata) of every list field of a section, recursively."""
    if cls in seen:
        return
    seen.add(cls)

    def walk(tp, where, metadata):
        origin, args = typing.get_origin(tp), typing.get_args(tp)
        if origin is typing.Annotated:
            yield from walk(args[0], where, [*metadata, *[m for a in args[1:] for m in getattr(a, "metadata", [a])]])
        elif isinstance(tp, type) and issubclass(tp, BaseModel):
            yield from _list_fields(tp, seen)
        elif origin in (list, tuple):
            yield where, metadata
            for a in args:
                yield from walk(a, f"{where}[]", [])
        else:
            for a in args:
                yield from walk(a, where, [] if origin is dict else metadata)

    for name, f in cls.model_fields.items():
        yield from walk(f.annotation, f"{cls.__name__}.{name}", list(f.metadata))


def section_classes() -> list[type[BaseModel]]:
    """Every class a params file is checked by: ParamsFile's own, the lazily checked sections',
    every registered kind's (a scene's, a controller's, a descriptor's, a target's)."""
    import importlib

    from pipeline.config import SECTION_CLASSES, ParamsFile
    from pipeline.controllers import CONTROLLERS
    from pipeline.descriptors import DESCRIPTORS
    from pipeline.descriptors import settings_class as descriptor_settings
    from pipeline.scenes import SCENES
    from pipeline.scenes import settings_class as scene_settings
    from pipeline.tracking.target import TARGET_CLASSES

    found: list[type[BaseModel]] = [ParamsFile]
    found += [getattr(importlib.import_module(module), name) for module, name in SECTION_CLASSES.values()]
    found += [scene_settings(kind) for kind in SCENES.names()]
    found += [CONTROLLERS[name].meta["settings"] for name in CONTROLLERS.names()]
    found += [descriptor_settings(name) for name in DESCRIPTORS.names()]
    found += list(TARGET_CLASSES.values())
    return list(dict.fromkeys(found))


def test_every_list_of_params_has_a_longest_length():
    """A list is a count too (hidden layers, ratios): none without a maximum length."""
    seen: set = set()
    fields = [f for cls in section_classes() for f in _list_fields(cls, seen)]
    assert len(fields) > 10
    unbounded = [w for w, meta in fields if not any(isinstance(m, annotated_types.MaxLen) for m in meta)]
    assert not unbounded, f"lists without a max_length: {unbounded}"


def test_every_number_field_of_params_has_bounds_on_both_sides():
    """What keeps the arithmetic finite: no int or float in params without a lower and an upper bound."""
    lower = (annotated_types.Ge, annotated_types.Gt)
    upper = (annotated_types.Le, annotated_types.Lt)
    seen: set = set()
    fields = [f for cls in section_classes() for f in _numeric_fields(cls, seen)]
    assert len(fields) > 100
    unbounded = [
        where
        for where, meta in fields
        if not (any(isinstance(m, lower) for m in meta) and any(isinstance(m, upper) for m in meta))
    ]
    assert not unbounded, f"numbers without a lower and an upper bound: {unbounded}"


EXTREMES = [
    (scene, key, value)
    for scene in ("points4", "valve", "cylinder_head")
    for key, values in (
        ("camera.focal_length_px", (1e-9, 100_000.0)),
        ("camera.stereo_baseline_mm", (0.0, 10_000.0)),
        (f"scenes.{scene}.distance_mm", (1e-9, 10_000.0)),
        ("robot.repeatability_mm", (10.0,)),
        ("sensor.gain_std", (0.5,)),
    )
    for value in values
]


@pytest.mark.parametrize("scene, key, value", EXTREMES)
def test_numbers_at_their_bounds_keep_the_simulator_finite(root, scene, key, value):
    """At a bound, acquire either records or says why not (the object is behind the camera, …),
    and numpy never overflows (a warning is an error here)."""
    from pipeline.stages.acquire import acquire

    d = tiny_params_dict()
    d["datasets"][scene].update(train=3, test=1, reference_repeats=0)
    _set(d, key.split("."), value)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            acquire(parse_params(d), scene, progress=False)
        except PipelineError:
            assert files_under(root) == []


SECTIONS = [
    "scenes",
    "datasets",
    "imports",
    "perturbations",
    "models",
    "analytic_models",
    "experiments",
    "two_stage_experiments",
    "bounds",
    "convergence_domains",
]
NOT_NAMES = st.one_of(
    st.sampled_from(["../../../outside", "..", ".", "/etc/x", "a/b", "a\\b", "a.b", "a b", "", "-x", "ä", "a\nb"]),
    st.text(min_size=1, max_size=12).filter(lambda s: not is_name(s)),
)


@given(section=st.sampled_from(SECTIONS), name=NOT_NAMES)
def test_a_key_that_names_files_must_be_a_name(section, name):
    d = lab_params("ext/lab.mcap")
    table = d[section]
    table[name] = copy.deepcopy(next(iter(table.values())))
    with pytest.raises(ParamsError) as err:
        parse_params(d)
    assert "not a name" in str(err.value) and "\n" not in str(err.value), str(err.value)


@given(name=NOT_NAMES, where=st.sampled_from([paths.recording, paths.features_dir, paths.model_prefix, paths.trials]))
def test_no_name_that_is_not_a_name_becomes_a_path(name, where):
    with pytest.raises(ParamsError, match="is not a name"):
        where(name)


@given(axis=st.integers(0, 2), value=st.one_of(st.floats(5000.01, 1e308), st.floats(-1e308, -5000.01)))
def test_a_hand_eye_translation_beyond_physical_bounds_is_named(axis, value):
    d = lab_params("ext/lab.mcap")
    d["imports"]["lab"]["rig_in_tool"] = {"translation_mm": [0.0, 0.0, 0.0], "rotation_deg": [0.0, 0.0, 0.0]}
    d["imports"]["lab"]["rig_in_tool"]["translation_mm"][axis] = value
    with pytest.raises(ParamsError, match=rf"imports\.lab\.rig_in_tool\.translation_mm\.{axis}: "):
        parse_params(d)


@given(
    where=st.sampled_from(["robot.options", "datasets.points4.descriptors", "camera", "models.points4_points.hidden"]),
    kind=st.sampled_from(["&a [*a]", "&a {x: *a}", "&a [1, [2, *a]]"]),
)
def test_yaml_that_refers_to_itself_is_one_line(tmp_path_factory, where, kind):
    d = copy.deepcopy(default_params_dict())
    _set(d, where.split("."), "__SELF__")
    path = tmp_path_factory.mktemp("alias") / "params.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False).replace("__SELF__", kind))
    with pytest.raises(ParamsError, match="refers to itself") as err:
        load_params(path)
    assert where in str(err.value) and "\n" not in str(err.value)


def test_yaml_that_expands_without_end_is_one_line(tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    (tmp_path / "params.yaml").write_text("\n".join(lines) + "\n")
    with pytest.raises(ParamsError, match="expand to more than"):
        load_params(tmp_path / "params.yaml")


@pytest.mark.parametrize("where", ["/dev/zero", "/dev/null", "a directory", "a fifo"])
def test_a_params_path_that_is_no_file_is_one_line(tmp_path, where):
    if where == "a directory":
        where = str(tmp_path)
    elif where == "a fifo":
        where = str(tmp_path / "fifo")
        os.mkfifo(where)
    elif not os.path.exists(where):
        pytest.skip(f"no {where}")
    with pytest.raises(ParamsError, match="is not a regular file"):
        load_params(where)


def test_yaml_nested_without_end_is_one_line(tmp_path):
    (tmp_path / "params.yaml").write_text("robot: {options: " + "[" * 200 + "]" * 200 + "}\n")
    with pytest.raises(ParamsError, match="nested"):
        load_params(tmp_path / "params.yaml")


# --------------------------------------------------------------------------- feature tables


@pytest.fixture(scope="module")
def table_bytes(trained_points4) -> bytes:
    return (trained_points4 / "data/features/points4/points.parquet").read_bytes()


SPLIT_COUNTS = {"reference": 1, "reference_repeat": 128, "train": 300, "test": 60}


def _mutated_table(data: bytes, kind: str, i: int, path: Path) -> None:
    t = pl.read_parquet(data)
    n = t.height
    if kind == "drop_train_rows":
        train = t.filter(pl.col("split") == "train")["sample"].to_list()
        t = t.filter(~pl.col("sample").is_in(train[: 1 + i % len(train)]))
    elif kind in ("nan_label", "inf_label", "null_label"):
        value = {"nan_label": float("nan"), "inf_label": float("inf"), "null_label": None}[kind]
        axis = ["tx", "ty", "tz", "rx", "ry", "rz"][i % 6]
        t = t.with_columns(pl.when(pl.col("sample") == i % n).then(value).otherwise(pl.col(axis)).alias(axis))
    elif kind == "string_column":
        column = [c for c in t.columns if c.startswith("left_")][i % 8]
        t = t.with_columns(pl.col(column).cast(pl.String))
    elif kind == "duplicate_sample":
        t = pl.concat([t, t.slice(i % n, 1)])
    elif kind == "unknown_split":
        t = t.with_columns(
            pl.when(pl.col("sample") == i % n).then(pl.lit("validation")).otherwise(pl.col("split")).alias("split")
        )
    elif kind == "two_references":
        t = t.with_columns(
            pl.when(pl.col("sample") == 1 + i % (n - 1))
            .then(pl.lit("reference"))
            .otherwise(pl.col("split"))
            .alias("split")
        )
    if kind == "truncated":
        path.write_bytes(data[: int(len(data) * (i % 100) / 100)])
    elif kind == "zeroed":
        b = bytearray(data)
        at = (i * 7919) % max(1, len(b) - 64)
        b[at : at + 64] = bytes(64)
        path.write_bytes(bytes(b))
    else:
        t.write_parquet(path)


TABLE_FAULTS = [
    "drop_train_rows",
    "nan_label",
    "inf_label",
    "null_label",
    "string_column",
    "duplicate_sample",
    "unknown_split",
    "two_references",
    "truncated",
]


@given(kind=st.sampled_from(TABLE_FAULTS), i=st.integers(0, 10_000))
def test_a_feature_table_that_is_not_what_the_dataset_says_is_refused(tmp_path_factory, table_bytes, kind, i):
    path = tmp_path_factory.mktemp("table") / "points.parquet"
    _mutated_table(table_bytes, kind, i, path)
    with pytest.raises(PipelineError, match=str(path)):
        read_features(path, SPLIT_COUNTS, "datasets.points4")


@given(i=st.integers(0, 10_000))
def test_a_corrupt_feature_table_is_refused_or_reads_whole(tmp_path_factory, table_bytes, i):
    """Zeroed bytes: parquet's checksums do not catch everything, so a table may still read; if
    it does, it is a well-formed one."""
    path = tmp_path_factory.mktemp("table") / "points.parquet"
    _mutated_table(table_bytes, "zeroed", i, path)
    try:
        t = read_features(path, SPLIT_COUNTS, "datasets.points4")
    except PipelineError:
        return
    assert np.all(np.isfinite(t.select(["tx", "ty", "tz", "rx", "ry", "rz"]).to_numpy()))


def test_the_table_check_holds_for_the_project_table(trained_points4):
    read_features(trained_points4 / "data/features/points4/points.parquet", SPLIT_COUNTS, "datasets.points4")


REFERENCE_KEYS = ["cameras", "descriptor_settings", "rotation_center_mm", "columns", "source", "dataset"]


@given(
    kind=st.sampled_from(["delete", "huge", "string", "truncate", "nan"]),
    key=st.sampled_from(REFERENCE_KEYS),
    cut=st.floats(0.0, 0.99),
)
def test_a_reference_state_that_is_not_what_featurize_writes_is_refused(
    tmp_path_factory, trained_points4, kind, key, cut
):
    data = json.loads((trained_points4 / "data/features/points4/points.reference.json").read_text())
    path = tmp_path_factory.mktemp("ref") / "points.reference.json"
    if kind == "delete":
        del data[key]
    elif kind == "huge":
        data["rotation_center_mm"] = 1e308
    elif kind == "string":
        data["rotation_center_mm"] = "750"
    elif kind == "nan":
        data["cameras"]["left"]["values"][0] = float("nan")
    text = json.dumps(data)
    path.write_text(text[: int(len(text) * cut)] if kind == "truncate" else text)
    with pytest.raises(PipelineError, match=str(path)):
        read_reference(path, "points4")


@given(kind=st.sampled_from(["truncated", "garbage", "smaller", "colour", "16-bit", "empty"]), cut=st.floats(0.0, 0.95))
@settings(max_examples=20)
def test_a_reference_image_that_is_not_the_cameras_is_refused(tmp_path_factory, trained_points4, kind, cut):
    import cv2

    from pipeline.dataset import read_reference_image

    good = trained_points4 / "data/features/points4/reference_left.png"
    camera = json.loads((trained_points4 / "data/features/points4/points.reference.json").read_text())["camera"]
    img = cv2.imread(str(good), cv2.IMREAD_UNCHANGED)
    path = tmp_path_factory.mktemp("png") / "reference_left.png"
    data = good.read_bytes()
    if kind == "truncated":
        path.write_bytes(data[: int(len(data) * cut)])
    elif kind == "garbage":
        path.write_bytes(bytes(range(256)) * 4)
    elif kind == "empty":
        path.write_bytes(b"")
    else:
        other = {
            "smaller": img[: img.shape[0] // 2],
            "colour": cv2.cvtColor(img, cv2.COLOR_GRAY2BGR),
            "16-bit": img.astype(np.uint16) * 256,
        }[kind]
        cv2.imwrite(str(path), other)
    with pytest.raises(PipelineError, match=str(path)):
        read_reference_image(path, camera, "points4")


# --------------------------------------------------------------------------- model files


@pytest.fixture(scope="module")
def model_project(trained_points4, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("model")
    shutil.copytree(trained_points4 / "data/models", root / "data/models")
    return root


def _numeric_paths(data, where=()):
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _numeric_paths(v, (*where, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _numeric_paths(v, (*where, i))
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        yield where


@pytest.fixture(scope="module")
def model_leaves(model_project) -> list:
    info = json.loads((model_project / "data/models/points4_points.json").read_text())
    return [p for p in _numeric_paths(info) if p[0] not in ("settings",)]


@given(
    pick=st.integers(0, 10**6),
    value=st.sampled_from([float("nan"), float("inf"), -1e308, 1e308, -1.0, "12", None, [], 2**70]),
)
@settings(max_examples=60)
def test_a_model_file_with_a_number_that_means_nothing_is_refused(
    tmp_path_factory, monkeypatch, model_project, model_leaves, pick, value
):
    """Any number of a model's JSON set to what it cannot be: refused naming the file, or (a
    value the servo does not read, a seed say) loaded with every number still finite."""
    root = tmp_path_factory.mktemp("m")
    shutil.copytree(model_project / "data", root / "data")
    monkeypatch.chdir(root)
    meta = root / "data/models/points4_points.json"
    info = json.loads(meta.read_text())
    keys = model_leaves[pick % len(model_leaves)]
    _set(info, list(keys), value)
    meta.write_text(json.dumps(info))
    params = parse_params(tiny_params_dict())
    try:
        loaded = checked_positioner(params, "points4_points", "points4")
    except PipelineError as err:
        assert "data/models/points4_points" in str(err)
        return
    assert all(np.isfinite(float(x)) for x in _leaf_values(loaded.info.model_dump(mode="json")))


def _leaf_values(data):
    for keys in _numeric_paths(data):
        node = data
        for k in keys:
            node = node[k]
        yield node


@given(
    what=st.sampled_from(["nan", "inf", "truncate", "zero_std"]),
    pick=st.integers(0, 10**6),
    cut=st.floats(0.0, 0.99),
)
@settings(max_examples=30)
def test_a_weights_file_that_is_broken_is_refused(tmp_path_factory, monkeypatch, model_project, what, pick, cut):
    from safetensors.numpy import load_file, save

    root = tmp_path_factory.mktemp("w")
    shutil.copytree(model_project / "data", root / "data")
    monkeypatch.chdir(root)
    weights = root / "data/models/points4_points.safetensors"
    data = weights.read_bytes()
    if what == "truncate":
        weights.write_bytes(data[: int(len(data) * cut)])
    else:
        tensors = load_file(str(weights))
        floats = sorted(k for k, v in tensors.items() if v.dtype.kind == "f")
        if what == "zero_std":
            key = [k for k in floats if k.endswith("_std")][pick % 6]
            tensors[key] = np.zeros_like(tensors[key])
        else:
            key = floats[pick % len(floats)]
            flat = tensors[key].reshape(-1)
            flat[pick % flat.size] = np.nan if what == "nan" else np.inf
        weights.write_bytes(save(tensors, metadata={"format": "pipeline-mlp/2"}))
    with pytest.raises(PipelineError, match="points4_points.safetensors"):
        checked_positioner(parse_params(tiny_params_dict()), "points4_points", "points4")


# --------------------------------------------------------------------------- imported bags


@pytest.fixture(scope="module")
def session():
    return rb.simulated_session(parse_params(default_params_dict()), "points4", displacements(6), CENTER)


def _clock_jump(session, view: int, back_s: float) -> list:
    """The session with every header stamp from the ``view``-th left image on set back by
    ``back_s`` (a clock reset); log times as they were."""
    left = [m.log_time_ns for m in session if m.topic == rb.TOPICS["left"]]
    cut = left[view] - 2_000_000  # just before that view's messages
    out = []
    for m in session:
        if m.log_time_ns >= cut:
            msg = copy.deepcopy(m.msg)
            stamp = msg.header.stamp
            ns = stamp.sec * 10**9 + stamp.nanosec - int(back_s * 1e9)
            stamp.sec, stamp.nanosec = ns // 10**9, ns % 10**9
            m = rb.Out(m.topic, m.msgtype, msg, m.log_time_ns)
        out.append(m)
    return out


@given(view=st.integers(1, 5), back_s=st.floats(0.5, 1000.0))
@settings(max_examples=12)
def test_a_bag_whose_stamps_go_back_is_refused_naming_the_message(tmp_path_factory, session, view, back_s):
    path = tmp_path_factory.mktemp("bag") / "lab.mcap"
    rb.write_mcap(path, _clock_jump(session, view, back_s))
    p = parse_params(lab_params(path))
    with pytest.raises(
        RecordingError, match=r"header stamp goes back .* s from message .*imports\.lab\.stamp: log_time"
    ):
        read_foreign(p.imports["lab"], p.camera, "lab")
    # timed by when they were logged, the views keep their order: the reference is the first
    p = parse_params(lab_params(path, stamp="log_time"))
    rec = read_foreign(p.imports["lab"], p.camera, "lab")
    assert rec.samples[0].split == "reference"
    np.testing.assert_allclose(rec.samples[0].displacement, 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("optimizer", ["adam", "lbfgsb", "quickprop"])
@pytest.mark.parametrize("key", ["learning_rate", "weight_decay"])
def test_training_at_the_bounds_of_its_settings_trains_or_says_why_not(root, trained_points4, optimizer, key):
    shutil.copytree(trained_points4 / "data/features", root / "data/features")
    d = tiny_params_dict()
    d["models"]["points4_points"].update(optimizer=optimizer, networks=1, epochs=5, **{key: 10.0})
    write_params(d)
    code, err = cli("train", "points4_points", "--no-progress")
    if code:
        assert one_line_error(code, err).startswith("error: models.points4_points: train points4_points"), err
        assert [f for f in files_under(root) if not f.startswith("data/features/")] == ["params.yaml"]


# =========================================================================== 3. runs that cannot break each other


def test_a_second_run_of_a_stage_refuses_naming_the_holder(root):
    write_params(tiny_params_dict())
    with runs.stage_lock("train@points4_points"):
        with (
            pytest.raises(BusyError, match="train@points4_points: another run is writing these outputs"),
            runs.stage_lock("train@points4_points"),
        ):
            pass
        code, err = cli("train", "points4_points", "--no-progress")
        assert one_line_error(code, err).startswith("error: train@points4_points: another run is writing")
        assert f"pid {os.getpid()}" in err
    assert files_under(root) == ["params.yaml"]  # the lock is gone with its holder


@given(names=st.lists(st.sampled_from(["crlb_points4", "crlb_valve", "a", "b"]), min_size=1, max_size=3, unique=True))
@settings(max_examples=10)
def test_overlapping_runs_refuse_whichever_name_they_share(tmp_path_factory, monkeypatch, names):
    monkeypatch.chdir(tmp_path_factory.mktemp("locks"))
    with runs.stage_lock(*(f"bounds@{n}" for n in names)):
        with pytest.raises(BusyError), runs.stage_lock(f"bounds@{names[-1]}", "bounds@zzz"):
            pass
        with runs.stage_lock("bounds@other"):  # another name: no conflict
            pass


def _holder_process(root: Path, code: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", code], cwd=root, env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE
    )


def test_the_lock_of_a_killed_run_is_taken_over(root):
    holder = _holder_process(
        root,
        "import time; from pipeline.runs import stage_lock\n"
        "with stage_lock('evaluate@table1'):\n    print('held', flush=True); time.sleep(60)",
    )
    assert holder.stdout.readline().strip() == b"held"
    with pytest.raises(BusyError, match=f"pid {holder.pid}"), runs.stage_lock("evaluate@table1"):
        pass
    holder.kill()
    holder.wait()
    assert (root / ".pipeline/locks/evaluate@table1.lock").exists()  # killed: it could not remove it
    with runs.stage_lock("evaluate@table1"):
        pass
    assert files_under(root) == []


@given(owner=st.sampled_from(["live", "dead", "malformed", "old-style"]))
@settings(max_examples=8)
def test_temporaries_are_swept_only_when_their_owner_is_gone(tmp_path_factory, owner):
    import pipeline.io as pio

    folder = tmp_path_factory.mktemp("sweep")
    target = folder / "points4.mcap"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        live = f"{sleeper.pid}-{runs._start_ticks(sleeper.pid)}"
        run = {"live": live, "dead": f"{sleeper.pid}-1", "malformed": "x-y", "old-style": "k2j4h5"}[owner]
        stray = folder / f".points4.mcap.{run}.abc123.tmp"
        stray.write_bytes(b"part")
        pio._SWEPT.discard(target.resolve())
        sweep_stale_temporaries(target)
        assert stray.exists() == (owner == "live")
        mine = temporary_beside(target)  # this run's own: not swept by itself
        assert f".{runs.run_id()}." in mine.name and mine.exists()
        mine.unlink()
    finally:
        sleeper.kill()
        sleeper.wait()
    pio._SWEPT.discard(target.resolve())
    sweep_stale_temporaries(target)
    assert not stray.exists()


@pytest.mark.slow
def test_a_command_started_by_another_run_is_a_run_of_its_own(tmp_path, tmp, trained_points4):
    """``dvc repro`` inside ``ablations run`` starts commands that inherit its environment: each
    still makes (and removes) a run directory of its own, and names its temporaries by itself."""
    root = tmp_path / "p"
    root.mkdir()
    _project(root, trained_points4)
    parent = f"{os.getpid()}-{runs._start_ticks(os.getpid())}"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp), "PIPELINE_RUN_ID": parent}
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline", "evaluate", "table1", "--no-progress"],
        cwd=root,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    _wait_for(lambda: any(tmp.glob("pipeline-*")), proc)
    assert [p.name for p in tmp.glob("pipeline-*")] != [f"pipeline-{parent}"]
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert os.listdir(tmp) == []


def test_run_ids_tell_a_reused_pid_from_its_first_owner():
    me = runs.run_id()
    assert runs.owner_alive(me)
    pid, start = me.split("-")
    assert not runs.owner_alive(f"{pid}-{int(start) + 1}")  # the same pid, started at another time
    assert not runs.owner_alive("999999999-5")


# =========================================================================== slow: processes of their own

slow = pytest.mark.slow


def _run(root: Path, tmp: Path, *args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp)}
    return subprocess.run(
        [sys.executable, "-m", "pipeline", *args, "--no-progress"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _start(root: Path, tmp: Path, *args: str) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp)}
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline", *args, "--no-progress"],
        cwd=root,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.fixture
def tmp(tmp_path):
    """A temporary directory of the stage's own, short (a fork server's socket path has at most
    107 bytes: pytest's folders are long, and the run's directory would go to /tmp)."""
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="pt", dir="/tmp"))
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def _project(root: Path, trained: Path) -> None:
    write_params(tiny_params_dict(), root / "params.yaml")
    for part in ("recordings", "data"):
        shutil.copytree(trained / part, root / part, dirs_exist_ok=True)


def _outputs(root: Path) -> dict[str, bytes]:
    return {f: (root / f).read_bytes() for f in files_under(root)}


def _wait_for(predicate, proc: subprocess.Popen, timeout: float = 120) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)


def _grandchildren(pid: int) -> list[int]:
    """The processes whose parent's parent is ``pid`` (a stage's pool workers: its fork server's children)."""
    parents = {}
    for d in os.listdir("/proc"):
        try:
            parents[int(d)] = int(Path(f"/proc/{d}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except (ValueError, OSError):  # not a process, or gone meanwhile
            continue
    return [p for p, parent in parents.items() if parents.get(parent) == pid]


@slow
def test_a_clean_train_leaves_nothing_in_the_temp_dir(tmp_path, tmp, trained_points4):
    root = tmp_path / "p"
    root.mkdir()
    _project(root, trained_points4)
    proc = _run(root, tmp, "train", "points4_points")
    assert proc.returncode == 0, proc.stderr
    assert os.listdir(tmp) == []  # no pymp-*, no torchinductor_<user>


@slow
@pytest.mark.parametrize("stage", [["train", "points4_points"], ["evaluate", "table1"]])
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
def test_a_killed_stage_leaves_nothing_after_the_next_run(tmp_path, tmp, trained_points4, stage, sig):
    root = tmp_path / "p"
    root.mkdir()
    _project(root, trained_points4)
    before = _outputs(root)
    proc = _start(root, tmp, *stage)
    # the stage is in its loop: it holds its lock, its fork server's pymp-* folder is in the
    # run's directory and its pool's workers run
    lock = root / f".pipeline/locks/{stage[0]}@{stage[1]}.lock"
    _wait_for(lambda: lock.exists() and any(tmp.glob("pipeline-*/pymp-*")) and _grandchildren(proc.pid), proc)
    # Held (SIGSTOP) while the signal is sent, it cannot finish first, however fast the machine
    # (a signal once the interpreter is finalising finds Python's handlers gone: the process
    # dies of it, silently); the signal lands as it resumes.
    proc.send_signal(signal.SIGSTOP)
    try:
        assert lock.exists() and proc.poll() is None, "the stage ended before it was held"
        proc.send_signal(sig)
    finally:
        proc.send_signal(signal.SIGCONT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0
    if sig != signal.SIGKILL:
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        time.sleep(1.5)  # the workers see their stage gone within 0.5 s
        assert os.listdir(tmp) == []
    assert _outputs(root).keys() >= before.keys()
    assert {f: b for f, b in _outputs(root).items() if f in before} == before  # nothing half-written
    again = _run(root, tmp, *stage)
    assert again.returncode == 0, again.stderr
    assert os.listdir(tmp) == []
    assert not [f for f in files_under(root) if "/." in f or f.startswith(".")]


@slow
def test_two_runs_of_a_stage_at_once_end_cleanly_with_one_runs_outputs(tmp_path, tmp, trained_points4):
    single, double = tmp_path / "single", tmp_path / "double"
    for d in (single, double):
        d.mkdir()
    for project in (single, double):
        _project(project, trained_points4)
    assert _run(single, tmp, "evaluate", "table1").returncode == 0
    first = _start(double, tmp, "evaluate", "table1")
    _wait_for(lambda: (double / ".pipeline/locks/evaluate@table1.lock").exists(), first)
    first.send_signal(signal.SIGSTOP)  # held mid-stage, however fast this machine is today
    try:
        second = _run(double, tmp, "evaluate", "table1")
    finally:
        first.send_signal(signal.SIGCONT)
    first.communicate(timeout=300)
    assert first.returncode == 0
    assert (
        second.returncode == 2
        and second.stderr.strip().splitlines() == [second.stderr.strip()]
        and "evaluate@table1: another run is writing these outputs (pid " in second.stderr
    )
    assert _outputs(double) == _outputs(single)
    assert os.listdir(tmp) == []


def _unshare_available() -> bool:
    if os.geteuid() != 0 or shutil.which("unshare") is None:
        return False
    return subprocess.run(["unshare", "-m", "true"], capture_output=True).returncode == 0


@slow
@pytest.mark.skipif(not _unshare_available(), reason="needs root and unshare -m (a private tmpfs mount)")
@pytest.mark.parametrize(
    "mount, message",
    [("size=24k", "No space left on device"), ("size=1m,ro", "Read-only file system")],
    ids=["disk-full", "read-only"],
)
def test_a_full_or_read_only_disk_is_one_line_and_keeps_the_old_model(tmp_path, tmp, trained_points4, mount, message):
    root = tmp_path / "p"
    root.mkdir()
    _project(root, trained_points4)
    before = _outputs(root)
    script = (
        f"mount -t tmpfs -o {mount} tmpfs data/models && "
        f"exec {sys.executable} -m pipeline train points4_points --no-progress"
    )
    proc = subprocess.run(
        ["unshare", "-m", "sh", "-c", script],
        cwd=root,
        env={**os.environ, "PYTHONPATH": str(ROOT), "TMPDIR": str(tmp)},
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"error: data/models/points4_points.safetensors: cannot be written ({message})"
    ], proc.stderr
    assert _outputs(root) == before  # the model under the mount is the old one, untouched
    assert os.listdir(tmp) == []
