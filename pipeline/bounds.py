"""What the images and the robot allow: the Cramér–Rao bound of one capture's pose, and the
floor the robot's repeatability sets under the servo.

**Cramér–Rao bound.** The sensor model (:class:`pipeline.camera.SensorModel`) makes a pixel
``y = rint(clip(g · L(p) + o + n, 0, 255))`` from the ideal radiance ``L(p)`` of the scene at
displacement ``p``, with one lighting gain ``g`` and offset ``o`` a capture (shared by both
cameras of a pair) and read noise ``n ~ N(0, σ²)`` a pixel. Treating ``y`` as Gaussian about
``μ = g · L(p) + o`` with variance ``σ² + 1/12`` (see :func:`pixel_noise_variance`), the
Fisher information of ``θ = (p, g, o)`` is ``J = Σ_pixels ∇μ ∇μᵀ / (σ² + 1/12)`` with, at the
reference lighting (g = 1, o = 0), ``∂μ/∂p = ∂L/∂p``, ``∂μ/∂g = L`` and ``∂μ/∂o = 1``. The
bound on the displacement is the 6 × 6 block of ``J⁻¹``: the gain and offset are unknown for
each capture, so they take their share of the information (a lighting change that looks like
a motion costs precision). ``∂L/∂p`` comes from central differences of the noise-free
renderer at the exact poses the simulator renders (``rig pose @ camera_in_rig``), with a check
that the step is in the linear regime (:func:`fisher_information`).

**Servo floor.** With a perfect estimator the executed error obeys, linearised,
``e_{k+1} = (1 − g)·c_k − g·ε_k + ε_{k+1}`` (``c_k`` the commanded pose's error, ``ε_k`` the
fresh repeatability error of move k), so that in steady state ``Var e = 2σ²/(2 − g)`` per
rig-frame component (:func:`servo_floor_covariance`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
import scipy.linalg

from pipeline.camera import PinholeCamera, StereoRig
from pipeline.errors import BoundsError
from pipeline.geometry import AXES, displacement_to_pose
from pipeline.scenes.base import Scene
from pipeline.servo.settings import ServoConfig

NUISANCE_NAMES = ("gain", "offset_grey")
FULL_SCALE_GREY = 255.0
# Quantisation to integer grey levels adds an error uniform on ±½ grey level, variance 1/12.
QUANTISATION_VARIANCE_GREY2 = 1.0 / 12.0
# The step must change the image far more than float32 rounding of the renderer does:
# the rounding of the changed pixels is at most this fraction of the change.
MAX_ROUNDING_FRACTION = 1e-3
# Step multipliers tried in turn until one passes the check: the configured step first,
# then larger (out of the renderer's quantisation) and smaller (out of its curvature).
DEFAULT_STEP_FACTORS = (1.0, 2.0, 0.5, 4.0, 0.25)

Render = Callable[[np.ndarray], Mapping[str, np.ndarray]]


def pixel_noise_variance(noise_std_grey: float) -> float:
    """Variance (grey levels²) of one pixel about its noise-free value: read noise + quantisation.

    The read noise dithers the 8-bit quantiser: for σ ≳ ½ grey level the rounding error is
    close to uniform on ±½ and independent of the signal (Widrow's quantisation theorem),
    so it adds 1/12 to the variance; the Fisher information of the quantised Gaussian is then
    1/(σ² + 1/12) to a fraction of a percent at σ = 2 (tests/test_bounds.py computes it
    exactly). Without read noise the quantiser is deterministic and the figure is only the
    quantisation's variance, not a bound.
    """
    return float(noise_std_grey) ** 2 + QUANTISATION_VARIANCE_GREY2


def information_from_derivatives(
    radiance: np.ndarray, derivatives: np.ndarray, noise_std_grey: float
) -> tuple[np.ndarray, int]:
    """Fisher information of ``(θ, gain, offset)`` from one noise-free image.

    ``radiance`` (H, W) grey levels at the reference (gain 1, offset 0), ``derivatives``
    (k, H, W) its derivatives along the k geometric parameters (grey levels per unit).
    Returns the ``(k + 2, k + 2)`` information (in the parameters' units⁻²) and the number of
    pixels left out: a pixel whose noise-free value is ≤ 0 or ≥ 255 is clipped by the sensor,
    so small changes of the parameters do not change what it reads; it carries no
    information and is not counted.
    """
    radiance = np.asarray(radiance, dtype=np.float64)
    used = (radiance > 0.0) & (radiance < FULL_SCALE_GREY)
    rows = [np.asarray(d, dtype=np.float64)[used] for d in derivatives]
    rows += [radiance[used], np.ones(int(used.sum()))]  # ∂μ/∂gain, ∂μ/∂offset
    gradient = np.stack(rows)  # (k + 2, pixels)
    return gradient @ gradient.T / pixel_noise_variance(noise_std_grey), int(used.size - used.sum())


def crlb_covariance(information: np.ndarray, n_geometric: int, nuisance: bool = True) -> np.ndarray:
    """The bound's covariance of the first ``n_geometric`` parameters, (n, n).

    ``nuisance=True``: the block of the inverse of the whole information (gain and offset
    estimated too); ``False``: the inverse of the geometric block (gain and offset known).
    The matrix is scaled to unit diagonal before the Cholesky factorisation, since its
    entries mix mm, degrees, gain and grey levels.
    """
    J = information if nuisance else information[:n_geometric, :n_geometric]
    d = np.sqrt(np.diag(J))
    if not np.all(d > 0):
        raise BoundsError(
            f"the images do not change with parameter(s) {np.flatnonzero(~(d > 0)).tolist()}: no information, no bound"
        )
    try:
        inv = scipy.linalg.cho_solve(scipy.linalg.cho_factor(J / np.outer(d, d)), np.eye(len(d)))
    except np.linalg.LinAlgError:
        raise BoundsError(
            "the information matrix is singular: some combination of the parameters does not change the images"
        ) from None
    return (inv / np.outer(d, d))[:n_geometric, :n_geometric]


def crlb_std(information: np.ndarray, n_geometric: int, nuisance: bool = True) -> np.ndarray:
    """Per-parameter standard deviation bound, (n_geometric,), in the parameters' units."""
    return np.sqrt(np.diag(crlb_covariance(information, n_geometric, nuisance)))


@dataclass(frozen=True)
class FisherInformation:
    """The information of each camera's image, and the finite-difference check that made it.

    Cameras are independent given the parameters and share the gain and offset, so the
    information of several cameras is the sum of theirs (:meth:`of`).
    """

    per_camera: dict[str, np.ndarray]  # camera → (k + 2, k + 2)
    n_geometric: int
    steps: np.ndarray  # (k,) the accepted steps, in the parameters' units
    linearity: np.ndarray  # (k,) |std bound at h/2 ÷ at h − 1|, the worst configuration
    rounding: np.ndarray  # (k,) float32 rounding of the changed pixels ÷ their change, at h/2
    tolerance: float
    saturated_pixels: dict[str, int]

    def of(self, cameras: Sequence[str]) -> np.ndarray:
        return _total(self.per_camera[c] for c in cameras)

    def std(self, cameras: Sequence[str], nuisance: bool = True) -> np.ndarray:
        return crlb_std(self.of(cameras), self.n_geometric, nuisance)


def _total(matrices: Iterable[np.ndarray]) -> np.ndarray:
    """The sum of ``matrices`` (the builtin ``sum``, which mypy types as ``ndarray | 0``)."""
    return cast(np.ndarray, sum(matrices))


def central_differences(
    render: Render, reference: np.ndarray, steps: np.ndarray, base: Mapping[str, np.ndarray]
) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``(L(θ + h e_i) − L(θ − h e_i)) / 2h`` per camera, (k, H, W), and the rounding figure (k,).

    The rounding figure compares float32 rounding (``eps · |L|`` on the pixels the step
    changes; pixels it leaves alone are bit-identical in both renders) with the change.
    """
    eps = float(np.finfo(np.float32).eps)
    derivs: dict[str, list[np.ndarray]] = {c: [] for c in base}
    rounding = np.zeros(len(steps))
    for i, h in enumerate(steps):
        e = np.zeros(len(reference))
        e[i] = h
        plus, minus = render(reference + e), render(reference - e)
        worst = 0.0
        for cam in base:
            change = np.asarray(plus[cam], np.float64) - np.asarray(minus[cam], np.float64)
            derivs[cam].append(change / (2.0 * h))
            changed = change != 0.0
            size = float(np.linalg.norm(change))
            noise = eps * float(np.linalg.norm(np.asarray(base[cam], np.float64)[changed]))
            worst = max(worst, np.inf if size == 0.0 else noise / size)
        rounding[i] = worst
    return {c: np.stack(d) for c, d in derivs.items()}, rounding


def fisher_information(
    render: Render,
    reference: np.ndarray,
    steps: Sequence[float],
    noise_std_grey: float,
    configurations: Sequence[Sequence[str]],
    tolerance: float,
    step_factors: Sequence[float] = DEFAULT_STEP_FACTORS,
    names: Sequence[str] | None = None,
) -> FisherInformation:
    """Fisher information of ``reference`` (k,) from central differences of ``render``.

    ``render(θ)`` gives the noise-free radiance (H, W) per camera. The derivative at step
    ``h`` is accepted when, for every parameter, (1) the Cramér–Rao std of every camera set in
    ``configurations`` changes by at most ``tolerance`` (relative) when the step is halved —
    the difference quotient then measures the image's slope, not its curvature (step too
    large) nor the renderer's own quantisation (step too small: fixed-point vertices and
    supersampled coverage make a rendered image piecewise constant in the pose, and below
    that scale the quotient sees the jumps and the information grows without bound) — and
    (2) the step changes the image by more than ``1/MAX_ROUNDING_FRACTION`` times the float32
    rounding. The steps ``steps × f`` are tried for ``f`` in ``step_factors``, in order; the
    first that passes is used (its ``h``, not ``h/2``). None passing is a BoundsError that
    gives the figures of every step tried.
    """
    reference = np.asarray(reference, dtype=np.float64)
    steps_arr = np.asarray(steps, dtype=np.float64)
    names = list(names) if names is not None else [f"θ{i}" for i in range(len(reference))]
    if steps_arr.shape != reference.shape or not np.all(steps_arr > 0):
        raise BoundsError(f"finite-difference steps {steps_arr.tolist()}: need one positive step a parameter")
    base = {c: np.asarray(img, np.float64) for c, img in render(reference).items()}
    tried: list[str] = []
    for factor in step_factors:
        h = steps_arr * factor
        infos = []
        for step in (h, h / 2.0):
            derivs, rounding = central_differences(render, reference, step, base)  # rounding: kept at h/2
            infos.append({c: information_from_derivatives(base[c], derivs[c], noise_std_grey) for c in base})
        linearity = np.zeros(len(h))
        try:
            for cams in configurations:
                at_h = crlb_std(_total(infos[0][c][0] for c in cams), len(h))
                at_half = crlb_std(_total(infos[1][c][0] for c in cams), len(h))
                linearity = np.maximum(linearity, np.abs(at_half / at_h - 1.0))
        except BoundsError as err:  # e.g. a step so small that it leaves the images unchanged
            tried.append(f"step × {factor:g}: {err}")
            continue
        if np.all(linearity <= tolerance) and np.all(rounding <= MAX_ROUNDING_FRACTION):
            return FisherInformation(
                per_camera={c: infos[0][c][0] for c in base},
                n_geometric=len(h),
                steps=h,
                linearity=linearity,
                rounding=rounding,
                tolerance=float(tolerance),
                saturated_pixels={c: infos[0][c][1] for c in base},
            )
        tried.append(
            f"step × {factor:g} ("
            + ", ".join(
                f"{n} {s:.3g}: halving changes the bound by {lin:.0%}"
                + (f", rounding {r:.1e} of the change" if r > MAX_ROUNDING_FRACTION else "")
                for n, s, lin, r in zip(names, h, linearity, rounding)
            )
            + ")"
        )
    raise BoundsError(
        f"no finite-difference step in the linear regime (tolerance {tolerance:.0%} on the "
        f"bound when the step is halved, rounding ≤ {MAX_ROUNDING_FRACTION:g}): " + "; ".join(tried)
    )


def pose_renderer(
    scene: Scene, rig: StereoRig, rotation_center_mm: float, cameras: Sequence[str] = ("left", "right")
) -> Render:
    """``p ↦ {camera: radiance}`` rendered where the simulator would: ``rig pose @ camera_in_rig``."""
    camera: PinholeCamera = rig.camera
    in_rig = {c: rig.camera_in_rig(c) for c in cameras}

    def render(displacement: np.ndarray) -> dict[str, np.ndarray]:
        rig_pose = displacement_to_pose(displacement, rotation_center_mm)
        return {c: scene.render(camera, rig_pose @ in_rig[c]) for c in cameras}

    return render


def pose_fisher_information(
    scene: Scene,
    rig: StereoRig,
    noise_std_grey: float,
    rotation_center_mm: float,
    steps: Sequence[float],
    tolerance: float,
    step_factors: Sequence[float] = DEFAULT_STEP_FACTORS,
) -> FisherInformation:
    """Information of one stereo capture's displacement at the reference (p = 0).

    ``steps`` (6,): mm for tx–tz, degrees for rx–rz. The check covers the left camera alone
    and the pair.
    """
    return fisher_information(
        pose_renderer(scene, rig, rotation_center_mm),
        np.zeros(6),
        steps,
        noise_std_grey,
        configurations=(("left",), ("left", "right")),
        tolerance=tolerance,
        step_factors=step_factors,
        names=AXES,
    )


def axis_dict(values: np.ndarray) -> dict[str, float]:
    """``{tx: …, …, rz: …}`` of a (6,) vector, 6 significant digits (stable bytes in JSON)."""
    return {a: float(f"{float(v):.6g}") for a, v in zip(AXES, values)}


# --------------------------------------------------------------------------- servo floor


def final_servo_gain(servo: ServoConfig) -> float:
    """The gain of a trial's last moves: ``settle_gain`` when the trial runs on after its rule
    fired (``run_to_max_moves`` with a stopping rule), else ``gain``.

    Without ``run_to_max_moves`` a trial ends when its rule fires, so every move it made was
    at ``gain``. With it, the floor assumes the rule fired (every trial of tables 2–3 does)
    and enough moves followed for the loop to settle at ``settle_gain``: the transient decays
    as ``(1 − g)^moves``. A ``harmonic`` schedule has no final gain (it falls every move).
    """
    if servo.run_to_max_moves and servo.stop_rule != "max_moves":
        if servo.settle_schedule != "constant":
            raise BoundsError(
                f"servo.settle_schedule {servo.settle_schedule!r}: the gain falls every move, "
                "so there is no steady-state floor (use 'constant')"
            )
        return float(servo.settle_gain)
    return float(servo.gain)


def twist_to_displacement_jacobian(rotation_center_mm: float) -> np.ndarray:
    """(6, 6) map from a small rig motion ``(τ mm, r rad)`` (rotation vector about the rig
    origin) to displacement coordinates ``(t mm, r deg)`` about the rotation centre C.

    ``T(p) = Trans(t) · Trans(C) · R · Trans(−C)`` has translation ``t + C − R·C ≈ t − r × C``,
    so ``t = τ + r × C``: at C = 550 mm a rotation error of 0.005° shows up as 0.048 mm in
    tx and ty.
    """
    c = np.array([0.0, 0.0, rotation_center_mm])
    cross_c = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])  # [C]×, so r × C = −[C]× r
    jac = np.eye(6)
    jac[:3, 3:] = -cross_c
    jac[3:, 3:] *= np.degrees(1.0)
    return jac


def servo_floor_covariance(
    repeatability_mm: float,
    repeatability_deg: float,
    rotation_center_mm: float,
    gain: float,
    estimate_covariance: np.ndarray | None = None,
) -> np.ndarray:
    """Steady-state covariance (6, 6) of the executed error in displacement coordinates (mm, deg).

    Each move lands at ``commanded ∘ ε``, ``ε`` a fresh rig-frame error (translation σ
    ``repeatability_mm`` a component, rotation vector σ ``repeatability_deg`` a component).
    The servo estimates the executed error ``e_k = c_k + ε_k`` (``c_k``: the commanded pose's
    error) as ``e_k + η_k`` and commands ``(1 − g)`` of it, so, to first order,

        c_{k+1} = (1 − g)·c_k − g·ε_k − g·η_k,      e_{k+1} = c_{k+1} + ε_{k+1},

    whose steady state is ``Σ_c = g·(Σ_ε + Σ_η)/(2 − g)`` and
    ``Σ_e = (2·Σ_ε + g·Σ_η)/(2 − g)``: twice the repeatability's variance at gain 1 (the last
    move's error plus the error of the move that set its target), 4/3 of it at gain 0.5.
    ``estimate_covariance`` (6, 6) is ``Σ_η`` in displacement coordinates (None: a perfect
    estimator, the floor).
    """
    if not 0.0 < gain < 2.0:
        raise BoundsError(f"servo gain {gain:g}: the loop settles only for 0 < gain < 2")
    sigma = np.array([repeatability_mm] * 3 + [np.radians(repeatability_deg)] * 3)
    jac = twist_to_displacement_jacobian(rotation_center_mm)
    repeatability = jac @ np.diag(sigma**2) @ jac.T
    estimate = np.zeros((6, 6)) if estimate_covariance is None else np.asarray(estimate_covariance, float)
    return (2.0 * repeatability + gain * estimate) / (2.0 - gain)


def servo_floor(
    repeatability_mm: float, repeatability_deg: float, rotation_center_mm: float, gain: float
) -> np.ndarray:
    """Per-axis std (6,) (mm, deg) of the final error a perfect estimator leaves at ``gain``."""
    return np.sqrt(np.diag(servo_floor_covariance(repeatability_mm, repeatability_deg, rotation_center_mm, gain)))
