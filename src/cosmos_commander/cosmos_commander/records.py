"""
The samples of one topic as an Observer records them: kept serialized, decoded when read.

An Observer of a running graph takes every sample of six 200 Hz topics. Decoding each on
arrival, in rclpy's SingleThreadedExecutor, took 60 % of a core of this 2-core machine, away
from the lockstep graph the tests wait on; most samples are never read (a test reads the
newest, a window, or walks them once at its end). A Recording keeps the CDR bytes of a raw
subscription and decodes a sample the first time it is read, once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import List, Optional

from rclpy.serialization import deserialize_message


class Recording(Sequence):
    """
    A list of one message type in arrival order, read as decoded messages.

    ``add`` takes a serialized sample (the callback of a raw subscription), ``append`` a
    decoded one (a test's own); indexing, slicing, iteration and ``len`` behave as a list's
    of messages; ``clear`` empties it.
    """

    def __init__(self, msg_type):
        self.msg_type = msg_type
        self._raw: List[Optional[bytes]] = []
        self._msgs: List[object] = []

    def add(self, raw: bytes) -> None:
        self._raw.append(raw)
        self._msgs.append(None)

    def append(self, msg) -> None:
        self._raw.append(None)
        self._msgs.append(msg)

    def clear(self) -> None:
        self._raw.clear()
        self._msgs.clear()

    def _decoded(self, i: int):
        msg = self._msgs[i]
        if msg is None:
            msg = deserialize_message(self._raw[i], self.msg_type)
            self._msgs[i] = msg
            self._raw[i] = None
        return msg

    def __len__(self) -> int:
        return len(self._msgs)

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self._decoded(i) for i in range(*index.indices(len(self._msgs)))]
        n = len(self._msgs)
        if index < -n or index >= n:
            raise IndexError(f'Recording index {index} out of range ({n} samples)')
        return self._decoded(index % n)

    def __iter__(self):
        for i in range(len(self._msgs)):
            yield self._decoded(i)

    def __repr__(self) -> str:
        return f'Recording({self.msg_type.__name__}, {len(self._msgs)} samples)'
