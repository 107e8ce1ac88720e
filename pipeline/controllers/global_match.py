"""The global-match check of a windows law: is each window's local match its best in the whole image?

A windows law (:mod:`.windows`) searches each reference window only in a small area about its
place. On a part with a repeated pattern (the cylinder head's chambers, one period apart) the
law has a false fixed point a period away: every window on the pattern then finds its twin
where it looks, as alike as at the reference, and agrees with the others. Only the windows off
the pattern (the part's ends) tell, and a plate or a flaw can hide as many windows at the true
reference, so the share that agree cannot tell the two apart.

Searched over the whole image, though, a window's template is found where its own patch of
the part is, not at the twin: at the reference that is where the local search put it; at a
false fixed point a period away it is a period away (or the twin wins only where the patch is
out of view). The check needs no ground truth: the robot's own image and the law's templates.
"""

from __future__ import annotations

import cv2
import numpy as np


def globally_matched(
    image: np.ndarray, templates: np.ndarray, points_px: np.ndarray, tolerance_px: float
) -> np.ndarray:
    """For each window, whether its best normalised correlation (eq. 15, ``TM_CCOEFF_NORMED``)
    over the whole ``image`` lies within ``tolerance_px`` (either axis) of ``points_px``.

    ``image``: (H, W) float32, prepared as the law matches (high-passed); ``templates``: (N, s, s)
    float32; ``points_px``: (N, 2) the windows' centres where the local search found them (px;
    NaN: not found, never matched). Returns (N,) bool.
    """
    img = np.asarray(image, dtype=np.float32)
    pts = np.asarray(points_px, dtype=np.float64)
    out = np.zeros(len(pts), dtype=bool)
    for k, template in enumerate(np.asarray(templates, dtype=np.float32)):
        if not np.all(np.isfinite(pts[k])):
            continue
        r = cv2.matchTemplate(img, template, cv2.TM_CCOEFF_NORMED)
        if not np.all(np.isfinite(r)):
            r = np.nan_to_num(r, nan=-1.0)
        i, j = np.unravel_index(int(np.argmax(r)), r.shape)
        centre = (template.shape[1] - 1) / 2.0
        best = np.array([j + centre, i + centre])
        out[k] = bool(np.max(np.abs(best - pts[k])) <= tolerance_px)
    return out
