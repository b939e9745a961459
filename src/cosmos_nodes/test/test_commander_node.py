"""
The task commander in this process: commands in, streamed TaskSpecs and decisions out.

A test-side node plays the dynamics node and the force sensor: it publishes
/dynamics/coefficients (the home configuration, every 10 ms of the graph's clock, one at a
time: each is taken before the next is sent), the sensed wrench, the dynamics node's
decisions on /dynamics/task_status and /safety/state; it records /task_spec and the
commander's ~/status and ~/command_status. The segments are compared with the library's
plan of the same command (cosmos_control.commander_motion.MotionPlanner) and with the
approach worked out by hand.
"""

import time

from conftest import controller_model
from cosmos_control.commander_motion import MotionPlanner, WRENCH_SETTLE_S
from cosmos_control.path import PathLimits
from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.commander_node import BLEND_RADIUS_M, SPEED_MPS, TaskCommanderNode
from cosmos_nodes.conversions import array_to_wrench, rotation_to_quaternion_msg
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
from cosmos_nodes.parameter_tables import MAX_PATH_POSES
from cosmos_nodes.topics import CONTROL_QOS, SAFETY_STATE_QOS, SAFETY_STATE_TOPIC, STATUS_QOS, \
    TASK_QOS
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Path
import numpy as np
import pytest
from rclpy.serialization import serialize_message

Q0 = load_robot().home_q
UPDATE_NS = 10_000_000           # the dynamics node's period at the default rates
DOWN = np.array([0.0, 0.0, -1.0])
APPROACH_SPEED_MPS = 0.02        # the commander's default


