"""
cosmos_nodes.wire against rclpy's own serialization, both ways.

What a writer produces must be what rclpy deserializes into the same message (every other
subscriber of the graph's topics reads it so), and a reader must read what rclpy serializes.
Fast CDR leaves its padding bytes (and a few bytes after the last field) uninitialised, so
the bytes themselves are compared field by field, through the readers, not byte for byte.
"""

from __future__ import annotations

import math

from cosmos_nodes.wire import (JointStateWriter, read_joint_state, read_wrench,
                               WrenchWriter)
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

#: Joint name sets and frame ids of every length modulo 8 (the alignment cases).
NAMES = [(), ('j',), ('a', 'bb', 'ccc'), tuple(f'joint_{i}' for i in range(1, 7)),
         ('shoulder_pan', 'x' * 13)]
FRAMES = ['', 'a', 'ab', 'abc', 'base_link', 'position_servo', 'wrist_ft_sensor', 'finger']
STAMPS = [0, 1, 999_999_999, 1_000_000_000, 12_345_678_901_234, 2**31 * 10**9 - 1]


def same(a, b) -> bool:
    """Float sequences equal value for value, NaN equal to NaN."""
    a, b = list(a), list(b)
    return len(a) == len(b) and all(x == y or (math.isnan(x) and math.isnan(y))
                                    for x, y in zip(a, b))


def joint_state(names, frame, ns, rng, sizes) -> JointState:
    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 10**9)
    msg.header.frame_id = frame
    msg.name = list(names)
    msg.position, msg.velocity, msg.effort = (rng.normal(size=k).tolist() for k in sizes)
    return msg


@pytest.mark.parametrize('names', NAMES)
@pytest.mark.parametrize('frame', FRAMES)
def test_a_written_joint_state_is_what_rclpy_reads(names, frame):
    rng = np.random.default_rng(len(names) * 31 + len(frame))
    for ns in STAMPS:
        n = len(names)
        for sizes in ((n, n, n), (n, 0, 0), (0, 0, n), (0, n + 1, 2)):
            ref = joint_state(names, frame, ns, rng, sizes)
            data = JointStateWriter(names, frame).write(ns, ref.position, ref.velocity,
                                                        ref.effort)
            got = deserialize_message(data, JointState)
            assert (got.header.stamp.sec, got.header.stamp.nanosec) == divmod(ns, 10**9)
            assert got.header.frame_id == frame and list(got.name) == list(names)
            for field in ('position', 'velocity', 'effort'):
                assert same(getattr(got, field), getattr(ref, field)), field


@pytest.mark.parametrize('names', NAMES)
@pytest.mark.parametrize('frame', FRAMES)
def test_a_joint_state_rclpy_wrote_reads_back(names, frame):
    rng = np.random.default_rng(len(names) * 17 + len(frame))
    n = len(names)
    for sizes in ((n, n, n), (0, n, 0), (n + 2, 0, 1)):
        ref = joint_state(names, frame, 1_234_567_890_123, rng, sizes)
        ref.velocity = [float('nan')] * len(ref.velocity)
        got = read_joint_state(bytes(serialize_message(ref)))
        assert (got.header.stamp.sec, got.header.stamp.nanosec) == (1234, 567_890_123)
        assert got.header.frame_id == frame and got.name == tuple(names)
        for field in ('position', 'velocity', 'effort'):
            assert same(getattr(got, field), getattr(ref, field)), field


def test_joint_names_that_change_between_messages_are_read_afresh():
    # The reader keeps the last names it decoded; a message naming others must not get them.
    for names in (('a', 'b'), ('a', 'c'), ('a', 'b', 'c'), ('a', 'b')):
        data = JointStateWriter(names).write(5, [1.0] * len(names))
        assert read_joint_state(data).name == names


@pytest.mark.parametrize('frame', FRAMES)
def test_a_written_wrench_is_what_rclpy_reads_and_back(frame):
    rng = np.random.default_rng(len(frame))
    for ns in STAMPS:
        values = rng.normal(size=6) * 100.0
        got = deserialize_message(WrenchWriter(frame).write(ns, values), WrenchStamped)
        assert (got.header.stamp.sec, got.header.stamp.nanosec) == divmod(ns, 10**9)
        assert got.header.frame_id == frame
        f, t = got.wrench.force, got.wrench.torque
        assert same((f.x, f.y, f.z, t.x, t.y, t.z), values)
        ref = WrenchStamped()
        ref.header = got.header
        ref.wrench = got.wrench
        back = read_wrench(bytes(serialize_message(ref)))
        assert back.header.frame_id == frame and same(back.values, values)
        assert (back.header.stamp.sec, back.header.stamp.nanosec) == divmod(ns, 10**9)


def test_a_message_object_is_read_by_its_fields():
    ref = joint_state(NAMES[3], 'x', 42, np.random.default_rng(0), (6, 6, 6))
    got = read_joint_state(ref)
    assert got.name == tuple(ref.name) and same(got.position, ref.position)
    wrench = WrenchStamped()
    wrench.wrench.force.y, wrench.wrench.torque.x = 2.5, -1.0
    assert read_wrench(wrench).values == (0.0, 2.5, 0.0, -1.0, 0.0, 0.0)


def test_big_endian_cdr_is_read():
    # Another vendor's machine may write big-endian CDR: the encapsulation header says so.
    import struct
    body = struct.pack('>iI', 3, 7) + struct.pack('>I', 2) + b'a\0' + b'\0\0'
    body += struct.pack('>I', 0) + b'\0' * 0      # no names
    body += struct.pack('>I', 2) + b'\0' * (-(len(body) + 4) % 8)
    body += struct.pack('>2d', 1.5, -2.0) + struct.pack('>II', 0, 0)
    got = read_joint_state(b'\x00\x00\x00\x00' + body)
    assert (got.header.stamp.sec, got.header.stamp.nanosec, got.header.frame_id) == (3, 7, 'a')
    assert got.position == (1.5, -2.0) and got.velocity == () and got.effort == ()


@pytest.mark.parametrize('data', [b'', b'\x00\x01', b'\x01\x01\x00\x00' + b'\0' * 40,
                                  b'\x00\x01\x00\x00' + b'\xff' * 12,
                                  b'\x00\x01\x00\x00' + b'\0' * 8 + b'\x05\0\0\0ab',
                                  b'\x00\x01\x00\x00' + b'\0' * 12 + b'\0\0\0\x7f'])
def test_bytes_that_are_no_message_raise_value_error(data):
    for read in (read_joint_state, read_wrench):
        with pytest.raises(ValueError):
            read(data)


def test_a_truncated_message_raises_value_error():
    data = JointStateWriter(NAMES[3]).write(9, [0.5] * 6, [0.1] * 6, [0.0] * 6)
    for cut in (10, 40, len(data) - 1):
        with pytest.raises(ValueError):
            read_joint_state(data[:cut])
    wrench = WrenchWriter('base_link').write(9, [1.0] * 6)
    with pytest.raises(ValueError):
        read_wrench(wrench[:-1])
