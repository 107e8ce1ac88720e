"""``points``: sub-pixel centroids of bright dots, matched to the reference points (section 2).

The descriptor vector is the image positions ``(u0, v0, ..., u3, v3)`` (px) of the four dots,
numbered as in the reference image; its difference to the reference vector is the paper's
eight "feature offsets".

Detection: the background level is the image median and the noise level its median absolute
deviation; pixels well above both are dots. Each connected component (OpenCV) gives one dot,
whose sub-pixel position is the intensity centroid (``cv2.moments``) of its
background-subtracted window. Dots are matched to the reference numbering by the assignment
(scipy's ``linear_sum_assignment``) that minimises squared distances after removing the
mean shift, so a translation of the whole pattern cannot swap two points.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import cv2
import numpy as np
from pydantic import Field
from scipy.optimize import linear_sum_assignment

from pipeline import portable_math
from pipeline.descriptors import DESCRIPTORS
from pipeline.errors import DescriptorError
from pipeline.marks import Crosses, Mark
from pipeline.settings import Section

N_POINTS = 4


class PointsDescriptorConfig(Section):
    """``descriptors.points``: blob centroids matched to the reference points (section 2)."""

    # image: blob centroids; projection: the simulator's exact projections (recorded as
    # /camera/*/keypoints_gt), the paper's noise-free section-2 simulator
    source: Literal["image", "projection"] = "image"
    min_area_px: int = Field(2, ge=1, le=16_777_216)  # smaller blobs are noise
    window_px: int = Field(4, ge=1, le=32)  # margin around a blob for its centroid


@DESCRIPTORS.register("points", settings=PointsDescriptorConfig)
@dataclass(frozen=True)
class PointsDescriptor:
    settings: PointsDescriptorConfig = PointsDescriptorConfig()
    name: str = "points"
    n_points: int = N_POINTS

    @property
    def columns(self) -> tuple[str, ...]:
        return tuple(f"{c}{i}" for i in range(self.n_points) for c in ("u", "v"))

    @property
    def source(self) -> str:
        return self.settings.source

    # -- reference -----------------------------------------------------------------------

    def reference(self, image: np.ndarray) -> dict[str, Any]:
        return self.reference_from_points(self.detect(image))

    def reference_from_points(self, points_px: np.ndarray) -> dict[str, Any]:
        """Number reference points counter-clockwise in the image, starting from the left."""
        pts = _check_points(np.asarray(points_px, dtype=np.float64), self.n_points, "reference")
        rel = pts - pts.mean(axis=0)
        order = np.argsort(portable_math.atan2(rel[:, 1], rel[:, 0]))
        return {"points_px": pts[order].tolist()}

    # -- descriptor ----------------------------------------------------------------------

    def compute(self, image: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        return self.compute_from_points(self.detect(image), reference)

    def detect(self, image: np.ndarray) -> np.ndarray:
        """The dots' sub-pixel centres (n_points, 2), unnumbered."""
        return detect_dots(image, self.n_points, self.settings.min_area_px, self.settings.window_px)

    def compute_from_points(self, points_px: np.ndarray, reference: dict[str, Any]) -> np.ndarray:
        """Match already-located points (e.g. exact projections) to the reference numbering."""
        pts = _check_points(np.asarray(points_px, dtype=np.float64), self.n_points, "current")
        ref = np.asarray(reference["points_px"], dtype=np.float64)
        a = pts - pts.mean(axis=0)
        b = ref - ref.mean(axis=0)
        cost = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
        rows, cols = linear_sum_assignment(cost)
        matched = np.empty_like(ref)
        matched[cols] = pts[rows]
        return matched.reshape(-1)

    def image_error_px(self, values: np.ndarray, reference_values: np.ndarray) -> float:
        """Mean Euclidean distance (px) between matched current and reference points."""
        d = (np.asarray(values) - np.asarray(reference_values)).reshape(-1, 2)
        return float(np.linalg.norm(d, axis=1).mean())

    def marks(self, values: np.ndarray, reference: bool) -> list[tuple[str, Mark]]:
        """The four points: ``X`` at the reference ones, ``+`` at the current ones (Fig. 8)."""
        return [("points", Crosses(np.asarray(values, dtype=np.float64).reshape(-1, 2), diagonal=reference))]


def _check_points(pts: np.ndarray, n: int, what: str) -> np.ndarray:
    if pts.shape != (n, 2) or not np.all(np.isfinite(pts)):
        raise DescriptorError(f"points: expected {n} finite {what} points, got {pts.tolist()}")
    return pts


def detect_dots(image: np.ndarray, n_points: int, min_area_px: int = 2, window_px: int = 4) -> np.ndarray:
    """Sub-pixel centres (n_points, 2) of the ``n_points`` brightest blobs of a uint8 image.

    Raises :class:`DescriptorError` when fewer than ``n_points`` blobs are visible.
    """
    if image.ndim != 2:
        raise DescriptorError(f"points: expected a grey image (H, W), got shape {image.shape}")
    img = image.astype(np.float32)
    # Background and noise level from every other pixel: the dots are a few percent of the
    # image, so the median is the background either way, at a quarter of the cost.
    sample = img[::2, ::2]
    background = float(np.median(sample))
    noise = 1.4826 * float(np.median(np.abs(sample - background))) + 0.5
    peak = float(img.max())
    threshold = background + max(6.0 * noise, 0.3 * (peak - background))
    if peak - background < 6.0 * noise:
        raise DescriptorError("points: no dot stands out of the background (object lost)")
    binary = (img > threshold).astype(np.uint8)
    count, _labels, stats, _ = cv2.connectedComponentsWithStats(binary, connectivity=8)
    weights = np.clip(img - (background + 2.0 * noise), 0.0, None)
    blobs = []
    h, w = img.shape
    for label in range(1, count):
        x, y, bw, bh, area = stats[label]
        if area < min_area_px:
            continue
        u0, v0 = max(x - window_px, 0), max(y - window_px, 0)
        u1, v1 = min(x + bw + window_px, w), min(y + bh + window_px, h)
        roi = np.ascontiguousarray(weights[v0:v1, u0:u1])
        m = cv2.moments(roi)
        if m["m00"] <= 0:
            continue
        blobs.append((m["m00"], u0 + m["m10"] / m["m00"], v0 + m["m01"] / m["m00"]))
    if len(blobs) < n_points:
        raise DescriptorError(f"points: found {len(blobs)} of {n_points} dots in the image (object lost)")
    blobs.sort(key=lambda b: -b[0])  # keep the n most massive; the rest is noise or clutter
    return np.array([[u, v] for _, u, v in blobs[:n_points]], dtype=np.float64)
