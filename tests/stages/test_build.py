"""The build stage: every analytic peer in one transaction, all of their files or none."""

import os
import shutil

import pytest
from conftest import files_under, tiny_params_dict

from pipeline.config import parse_params
from pipeline.errors import ParamsError, PipelineError
from pipeline.stages.build import build


@pytest.fixture
def project(trained_points4, tmp_path):
    root = tmp_path / "project"
    shutil.copytree(trained_points4, root)
    cwd = os.getcwd()
    os.chdir(root)
    yield root
    os.chdir(cwd)


PARAMS = parse_params(tiny_params_dict())


def test_build_writes_each_peer_and_the_same_bytes_again(project):
    built = build(PARAMS, ["points4_ibvs", "points4_pbvs"])
    assert {m: b["controller"] for m, b in built.items()} == {"points4_ibvs": "ibvs", "points4_pbvs": "pbvs"}
    models = project / "data/models"
    files = {f: (models / f).read_bytes() for f in files_under(models) if "_ibvs" in f or "_pbvs" in f}
    assert sorted(files) == [
        "points4_ibvs.json",
        "points4_ibvs.safetensors",
        "points4_pbvs.json",
        "points4_pbvs.safetensors",
    ]
    build(PARAMS, ["points4_pbvs"])
    assert all((models / f).read_bytes() == b for f, b in files.items())


def test_a_failing_peer_leaves_no_files_of_the_others(project):
    # valve's features are not in this project: the valve peer fails after the points4 one was built
    before = files_under(project)
    with pytest.raises(PipelineError):
        build(PARAMS, ["points4_ibvs", "valve_photometric"])
    assert files_under(project) == before


def test_build_refuses_a_network_and_an_unknown_name(project):
    with pytest.raises(ParamsError, match="models.points4_points: a network"):
        build(PARAMS, ["points4_points"])
    with pytest.raises(ParamsError, match="nope"):
        build(PARAMS, ["nope"])
