"""The base of every ``params.yaml`` section.

A section is a pydantic model that refuses unknown keys, is immutable once read, and refuses
non-finite numbers (NaN, ±inf) and type coercions (``"128"`` for an int, ``2.5`` for an int,
``true`` for a number) in every field: params are read strictly. A section lives beside the
code it configures (a descriptor's settings in its descriptor module, a scene's in its scene
module); :mod:`pipeline.config` assembles them into :class:`pipeline.config.Params`.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class Section(BaseModel):
    """Base for every params section: unknown keys are errors, values are immutable and finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)
