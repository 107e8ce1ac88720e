import copy

import pytest
import yaml

from pipeline.config import load_params, parse_params
from pipeline.errors import ParamsError

from conftest import ROOT, default_params_dict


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


def test_bounds_entries_are_checked():
    assert "bounds.valve.speed: unknown key" in _error(lambda d: d["bounds"]["valve"].update(speed=1))
    assert "bounds.valve.steps.tq: unknown key" in _error(lambda d: d["bounds"]["valve"]["steps"].update(tq=1.0))
    assert "bounds.valve.steps.tz: required key is missing" in _error(lambda d: d["bounds"]["valve"]["steps"].pop("tz"))
    assert "bounds.valve.steps.tx" in _error(lambda d: d["bounds"]["valve"]["steps"].update(tx=0.0))
    for bad in (float("nan"), float("inf")):
        assert "bounds.valve.steps.rz" in _error(lambda d: d["bounds"]["valve"]["steps"].update(rz=bad))
        msg = _error(lambda d: d["bounds"]["valve"].update(linearity_tolerance=bad))
        assert "bounds.valve.linearity_tolerance" in msg
    assert "finite number" in _error(lambda d: d["bounds"]["valve"]["steps"].update(rz=float("nan")))
    assert "bounds.valve.scene: unknown scene 'pump'" in _error(lambda d: d["bounds"]["valve"].update(scene="pump"))
    assert "bounds.valve.experiment: unknown experiment 'table9'" in _error(
        lambda d: d["bounds"]["valve"].update(experiment="table9"))
    assert "bounds.cylinder_head.experiment: 'table4' is a two_stage_experiments entry" in _error(
        lambda d: d["bounds"]["cylinder_head"].update(experiment="table4"))
    assert "bounds.valve.dataset: dataset 'points4' is of scene 'points4', not 'valve'" in _error(
        lambda d: d["bounds"]["valve"].update(dataset="points4"))
    assert "bounds.valve.experiment: experiment 'table1' is in scene 'points4', not 'valve'" in _error(
        lambda d: d["bounds"]["valve"].update(experiment="table1"))
