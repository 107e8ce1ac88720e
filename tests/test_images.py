"""The committed docs images show what the committed dvc.lock and code give (CI fails otherwise)."""

from pathlib import Path

from pipeline import images

ROOT = Path(__file__).resolve().parents[1]
IMAGES = ROOT / "docs" / "images"


def test_every_committed_docs_image_is_noted_in_the_manifest():
    noted = set(images.read_manifest(IMAGES / "manifest.json"))
    drawn = {p.name for p in IMAGES.glob("*.png")}
    assert drawn - noted == set(), "images no command is noted to have drawn (docs/images/manifest.json)"


def test_no_committed_docs_image_is_stale():
    assert images.stale(IMAGES / "manifest.json", ROOT / "dvc.lock") == []
