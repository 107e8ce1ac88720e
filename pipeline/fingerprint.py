"""The environment a run computes in, and what differs from the one the committed ``dvc.lock`` was made in.

An output's bytes follow from the code, the params and, below them, the libraries and the CPU
kernels they run. :func:`fingerprint` records the latter: the version of every package that
``requirements.lock`` pins (installed here, or ``None``), the Python and C library (its
``exp``, ``log10`` and ``atan2`` are :mod:`pipeline.portable_math`'s), the kernels OpenBLAS,
numpy, OpenCV and torch chose, the CPU and its vector instructions, and the environment
variables that steer those choices. ``environment.json`` beside ``dvc.lock`` is the
fingerprint of the machine that made the lock; :func:`differences` names what differs here,
so a run whose hashes differ says why (``python -m pipeline environment``).

Only some entries decide the bytes (:data:`DECIDING`): the packages, Python, the C library, the
machine type, OpenBLAS's kernels and whether the CPU has AVX2 and FMA (without them numpy and
OpenCV run other loops). The rest (the CPU's model, AVX-512, numpy's and OpenCV's dispatch
targets, thread counts) is shown for a diagnosis: the same bytes were measured with and without
AVX-512 and on one core or two (tests/test_cross_machine.py).
"""

from __future__ import annotations

import json
import os
import platform
import re
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from pipeline.provenance import flatten

LOCK = Path("requirements.lock")
REFERENCE = Path("environment.json")  # the fingerprint of the machine that made the committed dvc.lock
RECORDS = Path("data/metrics/environment")  # <stage>.json: where each stage run here ran (no stage reads them)
# The CPU flags (/proc/cpuinfo) the kernels are chosen by.
CPU_FLAGS = (
    "sse4_2",
    "avx",
    "avx2",
    "fma",
    "f16c",
    "avx512f",
    "avx512dq",
    "avx512bw",
    "avx512vl",
    "avx512_vnni",
    "avx512_bf16",
    "avx_vnni",
)
# Environment variables that change which kernels run, or how many threads split a sum.
STEERING = (
    "OPENBLAS_CORETYPE",
    "OPENBLAS_NUM_THREADS",
    "OPENBLAS_L2_SIZE",
    "OMP_NUM_THREADS",
    "MKL_NUM_THREADS",
    "MKL_CBWR",
    "NPY_DISABLE_CPU_FEATURES",
    "NPY_ENABLE_CPU_FEATURES",
    "OPENCV_CPU_DISABLE",
    "ATEN_CPU_CAPABILITY",
    "ONEDNN_MAX_CPU_ISA",
)
# Entries (dotted prefixes) that decide an output's bytes; a difference elsewhere is only a hint.
DECIDING = ("packages.", "python", "platform.", "kernels.openblas.architecture", "cpu.flags.avx2", "cpu.flags.fma")
_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;#]+)")


def _canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def locked_versions(lock: Path = LOCK) -> dict[str, str]:
    """``{package: version}`` of every ``name==version`` line of a pip-compile lock (names canonical)."""
    out = {}
    for line in Path(lock).read_text().splitlines():
        m = _PIN.match(line.strip())
        if m:
            out[_canonical(m.group(1))] = m.group(2)
    return out


def installed_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def cpu() -> dict[str, Any]:
    """The CPU's model name and which of :data:`CPU_FLAGS` it has (Linux; empty elsewhere)."""
    model, flags = platform.processor() or "", frozenset[str]()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            if key.strip() == "model name" and not model:
                model = value.strip()
            elif key.strip() in ("flags", "Features") and not flags:
                flags = frozenset(value.split())
    except OSError:
        pass
    return {"model": model, "flags": {f: f in flags for f in CPU_FLAGS}}


def kernels(with_torch: bool = False) -> dict[str, Any]:
    """What OpenBLAS, numpy, OpenCV and torch chose in this process (torch only if imported or
    ``with_torch``: importing it would take a stage seconds for one entry)."""
    import numpy as np
    from threadpoolctl import threadpool_info

    blas = [i for i in threadpool_info() if i.get("internal_api") == "openblas"]
    out: dict[str, Any] = {
        "openblas": {
            "architecture": ",".join(sorted({str(i.get("architecture")) for i in blas})) or None,
            "threads": max((int(i.get("num_threads") or 0) for i in blas), default=None),
        }
    }
    umath = np._core._multiarray_umath  # type: ignore[attr-defined]  # numpy's private dispatch tables
    out["numpy"] = " ".join(sorted(t for t in umath.__cpu_dispatch__ if umath.__cpu_features__.get(t)))
    try:
        import cv2

        # "*AVX2" is dispatched to, "*AVX512-SKX?" compiled but switched off (OPENCV_CPU_DISABLE)
        line = cv2.getCPUFeaturesLine().split()
        out["opencv"] = " ".join(f[1:] for f in line if f.startswith("*") and not f.endswith("?"))
    except ImportError:
        out["opencv"] = None
    if with_torch:
        import torch  # noqa: F401
    loaded = sys.modules.get("torch")
    out["torch"] = loaded.backends.cpu.get_cpu_capability() if loaded is not None else None
    return out


