"""Force-loop gain design (eq. 19-21) on the mass/spring model."""

import math
import re

from cosmos_control import (
    check_environment_stiffness,
    closed_loop_parameters,
    coupled_force_error,
    design_force_gains,
    design_omega_n,
    effective_mass,
    ENVIRONMENT_STIFFNESS_RANGE,
    force_loop_gains,
    force_step_response,
    k_zf,
    m_zf,
    MAX_FORCE_RISE_TIME_S,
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


# ------------------------------------------------------------------- designed per task
def rotation(rng) -> np.ndarray:
    """Return a random proper 3 x 3 orthonormal matrix (QR of a Gaussian one)."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def test_design_places_each_force_axis_loop(osm, configurations, rng):
    """
    Place each force axis's loop at the designed omega_n and zeta.

    Per axis u of R_f with sigma 0: k_f = omega^2 m / k_zf - 1 with m = 1/(u' L^-1 u), and
    the closed loop (closed_loop_parameters) has the designed omega_n and zeta; K_f and
    K_vf are R_f diag(k) R_f^T in R0, so u' K u gives the axis's gain and motion axes get 0.
    """
    T = 0.001
    for q in configurations(8):
        c = osm.compute(q)
        R_f = rotation(rng)
        d = design_force_gains(c.Lambda0_inv, R_f, [1, 0, 0], 5e4, 1e5, 0.01, 0.7, T)
        assert d.k_zf == pytest.approx(k_zf(5e4, 1e5))
        assert d.omega_design == pytest.approx(omega_n_for_rise_time(0.01, 0.7))
        assert d.k_f[0] == d.k_vf[0] == d.m_effective[0] == 0.0      # x_f: motion
        for i in (1, 2):
            u = R_f[:, i]
            m = effective_mass(c.Lambda0_inv, u)
            assert d.m_effective[i] == pytest.approx(min(m, 1e3), rel=1e-12)
            assert u @ d.K_f @ u == pytest.approx(d.k_f[i], rel=1e-9, abs=1e-12)
            assert u @ d.K_vf @ u == pytest.approx(d.k_vf[i], rel=1e-9)
            if not d.limited[i]:
                omega, zeta = closed_loop_parameters(d.m_effective[i], d.k_zf, d.k_f[i],
                                                     d.k_vf[i])
                assert (omega, zeta) == pytest.approx((d.omega_design, 0.7), rel=1e-9)
        x_f = R_f[:, 0]
        np.testing.assert_allclose(d.K_f @ x_f, 0.0, atol=1e-9)
        np.testing.assert_allclose(d.K_vf @ x_f, 0.0, atol=1e-9)


def test_design_limits_a_fast_open_loop_and_the_sampled_damping():
    """
    Limit an axis whose open loop is faster than the design.

    A light axis on a stiff spring: k_f = 0, the loop at sqrt(k_zf / m); its damping
    2 zeta omega is capped at 1 / T.
    """
    Lambda0_inv = np.diag([1.0 / 0.1, 1.0 / 5.0, 1.0 / 5.0, 1.0, 1.0, 1.0])  # 0.1 kg along x
    d = design_force_gains(Lambda0_inv, np.eye(3), [0, 1, 0], 5e4, 1e5, 0.015, 0.7, 0.005)
    k = k_zf(5e4, 1e5)
    assert d.k_f[0] == 0.0 and d.limited[0]
    assert d.omega_n[0] == pytest.approx(math.sqrt(k / 0.1))
    assert d.k_vf[0] == pytest.approx(1.0 / 0.005)      # 2 * 0.7 * 577 = 808 capped at 200
    assert not d.limited[2] and d.k_f[2] == pytest.approx(d.omega_design ** 2 * 5.0 / k - 1)


def test_design_caps_omega_for_the_acceleration_a_step_needs():
    """Cap omega at sqrt(a_max k_zf / df): a soft surface gets a slower loop."""
    Lambda0_inv = np.diag([0.2] * 3 + [1.0] * 3)
    k = k_zf(5e4, 1e3)
    d = design_force_gains(Lambda0_inv, np.eye(3), [1, 1, 0], 5e4, 1e3, 0.015, 0.7, 0.005,
                           force_step_n=10.0, accel_limit_mps2=20.0)
    assert d.omega_design == pytest.approx(math.sqrt(20.0 * k / 10.0))
    assert d.omega_design < omega_n_for_rise_time(0.015, 0.7)
    free = design_force_gains(Lambda0_inv, np.eye(3), [1, 1, 0], 5e4, 1e3, 0.015, 0.7, 0.005)
    assert free.omega_design == pytest.approx(omega_n_for_rise_time(0.015, 0.7))


def test_a_rise_time_the_servo_rate_cannot_give_is_refused():
    # 200 Hz: 2 zeta omega_n <= 1 / T means omega_n <= 143 rad/s at zeta 0.7
    omega = design_omega_n(0.015, 0.7, 0.005)
    assert 2 * 0.7 * omega * 0.005 <= 1.0
    with pytest.raises(ValueError) as info:
        design_omega_n(0.01, 0.7, 0.005, field='task_spec.force_rise_time_s')
    text = str(info.value)
    shortest = rise_time_10_90(1.0 / (2 * 0.7 * 0.005), 0.7)
    assert 'task_spec.force_rise_time_s = 0.01' in text and f'{shortest:.4g}' in text, text
    assert design_omega_n(shortest * (1 + 1e-9), 0.7, 0.005) <= 1.0 / (2 * 0.7 * 0.005)
    design_omega_n(0.01, 0.7, 0.001)        # at 1 kHz it can


def test_the_design_ranges_are_where_the_design_stops_meaning_anything():
    """ENVIRONMENT_STIFFNESS_RANGE and MAX_FORCE_RISE_TIME_S: their reasons, their errors."""
    lo, hi = ENVIRONMENT_STIFFNESS_RANGE
    assert 10.0 / lo == pytest.approx(0.1)                     # 10 N sinks 0.1 m at lo
    assert 1.0 - k_zf(5e4, hi) / 5e4 < 1e-4                    # k_zf is k_s above hi
    # the longest rise time is slower than the finger on the softest surface (6 kg): k_f 0
    slowest = design_omega_n(MAX_FORCE_RISE_TIME_S, 0.7, 0.005)
    assert slowest < math.sqrt(k_zf(5e4, lo) / 6.0)
    Lambda0_inv = np.eye(6) / 6.0
    d = design_force_gains(Lambda0_inv, np.eye(3), [1, 1, 0], 5e4, lo, MAX_FORCE_RISE_TIME_S,
                           0.7, 0.005)
    assert d.k_f[2] == 0.0 and d.limited[2]
    for value in (1e308, 1.5):
        with pytest.raises(ValueError, match=re.escape(
                f'force_rise_time_s = {value:g}: above the longest force rise time 1 s')):
            design_omega_n(value, 0.7, 0.005)
    assert check_environment_stiffness(lo) == lo and check_environment_stiffness(hi) == hi
    for value in (1e308, 50.0):
        with pytest.raises(ValueError, match=re.escape(f'k_e = {value:g} N/m: outside') +
                           r'.* \[100, 1e\+09\] N/m'):
            check_environment_stiffness(value, 'k_e')


def press_down(position) -> dict:
    """Return the fields of a contact task pressing 10 N along -z0 (z_f = -z0) at position."""
    return {'mode': 2, 'force_frame': [1.0, 0.0, 0.0, 0.0], 'sigma_f': [1, 1, 0],
            'moment_frame': [0.0, 0.0, 0.0, 1.0], 'sigma_r': [1, 1, 1],
            'position_d': position, 'orientation_d': [1.0, 0.0, 0.0, 0.0],
            'twist_d': np.zeros(6), 'accel_d': np.zeros(6),
            'wrench_d': [0.0, 0.0, -10.0, 0.0, 0.0, 0.0], 'use_gains': False}


def test_resolve_gains_follows_task_then_parameters(osm, robot):
    """Follow cosmos_control.gains: task gains fixed; else designed or fixed; free: fixed."""
    from cosmos_control import (DEFAULT_FORCE_DESIGN, DEFAULT_GAINS, resolve_gains,
                                validate_task)
    params = {**DEFAULT_GAINS, **DEFAULT_FORCE_DESIGN, 'force_gains': 'designed'}
    c = osm.compute(robot.home_q)
    fields = press_down(c.position)
    designed = resolve_gains(params, validate_task(fields), c.Lambda0_inv, 0.005)
    expected = design_force_gains(c.Lambda0_inv, np.diag([1.0, -1.0, -1.0]), [1, 1, 0], 5e4,
                                  1e5, 0.015, 0.7, 0.005, force_step_n=10.0,
                                  accel_limit_mps2=20.0)
    np.testing.assert_allclose(designed.K_f, expected.K_f, rtol=1e-12, atol=1e-15)
    assert designed.kp_position == DEFAULT_GAINS['kp_position']
    np.testing.assert_array_equal(designed.K_m, DEFAULT_GAINS['k_m'] * np.eye(3))
    assert designed.block('rotation')[0] == DEFAULT_GAINS['kp_orientation']
    fixed = resolve_gains(dict(params, force_gains='fixed'), validate_task(fields),
                          c.Lambda0_inv, 0.005)
    assert fixed.design is None
    np.testing.assert_array_equal(fixed.K_f, DEFAULT_GAINS['k_f'] * np.eye(3))
    asked = resolve_gains(dict(params, force_gains='fixed'),
                          validate_task(dict(fields, force_rise_time_s=0.03)), c.Lambda0_inv,
                          0.005)
    assert asked.design is not None
    assert asked.design.omega_design == pytest.approx(omega_n_for_rise_time(0.03, 0.7))
    own = dict.fromkeys(DEFAULT_GAINS, 7.0)
    del own['k_fdot'], own['k_mdot']
    mine = resolve_gains(params, validate_task(dict(fields, use_gains=True, gains=own)),
                         c.Lambda0_inv, 0.005)
    assert mine.design is None and mine.kv_orientation == 7.0
    np.testing.assert_array_equal(mine.K_vf, 7.0 * np.eye(3))
    free = resolve_gains(params, validate_task(dict(fields, mode=0)), c.Lambda0_inv, 0.005)
    assert free.design is None


def test_the_acceleration_limit_judges_the_step_from_the_task_before(osm, robot):
    """A steady force (sliding on at 10 N) asks no step; a touch from free motion does."""
    from cosmos_control import (commanded_force, DEFAULT_FORCE_DESIGN, DEFAULT_GAINS,
                                resolve_gains, validate_task)
    params = {**DEFAULT_GAINS, **DEFAULT_FORCE_DESIGN, 'force_gains': 'designed',
              'force_rise_time_s': 0.005}
    c = osm.compute(robot.home_q)
    fields = press_down(c.position)
    task = validate_task(fields)
    np.testing.assert_allclose(commanded_force(task), [0.0, 0.0, -10.0], atol=1e-12)
    assert not commanded_force(validate_task(dict(fields, mode=0))).any()
    touch = resolve_gains(params, task, c.Lambda0_inv, 0.001)
    steady = resolve_gains(params, task, c.Lambda0_inv, 0.001, force_before=[0, 0, -10.0])
    k = k_zf(5e4, 1e5)
    assert touch.design.omega_design == pytest.approx(math.sqrt(20.0 * k / 10.0))
    assert steady.design.omega_design == pytest.approx(omega_n_for_rise_time(0.005, 0.7))
    half = resolve_gains(params, task, c.Lambda0_inv, 0.001, force_before=[0, 0, -5.0])
    assert half.design.omega_design == pytest.approx(math.sqrt(20.0 * k / 5.0))


def test_coupled_force_error_matches_the_static_balance():
    """N - N_d from the formula equals solving eq. 17 / 22's z row at rest."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    Lambda0_inv = A @ A.T + 6.0 * np.eye(6)
    u = np.array([0.0, 0.0, -1.0])
    f_t = np.array([2.5, -0.4, 0.0])
    k_f, N_d = 4.0, 10.0
    error = coupled_force_error(Lambda0_inv, u, f_t, k_f)
    # along u at rest: u^T Li [u (N_d + k_f (N_d - N)) - (N u + f_t)] = 0
    Li = Lambda0_inv[:3, :3]
    N = N_d + error
    residual = u @ Li @ (u * (N_d + k_f * (N_d - N)) - (N * u + f_t))
    assert abs(residual) < 1e-12
