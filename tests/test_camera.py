import numpy as np
import pytest

from pipeline.camera import CameraConfig, PinholeCamera, SensorModel, StereoRig


def test_projection_against_hand_computed_values():
    cam = PinholeCamera.from_config(CameraConfig(width_px=128, height_px=128, focal_length_px=150.0))
    assert (cam.cx_px, cam.cy_px) == (63.5, 63.5)
    uv = cam.project([[0, 0, 750], [50, -50, 750], [100, 25, 500]])
    # u = 150 * x / z + 63.5, v = 150 * y / z + 63.5
    np.testing.assert_allclose(uv, [[63.5, 63.5], [73.5, 53.5], [93.5, 71.0]])


def test_points_behind_the_camera_do_not_project():
    cam = PinholeCamera.from_config(CameraConfig())
    assert np.isnan(cam.project([[0, 0, -10]])).all()


def test_stereo_rig_sees_disparity():
    rig = StereoRig.from_config(CameraConfig(stereo_baseline_mm=100.0, focal_length_px=150.0))
    point = np.array([[0.0, 0.0, 750.0]])
    u = {c: rig.camera.project(rig.camera_in_rig(c).inverse().apply(point))[0, 0] for c in ("left", "right")}
    # disparity f·B/Z = 150 · 100 / 750 = 20 px; the left camera sees the point to its right.
    assert u["left"] - u["right"] == pytest.approx(20.0)
    assert u["left"] == pytest.approx(63.5 + 10.0)


def test_sensor_model_quantises_and_clips():
    sensor = SensorModel(noise_std_grey=0.0, gain_std=0.0, offset_std_grey=0.0)
    rng = np.random.default_rng(0)
    img = sensor.expose(np.array([[-5.0, 10.4, 10.6, 300.0]]), (1.0, 0.0), rng)
    assert img.dtype == np.uint8
    assert img.tolist() == [[0, 10, 11, 255]]


def test_sensor_noise_has_the_configured_spread():
    sensor = SensorModel(noise_std_grey=3.0, gain_std=0.0, offset_std_grey=0.0)
    img = sensor.expose(np.full((256, 256), 100.0), (1.0, 0.0), np.random.default_rng(0))
    assert img.astype(float).std() == pytest.approx(3.0, rel=0.05)
