"""Neural visual robot positioning (Wells, Venaille & Torras), as a reproducible pipeline."""

# Before numpy loads: the BLAS kernels are chosen once, when OpenBLAS starts (pipeline/kernels.py).
from pipeline.kernels import pin_blas_kernel

pin_blas_kernel()

__version__ = "0.1.0"
