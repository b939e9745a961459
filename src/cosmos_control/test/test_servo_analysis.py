"""The eq. 9 servo's analysis (cosmos_control.servo_analysis): peak speed, sampled stability."""

import math

from conftest import sampled_growth
from cosmos_control import check_sampled_gains, peak_speed, sampled_servo_radius
import pytest

NAN = float('nan')


def integrated_peak_speed(d: float, kp: float, kv: float) -> float:
    """Integrate xdd = -kv xd - kp (x - d) from rest (RK4) past the speed maximum."""
    fastest = max(math.sqrt(kp), kv)
    dt = 2e-4 / fastest
    x, v, v_max = 0.0, 0.0, 0.0

    def f(x, v):
        return v, -kv * v - kp * (x - d)

    while True:
        k1 = f(x, v)
        k2 = f(x + 0.5 * dt * k1[0], v + 0.5 * dt * k1[1])
        k3 = f(x + 0.5 * dt * k2[0], v + 0.5 * dt * k2[1])
        k4 = f(x + dt * k3[0], v + dt * k3[1])
        x += dt / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += dt / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        v_max = max(v_max, v)
        if v < (1.0 - 1e-3) * v_max:     # v has a single maximum from rest
            return v_max


@pytest.mark.parametrize('zeta', [0.0, 0.05, 0.3, 0.7, 0.999, 1.0 - 1e-8, 1.0, 1.0 + 1e-8,
                                  1.001, 1.5, 4.0, 20.0])
@pytest.mark.parametrize('kp', [4.0, 400.0])
def test_peak_speed_matches_the_integrated_eq_9_servo(kp, zeta):
    kv = 2.0 * zeta * math.sqrt(kp)
    if kv == 0.0:          # undamped: the formula's limit, d omega_n
        assert peak_speed(0.3, kp, 1e-12) == pytest.approx(0.3 * math.sqrt(kp), rel=1e-9)
        return
    expected = integrated_peak_speed(0.3, kp, kv)
    assert peak_speed(0.3, kp, kv) == pytest.approx(expected, rel=1e-6)


def test_peak_speed_closed_forms():
    # critically damped: d sqrt(kp) / e; the default gains are critically damped
    assert peak_speed(0.1, 400.0, 40.0) == pytest.approx(0.1 * 20.0 / math.e, rel=1e-12)
    # strongly over-damped: the slow pole, v -> d kp / kv
    assert peak_speed(0.1, 1.0, 1e4) == pytest.approx(0.1 * 1.0 / 1e4, rel=1e-6)
    # continuous across zeta = 1 and linear in d
    assert peak_speed(1.0, 400.0, 40.0 * (1 - 1e-6)) == pytest.approx(20.0 / math.e, rel=1e-5)
    assert peak_speed(1.0, 400.0, 40.0 * (1 + 1e-6)) == pytest.approx(20.0 / math.e, rel=1e-5)
    assert peak_speed(0.0, 400.0, 40.0) == 0.0


@pytest.mark.parametrize('args, field', [((-1.0, 1.0, 1.0), 'distance'),
                                         ((1.0, 0.0, 1.0), 'kp'), ((1.0, 1.0, NAN), 'kv')])
def test_peak_speed_rejects_bad_arguments(args, field):
    with pytest.raises(ValueError, match=field):
        peak_speed(*args)


# ------------------------------------------------------------- sampled servo

@pytest.mark.parametrize('kp,kv,period', [(400.0, 40.0, 0.005), (40000.0, 4000.0, 0.005),
                                          (4000.0, 126.0, 0.001), (1e4, 100.0, 0.005),
                                          (100.0, 300.0, 0.005), (100.0, 420.0, 0.005)])
def test_sampled_servo_radius_predicts_the_simulated_loop(kp, kv, period):
    radius = sampled_servo_radius(kp, kv, period)
    growth = sampled_growth(kp, kv, period, steps=400)
    assert (radius < 1.0) == (growth < 1.0), (radius, growth)
    # after 400 steps the state has the size radius^400 up to a constant factor
    if 1e-12 < growth < 1e6:
        assert abs(math.log(growth) / 400 - math.log(radius)) < 0.02


def test_check_sampled_gains_names_the_pair_and_skips_what_is_missing():
    check_sampled_gains({'kp_position': 400.0, 'kv_position': 40.0, 'k_vf': 0.0}, 0.005,
                        'parameter')
    check_sampled_gains({'kp_position': 40000.0}, 0.005, 'parameter')   # no kv: no pair
    with pytest.raises(ValueError) as err:
        check_sampled_gains({'kp_orientation': 400.0, 'kv_orientation': 500.0}, 0.005,
                            'parameter')
    assert 'parameter.kp_orientation = 400, kv_orientation = 500' in str(err.value)
    with pytest.raises(ValueError, match=r'parameter\.k_vm = 401'):
        check_sampled_gains({'k_vm': 401.0}, 0.005, 'parameter')
