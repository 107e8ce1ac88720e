"""Global image descriptors, one module a descriptor, looked up by name.

A descriptor turns one 8-bit grey image into a fixed-length float vector. Some need context
from the reference image (which blob is which point, which windows to correlate): that
context is the JSON-able *reference state* made once by :meth:`Descriptor.reference` and
saved with the model, so a servo on a real robot computes exactly what training saw.

The network's inputs are ``descriptor(current) - descriptor(reference)``.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from pipeline.config import Params

DESCRIPTOR_NAMES = ("points", "fourier", "moments", "moments_hi", "moments_raw", "correlation")


class Descriptor(Protocol):
    name: str
    columns: tuple[str, ...]  # names of the vector's entries, e.g. ('u0', 'v0', ...)

    def reference(self, image: np.ndarray) -> dict[str, Any]:
        """JSON-able context taken from the reference image."""
        ...

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        """Descriptor vector ``float64 (len(columns),)`` of ``image`` (uint8, (H, W))."""
        ...

    def image_error_px(self, values: np.ndarray, reference_values: np.ndarray) -> float:
        """A 2-D image-space error (px) between two descriptor vectors of this kind."""
        ...


def build_descriptor(name: str, params: Params) -> Descriptor:
    """The descriptor ``name`` configured by ``params.descriptors``."""
    if name == "points":
        from pipeline.descriptors.points import PointsDescriptor

        return PointsDescriptor.from_config(params.descriptors.points)
    if name == "fourier":
        from pipeline.descriptors.fourier import FourierDescriptor

        return FourierDescriptor.from_config(params.descriptors.fourier)
    if name in ("moments", "moments_hi", "moments_raw"):
        from pipeline.descriptors.moments import MomentsDescriptor

        return MomentsDescriptor(name, noise_floor=params.descriptors.moments.noise_floor)
    if name == "correlation":
        from pipeline.descriptors.correlation import CorrelationDescriptor

        return CorrelationDescriptor.from_config(params.descriptors.correlation)
    raise ValueError(f"unknown descriptor {name!r} (known: {', '.join(DESCRIPTOR_NAMES)})")


# Checks the pipeline applies to whatever a descriptor returns, whichever descriptor it is:
# featurize and the servo call these, so a NaN or a wrong length from any descriptor becomes
# a DescriptorError (a row's `error`, a trial's divergence), never a silent bad number.


def checked_values(descriptor: Descriptor, values: Any) -> np.ndarray:
    """``values`` as ``float64 (len(columns),)``; a DescriptorError if not finite or misshapen."""
    from pipeline.errors import DescriptorError

    v = np.asarray(values, dtype=np.float64)
    n = len(descriptor.columns)
    if v.shape != (n,):
        raise DescriptorError(f"{descriptor.name}: gave {v.shape} values, expected ({n},)")
    if not np.all(np.isfinite(v)):
        bad = [c for c, x in zip(descriptor.columns, v) if not np.isfinite(x)]
        raise DescriptorError(f"{descriptor.name}: non-finite values in {', '.join(bad[:8])}")
    return v


def checked_state(descriptor: Descriptor, state: Any) -> dict[str, Any]:
    """A reference state that JSON can hold exactly (a dict, finite numbers), else DescriptorError."""
    import json

    from pipeline.errors import DescriptorError

    if not isinstance(state, dict):
        raise DescriptorError(f"{descriptor.name}: reference state is {type(state).__name__}, not a dict")
    try:
        json.dumps(state, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise DescriptorError(f"{descriptor.name}: reference state is not finite JSON ({err})") from None
    return state
