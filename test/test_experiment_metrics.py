"""
The experiments' pure parts without ROS: metrics, gain design, recording format, report.

Reference signals are closed forms (cosmos_control.force_step_response), so the expected
numbers come from the formulas, not from a run.
"""

from __future__ import annotations

import math

from cosmos_bringup.experiments import design, metrics, recording, report
from cosmos_bringup.experiments.runner import Result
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
    gains = design.gains_in_force(msg, [0.0, 0.0, -3.0])
    assert gains == {'k_f': 2.5, 'k_vf': 150.0, 'designed': True, 'm_effective': 6.0,
                     'k_zf': 3e4, 'omega_n': 140.0, 'zeta': 0.7}
    assert design.gains_in_force(msg, [1.0, 0.0, 0.0])['k_f'] == 0.0     # a motion axis
    assert design.transition_damping_ratio(gains) == pytest.approx(150.0 / (2 * 50 ** 0.5
                                                                            * 10))


def test_coupled_force_error_matches_the_static_balance():
    """N - N_d from the formula equals solving eq. 17 / 22's z row at rest."""
    rng = np.random.default_rng(3)
    A = rng.normal(size=(6, 6))
    Lambda0_inv = A @ A.T + 6.0 * np.eye(6)
    u = np.array([0.0, 0.0, -1.0])
    f_t = np.array([2.5, -0.4, 0.0])
    k_f, N_d = 4.0, 10.0
    error = design.coupled_force_error(Lambda0_inv, u, f_t, k_f)
    # along u at rest: u^T Li [u (N_d + k_f (N_d - N)) - (N u + f_t)] = 0
    Li = Lambda0_inv[:3, :3]
    N = N_d + error
    residual = u @ Li @ (u * (N_d + k_f * (N_d - N)) - (N * u + f_t))
    assert abs(residual) < 1e-12


def test_setups_are_shipped_params_files():
    """The experiments run the set-ups a user gets: config/cosmos.yaml, then these files."""
    import yaml
    assert design.PAPER_SETUP.paths() == ()
    path, = design.FAST_SETUP.paths()
    with open(path) as f:
        values = yaml.safe_load(f)['/**']['ros__parameters']
    assert values['servo_rate_hz'] == design.FAST_SETUP.servo_hz
    assert values['cutoff_hz'] < design.FAST_SETUP.servo_hz / 2.0      # below Nyquist


def test_cylinder_point_and_surface_frame():
    p, n = design.cylinder_point([0, 0, 0], [1, 0, 0], 0.05, 0.0)
    np.testing.assert_allclose(p, [0, 0, 0.05])
    np.testing.assert_allclose(n, [0, 0, 1])
    p, n = design.cylinder_point([0, 0, 0], [1, 0, 0], 0.05, math.pi / 2)
    np.testing.assert_allclose(n, [0, -1, 0], atol=1e-15)      # right hand about +x
    t1, t2 = design.surface_frame([0.0, -0.342, 0.94])
    n = np.array([0.0, -0.342, 0.94]) / np.linalg.norm([0.0, -0.342, 0.94])
    assert abs(t1 @ n) < 1e-12 and abs(t2 @ n) < 1e-12 and abs(t1 @ t2) < 1e-12


def test_message_definition_appends_every_dependency_once():
    texts = {
        'pkg/msg/Top': 'std_msgs/Header header\nInner[] inner\nuint8 A=1  # constant\n'
                       '# pkg/Ignored in a comment\nfloat64[3] v\n',
        'pkg/Inner': 'builtin_interfaces/Time t\nstring<=5 name\n',
        'std_msgs/Header': 'builtin_interfaces/Time stamp\nstring frame_id\n',
        'builtin_interfaces/Time': 'int32 sec\nuint32 nanosec\n',
    }
    text = recording.message_definition('pkg/msg/Top', read=lambda name: texts[
        name if name in texts else '/'.join(recording.split_type_name(name)[::2])])
    blocks = text.split('\n' + recording.DELIMITER)
    assert blocks[0] == texts['pkg/msg/Top']
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert sorted(names) == ['MSG: builtin_interfaces/Time', 'MSG: pkg/Inner',
                             'MSG: std_msgs/Header']
    assert recording.msg_dependencies(texts['pkg/msg/Top'], 'pkg') == {'std_msgs/Header',
                                                                       'pkg/Inner'}


def test_qos_yaml_uses_rosbag2_v9_strings():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    import yaml
    parsed = yaml.safe_load(recording.qos_yaml([qos]))
    assert parsed[0]['history'] == 'keep_last'
    assert parsed[0]['reliability'] == 'best_effort'
    assert parsed[0]['durability'] == 'transient_local'
    assert set(parsed[0]['deadline']) == {'sec', 'nsec'}


def test_result_verdicts_come_from_the_targets_and_the_table_shows_them():
    r = Result('demo', 'Demo')
    r.add('rise_time_s', 0.012, paper=0.018, target=('<=', 0.018))
    r.add('steady_state_error_n', 0.3, target=('<=', 0.05))
    r.add('not_measured_s', None, target=('<=', 1.0))
    r.add('info_pct', np.float64(3.0))
    assert [c.passed for c in r.checks] == [True, False, False, None]
    r.status = 'ok'
    table = report.format_table(report.table_rows([r]))
    lines = table.splitlines()
    assert 'PASS' in lines[2] and '0.018' in lines[2]
    assert 'FAIL' in lines[3] and 'FAIL' in lines[4]
    assert lines[5].rstrip().endswith('-')
    content = report.summary([r], 'run', 1.0)
    assert content['targets_passed'] == 1 and content['targets_failed'] == 2
    assert content['experiments']['demo']['metrics']['info_pct'] == 3.0
