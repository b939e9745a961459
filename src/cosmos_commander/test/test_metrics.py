"""The client API's pure parts: metrics of recorded signals, gains read off coefficients."""

import math

from cosmos_commander import coefficients, metrics
from cosmos_control import force_step_response, rise_time_10_90
import numpy as np
import pytest


def test_step_metrics_of_a_second_order_response():
    omega_n, zeta = 150.0, 0.5
    t = np.arange(0.0, 0.5, 1e-4)
    f = force_step_response(t - 0.1, 15.0, omega_n, zeta, f_0=5.0)
    m = metrics.step_metrics(t, f, 0.1, 0.5, command=15.0, initial=5.0)
    assert m.rise_time_s == pytest.approx(rise_time_10_90(omega_n, zeta), rel=1e-3)
    expected_overshoot = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta ** 2))
    assert m.overshoot_pct == pytest.approx(expected_overshoot, rel=1e-3)
    assert m.steady_state_error < 1e-6
    # a downward step is measured the same way
    down = force_step_response(t - 0.1, 5.0, omega_n, zeta, f_0=15.0)
    m_down = metrics.step_metrics(t, down, 0.1, 0.5, command=5.0, initial=15.0)
    assert m_down.overshoot_pct == pytest.approx(expected_overshoot, rel=1e-3)


def test_step_metrics_reports_a_step_that_never_rises_and_its_error():
    t = np.linspace(0.0, 1.0, 101)
    f = np.where(t < 0.5, 5.0, 8.0)        # stuck at 8 N for a 15 N command (stiction)
    m = metrics.step_metrics(t, f, 0.5, 1.0, command=15.0, initial=5.0)
    assert m.rise_time_s is None
    assert m.steady_state_error == pytest.approx(7.0)
    with pytest.raises(ValueError, match='step'):
        metrics.step_metrics(t, f, 0.5, 1.0, command=5.0, initial=5.0)


def test_bounces_count_losses_of_contact_after_the_first_touch():
    t = np.arange(10.0)
    assert metrics.bounces(t, [0, 0, 5, 9, 4, 10, 10, 10, 10, 10], 0.01) == 0
    assert metrics.bounces(t, [0, 0, 5, 0, 4, 0.0, 10, 10, 10, 10], 0.01) == 2
    assert metrics.bounces(t, [0, 5, 5, 0, 0, 0, 0, 0, 0, 0], 0.01) == 1   # left for good
    assert metrics.bounces(t, np.zeros(10), 0.01) == 0


def test_max_bounce_free_speed_is_the_last_speed_before_the_first_bounce():
    assert metrics.max_bounce_free_speed([0.5, 0.1, 0.3], [1, 0, 0]) == 0.3
    assert metrics.max_bounce_free_speed([0.1, 0.3], [0, 0]) == 0.3
    assert metrics.max_bounce_free_speed([0.1, 0.3], [2, 0]) == 0.0


def test_unique_in_time_drops_re_sent_ticks():
    t, v = metrics.unique_in_time([0.0, 0.005, 0.005, 0.01], [1, 2, 2, 3])
    np.testing.assert_array_equal(t, [0.0, 0.005, 0.01])
    np.testing.assert_array_equal(v, [1, 2, 3])


def test_crossing_and_zero_order_hold():
    t = np.array([0.0, 1.0, 2.0])
    assert metrics.crossing_time(t, [0.0, 1.0, 2.0], 1.5) == pytest.approx(1.5)
    assert metrics.crossing_time(t, [0.0, 1.0, 2.0], 3.0) is None
    assert metrics.value_at(1.5, t, [10.0, 20.0, 30.0]) == 20.0
    assert metrics.motion_onset(t, [0.0, -0.002, -0.004], 0.003) == pytest.approx(1.5)


def test_gains_in_force_read_off_the_coefficients():
    """u^T K u along the asked direction, and the design the message reports."""
    from cosmos_interfaces.msg import DynamicCoefficients
    msg = DynamicCoefficients()
    R_f = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])   # z_f = -z0
    msg.k_f = (R_f @ np.diag([0.0, 0.0, 2.5]) @ R_f.T).ravel().tolist()
    msg.k_vf = (R_f @ np.diag([0.0, 0.0, 150.0]) @ R_f.T).ravel().tolist()
    msg.force_gains = msg.FORCE_GAINS_DESIGNED
    msg.m_effective, msg.k_zf, msg.omega_n, msg.zeta = [0.0, 0.0, 6.0], 3e4, 140.0, 0.7
    gains = coefficients.gains_in_force(msg, [0.0, 0.0, -3.0])
    assert gains == {'k_f': 2.5, 'k_vf': 150.0, 'designed': True, 'm_effective': 6.0,
                     'k_zf': 3e4, 'omega_n': 140.0, 'zeta': 0.7}
    assert coefficients.gains_in_force(msg, [1.0, 0.0, 0.0])['k_f'] == 0.0     # a motion axis
    zeta = coefficients.transition_damping_ratio(gains)
    assert zeta == pytest.approx(150.0 / (2 * 50 ** 0.5 * 10))
