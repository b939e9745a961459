"""
cosmos_nodes.cdr and SerializedCoefficients read exactly what rclpy deserializes.

Random messages (sequence lengths, string lengths that move every later field's alignment)
are serialized by rclpy and read back both ways.
"""

from cosmos_interfaces.msg import DynamicCoefficients
from cosmos_nodes.cdr import Layout
from cosmos_nodes.conversions import coefficients_from_msg, SerializedCoefficients, task_from_msg
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

FIELDS = ('header.stamp.sec', 'header.stamp.nanosec', 'header.frame_id', 'n', 'q', 'j0',
          'lambda0', 'b_tilde', 'c_tilde', 'g', 'tip_pose.orientation.w', 'omega',
          'omega_tilde', 'task_revision', 'mode', 'position_d', 'rotation_d',
          'twist_duration_s', 'wrench_d', 'kv_orientation', 'k_vf', 'force_gains',
          'm_effective', 'zeta')


def field(msg, path: str):
    for part in path.split('.'):
        msg = getattr(msg, part)
    return msg


def random_coefficients(rng) -> DynamicCoefficients:
    msg = DynamicCoefficients()
    msg.header.stamp.sec = int(rng.integers(0, 2**31 - 1))
    msg.header.stamp.nanosec = int(rng.integers(0, 10**9))
    msg.header.frame_id = 'b' * int(rng.integers(0, 9))
    msg.n = int(rng.integers(0, 10))
    for name in SerializedCoefficients.ARRAYS:
        setattr(msg, name, rng.normal(size=int(rng.integers(0, 40))).tolist())
    msg.tip_pose.orientation.w = float(rng.normal())
    msg.task_revision = int(rng.integers(0, 2**32 - 1))
    msg.mode = int(rng.integers(0, 3))
    msg.twist_duration_s = float(rng.normal())
    msg.kv_orientation = float(rng.normal())
    msg.force_gains = int(rng.integers(0, 2))
    msg.m_effective = rng.normal(size=int(rng.integers(0, 4))).tolist()
    msg.zeta = float(rng.normal())
    return msg


def test_layout_reads_what_rclpy_deserializes():
    rng = np.random.default_rng(3)
    layout = Layout(DynamicCoefficients, FIELDS)
    for _ in range(100):
        data = serialize_message(random_coefficients(rng))
        expected = deserialize_message(data, DynamicCoefficients)
        got = layout.read(data)
        for path in FIELDS:
            value, reference = got[path], field(expected, path)
            if isinstance(value, np.ndarray):
                np.testing.assert_array_equal(value, np.asarray(reference, dtype=value.dtype))
            else:
                assert value == reference, path


def test_layout_of_joint_state_and_wrench():
    msg = JointState()
    msg.header.stamp.sec = 7
    msg.name = ['joint1', 'j2', 'a_longer_name']
    msg.position = [1.0, 2.0, 3.0]
    msg.effort = []
    got = Layout(JointState, ('header.stamp.sec', 'name', 'position', 'effort')).read(
        serialize_message(msg))
    assert got['header.stamp.sec'] == 7 and got['name'] == msg.name
    assert got['position'].tolist() == [1.0, 2.0, 3.0] and got['effort'].size == 0
    wrench = WrenchStamped()
    wrench.header.frame_id = 'finger'
    wrench.wrench.torque.z = -2.5
    got = Layout(WrenchStamped, ('header.frame_id', 'wrench.torque.z')).read(
        serialize_message(wrench))
    assert got == {'header.frame_id': 'finger', 'wrench.torque.z': -2.5}


def test_bytes_that_are_no_message_are_a_value_error():
    """Garbage on the topic: truncated, or lengths beyond the buffer (never struct.error)."""
    rng = np.random.default_rng(5)
    data = serialize_message(random_coefficients(rng))
    layout = Layout(DynamicCoefficients, FIELDS)
    cases = [data[:len(data) // 2], data[:6], data[:4] + b'\xff' * (len(data) - 4)]
    cases += [data[:4] + rng.integers(0, 256, size=260, dtype=np.uint8).tobytes()
              for _ in range(50)]
    refused = 0
    for garbage in cases:
        try:
            layout.read(garbage)
        except ValueError as err:
            assert 'not a serialized message' in str(err)
            refused += 1
    assert refused >= 3          # the truncated and the all-0xff ones at least


def test_unknown_field_is_named():
    with pytest.raises(ValueError, match='nope'):
        Layout(JointState, ('nope',))


def test_serialized_coefficients_match_the_message():
    rng = np.random.default_rng(4)
    msg = random_coefficients(rng)
    n = 6
    msg.n = n
    sizes = {'q': n, 'j0': 6 * n, 'lambda0': 36, 'b_tilde': n * (n - 1) // 2 * n,
             'c_tilde': n * n, 'g': n, 'omega': 36, 'omega_tilde': 36, 'k_f': 9, 'k_vf': 9,
             'k_m': 9, 'k_vm': 9, 'position_d': 3, 'rotation_d': 9, 'twist_d': 6,
             'accel_d': 6, 'wrench_d': 6}
    for name, size in sizes.items():
        setattr(msg, name, rng.normal(size=size).tolist())
    data = serialize_message(msg)
    view = SerializedCoefficients(data)
    stamp = msg.header.stamp
    assert (view.header.stamp.sec, view.header.stamp.nanosec) == (stamp.sec, stamp.nanosec)
    assert view.task_revision == msg.task_revision
    msg.twist_duration_s = abs(msg.twist_duration_s)
    view = SerializedCoefficients(serialize_message(msg))
    a, b = task_from_msg(view), task_from_msg(msg)
    for name in ('revision', 'mode', 'twist_duration_s', 'position_d', 'rotation_d',
                 'twist_d', 'accel_d', 'wrench_d'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    a, b = coefficients_from_msg(view, n), coefficients_from_msg(msg, n)
    for name in ('q', 'J0', 'Lambda0', 'B_tilde', 'C_tilde', 'g', 'Omega', 'Omega_tilde'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    for name in ('kp_position', 'kv_position', 'kp_orientation', 'kv_orientation', 'K_f',
                 'K_vf', 'K_m', 'K_vm', 'k_fdot', 'k_mdot'):
        np.testing.assert_array_equal(getattr(a.gains, name), getattr(b.gains, name))
    assert a.gains.K_f.shape == (3, 3) and a.gains.K_f[1, 2] == msg.k_f[5]    # row-major
    msg.j0 = [float('nan')] + list(msg.j0[1:])
    with pytest.raises(ValueError, match='coefficients.j0'):
        coefficients_from_msg(SerializedCoefficients(serialize_message(msg)), n)
