"""Every I/O failure and every kill, by class: one line naming the output, exit status 2, the old
outputs kept, and no temporary file left behind (or, after SIGKILL, none after the next run)."""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import sys
import time

import pytest
import yaml
from conftest import ROOT, files_under, tiny_params_dict

pytestmark = pytest.mark.slow


def _project(root, trained=None):
    d = tiny_params_dict()
    (root / "params.yaml").write_text(yaml.safe_dump(d, sort_keys=False))
    if trained is not None:
        for part in ("recordings", "data"):
            if (trained / part).exists():
                shutil.copytree(trained / part, root / part, dirs_exist_ok=True)
    return d


def _run(root, *args, file_size_limit=None, timeout=300):
    def limit():  # a "full disk": writes beyond this many bytes fail (EFBIG, like ENOSPC)
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_size_limit, file_size_limit))

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "pipeline", *args, "--no-progress"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=limit if file_size_limit else None,
    )


def _strays(root) -> list[str]:
    return [f for f in files_under(root) if "/." in f or f.startswith(".")]


def _one_line_error(proc) -> str:
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


def test_acquire_on_a_full_disk(tmp_path):
    _project(tmp_path)
    proc = _run(tmp_path, "acquire", "points4", file_size_limit=300_000)
    err = _one_line_error(proc)
    assert err.startswith("error: recordings/acquire/points4.mcap: cannot be written (File too large)"), err
    assert files_under(tmp_path) == ["params.yaml"]


def test_train_on_a_full_disk_keeps_the_old_model(tmp_path, trained_points4):
    _project(tmp_path, trained_points4)
    before = {f: (tmp_path / f).read_bytes() for f in files_under(tmp_path)}
    proc = _run(tmp_path, "train", "points4_points", file_size_limit=20_000)
    err = _one_line_error(proc)
    assert "data/models/points4_points.safetensors: cannot be written (File too large)" in err, err
    # all or nothing: the model's json, the metrics and the curve are the old ones too
    assert {f: (tmp_path / f).read_bytes() for f in files_under(tmp_path)} == before


def test_an_output_directory_that_cannot_be_written(tmp_path, trained_points4):
    _project(tmp_path, trained_points4)
    shutil.rmtree(tmp_path / "data/metrics")
    (tmp_path / "data/metrics").write_text("a file where the metrics directory belongs")
    proc = _run(tmp_path, "train", "points4_points")
    err = _one_line_error(proc)
    assert err.startswith("error: data/metrics/train/points4_points.json: cannot be written ("), err
    assert not _strays(tmp_path)


def _kill_when(root, args, appears, sig):
    """Start the command, wait until ``appears(root)`` is true, then send ``sig``."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipeline", *args, "--no-progress"],
        cwd=root,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 120
    while not appears(root):
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.05)
    proc.send_signal(sig)
    proc.communicate(timeout=120)  # a killed stage's worker processes exit on their own (within a second)
    return proc.returncode


def _has_temporary(root) -> bool:
    return bool(_strays(root))


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_terminated_acquire_leaves_nothing(tmp_path, sig):
    _project(tmp_path)
    code = _kill_when(tmp_path, ["acquire", "points4"], _has_temporary, sig)
    assert code != 0
    assert files_under(tmp_path) == ["params.yaml"]


def test_a_killed_acquire_is_swept_by_the_next_run(tmp_path):
    _project(tmp_path)
    _kill_when(tmp_path, ["acquire", "points4"], _has_temporary, signal.SIGKILL)
    assert _strays(tmp_path)  # SIGKILL cannot clean up ...
    assert _run(tmp_path, "acquire", "points4").returncode == 0
    assert not _strays(tmp_path)  # ... the next run of the stage does
    assert (tmp_path / "recordings/acquire/points4.mcap").is_file()


def test_a_killed_evaluate_keeps_its_trial_files_beside_the_output_and_the_next_run_sweeps_them(
    tmp_path, trained_points4
):
    _project(tmp_path, trained_points4)

    def trial_files(root):  # the trials are running: some have written their recording
        return any(p.suffix == ".parts" and any(p.glob("*.rrd")) for p in (root / "recordings/trials").glob(".*"))

    (tmp_path / "recordings/trials").mkdir(parents=True, exist_ok=True)
    _kill_when(tmp_path, ["evaluate", "table1"], trial_files, signal.SIGKILL)
    assert trial_files(tmp_path)
    assert _run(tmp_path, "evaluate", "table1").returncode == 0
    assert not _strays(tmp_path)
