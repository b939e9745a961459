"""
Messages <-> numpy (cosmos_nodes.conversions), without rclpy.init.

Every rejected input must raise ValueError naming the message field and the bad value, so
that a user can see from the log line alone what to fix.
"""

import math
import re

from conftest import controller_model
from cosmos_control import DEFAULT_FORCE_DESIGN, DEFAULT_GAINS, Mode, resolve_gains
from cosmos_description import load_robot
from cosmos_interfaces.msg import TaskSpec
from cosmos_nodes.conversions import (coefficients_from_msg, coefficients_to_msg, decode_task,
                                      GAIN_FIELDS, hold_task_msg, task_from_msg)
from geometry_msgs.msg import Quaternion
import numpy as np
import pytest
from sensor_msgs.msg import JointState

Q0 = load_robot().home_q


def contact_task() -> TaskSpec:
    """Return a valid contact task: force along -z of R0 (z_f = -z), free motion in x, y."""
    msg = TaskSpec()
    msg.mode = TaskSpec.MODE_CONTACT
    msg.force_frame = Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)   # R_f = rot_x(pi)
    msg.sigma_f = [1, 1, 0]
    msg.moment_frame = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
    msg.sigma_r = [1, 1, 1]
    msg.pose_d.position.x, msg.pose_d.position.y, msg.pose_d.position.z = 0.5, -0.1, 0.3
    msg.pose_d.orientation = Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)
    msg.twist_d.linear.x = 0.02
    msg.accel_d.angular.z = 0.1
    msg.wrench_d.force.z = -10.0
    return msg


def all_gains(msg: TaskSpec, value: float = 2.0) -> TaskSpec:
    msg.use_gains = True
    for name in GAIN_FIELDS:
        setattr(msg.gains, name, value)
    return msg


def field_and_value(message: str, field: str, value: str) -> bool:
    """Tell whether `message` names `field` and contains `value` as a separate token."""
    return field in message and re.search(rf'(?<![\w.]){re.escape(value)}(?![\w])',
                                          message) is not None


# ------------------------------------------------------------------------- decode_task

