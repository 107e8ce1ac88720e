"""The BLAS kernels every run uses, so that outputs have the same bytes on any x86-64 CPU.

OpenBLAS (numpy's and scipy's BLAS) picks its matrix kernels by CPU when it loads: on a CPU
with AVX-512 the SkylakeX kernels, elsewhere Haswell's or Zen's. They add the same products in
a different order, so a pose composed by ``@`` or a network trained by L-BFGS-B differs in the
last bits between two machines, and a trained network ends as from another seed.
``OPENBLAS_CORETYPE`` fixes the choice; it must be set before numpy is first imported, which is
why :mod:`pipeline` imports this module before anything else.

Haswell's kernels need AVX2 and FMA: every x86-64 CPU since 2013 (Intel Haswell, AMD Zen) has
them. Elsewhere (an older CPU, another architecture) OpenBLAS keeps its own choice and
:func:`blas_kernel` says which it took (the environment fingerprint records it).
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

PINNED_CORETYPE = "Haswell"
_NEEDED_FLAGS = frozenset({"avx2", "fma"})


def _cpu_flags() -> frozenset[str]:
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return frozenset()
    for line in text.splitlines():
        if line.startswith("flags"):
            return frozenset(line.split(":", 1)[1].split())
    return frozenset()


def pin_blas_kernel() -> str | None:
    """Set ``OPENBLAS_CORETYPE`` to the pinned kernels where the CPU runs them; the kernel set, or None."""
    if platform.machine().lower() not in {"x86_64", "amd64"} or not _cpu_flags() >= _NEEDED_FLAGS:
        return None
    os.environ["OPENBLAS_CORETYPE"] = PINNED_CORETYPE
    return PINNED_CORETYPE


def blas_kernel() -> str:
    """The kernels the loaded OpenBLAS uses (threadpoolctl's ``architecture``), e.g. ``Haswell``."""
    from threadpoolctl import threadpool_info

    kinds = sorted({str(i.get("architecture")) for i in threadpool_info() if i.get("internal_api") == "openblas"})
    return ",".join(kinds) or "none"
