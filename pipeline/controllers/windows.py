"""``windows``: robust point IBVS on many correlation windows (issue 29's robust fine stage).

The paper's fine stage (section 5) matches four reference windows by normalised correlation
(eq. 15) and feeds their offsets to a network; one window under an occluder, on a flaw or in
a moved shadow then spoils the estimate. This law matches up to ``windows`` reference windows
a camera and moves the rig by point IBVS on them (Chaumette & Hutchinson, "Visual servo
control, Part I", IEEE RAM 2006), with each window weighted by an M-estimator, as in
Comport, Marchand & Chaumette, "Statistically robust 2-D visual servoing" (IEEE T-RO 2006):
the windows that disagree with the motion the others show get no weight.

**Reference windows** (:func:`select_windows`), in the reference image of each camera: on a
``grid_step_px`` grid, ``window_px`` square windows whose ``search_px`` search area lies in
the image, textured (grey-level std ≥ ``min_texture_grey``) and unique in their search area
(their best normalised correlation away from themselves ≤ ``max_similarity``), at a finite
depth of the scene; the most unique first, each at least ``min_spacing_px`` (centre to centre,
either axis) from those taken, up to ``windows``. A window's depth ``Z*`` is the nearest
surface within its central half (a silhouette edge moves with the nearer side).

**Matching**: each window is searched in its search area about its reference position by
``cv2.matchTemplate`` (``TM_CCOEFF_NORMED``: eq. 15), its peak refined to sub-pixel by a
parabola a axis. A peak below ``min_correlation`` or on the search area's edge is a lost
window (under an occluder, out of view, moved too far).

**The law**: the found windows' offsets ``e_j = s_j − s*_j`` (px) and their interaction
matrices ``L_j`` at the desired features and depths (rig frame, both cameras stacked, px per
mm and per rad) give the screw ``δ`` that explains the offsets, by iteratively reweighted
least squares ``δ = argmin Σ_j ρ(‖e_j − L_j δ‖ / σ)``: Huber's ρ first (a convex start from
the plain least squares), then Tukey's biweight (c = 4.6851), the scale σ the median
absolute residual × 1.4826 (ViSP's ``vpRobust``), at least ``min_scale_px``. The command is
the velocity screw ``−δ`` (λ = 1, the loop's gain scales it). A window of weight zero is an
outlier. Near the law's fixed point (the inliers' mean offset within ``NEAR_FIXED_POINT_PX``),
the found windows within ``outlier_margin_px`` of a lost or outlying one are left out and the
screw fitted again: an occluder's edge reaches into its neighbours through the high-pass
filter and their own extent, and shifts their matches by a fraction of a pixel each, which a
weakly seen direction turns into a biased end (if too few are left to fix six axes, they
stay). ``agreement`` is the share of the reference windows that are found and inliers (the
neighbours left out count if the fit explains them: they agree, only to a fraction of a pixel
less), so the outcome can say that the scene no longer looks like the reference
(``servo.min_agreement``, outcome ``changed``). ``global_match`` is the share of those whose
best match over the whole image is where the local search found them (:mod:`.global_match`),
so the outcome can say that the law locked onto a repeat of the part's pattern
(``servo.min_global_match``, outcome ``aliased``).
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import cv2
import numpy as np
from pydantic import Field, model_validator

from pipeline.camera import CameraConfig, StereoRig
from pipeline.controllers.global_match import globally_matched
from pipeline.controllers.interaction import normalised_coordinates, point_interaction_matrix
from pipeline.controllers.interface import CONTROLLERS, Command, Measurement, checked_cameras, checked_image
from pipeline.controllers.reference import (
    PeerInputs,
    peer_info,
    reference_depth_maps,
    reference_material,
    save_controller,
)
from pipeline.controllers.twist import screw_rad_to_deg, velocity_twist_matrix
from pipeline.errors import ControllerError, DescriptorError
from pipeline.io import Outputs
from pipeline.marks import Crosses, Mark
from pipeline.model_file import CameraName, ModelFile, both_cameras
from pipeline.robots import StereoFrame
from pipeline.settings import Section

EXCLUSION_PX = 3  # about a window's own peak, when looking for its second-best match
TUKEY_C = 4.6851  # Tukey's biweight constant: 95 % efficiency under Gaussian noise (vpRobust)
HUBER_K = 1.345  # Huber's: the same efficiency
MAD_TO_SIGMA = 1.4826  # the median absolute deviation of a Gaussian, × this, is its σ
HUBER_ITERATIONS = 4
TUKEY_ITERATIONS = 12
MIN_WINDOWS = 4  # fewer inliers than this cannot fix six axes robustly
WINDOWS_STREAM = 29  # the light variants' stream of the augmentation's seed (issue 29)
AGREE_SCALES = 5.0  # a window agrees within this × min_scale_px of the fitted motion
MIN_DISSIMILARITY = 0.002  # the least 1 − peak a window's appearance scale rests on
# the depths a window's disparity is searched between, × the scene's depth there
STEREO_NEAR, STEREO_FAR = 0.75, 1.25
# the inliers' mean offset (px) within which the law leaves out the neighbours of lost and
# disagreeing windows (outlier_margin_px): their bias is sub-pixel, and farther out every
# window counts for the fit's rank (without them a plate's edge leaves too few to fix six axes)
NEAR_FIXED_POINT_PX = 1.0
MAX_REFERENCE_SHIFT_PX = 0.2  # a window matched farther than this from its place in another reference is left out


class WindowsModelConfig(Section):
    """``analytic_models.<name>`` of the robust windows law (module docstring)."""

    controller: Literal["windows"]
    dataset: str  # its reference frame, the scene's depth there, the trials' pose ranges
    cameras: list[CameraName] = Field(default_factory=both_cameras, min_length=1, max_length=2)
    windows: int = Field(32, ge=MIN_WINDOWS, le=256)  # a camera, at most
    window_px: int = Field(16, ge=6, le=64)
    search_px: int = Field(48, ge=10, le=128)
    grid_step_px: int = Field(4, ge=1, le=32)
    min_texture_grey: float = Field(6.0, ge=0, le=128)
    max_similarity: float = Field(0.9, ge=-1, le=1)  # of a window to the rest of its search area
    min_spacing_px: int = Field(8, ge=1, le=64)
    min_correlation: float = Field(0.7, ge=-1, le=1)  # a weaker best match is a lost window
    min_scale_px: float = Field(0.1, gt=0, le=10)  # the M-estimator's scale, at least
    # the σ (px) of the Gaussian blur subtracted from every image before matching (0: none): a
    # smooth change of the background (a stain, a light's fall-off) then moves no edge
    highpass_px: float = Field(0.0, ge=0, le=32)
    # a window whose dissimilarity 1 − peak correlation exceeds this × its own at the reference
    # (or × the lower quartile of all found windows', if larger: a change every window sees) has
    # no weight, by Tukey's biweight of the ratio (0: the windows' looks do not weigh)
    appearance_scale: float = Field(6.0, ge=0, le=1000)
    # a found window whose centre lies within this (px, either axis, same camera) of a window
    # that is lost (searched, no match) or disagrees gets no weight once the law is within
    # NEAR_FIXED_POINT_PX of its fixed point: the high-pass filter and the window's own extent
    # carry an occluder's edge into it, a sub-pixel bias the M-estimator does not see (0: off)
    outlier_margin_px: float = Field(0.0, ge=0, le=256)
    # where L is taken: at the desired features, or the mean of the current and the desired
    # (Chaumette & Hutchinson 2006, IV-A.2), the depths the desired ones either way
    interaction: Literal["desired", "mean"] = "desired"
    # a window's Z*: from its disparity in the other camera's reference image, or the scene's
    depth: Literal["stereo", "scene"] = "stereo"
    # captures of the reference pose under lights drawn as the dataset's augmentation draws its
    # samples': a window they do not show alike is left out (0: none)
    light_variants: int = Field(10, ge=0, le=100)
    # the dataset's captures about the reference the desired positions are averaged over, at most
    # (its first mirrored pairs)
    max_captures: int = Field(256, ge=0, le=10_000)

    @model_validator(mode="after")
    def _search_holds_window(self) -> WindowsModelConfig:
        if self.search_px < self.window_px + 4:
            raise ValueError(f"search_px ({self.search_px}) must exceed window_px ({self.window_px}) by 4 or more")
        return self


@dataclass(frozen=True)
class Windows:
    """One camera's reference windows: top-left corners (N, 2) px, templates (N, s, s) float32,
    depths at the reference (N,) mm, the desired positions of their centres (N, 2) px, and
    their dissimilarity ``1 − peak correlation`` where they should match, at the reference (N,):
    what noise alone leaves."""

    corners_px: np.ndarray
    templates: np.ndarray
    depths_mm: np.ndarray
    desired_px: np.ndarray
    dissimilarity: np.ndarray

    @property
    def centres_px(self) -> np.ndarray:
        """Where each window's centre is in the image it was cut from."""
        s = self.templates.shape[1]
        return self.corners_px.astype(np.float64) + (s - 1) / 2.0

    def subset(self, keep: np.ndarray) -> Windows:
        return Windows(
            self.corners_px[keep],
            self.templates[keep],
            self.depths_mm[keep],
            self.desired_px[keep],
            self.dissimilarity[keep],
        )