class Dynamics:
    """The test side: the dynamics node's and the force sensor's topics, and the records."""

    def __init__(self, harness):
        self.harness = harness
        self.node = harness.add(TaskCommanderNode())
        osm = controller_model()
        self.p_tip, self.R_tip = osm.contact_pose(Q0)
        self.planner = MotionPlanner(osm, np.asarray(Q0, dtype=float), PathLimits(),
                                     SPEED_MPS, BLEND_RADIUS_M)
        self.t_ns = 0
        self.reference_ns = 0           # the coefficients' reference_stamp
        self.specs = harness.record(TaskSpec, '/task_spec', TASK_QOS)
        self.status = harness.record(DiagnosticStatus, '/task_commander/status', STATUS_QOS)
        self.decisions = harness.record(DiagnosticStatus, '/task_commander/command_status',
                                        STATUS_QOS)
        self.subscriptions = list(harness.node.subscriptions)
        pub = harness.node.create_publisher
        self.pubs = {
            'coefficients': pub(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS),
            'wrench': pub(WrenchStamped, '/force_sensor/wrench', CONTROL_QOS),
            'task_status': pub(DiagnosticStatus, '/dynamics/task_status', STATUS_QOS),
            'safety': pub(DiagnosticStatus, SAFETY_STATE_TOPIC, SAFETY_STATE_QOS),
            'target_pose': pub(PoseStamped, '/task_commander/target_pose', STATUS_QOS),
            'target_wrench': pub(WrenchStamped, '/task_commander/target_wrench', STATUS_QOS),
            'path': pub(Path, '/task_commander/path', STATUS_QOS),
        }
        # a command sent before its subscription is matched would be lost
        harness.spin_until(lambda: all(p.get_subscription_count() for p in self.pubs.values()),
                           what='the commander subscribed')
        harness.spin_until(lambda: all(s.get_publisher_count() for s in self.subscriptions),
                           what='the commander publishing')

    def update(self, count: int = 1, accept: bool = True) -> list:
        """Send ``count`` coefficients, one at a time; answer each segment; return them."""
        out = []
        for _ in range(count):
            self.t_ns += UPDATE_NS
            msg = DynamicCoefficients()
            ns_to_stamp(self.t_ns, msg.header.stamp)
            ns_to_stamp(self.reference_ns, msg.reference_stamp)
            msg.n = len(Q0)
            msg.q = [float(v) for v in Q0]
            msg.position_d = [float(v) for v in self.p_tip]
            msg.rotation_d = [float(v) for v in self.R_tip.reshape(-1)]
            msg.twist_d = [0.0] * 6
            seen, sent, said = self.node.updates, len(self.specs), len(self.status)
            moving = self.node.core.motion is not None and not self.node.holding
            self.harness.spin_until(lambda: self.node.updates > seen,
                                    action=lambda: self.pubs['coefficients'].publish(msg),
                                    what=f'coefficients at {self.t_ns} ns taken')
            if moving:      # a segment and a status at every update
                self.harness.spin_until(lambda: len(self.specs) > sent
                                        and len(self.status) > said, what='a segment')
            new = self.specs[sent:]
            if accept and self.node.core.pending is not None:
                for spec in new:        # only the first segment's decision counts
                    self.decide(spec, True)
            out += new
        return out

    def decide(self, spec: TaskSpec, accepted: bool, text: str = 'ok') -> None:
        """Publish the dynamics node's decision on the segment ``spec``."""
        status = DiagnosticStatus(level=DiagnosticStatus.OK if accepted else
                                  DiagnosticStatus.WARN, message=text)
        stamp = stamp_to_ns(spec.header.stamp)
        status.values = [KeyValue(key='stamp', value=str(stamp))]
        pending = self.node.core.pending
        self.pubs['task_status'].publish(status)
        if pending is not None and pending[2] == stamp:     # it decides the command
            self.harness.spin_until(lambda: self.decision(pending[1]) is not None,
                                    what=f'the decision on the command {pending[1]}')
        if not accepted:                                    # it stops the motion
            self.harness.spin_until(lambda: self.latest_status()['state'] == 'idle',
                                    what='the motion stopped')

    def sense(self, newtons: float) -> None:
        """Publish the sensed wrench: the tip pushing down with ``newtons``."""
        msg = WrenchStamped()
        array_to_wrench(np.r_[newtons * DOWN, np.zeros(3)], msg.wrench)
        self.harness.spin_until(
            lambda: float(self.node.wrench[:3] @ DOWN) == newtons,
            action=lambda: self.pubs['wrench'].publish(msg), what=f'{newtons} N sensed')

    def send(self, topic: str, msg, stamp_ns: int, decided: bool = True):
        """
        Publish a command stamped ``stamp_ns``; return the decision on it.

        ``decided`` False: a command decided by its first segment only, none yet (None).
        """
        ns_to_stamp(stamp_ns, msg.header.stamp)
        self.pubs[topic].publish(msg)
        if decided:
            self.harness.spin_until(lambda: self.decision(stamp_ns) is not None,
                                    what=f'the decision on {topic} {stamp_ns}')
        else:
            self.harness.spin_until(lambda: self.node.core.pending is not None
                                    and self.node.core.pending[1] == stamp_ns,
                                    what=f'{topic} {stamp_ns} taken')
        return self.decision(stamp_ns)

    def decision(self, stamp_ns: int):
        found = [d for d in self.decisions
                 if {kv.key: kv.value for kv in d.values}['stamp'] == str(stamp_ns)]
        return found[-1] if found else None

    def latest_status(self) -> dict:
        return {kv.key: kv.value for kv in self.status[-1].values}


def pose_msg(position, rotation, frame: str = 'base_link') -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    p = msg.pose.position
    p.x, p.y, p.z = (float(v) for v in position)
    rotation_to_quaternion_msg(rotation, msg.pose.orientation)
    return msg


def wrench_msg(newtons: float) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.frame_id = 'base_link'
    array_to_wrench(np.r_[newtons * DOWN, np.zeros(3)], msg.wrench)
    return msg


def position(spec: TaskSpec) -> np.ndarray:
    p = spec.pose_d.position
    return np.array([p.x, p.y, p.z])


def twist(spec: TaskSpec) -> np.ndarray:
    v, w = spec.twist_d.linear, spec.twist_d.angular
    return np.array([v.x, v.y, v.z, w.x, w.y, w.z])


@pytest.fixture
def graph(harness):
    return Dynamics(harness)


