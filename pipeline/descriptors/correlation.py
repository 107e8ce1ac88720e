"""``correlation``: four reference windows found again by normalised correlation (section 5).

Reference state. Four ``window_px`` × ``window_px`` windows (16 × 16 in the paper) are chosen
automatically in the reference image, one per image quadrant so that they surround the
centre like the paper's four points. A candidate window (on a ``grid_step_px`` grid) must be
textured (grey-level std ≥ ``min_texture_grey``) and *unique*: correlated against its own
``search_px`` × ``search_px`` neighbourhood (32 × 32 in the paper) in the reference image, its
best match away from itself must stay low. The window with the lowest such second peak wins
its quadrant. Window positions and pixels are the reference state saved with the model.

Descriptor. Each window is searched in the ``search_px`` area around its reference position
in the current image by the centred normalised correlation of eq. 15
(``cv2.matchTemplate``, ``TM_CCOEFF_NORMED``: it also divides by the window's own norm, a
constant for the search, so the best match is eq. 15's), and the peak is refined to sub-pixel
precision by a parabola through it and its neighbours on each axis. The vector is the four
matched window centres ``(u0, v0, …, u3, v3)`` (px); minus the reference centres they are the
four-point offsets of section 5.

A window whose best match lies on the edge of its search area has left it (moved more than
``(search_px - window_px) / 2`` px), and a peak below ``min_correlation`` matched nothing:
both are a :class:`~pipeline.errors.DescriptorError`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from pydantic import Field, model_validator

from pipeline.descriptors import DESCRIPTORS
from pipeline.errors import DescriptorError
from pipeline.marks import Crosses, Mark
from pipeline.settings import Section

N_WINDOWS = 4
EXCLUSION_PX = 3  # around a window's own peak, when looking for its second-best match


class CorrelationDescriptorConfig(Section):
    """``descriptors.correlation``: four reference windows found again by normalised correlation (section 5)."""

    window_px: int = Field(16, ge=4, le=64)  # reference windows, 16 × 16 in the paper
    search_px: int = Field(32, ge=6, le=128)  # searched in 32 × 32 areas
    grid_step_px: int = Field(4, ge=1, le=32)  # where candidate windows are tried
    min_texture_grey: float = Field(4.0, ge=0, le=255)  # a window's grey-level std, at least
    min_correlation: float = Field(0.5, ge=-1, le=1)  # below this a match is lost

    @model_validator(mode="after")
    def _search_holds_window(self) -> CorrelationDescriptorConfig:
        if self.search_px < self.window_px + 4:
            raise ValueError(f"search_px ({self.search_px}) must exceed window_px ({self.window_px}) by 4 or more")
        return self


@DESCRIPTORS.register("correlation", settings=CorrelationDescriptorConfig)
@dataclass(frozen=True)
class CorrelationDescriptor:
    settings: CorrelationDescriptorConfig = CorrelationDescriptorConfig()
    name: str = "correlation"

    @property
    def window_px(self) -> int:
        return self.settings.window_px

    @property
    def search_px(self) -> int:
        return self.settings.search_px

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(f"{c}{i}" for i in range(N_WINDOWS) for c in ("u", "v"))

    @property
    def _margin(self) -> int:
        return (self.search_px - self.window_px) // 2

    # -- reference -----------------------------------------------------------------------

    def reference(self, image: np.ndarray) -> dict[str, Any]:
        """Choose the four windows (top-left corners, pixels) in the reference image."""
        img = _grey(image)
        h, w = img.shape
        m, s = self._margin, self.window_px
        xs = np.arange(m, w - s - m + 1, self.settings.grid_step_px)
        ys = np.arange(m, h - s - m + 1, self.settings.grid_step_px)
        if not len(xs) or not len(ys):
            raise DescriptorError(
                f"correlation: a {w}×{h} image has no room for {s}px windows in {self.search_px}px search areas"
            )
        best: dict[int, tuple[float, int, int]] = {}
        for y in ys:
            for x in xs:
                window = img[y : y + s, x : x + s]
                if float(window.std()) < self.settings.min_texture_grey:
                    continue
                area = img[y - m : y + s + m, x - m : x + s + m]
                r = cv2.matchTemplate(area, window, cv2.TM_CCOEFF_NORMED)
                r[
                    max(m - EXCLUSION_PX, 0) : m + EXCLUSION_PX + 1, max(m - EXCLUSION_PX, 0) : m + EXCLUSION_PX + 1
                ] = -1.0
                second = float(r.max())
                # quadrant of the window centre about the image centre
                q = int(x + s / 2 >= w / 2) + 2 * int(y + s / 2 >= h / 2)
                if q not in best or second < best[q][0]:
                    best[q] = (second, int(x), int(y))
        if len(best) < N_WINDOWS:
            raise DescriptorError(
                f"correlation: found textured windows in {len(best)} of 4 image quadrants "
                f"(std < {self.settings.min_texture_grey:g} grey levels elsewhere; object lost or featureless)"
            )
        corners = [best[q][1:] for q in range(N_WINDOWS)]
        return {
            "windows_px": [list(c) for c in corners],  # top-left (x, y) of each window
            "templates": [img[y : y + s, x : x + s].tolist() for x, y in corners],
            "uniqueness": [round(1.0 - best[q][0], 6) for q in range(N_WINDOWS)],
        }

    # -- descriptor ----------------------------------------------------------------------

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        img = _grey(image)
        h, w = img.shape
        m, s = self._margin, self.window_px
        out = np.empty(2 * N_WINDOWS)
        for k, ((x, y), tmpl) in enumerate(zip(reference["windows_px"], reference["templates"])):
            x0, y0 = x - m, y - m
            if x0 < 0 or y0 < 0 or x0 + self.search_px > w or y0 + self.search_px > h:
                raise DescriptorError(
                    f"correlation: window {k}: its search area at ({x0}, {y0}) is off the {w}×{h} image"
                )
            area = img[y0 : y0 + self.search_px, x0 : x0 + self.search_px]
            template = np.asarray(tmpl, dtype=np.uint8)
            r = cv2.matchTemplate(area, template, cv2.TM_CCOEFF_NORMED)
            if not np.all(np.isfinite(r)):
                raise DescriptorError(f"correlation: window {k}: the search area is flat (object lost)")
            i, j = np.unravel_index(int(np.argmax(r)), r.shape)
            peak = float(r[i, j])
            if peak < self.settings.min_correlation:
                raise DescriptorError(
                    f"correlation: window {k}: best match {peak:.2f} < {self.settings.min_correlation:g} (object lost)"
                )
            if i in (0, r.shape[0] - 1) or j in (0, r.shape[1] - 1):
                raise DescriptorError(
                    f"correlation: window {k}: best match at the edge of its search area (moved more than {m} px; lost)"
                )
            di = _parabola_peak(r[i - 1, j], r[i, j], r[i + 1, j])
            dj = _parabola_peak(r[i, j - 1], r[i, j], r[i, j + 1])
            out[2 * k] = x0 + j + dj + (s - 1) / 2.0
            out[2 * k + 1] = y0 + i + di + (s - 1) / 2.0
        return out

    def image_error_px(self, values: np.ndarray, reference_values: np.ndarray) -> float:
        """Mean distance (px) between the matched and the reference window centres."""
        d = (np.asarray(values) - np.asarray(reference_values)).reshape(-1, 2)
        return float(np.linalg.norm(d, axis=1).mean())

    def marks(self, values: np.ndarray, reference: bool) -> list[tuple[str, Mark]]:
        """The windows' centres: ``X`` at the reference ones, ``+`` at the matched ones (Fig. 8)."""
        return [("points", Crosses(np.asarray(values, dtype=np.float64).reshape(-1, 2), diagonal=reference))]


def _grey(image: np.ndarray) -> np.ndarray:
    if image.ndim != 2 or image.dtype != np.uint8:
        raise DescriptorError(f"correlation: expected a uint8 grey image (H, W), got {image.dtype} {image.shape}")
    return image


def _parabola_peak(left: float, centre: float, right: float) -> float:
    """Offset (−0.5…0.5) of the vertex of the parabola through three equally spaced samples."""
    denom = left - 2.0 * centre + right
    if denom >= 0:  # not a maximum: keep the integer peak
        return 0.0
    return float(np.clip(0.5 * (left - right) / denom, -0.5, 0.5))