def fingerprint(lock: Path = LOCK, with_torch: bool = False) -> dict[str, Any]:
    """This process's environment (see the module docstring); plain JSON types."""
    pins = locked_versions(lock) if Path(lock).is_file() else {}
    return {
        "packages": {name: installed_version(name) for name in sorted(pins)},
        "python": platform.python_version(),
        "platform": {"machine": platform.machine(), "system": platform.system(), "libc": "-".join(platform.libc_ver())},
        "cpu": cpu(),
        "kernels": kernels(with_torch),
        "settings": {k: os.environ[k] for k in STEERING if k in os.environ},
    }


def lock_differences(lock: Path = LOCK) -> list[str]:
    """``"numpy 2.4.7 installed, 2.4.6 locked"`` for every locked package installed at another version."""
    out = []
    for name, version in locked_versions(lock).items():
        here = installed_version(name)
        if here != version:
            out.append(f"{name} {here or 'not'} installed, {version} locked")
    return out


def deciding(key: str) -> bool:
    return any(key == p or key.startswith(p) for p in DECIDING)


def differences(reference: dict[str, Any], here: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """``(key, reference value, value here)`` for every entry that differs, those that decide bytes first."""
    a, b = flatten(reference, "env"), flatten(here, "env")
    keys = sorted(set(a) | set(b), key=lambda k: (not deciding(k.removeprefix("env.")), k))
    return [
        (k.removeprefix("env."), a.get(k, "<absent>"), b.get(k, "<absent>"))
        for k in keys
        if a.get(k, "<absent>") != b.get(k, "<absent>")
    ]


def explain(reference: dict[str, Any], here: dict[str, Any], reference_name: str = str(REFERENCE)) -> list[str]:
    """One line per difference: ``"packages.numpy: 2.4.6 in environment.json, 2.4.7 here (decides bytes)"``."""
    return [
        f"{k}: {ref!r} in {reference_name}, {now!r} here" + (" (decides bytes)" if deciding(k) else "")
        for k, ref, now in differences(reference, here)
    ]


def dumps(data: dict[str, Any]) -> str:
    return json.dumps(data, indent=1, sort_keys=True) + "\n"


def write(path: Path, data: dict[str, Any] | None = None) -> Path:
    """Write ``data`` (default: this process's fingerprint) to ``path``, whole or not at all."""
    from pipeline.io import write_text

    write_text(Path(path), dumps(fingerprint() if data is None else data))
    return Path(path)


def record_stage(stage: str, records: Path = RECORDS) -> Path:
    """``<records>/<stage>.json``: the environment a stage that just ran here computed in, beside
    the metrics. No stage depends on it, so no output's bytes depend on the machine; a stage
    restored from DVC's cache writes none (it did not run here)."""
    return write(Path(records) / f"{stage}.json")


def report_lines(json_out: bool = False, write_to: Path | None = None, reference: Path = REFERENCE) -> list[str]:
    """``python -m pipeline environment``: this machine against ``reference``, or its fingerprint as JSON."""
    here = fingerprint(with_torch=True)
    lines: list[str] = []
    if write_to is not None:
        lines.append(f"wrote {write(write_to, here)}")
    if json_out:
        return [dumps(here).rstrip("\n"), *lines]
    if not Path(reference).is_file():
        return [f"no {reference} here: nothing to compare with (`--json` prints this machine's fingerprint)", *lines]
    diff = explain(json.loads(Path(reference).read_text()), here, str(reference))
    if not diff:
        lines.insert(
            0, f"the same environment as {reference}, where the committed dvc.lock was made: the same bytes expected"
        )
        return lines
    n = sum(deciding(k) for k, _, _ in differences(json.loads(Path(reference).read_text()), here))
    head = f"{len(diff)} difference(s) from {reference}, where the committed dvc.lock was made" + (
        f"; {n} decide outputs' bytes (install the lock: pip install -r {LOCK} -e .)"
        if n
        else "; none of them decides outputs' bytes"
    )
    return [head, *("  " + d for d in diff), *lines]
