"""The base of every ``params.yaml`` section, and the value types that keep params meaningful.

A section is a pydantic model that refuses unknown keys, is immutable once read, and refuses
non-finite numbers (NaN, ±inf) and type coercions (``"128"`` for an int, ``2.5`` for an int,
``true`` for a number) in every field: params are read strictly. A section lives beside the
code it configures (a descriptor's settings in its descriptor module, a scene's in its scene
module); :mod:`pipeline.config` assembles them into :class:`pipeline.config.Params`.

Every number has bounds on both sides that keep the arithmetic finite (a distance of 1e308
mm would overflow the projection; ``tests/test_params.py`` checks that no int or float field
lacks an upper bound), seeds are ``0 ≤ seed ≤ MAX_SEED``, and every name that becomes part
of a file path (a dataset, model, experiment, … key) is a :data:`Name`.
"""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import BaseModel, ConfigDict, StringConstraints

# Seeds go to numpy's SeedSequence (any int ≥ 0) and torch.manual_seed (< 2**64, and a model's
# networks take seed, seed + 1, …): below 2**63 both hold with room to spare.
MAX_SEED = 2**63 - 1

# A name that becomes part of a path (``recordings/acquire/<name>.mcap``), a DVC stage name
# (``train@<name>``) and a DVC params key (``models.<name>``): letters, digits, ``_`` and ``-``,
# starting with a letter or digit. No separator, no dot (so no ``..``), no space.
NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_-]{0,99}$"
_NAME = re.compile(NAME_PATTERN)
Name = Annotated[str, StringConstraints(pattern=NAME_PATTERN)]


def is_name(text: object) -> bool:
    """Whether ``text`` is a :data:`Name` (safe as one part of a path)."""
    return isinstance(text, str) and _NAME.match(text) is not None


class Section(BaseModel):
    """Base for every params section: unknown keys are errors, values are immutable and finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)