def prepared(image: np.ndarray, highpass_px: float) -> np.ndarray:
    """``image`` as the windows are matched in: float32, less its Gaussian blur of σ
    ``highpass_px`` (edges replicated) when that is positive."""
    img = np.asarray(image, dtype=np.float32)
    if highpass_px <= 0:
        return img
    return img - cv2.GaussianBlur(img, (0, 0), highpass_px, borderType=cv2.BORDER_REPLICATE)


def select_windows(
    image: np.ndarray,
    depth_mm: np.ndarray,
    cfg: WindowsModelConfig,
    camera: str,
    variants: Sequence[np.ndarray] = (),
) -> Windows:
    """The reference windows of one camera's reference ``image`` (grey (H, W), float32 or uint8)
    and the scene's ``depth_mm`` there (H, W; inf where nothing is): see the module docstring.

    ``variants``: other images of the same view (the reference pose under other lights); a
    candidate not found in each of them within ``MAX_REFERENCE_SHIFT_PX`` of its place is left
    out (a shadow's edge, a wall whose shade the light turns), before the spacing is applied."""
    img = np.asarray(image, dtype=np.float32)
    h, w = img.shape
    s, m = cfg.window_px, (cfg.search_px - cfg.window_px) // 2
    xs = np.arange(m, w - s - m + 1, cfg.grid_step_px)
    ys = np.arange(m, h - s - m + 1, cfg.grid_step_px)
    q = s // 4
    candidates = []  # (second peak, x, y, depth)
    for y in ys.tolist():
        for x in xs.tolist():
            window = img[y : y + s, x : x + s]
            if float(window.std()) < cfg.min_texture_grey:
                continue
            z = float(np.min(depth_mm[y + q : y + s - q, x + q : x + s - q]))
            if not np.isfinite(z) or z <= 0:
                continue
            area = img[y - m : y + s + m, x - m : x + s + m]
            r = cv2.matchTemplate(area, window, cv2.TM_CCOEFF_NORMED)
            r[max(m - EXCLUSION_PX, 0) : m + EXCLUSION_PX + 1, max(m - EXCLUSION_PX, 0) : m + EXCLUSION_PX + 1] = -1.0
            second = float(r.max())
            if second <= cfg.max_similarity:
                candidates.append((second, x, y, z))
    candidates.sort()
    if variants and candidates:
        probe = Windows(
            np.array([(x, y) for _, x, y, _ in candidates], dtype=np.int64),
            np.stack([img[y : y + s, x : x + s] for _, x, y, _ in candidates]),
            np.array([z for *_, z in candidates]),
            np.array([(x, y) for _, x, y, _ in candidates], dtype=np.float64) + (s - 1) / 2.0,
            np.zeros(len(candidates)),
        )
        stable = np.ones(len(candidates), dtype=bool)
        for other in variants:
            pts, found = match_windows(other, probe, cfg.search_px, cfg.min_correlation)
            with np.errstate(invalid="ignore"):
                stable &= found & (np.linalg.norm(pts - probe.desired_px, axis=1) <= MAX_REFERENCE_SHIFT_PX)
        candidates = [c for c, ok in zip(candidates, stable.tolist()) if ok]
    taken: list[tuple[int, int, float]] = []
    for _, x, y, z in candidates:
        if all(max(abs(x - a), abs(y - b)) >= cfg.min_spacing_px for a, b, _ in taken):
            taken.append((x, y, z))
            if len(taken) == cfg.windows:
                break
    if len(taken) < MIN_WINDOWS:
        raise ControllerError(
            f"windows: camera {camera!r}: {len(taken)} textured, unique windows in the reference image "
            f"(at least {MIN_WINDOWS}; min_texture_grey {cfg.min_texture_grey:g}, max_similarity "
            f"{cfg.max_similarity:g})"
        )
    corners = np.array([(x, y) for x, y, _ in taken], dtype=np.int64)
    templates = np.stack([img[y : y + s, x : x + s] for x, y, _ in taken]).astype(np.float32)
    depths = np.array([z for _, _, z in taken], dtype=np.float64)
    return Windows(corners, templates, depths, corners + (s - 1) / 2.0, np.zeros(len(taken)))


