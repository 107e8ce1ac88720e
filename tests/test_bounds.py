"""The Cramér–Rao bound against closed forms, its finite-difference check, and the servo floor
against a Monte-Carlo run of the simulated robot with an oracle estimator."""

import copy
import json
import os

import numpy as np
import pytest
from conftest import tiny_params_dict
from scipy import stats
from scipy.spatial.transform import Rotation
from typer.testing import CliRunner

from pipeline.bounds import (
    crlb_std,
    final_servo_gain,
    fisher_information,
    pixel_noise_variance,
    pose_fisher_information,
    servo_floor,
    servo_floor_covariance,
    twist_to_displacement_jacobian,
)
from pipeline.camera import SensorModel, StereoRig
from pipeline.config import parse_params
from pipeline.controllers.interface import Command, Measurement
from pipeline.errors import BoundsError
from pipeline.geometry import AXES, Pose, pose_to_displacement
from pipeline.render import draw_disc
from pipeline.robots.sim import SimRobot
from pipeline.scenes import build_scene
from pipeline.servo.loop import place_robot, run_trial
from pipeline.servo.settings import ServoConfig

NOISE_STD_GREY = 2.0
BACKGROUND_GREY, DOT_GREY = 30.0, 220.0
SHAPE = (32, 32)


# --------------------------------------------------------------------------- sensor noise


def _quantised_gaussian_information(mean: float, sigma: float) -> float:
    """Exact Fisher information about ``mean`` of ``rint(mean + N(0, σ²))``."""
    k = np.arange(np.floor(mean - 12 * sigma), np.ceil(mean + 12 * sigma) + 1)
    lo, hi = (k - 0.5 - mean) / sigma, (k + 0.5 - mean) / sigma
    p = stats.norm.cdf(hi) - stats.norm.cdf(lo)
    dp = (stats.norm.pdf(lo) - stats.norm.pdf(hi)) / sigma
    keep = p > 0
    return float(np.sum(dp[keep] ** 2 / p[keep]))


def test_read_noise_plus_a_twelfth_is_the_information_of_the_quantised_pixel():
    """Averaged over where the mean falls between grey levels, the 8-bit pixel's exact
    information is 1/(σ² + 1/12) at σ = 1, 2 (σ² alone is 2 % off at σ = 2)."""
    for sigma in (1.0, 2.0):
        exact = np.mean([_quantised_gaussian_information(m, sigma) for m in np.linspace(0, 1, 32, endpoint=False)])
        assert exact * pixel_noise_variance(sigma) == pytest.approx(1.0, abs=1e-4)
    assert 1.015 / pixel_noise_variance(NOISE_STD_GREY) < 1.0 / NOISE_STD_GREY**2


# --------------------------------------------------------------------------- a single dot


def _dot_image(center_px, radius_px) -> np.ndarray:
    img = np.full(SHAPE, BACKGROUND_GREY, np.float32)
    draw_disc(img, (float(center_px[0]), float(center_px[1])), radius_px, DOT_GREY)
    return img


def _dot_du(center_px, radius_px) -> tuple[np.ndarray, float]:
    """∂μ/∂u of draw_disc's coverage ``clip(r + ½ − d, 0, 1)``: (value − background) · (u − cu)/d
    on the rim, where the coverage is strictly between 0 and 1; and the distance of the
    nearest pixel from a kink of the profile (where the derivative is not defined)."""
    v, u = np.mgrid[0 : SHAPE[0], 0 : SHAPE[1]].astype(float)
    du, dv = u - center_px[0], v - center_px[1]
    d = np.hypot(du, dv)
    ramp = radius_px + 0.5 - d
    rim = (ramp > 0) & (ramp < 1)
    deriv = np.where(rim, (DOT_GREY - BACKGROUND_GREY) * du / np.where(d > 0, d, 1.0), 0.0)
    return deriv, float(min(np.abs(ramp).min(), np.abs(ramp - 1).min()))


