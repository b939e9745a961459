"""
Fault injection for the whole-graph tests and bring-up: relays that drop or alter samples.

A WrenchRelay sits between a node whose output topic is remapped (CosmosGraph.remaps) and
the topic's readers: it takes geometry_msgs/WrenchStamped on `source`, passes every sample
through `transform(tick, msg)` and publishes the result on `target` (None: the sample is
dropped). Transforms here decide from the tick only (or remember their decision), and the
relay itself answers a repeated tick with its first answer: in lockstep the simulator
re-sends an unanswered tick and every node answers it again with the same stamp, so a relay
that dropped tick k drops its repeats too (in lockstep that stalls the graph at tick k: a
way to provoke a lockstep fault), one that altered it sends the same alteration.

BadSample builds malformed messages (NaN, infinite, wrong length, wrong joint names, old
stamps) for a test's own publisher to inject. Times are simulated: t_k = k * period.
"""

from __future__ import annotations

from collections import OrderedDict
import copy
import hashlib
from typing import Callable, Container, Dict, Iterable, Optional, Sequence

from cosmos_description import load_robot
from cosmos_nodes.lockstep import ns_to_stamp, tick_of
from cosmos_nodes.topics import CONTROL_QOS
from geometry_msgs.msg import WrenchStamped
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

JOINT_NAMES = load_robot().arm_joints

DEFAULT_PERIOD_NS = 5_000_000       # 200 Hz, config/cosmos.yaml servo_rate_hz

# Best effort and volatile like CONTROL_QOS (compatible with its writers), but a few samples
# deep: a relay in a busy test process should not lose a tick to its own slowness.
RELAY_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT,
                       history=HistoryPolicy.KEEP_LAST, depth=10,
                       durability=DurabilityPolicy.VOLATILE)

Transform = Callable[[int, WrenchStamped], Optional[WrenchStamped]]


# ----------------------------------------------------------------------------- relay

class WrenchRelay:
    """
    Relay WrenchStamped from `source` to `target` through `transform`.

    node: the rclpy node the subscription and the publisher belong to (whoever spins it
    runs the relay, e.g. Observer.node spun by Observer.spin_until).
    transform(tick, msg) returns the message to publish or None to drop the sample; it is
    called once per tick, and a repeated tick gets the same answer from a cache of the
    last `memory` ticks.
    Counters: forwarded, dropped (messages, repeats included), repeats; decisions maps each
    tick seen to True (forwarded) or False (dropped).
    """

    def __init__(self, node, source: str, target: str, transform: Optional[Transform] = None,
                 period_ns: int = DEFAULT_PERIOD_NS, memory: int = 1000):
        self.node = node
        self.source = source
        self.target = target
        self.transform = transform or pass_through
        self.period_ns = int(period_ns)
        self.memory = int(memory)
        self.forwarded = 0
        self.dropped = 0
        self.repeats = 0
        self.decisions: Dict[int, bool] = {}
        self._answers: 'OrderedDict[int, Optional[WrenchStamped]]' = OrderedDict()
        self.publisher = node.create_publisher(WrenchStamped, target, CONTROL_QOS)
        self.subscription = node.create_subscription(WrenchStamped, source, self.on_message,
                                                     RELAY_QOS)

    def on_message(self, msg: WrenchStamped) -> None:
        tick = tick_of(msg.header.stamp, self.period_ns)
        if tick in self._answers:
            self.repeats += 1
            out = self._answers[tick]
        else:
            out = self.transform(tick, msg)
            self._answers[tick] = out
            while len(self._answers) > self.memory:
                self._answers.popitem(last=False)
            self.decisions.setdefault(tick, out is not None)
        if out is None:
            self.dropped += 1
            return
        self.forwarded += 1
        self.publisher.publish(out)

    def dropped_ticks(self) -> list:
        """Return the ticks dropped so far, in order."""
        return sorted(t for t, kept in self.decisions.items() if not kept)

    def destroy(self) -> None:
        self.node.destroy_subscription(self.subscription)
        self.node.destroy_publisher(self.publisher)


