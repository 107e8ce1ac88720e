"""Regenerate the committed regression fixtures under ``recordings/fixtures/``.

    python tests/make_fixtures.py

Each ``datasets`` entry of ``recordings/fixtures/params.yaml`` is a small acquisition made
by the acquire stage; each ``imports`` entry is a ROS 2 style recording written by rosbags
(``tests/ros2_bags.py``) from the simulator's views of ``FOREIGN[name]``'s scene, which the
test then imports. A new scene gets its fixture by adding a dataset (e.g. ``valve_fixture``)
to that params file and running this script. After regenerating, re-pin the values in
``tests/test_fixtures.py`` (this script prints them).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

import ros2_bags  # noqa: E402

from pipeline.config import load_params  # noqa: E402
from pipeline.geometry import AXES, random_displacements  # noqa: E402
from pipeline.recording.reader import read_recording  # noqa: E402
from pipeline.stages.acquire import acquire  # noqa: E402
from pipeline.stages.featurize import descriptor_table  # noqa: E402

FIXTURES = ROOT / "recordings" / "fixtures"

# How each imported fixture is made: scene, number of views (the first is the reference),
# the pose range and the seed of the views.
FOREIGN = {"ros2_points4": {"scene": "points4", "views": 6, "translation_mm": 50.0, "rotation_deg": 3.0, "seed": 102}}


def write_foreign(params, name: str) -> Path:
    spec = FOREIGN[name]
    cfg = params.imports[name]
    rng = np.random.default_rng(spec["seed"])
    views = np.vstack(
        [np.zeros(6), random_displacements(rng, spec["views"] - 1, spec["translation_mm"], spec["rotation_deg"])]
    )
    msgs = ros2_bags.simulated_session(params, spec["scene"], views, cfg.rotation_center_mm, seed=spec["seed"])
    return ros2_bags.write_mcap(ROOT / cfg.path, msgs)


def show(title: str, values: np.ndarray) -> None:
    print(title)
    print(np.array2string(values, precision=6, separator=", ", max_line_width=120, threshold=10**6, floatmode="fixed"))


def main() -> None:
    os.chdir(ROOT)  # import paths in the fixture params are relative to the project root
    params = load_params(FIXTURES / "params.yaml")
    recordings = {}
    for dataset in params.datasets:
        recordings[dataset] = acquire(params, dataset, out=FIXTURES / f"{dataset}.mcap", progress=False)
    tmp = Path(tempfile.mkdtemp())
    for name in params.imports:
        path = write_foreign(params, name)
        print(f"# wrote {path.relative_to(ROOT)} ({path.stat().st_size} bytes)")
        recordings[name] = acquire(params, name, out=tmp / f"{name}.mcap", progress=False)
    for name, out in recordings.items():
        rec = read_recording(out)
        if name in params.imports:
            show(f"# {name}: imported labels ({', '.join(AXES)})", np.stack([s.displacement for s in rec.samples]))
        for descriptor in params.source(name).descriptors:
            table, _ = descriptor_table(rec, descriptor, params, progress=False)
            cols = [c for c in table.columns if c.startswith(("left_", "right_"))]
            show(f"# {name} · {descriptor}: {table.height} samples × {len(cols)} values", table.select(cols).to_numpy())


if __name__ == "__main__":
    main()
