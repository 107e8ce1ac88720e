from dataclasses import dataclass

import numpy as np
import pytest
from controllers_helpers import place, rig
from scipy.spatial.transform import Rotation

from pipeline.camera import PinholeCamera, SensorModel, StereoRig
from pipeline.controllers.photometric import PhotometricServo, image_gradient, luminance_interaction_matrix
from pipeline.errors import ControllerError
from pipeline.geometry import Pose, pose_to_displacement
from pipeline.robots import StereoFrame
from pipeline.robots.sim import SimRobot

PLANE_MM = 500.0  # a fronto-parallel textured plane at this depth in the reference frame


@dataclass(frozen=True)
class TexturedPlane:
    """A smooth albedo on the plane z = PLANE_MM, rendered by ray casting (a Scene for SimRobot)."""

    def albedo(self, x_mm: np.ndarray, y_mm: np.ndarray) -> np.ndarray:
        return (
            120.0
            + 45.0 * np.sin(2 * np.pi * x_mm / 70.0 + 0.4) * np.cos(2 * np.pi * y_mm / 55.0)
            + 30.0 * np.sin(2 * np.pi * (0.6 * x_mm - 0.8 * y_mm) / 90.0)
            + 25.0 * np.cos(2 * np.pi * (0.9 * x_mm + 0.44 * y_mm) / 40.0)
        )

    def render(self, camera: PinholeCamera, camera_pose: Pose) -> np.ndarray:
        v, u = np.mgrid[0 : camera.height_px, 0 : camera.width_px].astype(np.float64)
        rays = np.stack(
            [(u - camera.cx_px) / camera.fx_px, (v - camera.cy_px) / camera.fy_px, np.ones_like(u)], axis=-1
        ).reshape(-1, 3)
        d = camera_pose.rotation.apply(rays)
        o = camera_pose.translation_mm
        s = (PLANE_MM - o[2]) / d[:, 2]
        hit = o + s[:, None] * d
        return self.albedo(hit[:, 0], hit[:, 1]).reshape(camera.shape).astype(np.float32)

    def keypoints_mm(self):
        return None


def plane_robot(the_rig: StereoRig) -> SimRobot:
    return SimRobot(TexturedPlane(), the_rig, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0)


def depth_maps(the_rig: StereoRig) -> dict[str, np.ndarray]:
    return {c: np.full(the_rig.camera.shape, PLANE_MM) for c in ("left", "right")}


@pytest.fixture(scope="module")
def reference():
    the_rig = rig()
    return the_rig, plane_robot(the_rig).capture().images


