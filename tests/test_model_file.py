"""The model file's schema: validating a file and dumping it gives its bytes back, and a file
that breaks the schema is one line naming the file and the key."""

import json
import os
import shutil
from pathlib import Path

import pytest
from conftest import tiny_params_dict

from pipeline.config import parse_params
from pipeline.errors import ModelError
from pipeline.model_file import CONTROLLER_FORMAT, MLP_FORMAT, read_model_file
from pipeline.stages.build import build

ROOT = Path(__file__).resolve().parents[1]
# copies of the models the committed dvc.lock records (the small ones), so a bare clone checks them too
FIXTURES = sorted((ROOT / "tests/fixtures/models").glob("*.json"))
# the models themselves, where they are checked out (dvc checkout; none in a bare clone)
CHECKED_OUT = sorted((ROOT / "data/models").glob("*.json"))


@pytest.mark.parametrize(
    "path", FIXTURES + CHECKED_OUT, ids=[f"{p.parent.parent.name}/{p.stem}" for p in FIXTURES + CHECKED_OUT]
)
def test_a_model_file_is_its_schema_dumped(path):
    assert read_model_file(path, "rerun").json_bytes() == path.read_bytes()


def test_the_fixtures_are_models_dvc_lock_records_of_every_kind():
    """The test above checks real model files, in a bare clone too: networks and peers."""
    lock = (ROOT / "dvc.lock").read_text()
    recorded = {line.split("data/models/")[1].strip() for line in lock.splitlines() if "data/models/" in line}
    assert {p.name for p in FIXTURES} <= recorded
    formats = {json.loads(p.read_text())["format"] for p in FIXTURES}
    assert formats == {MLP_FORMAT, CONTROLLER_FORMAT}
    if CHECKED_OUT:  # where the outputs are checked out, every model dvc.lock has is there
        assert {p.name for p in CHECKED_OUT} >= {r for r in recorded if r.endswith(".json")}


@pytest.fixture(scope="module")
def fresh(trained_points4, tmp_path_factory) -> Path:
    """A tiny project's models as train and build write them now: a network and two peers."""
    root = tmp_path_factory.mktemp("fresh")
    shutil.copytree(trained_points4, root, dirs_exist_ok=True)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        build(parse_params(tiny_params_dict()), ["points4_ibvs", "points4_pbvs"])
    finally:
        os.chdir(cwd)
    return root / "data/models"


@pytest.mark.parametrize("model,format", [("points4_points", MLP_FORMAT), ("points4_ibvs", CONTROLLER_FORMAT)])
def test_a_freshly_written_model_file_is_its_schema_dumped(fresh, model, format):
    path = fresh / f"{model}.json"
    file = read_model_file(path, "rerun")
    assert file.format == format and file.model == model
    assert file.json_bytes() == path.read_bytes()


def _refused(fresh, tmp_path, model: str, edit) -> str:
    info = json.loads((fresh / f"{model}.json").read_text())
    edit(info)
    path = tmp_path / f"{model}.json"
    path.write_text(json.dumps(info))
    with pytest.raises(ModelError) as err:
        read_model_file(path, "rerun it")
    text = str(err.value)
    assert len(text.splitlines()) == 1 and text.startswith(f"{path}: ") and text.endswith("; rerun it")
    return text.removeprefix(f"{path}: ").removesuffix("; rerun it")


@pytest.mark.parametrize(
    "model,edit,message",
    [
        ("points4_points", lambda d: d.pop("members"), "members: required key is missing"),
        ("points4_points", lambda d: d.update(members=d["members"][:1]), "members: 1 entries for 3 networks"),
        ("points4_points", lambda d: d.update(descriptor=None), "descriptor: null, where a pipeline-mlp/2 file"),
        ("points4_points", lambda d: d.update(residual_q99=1.0), "residual_q99: not a key of a network's model"),
        ("points4_points", lambda d: d.update(controller="ibvs"), "controller: a pipeline-mlp/2 file is a network's"),
        ("points4_points", lambda d: d["reference"].pop("left"), "reference: no reference of camera left"),
        ("points4_points", lambda d: d["reference"].update(right=d["reference"]["left"]), "reference: camera right is"),
        ("points4_points", lambda d: d["domain"].update(extra=1), "domain.extra: Extra inputs are not permitted"),
        ("points4_points", lambda d: d.update(format="pipeline-mlp/1"), "format 'pipeline-mlp/1', expected"),
        ("points4_ibvs", lambda d: d.update(networks=3), "networks: not a key of a peer controller's model"),
        ("points4_ibvs", lambda d: d.pop("descriptor_settings"), "descriptor_settings: required key is missing"),
        ("points4_ibvs", lambda d: d.update(cameras=["left", "left"]), "cameras: lists a camera twice"),
        ("points4_ibvs", lambda d: d["camera"].update(width_px=2.5), "camera.width_px: Input should be a valid"),
    ],
)
def test_a_file_that_breaks_the_schema_is_named_with_its_key(fresh, tmp_path, model, edit, message):
    assert _refused(fresh, tmp_path, model, edit).startswith(message)