# ----------------------------------------------------------------------------- transforms

def pass_through(tick: int, msg):
    """Forward every sample unchanged."""
    return msg


def _unit_interval(seed: int, tick: int) -> float:
    """Return a number in [0, 1) that depends only on (seed, tick)."""
    digest = hashlib.blake2b(f'{int(seed)}:{int(tick)}'.encode(), digest_size=8).digest()
    return int.from_bytes(digest, 'little') / 2.0 ** 64


def drop_random(probability: float, seed: int = 0) -> Transform:
    """Drop each tick with `probability`, decided by a hash of (seed, tick): repeats agree."""
    if not 0.0 <= probability <= 1.0:
        raise ValueError(f'probability = {probability!r}: must be in [0, 1]')

    def transform(tick: int, msg):
        return None if _unit_interval(seed, tick) < probability else msg
    return transform


def drop_ticks(ticks: Container[int]) -> Transform:
    """Drop the samples of the given ticks (a set, a range, ...)."""
    if not isinstance(ticks, (range, set, frozenset, dict)):
        ticks = frozenset(ticks)

    def transform(tick: int, msg):
        return None if tick in ticks else msg
    return transform


def spike(tick: int, force_n: float, axis: int = 2) -> Transform:
    """Add `force_n` to force.x/y/z (axis 0/1/2) of the sample of one tick (a copy)."""
    if axis not in (0, 1, 2):
        raise ValueError(f'axis = {axis!r}: must be 0, 1 or 2 (force x, y, z)')
    name = 'xyz'[axis]
    at = int(tick)

    def transform(k: int, msg):
        if k != at:
            return msg
        out = copy.deepcopy(msg)
        setattr(out.wrench.force, name, getattr(out.wrench.force, name) + float(force_n))
        return out
    return transform


def compose(*transforms: Transform) -> Transform:
    """Apply the transforms in order; the first that drops the sample ends it."""
    def transform(tick: int, msg):
        for t in transforms:
            msg = t(tick, msg)
            if msg is None:
                return None
        return msg
    return transform


def longest_run(bools: Iterable[bool]) -> int:
    """Return the length of the longest run of consecutive true values."""
    best = run = 0
    for b in bools:
        run = run + 1 if b else 0
        best = max(best, run)
    return best


# ----------------------------------------------------------------------------- messages

def stamp_tick(msg, tick: int, period_ns: int = DEFAULT_PERIOD_NS):
    """Set msg.header.stamp to t_k = tick * period (in place) and return msg."""
    ns_to_stamp(int(tick) * int(period_ns), msg.header.stamp)
    return msg


def joint_state(tick: int, position: Sequence[float] = (0.0,) * 6,
                velocity: Sequence[float] = (0.0,) * 6, effort: Sequence[float] = (),
                period_ns: int = DEFAULT_PERIOD_NS) -> JointState:
    """Return a well-formed JointState of joint1..joint6 stamped at tick."""
    msg = JointState()
    msg.name = list(JOINT_NAMES)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return stamp_tick(msg, tick, period_ns)


def torque(tick: int, effort: Sequence[float] = (0.0,) * 6, frame_id: str = '',
           period_ns: int = DEFAULT_PERIOD_NS) -> JointState:
    """Return a well-formed torque contribution (JointState with efforts only) at tick."""
    msg = joint_state(tick, (), (), effort, period_ns)
    msg.header.frame_id = frame_id
    return msg


def wrench(tick: int, force: Sequence[float] = (0.0, 0.0, 0.0),
           moment: Sequence[float] = (0.0, 0.0, 0.0), frame_id: str = 'base_link',
           period_ns: int = DEFAULT_PERIOD_NS) -> WrenchStamped:
    """Return a well-formed WrenchStamped at tick."""
    msg = WrenchStamped()
    msg.header.frame_id = frame_id
    f, m = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z = (float(v) for v in force)
    m.x, m.y, m.z = (float(v) for v in moment)
    return stamp_tick(msg, tick, period_ns)


