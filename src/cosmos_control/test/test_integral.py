"""Integral action in contact (cosmos_control.integral) and its sampled-stability checks."""

import math

from cosmos_control import (BlockGains, check_sampled_gains, DEFAULT_GAINS, EndEffectorState,
                            force_loop_radius, IntegralAction, Mode, motion_command,
                            sampled_servo_radius, TaskReference)
from cosmos_control.gain_design import design_force_gains
from cosmos_control.gains import check_force_integral
import numpy as np
import pytest

T = 0.005                 # s, the paper's 200 Hz servo
KP, KV = DEFAULT_GAINS['kp_position'], DEFAULT_GAINS['kv_position']
EYE = np.eye(3)


def gains(k_i=0.0, K_if=0.0, K_f=0.0, k_p=KP, k_v=KV):
    return BlockGains(k_p=k_p, k_v=k_v, K_f=K_f, K_vf=0.0, K_fdot=0.0, k_i=k_i, K_if=K_if)


def run_motion(disturbance, k_i, seconds, limit=1.0, period=T):
    """
    Run the eq. 9 servo (with its integral) on the decoupled unit mass, sampled each period.

    A constant disturbance acceleration (m/s^2, R0) acts on the mass (friction on the
    decoupled end effector); zero-order hold, exact integration over each period. Returns
    the errors x - x_d at every tick, (N, 3).
    """
    integral = IntegralAction(motion_limit=limit, force_limit=1.0)
    g = gains(k_i=k_i)
    x, v = np.zeros(3), np.zeros(3)
    errors = []
    for _ in range(int(round(seconds / period))):
        ref = TaskReference(Mode.CONTACT, EYE, np.zeros((6, 6)), np.zeros(3), EYE)
        state = EndEffectorState(x, EYE, np.r_[v, 0.0, 0.0, 0.0])
        a_I, _ = integral.update(x.copy(), np.zeros(3), g, period)
        a = motion_command(ref, state, g, 'translation') - a_I + disturbance
        x = x + period * v + 0.5 * period * period * a
        v = v + period * a
        errors.append(x.copy())
    return np.array(errors)


def test_motion_integral_removes_a_steady_disturbance_at_the_poles_it_places():
    d = np.array([-3.0, 1.0, 0.0])                  # m/s^2
    p_only = run_motion(d, 0.0, 2.0)[-1]
    np.testing.assert_allclose(p_only, d / KP, rtol=1e-6)     # eq. 9 alone: d / k_p
    k_i = DEFAULT_GAINS['ki_position']
    errors = run_motion(d, k_i, 3.0)
    assert np.linalg.norm(errors[-1]) < 1e-4 * np.linalg.norm(d / KP)
    # the decay is that of the slowest pole of s^3 + k_v s^2 + k_p s + k_p k_i (gains.py:
    # -4.3 +- 10.4j rad/s at the defaults)
    roots = np.roots([1.0, KV, KP, KP * k_i])
    slowest = min(-roots.real)
    assert slowest == pytest.approx(4.35, abs=0.05)
    size = np.linalg.norm(errors, axis=1)
    t1, t2 = 1.0, 2.0          # peaks of the envelope: the largest error in a window
    e1 = size[int(t1 / T):int((t1 + 0.3) / T)].max()
    e2 = size[int(t2 / T):int((t2 + 0.3) / T)].max()
    assert np.log(e1 / e2) / (t2 - t1) == pytest.approx(slowest, rel=0.1)


def test_force_integral_pole_at_its_rate():
    # eq. 21's loop with the integral at the 200 Hz design (omega_n 142, zeta 0.7):
    # gains.py's claim of a real pole near -k_if
    omega, k_vf = 142.0, 2 * 0.7 * 142.0
    roots = np.roots([1.0, k_vf, omega ** 2, omega ** 2 * DEFAULT_GAINS['k_if']])
    real = roots[np.abs(roots.imag) < 1e-9].real
    assert real.size == 1 and real[0] == pytest.approx(-DEFAULT_GAINS['k_if'], rel=0.15)


def test_anti_windup_clamps_what_the_integral_applies_and_unwinds_at_once():
    integral = IntegralAction(motion_limit=0.02, force_limit=3.0)
    g = gains(k_i=10.0, K_if=10.0, K_f=2.0)
    for _ in range(2000):              # a stuck tip: 10 s of 5 cm and 4 N error
        a_I, f_I = integral.update(np.array([0.05, 0.0, 0.0]), np.array([0.0, 0.0, 4.0]),
                                   g, T)
    assert np.linalg.norm(10.0 * integral.z_m) == pytest.approx(0.02)      # |k_i z_m|
    assert np.linalg.norm(a_I) == pytest.approx(KP * 0.02)                 # m/s^2
    assert np.linalg.norm(10.0 * integral.z_f) == pytest.approx(3.0)       # |k_if z_f|, N
    assert np.linalg.norm(f_I) == pytest.approx((1.0 + 2.0) * 3.0)         # (1 + K_f) k_if z_f
    # the error reverses: the state holds only what it applied, so it crosses zero after
    # limit / (k_i |e|) = 0.02 / (10 * 0.05) = 0.04 s, not after the 10 s it was stuck
    for tick in range(1, 100):
        a_I, _ = integral.update(np.array([-0.05, 0.0, 0.0]), np.zeros(3), g, T)
        if a_I[0] <= 0.0:
            break
    assert tick * T == pytest.approx(0.04, abs=T)
    integral.reset()
    assert not integral.z_m.any() and not integral.z_f.any()


