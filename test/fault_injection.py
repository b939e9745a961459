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
import numpy as np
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


# ----------------------------------------------------------------------------- hostile samples

#: The attacks of issue 14, in the order test_hostile.py runs them (HostileSample.make).
HOSTILE_KINDS = ('nan', 'inf', 'wrong_length', 'empty', 'wrong_names', 'huge', 'past',
                 'future', 'future_burst', 'random', 'garbage', 'flood')
#: Kinds that are one sample with an otherwise valid content and a bad stamp.
STAMP_KINDS = ('past', 'future')
PAST_S = 1.0            # s: 'past' is stamped this long before now
FUTURE_S = 3600.0       # s: 'future' this long after now (far: an hour)
#: 'future_burst' (issue 32): copies stamped sec = 2^31 - 1 or BURST_AHEAD_S after now, half
#: each at random, BURST_RATE_HZ of them for BURST_S of wall time (test_hostile.py)
BURST_FAR_SEC = 2 ** 31 - 1
BURST_AHEAD_S = 100.0
BURST_RATE_HZ = 400.0
BURST_S = 1.0
HUGE_DECADES = (6.0, 30.0)   # 'huge' values are +-10**u, u uniform in these decades
SENSOR_RANGE = (200.0, 20.0)  # N, N m: the force sensor's default range_n / range_nm


def _limits():
    """Return (lower, upper, velocity, effort) of the arm's joints (the URDF's), cached."""
    if not hasattr(_limits, 'cache'):
        from cosmos_control import load_model
        robot = load_robot()
        m = load_model(robot.urdf_path, robot.load_cell_joints)
        _limits.cache = tuple(np.asarray(a, dtype=float) for a in (
            m.lowerPositionLimit, m.upperPositionLimit, m.velocityLimit, m.effortLimit))
    return _limits.cache


def _huge(rng) -> float:
    return rng.choice((-1.0, 1.0)) * 10.0 ** rng.uniform(*HUGE_DECADES)


def garbage_bytes(template, rng) -> bytes:
    """
    Return bytes for a publisher to send as a serialized message (rclpy takes bytes).

    One of three, by rng: random bytes of random length (0..299); a CDR encapsulation
    header (little endian) and random bytes, so that the reader's deserializer starts on
    them; the serialized template with 3 bytes changed at random and cut at a random length
    (plausible length prefixes, wrong contents).
    """
    from rclpy.serialization import serialize_message
    variant = rng.randrange(3)
    if variant == 0:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(300)))
    if variant == 1:
        return b'\x00\x01\x00\x00' + bytes(rng.randrange(256) for _ in range(rng.randrange(300)))
    data = bytearray(serialize_message(template))
    for _ in range(3):
        data[rng.randrange(4, len(data))] = rng.randrange(256)
    return bytes(data[:rng.randrange(4, len(data) + 1)])