JOINT_ARRAYS = ('position', 'velocity', 'effort')
WRENCH_PARTS = ('force', 'torque')


class BadSample:
    """
    Malformed copies of a template message, stamped at a tick (the template is unchanged).

    JointState (/joint_states, a torque contribution such as /position_servo/torque): nan,
    inf, wrong_length, wrong_names, stale, backwards. WrenchStamped: nan, inf, stale,
    backwards. `field` names which array (JointState: position, velocity, effort; default
    every non-empty one) or vector (WrenchStamped: force or torque; default force) is spoilt.
    """

    @staticmethod
    def _copy(template, tick: int, period_ns: int):
        if not isinstance(template, (JointState, WrenchStamped)):
            raise TypeError(f'{type(template).__name__}: JointState or WrenchStamped expected')
        return stamp_tick(copy.deepcopy(template), tick, period_ns)

    @staticmethod
    def _set_value(msg, value: float, field: Optional[str], index: int):
        if isinstance(msg, JointState):
            if field is not None and field not in JOINT_ARRAYS:
                raise ValueError(f'field = {field!r}: must be one of {JOINT_ARRAYS}')
            fields = [field] if field else [f for f in JOINT_ARRAYS if len(getattr(msg, f))]
            if not fields:
                raise ValueError('template JointState has no position, velocity or effort')
            for name in fields:
                values = list(getattr(msg, name))
                values[index] = value
                setattr(msg, name, values)
        else:
            part = field or 'force'
            if part not in WRENCH_PARTS:
                raise ValueError(f'field = {part!r}: must be one of {WRENCH_PARTS}')
            setattr(getattr(msg.wrench, part), 'xyz'[index], value)
        return msg

    @staticmethod
    def nan(template, tick: int, field: Optional[str] = None, index: int = 0,
            period_ns: int = DEFAULT_PERIOD_NS):
        """Return a copy with a NaN at `index` (JointState arrays; WrenchStamped x/y/z 0..2)."""
        msg = BadSample._copy(template, tick, period_ns)
        return BadSample._set_value(msg, float('nan'), field, index)

    @staticmethod
    def inf(template, tick: int, field: Optional[str] = None, index: int = 0,
            period_ns: int = DEFAULT_PERIOD_NS):
        """Return a copy with +inf at `index` (as nan())."""
        msg = BadSample._copy(template, tick, period_ns)
        return BadSample._set_value(msg, float('inf'), field, index)

    @staticmethod
    def wrong_length(template: JointState, tick: int, length: int = 5,
                     period_ns: int = DEFAULT_PERIOD_NS) -> JointState:
        """Return a copy whose non-empty arrays have `length` values (names unchanged)."""
        msg = BadSample._copy(template, tick, period_ns)
        for name in JOINT_ARRAYS:
            values = list(getattr(msg, name))
            if values:
                values = (values + [0.0] * length)[:length]
                setattr(msg, name, values)
        return msg

    @staticmethod
    def wrong_names(template: JointState, tick: int,
                    names: Sequence[str] = ('joint1', 'joint2', 'joint3', 'joint4', 'joint5',
                                            'joint7'),
                    period_ns: int = DEFAULT_PERIOD_NS) -> JointState:
        """Return a copy with other joint names (default: joint6 called joint7)."""
        msg = BadSample._copy(template, tick, period_ns)
        msg.name = list(names)
        return msg

    @staticmethod
    def stale(template, tick: int, ticks_old: int = 10, period_ns: int = DEFAULT_PERIOD_NS):
        """Return a copy stamped `ticks_old` ticks before `tick` (an old sample, late)."""
        return BadSample._copy(template, tick - ticks_old, period_ns)

    @staticmethod
    def backwards(template, tick: int, ticks_back: int = 1,
                  period_ns: int = DEFAULT_PERIOD_NS):
        """
        Return a copy stamped before `tick`, for sending after the sample of `tick`.

        Time runs backwards between the two; with the default one tick back it repeats the
        tick before.
        """
        return BadSample._copy(template, tick - ticks_back, period_ns)
