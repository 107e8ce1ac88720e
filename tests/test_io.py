"""Atomic outputs: a failed write leaves the previous output (or none) and no temporary file."""

import pytest
from conftest import files_under

from pipeline.io import atomic_dir, atomic_path


def test_a_failed_file_write_keeps_the_old_file(tmp_path):
    (tmp_path / "out.json").write_text("old")
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "out.json") as tmp:
        tmp.write_text("half")
        raise RuntimeError("disk full")
    assert files_under(tmp_path) == ["out.json"] and (tmp_path / "out.json").read_text() == "old"


def test_a_directory_is_replaced_as_a_whole(tmp_path):
    out = tmp_path / "features" / "points4"
    out.mkdir(parents=True)
    (out / "stale.parquet").write_text("from a descriptor no longer listed")
    with atomic_dir(out) as tmp:
        (tmp / "points.parquet").write_text("new")
    assert files_under(tmp_path) == ["features/points4/points.parquet"]


def test_a_failed_directory_write_keeps_the_old_directory(tmp_path):
    out = tmp_path / "features" / "points4"
    out.mkdir(parents=True)
    (out / "points.parquet").write_text("old")
    with pytest.raises(RuntimeError), atomic_dir(out) as tmp:
        (tmp / "points.parquet").write_text("new")
        (tmp / "fourier.parquet").write_text("half")
        raise RuntimeError("killed")
    assert files_under(tmp_path) == ["features/points4/points.parquet"]
    assert (out / "points.parquet").read_text() == "old"
    assert [p.name for p in (tmp_path / "features").iterdir()] == ["points4"]  # no temporary directory
