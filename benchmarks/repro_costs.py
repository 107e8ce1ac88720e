"""What a `dvc repro` costs, stage by stage: the stage's own command, and DVC's bookkeeping.

    python benchmarks/repro_costs.py [--force] [--json FILE] [-- DVC REPRO ARGS…]

Runs ``dvc repro`` (``--force``: every stage, none from the run-cache) in the current project
and timestamps its output lines as they arrive. A stage's time runs from DVC's ``Running
stage '<name>'`` to the next stage's; its command ends at the last line the command printed
(every stage ends with a ``wrote …`` or figures line), and what follows, until the next stage
starts, is DVC's own work: hashing the outputs, storing them in the cache, rewriting
``dvc.lock``. Prints one row per stage kind (``acquire``, ``train``, …) and writes every stage
with ``--json``. Not a test: the figures depend on the machine; docs/speed.md quotes them for
the 2-core CI machine.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

RUNNING = re.compile(r"^Running stage '([^']+)':")
CACHED = re.compile(r"^Stage '([^']+)' is cached")
# what DVC itself prints between and after the stages
DVC_LINES = (
    "Updating lock file",
    "Use `dvc push`",
    "To track the changes with git",
    "Data and pipelines are up to date",
)


@dataclass
class StageTime:
    stage: str
    start_s: float
    command_end_s: float
    end_s: float
    from_run_cache: bool = False

    @property
    def command_s(self) -> float:
        return self.command_end_s - self.start_s

    @property
    def dvc_s(self) -> float:
        return self.end_s - self.command_end_s


def stage_times(lines: list[tuple[float, str]], end_s: float) -> list[StageTime]:
    """Each stage's start, command end and end (s) from ``(time_s, line)`` of dvc repro's output."""
    out: list[StageTime] = []
    current: StageTime | None = None
    for t, line in lines:
        text = line.strip()
        m = RUNNING.match(text) or CACHED.match(text)
        if m:
            if current is not None and current.stage != m.group(1):
                current.end_s = t
                out.append(current)
            if current is None or current.stage != m.group(1):
                current = StageTime(m.group(1), t, t, t)
            current.from_run_cache = current.from_run_cache or bool(CACHED.match(text))
            continue
        if current is None or not text or text.startswith("> ") or text.startswith(DVC_LINES):
            continue  # DVC's blank separator, the command line it echoes
        if not current.from_run_cache:
            current.command_end_s = t
    if current is not None:
        current.end_s = end_s
        out.append(current)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", action="store_true", help="run every stage (dvc repro --force)")
    ap.add_argument("--json", type=Path, default=None, help="also write every stage's times to this file")
    ap.add_argument("dvc_args", nargs="*", help="more arguments for dvc repro (after --)")
    args = ap.parse_args()
    cmd = ["dvc", "repro", *(["--force"] if args.force else []), *args.dvc_args]
    t0 = time.perf_counter()
    lines: list[tuple[float, str]] = []
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1) as proc:
        assert proc.stdout is not None
        for line in proc.stdout:
            # tqdm redraws with carriage returns: keep the last state of the line
            lines.append((time.perf_counter() - t0, line.rsplit("\r", 1)[-1]))
            print(line, end="", file=sys.stderr)
    total_s = time.perf_counter() - t0
    if proc.returncode != 0:
        print(f"dvc repro failed (exit status {proc.returncode})", file=sys.stderr)
        return proc.returncode
    stages = stage_times(lines, total_s)
    kinds: dict[str, list[StageTime]] = {}
    for s in stages:
        kinds.setdefault(s.stage.split("@")[0], []).append(s)
    print(f"{'stage kind':<22}{'stages':>7}{'command s':>11}{'dvc s':>8}{'wall s':>8}")
    for kind, group in kinds.items():
        print(
            f"{kind:<22}{len(group):>7}{sum(s.command_s for s in group):>11.1f}"
            f"{sum(s.dvc_s for s in group):>8.1f}{sum(s.end_s - s.start_s for s in group):>8.1f}"
        )
    command_s, dvc_s = sum(s.command_s for s in stages), sum(s.dvc_s for s in stages)
    print(
        f"{'all':<22}{len(stages):>7}{command_s:>11.1f}{dvc_s:>8.1f}{total_s:>8.1f}"
        f"  (DVC's start and graph before the first stage: {stages[0].start_s if stages else total_s:.1f} s)"
    )
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "total_s": total_s,
                    "stages": [{**asdict(s), "command_s": s.command_s, "dvc_s": s.dvc_s} for s in stages],
                },
                indent=1,
            )
            + "\n"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
