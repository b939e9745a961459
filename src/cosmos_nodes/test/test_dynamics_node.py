"""
The dynamics node in this process: coefficients for a joint state, task decoding.

A test-side node publishes /joint_states and /task_spec and records /dynamics/coefficients
and /diagnostics; one executor spins both. The coefficients are compared with the library's
OperationalSpaceModel evaluated directly at the same q.
"""

import time

from conftest import controller_model
from cosmos_control import DEFAULT_FORCE_DESIGN, DEFAULT_GAINS, Mode, resolve_gains
from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.conversions import (decode_task, hold_task_msg, quaternion_xyzw, task_from_msg,
                                      vector3)
from cosmos_nodes.dynamics_node import DynamicsNode
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
from cosmos_nodes.parameters import ParameterError
from cosmos_nodes.topics import CONTROL_QOS, STATUS_QOS, TASK_QOS
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Quaternion
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

JOINT_NAMES = load_robot().arm_joints

Q0 = load_robot().home_q
TICK_NS = 5_000_000          # servo_rate_hz 200 (default); dynamics every 2 ticks


def paced(joints, ticks, every_s: float = 2 * TICK_NS * 1e-9):
    """
    Return an action publishing the joint state of the next of ``ticks`` every ``every_s``.

    Not faster than the wall clock (``ticks`` two apart, 2 TICK_NS): a node judges a joint
    state stamped more than its lead ahead of its clock, which runs with the wall time, as
    ahead and drops it (cosmos_nodes.inputs); a stream published as fast as the harness
    spins ran ahead of it now and then, and held the node.
    """
    last = [-float('inf')]

    def action() -> None:
        now = time.monotonic()
        if now - last[0] >= every_s:
            last[0] = now
            joints.publish(joint_state(next(ticks) * TICK_NS, Q0))
    return action


def joint_state(t_ns: int, q, qd=None) -> JointState:
    msg = JointState()
    ns_to_stamp(t_ns, msg.header.stamp)
    msg.name = list(JOINT_NAMES)
    msg.position = [float(v) for v in q]
    msg.velocity = [float(v) for v in (np.zeros(len(q)) if qd is None else qd)]
    return msg


def matrix(values, rows: int) -> np.ndarray:
    return np.asarray(values, dtype=float).reshape(rows, -1)