def _dot_information(center_px, radius_px, step_px, tolerance=0.01, step_factors=(1.0,)):
    return fisher_information(
        lambda theta: {"image": _dot_image((center_px[0] + theta[0], center_px[1]), radius_px)},
        np.zeros(1),
        [step_px],
        NOISE_STD_GREY,
        configurations=[("image",)],
        tolerance=tolerance,
        step_factors=step_factors,
        names=["u"],
    )


@pytest.mark.parametrize("center_px, radius_px", [((15.98, 16.49), 3.3), ((1.28, 16.98), 4.1)])
def test_dot_centroid_bound_is_the_closed_form(center_px, radius_px):
    """Without nuisance: σ²/Σ(∂μ/∂u)²; with the gain and offset: the Schur complement of the
    analytic (u, gain, offset) information. The second dot is cut by the image border, so
    its derivative is not orthogonal to the image and the offset, and the nuisance costs
    information (3 %)."""
    du, kink_px = _dot_du(center_px, radius_px)
    assert kink_px > 0.05  # no pixel within the step of a kink: the quotient is exact to O(h²)
    variance = NOISE_STD_GREY**2 + 1.0 / 12.0
    known_lighting = np.sqrt(variance / np.sum(du**2))
    mu = _dot_image(center_px, radius_px).astype(float)
    g = np.stack([du.ravel(), mu.ravel(), np.ones(mu.size)])
    j = g @ g.T / variance
    unknown_lighting = np.sqrt(1.0 / (j[0, 0] - j[0, 1:] @ np.linalg.solve(j[1:, 1:], j[1:, 0])))

    info = _dot_information(center_px, radius_px, step_px=0.01)
    assert info.std(["image"], nuisance=False)[0] == pytest.approx(known_lighting, rel=1e-3)
    assert info.std(["image"])[0] == pytest.approx(unknown_lighting, rel=1e-3)
    clipped = center_px[0] < radius_px
    assert (unknown_lighting / known_lighting - 1 > 0.02) == clipped


def test_saturated_pixels_carry_no_information():
    """A dot at 255 on a background at 0: only the rim pixels strictly between count."""

    def render(theta):
        img = np.zeros(SHAPE, np.float32)
        draw_disc(img, (15.98 + theta[0], 16.49), 3.3, 255.0)
        return {"image": img}

    info = fisher_information(render, np.zeros(1), [0.01], NOISE_STD_GREY, [("image",)], 0.01, (1.0,))
    img = render([0.0])["image"]
    assert info.saturated_pixels["image"] == int(np.sum((img <= 0) | (img >= 255)))
    assert 0 < info.saturated_pixels["image"] < img.size
    # the offset's information counts the unclipped pixels only
    assert info.per_camera["image"][2, 2] == pytest.approx(np.sum((img > 0) & (img < 255)) / pixel_noise_variance(2.0))


# --------------------------------------------------------------------------- the step check


def test_a_step_beyond_the_linear_regime_fails_with_the_figures():
    """2 px moves the dot's 1-px rim past whole pixels: halving the step changes the bound."""
    with pytest.raises(
        BoundsError,
        match=r"no finite-difference step in the linear regime.*u 2: halving "
        r"changes the bound by \d+%",
    ):
        _dot_information((15.98, 16.49), 3.3, step_px=2.0, tolerance=0.05)


def test_a_step_below_float32_rounding_fails():
    with pytest.raises(BoundsError, match="rounding"):
        _dot_information((15.98, 16.49), 3.3, step_px=1e-5, tolerance=0.05)


def test_the_step_is_shrunk_until_it_is_linear():
    """Steps of 0.8 and 0.4 px are rejected (halving them changes the bound by 14 % and 6 %),
    0.2 px is accepted, and its bound is the closed form's to within the check's tolerance."""
    du, _ = _dot_du((15.98, 16.49), 3.3)
    info = _dot_information((15.98, 16.49), 3.3, step_px=0.8, tolerance=0.01, step_factors=(1.0, 0.5, 0.25))
    assert info.steps[0] == pytest.approx(0.2)
    assert info.linearity[0] <= 0.01
    closed_form = np.sqrt(pixel_noise_variance(2.0) / np.sum(du**2))
    assert info.std(["image"], nuisance=False)[0] == pytest.approx(closed_form, rel=0.01)


