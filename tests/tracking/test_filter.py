"""The constant-velocity Kalman filter on synthetic targets: it converges, and it is consistent."""

from __future__ import annotations

import numpy as np

from pipeline.tracking.filter import ConstantVelocityFilter, FilterConfig

DT = 0.04


def test_a_noisy_constant_velocity_target_is_tracked_to_its_speed():
    cfg = FilterConfig(
        process_noise_mm_s2=1.0, process_noise_deg_s2=0.1, measurement_noise_mm=1.0, measurement_noise_deg=0.3
    )
    rng = np.random.default_rng(0)
    velocity = np.array([20.0, -15.0, 5.0, 1.0, -2.0, 0.5])  # mm/s, deg/s
    start = np.array([3.0, -1.0, 2.0, 0.4, 0.2, -0.3])
    noise = np.array([1.0, 1.0, 1.0, 0.3, 0.3, 0.3])
    kf = ConstantVelocityFilter(cfg)
    for k in range(250):  # 10 s
        z = start + velocity * k * DT + rng.standard_normal(6) * noise
        if k == 0:
            kf.start(z)
        else:
            kf.predict(DT)
            kf.update(z)
    position, rate = kf.ahead(0.0)
    truth = start + velocity * 249 * DT
    std = np.sqrt(kf.p[:, 1, 1])
    assert np.all(np.abs(rate - velocity) < 4 * std), (rate, velocity, std)
    assert np.all(np.abs(rate - velocity) < 0.1 * np.abs(velocity) + 0.3)  # the speed within 10 %
    assert np.all(np.abs(position - truth) < 0.6 * noise)  # better than one measurement
    ahead, _ = kf.ahead(2 * DT)  # the prediction the law takes over the latency
    assert np.all(np.abs(ahead - (truth + 2 * DT * velocity)) < 0.7 * noise)


def test_the_filter_is_consistent_with_the_target_it_models():
    """Targets drawn from the filter's own model (white-noise acceleration of density σ_Q²,
    measurement noise σ_R): the normalised estimation error squared averages the state's size, 2
    an axis (Bar-Shalom et al. §5.4) — the covariance the filter reports is the error it makes."""
    cfg = FilterConfig(
        process_noise_mm_s2=5.0,
        process_noise_deg_s2=0.5,
        measurement_noise_mm=0.8,
        measurement_noise_deg=0.2,
        initial_speed_mm_s=30.0,
        initial_speed_deg_s=3.0,
    )
    q = np.array([5.0] * 3 + [0.5] * 3) ** 2
    r = np.array([0.8] * 3 + [0.2] * 3)
    v0 = np.array([30.0] * 3 + [3.0] * 3)
    f = np.array([[1.0, DT], [0.0, 1.0]])
    qm = np.array([[DT**3 / 3, DT**2 / 2], [DT**2 / 2, DT]])
    rng = np.random.default_rng(1)
    nees = []
    for _ in range(300):
        x = np.stack([np.zeros(6), rng.standard_normal(6) * v0], axis=1)  # the prior's velocity
        kf = ConstantVelocityFilter(cfg)
        for k in range(60):
            if k:
                w = np.stack([rng.multivariate_normal(np.zeros(2), qi * qm) for qi in q])
                x = x @ f.T + w
            z = x[:, 0] + rng.standard_normal(6) * r
            if k == 0:
                kf.start(z)
            else:
                kf.predict(DT)
                kf.update(z)
        e = x - kf.x
        nees.append(sum(float(e[i] @ np.linalg.solve(kf.p[i], e[i])) for i in range(6)) / 6)
    assert 1.8 < np.mean(nees) < 2.2, np.mean(nees)


def test_the_covariance_stays_symmetric_and_positive():
    kf = ConstantVelocityFilter(FilterConfig())
    kf.start(np.zeros(6))
    for _ in range(1000):
        kf.predict(DT)
        kf.update(np.zeros(6))
    assert np.allclose(kf.p, kf.p.transpose(0, 2, 1))
    assert np.all(np.linalg.eigvalsh(kf.p) > 0)