def test_force_integral_follows_eq_21_with_a_disturbance():
    # eq. 21 along z_f with the integral: z'' = -k_vf z' + (1/m)((1 + k_f)(f_d - f) + f_I + d)
    m, k_zf, k_f, k_vf, f_d, d = 0.5, 3.3e4, 1.0, 190.0, 10.0, -4.0
    K_if = DEFAULT_GAINS['k_if']

    def run(rate):
        integral = IntegralAction(motion_limit=1.0, force_limit=20.0)
        g = gains(K_f=k_f, K_if=rate)
        z, v, dt = f_d / k_zf, 0.0, 1e-4         # fine steps: the continuous loop
        for _ in range(int(2.0 / dt)):
            f = k_zf * z
            _, f_I = integral.update(np.zeros(3), np.array([0.0, 0.0, f_d - f]), g, dt)
            a = -k_vf * v + ((1.0 + k_f) * (f_d - f) + f_I[2] + d) / m
            z, v = z + dt * v, v + dt * a
        return k_zf * z - f_d

    assert run(0.0) == pytest.approx(d / (1.0 + k_f), rel=1e-3)   # coupled_force_error's 1 + k_f
    assert abs(run(K_if)) < 1e-4 * abs(d)


@pytest.mark.parametrize('kp,kv,ki,period', [(400.0, 40.0, 10.0, 0.005),
                                             (400.0, 40.0, 39.0, 0.005),
                                             (400.0, 40.0, 80.0, 0.005),
                                             (2e4, 199.0, 10.0, 0.005),
                                             (4e4, 199.0, 150.0, 0.005),
                                             (1e5, 600.0, 50.0, 0.001)])
def test_sampled_radius_with_the_integral_predicts_the_simulated_servo(kp, kv, ki, period):
    radius = sampled_servo_radius(kp, kv, period, ki)
    integral = IntegralAction(motion_limit=1e9, force_limit=1.0)
    g = gains(k_i=ki, k_p=kp, k_v=kv)
    x, v = np.array([1e-3, 0.0, 0.0]), np.zeros(3)
    sizes = []
    for _ in range(3000):
        a_I, _ = integral.update(x.copy(), np.zeros(3), g, period)
        a = -kp * x - kv * v - a_I
        x, v = x + period * v + 0.5 * period * period * a, v + period * a
        sizes.append(abs(x[0]) + abs(v[0]) * period)
    growth = max(sizes[-200:]) / max(sizes[:200])
    assert (radius < 1.0) == (growth < 1.0), (radius, growth)


def test_checks_refuse_integral_rates_the_loops_cannot_hold():
    check_sampled_gains(DEFAULT_GAINS, T, 'parameter')       # the defaults pass
    with pytest.raises(ValueError, match=r'parameter\.k_if = 250: .* below its damping '
                                         r'k_vf = 200'):
        check_sampled_gains({**DEFAULT_GAINS, 'k_if': 250.0}, T, 'parameter')
    with pytest.raises(ValueError, match=r'task_spec\.gains\.kp_position = 400, kv_position '
                                         r'= 40, ki_position = 100: .* unstable'):
        check_sampled_gains({**DEFAULT_GAINS, 'ki_position': 100.0}, T, 'task_spec.gains')
    # where the force gains are designed, the sampled force loop of each axis
    design = design_force_gains(np.diag([2.0, 2.0, 2.0, 1.0, 1.0, 1.0]), EYE, (1, 1, 0),
                                5e4, 1e5, 0.015, 0.7, T)
    check_force_integral(design, DEFAULT_GAINS['k_if'], T)
    omega, k_vf = design.omega_n[2], design.k_vf[2]
    unstable = next(k for k in np.arange(10.0, k_vf, 1.0)
                    if force_loop_radius(omega, k_vf, k, T) >= 1.0)
    with pytest.raises(ValueError, match=rf'k_if = {unstable:g}: .* axis z_f'):
        check_force_integral(design, unstable, T)


@pytest.mark.parametrize('field,kwargs', [('motion_limit', {'motion_limit': 0.0}),
                                          ('force_limit', {'force_limit': math.nan})])
def test_integral_limits_are_checked(field, kwargs):
    with pytest.raises(ValueError, match=rf'{field} = .*: must be a finite number > 0'):
        IntegralAction(**{'motion_limit': 0.1, 'force_limit': 1.0, **kwargs})
