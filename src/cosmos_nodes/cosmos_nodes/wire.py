"""
The control loop's messages as bytes: sensor_msgs/JointState and geometry_msgs/WrenchStamped.

rclpy converts every message it publishes from Python objects and builds a Python object,
nested message by nested message, for every one it delivers; for these small messages that
costs three to five times what the middleware itself takes to carry them (one process, the
graph's QoS: 50-80 us a hop typed, 13-23 us raw; docs/performance.md). The nodes on the
tick's chain therefore publish these two types as serialized bytes (Publisher.publish takes
bytes) and subscribe to them raw, and this module writes and reads the bytes. On the wire
nothing changes: the bytes are exactly what rclpy would serialize (the tests compare them),
so any other subscriber (an observer, `scripts/task_spec`, a recorder) receives the same
messages as before.

Plain CDR (XCDR1) as Fast DDS writes it: a 4-byte encapsulation header (little or big
endian; these writers use little), then every primitive aligned to its size from the end of
that header; a string is a uint32 count (with its NUL) followed by its bytes and NUL, a
sequence a uint32 count followed by its elements (aligned once there is an element).

A reader returns a sample object with the fields the nodes read: ``header.stamp.sec`` and
``.nanosec``, ``header.frame_id``; JointState: ``name``, ``position``, ``velocity``,
``effort`` (tuples of float); WrenchStamped: ``values`` (tuple: force x, y, z, torque x, y,
z; N and N m). A reader given a message object (a test calling a callback directly) reads
its fields instead. Bytes that are not a message of the type raise ValueError.
"""

from __future__ import annotations

import struct
from typing import List, Optional, Sequence, Tuple

#: The encapsulation header of little-endian plain CDR.
_LITTLE = b'\x00\x01\x00\x00'


class Stamp:
    """builtin_interfaces/Time's two fields (int seconds, nanoseconds), read-only use."""

    __slots__ = ('sec', 'nanosec')

    def __init__(self, sec: int, nanosec: int) -> None:
        self.sec, self.nanosec = sec, nanosec


class Header:
    """std_msgs/Header's fields."""

    __slots__ = ('stamp', 'frame_id')

    def __init__(self, stamp: Stamp, frame_id: str = '') -> None:
        self.stamp, self.frame_id = stamp, frame_id


class JointStateSample:
    """A received sensor_msgs/JointState (module docstring)."""

    __slots__ = ('header', 'name', 'position', 'velocity', 'effort')

    def __init__(self, header: Header, name, position, velocity, effort) -> None:
        self.header, self.name = header, name
        self.position, self.velocity, self.effort = position, velocity, effort


class WrenchSample:
    """A received geometry_msgs/WrenchStamped: header and the six values (N, N m)."""

    __slots__ = ('header', 'values')

    def __init__(self, header: Header, values: Tuple[float, ...]) -> None:
        self.header, self.values = header, values


def _string(text: str) -> bytes:
    raw = text.encode() + b'\0'
    return struct.pack('<I', len(raw)) + raw


def _pad(size: int, align: int) -> bytes:
    return b'\0' * (-size % align)


def _doubles(body: bytearray, values: Sequence[float]) -> None:
    """Append a sequence<double> to a CDR body (its offset: len(body))."""
    body += _pad(len(body), 4)
    count = len(values)
    body += struct.pack('<I', count)
    if count:
        body += _pad(len(body), 8)
        body += struct.pack(f'<{count}d', *values)


class JointStateWriter:
    """Serialize JointStates with a fixed frame_id and joint names (little-endian CDR)."""

    def __init__(self, names: Sequence[str], frame_id: str = '') -> None:
        self.names = tuple(names)
        self.frame_id = frame_id
        tail = bytearray(_string(frame_id))
        tail += _pad(len(tail), 4) + struct.pack('<I', len(self.names))
        for name in self.names:
            tail += _pad(8 + len(tail), 4)      # offset from the body's start: stamp first
            tail += _string(name)
        self._tail = bytes(tail)

    def write(self, stamp_ns: int, position: Sequence[float] = (),
              velocity: Sequence[float] = (), effort: Sequence[float] = ()) -> bytes:
        """Return the serialized message stamped ``stamp_ns`` (integer ns)."""
        body = bytearray(struct.pack('<iI', stamp_ns // 1_000_000_000,
                                     stamp_ns % 1_000_000_000))
        body += self._tail
        for values in (position, velocity, effort):
            _doubles(body, values)
        return _LITTLE + bytes(body)


