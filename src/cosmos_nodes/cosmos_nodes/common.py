"""
Plumbing shared by the COSMOS nodes: QoS, sim-time ticks, parameters, diagnostics.

Nothing here computes control; the mathematics lives in the pure ``cosmos_control`` library.

Time: every control message is stamped with the simulated time of the joint state it belongs
to, t_k = k * T_servo (T_servo = 1 / servo_rate_hz). The integer k is the control tick. In
lockstep mode a node answers tick k only with inputs stamped t_k (or, for the dynamic
coefficients, with the tick at which the high-level processor last ran), so a run is the
same on a slow or a loaded machine.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import traceback
from typing import Any, Callable, Dict, Iterable, Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# QoS (written down in README, 'Topics and QoS'):
# Control topics (joint states, raw sensor readings, wrench, coefficients, torque
# contributions): BEST_EFFORT, KEEP_LAST 1, VOLATILE. Depth 1 because only the newest sample
# is ever useful to a servo. Best effort because a RELIABLE writer blocks inside publish()
# when a reader stops taking samples (seen here with Fast DDS: a test-side subscriber that
# was not being spun froze the simulator and the dynamics node inside publish()), and a
# control loop must never wait on an observer. Lockstep
# stays exact without reliability: the simulator re-sends a tick nobody answered within
# resend_period_s and every node answers a re-sent tick again, so a lost sample delays a
# tick by that period and changes nothing in the result.
CONTROL_QOS = QoSProfile(
    reliability=ReliabilityPolicy.BEST_EFFORT,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.VOLATILE,
)
# The dynamics node's /joint_states reader keeps two: it is off the tick's critical path
# (coefficients_due), so the simulator may publish tick k+1 before the node has taken tick k;
# with one, an update tick's state would be replaced and its coefficients never computed.
DYNAMICS_JOINT_QOS = QoSProfile(
    reliability=ReliabilityPolicy.BEST_EFFORT,
    history=HistoryPolicy.KEEP_LAST,
    depth=2,
    durability=DurabilityPolicy.VOLATILE,
)
# Task specifications: RELIABLE, depth 1. Publishers are TRANSIENT_LOCAL (readers that
# want the last one, e.g. a recorder, get it). The dynamics node reads them VOLATILE
# (compatible; DDS then delivers nothing published before the reader matched), so a
# publisher waits for the match (get_subscription_count) before it publishes, as task_spec
# and the Observer do. A transient-local reader in the dynamics node would take, after a
# restart, the last specification of a publisher still up and resume that motion by itself
# (seen: a killed and restarted dynamics node accepted the replayed impact-transition task
# before it knew of the hold, and the arm pressed on after the reset).
TASK_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
TASK_READER_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.VOLATILE,
)
STATUS_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
)

# The safe hold (cosmos_control.safety; README 'Safety'): any node may request it, the
# simulator (the drive side) latches it and publishes its state; /safety/reset leaves it.
SAFETY_STATE_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
HOLD_REQUEST_TOPIC = '/safety/hold_request'
SAFETY_STATE_TOPIC = '/safety/state'
SAFETY_RESET_SERVICE = '/safety/reset'

JOINT_NAMES = ('joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6')


def stamp_to_ns(stamp) -> int:
    """builtin_interfaces/Time to integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp) -> None:
    """Fill a builtin_interfaces/Time in place from integer nanoseconds."""
    stamp.sec = int(ns // 1_000_000_000)
    stamp.nanosec = int(ns % 1_000_000_000)


def tick_of(stamp, period_ns: int) -> int:
    """Control tick k of a stamp t_k = k * period."""
    return int(round(stamp_to_ns(stamp) / period_ns))


def coefficients_due(tick: int, decimation: int) -> int:
    """
    Lockstep: the tick whose coefficients the servos use to answer ``tick``.

    The dynamics node computes coefficients from the joint state of every ``decimation``-th
    tick; the servos take them from the NEXT tick on, up to and including the next update's
    tick: tick k uses those of the last update tick before k (tick 0 those of tick 0). As in
    COSMOS (section 5), where the high-level processor's result reaches the servos after it
    has been computed, the dynamics node is never on a tick's critical path: its
    computation overlaps the sensor and servo work of the same tick.
    """
    return 0 if tick <= 0 else decimation * ((tick - 1) // decimation)


#: Coefficient messages a servo keeps by tick: the ones in use (coefficients_due), those of
#: the update that may already be there, one spare.
COEFFICIENT_HISTORY = 3


# ----------------------------------------------------------------------------- parameters

class ParameterError(ValueError):
    """A parameter value outside its limits; the message names parameter, value and limit."""


@dataclass(frozen=True)
class ParamSpec:
    """
    A declared parameter: name, default, description and a check.

    ``check(value)`` returns None when the value is acceptable, otherwise a text stating the
    limit (e.g. 'must be > 0'), which becomes part of the error message.
    """

    name: str
    default: Any
    description: str
    check: Optional[Callable[[Any], Optional[str]]] = None
    read_only: bool = False


def positive(value) -> Optional[str]:
    ok = isinstance(value, (int, float)) and math.isfinite(value) and value > 0
    return None if ok else 'must be a finite number > 0'


def non_negative(value) -> Optional[str]:
    ok = isinstance(value, (int, float)) and math.isfinite(value) and value >= 0
    return None if ok else 'must be a finite number >= 0'


def in_range(lo: float, hi: float) -> Callable[[Any], Optional[str]]:
    def check(value) -> Optional[str]:
        ok = isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi
        return None if ok else f'must be in [{lo}, {hi}]'
    return check


def one_of(*choices) -> Callable[[Any], Optional[str]]:
    def check(value) -> Optional[str]:
        return None if value in choices else f'must be one of {list(choices)}'
    return check


def finite_list(length: int) -> Callable[[Any], Optional[str]]:
    def check(value) -> Optional[str]:
        try:
            values = [float(v) for v in value]
        except (TypeError, ValueError):
            return f'must be a list of {length} numbers'
        if len(values) != length or not all(math.isfinite(v) for v in values):
            return f'must be a list of {length} finite numbers'
        return None
    return check


def check_value(spec: ParamSpec, value) -> None:
    """Raise ParameterError naming the parameter, the value and the limit."""
    if spec.check is None:
        return
    problem = spec.check(value)
    if problem is not None:
        raise ParameterError(f"parameter '{spec.name}' = {value!r}: {problem}")


def declare_parameters(node: Node, specs: Iterable[ParamSpec],
                       on_change: Optional[Callable[[Dict[str, Any]], None]] = None,
                       cross_check: Optional[Callable[[Dict[str, Any]], None]] = None
                       ) -> Dict[str, Any]:
    """
    Declare, read and validate parameters; validate every later change too.

    Returns the current values. Raises ParameterError at start-up for a bad value.
    A later change that fails its check (or ``cross_check`` on the merged values) is refused
    with the reason, and the running values stay as they were. An accepted change is passed
    to ``on_change`` (a dict of the changed names).
    """
    specs = list(specs)
    by_name = {s.name: s for s in specs}
    values: Dict[str, Any] = {}
    for spec in specs:
        descriptor = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
        values[spec.name] = node.declare_parameter(spec.name, spec.default, descriptor).value
    for spec in specs:
        check_value(spec, values[spec.name])
    if cross_check is not None:
        cross_check(values)

    def _on_set(params) -> SetParametersResult:
        changed = {}
        try:
            for param in params:
                spec = by_name.get(param.name)
                if spec is None:
                    continue
                check_value(spec, param.value)
                changed[param.name] = param.value
            if cross_check is not None:
                cross_check({**values, **changed})
        except ParameterError as err:
            node.get_logger().error(str(err))
            return SetParametersResult(successful=False, reason=str(err))
        values.update(changed)
        if changed and on_change is not None:
            on_change(changed)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(_on_set)
    return values


# ----------------------------------------------------------------------------- diagnostics

class Status:
    """Publishes this node's status on /diagnostics (diagnostic_msgs/DiagnosticArray)."""

    OK = DiagnosticStatus.OK
    WARN = DiagnosticStatus.WARN
    ERROR = DiagnosticStatus.ERROR

    def __init__(self, node: Node):
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', STATUS_QOS)
        self.level = self.OK
        self.message = 'starting'

    def report(self, level, message: str, **values) -> None:
        self.level, self.message = level, message
        status = DiagnosticStatus(level=level, name=self._node.get_name(), message=message,
                                  hardware_id='puma560')
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = self._node.get_clock().now().to_msg()
        array.status = [status]
        self._pub.publish(array)


def guarded(node: Node, status: Status, callback: Callable) -> Callable:
    """
    Wrap a callback: an exception is logged with its cause and reported, not raised.

    The process stays up; what the node then does (stop commanding) is the node's decision,
    through its ``on_callback_error`` method when it has one.
    """
    def wrapper(*args):
        try:
            return callback(*args)
        except Exception as err:  # noqa: BLE001 - a control node must not die on one sample
            node.get_logger().error(
                f'{callback.__name__} failed: {err!r}\n{traceback.format_exc()}')
            status.report(Status.ERROR, f'{callback.__name__} failed: {err!r}')
            handler = getattr(node, 'on_callback_error', None)
            if handler is not None:
                handler(err)
            return None
    wrapper.__name__ = getattr(callback, '__name__', 'callback')
    return wrapper


class ReadyLine:
    """
    Log one line, 'ready: ...', the first time the node has done its job.

    What a user waits for after `ros2 run` (README, 'Running nodes'): every node says when
    its first output went out, and the simulator when the graph is complete and ticking.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self.done = False

    def __call__(self, text: str) -> None:
        if not self.done:
            self.done = True
            self._node.get_logger().info(f'ready: {text}')


class HoldRequester:
    """
    Ask the drive for the safe hold: publishes on /safety/hold_request.

    DiagnosticStatus: level ERROR, name = this node, message = the reason. The same reason is
    logged once per run of requests (a persisting fault requests the hold every tick).
    """

    def __init__(self, node: Node, status: 'Status'):
        from diagnostic_msgs.msg import DiagnosticStatus
        self._node = node
        self._status = status
        self._msg_type = DiagnosticStatus
        self._pub = node.create_publisher(DiagnosticStatus, HOLD_REQUEST_TOPIC, STATUS_QOS)
        self.last_reason: Optional[str] = None
        self.count = 0

    def request(self, reason: str) -> None:
        self.count += 1
        self._pub.publish(self._msg_type(level=self._msg_type.ERROR, name=self._node.get_name(),
                                         message=reason, hardware_id='puma560'))
        if reason != self.last_reason:
            self._node.get_logger().error(f'hold requested: {reason}')
            self._status.report(Status.ERROR, f'hold requested: {reason}')
        self.last_reason = reason

    def clear(self) -> None:
        self.last_reason = None

    def drop(self, monitor, problem: str, label: str = '') -> None:
        """
        Drop a bad sample: log it (throttled), count it, report it on /diagnostics.

        ``monitor`` is the input's SampleMonitor; its max_consecutive bad samples in a row
        request the hold.
        """
        prefix = f'{label}: ' if label else ''
        self._node.get_logger().warning(f'{prefix}sample dropped: {problem}',
                                        throttle_duration_sec=1.0)
        too_many = monitor.bad(problem)
        self._status.report(Status.WARN, f'{prefix}bad sample dropped ({monitor.total} so '
                            f'far): {problem}')
        if too_many:
            self.request(monitor.describe())


def joint_state_problem(msg, last) -> Optional[str]:
    """
    Return why a sensor_msgs/JointState is unacceptable, or None.

    Names and order must be JOINT_NAMES, position and velocity six finite values each, and
    the stamp must not go backwards from ``last`` (the previous accepted one, or None).
    """
    if list(msg.name) != list(JOINT_NAMES):
        return f'name = {list(msg.name)}: expected {list(JOINT_NAMES)}'
    for field in ('position', 'velocity'):
        values = getattr(msg, field)
        if len(values) != len(JOINT_NAMES):
            return f'{field} has {len(values)} values: expected {len(JOINT_NAMES)}'
        if not all(math.isfinite(v) for v in values):
            return f'{field} = {list(values)}: not finite'
    if last is not None and stamp_to_ns(msg.header.stamp) < stamp_to_ns(last.header.stamp):
        return (f'stamp {stamp_to_ns(msg.header.stamp) * 1e-9:.3f} s goes backwards (last '
                f'{stamp_to_ns(last.header.stamp) * 1e-9:.3f} s)')
    return None


def shared_rate_specs() -> list:
    """Return the rates every node must agree on (config/cosmos.yaml, section '/**')."""
    return [
        ParamSpec('servo_rate_hz', 200.0,
                  'Control tick rate: servo rate and simulator control period (COSMOS: 200 Hz).',
                  in_range(1.0, 10000.0)),
        ParamSpec('dynamics_rate_hz', 100.0,
                  'Rate of the high-level dynamic coefficients (COSMOS: 100 Hz); '
                  'servo_rate_hz / dynamics_rate_hz must be a whole number.',
                  in_range(0.1, 10000.0)),
        ParamSpec('lockstep', True,
                  'true: the simulator advances a tick only when every contribution for it '
                  'has arrived; false: real time, wall-clock paced.',
                  one_of(True, False)),
        ParamSpec('realtime_priority', 0,
                  'SCHED_FIFO priority of every thread of the process, those of rclpy and '
                  'the middleware included (0: the normal scheduler). Needs CAP_SYS_NICE or '
                  'an RLIMIT_RTPRIO at least this high; without them the node says so and '
                  'runs on the normal scheduler.', in_range(0, 98), read_only=True),
    ]


def check_rates(values: Dict[str, Any]) -> None:
    """servo_rate_hz must be a whole multiple of dynamics_rate_hz."""
    ratio = values['servo_rate_hz'] / values['dynamics_rate_hz']
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
        raise ParameterError(
            f"parameter 'dynamics_rate_hz' = {values['dynamics_rate_hz']!r}: servo_rate_hz "
            f"({values['servo_rate_hz']}) / dynamics_rate_hz must be a whole number >= 1")


def decimation(values: Dict[str, Any]) -> int:
    """Control ticks per high-level (dynamics) update."""
    return int(round(values['servo_rate_hz'] / values['dynamics_rate_hz']))


def period_ns(values: Dict[str, Any]) -> int:
    """Control period in integer nanoseconds."""
    return int(round(1e9 / values['servo_rate_hz']))


def default_urdf_path() -> str:
    """urdf/puma560.urdf as installed by cosmos_bringup (share/cosmos_bringup/urdf)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
    try:
        return get_package_share_directory('cosmos_bringup') + '/urdf/puma560.urdf'
    except PackageNotFoundError:
        return ''


def model_specs() -> list:
    """Parameters naming the robot model and the operational point."""
    return [
        ParamSpec('urdf_path', default_urdf_path(),
                  'Robot description (URDF file); default: share/cosmos_bringup/urdf/'
                  'puma560.urdf.', existing_file, read_only=True),
        ParamSpec('contact_frame', 'finger_contact',
                  'Operational point: URDF frame at the finger-tip contact point.',
                  _non_empty, read_only=True),
    ]


def existing_file(value) -> Optional[str]:
    import os
    if isinstance(value, str) and os.path.isfile(value):
        return None
    return 'must name an existing file'


def _non_empty(value) -> Optional[str]:
    return None if isinstance(value, str) and value else 'must be a non-empty string'


def set_realtime_priority(priority: int) -> Optional[str]:
    """
    Put every thread of this process under SCHED_FIFO at ``priority`` (0: leave as it is).

    Applied to each thread in /proc/self/task, so the middleware's receive threads (created
    with the node) are scheduled like the executor's: a real-time executor fed by a
    normal-priority receive thread would wait for it behind every other process. Returns
    None, or the reason it could not be done (the threads keep their scheduling).
    """
    import os

    def every_thread(policy: int, value: int) -> None:
        for tid in os.listdir('/proc/self/task'):
            try:
                os.sched_setscheduler(int(tid), policy, os.sched_param(value))
            except ProcessLookupError:
                pass            # a thread that has just ended

    if priority <= 0:
        return None
    try:
        every_thread(os.SCHED_FIFO, priority)
    except OSError as err:
        every_thread(os.SCHED_OTHER, 0)     # none left half-way
        return (f"parameter 'realtime_priority' = {priority}: SCHED_FIFO refused ({err}); it "
                'needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least this priority (limit '
                f'{_rtprio_limit()}); running on the normal scheduler')
    return None


def _rtprio_limit() -> str:
    import resource
    soft, _ = resource.getrlimit(resource.RLIMIT_RTPRIO)
    return 'unlimited' if soft == resource.RLIM_INFINITY else str(soft)


def make_executor():
    """
    Return the executor that spins a COSMOS node (environment variable COSMOS_EXECUTOR).

    'events' (default): rclpy.experimental.EventsExecutor, whose dispatch is C++; 'single':
    rclpy's SingleThreadedExecutor, which rebuilds its wait set in Python on every callback
    and so costs several times more CPU per message (scripts/benchmark measures both).
    """
    import os

    import rclpy.executors
    choice = os.environ.get('COSMOS_EXECUTOR', 'events')
    if choice == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    if choice == 'single':
        return rclpy.executors.SingleThreadedExecutor()
    raise ValueError(f"COSMOS_EXECUTOR = {choice!r}: must be 'events' or 'single'")


class _StopRequest:
    """Set by SIGINT / SIGTERM; the spin loop ends at its next turn (no exception raised)."""

    def __init__(self) -> None:
        self.signal = None

    def __call__(self, signum, frame) -> None:
        self.signal = signum


def spin(executor, stop: Optional[_StopRequest] = None) -> None:
    """
    Spin ``executor`` until its context shuts down or ``stop`` is set (Ctrl-C).

    spin_once with a finite timeout: in these wheels (rclpy 7.1.6) EventsExecutor.spin() and
    spin_once() without a timeout busy-wait without running any callback.
    """
    while executor.context.ok() and (stop is None or stop.signal is None):
        executor.spin_once(timeout_sec=0.1)


def run_node(factory: Callable[[], Node], args=None) -> None:
    """
    ros2/demos main(): init, spin, clean shutdown on Ctrl-C or external shutdown.

    The node is spun by ``make_executor()``. A ParameterError at construction is printed as
    one clear line and exits with status 2.
    """
    import signal
    import sys

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    # rclpy's own SIGINT handler would shut the context down before the node could send its
    # last message, and a KeyboardInterrupt raised inside a callback is logged as a fatal
    # error with a traceback. Instead SIGINT / SIGTERM set a flag, the spin loop ends, and the
    # node's on_shutdown() (simulator: latch the hold; servos: request it) still publishes.
    stop = _StopRequest()
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = factory()
        problem = set_realtime_priority(getattr(node, 'params', {}).get('realtime_priority', 0))
        if problem is not None:
            node.get_logger().warning(problem)
        executor = make_executor()
        executor.add_node(node)
        spin(executor, stop)
        handler = getattr(node, 'on_shutdown', None)
        if stop.signal is not None and handler is not None and rclpy.ok():
            handler()
    except ParameterError as err:
        print(f'error: {err}', file=sys.stderr)
        rclpy.try_shutdown()
        sys.exit(2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