def test_pose_bound_check_names_the_axis(params):
    scene = build_scene(params.scene("points4"))
    rig = StereoRig.from_config(params.camera)
    ok = pose_fisher_information(scene, rig, 2.0, 750.0, [0.1] * 6, tolerance=0.05, step_factors=(1.0,))
    assert np.all(ok.linearity <= 0.05) and np.all(ok.rounding <= 1e-3)
    with pytest.raises(BoundsError, match=r"tx 40: halving changes the bound by"):
        pose_fisher_information(scene, rig, 2.0, 750.0, [40.0] + [0.1] * 5, tolerance=0.05, step_factors=(1.0,))


def test_stereo_information_is_the_sum_and_tightens_the_bound(params):
    scene = build_scene(params.scene("points4"))
    info = pose_fisher_information(scene, StereoRig.from_config(params.camera), 2.0, 750.0, [0.1] * 6, 0.05)
    both = info.of(["left", "right"])
    np.testing.assert_allclose(both, info.per_camera["left"] + info.per_camera["right"])
    assert np.all(crlb_std(both, 6) < info.std(["left"]))
    assert np.all(info.std(["left"]) >= info.std(["left"], nuisance=False) * (1 - 1e-12))


# --------------------------------------------------------------------------- servo floor


def test_rotation_error_maps_to_translation_about_the_centre():
    """The closed form's Jacobian against numerical differentiation of pose_to_displacement."""
    center_mm, h = 550.0, 1e-6
    numeric = np.zeros((6, 6))
    for i in range(6):
        xi = np.zeros(6)
        xi[i] = h
        plus = pose_to_displacement(Pose(Rotation.from_rotvec(xi[3:]), xi[:3]), center_mm)
        minus = pose_to_displacement(Pose(Rotation.from_rotvec(-xi[3:]), -xi[:3]), center_mm)
        numeric[:, i] = (plus - minus) / (2 * h)
    np.testing.assert_allclose(twist_to_displacement_jacobian(center_mm), numeric, rtol=1e-6, atol=1e-6)


def test_final_gain_follows_the_schedule():
    assert final_servo_gain(ServoConfig(gain=0.8)) == 0.8
    assert final_servo_gain(ServoConfig(gain=0.8, run_to_max_moves=True, settle_gain=0.5)) == 0.5
    assert final_servo_gain(ServoConfig(gain=0.8, run_to_max_moves=True, settle_gain=0.5, stop_rule="max_moves")) == 0.8
    with pytest.raises(BoundsError, match="settle_schedule 'harmonic'"):
        final_servo_gain(ServoConfig(run_to_max_moves=True, settle_gain=0.5, settle_schedule="harmonic"))


class OraclePositioner:
    """The servo's estimator replaced by the simulator's executed pose (plus optional noise)."""

    stage = "coarse"
    image_error_name = "image_error_px"

    def __init__(self, robot: SimRobot, center_mm: float, noise_std=None, seed: int = 0):
        self.robot, self.center_mm = robot, center_mm
        self.noise_std = None if noise_std is None else np.asarray(noise_std, float)
        self.rng = np.random.default_rng(seed)

    def measure(self, frame) -> Measurement:
        truth = pose_to_displacement(self.robot.true_pose, self.center_mm)
        return Measurement(feature_error=truth, image_error=0.0, image_error_unit="px", mean_offset=float(truth.mean()))

    def command(self, measurement: Measurement) -> Command:
        noise = 0.0 if self.noise_std is None else self.rng.standard_normal(6) * self.noise_std
        return Command("displacement", measurement.feature_error + noise)

    def input_distance_q99(self, measurement: Measurement) -> None:
        return None

    def spread_q99(self, command: Command) -> None:
        return None

    def residual_q99(self, measurement: Measurement) -> None:
        return None