def test_valid_contact_task_decodes():
    task = decode_task(contact_task())
    assert task.mode is Mode.CONTACT
    Omega, Omega_tilde = task.spec.Omega, task.spec.Omega_tilde
    np.testing.assert_allclose(Omega + Omega_tilde, np.eye(6), atol=1e-12)
    # force control along z of R0 only (z_f = -z: the projection z z^T is the same)
    np.testing.assert_allclose(Omega_tilde[:3, :3], np.diag([0.0, 0.0, 1.0]), atol=1e-12)
    np.testing.assert_allclose(Omega_tilde[3:, 3:], np.zeros((3, 3)), atol=1e-12)
    np.testing.assert_allclose(task.position_d, [0.5, -0.1, 0.3])
    np.testing.assert_allclose(task.rotation_d, np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    np.testing.assert_allclose(task.twist_d, [0.02, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(task.accel_d, [0, 0, 0, 0, 0, 0.1])
    np.testing.assert_allclose(task.wrench_d, [0, 0, -10.0, 0, 0, 0])
    assert task.gains is None


@pytest.mark.parametrize('mode, name', [(TaskSpec.MODE_FREE_MOTION, 'free_motion'),
                                        (TaskSpec.MODE_IMPACT_TRANSITION, 'impact_transition'),
                                        (TaskSpec.MODE_CONTACT, 'contact')])
def test_mode_names(mode, name):
    msg = contact_task()
    msg.mode = mode
    assert decode_task(msg).mode.label == name and decode_task(msg).mode == mode


def test_gains_are_used_only_when_asked_for():
    msg = contact_task()
    msg.gains.k_f = 0.0             # ignored: use_gains is false
    assert decode_task(msg).gains is None
    gains = decode_task(all_gains(contact_task(), 3.5)).gains
    assert gains == dict.fromkeys(GAIN_FIELDS, 3.5)


def _set(path: str, value):
    """Return a function setting the attribute at dotted `path` of a message to `value`."""
    def apply(msg):
        *parents, last = path.split('.')
        target = msg
        for parent in parents:
            target = getattr(target, parent)
        setattr(target, last, value)
    return apply


NAN = float('nan')
BAD_FIELDS = [
    # (change, field named in the message, value named in the message)
    (_set('mode', 7), 'task_spec.mode', '7'),
    (_set('force_frame', Quaternion(x=0.0, y=0.0, z=0.0, w=0.5)), 'task_spec.force_frame',
     '0.5'),
    (_set('moment_frame', Quaternion(x=0.0, y=2.0, z=0.0, w=0.0)), 'task_spec.moment_frame',
     '2'),
    (_set('pose_d.orientation', Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)),
     'task_spec.pose_d.orientation', '0'),
    (_set('pose_d.position.y', NAN), 'task_spec.pose_d.position', 'nan'),
    (_set('twist_d.angular.z', NAN), 'task_spec.twist_d', 'nan'),
    (_set('accel_d.linear.x', NAN), 'task_spec.accel_d', 'nan'),
    (_set('wrench_d.torque.x', NAN), 'task_spec.wrench_d', 'nan'),
    (_set('sigma_f', [1, 1, 2]), 'sigma_f', '2'),
    (_set('sigma_r', [0, 3, 1]), 'sigma_r', '3'),
]


@pytest.mark.parametrize('change, field, value', BAD_FIELDS,
                         ids=[f'{field}={value}' for _, field, value in BAD_FIELDS])
def test_bad_field_is_rejected_naming_field_and_value(change, field, value):
    msg = contact_task()
    change(msg)
    with pytest.raises(ValueError) as err:
        decode_task(msg)
    assert field_and_value(str(err.value), field, value), str(err.value)


@pytest.mark.parametrize('name, value', [('kp_position', 0.0), ('k_vf', -1.0),
                                         ('kv_orientation', NAN), ('k_vm', math.inf)])
def test_non_positive_gain_is_rejected_when_used(name, value):
    msg = all_gains(contact_task())
    setattr(msg.gains, name, value)
    with pytest.raises(ValueError) as err:
        decode_task(msg)
    text = str(err.value)
    assert f'task_spec.gains.{name} = {value}' in text, text
    # Stiffness/damping of eq. 9 must be > 0; the force gains of eq. 22 may be 0.
    assert ('> 0' if name.startswith(('kp_', 'kv_')) else '>= 0') in text, text


@pytest.mark.parametrize('name', ['k_f', 'k_vf', 'k_m', 'k_vm'])
def test_zero_force_gain_is_accepted_as_the_node_parameters_allow(name):
    msg = all_gains(contact_task())
    setattr(msg.gains, name, 0.0)
    assert decode_task(msg).gains[name] == 0.0


def test_hold_task_holds_the_given_pose(urdf_path):
    osm = controller_model(urdf_path)
    position, rotation = osm.contact_pose(Q0)
    task = decode_task(hold_task_msg(position, rotation))
    assert task.mode is Mode.FREE_MOTION
    np.testing.assert_allclose(task.position_d, position, atol=1e-12)
    np.testing.assert_allclose(task.rotation_d, rotation, atol=1e-9)
    np.testing.assert_allclose(task.twist_d, np.zeros(6))
    np.testing.assert_allclose(task.wrench_d, np.zeros(6))


# --------------------------------------------------------------- coefficients_from_msg

@pytest.fixture(scope='module')
def coefficients(urdf_path):
    osm = controller_model(urdf_path)
    return osm.compute(Q0)


def designed_gains(coeffs):
    parameters = {**DEFAULT_GAINS, **DEFAULT_FORCE_DESIGN, 'force_gains': 'designed'}
    return resolve_gains(parameters, decode_task(contact_task()), coeffs.Lambda0_inv, 0.005)


def coefficients_msg(coeffs):
    task = decode_task(contact_task())
    return coefficients_to_msg(coeffs, task, task.spec.Omega, task.spec.Omega_tilde,
                               3, JointState().header.stamp, designed_gains(coeffs))


def test_coefficients_round_trip(coefficients):
    msg = coefficients_msg(coefficients)
    arrays = coefficients_from_msg(msg, 6)
    task = decode_task(contact_task())
    for name in ('q', 'J0', 'Lambda0', 'B_tilde', 'C_tilde', 'g'):
        np.testing.assert_array_equal(getattr(arrays, name), getattr(coefficients, name),
                                      err_msg=name)
    np.testing.assert_array_equal(arrays.Omega, task.spec.Omega)
    np.testing.assert_array_equal(arrays.Omega_tilde, task.spec.Omega_tilde)
    assert arrays.B_tilde.shape == (6, 15)
    gains = designed_gains(coefficients)
    for name in ('K_f', 'K_vf', 'K_m', 'K_vm', 'kp_position', 'kv_orientation', 'k_fdot'):
        np.testing.assert_array_equal(getattr(arrays.gains, name), getattr(gains, name))
    # the design travels with them: what a user reads off /dynamics/coefficients
    assert msg.force_gains == msg.FORCE_GAINS_DESIGNED
    np.testing.assert_array_equal(msg.m_effective, gains.design.m_effective)
    assert (msg.k_zf, msg.omega_n, msg.zeta) == (gains.design.k_zf, gains.design.omega_design,
                                                 gains.design.zeta)


def test_coefficients_wrong_n_rejected(coefficients):
    msg = coefficients_msg(coefficients)
    with pytest.raises(ValueError) as err:
        coefficients_from_msg(msg, 7)
    assert field_and_value(str(err.value), 'coefficients.n', '6'), str(err.value)
    msg.n = 5
    with pytest.raises(ValueError) as err:
        coefficients_from_msg(msg, 6)
    assert field_and_value(str(err.value), 'coefficients.n', '5'), str(err.value)


@pytest.mark.parametrize('field', ['q', 'j0', 'lambda0', 'b_tilde', 'c_tilde', 'g', 'omega',
                                   'omega_tilde', 'k_f', 'k_vm'])
def test_coefficients_wrong_length_rejected(coefficients, field):
    msg = coefficients_msg(coefficients)
    values = list(getattr(msg, field))
    setattr(msg, field, values[:-1])
    with pytest.raises(ValueError) as err:
        coefficients_from_msg(msg, 6)
    text = str(err.value)
    assert field_and_value(text, f'coefficients.{field}', str(len(values) - 1)), text
    assert str(len(values)) in text, text


@pytest.mark.parametrize('field', ['q', 'j0', 'lambda0', 'b_tilde', 'c_tilde', 'g', 'omega',
                                   'omega_tilde', 'k_vf', 'kp_position', 'k_mdot'])
def test_coefficients_nan_rejected(coefficients, field):
    msg = coefficients_msg(coefficients)
    if isinstance(getattr(msg, field), float):
        setattr(msg, field, NAN)
    else:
        values = list(getattr(msg, field))
        values[len(values) // 2] = NAN
        setattr(msg, field, values)
    with pytest.raises(ValueError) as err:
        coefficients_from_msg(msg, 6)
    assert field_and_value(str(err.value), f'coefficients.{field}', 'nan'), str(err.value)


@pytest.mark.parametrize('field,name', [('j0', 'J0'), ('lambda0', 'Lambda0'),
                                        ('b_tilde', 'B_tilde'), ('c_tilde', 'C_tilde'),
                                        ('g', 'g'), ('omega_tilde', 'Omega_tilde')])
def test_coefficients_beyond_the_models_bounds_rejected(urdf_path, coefficients, field, name):
    """A huge but finite entry did not come from the model: named with its bound."""
    bounds = controller_model(urdf_path).coefficient_bounds()
    msg = coefficients_msg(coefficients)
    assert coefficients_from_msg(msg, 6, bounds) is not None      # the real ones pass
    values = list(getattr(msg, field))
    values[1] = 1e12
    setattr(msg, field, values)
    coefficients_from_msg(msg, 6)                                 # no bounds: finite is all
    with pytest.raises(ValueError) as err:
        coefficients_from_msg(msg, 6, bounds)
    text = str(err.value)
    assert text.startswith(f'coefficients.{name}[') and '1e+12' in text, text
    assert 'beyond the largest value' in text, text


def test_the_task_travels_decoded_with_the_coefficients(coefficients):
    """What a servo needs of the task in force, in the coefficients; checked on arrival."""
    msg = coefficients_msg(coefficients)
    task = decode_task(contact_task())
    got = task_from_msg(msg)
    assert (got.revision, got.mode, got.twist_duration_s) == (3, Mode.CONTACT, 0.0)
    for name in ('position_d', 'rotation_d', 'twist_d', 'accel_d', 'wrench_d'):
        np.testing.assert_array_equal(getattr(got, name), getattr(task, name), err_msg=name)
    msg.mode = 7
    with pytest.raises(ValueError, match=r'coefficients.mode = 7: must be one of \[0, 1, 2\]'):
        task_from_msg(msg)
    msg = coefficients_msg(coefficients)
    msg.rotation_d = list(msg.rotation_d)[:8]
    with pytest.raises(ValueError, match='coefficients.rotation_d has 8 values: expected 9'):
        task_from_msg(msg)
    msg = coefficients_msg(coefficients)
    msg.twist_duration_s = -1.0
    with pytest.raises(ValueError, match='coefficients.twist_duration_s = -1.0'):
        task_from_msg(msg)
