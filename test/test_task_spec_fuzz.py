"""
Random and malformed task specifications through the node that gates them (dynamics).

Property (hypothesis): the node never crashes, answers every specification, rejects exactly
those the library's validate_task rejects (same limits, same model, same joint positions:
the library test checks validate_task against an oracle of its own) with the same message
naming a task_spec field, and accepts every valid one. The test publishes the node's joint
states (a fixed configuration) and TaskSpec messages, one at a time, and reads every
decision on /dynamics/task_status; the node's parameters are config/cosmos.yaml's, as in
the graph. Twice:

- 1000 examples against a DynamicsNode in this process (one executor spins it and the
  test's node, in an rclpy context of their own that discovers no other process);
- 25 of them (the first the same derandomized search draws) against the dynamics node as
  its own process (`ros2 run`, as in the graph), over DDS.
"""

from __future__ import annotations

import os
import time

from conftest import simulator_params, start_graph, URDF
from cosmos_bringup.graph import default_params_file
from cosmos_commander.specs import find_decision, Resender
from cosmos_control import load_model, OperationalSpaceModel, TaskLimits, validate_task
from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.conversions import GAIN_FIELDS, rotation_to_quaternion_msg, task_fields
from cosmos_nodes.dynamics_node import DynamicsNode
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
from cosmos_nodes.topics import CONTROL_QOS, STATUS_QOS, TASK_QOS
from diagnostic_msgs.msg import DiagnosticStatus
from hypothesis import event, given, HealthCheck, settings, strategies as st
import numpy as np
import pinocchio as pin
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState

JOINT_NAMES = load_robot().arm_joints

PERIOD_NS = 5_000_000
Q = np.asarray(simulator_params()['initial_q'], dtype=float)
ROBOT = load_robot()
KIN = OperationalSpaceModel(load_model(URDF, ROBOT.load_cell_joints), frame=ROBOT.contact_frame)
P0, R0 = KIN.contact_pose(Q)
NAN, INF = float('nan'), float('inf')
IN_PROCESS_EXAMPLES = 1000
OVER_DDS_EXAMPLES = 25


class Feeder:
    """
    Publishes joint states at Q (one tick per call) and collects task decisions.

    obs: the test's side (an Observer, or an InProcess): .node, .task_pub, .task_status,
    .coefficients, .executor, .spin_until(predicate, timeout, what, graph); graph: what
    check_alive() checks (the graph, or the in-process node's executor).
    """

    def __init__(self, graph, obs):
        self.graph, self.obs = graph, obs
        self.pub = obs.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
        self.tick = 0
        self.count = 0

    def step(self) -> None:
        msg = JointState()
        ns_to_stamp(self.tick * PERIOD_NS, msg.header.stamp)
        msg.name = list(JOINT_NAMES)
        msg.position = Q.tolist()
        msg.velocity = [0.0] * 6
        msg.effort = [0.0] * 6
        self.pub.publish(msg)
        self.tick += 1

    def decide(self, spec: TaskSpec):
        """Publish spec with a unique stamp; return the node's decision (DiagnosticStatus)."""
        self.count += 1
        spec.header.stamp.sec = self.count
        stamp = stamp_to_ns(spec.header.stamp)
        # The node reads /task_spec volatile: a sample sent before its reader matched ours
        # is lost, so it is sent again (same stamp: decided once, repeats answered).
        resend = Resender(self.obs.task_pub, spec)      # the first send is due at once

        def answered() -> bool:
            if find_decision(self.obs.task_status[-3:], stamp) is not None:
                return True
            resend.poll()
            return False
        self.obs.spin_until(answered, 20.0, f'decision on spec {stamp}', self.graph)
        return find_decision(self.obs.task_status[-3:], stamp)

    def start(self) -> 'Feeder':
        """Wait until the node reads our specifications and has our joint state."""
        obs, graph = self.obs, self.graph
        obs.spin_until(lambda: obs.task_pub.get_subscription_count() > 0, 60.0,
                       'dynamics subscribed', graph)
        for _ in range(600):                 # until the node has our joint state
            if obs.coefficients:
                break
            self.step()
            obs.executor.spin_once(timeout_sec=0.05)
            graph.check_alive()
        assert obs.coefficients, 'dynamics published no coefficients for our joint states'
        return self