def _oracle_final_errors(
    params, servo: ServoConfig, center_mm: float, trials: int, seed: int, noise_std=None
) -> np.ndarray:
    robot = SimRobot(
        build_scene(params.scene("points4")),
        StereoRig.from_config(params.camera),
        SensorModel.from_config(params.sensor),
        params.robot.repeatability_mm,
        params.robot.repeatability_deg,
        seed=seed,
    )
    oracle = OraclePositioner(robot, center_mm, noise_std, seed=seed + 1)
    starts = np.random.default_rng(seed + 2).uniform(-1, 1, (trials, 6)) * [5, 5, 5, 1, 1, 1]
    finals = []
    for start in starts:
        place_robot(robot, start, center_mm)
        result = run_trial(robot, oracle, servo, center_mm)
        assert result.status in ("converged", "max_moves"), result.reason
        finals.append(result.final_error)
    return np.array(finals)


def _variance_consistent(samples: np.ndarray, variance: float, alpha: float = 1e-4) -> bool:
    """Sample variance consistent with ``variance`` (χ² two-sided, level ``alpha``)."""
    n = len(samples)
    ratio = np.var(samples, ddof=1) / variance
    return stats.chi2.ppf(alpha / 2, n - 1) / (n - 1) <= ratio <= stats.chi2.ppf(1 - alpha / 2, n - 1) / (n - 1)


def _check_floor(errors: np.ndarray, covariance: np.ndarray) -> None:
    n = len(errors)
    for i, axis in enumerate(AXES):
        var = covariance[i, i]
        assert abs(errors[:, i].mean()) < 4.5 * np.sqrt(var / n), (axis, errors[:, i].mean())
        assert _variance_consistent(errors[:, i], var), (axis, errors[:, i].std(), np.sqrt(var))


@pytest.mark.slow  # a few thousand servo moves
def test_servo_floor_matches_the_oracle_servo_at_the_settle_gain(params):
    """table3's schedule: gain 1 until the rule fires, then 0.5 to move 10; centre at 550 mm."""
    servo = ServoConfig(
        gain=1.0, max_moves=10, stall_moves=1, run_to_max_moves=True, settle_gain=0.5, max_input_distance_q99=None
    )
    errors = _oracle_final_errors(params, servo, 550.0, trials=600, seed=21)
    r = params.robot
    gain = final_servo_gain(servo)
    covariance = servo_floor_covariance(r.repeatability_mm, r.repeatability_deg, 550.0, gain)
    _check_floor(errors, covariance)
    np.testing.assert_allclose(
        np.sqrt(np.diag(covariance)), servo_floor(r.repeatability_mm, r.repeatability_deg, 550.0, gain)
    )
    # the Monte Carlo tells the settle gain's 2σ²/(2 − g) from gain 1's 2σ²: pooled over the
    # uncorrelated axes tz, rx, ry, rz (in units of the prediction) it rejects the latter
    at_gain_one = servo_floor_covariance(r.repeatability_mm, r.repeatability_deg, 550.0, 1.0)
    pooled = np.concatenate([errors[:, i] / np.sqrt(at_gain_one[i, i]) for i in (2, 3, 4, 5)])
    assert not _variance_consistent(pooled, 1.0)
    assert _variance_consistent(pooled, (2 / 1.5) / 2)


@pytest.mark.slow  # a few thousand servo moves
def test_servo_floor_matches_the_oracle_servo_at_gain_one(params):
    """table1's gain 1 with the centre at 750 mm: the rotation error dominates tx and ty."""
    servo = ServoConfig(gain=1.0, max_moves=6, stop_rule="max_moves", max_input_distance_q99=None)
    errors = _oracle_final_errors(params, servo, 750.0, trials=400, seed=31)
    r = params.robot
    covariance = servo_floor_covariance(r.repeatability_mm, r.repeatability_deg, 750.0, 1.0)
    _check_floor(errors, covariance)
    assert not _variance_consistent(errors[:, 0], 2 * r.repeatability_mm**2)  # without r × C