class HostileSample:
    """
    What an attacker on the ROS domain publishes (issue 14): one sample of one kind.

    make(kind, template, now_ns, rng) returns a message of the template's type (JointState,
    WrenchStamped, DynamicCoefficients, TaskSpec; the template is unchanged) or, for
    'garbage', bytes. now_ns is "now" on the topic's clock: simulated time (t_k = k T) for the
    control topics, the wall clock for TaskSpec (its stamp is when it was issued). Every
    message is stamped now_ns except 'past' (now - PAST_S, not before 0) and 'future' (now +
    FUTURE_S) and 'future_burst' (sec = BURST_FAR_SEC or now + BURST_AHEAD_S, by rng), whose
    contents are the template's, and 'flood' is the template restamped (the test publishes
    it as fast as it can). The kinds:

    - nan, inf: one value (an array's first, a wrench's force component, J0's first, a
      TaskSpec's target x) not finite;
    - wrong_length: JointState every non-empty array, DynamicCoefficients one float array,
      one of 1..5, 7, 8 or 12 values instead of 6 (or one value fewer);
    - empty: the type's default message (no names, no values, zeros), stamped now;
    - wrong_names: JointState renamed (joint6 as joint7), reversed or upper-case;
    - huge: finite values +-1e6..1e30 (JointState every array; wrench force and moment;
      coefficients J0, Lambda0, B_tilde, C_tilde, g; TaskSpec one field: target, twist,
      wrench, a gain, the environment stiffness);
    - random: plausible values that pass every range check a reader has: JointState
      positions within the joint limits, velocities within the velocity limits, efforts
      within the peak torques; wrenches within the force sensor's range; coefficients each
      array uniform within +-its own largest value; TaskSpec every field at random;
    - garbage: garbage_bytes.

    applies(type, kind): False for kinds a type cannot carry (wrong_length on a wrench or a
    TaskSpec, whose arrays have fixed sizes; wrong_names on anything but JointState).
    """

    @staticmethod
    def applies(msg_type, kind: str) -> bool:
        from cosmos_interfaces.msg import DynamicCoefficients
        if kind not in HOSTILE_KINDS:
            raise ValueError(f'kind = {kind!r}: must be one of {HOSTILE_KINDS}')
        if kind == 'wrong_names':
            return msg_type is JointState
        if kind == 'wrong_length':
            return msg_type in (JointState, DynamicCoefficients)
        return True

    @staticmethod
    def make(kind: str, template, now_ns: int, rng, frame_id: Optional[str] = None,
             period_ns: int = DEFAULT_PERIOD_NS):
        """Return the hostile sample (class docstring); frame_id: set it when given."""
        if not HostileSample.applies(type(template), kind):
            raise ValueError(f'{kind} does not apply to {type(template).__name__}')
        if kind == 'garbage':
            return garbage_bytes(template, rng)
        stamp_ns = int(now_ns)
        if kind == 'past':
            stamp_ns = max(0, stamp_ns - int(PAST_S * 1e9))
        elif kind == 'future':
            stamp_ns += int(FUTURE_S * 1e9)
        elif kind == 'future_burst':
            stamp_ns = (BURST_FAR_SEC * 10 ** 9 if rng.random() < 0.5
                        else stamp_ns + int(BURST_AHEAD_S * 1e9))
        if kind == 'empty':
            msg = type(template)()
        else:
            msg = copy.deepcopy(template)
            if kind not in STAMP_KINDS + ('future_burst', 'flood'):
                getattr(HostileSample, '_' + type(template).__name__)(msg, kind, rng)
        ns_to_stamp(stamp_ns, msg.header.stamp)
        if frame_id is not None:
            msg.header.frame_id = frame_id
        return msg

    @staticmethod
    def _JointState(msg, kind: str, rng) -> None:
        lower, upper, velocity, effort = _limits()
        fields = [f for f in JOINT_ARRAYS if len(getattr(msg, f))]
        if kind == 'wrong_names':
            msg.name = rng.choice((
                ['joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint7'],
                list(reversed(JOINT_NAMES)), [n.upper() for n in JOINT_NAMES]))
            return
        for field in fields:
            values = [float(v) for v in getattr(msg, field)]
            if kind in ('nan', 'inf'):
                values[0] = float(kind)
            elif kind == 'wrong_length':
                n = rng.choice((1, 2, 3, 4, 5, 7, 8, 12))
                values = (values * 2)[:n]
            elif kind == 'huge':
                values = [_huge(rng) for _ in values]
            elif kind == 'random':
                lo, hi = {'position': (lower, upper), 'velocity': (-velocity, velocity),
                          'effort': (-effort, effort)}[field]
                values = [rng.uniform(a, b) for a, b in zip(lo, hi)]
            setattr(msg, field, values)

    @staticmethod
    def _WrenchStamped(msg, kind: str, rng) -> None:
        f, m = msg.wrench.force, msg.wrench.torque
        if kind in ('nan', 'inf'):
            setattr(f, 'xyz'[rng.randrange(3)], float(kind))
        elif kind == 'huge':
            for v in (f, m):
                v.x, v.y, v.z = (_huge(rng) for _ in range(3))
        elif kind == 'random':
            for v, limit in zip((f, m), SENSOR_RANGE):
                v.x, v.y, v.z = (rng.uniform(-limit, limit) for _ in range(3))

    COEFFICIENT_ARRAYS = ('q', 'j0', 'lambda0', 'b_tilde', 'c_tilde', 'g', 'omega',
                          'omega_tilde', 'position_d', 'rotation_d', 'twist_d', 'accel_d',
                          'wrench_d', 'k_f', 'k_vf', 'k_m', 'k_vm', 'm_effective')
    COEFFICIENT_DYNAMICS = ('j0', 'lambda0', 'b_tilde', 'c_tilde', 'g')

    @staticmethod
    def _DynamicCoefficients(msg, kind: str, rng) -> None:
        if kind in ('nan', 'inf'):
            j0 = list(msg.j0)
            j0[0] = float(kind)
            msg.j0 = j0
        elif kind == 'wrong_length':
            name = rng.choice(HostileSample.COEFFICIENT_ARRAYS[:6])
            setattr(msg, name, list(getattr(msg, name))[:-1])
        elif kind == 'huge':
            for name in HostileSample.COEFFICIENT_DYNAMICS:
                setattr(msg, name, [_huge(rng) for _ in getattr(msg, name)])
        elif kind == 'random':
            for name in HostileSample.COEFFICIENT_ARRAYS:
                values = list(getattr(msg, name))
                scale = max([abs(v) for v in values] + [1e-3])
                setattr(msg, name, [rng.uniform(-scale, scale) for _ in values])

    @staticmethod
    def _TaskSpec(msg, kind: str, rng) -> None:
        if kind in ('nan', 'inf'):
            msg.pose_d.position.x = float(kind)
        elif kind == 'huge':
            field = rng.randrange(5)
            value = _huge(rng)
            if field == 0:
                msg.pose_d.position.x = value
            elif field == 1:
                msg.twist_d.linear.x = value
            elif field == 2:
                msg.wrench_d.force.z = value
            elif field == 3:
                msg.use_gains = True
                msg.gains.kp_position = abs(value)
            else:
                msg.environment_stiffness = abs(value)
        elif kind == 'random':
            u = rng.uniform
            msg.mode = rng.randrange(256) if rng.random() < 0.25 else rng.randrange(3)
            for q in (msg.force_frame, msg.moment_frame, msg.pose_d.orientation):
                q.x, q.y, q.z, q.w = (u(-1.0, 1.0) for _ in range(4))
            msg.sigma_f = [rng.randrange(3) for _ in range(3)]
            msg.sigma_r = [rng.randrange(3) for _ in range(3)]
            p = msg.pose_d.position
            p.x, p.y, p.z = (u(-1.5, 1.5) for _ in range(3))
            for v, s in ((msg.twist_d.linear, 2.0), (msg.twist_d.angular, 5.0),
                         (msg.accel_d.linear, 20.0), (msg.accel_d.angular, 20.0),
                         (msg.wrench_d.force, 100.0), (msg.wrench_d.torque, 10.0)):
                v.x, v.y, v.z = (u(-s, s) for _ in range(3))
            msg.twist_duration_s = u(-1.0, 10.0)
            msg.use_gains = rng.random() < 0.5
            for name in ('kp_position', 'kv_position', 'kp_orientation', 'kv_orientation',
                         'k_f', 'k_vf', 'k_m', 'k_vm'):
                setattr(msg.gains, name, u(-10.0, 1e4))
            msg.environment_stiffness = u(-1e6, 1e7)
            msg.force_rise_time_s = u(-0.1, 1.0)