def stereo_depths(
    windows: Windows, other: np.ndarray, rig: StereoRig, camera: str, min_correlation: float, max_similarity: float
) -> np.ndarray:
    """Each window's depth (mm, (N,)) from its disparity in the other camera's reference image
    ``other`` (the rig is parallel: a point at depth Z is ``f·b/Z`` px further left in the right
    image), searched along its rows between the disparities of ``STEREO_NEAR`` × and
    ``STEREO_FAR`` × its depth from the scene; where the match is weak (below
    ``min_correlation``) or not unique (a second peak 3 px away above ``max_similarity``), the
    scene's depth stays.

    A window on an occluding contour moves with the contour as the cameras see it, not with
    the nearest surface behind its pixels (a cylinder's silhouette lies at its axis's depth,
    its nearest point a radius nearer): the disparity measures that depth."""
    img = np.asarray(other, dtype=np.float32)
    h, w = img.shape
    n, s, _ = windows.templates.shape
    fb = rig.camera.fx_px * rig.baseline_mm
    sign = -1.0 if camera == "left" else 1.0  # where the point moves in the other image
    out = windows.depths_mm.copy()
    for k in range(n):
        x, y = windows.corners_px[k].tolist()
        z = windows.depths_mm[k]
        d_lo, d_hi = fb / (STEREO_FAR * z), fb / (STEREO_NEAR * z)
        xa = int(np.floor(x + sign * (d_hi if sign < 0 else d_lo))) - 2
        xb = int(np.ceil(x + sign * (d_lo if sign < 0 else d_hi))) + s + 2
        ya, yb = y - 2, y + s + 2
        if xa < 0 or ya < 0 or xb > w or yb > h:
            continue
        r = cv2.matchTemplate(img[ya:yb, xa:xb], windows.templates[k], cv2.TM_CCOEFF_NORMED)
        if not np.all(np.isfinite(r)):
            continue
        i, j = np.unravel_index(int(np.argmax(r)), r.shape)
        peak = float(r[i, j])
        if peak < min_correlation or i in (0, r.shape[0] - 1) or j in (0, r.shape[1] - 1):
            continue
        rest = r.copy()
        rest[max(i - EXCLUSION_PX, 0) : i + EXCLUSION_PX + 1, max(j - EXCLUSION_PX, 0) : j + EXCLUSION_PX + 1] = -1.0
        if float(rest.max()) > max_similarity:
            continue
        u_other = xa + j + _parabola_peak(r[i, j - 1], r[i, j], r[i, j + 1])
        disparity = sign * (u_other - x)
        if disparity > 0:
            out[k] = fb / disparity
    return out