@pytest.mark.slow  # a few thousand servo moves
def test_servo_floor_with_a_noisy_estimator(params):
    """Gain 0.6 throughout and an estimator with its own noise: Σ = (2Σ_ε + g·Σ_η)/(2 − g)."""
    servo = ServoConfig(gain=0.6, max_moves=10, stop_rule="max_moves", max_input_distance_q99=None)
    noise_std = np.array([0.05, 0.08, 0.1, 0.01, 0.02, 0.015])
    errors = _oracle_final_errors(params, servo, 550.0, trials=400, seed=41, noise_std=noise_std)
    r = params.robot
    _check_floor(
        errors,
        servo_floor_covariance(
            r.repeatability_mm, r.repeatability_deg, 550.0, 0.6, estimate_covariance=np.diag(noise_std**2)
        ),
    )


# --------------------------------------------------------------------------- the stage


@pytest.fixture
def in_tmp(tmp_path):
    cwd = os.getcwd()
    os.chdir(tmp_path)
    yield tmp_path
    os.chdir(cwd)


def test_stage_writes_the_bounds_json(in_tmp):
    from pipeline.stages.bounds import bounds

    params = parse_params(tiny_params_dict())
    result = bounds(params, "points4")
    path = in_tmp / "data/metrics/bounds/points4.json"
    first = path.read_bytes()
    assert json.loads(first) == result
    assert set(result) == {"crlb", "servo_floor", "check"}
    assert set(result["crlb"]) == {"left", "left+right"}
    for figures in (result["crlb"]["left"], result["crlb"]["left+right"], result["servo_floor"]):
        assert list(figures) == list(AXES) and all(v > 0 and np.isfinite(v) for v in figures.values())
    assert all(result["crlb"]["left+right"][a] < result["crlb"]["left"][a] for a in AXES)
    r = params.robot
    floor = servo_floor(r.repeatability_mm, r.repeatability_deg, 750.0, 1.0)  # table1: gain 1
    assert list(result["servo_floor"].values()) == pytest.approx(floor, rel=1e-5)
    assert result["check"]["servo_gain"] == 1.0 and result["check"]["rotation_center_mm"] == 750.0
    assert max(result["check"]["linearity"].values()) <= result["check"]["linearity_tolerance"]
    bounds(params, "points4")
    assert path.read_bytes() == first  # same params, same bytes


def test_stage_errors_name_the_entry(in_tmp):
    from pipeline.cli import app

    d = tiny_params_dict()
    steps = {a: 30.0 if a.startswith("t") else 10.0 for a in AXES}  # mm, deg: dots move by pixels
    d["bounds"]["points4"].update(linearity_tolerance=0.01, steps=steps)
    (in_tmp / "params.yaml").write_text(json.dumps(d))
    out = CliRunner().invoke(app, ["bounds", "points4"])
    assert out.exit_code == 2, out.output
    assert "bounds.points4 (scene 'points4'): no finite-difference step" in out.output
    assert "Traceback" not in out.output and not (in_tmp / "data/metrics/bounds/points4.json").exists()
    d = copy.deepcopy(tiny_params_dict())
    d["experiments"]["table1"]["servo"].update(run_to_max_moves=True, settle_schedule="harmonic")
    (in_tmp / "params.yaml").write_text(json.dumps(d))
    out = CliRunner().invoke(app, ["bounds", "points4"])
    assert out.exit_code == 2 and "bounds.points4: experiments.table1.servo.settle_schedule" in out.output
    out = CliRunner().invoke(app, ["bounds", "nope"])
    assert out.exit_code == 2 and "no bounds.nope" in out.output
