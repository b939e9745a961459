"""
The largest message each input takes, judged from its serialized size before it is read.

Why (docs/safety.md, 'Bounded inputs'): rclpy builds a Python object of every field of a
message it delivers, and a node then checks what it got; a nav_msgs/Path of 200000 poses
(14 MB) took the commander 14 s to convert before any check could refuse it. So every
input of every node has a largest message, and a sample of more bytes is refused from its
length alone, naming the topic, the size and the limit, before a byte of it is read.

The limit is computed, not written down: ``max_serialized_size`` walks the message type's
rosidl description (``SLOT_TYPES``, as cosmos_nodes.cdr does) and returns the exact largest
plain-CDR (XCDR1) size of a message whose unbounded sequences hold at most the given
counts and whose strings at most the given bytes (UTF-8, the terminating NUL not counted).
Fixed-size types (WrenchStamped, TaskSpec) are bounded by their strings alone; a
JointState by the robot's joint count; a DynamicCoefficients by the sizes of its arrays for
that count (conversions.coefficient_sizes); a Path by a number of poses and a
DiagnosticStatus by a number of values and a length of text (parameters). A sequence with
no count is an error: no input is unbounded. ``input_limit`` is the rule the nodes call.
"""

from __future__ import annotations

from dataclasses import dataclass
import importlib
import struct
from typing import Dict, Mapping, Optional

from cosmos_nodes.conversions import coefficient_sizes
from rosidl_parser.definition import (AbstractNestedType, AbstractString, AbstractWString,
                                      Array, BasicType, BoundedSequence, BoundedString,
                                      NamespacedType)

#: The size of each primitive in CDR, bytes (its alignment too).
_SIZES = {'boolean': 1, 'octet': 1, 'char': 1, 'uint8': 1, 'int8': 1, 'uint16': 2,
          'int16': 2, 'uint32': 4, 'int32': 4, 'uint64': 8, 'int64': 8, 'float': 4,
          'double': 8}
_HEADER = 4             # the encapsulation header before the CDR body, bytes

# The largest message is the one with every string and every sequence at its bound: each
# step of the layout (align the offset up, add a size) is non-decreasing in the offset, so
# a longer string or sequence never ends the message earlier. The walk follows that
# message's offset; an element's walk depends only on the offset modulo 8 (the largest
# alignment), so once two elements end at the same residue, each further one adds the same.


def _align(pos: int, size: int) -> int:
    return pos + (-pos % size)


def _message_class(namespaced: NamespacedType):
    return getattr(importlib.import_module('.'.join(namespaced.namespaces)), namespaced.name)


class _Walk:
    """The walk of one message type with its bounds (``max_serialized_size``)."""

    def __init__(self, strings: int, bounds: Mapping[str, int]) -> None:
        self.strings = strings
        self.bounds = bounds
        self.used: set = set()

    def message(self, msg_cls, pos: int, prefix: str) -> int:
        for name, slot in zip(msg_cls.get_fields_and_field_types(), msg_cls.SLOT_TYPES):
            pos = self.slot(slot, pos, prefix + name)
        return pos

    def bound(self, path: str, default: int) -> int:
        if path in self.bounds:
            self.used.add(path)
            return int(self.bounds[path])
        return default

    def slot(self, slot, pos: int, path: str) -> int:
        if isinstance(slot, BasicType):
            size = _SIZES[slot.typename]
            return _align(pos, size) + size
        if isinstance(slot, AbstractWString):
            raise ValueError(f'{path}: wide strings are not supported')
        if isinstance(slot, AbstractString):
            length = self.bound(path, self.strings)
            if isinstance(slot, BoundedString):
                length = min(length, slot.maximum_size)
            return _align(pos, 4) + 4 + length + 1      # count, bytes, NUL
        if isinstance(slot, NamespacedType):
            return self.message(_message_class(slot), pos, path + '.')
        if not isinstance(slot, AbstractNestedType):
            raise ValueError(f'{path}: {type(slot).__name__} is not supported')
        if isinstance(slot, Array):
            count = slot.size
        else:
            if path not in self.bounds and not isinstance(slot, BoundedSequence):
                raise ValueError(f'{path}: a sequence with no bound on its length')
            count = self.bound(path, getattr(slot, 'maximum_size', 0))
            if isinstance(slot, BoundedSequence):
                count = min(count, slot.maximum_size)
            pos = _align(pos, 4) + 4                    # the count
        value = slot.value_type
        if isinstance(value, BasicType):
            size = _SIZES[value.typename]
            return _align(pos, size) + size * count if count else pos
        # a message element's fields are named after the sequence, a string element 'name[]'
        element = path if isinstance(value, NamespacedType) else path + '[]'
        start = None                                    # where the last element began
        for done in range(count):
            if start is not None and pos % 8 == start % 8:
                return pos + (pos - start) * (count - done)     # periodic from here on
            start, pos = pos, self.slot(value, pos, element)
        return pos


