"""The stages' outputs on tiny params: contents, determinism, and clear errors."""

import json
import os

import numpy as np
import polars as pl
import pytest
import yaml
from conftest import tiny_params_dict

from pipeline.config import parse_params
from pipeline.errors import ModelError
from pipeline.model import PoseRegressor
from pipeline.stages.evaluate import evaluate
from pipeline.stages.report import report


@pytest.fixture
def in_project(trained_points4):
    cwd = os.getcwd()
    os.chdir(trained_points4)
    yield trained_points4
    os.chdir(cwd)


def test_feature_table_layout(in_project):
    t = pl.read_parquet("data/features/points4/points.parquet")
    assert t.columns[:9] == ["sample", "split", "tx", "ty", "tz", "rx", "ry", "rz", "error"]
    assert t.columns[9:] == [f"{cam}_{c}{i}" for cam in ("left", "right") for i in range(4) for c in "uv"]
    assert t["split"].value_counts().sort("split").to_dicts() == [
        {"split": "reference", "count": 1},
        {"split": "reference_repeat", "count": 128},
        {"split": "test", "count": 60},
        {"split": "train", "count": 300},
    ]
    ref = t.filter(pl.col("split") == "reference")
    assert ref.select(["tx", "ty", "tz", "rx", "ry", "rz"]).to_numpy().tolist() == [[0.0] * 6]
    assert t["error"].null_count() == t.height


def test_measured_offsets_match_exact_projections(in_project):
    """The image descriptor agrees with the exact projections to a few hundredths of a pixel."""
    params = parse_params(tiny_params_dict())
    from pipeline.recording.reader import read_recording
    from pipeline.stages.featurize import descriptor_table

    rec = read_recording("recordings/acquire/points4.mcap")
    measured, _ = descriptor_table(rec, "points", params, progress=False)
    exact_params = tiny_params_dict()
    exact_params["descriptors"]["points"]["source"] = "projection"
    exact, ref = descriptor_table(rec, "points", parse_params(exact_params), progress=False)
    assert ref["source"] == "projection"
    cols = [c for c in measured.columns if c.startswith("left_")]
    diff = measured.select(cols).to_numpy() - exact.select(cols).to_numpy()
    assert np.abs(diff).max() < 0.1
    assert np.sqrt(np.mean(diff**2)) < 0.03


def test_train_metrics_and_curve(in_project):
    m = json.loads(open("data/metrics/train/points4_points.json").read())
    assert set(m["test_rms"]) == {"tx", "ty", "tz", "rx", "ry", "rz"}
    assert m["test_rms"]["tx"] < 3.0 and m["test_rms"]["rx"] < 0.3  # of ±50 mm, ±3°
    curve = pl.read_csv("data/plots/train/points4_points.csv")
    assert curve.columns == ["epoch", "train_rms", "validation_rms", "test_rms"]
    assert curve["validation_rms"][-1] < 0.5 * curve["validation_rms"][0]


def test_evaluate_writes_the_design_metrics_shape_and_is_deterministic(in_project):
    params = parse_params(tiny_params_dict())
    outs = ("data/trials/table1.parquet", "data/metrics/evaluate/table1.json", "recordings/trials/table1.rrd")
    m1 = evaluate(params, "table1", progress=False)
    bytes1 = [open(f, "rb").read() for f in outs]
    m2 = evaluate(params, "table1", progress=False)
    bytes2 = [open(f, "rb").read() for f in outs]
    assert bytes1 == bytes2 and m1 == m2
    assert m1["experiment"] == "table1" and set(m1["ratios"]) == {"1", "2"}
    r1 = m1["ratios"]["1"]
    for key in (
        "trials",
        "converged_fraction",
        "final_error",
        "translation_error_mm",
        "rotation_error_deg",
        "image_error_px",
        "movements",
    ):
        assert key in r1
    assert set(r1["final_error"]["tx"]) == {"mean", "std", "abs_mean", "rms"}
    tx = r1["final_error"]["tx"]
    assert tx["rms"] == pytest.approx((tx["mean"] ** 2 + tx["std"] ** 2) ** 0.5, abs=2e-6)
    assert {"translation_norm_mm", "rotation_angle_deg"} <= set(r1)
    assert r1["trials"] == 5
    trials = pl.read_parquet("data/trials/table1.parquet")
    assert {"true_tx", "estimate_tx", "commanded_tx", "image_error_px", "status", "reason"} <= set(trials.columns)
    only_table1 = tiny_params_dict()
    only_table1["experiments"] = {"table1": only_table1["experiments"]["table1"]}
    only_table1["two_stage_experiments"] = {}
    only_table1["bounds"] = {}  # this project has no bounds outputs: no × bound column
    only_table1["convergence_domains"] = {}
    report(parse_params(only_table1))
    table = open("data/tables/table1.md").read()
    assert "| 3D T error (mm) | 1.51 ± 0.55 |" in table
    assert "| Tx (mm) |" in table and "RMS" in table  # the per-axis block, the offset counted


