"""
Random and malformed task specifications through the node that gates them (dynamics).

The dynamics node runs as its own process, as in the graph; this test publishes its joint
states (a fixed configuration) and TaskSpec messages, one at a time, and reads every
decision on /dynamics/task_status. Property (hypothesis): the node never crashes, answers
every specification, rejects exactly those the library's validate_task rejects (same limits,
same model, same joint positions: the library test checks validate_task against an oracle of
its own) with the same message naming a task_spec field, and accepts every valid one.
"""

from __future__ import annotations

from conftest import simulator_params, start_graph, URDF
from cosmos_commander.specs import find_decision, Resender
from cosmos_control import load_model, OperationalSpaceModel, TaskLimits, validate_task
from cosmos_description import load_robot
from cosmos_interfaces.msg import TaskSpec
from cosmos_nodes.conversions import GAIN_FIELDS, rotation_to_quaternion_msg, task_fields
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
from cosmos_nodes.topics import CONTROL_QOS
from hypothesis import event, given, HealthCheck, settings, strategies as st
import numpy as np
import pinocchio as pin
import pytest
from sensor_msgs.msg import JointState

JOINT_NAMES = load_robot().arm_joints

PERIOD_NS = 5_000_000
Q = np.asarray(simulator_params()['initial_q'], dtype=float)
ROBOT = load_robot()
KIN = OperationalSpaceModel(load_model(URDF, ROBOT.load_cell_joints), frame=ROBOT.contact_frame)
P0, R0 = KIN.contact_pose(Q)
NAN, INF = float('nan'), float('inf')


class Feeder:
    """Publishes joint states at Q (one tick per call) and collects task decisions."""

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
            if find_decision(self.obs.task_status, stamp) is not None:
                return True
            resend.poll()
            return False
        self.obs.spin_until(answered, 20.0, f'decision on spec {stamp}', self.graph)
        return find_decision(self.obs.task_status, stamp)


@pytest.fixture(scope='module')
def feeder(ros, tmp_path_factory):
    graph, obs = start_graph(str(tmp_path_factory.mktemp('fuzz')), order=['dynamics'],
                             wait=False, name='fuzz')
    try:
        feeder = Feeder(graph, obs)
        obs.spin_until(lambda: obs.task_pub.get_subscription_count() > 0, 60.0,
                       'dynamics subscribed', graph)
        for _ in range(600):                 # until the node has our joint state
            if obs.coefficients:
                break
            feeder.step()
            obs.executor.spin_once(timeout_sec=0.05)
            graph.check_alive()
        assert obs.coefficients, 'dynamics published no coefficients for our joint states'
        yield feeder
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


@settings(max_examples=1000, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture,
                                 HealthCheck.too_slow])
@given(spec=specs())
def test_every_specification_is_decided_as_the_library_decides(feeder, spec):
    expected = library_decision(spec)
    event('accepted' if expected is None else 'rejected: ' + expected.split(' ')[0])
    status = feeder.decide(spec)
    feeder.graph.check_alive()
    if expected is None:
        assert 'accepted' in status.message, status.message
    else:
        assert 'rejected' in status.message and 'task_spec.' in status.message
        assert expected in status.message, (expected, status.message)