def max_serialized_size(msg_cls, strings: int, bounds: Optional[Mapping[str, int]] = None
                        ) -> int:
    """
    Return the largest serialized (plain CDR) size of a ``msg_cls`` message, bytes.

    ``strings``: the most bytes of a string (UTF-8, without its NUL); ``bounds``: field path
    -> the most elements of that unbounded sequence, or the most bytes of that string
    (instead of ``strings``); the fields of a sequence's elements are named after it
    ('poses.header.frame_id', 'values.value'). ValueError: a sequence without a bound, or a
    bound naming no field.
    """
    walk = _Walk(int(strings), dict(bounds or {}))
    size = _HEADER + walk.message(msg_cls, 0, '')
    unused = set(walk.bounds) - walk.used
    if unused:
        raise ValueError(f'{msg_cls.__name__}: no string or sequence {sorted(unused)}')
    return size


def type_name(msg_cls) -> str:
    """Return 'package/Type' of a message class (e.g. 'sensor_msgs/JointState')."""
    return f'{msg_cls.__module__.split(".")[0]}/{msg_cls.__name__}'


def sequence_bounds(msg_cls, joints: int, params: Mapping) -> Dict[str, int]:
    """
    Return the ``bounds`` of max_serialized_size for an input of type ``msg_cls``.

    ``joints``: the robot's joint count; ``params``: the node's parameters
    (max_path_poses, max_status_values, max_text_bytes: parameters.input_size_specs).
    ValueError for a type no node takes.
    """
    name = type_name(msg_cls)
    if name in ('geometry_msgs/WrenchStamped', 'geometry_msgs/PoseStamped',
                'cosmos_interfaces/TaskSpec'):
        return {}
    if name == 'sensor_msgs/JointState':
        return {field: joints for field in ('name', 'position', 'velocity', 'effort')}
    if name == 'cosmos_interfaces/DynamicCoefficients':
        return coefficient_sizes(joints)
    if name == 'nav_msgs/Path':
        return {'poses': int(params['max_path_poses'])}
    if name == 'diagnostic_msgs/DiagnosticStatus':
        text = int(params['max_text_bytes'])
        return {'values': int(params['max_status_values']), 'message': text,
                'values.value': text}
    raise ValueError(f'{name}: no size bound for this type')


@dataclass(frozen=True)
class SizeLimit:
    """The largest serialized message of one input (``limit`` bytes; ``what``: its bound)."""

    topic: str
    limit: int
    what: str

    def problem(self, size: int) -> Optional[str]:
        """Return why a sample of ``size`` bytes is refused (None: it is within the limit)."""
        if size <= self.limit:
            return None
        return (f'{self.topic}: {size} bytes, beyond the limit of {self.limit} bytes '
                f'({self.what}); refused before it is read')


def input_limit(topic: str, msg_cls, joints: int, params: Mapping) -> SizeLimit:
    """Return the SizeLimit of the input ``topic`` of type ``msg_cls`` (module docstring)."""
    bounds = sequence_bounds(msg_cls, joints, params)
    strings = int(params['max_string_bytes'])
    limit = max_serialized_size(msg_cls, strings, bounds)
    parts = [f'{type_name(msg_cls)}']
    counts = {k: v for k, v in bounds.items() if '.' not in k and k != 'message'}
    if 'poses' in counts:
        parts.append(f"{counts['poses']} poses (max_path_poses)")
    elif 'values' in counts:
        parts.append(f"{counts['values']} values (max_status_values), text of "
                     f"{bounds['message']} bytes (max_text_bytes)")
    elif counts:
        parts.append(f'{joints} joints')
    parts.append(f'strings of {strings} bytes (max_string_bytes)')
    return SizeLimit(topic, limit, ', '.join(parts))


def header_stamp_ns(data) -> int:
    """
    Return the header stamp (ns) of serialized bytes of a type whose first field is a Header.

    Read from the first 12 bytes only, for a refusal to name the message it refuses; 0 for
    bytes too short or not plain CDR.
    """
    if len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        return 0
    sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
    return sec * 1_000_000_000 + nanosec


def clip_text(text: str, max_bytes: int) -> str:
    """Return ``text`` cut to at most ``max_bytes`` bytes of UTF-8 (marked '...' when cut)."""
    raw = text.encode()
    if len(raw) <= max_bytes:
        return text
    return raw[:max(0, max_bytes - 3)].decode(errors='ignore') + '...'
