"""Every remaining ValueError path: the message names the field and the offending value."""

import math

from cosmos_control import (
    active_force_command,
    block_torque,
    BlockGains,
    closed_loop_parameters,
    damping_command,
    effective_mass,
    EndEffectorState,
    force_frame_from_normal,
    force_loop_gains,
    ForceRateEstimator,
    k_zf,
    LowPassFilter,
    m_zf,
    Mode,
    motion_command,
    rotation_from_quaternion,
    saturate,
    servo_contribution,
    TaskReference,
    validate_rotation,
    wrench_to_base,
)
import numpy as np
import pytest

Z6 = np.zeros(6)
R = np.eye(3)


class _Coeffs:
    J0 = np.eye(6)
    Lambda0 = np.eye(6)


REFERENCE = TaskReference(Mode.CONTACT, np.eye(6), np.zeros((6, 6)), np.zeros(3), R)
STATE = EndEffectorState(np.zeros(3), R, Z6)
GAINS = BlockGains(1.0, 1.0, 1.0, 1.0, 1.0)


def _mixed_omega():
    omega = np.eye(6)
    omega[3, 1] = 0.25
    return omega


CASES = [
    # (callable, field, value text)
    (lambda: validate_rotation([[1.0, 0.0], [0.0]], 'R_x'), 'R_x', '[[1.0, 0.0], [0.0]]'),
    (lambda: rotation_from_quaternion('abcd', 'q_x'), 'q_x', 'abcd'),
    (lambda: force_frame_from_normal('up', 'n_x'), 'n_x', 'up'),
    (lambda: effective_mass(np.eye(6), [0.0, 0.0]), 'z_f', '[0.0, 0.0]'),
    (lambda: m_zf(np.eye(6), [0.0, math.nan, 1.0]), 'z_f', 'nan'),
    (lambda: closed_loop_parameters(1.0, 1e4, -2.0, 10.0), 'k_f', '-2.0'),
    (lambda: force_loop_gains(-1.0, 1e4, 100.0, 1.0), 'm_zf', '-1.0'),
    (lambda: force_loop_gains(1.0, 1e4, 200.0, 0.0), 'zeta', '0.0'),
    (lambda: k_zf(math.nan, 1e4), 'k_s', 'nan'),
    (lambda: LowPassFilter(10.0, -1e-3), 'dt', '-0.001'),
    (lambda: LowPassFilter(700.0, 1e-3), 'cutoff_hz', '700.0'),
    (lambda: LowPassFilter(10.0, 1e-3, order=4), 'order', '4'),
    (lambda: ForceRateEstimator(10.0, 1e-3, size=2.5), 'size', '2.5'),
    (lambda: wrench_to_base(R, np.zeros(3), np.zeros(3), np.zeros(3)), 'wrench_sensor',
     '(3,)'),
    (lambda: motion_command(REFERENCE, STATE, GAINS._replace(k_v=np.ones((2, 2)))),
     'gains.k_v', '(2, 2)'),
    (lambda: motion_command(REFERENCE, STATE._replace(position=np.zeros(2)), GAINS),
     'state.position', '(2,)'),
    (lambda: damping_command(STATE, GAINS, 'elbow'), 'block', "'elbow'"),
    (lambda: active_force_command(REFERENCE._replace(F_d=np.ones(5)), STATE, GAINS),
     'reference.F_d', '(5,)'),
    (lambda: saturate(np.ones(6), [1.0, 1.0, 1.0, 0.0, 1.0, 1.0]), 'limits', '0.0'),
    (lambda: block_torque('translation', _Coeffs(), _mixed_omega(), np.zeros((6, 6)), Z6, Z6,
                          Z6), 'Omega', '0.25'),
    (lambda: servo_contribution('elbow', _Coeffs(), REFERENCE, STATE, GAINS), 'block',
     "'elbow'"),
    (lambda: servo_contribution('rotation', _Coeffs(), REFERENCE._replace(mode='pushing'),
                                STATE, GAINS), 'mode', "'pushing'"),
]


@pytest.mark.parametrize('call, field, value', CASES,
                         ids=[f'{i}-{case[1]}' for i, case in enumerate(CASES)])
def test_value_error_names_field_and_value(call, field, value):
    with pytest.raises(ValueError) as info:
        call()
    message = str(info.value)
    assert field in message, message
    assert value in message, message
