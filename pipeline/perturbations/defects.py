"""``perturbations.<name>.defects``: flaws of the object itself, drawn by its scene's renderer.

Each item is a real change of the part, placed by ``seed`` (a new seed, another flaw of the
same kind elsewhere):

- ``missing_bolt_hole`` (cylinder head): one bolt hole was never drilled; the deck is whole there;
- ``missing_spoke`` (valve): one spoke of the hand wheel is gone;
- ``scratch``: a bright scratch ``scratch_length_mm`` long and ``scratch_width_mm`` wide through
  the paint (the valve: across its body; the cylinder head: across the deck);
- ``chipped_rim``: a piece ``chip_mm`` long broken off a rim (the valve: the hand wheel's rim;
  the cylinder head: a corner of a rib's top edge, its wall and top cut back);
- ``stain``: a dark blot ``stain_diameter_mm`` across, darkening by ``stain_contrast`` (the valve:
  on the back-lit table, dirt on its diffuser; the cylinder head: an oil stain on the deck).

A scene lists the kinds it has in ``DEFECT_KINDS``; params refuse the others.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from pipeline.settings import MAX_SEED, Section

DefectKind = Literal["missing_bolt_hole", "missing_spoke", "scratch", "chipped_rim", "stain"]


class DefectsConfig(Section):
    """Flaws of the object (see the module's docstring), placed by ``seed``."""

    seed: int = Field(ge=0, le=MAX_SEED)
    items: list[DefectKind] = Field(min_length=1, max_length=64)
    scratch_length_mm: float = Field(gt=0, le=500)
    scratch_width_mm: float = Field(gt=0, le=20)
    chip_mm: float = Field(gt=0, le=100)
    stain_diameter_mm: float = Field(gt=0, le=500)
    stain_contrast: float = Field(gt=0, le=1)  # relative darkening at the stain's centre
