"""Neural visual robot positioning (Wells, Venaille & Torras), as a reproducible pipeline."""

__version__ = "0.1.0"
