"""
CosmosNode: the plumbing every COSMOS node shares, so that a node only defines its role.

Parameters (the shared rates and the real-time priority, the node's own specs, checked at
start-up and on every change), the status on /diagnostics, the readiness line, hold
requests, callbacks that log an exception and request the hold instead of raising, the
count of bad samples per input, the stamp and flood rules of every input with the
node's own clock (cosmos_nodes.inputs), re-armed when the safe hold starts and ends
(/safety/state), the robot model from cosmos_description, and the benchmark's tick
recorder; the size limit of every input (cosmos_nodes.bounds), judged before a sample is
read.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Dict, Iterable, Optional, Sequence, Union

from cosmos_control import load_model, SampleMonitor
from cosmos_control.operational_space import attach_payload
from cosmos_description import Robot
from cosmos_nodes.bounds import input_limit, SizeLimit, type_name
from cosmos_nodes.diagnostics import guarded, HoldRequester, ReadyLine, Status, Throttle
from cosmos_nodes.inputs import (FloodGuard, ReceiverClock, SafetyFollower, StampRule,
                                 take_sample)
from cosmos_nodes.lockstep import period_ns, tick_of
from cosmos_nodes.parameters import (declare_parameters, declare_robot, input_size_specs,
                                     ParamSpec, shared_rate_specs)
from cosmos_nodes.samples import JointStateCheck
from cosmos_nodes.timing import TickRecorder
from cosmos_nodes.topics import SAFETY_STATE_QOS, SAFETY_STATE_TOPIC
from cosmos_nodes.wire import read_joint_state
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.node import Node
from rclpy.serialization import deserialize_message

#: What a raw subscription delivers: the serialized message.
SERIALIZED = (bytes, bytearray, memoryview)


class Input:
    """One input's flood budget and stamp rule (cosmos_nodes.inputs)."""

    def __init__(self, topic: str, lead: int, period_s: float, rate_hz: float,
                 trigger: bool) -> None:
        self.topic = topic
        self.flood = FloodGuard(topic, rate_hz)
        self.stamps = StampRule(topic, lead, period_s, trigger=trigger)

    def rearm(self) -> None:
        self.flood.rearm()
        self.stamps.rearm()