@pytest.mark.parametrize(
    "d, mu",
    [
        ([0.0, 0.0, 4.0, 0.0, 0.0, 0.0], 0.01),
        ([0.0, 0.0, 0.0, 0.0, 0.0, 0.3], 0.01),
        # a sideways shift of a fronto-parallel plane is nearly a turn (the Tx/Ry, Ty/Rx ambiguity:
        # only the (1 + x²) factor of the rotation's flow tells them apart), so the damping of
        # μ = 0.01 shortens that step; ViSP's late μ = 1e-4 is close to Gauss–Newton
        ([1.0, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-4),
        ([0.0, -1.0, 0.0, 0.0, 0.0, 0.0], 1e-4),
    ],
)
def test_one_step_on_a_shifted_textured_plane(reference, d, mu):
    the_rig, images = reference
    robot = plane_robot(the_rig)
    d = np.asarray(d)
    robot.move_relative(Pose(Rotation.from_euler("xyz", d[3:], degrees=True), d[:3]))  # about the rig origin
    servo = PhotometricServo(images, the_rig, depth_maps(the_rig), mu=mu)
    m = servo.measure(robot.capture())
    assert m.image_error_name == "image_error_rms_grey" and m.image_error > 1.0
    command = servo.command(m)
    assert command.kind == "velocity"
    assert_about(command.vector, -d, rel=0.2)  # the screw of the move back (mm, deg)


def test_damping_shortens_the_ambiguous_step_but_keeps_its_direction(reference):
    the_rig, images = reference
    robot = plane_robot(the_rig)
    robot.move_relative(Pose.from_translation([1.0, 0.0, 0.0]))
    servo = PhotometricServo(images, the_rig, depth_maps(the_rig))  # μ = 0.01
    v = servo.command(servo.measure(robot.capture())).vector
    assert -1.0 < v[0] < -0.4, v  # mm: back towards the reference, but short
    # the rest of the image shift is taken up by a turn the same way: ẋ = -vx/Z - ωy
    shift = -v[0] / PLANE_MM - np.radians(v[4])
    assert shift == pytest.approx(1.0 / PLANE_MM, rel=0.1), v


def assert_about(v: np.ndarray, expected: np.ndarray, rel: float) -> None:
    """``v`` points the way of ``expected`` (cosine > 0.95) with its length within ``rel``."""
    scale = np.r_[np.ones(3), np.full(3, 10.0)]  # weigh 1 mm like 0.1°
    a, b = v * scale, expected * scale
    assert a @ b / (np.linalg.norm(a) * np.linalg.norm(b)) > 0.95, v
    assert np.linalg.norm(a) == pytest.approx(np.linalg.norm(b), rel=rel), v


def test_photometric_servo_converges_on_the_plane(reference):
    the_rig, images = reference
    robot = plane_robot(the_rig)
    place(robot, [3.0, -2.0, 5.0, 0.3, -0.2, 0.4])  # about a centre 750 mm ahead
    servo = PhotometricServo(images, the_rig, depth_maps(the_rig), cameras=("left", "right"), mu=1e-4)
    errors = []
    for _ in range(8):
        m = servo.measure(robot.capture())
        errors.append(m.image_error)
        robot.move_relative(servo.command(m).move(1.0, 750.0))
    final = pose_to_displacement(robot.true_pose, 750.0)
    assert errors[-1] < 0.01 * errors[0], errors
    assert np.abs(final[:3]).max() < 0.05 and np.abs(final[3:]).max() < 0.005, final


def test_stereo_stacking_equals_mono_at_zero_baseline():
    the_rig = rig(baseline_mm=0.0)
    robot = plane_robot(the_rig)
    images = robot.capture().images
    robot.move_relative(Pose.from_translation([0.8, -0.5, 2.0]))
    frame = robot.capture()
    mono = PhotometricServo(images, the_rig, depth_maps(the_rig), cameras=("left",))
    stereo = PhotometricServo(images, the_rig, depth_maps(the_rig), cameras=("left", "right"))
    np.testing.assert_allclose(
        stereo.command(stereo.measure(frame)).vector, mono.command(mono.measure(frame)).vector, rtol=1e-9, atol=1e-12
    )


def test_gradient_is_visps_derivative_filter():
    ramp = np.add.outer(3.0 * np.arange(20), 2.0 * np.arange(30))  # I = 2 u + 3 v
    gu, gv = image_gradient(ramp)
    np.testing.assert_allclose(gu[3:-3, 3:-3], 2.0)
    np.testing.assert_allclose(gv[3:-3, 3:-3], 3.0)
    img = np.random.default_rng(0).uniform(0, 255, (12, 12))
    r, c = 6, 5
    visp = (
        2047 * (img[r, c + 1] - img[r, c - 1])
        + 913 * (img[r, c + 2] - img[r, c - 2])
        + 112 * (img[r, c + 3] - img[r, c - 3])
    ) / 8418
    assert image_gradient(img)[0][r, c] == pytest.approx(visp)


def test_mu_damps_the_step(reference):
    the_rig, images = reference
    robot = plane_robot(the_rig)
    robot.move_relative(Pose.from_translation([1.0, 0.0, 0.0]))
    frame = robot.capture()
    steps = [
        np.linalg.norm(s.command(s.measure(frame)).vector[:3])
        for s in (PhotometricServo(images, the_rig, depth_maps(the_rig), mu=mu) for mu in (0.0, 0.01, 1.0))
    ]
    assert steps[0] > steps[1] > steps[2] > 0  # μ → ∞ shrinks towards a small gradient step


def test_bad_inputs_are_clear_errors(reference):
    the_rig, images = reference
    depths = depth_maps(the_rig)
    with pytest.raises(ControllerError, match="depth map has shape"):
        PhotometricServo(images, the_rig, {"left": depths["left"][:, :50]})
    with pytest.raises(ControllerError, match="no depth map for camera 'right'"):
        PhotometricServo(images, the_rig, {"left": depths["left"]}, cameras=("left", "right"))
    bad = depths["left"].copy()
    bad[40, 40] = np.nan
    with pytest.raises(ControllerError, match="NaN or non-positive"):
        PhotometricServo(images, the_rig, {"left": bad})
    with pytest.raises(ControllerError, match="border_px"):
        PhotometricServo(images, the_rig, depths, border_px=1)
    with pytest.raises(ControllerError, match="mu"):
        PhotometricServo(images, the_rig, depths, mu=-1.0)
    with pytest.raises(ControllerError, match="textured"):
        PhotometricServo({"left": np.full_like(images["left"], 100)}, the_rig, depths)
    servo = PhotometricServo(images, the_rig, depths)
    with pytest.raises(ControllerError, match="shape"):
        servo.measure(StereoFrame(images={"left": images["left"][1:]}, stamp_ns=0))
    stereo = PhotometricServo(images, the_rig, depths, cameras=("left", "right"))
    with pytest.raises(ControllerError, match="pixels"):
        stereo.command(servo.measure(StereoFrame(images=images, stamp_ns=0)))


def test_pixels_at_infinity_see_only_rotations(reference):
    the_rig, images = reference
    gu, gv = image_gradient(images["left"])
    x = np.linspace(-0.3, 0.3, gu.size)
    l_far = luminance_interaction_matrix(gu.ravel(), gv.ravel(), x, -x, np.zeros(gu.size), 150.0, 150.0)
    assert np.all(l_far[:, :3] == 0.0) and np.abs(l_far[:, 3:]).max() > 0
    # a reference wholly at infinity cannot fix the translation: a clear error, not a guess
    with pytest.raises(ControllerError, match="do not constrain all six axes"):
        PhotometricServo(images, the_rig, {"left": np.full(the_rig.camera.shape, np.inf)})


# μ: the cylinder head's Tx/Ry valley converges within 30 moves only near Gauss–Newton (1e-4, ViSP's late μ)
@pytest.mark.parametrize("scene_name, mu, tolerance", [("cylinder_head", 1e-4, 0.01), ("valve", 0.01, 0.2)])
def test_photometric_servo_with_the_scenes_depth_converges_on_the_relief(scene_name, mu, tolerance):
    """Built from a scene's own depth map (as ``fit`` builds it), the law brings a noise-free
    robot back from a few mm and degrees on the real renderers; with the depth of the deck or
    table plane instead of the relief's, it stalls 10 × farther away."""
    from pipeline.camera import CameraConfig
    from pipeline.scenes.cylinder_head import CylinderHead, CylinderHeadScene
    from pipeline.scenes.valve import Valve, ValveScene
    from pipeline.servo.loop import place_robot

    scene = (
        CylinderHead.from_config(CylinderHeadScene(kind="cylinder_head"))
        if scene_name == "cylinder_head"
        else Valve.from_config(ValveScene(kind="valve"))
    )
    the_rig = StereoRig.from_config(CameraConfig())
    images = SimRobot(scene, the_rig, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0).capture().images
    cams = ("left", "right")
    depth = {c: scene.depth_mm(the_rig.camera, the_rig.camera_in_rig(c)) for c in cams}
    finals = {}
    for name, z in (("scene", depth), ("plane", {c: np.full(the_rig.camera.shape, 550.0) for c in cams})):
        servo = PhotometricServo(images, the_rig, z, cameras=cams, mu=mu)
        robot = SimRobot(scene, the_rig, SensorModel(0.0, 0.0, 0.0), 0.0, 0.0, seed=0)
        place_robot(robot, np.array([3.0, -2.0, 2.0, 1.0, -1.0, 1.0]), 550.0)
        for _ in range(30):
            robot.move_relative(servo.command(servo.measure(robot.capture())).move(1.0, 550.0))
        finals[name] = np.abs(pose_to_displacement(robot.true_pose, 550.0)).max()  # mm or deg, worst axis
    assert finals["scene"] < tolerance, finals
    assert finals["plane"] > 10 * finals["scene"], finals


def test_the_residual_at_the_reference_is_the_sensors_and_a_far_settle_is_stalled(reference):
    """The stored residual percentile is what read noise leaves at the reference; a trial that
    settles with a residual several times it is ``stalled``, not converged."""
    from pipeline.controllers.photometric import reference_residual_q99
    from pipeline.servo import outcome
    from pipeline.servo.settings import ServoConfig

    the_rig, images = reference
    sigma = 2.0
    q99 = reference_residual_q99(TexturedPlane(), the_rig, images, ["left"], 10, 550.0, SensorModel(sigma, 0.0, 0.0))
    # the noise-free reference against noisy captures: σ and the quantisation's 1/12 grey²
    assert np.sqrt(sigma**2 + 1 / 12) * 0.98 < q99 < np.sqrt(sigma**2 + 1 / 12) * 1.1
    # a global lighting gain and offset leave it alone: the law's residual is judged without them
    lit = reference_residual_q99(TexturedPlane(), the_rig, images, ["left"], 10, 550.0, SensorModel(sigma, 0.05, 5.0))
    assert lit == pytest.approx(q99, rel=0.1)  # but for the brightest captures' clipped pixels
    servo = PhotometricServo(images, the_rig, depth_maps(the_rig))
    servo.reference_residual_q99 = q99
    robot = plane_robot(the_rig)
    place(robot, [2.0, -1.5, 3.0, 0.4, -0.3, 0.5])  # a few mm and tenths of a degree away
    far = servo.measure(robot.capture())
    assert servo.residual_q99(far) > 3.0
    noisy = SimRobot(TexturedPlane(), the_rig, SensorModel(sigma, 0.05, 5.0), 0.0, 0.0, seed=3)
    near = servo.measure(noisy.capture())  # at the reference, under other lighting
    assert servo.residual_q99(near) < 1.2
    # an image with nothing in view is no reference (a free lighting gain would fit it exactly)
    raw = PhotometricServo(images, the_rig, depth_maps(the_rig), feature="raw")
    raw.reference_residual_q99 = q99
    flat = StereoFrame(images={"left": np.full_like(images["left"], 200)}, stamp_ns=0)
    assert raw.residual_q99(raw.measure(flat)) > 3.0
    cfg = ServoConfig()
    assert outcome.settled_outcome(cfg, None, "r", None, servo.residual_q99(far))[0] == outcome.STALLED
    assert outcome.settled_outcome(cfg, None, "r", None, servo.residual_q99(near))[0] == outcome.CONVERGED
    assert (
        outcome.settled_outcome(ServoConfig(max_residual_q99=None), None, "r", None, servo.residual_q99(far))[0]
        == outcome.CONVERGED
    )


def test_the_normalised_features_interaction_matrix_is_its_derivative():
    """On an image that moves linearly with the screw, ``I(v) = I* + L_I v``, the zero-mean
    unit-std feature moves as ``L_f v`` to first order (central differences)."""
    from pipeline.controllers.photometric import normalised_grey, normalised_interaction_matrix

    rng = np.random.default_rng(1)
    grey = rng.uniform(20.0, 230.0, 500)
    l_raw = rng.normal(0.0, 50.0, (500, 6)) + rng.normal(0.0, 30.0, 6)  # a common part: the mean moves too
    f_ref, std_ref = normalised_grey(grey, "test")
    l_f = normalised_interaction_matrix(l_raw, f_ref, std_ref)
    for k in range(6):
        v = np.zeros(6)
        v[k] = 1e-4
        plus = normalised_grey(grey + l_raw @ v, "test")[0]
        minus = normalised_grey(grey - l_raw @ v, "test")[0]
        np.testing.assert_allclose((plus - minus) / 2e-4, l_f[:, k], rtol=1e-5, atol=1e-7)
    # the raw matrix over σ* misses the mean's and the std's motion
    assert np.abs(l_raw / std_ref - l_f).max() > 0.1 * np.abs(l_f).max()


def test_the_normalised_law_ignores_a_captures_lighting_and_the_raw_one_does_not(reference):
    the_rig, images = reference
    robot = plane_robot(the_rig)
    robot.move_relative(Pose.from_translation([0.6, -0.4, 2.0]))
    frame = robot.capture()
    lit = StereoFrame(
        images={
            c: np.clip(np.rint(1.1 * img.astype(np.float64) + 6.0), 0, 255).astype(np.uint8)
            for c, img in frame.images.items()
        },
        stamp_ns=frame.stamp_ns,
    )
    for feature, same in (("normalised", True), ("raw", False)):
        servo = PhotometricServo(images, the_rig, depth_maps(the_rig), feature=feature, mu=1e-4)
        a, b = (servo.command(servo.measure(f)).vector for f in (frame, lit))
        assert np.allclose(a, b, rtol=0.05, atol=0.02) == same, (feature, a, b)
    # and the cost is the feature error's mean square, what the cost_change rule watches
    m = servo.measure(frame)
    assert m.cost == pytest.approx(float(np.mean(m.feature_error**2)))


def test_uniform_pixel_weights_are_the_precomputed_law_and_weights_change_it(reference):
    """The weighting is its own part: uniform weights give the law computed once; weights
    (an M-estimator's, issue 29) enter through ``pixel_weights``."""
    from pipeline.controllers.photometric import damped_gauss_newton_gain

    the_rig, images = reference
    robot = plane_robot(the_rig)
    robot.move_relative(Pose.from_translation([0.5, 0.0, 1.0]))
    servo = PhotometricServo(images, the_rig, depth_maps(the_rig))
    m = servo.measure(robot.capture())
    uniform = damped_gauss_newton_gain(servo.interaction_matrix, servo.mu, np.ones(m.feature_error.size))
    np.testing.assert_allclose(uniform @ m.feature_error, servo._gain_matrix @ m.feature_error, rtol=1e-9)
    w = np.ones(m.feature_error.size)
    w[: w.size // 2] = 0.0  # the left half of the image left out
    servo.pixel_weights = lambda measurement: w  # type: ignore[method-assign]
    assert not np.allclose(
        servo.command(m).vector, PhotometricServo(images, the_rig, depth_maps(the_rig)).command(m).vector
    )