class WrenchWriter:
    """Serialize WrenchStampeds of one frame_id (little-endian CDR)."""

    def __init__(self, frame_id: str) -> None:
        self.frame_id = frame_id
        head = bytearray(_string(frame_id))
        head = bytes(head + _pad(8 + len(head), 8))
        self._format = f'<iI{len(head)}s6d'
        self._head = head

    def write(self, stamp_ns: int, values: Sequence[float]) -> bytes:
        """Return the serialized message: stamp ``stamp_ns`` (ns), wrench ``values`` (6,)."""
        f = values
        return _LITTLE + struct.pack(self._format, stamp_ns // 1_000_000_000,
                                     stamp_ns % 1_000_000_000, self._head, float(f[0]),
                                     float(f[1]), float(f[2]), float(f[3]), float(f[4]),
                                     float(f[5]))


def _order(data) -> str:
    if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
        raise ValueError(f'{len(data)} bytes: not plain CDR (encapsulation '
                         f'{bytes(data[:4]).hex()})')
    return '<' if data[1] == 1 else '>'


#: Compiled layouts by byte order: the header's stamp and frame_id length, a count.
_HEAD = {o: struct.Struct(o + 'iII') for o in '<>'}
_COUNT = {o: struct.Struct(o + 'I') for o in '<>'}


class _Reader:
    """A cursor over a CDR body (offsets from the end of the encapsulation header)."""

    __slots__ = ('data', 'order', 'pos')

    def __init__(self, data) -> None:
        self.order = _order(data)
        self.data = data
        self.pos = 0

    def count(self) -> int:
        self.pos += -self.pos % 4
        (value,) = _COUNT[self.order].unpack_from(self.data, 4 + self.pos)
        self.pos += 4
        return value

    def string(self) -> str:
        length = self.count()
        return self._text(length)

    def _text(self, length: int) -> str:
        start = 4 + self.pos
        if length == 0 or start + length > len(self.data):
            raise ValueError(f'a string of {length} bytes at {start} in {len(self.data)}')
        self.pos += length
        return bytes(self.data[start:start + length - 1]).decode()

    def header(self) -> Header:
        sec, nanosec, length = _HEAD[self.order].unpack_from(self.data, 4)
        self.pos = 12
        return Header(Stamp(sec, nanosec), self._text(length))

    def doubles(self, count: Optional[int] = None) -> Tuple[float, ...]:
        """Read a sequence<double> (``count``: an array of that many, no count read)."""
        if count is None:
            count = self.count()
            if count == 0:
                return ()
        self.pos += -self.pos % 8
        start = 4 + self.pos
        if start + 8 * count > len(self.data):
            raise ValueError(f'{count} doubles past the end of {len(self.data)} bytes')
        self.pos += 8 * count
        return struct.unpack_from(f'{self.order}{count}d', self.data, start)


#: Joint names already read, as (their bytes from the aligned count on, the names): every
#: message of a topic names the same joints, and decoding them again each tick would cost
#: more than the rest of the message. A few name sets at most (the graph has one).
_NAMES: List[Tuple[bytes, Tuple[str, ...]]] = []


def read_joint_state(msg) -> JointStateSample:
    """Return the JointStateSample of serialized bytes, or of a JointState message."""
    if not isinstance(msg, (bytes, bytearray, memoryview)):
        return JointStateSample(msg.header, tuple(msg.name), tuple(msg.position),
                                tuple(msg.velocity), tuple(msg.effort))
    try:
        r = _Reader(msg)
        header = r.header()
        r.pos += -r.pos % 4
        start = 4 + r.pos
        for key, names in _NAMES:
            if msg[start:start + len(key)] == key:
                r.pos += len(key)
                break
        else:
            names = tuple(r.string() for _ in range(r.count()))
            if len(_NAMES) < 8:
                _NAMES.append((bytes(msg[start:4 + r.pos]), names))
        return JointStateSample(header, names, r.doubles(), r.doubles(), r.doubles())
    except (struct.error, UnicodeDecodeError) as err:
        raise ValueError(f'{len(msg)} bytes that are not a sensor_msgs/JointState: '
                         f'{err}') from None


def read_wrench(msg) -> WrenchSample:
    """Return the WrenchSample of serialized bytes, or of a WrenchStamped message."""
    if not isinstance(msg, (bytes, bytearray, memoryview)):
        f, t = msg.wrench.force, msg.wrench.torque
        return WrenchSample(msg.header, (f.x, f.y, f.z, t.x, t.y, t.z))
    try:
        r = _Reader(msg)
        header = r.header()
        return WrenchSample(header, r.doubles(6))
    except (struct.error, UnicodeDecodeError) as err:
        raise ValueError(f'{len(msg)} bytes that are not a geometry_msgs/WrenchStamped: '
                         f'{err}') from None
