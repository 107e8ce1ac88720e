"""Regenerate the committed regression fixtures under ``recordings/fixtures/``.

    python tests/make_fixtures.py

Each fixture is a small acquisition made by the acquire stage with
``recordings/fixtures/params.yaml``. After regenerating, re-pin the values in
``tests/test_fixtures.py`` (this script prints them).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.config import load_params  # noqa: E402
from pipeline.recording import read_recording  # noqa: E402
from pipeline.stages.acquire import acquire  # noqa: E402
from pipeline.stages.featurize import descriptor_table  # noqa: E402

FIXTURES = ROOT / "recordings" / "fixtures"


def main() -> None:
    params = load_params(FIXTURES / "params.yaml")
    for dataset in params.datasets:
        out = acquire(params, dataset, out=FIXTURES / f"{dataset}.mcap", progress=False)
        rec = read_recording(out)
        for name in params.datasets[dataset].descriptors:
            table, _ = descriptor_table(rec, name, params, progress=False)
            cols = [c for c in table.columns if c.startswith(("left_", "right_"))]
            print(f"# {out.name} · {name}: {table.height} samples × {len(cols)} values")
            print(np.array2string(table.select(cols).to_numpy(), precision=6, separator=", ",
                                  max_line_width=120, threshold=10**6, floatmode="fixed"))


if __name__ == "__main__":
    main()
