"""
The graph's state as an operator reads it: safety, task, forces, pose error, each stream.

``collect(node, seconds)`` listens to the graph's topics for a while and returns a
GraphStatus; ``describe`` turns it into the lines `task_spec status` prints (and
`scripts/watch` redraws). Pure apart from ``collect``: the reading of messages into numbers
is in ``GraphStatus.from_messages`` (tested without a graph).

Frames and units: R0 (base_link), N, N m, m, rad; rates in Hz of wall time, ages in s of
wall time since a stream's last message arrived here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Dict, List, Optional, Sequence, Tuple

from cosmos_control import Mode
from cosmos_interfaces.msg import DynamicCoefficients
from cosmos_nodes.topics import CONTROL_QOS, SAFETY_STATE_QOS, SAFETY_STATE_TOPIC, TOPIC_TYPES
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
import numpy as np

#: The streams whose rate and age are shown: (topic, what sends it).
STREAMS = (('/joint_states', 'puma_sim'), ('/force_sensor/wrench', 'force_sensor'),
           ('/dynamics/coefficients', 'dynamics'),
           ('/position_servo/torque', 'position_servo'),
           ('/orientation_servo/torque', 'orientation_servo'))


@dataclass
class Stream:
    """Arrival times (wall, s) of one topic's messages while collecting."""

    topic: str
    sender: str
    arrivals: List[float] = field(default_factory=list)

    def rate_hz(self) -> Optional[float]:
        if len(self.arrivals) < 2:
            return None
        span = self.arrivals[-1] - self.arrivals[0]
        return (len(self.arrivals) - 1) / span if span > 0 else None

    def age_s(self, now: float) -> Optional[float]:
        return now - self.arrivals[-1] if self.arrivals else None


@dataclass
class GraphStatus:
    """What `task_spec status` shows (module docstring)."""

    holding: Optional[bool] = None
    safety_message: str = ''
    safety_values: Dict[str, str] = field(default_factory=dict)
    mode: Optional[str] = None
    revision: Optional[int] = None
    wrench_sensed: Optional[np.ndarray] = None       # (6,) F_s, R0
    wrench_desired: Optional[np.ndarray] = None      # (6,) F_d, R0
    omega_tilde: Optional[np.ndarray] = None         # (6, 6) the force directions
    position_error_m: Optional[float] = None         # |x_d - x| (the motion directions)
    tip_position: Optional[np.ndarray] = None
    streams: List[Stream] = field(default_factory=list)
    collected_at: float = 0.0

    @classmethod
    def from_messages(cls, safety, coefficients, wrench, streams: Sequence[Stream],
                      now: float) -> 'GraphStatus':
        """Read the latest /safety/state, /dynamics/coefficients and /force_sensor/wrench."""
        out = cls(streams=list(streams), collected_at=now)
        if safety is not None:
            values = {kv.key: kv.value for kv in safety.values}
            out.safety_values = values
            out.holding = values.get('state') == 'hold'
            out.safety_message = safety.message
        if coefficients is not None:
            c = coefficients
            out.mode = Mode(int(c.mode)).label
            out.revision = int(c.task_revision)
            out.wrench_desired = np.asarray(c.wrench_d, dtype=float)
            out.omega_tilde = np.asarray(c.omega_tilde, dtype=float).reshape(6, 6)
            p = c.tip_pose.position
            out.tip_position = np.array([p.x, p.y, p.z])
            omega = np.asarray(c.omega, dtype=float).reshape(6, 6)[:3, :3]
            error = omega @ (np.asarray(c.position_d, dtype=float) - out.tip_position)
            out.position_error_m = float(np.linalg.norm(error))
        if wrench is not None:
            f, t = wrench.wrench.force, wrench.wrench.torque
            out.wrench_sensed = np.array([f.x, f.y, f.z, t.x, t.y, t.z])
        return out

    def force_along_directions(self) -> List[Tuple[np.ndarray, float, float]]:
        """Return (unit direction, sensed, desired) along each force direction, N."""
        if self.omega_tilde is None or self.wrench_sensed is None:
            return []
        block = self.omega_tilde[:3, :3]
        values, vectors = np.linalg.eigh(0.5 * (block + block.T))
        out = []
        for value, u in zip(values, vectors.T):
            if value > 0.5:
                u = u if u @ self.wrench_desired[:3] >= 0 else -u
                out.append((u, float(u @ self.wrench_sensed[:3]),
                            float(u @ self.wrench_desired[:3])))
        return out


