"""Force-loop gain design (eq. 19-21) on the mass/spring model."""

import math

from cosmos_control import (
    closed_loop_parameters,
    effective_mass,
    force_loop_gains,
    force_step_response,
    k_zf,
    m_zf,
    omega_n_for_rise_time,
    rise_time_10_90,
)
import numpy as np
import pytest


def test_m_zf_is_u_Lambda0_u_and_positive(osm, configurations, rng):
    for q in configurations(10):
        c = osm.compute(q)
        z_f = rng.normal(size=3)
        z_f /= np.linalg.norm(z_f)
        u = np.concatenate((z_f, np.zeros(3)))
        mass = m_zf(c.Lambda0, z_f)
        assert mass > 0.0
        assert mass == pytest.approx(u @ c.Lambda0 @ u, rel=1e-14)
        assert m_zf(c.Lambda0, 3.0 * z_f) == pytest.approx(mass, rel=1e-14)  # normalised
        m_eff = effective_mass(c.Lambda0_inv, z_f)
        assert 0.0 < m_eff <= mass * (1 + 1e-12)  # Cauchy-Schwarz: (u'Lu)(u'L^-1u) >= 1
    with pytest.raises(ValueError, match='z_f'):
        m_zf(np.eye(6), np.zeros(3))


def test_k_zf_series_springs():
    assert k_zf(2e4, 2e4) == pytest.approx(1e4)
    assert k_zf(2e4, math.inf) == 2e4  # rigid environment: the sensor alone
    with pytest.raises(ValueError, match='k_e'):
        k_zf(2e4, 0.0)


@pytest.mark.parametrize('zeta', [0.5, 0.7, 1.0, 1.5])
def test_designed_gains_place_the_closed_loop(zeta):
    m, k = 4.0, 2e4
    omega_n = 300.0
    k_f, k_vf = force_loop_gains(m, k, omega_n, zeta)
    assert k_f == pytest.approx(omega_n ** 2 * m / k - 1.0)
    assert k_vf == pytest.approx(2.0 * zeta * omega_n)
    assert closed_loop_parameters(m, k, k_f, k_vf) == pytest.approx((omega_n, zeta))


def test_too_slow_a_force_loop_is_refused():
    """omega_n below sqrt(k/m) would need negative force feedback."""
    with pytest.raises(ValueError) as info:
        force_loop_gains(1.0, 1e4, 50.0, 1.0)  # sqrt(1e4) = 100 rad/s > 50
    message = str(info.value)
    assert 'omega_n' in message and '50' in message and '100' in message


@pytest.mark.parametrize('zeta', [0.3, 0.7, 1.0, 2.0])
def test_step_response_solves_the_closed_loop_ode(zeta):
    """
    The closed form against RK4 on m z'' + m k_vf z' + k (1 + k_f) z = (1 + k_f) f_d.

    RK4 with omega_n dt = 0.01: global error ~ (omega_n dt)^4 ~ 1e-8 of the step; 1e-6 N
    on a 10 N step is the tolerance.
    """
    m, k, f_0, f_d = 3.0, 1.5e4, 2.0, 12.0
    omega_n = 250.0
    k_f, k_vf = force_loop_gains(m, k, omega_n, zeta)
    dt = 0.01 / omega_n
    steps = int(12.0 / (zeta * omega_n) / dt) if zeta >= 1 else int(20.0 / omega_n / dt)

    def derivative(state):
        z, zd = state
        f = k * z
        f_za = f_d + k_f * (f_d - f) - m * k_vf * zd          # eq. 21
        return np.array([zd, (f_za - k * z) / m])              # eq. 19

    state = np.array([f_0 / k, 0.0])
    forces = [k * state[0]]
    for _ in range(steps):
        k1 = derivative(state)
        k2 = derivative(state + 0.5 * dt * k1)
        k3 = derivative(state + 0.5 * dt * k2)
        k4 = derivative(state + dt * k3)
        state = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        forces.append(k * state[0])
    t = np.arange(steps + 1) * dt
    np.testing.assert_allclose(force_step_response(t, f_d, omega_n, zeta, f_0), forces,
                               atol=1e-6)


def test_rise_time_and_settling():
    """Critically damped: 10-90 % rise = (x90 - x10)/omega_n, (1 + x) e^-x = 0.9 / 0.1."""
    def newton(level):  # solve (1 + x) e^-x = level; derivative -x e^-x
        x = 1.0
        for _ in range(50):
            x -= ((1.0 + x) * math.exp(-x) - level) / (-x * math.exp(-x))
        return x

    x10, x90 = newton(0.9), newton(0.1)  # 10 % of the way up, 90 % of the way up
    assert (x10, x90) == pytest.approx((0.531812, 3.889720), abs=1e-6)
    assert rise_time_10_90(1.0, 1.0) == pytest.approx(x90 - x10, rel=1e-12)
    assert rise_time_10_90(50.0, 1.0) == pytest.approx((x90 - x10) / 50.0, rel=1e-12)
    # paper: 18 ms rise time
    omega_n = omega_n_for_rise_time(0.018, 1.0)
    assert rise_time_10_90(omega_n, 1.0) == pytest.approx(0.018, rel=1e-9)
    t = np.linspace(0.0, 0.2, 200001)
    f = force_step_response(t, 10.0, omega_n, 1.0)
    t10 = t[np.argmax(f >= 1.0)]
    t90 = t[np.argmax(f >= 9.0)]
    assert t90 - t10 == pytest.approx(0.018, abs=2e-6)  # grid spacing 1e-6 s
    assert f[-1] == pytest.approx(10.0, abs=1e-9)        # settles on f_d
    assert f.max() <= 10.0 + 1e-12                       # no overshoot at zeta = 1
    # under-damped: overshoot exp(-pi zeta / sqrt(1 - zeta^2)), still settles on f_d
    f = force_step_response(t, 10.0, 400.0, 0.5)
    assert f.max() == pytest.approx(10.0 * (1 + math.exp(-math.pi * 0.5 / math.sqrt(0.75))),
                                    rel=1e-6)
    assert f[-1] == pytest.approx(10.0, abs=1e-9)
    # 10-90 rise time is monotonic in damping
    assert rise_time_10_90(100.0, 0.5) < rise_time_10_90(100.0, 1.0) < rise_time_10_90(
        100.0, 2.0)
