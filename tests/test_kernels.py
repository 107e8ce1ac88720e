"""pipeline/kernels.py: importing the package pins OpenBLAS's kernels where the CPU runs them."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from pipeline import kernels


@pytest.mark.skipif(kernels.pin_blas_kernel() is None, reason="not an x86-64 CPU with AVX2 and FMA")
def test_the_loaded_openblas_runs_the_pinned_kernels_whatever_the_environment_asks():
    code = "import pipeline, numpy; from pipeline.kernels import blas_kernel; print(blas_kernel())"
    for asked in ("SkylakeX", "Zen", None):
        env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
        if asked:
            env["OPENBLAS_CORETYPE"] = asked
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
        assert out.stdout.strip() == kernels.PINNED_CORETYPE, asked
