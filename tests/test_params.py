import copy

import pytest
import yaml
from conftest import ROOT, default_params_dict

from pipeline.config import load_params, parse_params
from pipeline.errors import ParamsError


def test_the_project_params_load():
    p = load_params(ROOT / "params.yaml")
    assert p.camera.width_px == 128
    assert p.datasets["points4"].train == 1000
    assert p.models["points4_points"].hidden == [30]


def _error(mutate) -> str:
    d = copy.deepcopy(default_params_dict())
    mutate(d)
    with pytest.raises(ParamsError) as err:
        parse_params(d)
    return str(err.value)


def test_unknown_key_is_named():
    msg = _error(lambda d: d["camera"].update(focal_lenght_px=100))
    assert "camera.focal_lenght_px: unknown key" in msg


def test_unknown_key_in_a_scene_is_named_without_the_union_tag():
    msg = _error(lambda d: d["scenes"]["points4"].update(colour="red"))
    assert "scenes.points4.colour: unknown key" in msg


def test_wrong_type_is_named():
    msg = _error(lambda d: d["models"]["points4_points"].update(hidden="thirty"))
    assert "models.points4_points.hidden" in msg


def test_out_of_range_value_is_named():
    msg = _error(lambda d: d["datasets"]["points4"].update(rotation_deg=-3))
    assert "datasets.points4.rotation_deg" in msg and "greater than 0" in msg
    msg = _error(lambda d: d["models"]["points4_points"]["hidden"].__setitem__(0, 0))
    assert "models.points4_points.hidden.0" in msg


def test_dangling_references_are_named():
    msg = _error(lambda d: d["models"]["points4_points"].update(dataset="nowhere"))
    assert "models.points4_points.dataset: unknown dataset 'nowhere'" in msg
    msg = _error(lambda d: d["datasets"]["points4"].update(descriptors=["points", "zernike"]))
    assert "unknown descriptor 'zernike'" in msg


def test_missing_required_key_is_named():
    msg = _error(lambda d: d["datasets"]["points4"].pop("scene"))
    assert "datasets.points4.scene: required key is missing" in msg


def test_bad_yaml_names_the_file(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("camera: [unclosed\n")
    with pytest.raises(ParamsError, match=str(path)):
        load_params(path)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ParamsError, match="params file not found"):
        load_params(tmp_path / "nope.yaml")


def test_params_file_round_trips_through_yaml(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(default_params_dict()))
    assert load_params(path) == load_params(ROOT / "params.yaml")


# --------------------------------------------------------------------------- strictness, by class


