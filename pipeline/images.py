"""The README's images, and whether each still shows what the pipeline computes.

Every committed image under ``docs/images/`` has an entry in ``docs/images/manifest.json``:
the command that draws it, the DVC stages whose results it shows and the code that draws it,
and a fingerprint of both — the stages' results (their outputs' hashes and their params, as
``dvc.lock`` records them; an image of experiments beside the stages, as the ablations' plots,
takes the stages' inputs instead: their deps' hashes, code included) and the drawing code's
bytes. A test recomputes every fingerprint from the committed ``dvc.lock``: a commit whose
results changed without its images being redrawn fails CI, and a refactor that leaves every
output byte-identical leaves the images of those outputs current.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from pipeline.errors import PipelineError
from pipeline.io import json_bytes, write_bytes

IMAGES_DIR = Path("docs/images")
MANIFEST = IMAGES_DIR / "manifest.json"
LOCK = Path("dvc.lock")
PROJECT = Path(__file__).resolve().parents[1]


def _lock_stages(lock: Path) -> dict[str, Any]:
    from pipeline.config import read_yaml

    if not lock.is_file():
        raise PipelineError(f"{lock}: not found (run dvc repro first: the images show its results)")
    return (read_yaml(lock, "DVC lock file") or {}).get("stages") or {}


OUTPUTS = "outputs"  # the image shows the stages' outputs
INPUTS = "inputs"  # the image shows runs of the stages' code beside them (experiments)


def fingerprint(stages: list[str], code: list[str], lock: Path = LOCK, basis: str = OUTPUTS) -> str:
    """A hash of ``stages``' records in ``lock`` and of ``code``'s bytes: the stages' outputs'
    hashes and params (``basis`` OUTPUTS), or their deps' hashes and params (INPUTS)."""
    if basis not in (OUTPUTS, INPUTS):
        raise PipelineError(f"image fingerprint basis must be {OUTPUTS!r} or {INPUTS!r}, got {basis!r}")
    key = "outs" if basis == OUTPUTS else "deps"
    recorded = _lock_stages(lock)
    h = hashlib.sha256()
    for name in sorted(stages):
        entry = recorded.get(name)
        if entry is None:
            raise PipelineError(f"{lock}: no stage {name!r} (run dvc repro first)")
        record = {
            key: sorted((d["path"], d.get("md5")) for d in entry.get(key, [])),
            "params": entry.get("params", {}),
        }
        h.update(json.dumps([name, record], sort_keys=True).encode())
    for path in sorted(code):  # the project's files, wherever the command runs from
        h.update(path.encode() + b"\0" + (PROJECT / path).read_bytes())
    return h.hexdigest()


def read_manifest(path: Path = MANIFEST) -> dict[str, Any]:
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except ValueError as err:
        raise PipelineError(f"{path}: not valid JSON ({err})") from None


def record(
    image: Path, command: str, stages: list[str], code: list[str], manifest: Path = MANIFEST, basis: str = OUTPUTS
) -> None:
    """Note in the manifest what ``image`` (just written) was drawn from."""
    entries = read_manifest(manifest)
    entries[Path(image).name] = {
        "command": command,
        "stages": sorted(stages),
        "code": sorted(code),
        "basis": basis,
        "fingerprint": fingerprint(stages, code, basis=basis),
    }
    write_bytes(manifest, json_bytes(entries))


def stale(manifest: Path = MANIFEST, lock: Path = LOCK) -> list[str]:
    """The images whose results or drawing code changed since they were drawn, with the command to redraw."""
    out = []
    for name, entry in read_manifest(manifest).items():
        if not (manifest.parent / name).is_file():
            out.append(f"{name}: listed in {manifest} but missing")
            continue
        try:
            now = fingerprint(entry["stages"], entry["code"], lock, entry.get("basis", INPUTS))
        except PipelineError as err:
            out.append(f"{name}: {err}")
            continue
        if now != entry["fingerprint"]:
            out.append(f"{name}: stale (redraw with `{entry['command']}`)")
    return out


def producing_stages(recording: Path, lock: Path = LOCK) -> list[str]:
    """The stages whose outputs ``recording`` is (or, for an acquisition's .rrd, the MCAP it was
    converted from): what a screenshot of it shows."""
    wanted = {str(Path(recording)), str(Path(recording).with_suffix(".mcap"))}
    found = sorted(
        name
        for name, entry in _lock_stages(lock).items()
        if any(o.get("path") in wanted for o in entry.get("outs", []))
    )
    if not found:
        raise PipelineError(
            f"{recording}: no stage in {lock} writes it (a screenshot for docs/images must show a pipeline output)"
        )
    return found