class CosmosNode(Node):
    """
    A COSMOS node (module docstring). Subclasses declare their parameters through it.

    Attributes: ``robot`` (cosmos_description), ``params`` (name -> value, kept current),
    ``status``, ``ready``
    (``ready(text)`` once), ``holds`` (HoldRequester), ``timing`` (None unless the
    benchmark asks), ``period_ns`` (the control period), and after ``load_model`` the robot
    ``model`` and its ``joint_names``; ``clock`` (ReceiverClock), ``holding`` (the
    simulator's safe hold, after ``watch_safety``).
    """

    def __init__(self, name: str,
                 specs: Union[Iterable[ParamSpec], Callable[[Robot], Iterable[ParamSpec]]],
                 on_change: Optional[Callable[[Dict[str, Any]], None]] = None,
                 cross_check: Optional[Callable[[Dict[str, Any]], None]] = None,
                 **node_options) -> None:
        """
        Declare the parameter ``robot`` first, then ``specs``.

        ``specs`` may be a function of the robot (cosmos_description.Robot): the defaults
        that are the robot's facts then come from the robot the parameter names.
        """
        super().__init__(name, **node_options)
        self.robot = declare_robot(self)
        if callable(specs):
            specs = specs(self.robot)
        self.status = Status(self, self.robot.name)
        self.ready = ReadyLine(self)
        self.holds = HoldRequester(self, self.status)
        self.timing = TickRecorder.from_environment(name)   # benchmark only
        self._on_change = on_change
        self.inputs: Dict[str, Input] = {}
        self.size_limits: Dict[str, SizeLimit] = {}
        self.unread_count: Dict[str, int] = {}     # samples dropped unread, by topic
        self.clock: Optional[ReceiverClock] = None
        self.params = declare_parameters(self, shared_rate_specs() + input_size_specs()
                                         + list(specs),
                                         on_change=self._changed, cross_check=cross_check)
        self.params['robot'] = self.robot.name
        self.period_ns = period_ns(self.params)
        self.clock = ReceiverClock(self.period_ns * 1e-9)
        self.holding = False
        self.safety = SafetyFollower()
        self._limited = Throttle(1.0)                    # report_limited
        self._throttles: Dict[str, Throttle] = {}      # warn_throttled, by key
        self._last_joint = None     # (tick, positions) of the last joint state taken

    def _changed(self, changed: Dict[str, Any]) -> None:
        self.period_ns = period_ns(self.params)
        if self.clock is not None:
            self.clock.period_s = self.period_ns * 1e-9
        for gate in self.inputs.values():
            gate.stamps.period_s = self.period_ns * 1e-9
            gate.flood.rate_hz = float(self.params['servo_rate_hz'])
        if self._on_change is not None:
            self._on_change(changed)

    def load_model(self, urdf_path: Optional[str] = None):
        """
        Return the controller's model of the robot: its URDF, the load cells locked.

        Sets ``joint_names``: the joints every JointState of the graph names, in order.
        With the parameter rotor_inertia (parameters.rotor_spec) the joints carry the robot
        description's reflected rotor inertias as armature; with tool_mass_kg > 0
        (parameters.tool_specs) the body that carries contact_frame carries the tool too,
        a point mass at tool_cog_m in that frame (operational_space.attach_payload). Both
        are read at this call: a later change of either does not reach the model.
        """
        rotors = self.params.get('rotor_inertia', False)
        model = load_model(urdf_path or self.robot.urdf_path,
                           locked_joints=self.robot.load_cell_joints,
                           armature=self.robot.rotor_inertia if rotors else None)
        # the tool (parameters.tool_specs), as it is at start-up; none: the model unchanged
        self.model = attach_payload(
            model, self.params.get('contact_frame', self.robot.contact_frame),
            self.params.get('tool_mass_kg', 0.0),
            [float(c) for c in self.params.get('tool_cog_m', (0.0, 0.0, 0.0))])
        self.joint_names: Sequence[str] = tuple(self.model.names[1:])
        self.joint_check = JointStateCheck.of(self.model)
        return self.model

    # ------------------------------------------------------------------ inputs
    def declare_input(self, topic: str, msg_type, lead: int = 1,
                      trigger: Optional[bool] = None) -> Input:
        """
        Declare an input of ``msg_type``: its stamp rule, flood budget and size limit.

        ``lead``: ticks ahead at most (inputs.StampRule); the size limit: ``bound_input``.

        ``trigger``: the input sets the node's clock (``take_stamp``); by default
        /joint_states, every node's trigger but the commander's (it has none).
        """
        trigger = topic == '/joint_states' if trigger is None else trigger
        self.bound_input(topic, msg_type)
        self.inputs[topic] = Input(topic, lead, self.period_ns * 1e-9,
                                   self.params['servo_rate_hz'], trigger)
        return self.inputs[topic]

    def flooded(self, topic: str, clock: Optional[float] = None) -> bool:
        """
        Return True when a sample of ``topic`` arriving now is beyond its flood budget.

        The caller drops it; the excess is reported on /diagnostics at most once a second.
        Judge this first: a flood costs the node the least so. ``clock``: the node's tick
        when it keeps its own (the simulator); by default the ReceiverClock's.
        """
        wall = time.monotonic()
        gate = self.inputs[topic]
        if gate.flood.admit(self.clock.now(wall) if clock is None else clock, wall):
            return False
        self.report_limited(gate.flood.report)
        return True

    def report_limited(self, line: Callable[[], Optional[str]]) -> None:
        """Log and report ``line()`` on /diagnostics, at most once a second (else nothing)."""
        if self._limited.is_due():
            text = line()
            if text and self._limited.due():
                self.get_logger().warning(text)
                self.status.report(Status.WARN, text)

    def warn_throttled(self, key: str, text: str, period_s: float = 1.0) -> None:
        """Log ``text`` at most once per ``period_s`` for ``key`` (diagnostics.Throttle)."""
        throttle = self._throttles.setdefault(key, Throttle(period_s))
        if throttle.due():
            self.get_logger().warning(text)

    def bound_input(self, topic: str, msg_type) -> SizeLimit:
        """
        Declare the largest serialized message of ``topic`` (bounds.input_limit).

        From its type, the robot's joint count and the parameters input_size_specs
        (max_path_poses for a Path); ``oversize`` and ``read_bounded`` judge by it.
        """
        joints = len(getattr(self, 'joint_names', self.robot.arm_joints))
        limit = input_limit(self.resolve_topic_name(topic), msg_type, joints, self.params)
        self.size_limits[topic] = limit
        return limit

    def oversize(self, topic: str, data) -> Optional[str]:
        """Return why serialized ``data`` of ``topic`` is refused by its size, or None."""
        if not isinstance(data, SERIALIZED):
            return None     # a message object (a test calling the callback)
        return self.size_limits[topic].problem(len(data))

    def refused_by_size(self, topic: str, data) -> bool:
        """Return True when ``data`` of ``topic`` is too large (``report_unread``)."""
        problem = self.oversize(topic, data)
        if problem is not None:
            self.report_unread(topic, problem)
        return problem is not None

    def report_unread(self, topic: str, problem: str) -> None:
        """Count a sample dropped unread; report it at most once a second."""
        count = self.unread_count[topic] = self.unread_count.get(topic, 0) + 1
        self.report_limited(lambda: f'sample dropped ({count} so far): {problem}')

    def read_bounded(self, topic: str, data, msg_type,
                     refuse: Optional[Callable[[str, Any], None]] = None):
        """
        Return the message of ``data`` (serialized bytes of ``topic``) once within its limit.

        A larger sample is not deserialized, and bytes that are not a ``msg_type`` cannot
        be: None is returned, and ``refuse(problem, data)`` reports it (by default
        ``report_unread``). A message object is returned as it is (a test calling the
        callback).
        """
        problem = self.oversize(topic, data)
        if problem is None and isinstance(data, SERIALIZED):
            try:
                return deserialize_message(bytes(data), msg_type)
            except (RuntimeError, ValueError) as err:   # rclpy's RMWError: a RuntimeError
                problem = (f'{self.size_limits[topic].topic}: {len(data)} bytes that are not '
                           f'a {type_name(msg_type)} ({err})')
        if problem is None:
            return data
        if refuse is None:
            self.report_unread(topic, problem)
        else:
            refuse(problem, data)
        return None

    def take_stamp(self, topic: str, stamp) -> Optional[str]:
        """
        Judge a sample's stamp (inputs.take_sample); None: taken, the reference updated.

        Call it last, once the sample's values are checked. A sample of the node's trigger
        (``declare_input``: the joint state of a tick) sets the node's clock. Otherwise
        return the problem (naming the topic and the stamp): the caller drops the sample
        as bad; nothing has changed.
        """
        return take_sample(self.inputs[topic].stamps, self.clock,
                           tick_of(stamp, self.period_ns), time.monotonic())

    def joint_state_problem(self, msg) -> Optional[str]:
        """
        Judge a joint state (every node's trigger); None: it is the node's clock now.

        Its values (samples.JointStateCheck), its step from the last one taken (a jump no
        joint can make) and its stamp (``take_stamp``), in that order; the problem names
        the topic.
        """
        problem = self.joint_check.problem(msg)
        if problem is None and self._last_joint is not None:
            tick = tick_of(msg.header.stamp, self.period_ns)
            last_tick, last_q = self._last_joint
            problem = self.joint_check.jump_problem(msg.position, tick - last_tick, last_q,
                                                    self.period_ns * 1e-9)
        if problem is not None:
            return f'/joint_states: {problem}'
        problem = self.take_stamp('/joint_states', msg.header.stamp)
        if problem is None:
            self._last_joint = (tick_of(msg.header.stamp, self.period_ns), msg.position)
        return problem

    def take_joint_state(self, msg, monitor: SampleMonitor):
        """
        Return a joint state read (bytes or a JointState) and judged (joint_state_problem).

        None: the sample was bad, and is dropped and counted on ``monitor`` (``drop``);
        otherwise ``monitor`` counts it good.
        """
        topic = '/joint_states'
        problem = self.oversize(topic, msg)
        if problem is not None:
            return self.drop(monitor, problem, topic)
        try:
            msg = read_joint_state(msg)
        except ValueError as err:
            return self.drop(monitor, str(err), topic)
        problem = self.joint_state_problem(msg)
        if problem is not None:
            return self.drop(monitor, problem, topic)
        monitor.good()
        return msg

    def rearm_inputs(self) -> None:
        """
        Forget every input's stamp reference and the last joint state; keep the clock.

        Kept, the clock goes on with the wall time: after a re-arm no sample ahead of it is
        taken either, and a trigger may go back to any tick (inputs: module docstring).
        """
        self._last_joint = None
        for gate in self.inputs.values():
            gate.rearm()

    def watch_safety(self) -> None:
        """Follow /safety/state: ``holding``; re-arm the inputs when the hold starts or ends."""
        self.bound_input(SAFETY_STATE_TOPIC, DiagnosticStatus)
        self.create_subscription(DiagnosticStatus, SAFETY_STATE_TOPIC,
                                 self.guard(self._on_safety_state), SAFETY_STATE_QOS, raw=True)

    def _on_safety_state(self, data) -> None:
        msg = self.read_bounded(SAFETY_STATE_TOPIC, data, DiagnosticStatus)
        if msg is None:
            return
        values = {kv.key: kv.value for kv in msg.values}
        try:
            count = int(values['holds'])
        except (KeyError, ValueError):
            count = None
        changes = self.safety.follow(values.get('state') == 'hold', count)
        missed = len(changes) == 2      # a whole hold, its start not seen
        for holding in changes:
            self.holding = holding
            self.rearm_inputs()
            self.on_safety_change(holding, f'hold {count}, not seen (its /safety/state sample '
                                  'was lost)' if missed and holding else msg.message)

    def on_safety_change(self, holding: bool, reason: str) -> None:
        """Handle the start (``holding``, its reason) or the end of the simulator's hold."""

    def guard(self, callback: Callable) -> Callable:
        """Return ``callback`` wrapped: an exception is logged, reported and held on."""
        return guarded(self, self.status, callback)

    def monitor_of(self, label: str) -> SampleMonitor:
        """Return a counter of bad samples of one input (max_bad_samples in a row: hold)."""
        return SampleMonitor(label, self.params['max_bad_samples'])

    def drop(self, monitor: SampleMonitor, problem: str, label: str = '') -> None:
        """Drop a bad sample: log it, count it, report it; too many in a row: hold."""
        self.holds.drop(monitor, problem, label)

    def on_callback_error(self, err: Exception) -> None:
        """Request the hold after an exception in a callback (``guard``)."""
        self.holds.request(f'exception in a callback: {err!r}')
