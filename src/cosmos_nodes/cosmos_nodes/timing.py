"""
Optional wall-clock record of a node's control ticks, for the benchmark (scripts/benchmark).

Off unless the environment variable COSMOS_TIMING_DIR names a directory; then each node
appends one row (event, tick, aux, CLOCK_MONOTONIC ns) per event to a compact in-memory
buffer and writes it as ``<dir>/<node name>.npy`` (int64, shape (rows, 4)) when the process
exits. CLOCK_MONOTONIC is one clock for every process of the machine, so rows of different
nodes can be compared: that is how latencies across processes are measured. The cost of a
row is well under a microsecond; with the variable unset the nodes only test for None.
"""

from __future__ import annotations

from array import array
import atexit
import os
import time
from typing import Optional

import numpy as np

#: Environment variable naming the directory that receives the records.
ENV_VAR = 'COSMOS_TIMING_DIR'


class TickRecorder:
    """Append-only record of (event, tick, aux, t_ns) rows; saved once, at exit."""

    #: A node published its output for ``tick`` (aux 1: a repeat of an answered tick).
    PUBLISH = 1
    #: The simulator received a contribution stamped ``tick`` (aux: its index).
    RECEIVE = 2
    #: A servo answered ``tick`` using the wrench of tick ``aux``.
    ANSWER = 3
    #: The simulator stepped tick ``tick``; aux: bit i set when contribution i was not for it.
    STEP = 4

    def __init__(self, path: str, capacity_rows: int = 1 << 20) -> None:
        self.path = path
        self._values = array('q')
        self._capacity = 4 * int(capacity_rows)
        self._saved = False
        atexit.register(self.save)

    @classmethod
    def from_environment(cls, name: str) -> Optional['TickRecorder']:
        """Return a recorder writing ``$COSMOS_TIMING_DIR/<name>.npy``, or None when unset."""
        directory = os.environ.get(ENV_VAR, '')
        if not directory:
            return None
        os.makedirs(directory, exist_ok=True)
        return cls(os.path.join(directory, name.strip('/').replace('/', '_') + '.npy'))

    def mark(self, event: int, tick: int, aux: int = 0) -> None:
        """Record one event now; silently stops recording when the buffer is full."""
        if len(self._values) < self._capacity:
            self._values.extend((event, tick, aux, time.monotonic_ns()))

    def rows(self) -> np.ndarray:
        """Return the record as an (rows, 4) int64 array."""
        return np.frombuffer(self._values, dtype=np.int64).reshape(-1, 4).copy()

    def save(self) -> None:
        """Write the record (once; later calls do nothing)."""
        if self._saved:
            return
        self._saved = True
        tmp = self.path + '.tmp.npy'
        np.save(tmp, self.rows())
        os.replace(tmp, self.path)