def match_windows(
    image: np.ndarray, windows: Windows, search_px: int, min_correlation: float
) -> tuple[np.ndarray, np.ndarray]:
    """The matched centres (N, 2) px of ``windows`` in ``image`` and whether each was found (N,)."""
    points, found, _ = match_windows_peaks(image, windows, search_px, min_correlation)
    return points, found


def match_windows_peaks(
    image: np.ndarray, windows: Windows, search_px: int, min_correlation: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`match_windows`, and each window's peak correlation (N,) (NaN where not searched)."""
    img = np.asarray(image)
    h, w = img.shape
    n, s, _ = windows.templates.shape
    m = (search_px - s) // 2
    out = np.full((n, 2), np.nan)
    found = np.zeros(n, dtype=bool)
    peaks = np.full(n, np.nan)
    templates = windows.templates.astype(np.float32)
    for k in range(n):
        x, y = windows.corners_px[k].tolist()
        x0, y0 = x - m, y - m
        if x0 < 0 or y0 < 0 or x0 + search_px > w or y0 + search_px > h:
            continue
        area = img[y0 : y0 + search_px, x0 : x0 + search_px].astype(np.float32)
        r = cv2.matchTemplate(area, templates[k], cv2.TM_CCOEFF_NORMED)
        if not np.all(np.isfinite(r)):
            continue  # a flat search area
        i, j = np.unravel_index(int(np.argmax(r)), r.shape)
        peaks[k] = float(r[i, j])
        if float(r[i, j]) < min_correlation or i in (0, r.shape[0] - 1) or j in (0, r.shape[1] - 1):
            continue
        dj, di = _refined(area, templates[k], int(j), int(i))
        out[k] = (x0 + dj + (s - 1) / 2.0, y0 + di + (s - 1) / 2.0)
        found[k] = True
    return out, found, peaks


ECC_CRITERIA = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 1e-3)
ECC_SMOOTHING_PX = 1  # no smoothing first: the cropped template would be smoothed against its replicated border


def _refined(area: np.ndarray, template: np.ndarray, j: int, i: int) -> tuple[float, float]:
    """The template's sub-pixel position (x, y) in ``area`` (float32), from the correlation's
    integer peak ``(j, i)``: the translation that maximises the enhanced correlation coefficient
    (``cv2.findTransformECC``, Evangelidis & Psarakis 2008; invariant to gain and offset, as
    eq. 15 is). The parabola through the peak and its neighbours halves small offsets of a
    sharp edge, whose correlation peak is a cone; where ECC fails or leaves the peak's pixel,
    the integer peak stays."""
    warp = np.array([[1.0, 0.0, j], [0.0, 1.0, i]], dtype=np.float32)
    try:
        _, warp = cv2.findTransformECC(  # type: ignore[call-overload]  # the stub has no mask-less form with a smoothing size
            template, area, warp, cv2.MOTION_TRANSLATION, ECC_CRITERIA, None, ECC_SMOOTHING_PX
        )
    except cv2.error:
        return float(j), float(i)
    x, y = float(warp[0, 2]), float(warp[1, 2])
    if abs(x - j) > 1.0 or abs(y - i) > 1.0 or not (np.isfinite(x) and np.isfinite(y)):
        return float(j), float(i)
    return x, y


def _parabola_peak(left: float, centre: float, right: float) -> float:
    denom = left - 2.0 * centre + right
    if denom >= 0:
        return 0.0
    return float(np.clip(0.5 * (left - right) / denom, -0.5, 0.5))


def appearance_weights(peaks: np.ndarray, dissimilarity: np.ndarray, scale: float) -> np.ndarray:
    """Each found window's weight (N,) for how unlike its template it now looks: Tukey's biweight
    of ``(1 − peak) / (scale · max(its dissimilarity at the reference, the lower quartile of
    1 − peak over the windows, MIN_DISSIMILARITY))``; ones when ``scale`` is 0."""
    a = 1.0 - np.asarray(peaks, dtype=np.float64)
    if scale <= 0:
        return np.ones(len(a))
    floor = max(float(np.quantile(a, 0.25)), MIN_DISSIMILARITY)
    u = a / (scale * np.maximum(np.asarray(dissimilarity, dtype=np.float64), floor))
    return np.where(u < 1.0, (1.0 - u * u) ** 2, 0.0)