class InProcess:
    """
    A DynamicsNode and the test's node in this process, one executor spinning both.

    Their rclpy context is their own, with config/cosmos.yaml as its arguments (the graph's
    params file) and automatic discovery off: they see each other and no other process.
    """

    def __init__(self):
        old_range = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'     # read by rclpy.init
        self.context = rclpy.Context()
        try:
            rclpy.init(context=self.context,
                       args=['fuzz', '--ros-args', '--params-file', default_params_file()])
        finally:
            if old_range is None:
                os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)
            else:
                os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = old_range
        self.executor = SingleThreadedExecutor(context=self.context)
        self.dynamics = DynamicsNode(context=self.context)
        self.node = rclpy.create_node('fuzz_feeder', context=self.context)
        for node in (self.dynamics, self.node):
            self.executor.add_node(node)
        self.task_pub = self.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
        self.task_status, self.coefficients = [], []
        self.node.create_subscription(DiagnosticStatus, '/dynamics/task_status',
                                      self.task_status.append, STATUS_QOS)
        self.node.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                      self.coefficients.append, CONTROL_QOS)
        # an exception a callback raised (the node logs it and holds: a process's crash)
        self.failures = []
        on_error = self.dynamics.on_callback_error

        def record(err: Exception) -> None:
            self.failures.append(err)
            on_error(err)
        self.dynamics.on_callback_error = record

    def spin_until(self, predicate, timeout: float, what: str, graph=None) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f'{what}: not reached within {timeout} s wall time')
            self.executor.spin_once(timeout_sec=0.01)
            self.check_alive()

    def check_alive(self) -> None:
        """Fail if a callback of the node raised (the process's crash, in this process)."""
        assert not self.failures, f'dynamics: exception in a callback: {self.failures[0]!r}'

    def destroy(self) -> None:
        for node in (self.node, self.dynamics):
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope='module')
def in_process():
    side = InProcess()
    try:
        yield Feeder(side, side).start()
    finally:
        side.destroy()


@pytest.fixture(scope='module')
def over_dds(ros, tmp_path_factory):
    graph, obs = start_graph(str(tmp_path_factory.mktemp('fuzz')), order=['dynamics'],
                             wait=False, name='fuzz')
    try:
        yield Feeder(graph, obs).start()
    finally:
        obs.destroy()
        graph.stop()


def bad(draw) -> bool:
    """Spoil this field? One chance in twelve: about a third of the specs stay valid."""
    return draw(st.integers(0, 11)) == 0


def spoilt(draw, values: list) -> list:
    """Return values with one entry non-finite."""
    values = list(values)
    values[draw(st.integers(0, len(values) - 1))] = draw(st.sampled_from([NAN, INF, -INF]))
    return values


def quaternion(draw) -> list:
    v = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(4)])
    q = (v / np.linalg.norm(v)).tolist() if np.linalg.norm(v) > 0.1 else [0.0, 0.0, 0.0, 1.0]
    if bad(draw):
        kind = draw(st.sampled_from(['zero', 'scaled', 'non-finite']))
        if kind == 'zero':
            return [0.0, 0.0, 0.0, 0.0]
        if kind == 'scaled':
            return [x * draw(st.sampled_from([0.5, 0.99, 1.01, 1.5])) for x in q]
        return spoilt(draw, q)
    return q


def flags(draw) -> list:
    values = [draw(st.sampled_from([0, 1])) for _ in range(3)]
    if bad(draw):
        values[draw(st.integers(0, 2))] = draw(st.sampled_from([2, 7, 255]))
    return values


def vector(draw, scale: float, n: int = 3) -> list:
    values = [draw(st.floats(-scale, scale)) for _ in range(n)]
    return spoilt(draw, values) if bad(draw) else values