def test_a_pose_is_streamed_as_the_library_plans_it(graph):
    target = graph.p_tip + np.array([0.02, 0.0, 0.0])
    # refused before any coefficients, and for an unknown frame, naming the field
    early = graph.send('target_pose', pose_msg(target, graph.R_tip), 1)
    assert early.level == DiagnosticStatus.WARN and 'no /dynamics/coefficients' in early.message
    graph.update(3)
    unknown = graph.send('target_pose', pose_msg(target, graph.R_tip, 'nowhere'), 2)
    assert unknown.level == DiagnosticStatus.WARN, unknown
    assert "header.frame_id = 'nowhere'" in unknown.message, unknown.message
    assert graph.specs == []
    assert graph.send('target_pose', pose_msg(target, graph.R_tip), 3, False) is None
    plan = graph.planner.pose((graph.p_tip, graph.R_tip), (target, graph.R_tip)).interpolant
    specs = graph.update(5)
    accepted = graph.decision(3)
    assert accepted.level == DiagnosticStatus.OK, accepted.message
    assert accepted.message == f'accepted: {plan.length:.4g} m in {plan.duration:.4g} s'
    busy = graph.send('target_pose', pose_msg(graph.p_tip, graph.R_tip), 4)
    assert busy.level == DiagnosticStatus.WARN and 'a pose is in progress' in busy.message
    assert 'the motion in progress goes on' in busy.message
    while graph.latest_status()['state'] != 'idle':
        specs += graph.update()
    start_ns = stamp_to_ns(specs[0].reference_stamp)
    for spec in specs[:-1]:
        sample = plan.sample((stamp_to_ns(spec.reference_stamp) - start_ns) * 1e-9)
        assert spec.mode == TaskSpec.MODE_FREE_MOTION and list(spec.sigma_f) == [1, 1, 1]
        np.testing.assert_allclose(position(spec), sample.position, rtol=0, atol=1e-12)
        np.testing.assert_allclose(twist(spec), sample.twist, rtol=0, atol=1e-12)
        assert spec.twist_duration_s == 0.05 and spec.header.frame_id == 'base_link'
    # the last segment holds the end, for ever
    np.testing.assert_allclose(position(specs[-1]), target, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(twist(specs[-1]), np.zeros(6))
    assert specs[-1].twist_duration_s == 0.0
    end = stamp_to_ns(specs[-1].reference_stamp) - start_ns
    assert plan.duration <= end * 1e-9 < plan.duration + UPDATE_NS * 1e-9
    status = graph.latest_status()
    assert status['last_result'] == 'pose: done' and status['progress'] == '1'
    assert status['command'] == 'pose' and float(status['tracking_max_m']) > 0.0


def test_a_wrench_approaches_makes_contact_and_is_carried_out(graph):
    graph.update(2)
    graph.send('target_wrench', wrench_msg(5.0), 10, False)
    specs = graph.update(4)
    assert graph.decision(10).level == DiagnosticStatus.OK
    for k, spec in enumerate(specs):
        # eq. 18's approach: impact transition, the reference moving down at 2 cm/s
        assert spec.mode == TaskSpec.MODE_IMPACT_TRANSITION
        assert list(spec.sigma_f) == [1, 1, 0] and spec.wrench_d.force.z == -5.0
        along = APPROACH_SPEED_MPS * UPDATE_NS * 1e-9 * (k + 1)
        np.testing.assert_allclose(position(spec), graph.p_tip + along * DOWN, atol=1e-12)
        np.testing.assert_allclose(twist(spec)[:3], APPROACH_SPEED_MPS * DOWN, atol=1e-15)
    assert graph.latest_status()['state'] == 'approaching'
    graph.sense(4.8)                    # contact, within 10 % of the wrench
    specs = graph.update(1)
    assert graph.latest_status()['state'] == 'moving'
    np.testing.assert_allclose(twist(specs[0]), np.zeros(6), atol=1e-15)
    assert graph.latest_status()['force_error_n'] == f'{5.0 - 4.8:.6g}'
    contact = stamp_to_ns(specs[0].reference_stamp)
    while graph.latest_status()['state'] != 'idle':
        specs = graph.update()
    assert graph.latest_status()['last_result'] == 'wrench: done'
    assert graph.latest_status()['force_in_force_n'] == '5'
    assert (stamp_to_ns(specs[-1].reference_stamp) - contact) * 1e-9 == \
        pytest.approx(WRENCH_SETTLE_S)
    # the wrench stays in force in the last segment, still where the approach stopped
    assert specs[-1].mode == TaskSpec.MODE_IMPACT_TRANSITION
    np.testing.assert_allclose(position(specs[-1]),
                               graph.p_tip + 4 * APPROACH_SPEED_MPS * 0.01 * DOWN, atol=1e-12)
    # a path then keeps the force and leaves the z of its poses to the force loop
    graph.reference_ns = 1              # the task in force is the commander's
    graph.update()
    path = Path()
    path.header.frame_id = 'base_link'
    for offset in ([0.0, 0.01, 0.004], [0.01, 0.01, -0.003]):
        path.poses.append(pose_msg(graph.p_tip + offset, graph.R_tip))
    assert graph.send('path', path, 11, False) is None
    specs = graph.update(2)
    assert graph.decision(11).level == DiagnosticStatus.OK, graph.decision(11).message
    assert all(s.mode == TaskSpec.MODE_IMPACT_TRANSITION for s in specs)
    assert all(abs(position(s)[2] - position(specs[0])[2]) < 1e-12 for s in specs)


def test_a_refused_segment_and_the_safe_hold_stop_the_motion(graph):
    graph.update(2)
    graph.send('target_pose', pose_msg(graph.p_tip + [0.0, 0.03, 0.0], graph.R_tip), 20, False)
    graph.update(3)
    specs = graph.update(1, accept=False)
    graph.decide(specs[0], False, 'task_spec.pose_d: beyond the reach')
    status = graph.latest_status()
    assert status['state'] == 'idle'
    assert status['last_result'] == ('pose: stopped, the dynamics node refused a segment: '
                                     'task_spec.pose_d: beyond the reach')
    assert graph.update(3) == []        # no segment once stopped
    # a NaN is refused naming the field; then the safe hold ends a motion and refuses
    bad = pose_msg(graph.p_tip, graph.R_tip)
    bad.pose.position.y = float('nan')
    refused = graph.send('target_pose', bad, 21)
    assert refused.level == DiagnosticStatus.WARN and 'pose.position' in refused.message
    graph.send('target_pose', pose_msg(graph.p_tip + [0.0, -0.02, 0.0], graph.R_tip), 22,
               False)
    graph.update(2)
    hold = DiagnosticStatus(message='torque limit')
    hold.values = [KeyValue(key='state', value='hold'), KeyValue(key='holds', value='1')]
    graph.pubs['safety'].publish(hold)
    graph.harness.spin_until(lambda: graph.latest_status()['state'] == 'idle',
                             what='the motion ended by the safe hold')
    assert graph.latest_status()['last_result'] == 'pose: ended by the safe hold (torque limit)'
    assert graph.update(2) == []
    held = graph.send('target_pose', pose_msg(graph.p_tip, graph.R_tip), 23)
    assert 'the safe hold is latched' in held.message


def circle_path(centre, rotation, poses: int, laps: float = 3.0) -> Path:
    """Return a Path of ``poses`` poses on laps of a 2 cm circle in the plane (base_link)."""
    path = Path()
    path.header.frame_id = 'base_link'
    for angle in np.linspace(0.0, 2.0 * np.pi * laps, poses):
        point = centre + 0.02 * np.array([np.cos(angle) - 1.0, np.sin(angle), 0.0])
        path.poses.append(pose_msg(point, rotation))
    return path


def test_a_huge_wrench_is_refused_by_the_commander_naming_the_limit(graph):
    graph.update(2)
    refused = graph.send('target_wrench', wrench_msg(-1e308), 30)
    assert refused.level == DiagnosticStatus.WARN
    assert refused.message == 'refused: wrench.force.z = 1e+308 N exceeds max_force_n 50 N'
    assert graph.node.core.motion is None and graph.node.core.planning is None
    assert graph.update(2) == []                # nothing streamed: no approach started


def test_a_path_during_a_path_is_refused_at_once_without_planning(graph, monkeypatch):
    graph.update(2)
    graph.send('path', circle_path(graph.p_tip, graph.R_tip, 20, 0.25), 40, False)
    graph.update(3)
    assert graph.decision(40).level == DiagnosticStatus.OK
    planned = []
    original = MotionPlanner.path
    monkeypatch.setattr(MotionPlanner, 'path',
                        lambda *args, **kw: planned.append(1) or original(*args, **kw))
    busy = graph.send('path', circle_path(graph.p_tip, graph.R_tip, MAX_PATH_POSES), 41)
    assert busy.level == DiagnosticStatus.WARN
    assert busy.message.startswith('refused: a path is in progress'), busy.message
    assert planned == [] and graph.node.core.planning is None
    assert graph.latest_status()['state'] == 'moving'
    assert len(graph.update(2)) == 2            # the path goes on


UPDATE_PERIOD_S = 0.01      # the coefficients' rate, 100 Hz


def test_the_reference_streams_on_while_a_big_path_is_planned(graph):
    """
    Planning 10000 poses (about a second) in its own thread: the updates, at 100 Hz, go on.

    Each within extrapolate_s (0.05 s: the servos hold the last segment after that) but for
    a few (seen: one of ~100 at 0.16 s in 1 of 7 runs, two of 57 at 0.22 and 0.11 s early in
    the planning in a fresh clone's run; not the garbage collector, whose passes took < 1
    ms; the cause is open: the planning thread keeps the GIL that long), none near the
    planning's duration (the whole of it when planning ran on the executor's thread).
    """
    graph.update(2)
    msg = circle_path(graph.p_tip, graph.R_tip, MAX_PATH_POSES)
    ns_to_stamp(50, msg.header.stamp)
    graph.pubs['path'].publish(msg)
    graph.harness.spin_until(lambda: graph.node.core.planning is not None, timeout=30.0,
                             what='the path being planned')
    began, times = time.monotonic(), []
    while graph.node.core.planning is not None:
        start = time.monotonic()
        graph.update()
        times.append(time.monotonic() - start)
        time.sleep(max(0.0, start + UPDATE_PERIOD_S - time.monotonic()))   # 100 Hz
    planning_s = time.monotonic() - began
    assert len(times) > 20, (len(times), planning_s)
    late = [t for t in times if t > graph.node.params['extrapolate_s']]   # held by the servos
    assert len(late) <= 0.1 * len(times), (len(late), len(times), sorted(times)[-10:])
    assert max(times) < 0.5 * planning_s, (max(times), planning_s)
    graph.update()
    pending = graph.node.core.pending
    if pending is not None:
        # its first segment went out in the loop's last update, which did not wait for it
        first = TaskSpec()
        ns_to_stamp(pending[2], first.header.stamp)
        graph.decide(first, True)
    accepted = graph.decision(50)
    assert accepted.level == DiagnosticStatus.OK, accepted.message
    assert graph.latest_status()['state'] == 'moving'


def test_a_command_too_large_is_refused_by_its_size_unread(graph, deserialized):
    """A 200000-pose Path (14 MB) is refused from its length: never deserialized."""
    read = deserialized     # the types deserialized from here on
    graph.update(2)
    graph.send('target_pose', pose_msg(graph.p_tip + [0.02, 0.0, 0.0], graph.R_tip), 30, False)
    graph.update(2)
    motion, pending = graph.node.core.motion, graph.node.core.pending
    assert motion is not None and read.count(PoseStamped) == 1
    huge = Path(poses=[PoseStamped()] * 200000)
    huge.header.frame_id = 'base_link'
    ns_to_stamp(31, huge.header.stamp)
    data = serialize_message(huge)
    limit = graph.node.size_limits['~/path']
    assert limit.limit < len(data)
    graph.node.on_path(data)
    graph.harness.spin_until(lambda: graph.decision(31) is not None, what='the refusal')
    refused = graph.decision(31)
    assert refused.level == DiagnosticStatus.WARN
    assert refused.message == f'refused: {limit.problem(len(data))}'
    assert refused.message.startswith(f'refused: /task_commander/path: {len(data)} bytes, '
                                      f'beyond the limit of {limit.limit} bytes (nav_msgs/Path'
                                      f', {MAX_PATH_POSES} poses (max_path_poses)')
    assert Path not in read     # refused unread
    # the motion in progress is the same and goes on
    assert graph.node.core.motion is motion and graph.node.core.pending is pending
    assert len(graph.update(2)) == 2
    # the other two commands likewise: a frame_id beyond max_string_bytes
    long_frame = 'f' * 300
    for name, msg in (('target_pose', pose_msg(graph.p_tip, graph.R_tip, long_frame)),
                      ('target_wrench', wrench_msg(5.0))):
        msg.header.frame_id = long_frame
        ns_to_stamp(32, msg.header.stamp)
        getattr(graph.node, 'on_pose' if name == 'target_pose' else 'on_wrench')(
            serialize_message(msg))
        graph.harness.spin_until(lambda: len([d for d in graph.decisions
                                              if f'/task_commander/{name}:' in d.message]) == 1,
                                 what=f'the refusal of {name}')
    assert read.count(PoseStamped) == 1 and WrenchStamped not in read
    assert graph.node.core.motion is motion