def robust_screw(
    offsets_px: np.ndarray, interaction_px: np.ndarray, min_scale_px: float, prior: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    """The screw ``δ`` (6,) (mm, rad) that best explains the points' offsets (N, 2) px under their
    interaction matrices (N, 2, 6) (px per mm, per rad), by IRLS (Huber, then Tukey), and each
    point's weight (N,), the final scale σ (px) and each point's residual (N,) px; ``prior``
    (N,): weights the points start with and keep as a factor (their looks). Rank < 6 among the weighted points raises
    :class:`DescriptorError` (too few points agree)."""
    e = np.asarray(offsets_px, dtype=np.float64)
    big_l = np.asarray(interaction_px, dtype=np.float64)
    n = len(e)
    prior = np.ones(n) if prior is None else np.asarray(prior, dtype=np.float64)
    if int((prior > 0).sum()) < MIN_WINDOWS:
        raise DescriptorError(
            f"windows: {int((prior > 0).sum())} windows look like their templates (at least {MIN_WINDOWS})"
        )
    weights = prior.copy()
    delta = np.zeros(6)
    scale = min_scale_px
    for it in range(HUBER_ITERATIONS + TUKEY_ITERATIONS):
        delta = _weighted_solve(e, big_l, weights)
        residual = np.linalg.norm(e - big_l @ delta, axis=1)
        scale = max(MAD_TO_SIGMA * float(np.median(residual[prior > 0])), min_scale_px)
        u = residual / scale
        if it < HUBER_ITERATIONS:
            weights = prior * np.where(u <= HUBER_K, 1.0, HUBER_K / np.maximum(u, 1e-12))
        else:
            t = u / TUKEY_C
            weights = prior * np.where(t < 1.0, (1.0 - t * t) ** 2, 0.0)
    if int((weights > 0).sum()) < MIN_WINDOWS:
        raise DescriptorError(f"windows: {int((weights > 0).sum())} windows agree (at least {MIN_WINDOWS})")
    delta = _weighted_solve(e, big_l, weights)
    return delta, weights, scale, np.linalg.norm(e - big_l @ delta, axis=1)


def _weighted_solve(e: np.ndarray, big_l: np.ndarray, weights: np.ndarray) -> np.ndarray:
    sw = np.sqrt(weights)[:, None]
    a = (big_l * sw[:, :, None]).reshape(-1, 6)
    b = (e * sw).reshape(-1)
    sv = np.linalg.svd(a, compute_uv=False)
    if sv.size < 6 or sv[-1] <= 1e-9 * sv[0]:
        raise DescriptorError("windows: the windows that agree do not fix all six axes")
    return np.linalg.lstsq(a, b, rcond=None)[0]


MIN_FOUND_SHARE = 0.5  # a window found in fewer of the reference captures than this is left out


def reference_windows(
    frames: Sequence[Mapping[str, np.ndarray]],
    depth_maps_mm: Mapping[str, np.ndarray],
    rig: StereoRig,
    cfg: WindowsModelConfig,
    variants: Sequence[Mapping[str, np.ndarray]] = (),
) -> dict[str, Windows]:
    """Each camera's windows from the reference frames: ``frames[0]`` the reference frame, the
    others captures at or about the reference (the dataset's mirrored pairs, whose mean pose is
    the reference). The windows are chosen and cut in the frames' mean image (its noise √n
    smaller); their desired positions are their mean matched positions over the frames, so
    that the law's fixed point is the reference, not wherever one noisy capture's template
    sits (up to a quarter pixel off, measured on the valve). ``variants``: frames of the
    reference pose under other conditions (:func:`select_windows`)."""
    cameras = checked_cameras(cfg.cameras, "windows")
    needed = ("left", "right") if cfg.depth == "stereo" else cameras
    hp = cfg.highpass_px
    mean = {
        c: prepared(
            np.mean([checked_image(f, c, rig, "windows reference").astype(np.float32) for f in frames], axis=0), hp
        )
        for c in needed
    }
    out = {}
    for c in cameras:
        win = select_windows(
            mean[c], np.asarray(depth_maps_mm[c], dtype=np.float64), cfg, c, [prepared(v[c], hp) for v in variants]
        )
        if cfg.depth == "stereo":
            other = mean["right" if c == "left" else "left"]
            win = replace(win, depths_mm=stereo_depths(win, other, rig, c, cfg.min_correlation, cfg.max_similarity))
        win = _at_reference(win, [prepared(f[c], hp) for f in frames], cfg, win.centres_px)[0]
        if len(win.depths_mm) < MIN_WINDOWS:
            raise ControllerError(
                f"windows: camera {c!r}: {len(win.depths_mm)} windows found again in the reference captures "
                f"(at least {MIN_WINDOWS})"
            )
        out[c] = win
    return out


def _at_reference(
    win: Windows, images: Sequence[np.ndarray], cfg: WindowsModelConfig, fallback_px: np.ndarray
) -> tuple[Windows, np.ndarray]:
    """``win`` matched in prepared ``images`` at the reference: the windows found in at least
    ``MIN_FOUND_SHARE`` of them, with their mean matched positions as desired positions and
    their mean ``1 − peak`` as dissimilarity (``fallback_px``: the positions if not matched),
    and which of ``win`` those are (N,)."""
    matched = [match_windows_peaks(img, win, cfg.search_px, cfg.min_correlation) for img in images]
    points = np.stack([p for p, _, _ in matched])
    found = np.stack([ok for _, ok, _ in matched])
    peaks = np.stack([pk for _, _, pk in matched])
    keep = found.mean(axis=0) >= MIN_FOUND_SHARE
    n = len(keep)
    desired = np.array([points[found[:, k], k].mean(axis=0) if keep[k] else fallback_px[k] for k in range(n)])
    dissimilarity = np.array([float(np.mean(1.0 - peaks[found[:, k], k])) if keep[k] else 1.0 for k in range(n)])
    return replace(win, desired_px=desired, dissimilarity=dissimilarity).subset(keep), keep


@CONTROLLERS.register("windows", settings=WindowsModelConfig)
class RobustWindows:
    """Robust point IBVS on correlation windows; ``command`` gives a ``"velocity"`` command.

    ``windows``: each camera's :class:`Windows`; ``depth_maps_mm``: the scene's depth at the
    reference (kept to choose windows again in another reference, :meth:`with_reference`).
    """

    kind = "velocity"
    image_error_name = "image_error_px"

    def __init__(
        self,
        windows: Mapping[str, Windows],
        rig: StereoRig,
        depth_maps_mm: Mapping[str, np.ndarray],
        cfg: WindowsModelConfig,
        stage: str = "coarse",
    ) -> None:
        self.cameras = checked_cameras(cfg.cameras, "windows")
        missing = [c for c in self.cameras if c not in windows]
        if missing:
            raise ControllerError(f"windows: no reference windows for camera(s) {missing}")
        self.stage = stage
        self.rig, self.cfg = rig, cfg
        self.depth_maps_mm = {c: np.asarray(depth_maps_mm[c], dtype=np.float64) for c in self.cameras}
        self._windows = {c: windows[c] for c in self.cameras}
        self._k = rig.camera.intrinsic_matrix()
        self._twists = {c: velocity_twist_matrix(rig.camera_in_rig(c).inverse()) for c in self.cameras}
        self._depths = np.concatenate([self._windows[c].depths_mm for c in self.cameras])
        self._reference_px = np.concatenate([self._windows[c].desired_px for c in self.cameras])
        self._interaction_px = self._interaction(self._reference_px)  # (N, 2, 6), px per mm and per rad
        self._dissimilarity = np.concatenate([self._windows[c].dissimilarity for c in self.cameras])

    @classmethod
    def from_reference(
        cls,
        frames: Sequence[Mapping[str, np.ndarray]],
        rig: StereoRig,
        depth_maps_mm: Mapping[str, np.ndarray],
        cfg: WindowsModelConfig,
        stage: str = "coarse",
        variants: Sequence[Mapping[str, np.ndarray]] = (),
    ) -> RobustWindows:
        """The law with its windows chosen in the reference frames (:func:`reference_windows`)."""
        return cls(reference_windows(frames, depth_maps_mm, rig, cfg, variants), rig, depth_maps_mm, cfg, stage)

    def with_reference(self, frames: Sequence[Mapping[str, np.ndarray]]) -> RobustWindows:
        """The law for trials whose reference is ``frames`` (captures at the reference pose in the
        trials' scene, e.g. with clutter the model never saw): its windows matched in them, those
        not found or farther than ``MAX_REFERENCE_SHIFT_PX`` from their place left out (the
        clutter hides them), and the others' desired positions their mean matched positions there."""
        windows = {}
        for c in self.cameras:
            win = self._windows[c]
            images = [prepared(f[c], self.cfg.highpass_px) for f in frames]
            seen, found = _at_reference(win, images, self.cfg, win.desired_px)
            seen = seen.subset(
                np.linalg.norm(seen.desired_px - win.desired_px[found], axis=1) <= MAX_REFERENCE_SHIFT_PX
            )
            if len(seen.depths_mm) < MIN_WINDOWS:
                raise ControllerError(
                    f"windows: camera {c!r}: {len(seen.depths_mm)} of the model's {len(found)} windows are seen "
                    f"in the trials' reference (at least {MIN_WINDOWS})"
                )
            windows[c] = seen
        return RobustWindows(windows, self.rig, self.depth_maps_mm, self.cfg, self.stage)

    @property
    def window_counts(self) -> dict[str, int]:
        return {c: len(self._windows[c].depths_mm) for c in self.cameras}

    @classmethod
    def fit(cls, model: str, cfg: WindowsModelConfig, inputs: PeerInputs, out: Outputs) -> dict[str, Any]:
        """The model files: the reference images, the windows (corners, templates, depths, desired
        positions) chosen in the reference frame and the dataset's captures about the reference,
        and the scene's depth at every reference pixel."""
        ref = reference_material(cfg.dataset, cfg.cameras if cfg.depth == "scene" else ["left", "right"])
        rig = StereoRig.from_config(CameraConfig.model_validate(ref.camera))
        scene, depths = reference_depth_maps(ref, cfg.cameras, f"analytic_models.{model}")
        frames = [ref.images, *reference_captures(cfg.dataset)[: cfg.max_captures]]
        variants = light_variants(inputs, cfg, scene, rig, list(frames[0]))
        law = cls.from_reference(frames, rig, depths, cfg, variants=variants)
        arrays: dict[str, np.ndarray] = {f"depth_mm.{c}": d for c, d in depths.items()}
        for c, win in law._windows.items():
            arrays |= {
                f"windows.{c}.corners_px": win.corners_px.astype(np.float32),
                f"windows.{c}.templates": win.templates,
                f"windows.{c}.depths_mm": win.depths_mm,
                f"windows.{c}.desired_px": win.desired_px,
                f"windows.{c}.dissimilarity": win.dissimilarity,
            }
        info = {
            **peer_info("windows", cfg, inputs.datasets, ref),
            "window_counts": law.window_counts,
            "reference_captures": len(frames) - 1,
            "light_variants": len(variants),
        }
        save_controller(out, model, info, {c: ref.images[c] for c in cfg.cameras}, arrays)
        return {"model": model, "controller": "windows", "windows": law.window_counts}

    @classmethod
    def from_model(cls, info: ModelFile, arrays: dict[str, np.ndarray], descriptor: Any, stage: str) -> RobustWindows:
        cfg = WindowsModelConfig.model_validate(info.settings)
        depths: dict[str, np.ndarray] = {c: arrays[f"depth_mm.{c}"].astype(np.float64) for c in info.cameras}
        windows: dict[str, Windows] = {
            c: Windows(
                np.rint(arrays[f"windows.{c}.corners_px"]).astype(np.int64),
                arrays[f"windows.{c}.templates"].astype(np.float32),
                arrays[f"windows.{c}.depths_mm"].astype(np.float64),
                arrays[f"windows.{c}.desired_px"].astype(np.float64),
                arrays[f"windows.{c}.dissimilarity"].astype(np.float64),
            )
            for c in info.cameras
        }
        return cls(windows, StereoRig.from_config(info.camera), depths, cfg, stage)

    def measure(self, frame: StereoFrame) -> Measurement:
        points, found, peaks = [], [], []
        images = {}
        for c in self.cameras:
            images[c] = prepared(checked_image(frame.images, c, self.rig, "windows frame"), self.cfg.highpass_px)
            p, f, pk = match_windows_peaks(
                images[c],
                self._windows[c],
                self.cfg.search_px,
                self.cfg.min_correlation,
            )
            points.append(p)
            found.append(f)
            peaks.append(pk)
        pts, ok, pk = np.concatenate(points), np.concatenate(found), np.concatenate(peaks)
        if int(ok.sum()) < MIN_WINDOWS:
            raise DescriptorError(f"windows: {int(ok.sum())} of {len(ok)} windows found (at least {MIN_WINDOWS})")
        offsets = pts[ok] - self._reference_px[ok]
        looks = appearance_weights(pk[ok], self._dissimilarity[ok], self.cfg.appearance_scale)
        interaction = self._interaction_px[ok]
        if self.cfg.interaction == "mean":  # ½ (L(s) + L(s*)), the depths the desired ones
            interaction = 0.5 * (interaction + self._interaction(pts, ok))
        delta, w, scale, residual = robust_screw(offsets, interaction, self.cfg.min_scale_px, looks)
        dist = np.linalg.norm(offsets, axis=1)
        left_out = np.zeros(len(w), dtype=bool)
        if self.cfg.outlier_margin_px > 0 and float((w * dist).sum() / w.sum()) <= NEAR_FIXED_POINT_PX:
            bad = np.isfinite(pk) & ~ok  # searched and not found: under a plate, changed
            bad[np.flatnonzero(ok)[w == 0]] = True  # found, but disagreeing with the others' motion
            near = self.near(bad, self.cfg.outlier_margin_px)[ok] & (w > 0)
            if near.any():
                left_out = near
                # too few left without them to fix six axes: the first fit stands
                with contextlib.suppress(DescriptorError):
                    delta, w, scale, residual = robust_screw(
                        offsets, interaction, self.cfg.min_scale_px, np.where(near, 0.0, looks)
                    )
        weights = np.zeros(len(ok))
        weights[ok] = w
        agree = np.zeros(len(ok), dtype=bool)
        # a neighbour left out for its sub-pixel bias still agrees if the fit explains it
        agree[ok] = ((w > 0) | left_out) & (residual <= AGREE_SCALES * self.cfg.min_scale_px)
        total = float(w.sum())
        return Measurement(
            feature_error=np.where(ok[:, None], pts - self._reference_px, np.nan).ravel(),
            image_error=float((w * dist).sum() / total),
            image_error_unit="px",
            # what the stopping rule watches: the inliers' mean offset length, which falls while
            # the law converges and stalls at the noise (their signed mean cancels across windows)
            mean_offset=float((w * dist).sum() / total),
            # the law's own cost (stop_rule cost_change): the M-estimator-weighted mean square of
            # the windows' offsets (px²), the outliers' weight zero
            cost=float((w * dist * dist).sum() / total),
            points_px=self._split(pts),
            details={
                "screw": delta,
                "weights": weights,
                "scale_px": scale,
                "found": ok,
                "agree": agree,
                "images": images,  # as matched: the global-match check searches them again
            },
        )

    def near(self, bad: np.ndarray, margin_px: float) -> np.ndarray:
        """Which windows (N,) (all cameras' stacked) have their centre within ``margin_px`` (either
        axis) of a ``bad`` (N,) window's of their camera, at the reference; the bad ones are not
        counted."""
        out = np.zeros(len(bad), dtype=bool)
        start = 0
        for c in self.cameras:
            n = len(self._windows[c].depths_mm)
            centres, b = self._windows[c].desired_px, bad[start : start + n]
            if b.any():
                d = np.abs(centres[:, None, :] - centres[None, b, :]).max(axis=2)
                out[start : start + n] = (d <= margin_px).any(axis=1) & ~b
            start += n
        return out

    def _interaction(self, points_px: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The windows' interaction matrices (N, 2, 6) (rig frame, px per mm and per rad) at the
        points ``points_px`` (all windows stacked, camera by camera) and their desired depths;
        only the windows of ``rows`` (bool (N,)) if given."""
        rows = np.ones(len(points_px), dtype=bool) if rows is None else rows
        out = np.empty((int(rows.sum()), 2, 6))
        start = done = 0
        for c in self.cameras:
            n = len(self._windows[c].depths_mm)
            sel = rows[start : start + n]
            if sel.any():
                xy = normalised_coordinates(points_px[start : start + n][sel], self._k)
                l_rig = point_interaction_matrix(xy, self._depths[start : start + n][sel]) @ self._twists[c]
                f = np.array([self.rig.camera.fx_px, self.rig.camera.fy_px])
                out[done : done + int(sel.sum())] = l_rig.reshape(-1, 2, 6) * f[None, :, None]
                done += int(sel.sum())
            start += n
        return out

    def _split(self, stacked: np.ndarray) -> dict[str, np.ndarray]:
        out, start = {}, 0
        for c in self.cameras:
            n = len(self._windows[c].depths_mm)
            out[c] = stacked[start : start + n]
            start += n
        return out

    def command(self, measurement: Measurement) -> Command:
        return Command("velocity", screw_rad_to_deg(-np.asarray(measurement.details["screw"], dtype=np.float64)))

    def agreement(self, measurement: Measurement) -> float:
        """The share of the reference windows found, like their templates and within
        ``AGREE_SCALES`` × ``min_scale_px`` of where the fitted motion puts them: at a false
        fixed point (the windows locked onto the wrong chamber, a plate's edge) few are."""
        return float(np.asarray(measurement.details["agree"]).mean())

    def global_match(self, measurement: Measurement, tolerance_px: float) -> float:
        """The share of the windows that agree whose best match over the whole image is where the
        local search found them, within ``tolerance_px`` (:mod:`.global_match`); 0 if none agree.
        Below 1 where the law locked onto a repeat of the part's pattern."""
        agree = np.asarray(measurement.details["agree"], dtype=bool)
        if not agree.any():
            return 0.0
        matched, start = [], 0
        for c in self.cameras:
            n = len(self._windows[c].depths_mm)
            pts = np.where(agree[start : start + n, None], measurement.points_px[c], np.nan)
            seen = globally_matched(measurement.details["images"][c], self._windows[c].templates, pts, tolerance_px)
            matched.append(seen[agree[start : start + n]])
            start += n
        return float(np.concatenate(matched).mean())

    def input_distance_q99(self, measurement: Measurement) -> None:
        return None  # an analytic law has no training data to leave

    def spread_q99(self, command: Command) -> None:
        return None

    def residual_q99(self, measurement: Measurement) -> None:
        return None  # the inliers' offsets are the law's residual; agreement says how many there are

    def reference_marks(self, camera: str) -> list[tuple[str, Mark]]:
        return [("points", Crosses(self._windows[camera].desired_px, diagonal=True))]

    def marks(self, measurement: Measurement, camera: str) -> list[tuple[str, Mark]]:
        pts = measurement.points_px[camera]
        return [("points", Crosses(pts[np.isfinite(pts[:, 0])], diagonal=False))]


def reference_captures(dataset: str) -> list[dict[str, np.ndarray]]:
    """The images of the dataset's captures about the reference (split ``reference_repeat``), in order."""
    from pipeline import paths
    from pipeline.recording.reader import read_recording

    rec = read_recording(paths.recording(dataset))
    return [dict(s.images) for s in rec.samples if s.split == "reference_repeat"]


def light_variants(
    inputs: PeerInputs, cfg: WindowsModelConfig, scene: Any, rig: StereoRig, cameras: list[str]
) -> list[dict[str, np.ndarray]]:
    """``cfg.light_variants`` captures of the reference pose under lights drawn as the dataset's
    augmentation draws its samples' (none if it draws no light): the windows kept are those
    these show alike (:func:`select_windows`). Drawn from a stream of the augmentation's seed and
    the dataset's of their own, with the sensor's noise and lighting spread."""
    from pipeline.camera import SensorModel
    from pipeline.geometry import displacement_to_pose
    from pipeline.perturbations.augment import AugmentedScene, SampleDraw, draw_from
    from pipeline.perturbations.lighting import Light

    ds = inputs.datasets[cfg.dataset]
    aug = inputs.augmentations[ds.augment]
    lighting = aug.lighting
    if lighting is None or cfg.light_variants == 0:
        return []
    rng = np.random.default_rng(np.random.SeedSequence([aug.seed, ds.seed, WINDOWS_STREAM]))
    sensor = SensorModel.from_config(inputs.sensor)
    pose = displacement_to_pose(np.zeros(6), ds.rotation_center_mm)
    lit = AugmentedScene(scene, [])
    out = []
    for _ in range(cfg.light_variants):
        spans = (lighting.azimuth_deg, lighting.elevation_deg, lighting.ambient, lighting.diffuse)
        lit.select(SampleDraw(light=Light.from_angles(*(draw_from(rng, sp) for sp in spans))))
        exposure = sensor.draw_lighting(rng)
        out.append(
            {c: sensor.expose(lit.render(rig.camera, pose @ rig.camera_in_rig(c)), exposure, rng) for c in cameras}
        )
    return out
