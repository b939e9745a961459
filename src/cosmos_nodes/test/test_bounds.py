"""
cosmos_nodes.bounds: the largest message of each input, against real serialized messages.

Every limit is compared with the length rclpy's serializer gives the largest message the
bounds allow (every string and every sequence at its bound): equal, and one byte, one
element or a longer string (beyond the padding it may fill) more is beyond it. For small
bounds every message within them is serialized, and the largest is the limit (the layout's
offsets only grow with a string or a sequence).
"""

import itertools

from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.bounds import (clip_text, header_stamp_ns, input_limit, max_serialized_size,
                                 SizeLimit)
from cosmos_nodes.conversions import coefficient_sizes
from cosmos_nodes.parameter_tables import commander_specs
from cosmos_nodes.parameters import input_size_specs
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

#: The defaults of the parameters that bound the inputs (the tables').
DEFAULTS = {s.name: s.default for s in input_size_specs()}
DEFAULTS['max_path_poses'] = next(s.default for s in commander_specs(load_robot())
                                  if s.name == 'max_path_poses')
L = DEFAULTS['max_string_bytes']
#: A string longer than L by more than the padding after it can take up (CDR aligns to 8).
LONGER = L + 8
N = 6                       # the PUMA's joints


def text(length: int) -> str:
    return 'x' * length


def joint_state(n: int, strings: int) -> JointState:
    msg = JointState(name=[text(strings)] * n, position=[0.1] * n, velocity=[0.2] * n,
                     effort=[0.3] * n)
    msg.header.frame_id = text(strings)
    return msg


def wrench(strings: int) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = text(strings)
    return msg


def path(poses: int, strings: int) -> Path:
    msg = Path()
    msg.header.frame_id = text(strings)
    pose = PoseStamped()
    pose.header.frame_id = text(strings)
    msg.poses = [pose] * poses
    return msg


def status(values: int, strings: int, text_bytes: int) -> DiagnosticStatus:
    return DiagnosticStatus(name=text(strings), message=text(text_bytes),
                            hardware_id=text(strings),
                            values=[KeyValue(key=text(strings), value=text(text_bytes))] * values)


def coefficients(n: int, strings: int, extra: int = 0) -> DynamicCoefficients:
    msg = DynamicCoefficients()
    msg.header.frame_id = text(strings)
    for i, (field, size) in enumerate(coefficient_sizes(n).items()):
        setattr(msg, field, [0.5] * (size + (extra if i == 0 else 0)))
    return msg


def task(strings: int) -> TaskSpec:
    msg = TaskSpec()
    msg.header.frame_id = text(strings)
    return msg


def size(msg) -> int:
    return len(serialize_message(msg))


@pytest.mark.parametrize('msg_type, largest, larger', [
    (JointState, joint_state(N, L), [joint_state(N, LONGER), joint_state(N + 1, L)]),
    (WrenchStamped, wrench(L), [wrench(LONGER)]),
    (PoseStamped, path(1, L).poses[0], [path(1, LONGER).poses[0]]),
    (TaskSpec, task(L), [task(LONGER)]),
    (DynamicCoefficients, coefficients(N, L), [coefficients(N, LONGER), coefficients(N, L, 1)]),
    (Path, path(DEFAULTS['max_path_poses'], L),
     [path(DEFAULTS['max_path_poses'] + 1, L), path(DEFAULTS['max_path_poses'], LONGER)]),
    (DiagnosticStatus, status(DEFAULTS['max_status_values'], L, DEFAULTS['max_text_bytes']),
     [status(DEFAULTS['max_status_values'] + 1, L, DEFAULTS['max_text_bytes']),
      status(DEFAULTS['max_status_values'], L, DEFAULTS['max_text_bytes'] + 1)]),
])
def test_the_limit_is_the_largest_message_and_one_byte_or_element_more_is_refused(
        msg_type, largest, larger):
    limit = input_limit('/an/input', msg_type, N, DEFAULTS)
    assert size(largest) == limit.limit
    assert limit.problem(size(largest)) is None and limit.problem(limit.limit + 1) is not None
    for msg in larger:
        refused = limit.problem(size(msg))
        assert refused is not None and refused.startswith(
            f'/an/input: {size(msg)} bytes, beyond the limit of {limit.limit} bytes')


def test_the_limit_is_the_largest_of_every_message_within_small_bounds():
    """Every JointState and Path with strings of 0..3 bytes and up to 2 elements."""
    bounds = {'name': 2, 'position': 2, 'velocity': 2, 'effort': 2}
    sizes = []
    for frame, count in itertools.product(range(4), range(3)):
        for names in itertools.product(range(4), repeat=count):
            for counts in itertools.product(range(3), repeat=3):
                msg = JointState(name=[text(k) for k in names], position=[0.0] * counts[0],
                                 velocity=[0.0] * counts[1], effort=[0.0] * counts[2])
                msg.header.frame_id = text(frame)
                sizes.append(size(msg))
    assert max(sizes) == max_serialized_size(JointState, 3, bounds)
    sizes = []
    for frame, count in itertools.product(range(4), range(3)):
        for frames in itertools.product(range(4), repeat=count):
            msg = Path(poses=[PoseStamped() for _ in frames])
            msg.header.frame_id = text(frame)
            for pose, k in zip(msg.poses, frames):
                pose.header.frame_id = text(k)
            sizes.append(size(msg))
    assert max(sizes) == max_serialized_size(Path, 3, {'poses': 2})


def test_a_string_of_its_own_bound_and_the_errors_name_the_field():
    largest = DiagnosticStatus(name=text(8), message=text(100), hardware_id=text(8),
                               values=[KeyValue(key=text(8), value=text(50))])
    assert size(largest) == max_serialized_size(
        DiagnosticStatus, 8, {'values': 1, 'message': 100, 'values.value': 50})
    with pytest.raises(ValueError, match='poses: a sequence with no bound'):
        max_serialized_size(Path, 8)
    with pytest.raises(ValueError, match=r"no string or sequence \['pose'\]"):
        max_serialized_size(Path, 8, {'poses': 1, 'pose': 3})
    with pytest.raises(ValueError, match='nav_msgs/Odometry: no size bound'):
        input_limit('/odom', Odometry, N, DEFAULTS)


def test_a_refusal_names_the_topic_the_size_the_limit_and_its_bound():
    limit = input_limit('/task_commander/path', Path, N, DEFAULTS)
    assert limit == SizeLimit('/task_commander/path', limit.limit,
                              f'nav_msgs/Path, {DEFAULTS["max_path_poses"]} poses '
                              f'(max_path_poses), strings of {L} bytes (max_string_bytes)')
    assert limit.problem(limit.limit + 1) == (
        f'/task_commander/path: {limit.limit + 1} bytes, beyond the limit of {limit.limit} '
        f'bytes ({limit.what}); refused before it is read')


def test_the_stamp_of_a_refused_message_and_a_clipped_text():
    msg = wrench(3)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 12, 345
    assert header_stamp_ns(serialize_message(msg)) == 12_000_000_345
    assert header_stamp_ns(b'\x00\x01') == 0 and header_stamp_ns(b'\x07' * 20) == 0
    assert clip_text('abc', 3) == 'abc'
    assert clip_text('abcdef', 5) == 'ab...' and len(clip_text('é' * 10, 6).encode()) <= 6
