"""
Record every topic of a running graph into a rosbag2-compatible MCAP file.

What `ros2 bag record -a -s mcap` would write, done with the mcap library because rosbag2
is not available from the wheels:

- header profile 'ros2'; one schema per message type, named 'pkg/msg/Type', encoding
  'ros2msg', holding the full .msg text with every dependency appended after a line of 80
  '=' and 'MSG: pkg/Type' (the layout of rosbag2's LocalMessageDefinitionSource);
- one channel per topic, message encoding 'cdr', metadata 'offered_qos_profiles' (YAML of
  the publishers' QoS, rosbag2 metadata version 9 spelling);
- messages as the serialized CDR bytes rclpy hands to a raw subscription, log and publish
  time the wall-clock receive time in ns (as rosbag2 records them).

`TopicRecorder` also keeps the bytes in memory, so that an experiment computes its metrics
from exactly what the file holds (`messages(topic)` deserializes them).
"""

from __future__ import annotations

import collections
import importlib
import os
import re
import time
from typing import Callable, Dict, Iterable, List, Optional, Set, Tuple

from ament_index_python.packages import get_package_share_directory
from mcap.writer import CompressionType, Writer
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

PRIMITIVE_TYPES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'})
DELIMITER = '=' * 80 + '\n'
# The field type at the start of a definition line: 'pkg/Type', 'Type', 'uint8', with an
# optional array suffix ('[]', '[3]', '[<=3]').
_FIELD_TYPE = re.compile(r'^\s*([A-Za-z][A-Za-z0-9_/]*)(?:\[[^\]]*\])?\s+\S')


def split_type_name(type_name: str) -> Tuple[str, str, str]:
    """Return (package, 'msg', Type) of 'pkg/msg/Type' or 'pkg/Type'."""
    parts = type_name.split('/')
    if len(parts) == 2:
        return parts[0], 'msg', parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise ValueError(f'type name {type_name!r}: expected pkg/msg/Type or pkg/Type')


def share_msg_file(type_name: str) -> str:
    """Return the .msg file of a type from the ament index (share/<pkg>/msg/<Type>.msg)."""
    package, namespace, name = split_type_name(type_name)
    return os.path.join(get_package_share_directory(package), namespace, name + '.msg')


def msg_dependencies(text: str, package: str) -> Set[str]:
    """Return the non-primitive field types of a .msg text as 'pkg/Type' names."""
    found = set()
    for line in text.splitlines():
        match = _FIELD_TYPE.match(line)
        if match is None:
            continue
        field_type = match.group(1)
        if field_type in PRIMITIVE_TYPES:
            continue
        if '/' not in field_type:
            field_type = f'{package}/{field_type}'
        package_name, _, name = split_type_name(field_type)
        found.add(f'{package_name}/{name}')
    return found


def message_definition(type_name: str,
                       read: Optional[Callable[[str], str]] = None) -> str:
    """
    Return the full ros2msg definition of a type: its text, then every dependency.

    ``read(type_name)`` returns a type's .msg text (default: from the ament index). Each
    dependency appears once, depth first in sorted order, after a line of 80 '=' and a
    line 'MSG: pkg/Type'.
    """
    if read is None:
        def read(name: str) -> str:
            with open(share_msg_file(name)) as f:
                return f.read()
    seen: Set[str] = set()

    def expand(name: str, depth: int) -> str:
        if depth > 50:
            raise ValueError(f'{type_name}: message definitions nest deeper than 50 levels')
        package = split_type_name(name)[0]
        text = read(name)
        out = text
        for dep in sorted(msg_dependencies(text, package)):
            if dep in seen:
                continue
            seen.add(dep)
            out += '\n' + DELIMITER + 'MSG: ' + dep + '\n' + expand(dep, depth + 1)
        return out

    return expand(type_name, 0)


def message_class(type_name: str):
    """Import the Python class of 'pkg/msg/Type'."""
    package, namespace, name = split_type_name(type_name)
    return getattr(importlib.import_module(f'{package}.{namespace}'), name)


def qos_yaml(profiles: Iterable) -> str:
    """
    Return rosbag2's 'offered_qos_profiles' YAML for rclpy QoSProfiles (metadata v9 style).

    Policies are written as rmw's strings (keep_last, best_effort, transient_local, ...),
    durations as {sec, nsec}.
    """
    def duration(value) -> str:
        ns = int(value.nanoseconds)
        return f'\n    sec: {ns // 1_000_000_000}\n    nsec: {ns % 1_000_000_000}'

    blocks = []
    for qos in profiles:
        blocks.append(
            f'- history: {qos.history.name.lower()}\n'
            f'  depth: {int(qos.depth)}\n'
            f'  reliability: {qos.reliability.name.lower()}\n'
            f'  durability: {qos.durability.name.lower()}\n'
            f'  deadline:{duration(qos.deadline)}\n'
            f'  lifespan:{duration(qos.lifespan)}\n'
            f'  liveliness: {qos.liveliness.name.lower()}\n'
            f'  liveliness_lease_duration:{duration(qos.liveliness_lease_duration)}\n'
            f'  avoid_ros_namespace_conventions: '
            f'{"true" if qos.avoid_ros_namespace_conventions else "false"}')
    return '\n'.join(blocks) + ('\n' if blocks else '')