def _numeric_leaves(data, path=()):
    """Every number in a params mapping, as (dotted path, keys to reach it)."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _numeric_leaves(v, (*path, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _numeric_leaves(v, (*path, i))
    elif isinstance(data, (int, float)) and not isinstance(data, bool):
        yield ".".join(map(str, path)), path


BASE = default_params_dict()
NUMBERS = list(_numeric_leaves(BASE))


def _set(d, keys, value):
    for k in keys[:-1]:
        d = d[k]
    d[keys[-1]] = value


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), float("-inf")], ids=["nan", "inf", "-inf"])
def test_every_number_in_params_refuses_every_non_finite_value(bad):
    assert len(NUMBERS) > 100  # every number of params.yaml, whatever its section
    accepted = []
    for dotted, keys in NUMBERS:
        d = copy.deepcopy(BASE)
        _set(d, keys, bad)
        try:
            parse_params(d)
        except ParamsError as err:
            assert dotted in str(err) and "\n" not in str(err), (dotted, str(err))
            continue
        accepted.append(dotted)
    assert not accepted, f"accepted {bad}: {accepted}"


def test_a_non_finite_servo_default_is_named_where_it_is_used():
    msg = _error(lambda d: d["servo"].update(settle_gain=float("inf")))
    assert "settle_gain" in msg and "finite" in msg


@pytest.mark.parametrize(
    "key, value",
    [
        (("camera", "width_px"), "128"),  # a string where an int belongs
        (("camera", "width_px"), 128.0),  # a float where an int belongs
        (("datasets", "points4", "train"), True),  # a bool where an int belongs
        (("sensor", "noise_std_grey"), "2.0"),
    ],
)
def test_params_are_not_coerced(key, value):
    msg = _error(lambda d: _set(d, key, value))
    assert ".".join(key) in msg


def test_duplicate_keys_are_refused(tmp_path):
    path = tmp_path / "params.yaml"
    text = (ROOT / "params.yaml").read_text().replace("  width_px: 128\n", "  width_px: 128\n  width_px: 64\n", 1)
    path.write_text(text)
    with pytest.raises(ParamsError, match=r"params.yaml: not valid YAML: .*duplicate key"):
        load_params(path)


def test_yaml_1_1_booleans_are_strings(tmp_path):
    # `planar: yes` is the string "yes" in YAML 1.2 (as DVC reads it), not true: refused, not guessed.
    path = tmp_path / "params.yaml"
    path.write_text((ROOT / "params.yaml").read_text().replace("planar: false", "planar: no", 1))
    with pytest.raises(ParamsError, match="scenes.points4.planar"):
        load_params(path)


def test_every_setting_is_written_in_params_yaml():
    """No effective setting lives only as a code default: params.yaml names every field."""
    from pydantic import BaseModel

    unset = []

    def walk(m, path):
        if isinstance(m, BaseModel):
            unset.extend(f"{path}.{f}" if path else f for f in sorted(set(type(m).model_fields) - m.model_fields_set))
            for f in type(m).model_fields:
                walk(getattr(m, f), f"{path}.{f}" if path else f)
        elif isinstance(m, dict):
            for k, v in m.items():
                walk(v, f"{path}.{k}")
        elif isinstance(m, list):
            for i, v in enumerate(m):
                walk(v, f"{path}.{i}")

    sections = load_params(ROOT / "params.yaml").sections()
    assert {"camera", "scenes", "descriptors", "models", "analytic_models", "perturbations"} <= set(sections)
    for name, section in sections.items():
        walk(section, name)
    assert not unset, unset


def test_an_experiments_servo_starts_from_the_servo_section():
    p = parse_params(default_params_dict())
    assert p.experiments["table1"].servo == p.servo  # table1 overrides nothing
    assert p.experiments["table2"].servo.max_moves == 10
    assert p.experiments["table2"].servo.divergence_factor == p.servo.divergence_factor
    d = default_params_dict()
    d["servo"]["divergence_factor"] = 6.0
    assert parse_params(d).experiments["table2"].servo.divergence_factor == 6.0


def test_bounds_entries_are_checked():
    assert "bounds.valve.speed: unknown key" in _error(lambda d: d["bounds"]["valve"].update(speed=1))
    assert "bounds.valve.steps.tq: unknown key" in _error(lambda d: d["bounds"]["valve"]["steps"].update(tq=1.0))
    assert "bounds.valve.steps.tz: required key is missing" in _error(lambda d: d["bounds"]["valve"]["steps"].pop("tz"))
    assert "bounds.valve.steps.tx" in _error(lambda d: d["bounds"]["valve"]["steps"].update(tx=0.0))
    for bad in (float("nan"), float("inf")):
        assert "bounds.valve.steps.rz" in _error(lambda d, bad=bad: d["bounds"]["valve"]["steps"].update(rz=bad))
        msg = _error(lambda d, bad=bad: d["bounds"]["valve"].update(linearity_tolerance=bad))
        assert "bounds.valve.linearity_tolerance" in msg
    assert "finite number" in _error(lambda d: d["bounds"]["valve"]["steps"].update(rz=float("nan")))
    assert "bounds.valve.scene: unknown scene 'pump'" in _error(lambda d: d["bounds"]["valve"].update(scene="pump"))
    assert "bounds.valve.experiment: unknown experiment 'table9'" in _error(
        lambda d: d["bounds"]["valve"].update(experiment="table9")
    )
    assert "bounds.cylinder_head.experiment: 'table4' is a two_stage_experiments entry" in _error(
        lambda d: d["bounds"]["cylinder_head"].update(experiment="table4")
    )
    assert "bounds.valve.dataset: dataset 'points4' is of scene 'points4', not 'valve'" in _error(
        lambda d: d["bounds"]["valve"].update(dataset="points4")
    )
    assert "bounds.valve.experiment: experiment 'table1' is in scene 'points4', not 'valve'" in _error(
        lambda d: d["bounds"]["valve"].update(experiment="table1")
    )
