"""What a descriptor is, and the checks the pipeline applies to whatever a descriptor returns.

A descriptor turns one 8-bit grey image into a fixed-length float vector. Some need context
from the reference image (which blob is which point, which windows to correlate): that
context is the JSON-able *reference state* made once by :meth:`Descriptor.reference` and
saved with the model, so a servo on a real robot computes exactly what training saw.
The network's inputs are ``descriptor(current) - descriptor(reference)``.

A descriptor module defines its settings (a :class:`pipeline.settings.Section`, the
``descriptors.<key>`` section of params.yaml), its computation, its reference state and its
marks (how it is drawn in Rerun and in the README figures), and registers itself::

    @DESCRIPTORS.register("points", settings=PointsDescriptorConfig)
    @dataclass(frozen=True)
    class PointsDescriptor:
        settings: PointsDescriptorConfig = PointsDescriptorConfig()
        name: str = "points"

and adds its name to the table in :mod:`pipeline.descriptors`, which also says which
descriptors share a params section (``moments``, ``moments_hi`` and ``moments_raw`` all read
``descriptors.moments``).
"""

from __future__ import annotations

import json
from typing import Any, Protocol

import numpy as np

from pipeline.errors import DescriptorError
from pipeline.marks import Mark
from pipeline.settings import Section


class Descriptor(Protocol):
    name: str
    settings: Section
    columns: tuple[str, ...]  # names of the vector's entries, e.g. ('u0', 'v0', ...)

    def reference(self, image: np.ndarray) -> dict[str, Any]:
        """JSON-able context taken from the reference image."""
        ...

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        """Descriptor vector ``float64 (len(columns),)`` of ``image`` (uint8, (H, W))."""
        ...

    # Optional: ``compute_many(images, references) -> float64 (n, len(columns))``, the vectors of
    # several images at once (the cameras of a stereo frame), each row with the bits of
    # ``compute``; :func:`checked_values_of` uses it when a descriptor has it.

    def image_error_px(self, values: np.ndarray, reference_values: np.ndarray) -> float:
        """A 2-D image-space error (px) between two descriptor vectors of this kind."""
        ...

    def marks(self, values: np.ndarray, reference: bool) -> list[tuple[str, Mark]]:
        """How ``values`` are drawn on their image, as named marks (reference or current)."""
        ...


# Checks the pipeline applies to whatever a descriptor returns, whichever descriptor it is:
# featurize and the servo call these, so a NaN or a wrong length from any descriptor becomes
# a DescriptorError (a row's `error`, a trial's divergence), never a silent bad number.


def checked_values(descriptor: Descriptor, values: Any) -> np.ndarray:
    """``values`` as ``float64 (len(columns),)``; a DescriptorError if not finite or misshapen."""
    v = np.asarray(values, dtype=np.float64)
    n = len(descriptor.columns)
    if v.shape != (n,):
        raise DescriptorError(f"{descriptor.name}: gave {v.shape} values, expected ({n},)")
    if not np.all(np.isfinite(v)):
        bad = [c for c, x in zip(descriptor.columns, v) if not np.isfinite(x)]
        raise DescriptorError(f"{descriptor.name}: non-finite values in {', '.join(bad[:8])}")
    return v


def checked_values_of(descriptor: Descriptor, images: list[np.ndarray], references: list[dict[str, Any]]) -> np.ndarray:
    """The checked vectors ``float64 (n, len(columns))`` of ``n`` images, each with its reference.

    Through the descriptor's ``compute_many`` if it has one (one pass for all the images), else
    one ``compute`` an image; checked as :func:`checked_values` checks, all rows at once.
    """
    many = getattr(descriptor, "compute_many", None)
    if many is None:
        return np.stack(
            [
                checked_values(descriptor, descriptor.compute(image, reference))
                for image, reference in zip(images, references)
            ]
        )
    v = np.asarray(many(images, references), dtype=np.float64)
    if v.shape == (len(images), len(descriptor.columns)) and np.isfinite(v).all():
        return v
    if v.ndim != 2 or len(v) != len(images):
        raise DescriptorError(
            f"{descriptor.name}: gave {v.shape} values for {len(images)} images, "
            f"expected ({len(images)}, {len(descriptor.columns)})"
        )
    return np.stack([checked_values(descriptor, row) for row in v])  # raises, naming the row's columns


def checked_state(descriptor: Descriptor, state: Any) -> dict[str, Any]:
    """A reference state that JSON can hold exactly (a dict, finite numbers), else DescriptorError."""
    if not isinstance(state, dict):
        raise DescriptorError(f"{descriptor.name}: reference state is {type(state).__name__}, not a dict")
    try:
        json.dumps(state, allow_nan=False)
    except (TypeError, ValueError) as err:
        raise DescriptorError(f"{descriptor.name}: reference state is not finite JSON ({err})") from None
    return state