class McapBag:
    """A rosbag2-compatible MCAP file being written (module docstring)."""

    def __init__(self, path: str, library: str = 'cosmos_experiments'):
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self.path = path
        self._file = open(path, 'wb')
        self._writer = Writer(self._file, compression=CompressionType.ZSTD)
        self._writer.start(profile='ros2', library=library)
        self._schemas: Dict[str, int] = {}
        self._channels: Dict[str, int] = {}
        self._sequence: Dict[int, int] = collections.Counter()
        self.counts: Dict[str, int] = collections.Counter()
        self.closed = False

    def channel(self, topic: str, type_name: str, offered_qos: str = '') -> int:
        """Return the channel id of a topic, registering schema and channel on first use."""
        if topic in self._channels:
            return self._channels[topic]
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding='ros2msg',
                data=message_definition(type_name).encode())
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding='cdr', schema_id=self._schemas[type_name],
            metadata={'offered_qos_profiles': offered_qos})
        self._channels[topic] = channel_id
        return channel_id

    def write(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Append one serialized message of a registered topic."""
        channel_id = self._channels[topic]
        sequence = self._sequence[channel_id]
        self._sequence[channel_id] = sequence + 1
        self._writer.add_message(channel_id=channel_id, log_time=log_time_ns, data=data,
                                 publish_time=log_time_ns, sequence=sequence)
        self.counts[topic] += 1

    def metadata(self, name: str, values: Dict[str, str]) -> None:
        """Add an MCAP metadata record (e.g. the parameters of one graph session)."""
        self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})

    def close(self) -> None:
        """Write the summary (index, statistics) and close the file (idempotent)."""
        if not self.closed:
            self.closed = True
            try:
                self._writer.finish()
            finally:
                self._file.close()


class TopicRecorder:
    """
    Subscribe (raw CDR) to every topic with a publisher and record it.

    Call ``discover()`` now and then: topics whose first publisher appeared since are added.
    QoS is adapted to the publishers as rosbag2 does: reliable only if every publisher is,
    transient local only if every publisher is; depth 1000 so that a busy moment does not
    drop samples.
    """

    def __init__(self, node, bag: Optional[McapBag] = None, exclude: Iterable[str] = (),
                 depth: int = 1000):
        self.node = node
        self.bag = bag
        self.exclude = set(exclude)
        self.depth = depth
        self.types: Dict[str, str] = {}
        self.data: Dict[str, List[Tuple[int, bytes]]] = collections.defaultdict(list)
        self._subscriptions = {}
        self._last_discovery = 0.0
        self.received = 0

    def discover(self, min_interval_s: float = 0.0) -> None:
        """Subscribe to topics not yet recorded (at most every min_interval_s of wall time)."""
        now = time.monotonic()
        if now - self._last_discovery < min_interval_s:
            return
        self._last_discovery = now
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._subscriptions or topic in self.exclude or len(types) != 1:
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            profiles = [p.qos_profile for p in publishers]
            reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in profiles)
            latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in profiles)
            qos = QoSProfile(
                history=HistoryPolicy.KEEP_LAST, depth=self.depth,
                reliability=(ReliabilityPolicy.RELIABLE if reliable
                             else ReliabilityPolicy.BEST_EFFORT),
                durability=(DurabilityPolicy.TRANSIENT_LOCAL if latched
                            else DurabilityPolicy.VOLATILE))
            type_name = types[0]
            if self.bag is not None:
                self.bag.channel(topic, type_name, qos_yaml(profiles))
            self.types[topic] = type_name
            self._subscriptions[topic] = self.node.create_subscription(
                message_class(type_name), topic,
                lambda data, t=topic: self._on_message(t, data), qos, raw=True)

    def _on_message(self, topic: str, data: bytes) -> None:
        now = time.time_ns()
        self.received += 1
        self.data[topic].append((now, data))
        if self.bag is not None and not self.bag.closed:
            self.bag.write(topic, data, now)

    def count(self, topic: str) -> int:
        return len(self.data.get(topic, ()))

    def messages(self, topic: str) -> list:
        """Return the recorded messages of a topic, deserialized, in arrival order."""
        if topic not in self.types:
            return []
        cls = message_class(self.types[topic])
        return [deserialize_message(data, cls) for _, data in self.data[topic]]

    def stop(self) -> None:
        """Destroy the subscriptions (the recorded data stays)."""
        for sub in self._subscriptions.values():
            self.node.destroy_subscription(sub)
        self._subscriptions.clear()