@st.composite
def specs(draw) -> TaskSpec:
    msg = TaskSpec()
    msg.mode = draw(st.sampled_from([3, 255])) if bad(draw) else draw(st.sampled_from([0, 1, 2]))
    for field in ('force_frame', 'moment_frame'):
        q = getattr(msg, field)
        q.x, q.y, q.z, q.w = quaternion(draw)
    msg.sigma_f, msg.sigma_r = flags(draw), flags(draw)
    # Near the current pose (reachable and slow enough), sometimes too far or out of reach.
    reach = 3.0 if bad(draw) else draw(st.sampled_from([0.01, 0.05, 0.2]))
    p = P0 + np.asarray(vector(draw, reach))
    msg.pose_d.position.x, msg.pose_d.position.y, msg.pose_d.position.z = (float(v) for v in p)
    angle = draw(st.sampled_from([0.0, 0.1, 0.3, 1.5]))
    axis = np.asarray([draw(st.floats(-1.0, 1.0)) for _ in range(3)]) + [0.0, 0.0, 1e-3]
    rotation_to_quaternion_msg(R0 @ pin.exp3(angle * axis / np.linalg.norm(axis)),
                               msg.pose_d.orientation)
    if bad(draw):
        o = msg.pose_d.orientation
        o.x, o.y, o.z, o.w = spoilt(draw, [o.x, o.y, o.z, o.w])
    # Speeds and wrenches mostly inside the limits (1 m/s, 3 rad/s, 50 N, 5 N m), not always.
    linear = vector(draw, 1.5 if bad(draw) else 0.5)
    angular = vector(draw, 6.0 if bad(draw) else 1.5)
    msg.twist_d.linear.x, msg.twist_d.linear.y, msg.twist_d.linear.z = linear
    msg.twist_d.angular.x, msg.twist_d.angular.y, msg.twist_d.angular.z = angular
    accel = vector(draw, 1.0, 6)
    msg.accel_d.linear.x, msg.accel_d.linear.y, msg.accel_d.linear.z = accel[:3]
    msg.accel_d.angular.x, msg.accel_d.angular.y, msg.accel_d.angular.z = accel[3:]
    force = vector(draw, 100.0 if bad(draw) else 25.0)
    torque = vector(draw, 10.0 if bad(draw) else 2.5)
    msg.wrench_d.force.x, msg.wrench_d.force.y, msg.wrench_d.force.z = force
    msg.wrench_d.torque.x, msg.wrench_d.torque.y, msg.wrench_d.torque.z = torque
    msg.use_gains = draw(st.booleans())
    for name in GAIN_FIELDS:
        value = draw(st.floats(1.0, 900.0))
        if bad(draw):
            value = draw(st.sampled_from([0.0, -1.0, NAN, INF, 1e5]))
        setattr(msg.gains, name, value)
    return msg


def library_decision(msg: TaskSpec):
    """Return None (valid) or the ValueError text of validate_task, as the node sees it."""
    try:
        validate_task(task_fields(msg), TaskLimits(), KIN, Q)
    except ValueError as err:
        return str(err)
    return None


def check_decision(feeder, spec: TaskSpec) -> None:
    """Check the property (module docstring) for one specification."""
    expected = library_decision(spec)
    event('accepted' if expected is None else 'rejected: ' + expected.split(' ')[0])
    status = feeder.decide(spec)
    feeder.graph.check_alive()
    if expected is None:
        assert 'accepted' in status.message, status.message
    else:
        assert 'rejected' in status.message and 'task_spec.' in status.message
        assert expected in status.message, (expected, status.message)


FUZZ = {'deadline': None, 'derandomize': True, 'database': None,
        'suppress_health_check': [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]}


@settings(max_examples=IN_PROCESS_EXAMPLES, **FUZZ)
@given(spec=specs())
def test_every_specification_is_decided_as_the_library_decides(in_process, spec):
    check_decision(in_process, spec)


@settings(max_examples=OVER_DDS_EXAMPLES, **FUZZ)
@given(spec=specs())
def test_the_dynamics_process_decides_as_the_library_decides(over_dds, spec):
    check_decision(over_dds, spec)
