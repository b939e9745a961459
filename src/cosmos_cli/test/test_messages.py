"""
cosmos_cli.messages: every message type of the graph to YAML and back, and its refusals.

Each type is filled with values in every field (cosmos_nodes.topics.TOPIC_TYPES, the
services' requests and responses, the parameter messages), written as YAML, read back, and
compared with the original by the message class's own equality (every field).
"""

from __future__ import annotations

from cosmos_cli.messages import (check_field, field, from_plain, from_yaml, message_class,
                                 to_plain, to_yaml, type_name)
from cosmos_nodes.topics import TOPIC_TYPES
import numpy as np
import pytest
from rcl_interfaces.msg import Parameter, ParameterValue
from rosidl_parser.definition import AbstractNestedType, AbstractString, NamespacedType
from std_srvs.srv import Trigger
import yaml

TYPES = sorted({*TOPIC_TYPES.values(), Trigger.Request, Trigger.Response, Parameter,
                ParameterValue}, key=lambda c: type_name(c))


def filled(cls, rng):
    """Return a ``cls`` with a value in every field (sequences of two elements)."""
    import importlib
    msg = cls()
    for (name, _), slot in zip(cls.get_fields_and_field_types().items(), cls.SLOT_TYPES):
        setattr(msg, name, _value(slot, rng, importlib))
    return msg


def _value(slot, rng, importlib):
    if isinstance(slot, NamespacedType):
        return filled(getattr(importlib.import_module('.'.join(slot.namespaces)), slot.name),
                      rng)
    if isinstance(slot, AbstractNestedType):
        count = getattr(slot, 'size', None) or 2
        return [_value(slot.value_type, rng, importlib) for _ in range(count)]
    if isinstance(slot, AbstractString):
        return f'text {rng.integers(1000)}'
    name = slot.typename
    if name == 'boolean':
        return bool(rng.integers(2))
    if name in ('float', 'double'):
        return float(np.float32(rng.normal())) if name == 'float' else float(rng.normal())
    if name in ('octet', 'uint8', 'char'):
        return int(rng.integers(256)) if name != 'octet' else bytes([rng.integers(256)])
    return int(rng.integers(100))


@pytest.mark.parametrize('cls', TYPES, ids=lambda c: type_name(c))
def test_every_type_goes_to_yaml_and_back_unchanged(cls):
    original = filled(cls, np.random.default_rng(7))
    text = to_yaml(original)
    back = from_yaml(cls, text)
    assert back == original, text
    assert back is not original and type(back) is cls
    assert yaml.safe_load(text) == to_plain(original)


def test_the_format_is_ros2_topic_echos():
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.stamp.sec, msg.header.frame_id = 3, 'base_link'
    msg.name, msg.position = ['joint_1'], [0.5]
    assert to_yaml(msg) == ('header:\n  stamp:\n    sec: 3\n    nanosec: 0\n'
                            '  frame_id: base_link\nname:\n- joint_1\nposition:\n- 0.5\n'
                            'velocity: []\neffort: []\n')
    assert field(msg, 'header.stamp') == {'sec': 3, 'nanosec': 0}
    assert field(msg, 'position.0') == 0.5
    for good in ('header.stamp.sec', 'position.0', 'name'):
        check_field(JointState, good)
    for bad, part in (('header.stamps', "'stamps' is not a field of std_msgs/msg/Header"),
                      ('position.x', "'x' is not a field"), ('name.0.y', "'y' is not a field")):
        with pytest.raises(ValueError) as err:
            check_field(JointState, bad)
        assert part in str(err.value)


def test_a_partial_mapping_leaves_the_other_fields_at_their_defaults():
    from geometry_msgs.msg import WrenchStamped
    msg = from_yaml(WrenchStamped, '{header: {frame_id: base_link}, wrench: {force: {z: -2}}}')
    assert msg.header.frame_id == 'base_link' and msg.wrench.force.z == -2.0
    assert msg.wrench.force.x == 0.0 and msg.header.stamp.sec == 0
    assert from_yaml(Trigger.Request, '') == Trigger.Request()


@pytest.mark.parametrize('text, message', [
    ('{wrench: {forse: {x: 1}}}', "field 'wrench.forse': not a field of geometry_msgs/msg/Wrench"),
    ('{wrench: {force: {x: one}}}', "field 'wrench.force.x' = 'one': expected a number"),
    ('{header: {stamp: {sec: 1.5}}}', "field 'header.stamp.sec' = 1.5: expected an integer"),
    ('{header: {frame_id: 3}}', "field 'header.frame_id' = 3: expected a string"),
    ('{header: 3}', 'header = 3: expected a mapping of std_msgs/msg/Header fields'),
    ('[1, 2', 'not YAML'),
])
def test_a_bad_field_or_value_is_named(text, message):
    from geometry_msgs.msg import WrenchStamped
    with pytest.raises(ValueError) as err:
        from_yaml(WrenchStamped, text)
    assert message in str(err.value)


def test_types_by_name():
    from geometry_msgs.msg import WrenchStamped
    assert message_class('geometry_msgs/msg/WrenchStamped') is WrenchStamped
    assert message_class('geometry_msgs/WrenchStamped') is WrenchStamped
    assert message_class('std_srvs/srv/Trigger') is Trigger
    for bad in ('geometry_msgs/msg/Nope', 'nope/msg/X', 'WrenchStamped'):
        with pytest.raises(ValueError) as err:
            message_class(bad)
        assert repr(bad) in str(err.value)
    with pytest.raises(ValueError):
        from_plain(WrenchStamped, {'wrench': {'force': [1, 2, 3]}})
