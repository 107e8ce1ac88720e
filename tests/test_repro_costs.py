"""benchmarks/repro_costs.py: splitting dvc repro's output into each stage's command and DVC's work."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "repro_costs.py"


@pytest.fixture(scope="module")
def repro_costs():
    spec = importlib.util.spec_from_file_location("repro_costs", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules["repro_costs"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    yield module
    del sys.modules["repro_costs"]


def test_a_stage_runs_from_its_start_to_the_next_and_its_command_to_its_last_line(repro_costs):
    lines = [
        (1.0, "Running stage 'acquire@points4':\n"),
        (1.0, "> python -m pipeline acquire points4\n"),
        (3.5, "acquire points4: 100%|██████████| 1379/1379\n"),
        (4.0, "wrote recordings/acquire/points4.mcap\n"),
        (6.5, "\n"),
        (6.5, "Stage 'featurize@points4' is cached - skipping run, checking out outputs\n"),
        (7.0, "\n"),
        (7.0, "Running stage 'report':\n"),
        (7.0, "> python -m pipeline report\n"),
        (9.0, "wrote data/tables/table1.md\n"),
        (9.5, "Updating lock file 'dvc.lock'\n"),
        (9.6, "Use `dvc push` to send your updates to remote storage.\n"),
    ]
    acquire, featurize, report = repro_costs.stage_times(lines, end_s=10.0)
    assert (acquire.stage, acquire.command_s, acquire.dvc_s) == ("acquire@points4", 3.0, 2.5)
    assert featurize.from_run_cache and featurize.command_s == 0.0 and featurize.dvc_s == 0.5
    assert (report.command_s, report.dvc_s) == (2.0, 1.0)  # DVC's closing lines are not the command's


def test_no_stage_no_times(repro_costs):
    assert repro_costs.stage_times([(0.5, "Data and pipelines are up to date.\n")], end_s=1.0) == []