def test_coefficients_and_task_revisions(harness, urdf_path):
    expected = controller_model(urdf_path).compute(Q0)
    harness.add(DynamicsNode())
    coefficients = harness.record(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS)
    diagnostics = harness.record(DiagnosticArray, '/diagnostics', STATUS_QOS)
    tasks_in_force = harness.record(TaskSpec, '/dynamics/task', TASK_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    tasks = harness.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)

    def at(t_ns):
        return [m for m in coefficients if stamp_to_ns(m.header.stamp) == t_ns]

    def coefficients_for(t_ns) -> DynamicCoefficients:
        harness.spin_until(lambda: at(t_ns), action=lambda: joints.publish(joint_state(t_ns, Q0)),
                           what=f'coefficients stamped {t_ns} ns')
        return at(t_ns)[0]

    def dynamics_status(text: str) -> DiagnosticStatus:
        found = [s for a in diagnostics for s in a.status
                 if s.name == 'dynamics' and text in s.message]
        return found[-1] if found else None

    # --- first joint state: coefficients at q, task = free motion holding the tip pose
    msg = coefficients_for(0)
    assert msg.n == 6 and msg.header.frame_id == 'base_link'
    np.testing.assert_array_equal(msg.q, Q0)
    np.testing.assert_allclose(matrix(msg.lambda0, 6), expected.Lambda0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(matrix(msg.j0, 6), expected.J0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(msg.g, expected.g, rtol=0, atol=1e-9)
    np.testing.assert_allclose(matrix(msg.b_tilde, 6), expected.B_tilde, rtol=0, atol=1e-9)
    np.testing.assert_allclose(matrix(msg.c_tilde, 6), expected.C_tilde, rtol=0, atol=1e-9)
    np.testing.assert_allclose(vector3(msg.tip_pose.position), expected.position, atol=1e-12)
    assert msg.task_revision == 1
    assert msg.mode == TaskSpec.MODE_FREE_MOTION
    held = task_from_msg(msg)
    np.testing.assert_allclose(held.position_d, expected.position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(held.rotation_d, expected.rotation, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(held.twist_d, np.zeros(6))
    np.testing.assert_array_equal(held.wrench_d, np.zeros(6))
    # the whole specification in force, latched on /dynamics/task
    harness.spin_until(lambda: tasks_in_force, what='the task on /dynamics/task')
    assert decode_task(tasks_in_force[-1]).mode is Mode.FREE_MOTION
    np.testing.assert_array_equal(matrix(msg.omega, 6), np.eye(6))
    np.testing.assert_array_equal(matrix(msg.omega_tilde, 6), np.zeros((6, 6)))
    # free motion: the parameters' gains, nothing designed
    assert msg.force_gains == DynamicCoefficients.FORCE_GAINS_FIXED
    assert (msg.kp_position, msg.kv_orientation) == (DEFAULT_GAINS['kp_position'],
                                                     DEFAULT_GAINS['kv_orientation'])
    np.testing.assert_array_equal(matrix(msg.k_vf, 3), DEFAULT_GAINS['k_vf'] * np.eye(3))

    # --- an invalid specification is refused; the held task stays in force (revision 1)
    bad = TaskSpec()
    bad.mode = TaskSpec.MODE_CONTACT
    bad.force_frame = Quaternion(x=0.0, y=0.0, z=0.0, w=0.5)
    bad.sigma_f, bad.sigma_r = [1, 1, 0], [1, 1, 1]
    bad.pose_d = msg.tip_pose
    tasks.publish(bad)
    harness.spin_until(lambda: dynamics_status('rejected'), what='the rejection')
    rejection = dynamics_status('rejected')
    assert rejection.level == DiagnosticStatus.WARN
    assert 'task_spec.force_frame' in rejection.message and '0.5' in rejection.message, \
        rejection.message
    msg = coefficients_for(2 * TICK_NS)
    assert msg.task_revision == 1
    assert msg.mode == TaskSpec.MODE_FREE_MOTION
    np.testing.assert_array_equal(matrix(msg.omega, 6), np.eye(6))

    # --- a valid contact specification is taken: revision 2, its Omega and Omega_tilde
    good = TaskSpec()
    good.mode = TaskSpec.MODE_CONTACT
    good.force_frame = Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)
    good.sigma_f, good.sigma_r = [1, 1, 0], [1, 1, 1]
    good.pose_d = msg.tip_pose
    good.wrench_d.force.z = -5.0
    tasks.publish(good)
    harness.spin_until(lambda: dynamics_status('task specification 2 accepted'),
                       what='the acceptance of specification 2')
    msg = coefficients_for(4 * TICK_NS)
    assert msg.task_revision == 2
    assert msg.mode == TaskSpec.MODE_CONTACT
    assert list(msg.wrench_d) == [0.0, 0.0, -5.0, 0.0, 0.0, 0.0]
    harness.spin_until(lambda: len(tasks_in_force) >= 2, what='the contact task latched')
    np.testing.assert_array_equal(quaternion_xyzw(tasks_in_force[-1].force_frame),
                                  [1.0, 0.0, 0.0, 0.0])
    spec = decode_task(good).spec
    np.testing.assert_allclose(matrix(msg.omega, 6), spec.Omega, atol=1e-15)
    np.testing.assert_allclose(matrix(msg.omega_tilde, 6), spec.Omega_tilde, atol=1e-15)
    np.testing.assert_allclose(matrix(msg.omega_tilde, 6)[2, 2], 1.0)
    # the force gains designed from eq. 19-21 at this configuration, and reported
    designed = resolve_gains(PARAMETERS, decode_task(good), expected.Lambda0_inv,
                             TICK_NS * 1e-9)
    assert msg.force_gains == DynamicCoefficients.FORCE_GAINS_DESIGNED
    np.testing.assert_allclose(matrix(msg.k_f, 3), designed.K_f, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(matrix(msg.k_vf, 3), designed.K_vf, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(msg.m_effective, designed.design.m_effective, rtol=1e-9)
    assert msg.k_f[8] > 0.5 and msg.k_f[0] == 0.0      # along z_f only


PARAMETERS = {**DEFAULT_GAINS, **DEFAULT_FORCE_DESIGN, 'force_gains': 'designed'}


def contact_spec(tip_pose, stamp_ns: int) -> TaskSpec:
    spec = TaskSpec()
    spec.mode = TaskSpec.MODE_CONTACT
    spec.force_frame = Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)      # z_f = -z0
    spec.sigma_f, spec.sigma_r = [1, 1, 0], [1, 1, 1]
    spec.pose_d = tip_pose
    spec.wrench_d.force.z = -10.0
    ns_to_stamp(stamp_ns, spec.header.stamp)
    return spec


def test_gains_in_force_follow_the_task_and_the_parameters(harness, urdf_path):
    expected = controller_model(urdf_path).compute(Q0)
    node = harness.add(DynamicsNode())
    coefficients = harness.record(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS)
    statuses = harness.record(DiagnosticStatus, '/dynamics/task_status', STATUS_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    tasks = harness.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
    ticks = iter(range(0, 10**6, 2))

    def tick():
        joints.publish(joint_state(next(ticks) * TICK_NS, Q0))

    def with_revision(spec, revision: int) -> DynamicCoefficients:
        harness.spin_until(lambda: tasks.get_subscription_count() > 0, what='matched')
        tasks.publish(spec)
        harness.spin_until(lambda: coefficients and coefficients[-1].task_revision == revision,
                           action=tick, what=f'coefficients of revision {revision}')
        return coefficients[-1]

    harness.spin_until(lambda: coefficients, what='the first coefficients', action=tick)
    tip = coefficients[-1].tip_pose
    # a task's own rise time and surface stiffness: designed for them
    own = contact_spec(tip, 1_000_000_001)
    own.force_rise_time_s, own.environment_stiffness = 0.03, 2e4
    msg = with_revision(own, 2)
    params = dict(PARAMETERS, force_rise_time_s=0.03, environment_stiffness=2e4)
    designed = resolve_gains(params, decode_task(contact_spec(tip, 0)), expected.Lambda0_inv,
                             TICK_NS * 1e-9)
    np.testing.assert_allclose(matrix(msg.k_f, 3), designed.K_f, rtol=1e-9, atol=1e-12)
    assert msg.k_zf == pytest.approx(1.0 / (1.0 / 5e4 + 1.0 / 2e4))
    # the task's own gains are fixed: K_f = k_f I
    fixed = contact_spec(tip, 1_000_000_002)
    fixed.use_gains = True
    for name in ('kp_position', 'kv_position', 'kp_orientation', 'kv_orientation', 'k_m',
                 'k_vm'):
        setattr(fixed.gains, name, DEFAULT_GAINS[name])
    fixed.gains.k_f, fixed.gains.k_vf = 2.5, 100.0
    msg = with_revision(fixed, 3)
    assert msg.force_gains == DynamicCoefficients.FORCE_GAINS_FIXED
    np.testing.assert_array_equal(matrix(msg.k_f, 3), 2.5 * np.eye(3))
    np.testing.assert_array_equal(matrix(msg.k_vf, 3), 100.0 * np.eye(3))
    # the node set to fixed force gains: its k_f, k_vf
    result, = node.set_parameters([Parameter('force_gains', value='fixed')])
    assert result.successful, result.reason
    msg = with_revision(contact_spec(tip, 1_000_000_003), 4)
    assert msg.force_gains == DynamicCoefficients.FORCE_GAINS_FIXED
    np.testing.assert_array_equal(matrix(msg.k_f, 3), DEFAULT_GAINS['k_f'] * np.eye(3))
    # a rise time the 200 Hz servo cannot give: refused with the limit, nothing changes
    # and outside a design's physical ranges (issue 32: 1e308 s, 1e308 N/m)
    for name, value, limit in (('force_rise_time_s', 0.005, 'shortest rise time'),
                               ('force_rise_time_s', 1e308, '(0.0, 1.0]'),
                               ('environment_stiffness', 1e308, '[100.0, 1000000000.0]'),
                               ('force_gains', 'adaptive', "['designed', 'fixed']")):
        result, = node.set_parameters([Parameter(name, value=value)])
        assert not result.successful and name in result.reason and limit in result.reason, \
            result.reason
    assert node.params['force_rise_time_s'] == DEFAULT_FORCE_DESIGN['force_rise_time_s']
    short = contact_spec(tip, 1_000_000_004)
    short.force_rise_time_s = 0.005
    tasks.publish(short)
    harness.spin_until(lambda: any('1000000004' in [kv.value for kv in s.values]
                                   for s in statuses), what='the decision on a 5 ms rise')
    text = statuses[-1].message
    assert 'rejected' in text and 'task_spec.force_rise_time_s = 0.005' in text, text
    slow = contact_spec(tip, 1_000_000_005)
    slow.force_rise_time_s = 1e308
    tasks.publish(slow)
    harness.spin_until(lambda: any('1000000005' in [kv.value for kv in s.values]
                                   for s in statuses), what='the decision on a 1e308 s rise')
    text = statuses[-1].message
    assert 'rejected' in text and 'task_spec.force_rise_time_s = 1e+308 s: above the ' \
        'limit 1 s' in text, text


def test_a_bad_force_design_parameter_stops_the_start(harness):
    with pytest.raises(ParameterError, match="'force_rise_time_s'"):
        DynamicsNode(parameter_overrides=[Parameter('force_rise_time_s', value=0.002)])


def started_with_first_coefficients(harness):
    """Start a DynamicsNode; return (coefficients received, /joint_states publisher)."""
    harness.add(DynamicsNode())
    coefficients = harness.record(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    harness.spin_until(lambda: coefficients, action=lambda: joints.publish(joint_state(0, Q0)),
                       what='the first coefficients')
    return coefficients, joints


def test_only_every_decimation_tick_gets_coefficients_and_resent_ticks_the_latest(harness):
    coefficients, joints = started_with_first_coefficients(harness)
    harness.spin_for(0.2)
    first_seen = len(coefficients)
    # tick 1 is not a dynamics tick (decimation 2): no new coefficients the first time
    joints.publish(joint_state(TICK_NS, Q0))
    harness.spin_for(0.2)
    assert len(coefficients) == first_seen
    # The simulator re-sends a tick nobody answered (lockstep). On a tick between two
    # updates a servo that missed the coefficients of the tick before needs them again, or
    # the graph stays frozen there: the latest (tick 0's) are sent again.
    harness.spin_until(lambda: len(coefficients) > first_seen,
                       action=lambda: joints.publish(joint_state(TICK_NS, Q0)),
                       what='the coefficients of tick 0 again for the re-sent tick 1')
    assert {stamp_to_ns(m.header.stamp) for m in coefficients} == {0}
    # tick 2 is a dynamics tick
    harness.spin_until(lambda: any(stamp_to_ns(m.header.stamp) == 2 * TICK_NS
                                   for m in coefficients),
                       action=lambda: joints.publish(joint_state(2 * TICK_NS, Q0)),
                       what='coefficients of tick 2')


def test_a_specification_published_before_the_node_started_is_not_taken(harness, urdf_path):
    # A restarted dynamics node must not resume the motion of the specification published
    # before it (docs/safety.md, 'Kill and restart'): its reader is volatile, so the
    # publisher's transient-local history is not replayed to it.
    expected = controller_model(urdf_path).compute(Q0)
    tasks = harness.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
    old = hold_task_msg(expected.position + np.array([0.0, 0.0, 0.02]), expected.rotation)
    tasks.publish(old)
    statuses = harness.record(DiagnosticStatus, '/dynamics/task_status', STATUS_QOS)
    coefficients = harness.record(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    harness.add(DynamicsNode())
    harness.spin_until(lambda: tasks.get_subscription_count() > 0, what='the node matched')
    ticks = iter(range(0, 10**6, 2))
    harness.spin_for(1.0, action=paced(joints, ticks))
    assert coefficients, 'no coefficients'
    assert {m.task_revision for m in coefficients} == {1}      # its own hold of the pose
    assert [s.message for s in statuses] == ['task specification 1 accepted: free_motion']
    held = task_from_msg(coefficients[-1])
    np.testing.assert_allclose(held.position_d, expected.position, rtol=0, atol=1e-12)
    # What is published once it has matched is taken.
    new = hold_task_msg(expected.position + np.array([0.0, 0.0, 0.01]), expected.rotation)
    ns_to_stamp(1_234_567_890, new.header.stamp)
    tasks.publish(new)
    harness.spin_until(lambda: any(m.task_revision == 2 for m in coefficients),
                       action=paced(joints, ticks),
                       what='revision 2')
    # The same specification again (same stamp: a publisher that saw no decision): the same
    # decision is published again, and nothing is re-applied (the revision stays 2).
    harness.spin_until(lambda: len(statuses) == 2, what='the decision on it')
    tasks.publish(new)
    harness.spin_until(lambda: len(statuses) == 3, what='the repeated decision')
    assert statuses[2].message == statuses[1].message == 'task specification 2 accepted: ' \
        'free_motion'
    assert [kv.value for kv in statuses[2].values] == [kv.value for kv in statuses[1].values]
    harness.spin_for(0.3, action=paced(joints, ticks))
    assert coefficients[-1].task_revision == 2


def test_an_update_tick_is_computed_when_the_next_tick_follows_it_at_once(harness):
    # The servos answer tick 3 with the coefficients of tick 2 (coefficients_due), so the
    # simulator may publish tick 3 before this node has taken tick 2: its /joint_states
    # reader keeps two samples (DYNAMICS_JOINT_QOS). With one, tick 2 would be replaced
    # unseen and its coefficients never computed.
    coefficients, joints = started_with_first_coefficients(harness)
    joints.publish(joint_state(2 * TICK_NS, Q0))
    joints.publish(joint_state(3 * TICK_NS, Q0))      # before the node has spun
    harness.spin_until(lambda: any(stamp_to_ns(m.header.stamp) == 2 * TICK_NS
                                   for m in coefficients), what='coefficients of tick 2')
    harness.spin_for(0.2)
    assert 3 * TICK_NS not in {stamp_to_ns(m.header.stamp) for m in coefficients}


def test_a_streamed_segment_continues_the_task_and_a_stale_one_is_refused(harness):
    """TaskSpec.reference_stamp: the commander's segments keep the phase (continues_task)."""
    harness.add(DynamicsNode())
    coefficients = harness.record(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS)
    statuses = harness.record(DiagnosticStatus, '/dynamics/task_status', STATUS_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    tasks = harness.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)

    def coefficients_for(t_ns) -> DynamicCoefficients:
        def at():
            return [m for m in coefficients if stamp_to_ns(m.header.stamp) == t_ns]
        harness.spin_until(at, action=lambda: joints.publish(joint_state(t_ns, Q0)),
                           what=f'coefficients stamped {t_ns} ns')
        return at()[0]

    def decide(spec: TaskSpec) -> DiagnosticStatus:
        stamp = str(stamp_to_ns(spec.header.stamp))

        def found():
            return [s for s in statuses if any(kv.key == 'stamp' and kv.value == stamp
                                               for kv in s.values)]
        tasks.publish(spec)
        harness.spin_until(found, what=f'the decision on {stamp}')
        return found()[0]

    tip = coefficients_for(0).tip_pose
    t = 200 * TICK_NS            # 1 s: a stale stamp 0.6 s before it is still positive
    first = contact_spec(tip, 1_000)
    ns_to_stamp(t, first.reference_stamp)
    coefficients_for(t)
    assert decide(first).level == DiagnosticStatus.OK
    msg = coefficients_for(t + 2 * TICK_NS)
    phase = msg.phase_revision
    assert phase == msg.task_revision and stamp_to_ns(msg.reference_stamp) == t
    # the next segment: only the motion reference changes -> it continues the task
    segment = contact_spec(tip, 2_000)
    segment.pose_d.position.x += 0.001
    segment.twist_d.linear.x = 0.05
    ns_to_stamp(t + 2 * TICK_NS, segment.reference_stamp)
    status = decide(segment)
    assert status.level == DiagnosticStatus.OK and f'continues {phase}' in status.message
    msg = coefficients_for(t + 4 * TICK_NS)
    assert msg.task_revision == phase + 1 and msg.phase_revision == phase
    assert task_from_msg(msg).reference_ns == t + 2 * TICK_NS
    # a new wrench is a new task: a new phase
    pressing = contact_spec(tip, 3_000)
    pressing.wrench_d.force.z = -12.0
    ns_to_stamp(t + 4 * TICK_NS, pressing.reference_stamp)
    assert decide(pressing).level == DiagnosticStatus.OK
    msg = coefficients_for(t + 6 * TICK_NS)
    assert msg.phase_revision == msg.task_revision == phase + 2
    # a reference stamped further from the latest joint state than max_reference_age_s
    stale = contact_spec(tip, 4_000)
    stale.wrench_d.force.z = -12.0
    ns_to_stamp(t + 6 * TICK_NS - 600_000_000, stale.reference_stamp)
    status = decide(stale)
    assert status.level == DiagnosticStatus.WARN
    assert 'task_spec.reference_stamp' in status.message and 'max_reference_age_s = 0.5' in \
        status.message, status.message
    assert coefficients_for(t + 8 * TICK_NS).task_revision == phase + 2


def safety_state(state: str, holds: int) -> DiagnosticStatus:
    """Return a /safety/state sample of the simulator (puma_sim: 'state', 'holds')."""
    from diagnostic_msgs.msg import KeyValue
    return DiagnosticStatus(name='puma_sim', message='running' if state == 'running' else 'x',
                            values=[KeyValue(key='state', value=state),
                                    KeyValue(key='holds', value=str(holds))])


def test_a_hold_not_seen_ends_the_task_it_stopped(harness, urdf_path):
    # A dynamics node cut off while the hold started (its host partitioned) is sent only the
    # 'running' of the reset (/safety/state keeps one sample): the count in it tells, and the
    # task in force becomes a hold of the pose, as if it had seen the hold
    # (inputs.SafetyFollower); the coefficients carry the count they were computed with.
    from cosmos_nodes.topics import SAFETY_STATE_QOS, SAFETY_STATE_TOPIC
    expected = controller_model(urdf_path).compute(Q0)
    node = harness.add(DynamicsNode())
    coefficients = harness.record(DynamicCoefficients, '/dynamics/coefficients', CONTROL_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    tasks = harness.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
    safety = harness.node.create_publisher(DiagnosticStatus, SAFETY_STATE_TOPIC,
                                           SAFETY_STATE_QOS)
    ticks = iter(range(0, 10**6, 2))

    def next_update():
        harness.spin_until(lambda: coefficients and stamp_to_ns(
            coefficients[-1].header.stamp) == tick * TICK_NS, action=lambda: joints.publish(
                joint_state(tick * TICK_NS, Q0)), what=f'coefficients of tick {tick}')
        return coefficients[-1]

    tick = next(ticks)
    assert next_update().holds == 0
    moved = hold_task_msg(expected.position + np.array([0.0, 0.0, 0.01]), expected.rotation)
    ns_to_stamp(1_234_567_890, moved.header.stamp)
    tasks.publish(moved)
    harness.spin_until(lambda: any(m.task_revision == 2 for m in coefficients),
                       action=paced(joints, ticks),
                       what='revision 2')
    harness.spin_for(0.3)                            # every update so far recorded
    n = len(coefficients)
    safety.publish(safety_state('running', 1))       # hold 1 went by unseen
    # the latest update is sent again at once, a hold of the pose (the servos take none
    # of those computed before: their count is 0)
    harness.spin_until(lambda: len(coefficients) > n, what='the update sent again')
    msg = coefficients[n]
    assert (msg.task_revision, msg.holds, msg.mode) == (3, 1, TaskSpec.MODE_FREE_MOTION)
    assert msg.header.stamp == coefficients[n - 1].header.stamp
    held = task_from_msg(msg)
    np.testing.assert_allclose(held.position_d, expected.position, rtol=0, atol=1e-12)
    assert node.safety.count == 1
    # the next updates keep that hold (no new revision for every update)
    tick = next(ticks)
    assert next_update().task_revision == 3


def test_a_specification_too_large_is_refused_by_its_size_unread(harness, deserialized):
    read = deserialized     # the types deserialized from here on
    coefficients, joints = started_with_first_coefficients(harness)
    node = harness._nodes[-1]
    statuses = harness.record(DiagnosticStatus, '/dynamics/task_status', STATUS_QOS)
    revision, task_msg = node.in_force.revision, node.task_msg
    spec = contact_spec(coefficients[-1].tip_pose, 7_000_000_001)
    spec.header.frame_id = 'b' * (node.params['max_string_bytes'] + 8)
    data = serialize_message(spec)
    limit = node.size_limits['/task_spec']
    node.on_task_spec(data)
    harness.spin_until(lambda: statuses, what='the refusal')
    refused = statuses[-1]
    assert refused.level == DiagnosticStatus.WARN
    assert refused.message == (f'task specification rejected: {limit.problem(len(data))}; '
                               'the previous one stays in force')
    assert f'/task_spec: {len(data)} bytes, beyond the limit of {limit.limit} bytes' in \
        refused.message
    assert {kv.key: kv.value for kv in refused.values}['stamp'] == '7000000001'
    assert TaskSpec not in read
    assert node.in_force.revision == revision and node.task_msg is task_msg
    # not kept as the decision on that stamp: the same stamp within the limit is decided
    spec.header.frame_id = 'base_link'
    node.on_task_spec(serialize_message(spec))
    harness.spin_until(lambda: len(statuses) == 2, what='the decision')
    assert statuses[-1].level == DiagnosticStatus.OK, statuses[-1].message
    assert read.count(TaskSpec) == 1 and node.in_force.revision == revision + 1
    # bytes that are not a TaskSpec: rejected likewise, no exception, no hold
    node.on_task_spec(b'\x00\x01\x00\x00' + b'\xff' * 20)
    harness.spin_until(lambda: len(statuses) == 3, what='the decision on garbage')
    assert statuses[-1].level == DiagnosticStatus.WARN
    assert statuses[-1].message.startswith('task specification rejected: /task_spec: 24 bytes '
                                           'that are not a cosmos_interfaces/TaskSpec (')
    assert node.holds.count == 0 and node.in_force.revision == revision + 1
