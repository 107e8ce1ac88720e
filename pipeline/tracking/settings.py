"""``tracking`` (every tracking experiment's defaults) and ``tracking_experiments.<name>``.

An experiment's own ``tracking`` overrides single keys of the defaults, also inside their
parts (``tracking: {gain: {lambda_per_s: 4.0}}`` keeps the rest of ``gain``):
:func:`merged_tracking` is the merge :mod:`pipeline.config` applies.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from pipeline.settings import MAX_SEED, Section
from pipeline.tracking.filter import FilterConfig
from pipeline.tracking.gain import GainConfig
from pipeline.tracking.lock import LockConfig

PARTS = ("gain", "filter", "lock")
Compensation = Literal["kalman", "none"]  # pipeline.tracking.law's


def _both_compensations() -> list[Compensation]:
    return ["kalman", "none"]


class TrackingConfig(Section):
    """The continuous loop: how long a trial is, and its law's parts."""

    duration_s: float = Field(6.0, gt=0, le=3600)
    # subtract each network's error at the reference from its estimate (servo.subtract_reference_estimate)
    subtract_reference_estimate: bool = True
    gain: GainConfig = GainConfig()
    filter: FilterConfig = FilterConfig()
    lock: LockConfig = LockConfig()
    image_every_frames: int = Field(5, ge=1, le=10_000)  # the recordings' images: one frame in this many

    @model_validator(mode="after")
    def _steady_window(self) -> TrackingConfig:
        if self.lock.transient_s >= self.duration_s:
            raise ValueError(
                f"lock.transient_s ({self.lock.transient_s:g}) must be below duration_s "
                f"({self.duration_s:g}): the steady window is what follows it"
            )
        return self


class TrackingExperimentConfig(Section):
    """Tracking trials of some positioners in one scene (``track@<experiment>``).

    Each of ``positioners`` (a ``models`` or ``analytic_models`` entry), with each of
    ``compensations``, follows the object along ``target`` at each of ``speeds_mm_s``,
    ``trials`` times: trial ``i`` starts from the same offset (uniform within ``± start_mm``,
    ``± start_deg`` of the reference, from ``seed``) and follows the same path at every speed,
    for every positioner and compensation.
    """

    scene: str
    positioners: list[str] = Field(min_length=1, max_length=64)
    compensations: list[Compensation] = Field(default_factory=_both_compensations, min_length=1, max_length=2)
    target: str
    speeds_mm_s: list[Annotated[float, Field(ge=0, le=10_000)]] = Field(min_length=1, max_length=64)
    trials: int = Field(3, ge=1, le=10_000)
    seed: int = Field(0, ge=0, lt=MAX_SEED)
    start_mm: float = Field(2.0, ge=0, le=1000)
    start_deg: float = Field(1.0, ge=0, le=45)
    tracking: TrackingConfig = TrackingConfig()  # the top-level tracking section, with this experiment's overrides

    @model_validator(mode="after")
    def _distinct(self) -> TrackingExperimentConfig:
        for key in ("positioners", "compensations", "speeds_mm_s"):
            values = getattr(self, key)
            if len(set(values)) != len(values):
                raise ValueError(f"{key} lists a value twice: {values}")
        if list(self.speeds_mm_s) != sorted(self.speeds_mm_s):
            raise ValueError(f"speeds_mm_s must increase: {self.speeds_mm_s}")
        return self


def merged_tracking(base: Any, own: Any) -> Any:
    """An experiment's ``tracking`` over the defaults ``base``: keys replaced one by one, also
    inside the parts (``gain``, ``filter``, ``lock``). Anything not a mapping is left to
    validation to name."""
    if not isinstance(base, dict) or not isinstance(own, dict):
        return own
    out = {**base}
    for key, value in own.items():
        if key in PARTS and isinstance(base.get(key), dict) and isinstance(value, dict):
            out[key] = {**base[key], **value}
        else:
            out[key] = value
    return out