def describe(status: GraphStatus) -> List[str]:
    """Return the lines of `task_spec status` (module docstring)."""
    lines = []
    if status.holding is None:
        lines.append('safety: no /safety/state (is the simulator up?)')
    elif status.holding:
        lines.append(f'safety: HOLD: {status.safety_message}  (leave it: task_spec reset)')
    else:
        lines.append('safety: running')
    if status.mode is None:
        lines.append('task: no /dynamics/coefficients (is the dynamics node up?)')
    else:
        lines.append(f'task: specification {status.revision}, {status.mode}; tip position '
                     f'{np.round(status.tip_position, 4).tolist()} m, position error '
                     f'{status.position_error_m * 1e3:.2f} mm (motion directions)')
    forces = status.force_along_directions()
    for u, sensed, desired in forces:
        shown = (np.round(u, 3) + 0.0).tolist()        # + 0.0: no '-0.0'
        lines.append(f'force along {shown}: sensed {sensed:.3f} N, desired '
                     f'{desired:.3f} N (error {sensed - desired:+.3f} N)')
    if status.wrench_sensed is not None and not forces:
        lines.append(f'sensed force (R0): {np.round(status.wrench_sensed[:3], 3).tolist()} N')
    for stream in status.streams:
        rate, age = stream.rate_hz(), stream.age_s(status.collected_at)
        if age is None:
            lines.append(f'  {stream.topic:28s} {stream.sender:18s} SILENT')
        else:
            shown = f'{rate:7.1f} Hz' if rate is not None else '      - Hz'
            lines.append(f'  {stream.topic:28s} {stream.sender:18s} {shown}, last '
                         f'{age * 1e3:.0f} ms ago')
    return lines


class Listener:
    """The subscriptions the status is read from; ``status()`` reads what has come."""

    def __init__(self, node, window_s: float = 1.0) -> None:
        self.node = node
        self.window_s = window_s
        self.latest: Dict[str, object] = {}
        self.streams = [Stream(topic, sender) for topic, sender in STREAMS]
        keep = self.latest.__setitem__
        self.subs = [
            node.create_subscription(DiagnosticStatus, SAFETY_STATE_TOPIC,
                                     lambda m: keep('safety', m), SAFETY_STATE_QOS),
            node.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                     lambda m: keep('coefficients', m), CONTROL_QOS),
            node.create_subscription(WrenchStamped, '/force_sensor/wrench',
                                     lambda m: keep('wrench', m), CONTROL_QOS)]
        for stream in self.streams:
            self.subs.append(node.create_subscription(
                TOPIC_TYPES[stream.topic], stream.topic,
                lambda _, s=stream: s.arrivals.append(time.monotonic()), CONTROL_QOS,
                raw=True))

    def wait_matched(self, spin, timeout: float) -> None:
        """Spin until every subscription has met its publisher (or ``timeout`` s)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end and any(s.get_publisher_count() == 0 for s in self.subs):
            spin(0.05)
        for stream in self.streams:
            stream.arrivals.clear()

    def status(self) -> GraphStatus:
        """Return the status of what has come; rates over the last ``window_s``."""
        now = time.monotonic()
        for stream in self.streams:
            last = stream.arrivals[-1:] if stream.arrivals else []
            stream.arrivals[:] = [t for t in stream.arrivals if now - t <= self.window_s] \
                or last
        return GraphStatus.from_messages(self.latest.get('safety'),
                                         self.latest.get('coefficients'),
                                         self.latest.get('wrench'), self.streams, now)

    def destroy(self) -> None:
        for sub in self.subs:
            self.node.destroy_subscription(sub)


def collect(node, seconds: float, spin, discovery_s: float = 5.0) -> GraphStatus:
    """
    Listen for ``seconds`` (spin(seconds) spins the node); return the GraphStatus.

    First up to ``discovery_s`` for the subscriptions to meet their publishers (a new
    reader meets them only after a while: listening from its creation on, a one-second
    listen found streams silent that were not).
    """
    listener = Listener(node, window_s=seconds)
    try:
        listener.wait_matched(spin, discovery_s)
        spin(seconds)
        return listener.status()
    finally:
        listener.destroy()
