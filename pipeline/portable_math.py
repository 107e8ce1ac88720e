"""Elementwise exp, log10 and atan2 whose bits do not depend on the CPU.

numpy picks its float64 kernels by CPU at run time. On a CPU with AVX-512 its ``exp``,
``log``, ``log10``, ``arctan2``, ``arccos`` and ``power`` run SIMD kernels that round some
results differently (in the last bit) from the loops it runs elsewhere, which call the C
library. A last bit is enough to change an output's bytes, and through training the figures
downstream (a network trained on other bits ends like one trained from another seed). These
functions call the C library (:mod:`math`) on every CPU, so an output that uses them has the
same bytes on a machine with AVX-512 and on one without (tests/test_portable_math.py checks
them against numpy run with its AVX-512 kernels switched off).

A Python call an element, so for a few values a move or a scene built once, not for the
servo's per-pixel work (whose primitives are exactly rounded, or OpenCV's).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

# A frompyfunc ufunc gives an object array, or a Python float for 0-d input: np.asarray takes both.
_EXP = np.frompyfunc(math.exp, 1, 1)
_LOG10 = np.frompyfunc(math.log10, 1, 1)
_ATAN2 = np.frompyfunc(math.atan2, 2, 1)


def exp(x: ArrayLike) -> np.ndarray:
    """``e**x`` elementwise, float64 of the shape of ``x``; OverflowError above x ≈ 709.78."""
    return np.asarray(_EXP(np.asarray(x, dtype=np.float64)), dtype=np.float64)


def log10(x: ArrayLike) -> np.ndarray:
    """``log10(x)`` elementwise for ``x > 0`` (float64 of the shape of ``x``); raises ValueError otherwise."""
    return np.asarray(_LOG10(np.asarray(x, dtype=np.float64)), dtype=np.float64)


def atan2(y: ArrayLike, x: ArrayLike) -> np.ndarray:
    """The angle (rad, in [-π, π]) of each point ``(x, y)``, elementwise (broadcast)."""
    return np.asarray(_ATAN2(np.asarray(y, dtype=np.float64), np.asarray(x, dtype=np.float64)), dtype=np.float64)
