"""
Read chosen fields of a serialized (CDR) ROS 2 message without building its Python object.

rclpy turns every received message into Python objects, nested message by nested message;
for /dynamics/coefficients (which carries the whole TaskSpec) that costs more than a servo's
control computation (scripts/benchmark). A servo subscribes to it raw and reads the arrays
and scalars it needs straight from the bytes: numpy views of the float64 sequences, no copy.

The layout is compiled once per message type from its rosidl type description
(``SLOT_TYPES``), so it follows the .msg files: primitives, strings, fixed arrays and
sequences of primitives or strings, nested messages. Plain CDR (XCDR1) as Fast DDS writes
it: a 4-byte encapsulation header (little or big endian), then every primitive aligned to
its size from the end of that header; a string or sequence is a uint32 count followed by
its elements.
"""

from __future__ import annotations

import importlib
import struct
from typing import Dict, List, Sequence, Tuple

import numpy as np
from rosidl_parser.definition import (AbstractNestedType, AbstractString, Array, BasicType,
                                      NamespacedType)

_PRIMITIVES = {   # rosidl type name: (size, struct code, numpy dtype)
    'boolean': (1, '?', np.bool_), 'octet': (1, 'B', np.uint8), 'char': (1, 'B', np.uint8),
    'uint8': (1, 'B', np.uint8), 'int8': (1, 'b', np.int8),
    'uint16': (2, 'H', np.uint16), 'int16': (2, 'h', np.int16),
    'uint32': (4, 'I', np.uint32), 'int32': (4, 'i', np.int32),
    'uint64': (8, 'Q', np.uint64), 'int64': (8, 'q', np.int64),
    'float': (4, 'f', np.float32), 'double': (8, 'd', np.float64),
}


def _message_class(namespaced: NamespacedType):
    module = importlib.import_module('.'.join(namespaced.namespaces))
    return getattr(module, namespaced.name)


class Layout:
    """
    Compiled reader of some fields of one message type.

    ``fields`` are dotted paths ('header.stamp.sec', 'j0', 'task_revision'); a primitive is
    returned as a Python number, a sequence or array of primitives as a read-only numpy
    view into the bytes.
    """

    def __init__(self, msg_cls, fields: Sequence[str]) -> None:
        self.fields = tuple(fields)
        self._ops: List[Tuple] = []
        self._compile(msg_cls, '', set(self.fields))
        found = {op[1] for op in self._ops if op[1] is not None}
        missing = set(self.fields) - found
        if missing:
            raise ValueError(f'{msg_cls.__name__}: no readable field {sorted(missing)}')

    def _compile(self, msg_cls, prefix: str, wanted: set) -> None:
        for name, slot in zip(msg_cls.get_fields_and_field_types(), msg_cls.SLOT_TYPES):
            path = prefix + name
            keep = path if path in wanted else None
            if isinstance(slot, BasicType):
                size, code, _ = _PRIMITIVES[slot.typename]
                self._ops.append(('prim', keep, size, code))
            elif isinstance(slot, AbstractString):
                self._ops.append(('string', keep))
            elif isinstance(slot, NamespacedType):
                self._compile(_message_class(slot), path + '.', wanted)
            elif isinstance(slot, AbstractNestedType) and isinstance(slot.value_type,
                                                                     BasicType):
                size, _, dtype = _PRIMITIVES[slot.value_type.typename]
                count = slot.size if isinstance(slot, Array) else None
                self._ops.append(('array', keep, size, dtype, count))
            elif isinstance(slot, AbstractNestedType) and isinstance(slot.value_type,
                                                                     AbstractString):
                count = slot.size if isinstance(slot, Array) else None
                self._ops.append(('strings', keep, count))
            else:
                raise ValueError(f'{msg_cls.__name__}.{path}: {type(slot).__name__} is not '
                                 'supported')

    def read(self, data: bytes) -> Dict[str, object]:
        """
        Return {field: value} of ``data``, a serialized message of this type.

        ValueError when ``data`` is not one (too short for the lengths it gives, or a
        string that is not UTF-8): what a garbage sample on the topic gives.
        """
        try:
            return self._read(data)
        except (struct.error, IndexError, UnicodeDecodeError, ValueError) as err:
            raise ValueError(f'{len(data)} bytes that are not a serialized message of this '
                             f'type: {err}') from None

    def _read(self, data: bytes) -> Dict[str, object]:
        little = data[1] & 1 == 1
        order = '<' if little else '>'
        buffer = memoryview(data)
        pos = 0                     # from the end of the encapsulation header
        out: Dict[str, object] = {}
        for op in self._ops:
            kind, keep = op[0], op[1]
            if kind == 'prim':
                size = op[2]
                pos += -pos % size
                if keep is not None:
                    out[keep] = struct.unpack_from(order + op[3], buffer, 4 + pos)[0]
                pos += size
            elif kind == 'string':
                pos += -pos % 4
                length = struct.unpack_from(order + 'I', buffer, 4 + pos)[0]
                if keep is not None:
                    out[keep] = bytes(buffer[4 + pos + 4:4 + pos + 4 + length]).rstrip(b'\0') \
                        .decode()
                pos += 4 + length
            elif kind == 'strings':
                count = op[2]
                if count is None:
                    pos += -pos % 4
                    count = struct.unpack_from(order + 'I', buffer, 4 + pos)[0]
                    pos += 4
                strings = []
                for _ in range(count):
                    pos += -pos % 4
                    length = struct.unpack_from(order + 'I', buffer, 4 + pos)[0]
                    strings.append(bytes(buffer[4 + pos + 4:4 + pos + 4 + length]))
                    pos += 4 + length
                if keep is not None:
                    out[keep] = [s.rstrip(b'\0').decode() for s in strings]
            else:
                size, dtype, count = op[2], op[3], op[4]
                if count is None:
                    pos += -pos % 4
                    count = struct.unpack_from(order + 'I', buffer, 4 + pos)[0]
                    pos += 4
                if count:
                    pos += -pos % size
                if keep is not None:
                    out[keep] = np.frombuffer(buffer, dtype=np.dtype(dtype).newbyteorder(
                        order), count=count, offset=4 + pos)
                pos += size * count
        return out