def test_rrd_verifies_and_holds_one_recording_per_trial_in_trial_order(in_project):
    from rrd_contents import blueprints, recordings, verify

    run = verify("recordings/trials/table1.rrd")
    assert run.returncode == 0, run.stderr
    assert blueprints("recordings/trials/table1.rrd") == ["table1.layout"]
    assert recordings("recordings/trials/table1.rrd") == [
        f"table1-ratio{r}-trial{t:03d}" for r in (1, 2) for t in range(5)
    ]


def test_model_with_mismatched_columns_is_refused(in_project):
    reg = PoseRegressor.load(in_project / "data/models/points4_points")
    with pytest.raises(ModelError, match="expects 8 inputs"):
        reg.predict(np.zeros(16))


def test_missing_model_is_a_clear_error(in_project, tmp_path):
    with pytest.raises(ModelError, match="model file not found"):
        PoseRegressor.load(tmp_path / "nothing")


def test_figures_show_reference_initial_and_final(in_project):
    import cv2

    from pipeline.figures import write_figures

    params = parse_params(tiny_params_dict())
    lock = {
        "schema": "2.0",
        "stages": {
            "evaluate@table1": {
                "cmd": "python -m pipeline evaluate table1",
                "deps": [{"path": "data/models/points4_points.json", "md5": "0" * 32}],
                "params": {"params.yaml": {"seed": 3}},
                "outs": [{"path": "data/trials/table1.parquet", "md5": "2" * 32}],
            }
        },
    }
    open("dvc.lock", "w").write(yaml.safe_dump(lock))
    (out,) = write_figures(params, ["table1"])
    from pipeline import images

    assert images.stale() == []  # noted in the manifest, with what it was drawn from
    lock["stages"]["evaluate@table1"]["deps"][0]["md5"] = "1" * 32  # new inputs, the same results
    open("dvc.lock", "w").write(yaml.safe_dump(lock))
    assert images.stale() == []
    lock["stages"]["evaluate@table1"]["outs"][0]["md5"] = "3" * 32  # new results, the same image
    open("dvc.lock", "w").write(yaml.safe_dump(lock))
    assert images.stale() == ["table1.png: stale (redraw with `python -m pipeline figures table1`)"]
    img = cv2.imread(str(out))
    assert img.shape == (256, 768, 3)  # one camera: reference, initial, final, 2× enlarged
    # the overlays are drawn in colour on the grey images
    assert (np.abs(img[..., 2].astype(int) - img[..., 1]) > 60).sum() > 20


def test_evaluate_gives_the_same_bytes_whatever_the_number_of_workers(in_project):
    params = parse_params(tiny_params_dict())
    outs = []
    for workers in (1, 2):
        evaluate(params, "table1", progress=False, workers=workers)
        outs.append(
            tuple(
                open(p, "rb").read()
                for p in (
                    "data/trials/table1.parquet",
                    "data/metrics/evaluate/table1.json",
                    "recordings/trials/table1.rrd",
                )
            )
        )
    assert outs[0] == outs[1]


def test_report_removes_the_tables_it_no_longer_writes(in_project):
    """data/tables persists (for ablations.md): a table of an experiment since removed must go."""
    from pathlib import Path

    params = tiny_params_dict()
    params["experiments"] = {"table1": params["experiments"]["table1"]}
    params["two_stage_experiments"], params["bounds"], params["convergence_domains"] = {}, {}, {}
    evaluate(parse_params(params), "table1", progress=False)
    Path("data/tables").mkdir(parents=True, exist_ok=True)
    Path("data/tables/table1_ibvs.md").write_text("an old table\n")
    Path("data/tables/ablations.md").write_text("written by the ablations command\n")
    written = report(parse_params(params))
    assert sorted(p.name for p in Path("data/tables").glob("*.md")) == sorted(
        [p.name for p in written] + ["ablations.md"]
    )
