"""
The servo nodes in this process: the published torque is the library's control law.

The test feeds coefficients (built with conversions.coefficients_to_msg from the library's
OperationalSpaceModel, with the gains the dynamics node would put in them:
cosmos_control.resolve_gains, force gains designed at that configuration), a sensed wrench
and a joint state, all stamped with the same tick, and compares the torque with
control_laws.servo_contribution evaluated directly with those gains (plus b_tilde + g for
the position servo, which owns the dynamics compensation).
"""

import math

from conftest import controller_model
from cosmos_control import control_laws as laws
from cosmos_control import (DEFAULT_FORCE_DESIGN, DEFAULT_GAINS, INTEGRAL_GAINS,
                            IntegralAction, Mode, resolve_gains)
from cosmos_control.oscillation import MAX_LOWERINGS
from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.conversions import (array_to_wrench, coefficients_to_msg, decode_task,
                                      rotation_to_quaternion_msg)
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
import cosmos_nodes.node as node_module
import cosmos_nodes.servo_node as servo_module
from cosmos_nodes.servo_node import INTEGRAL_UNITS, ServoNode
import cosmos_nodes.tick_servo as tick_servo_module
from cosmos_nodes.topics import CONTROL_QOS
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Quaternion, WrenchStamped
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

JOINT_NAMES = load_robot().arm_joints

Q0 = load_robot().home_q
QD = np.array([0.1, -0.2, 0.15, 0.05, -0.1, 0.2])
F_S = np.array([0.5, -0.3, -4.0, 0.01, 0.02, -0.03])      # sensed wrench, R0, N and N m
TICK_NS = 5_000_000
#: The dynamics node's default parameters (gains and force design).
PARAMETERS = {**DEFAULT_GAINS, **DEFAULT_FORCE_DESIGN, 'force_gains': 'designed'}
TOPICS = {'translation': '/position_servo/torque', 'rotation': '/orientation_servo/torque'}


def contact_task(position, rotation) -> TaskSpec:
    """Return force control along -z of R0, moment control about z; pose_d off the tip."""
    msg = TaskSpec()
    msg.mode = TaskSpec.MODE_CONTACT
    msg.force_frame = Quaternion(x=1.0, y=0.0, z=0.0, w=0.0)
    msg.sigma_f = [1, 1, 0]
    msg.moment_frame = Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)
    msg.sigma_r = [1, 1, 0]
    p = msg.pose_d.position
    p.x, p.y, p.z = (float(v) for v in np.asarray(position) + [0.01, -0.02, 0.005])
    angle = 0.05    # pose_d.orientation: the tip rotation turned about x of R0
    R_d = np.array([[1, 0, 0], [0, math.cos(angle), -math.sin(angle)],
                    [0, math.sin(angle), math.cos(angle)]]) @ rotation
    rotation_to_quaternion_msg(R_d, msg.pose_d.orientation)
    msg.twist_d.linear.x = 0.02
    msg.twist_d.angular.y = -0.01
    msg.accel_d.linear.y = 0.1
    msg.wrench_d.force.z = -10.0
    msg.wrench_d.torque.z = 0.2
    return msg


def gains_at(coeffs, task, **overrides):
    """Return the gains the dynamics node sends with these coefficients (designed K_f)."""
    return resolve_gains({**PARAMETERS, **overrides}, task, coeffs.Lambda0_inv, TICK_NS * 1e-9)


def stamped(t_ns: int, msg):
    ns_to_stamp(t_ns, msg.header.stamp)
    return msg


def joint_state(t_ns: int) -> JointState:
    msg = stamped(t_ns, JointState())
    msg.name = list(JOINT_NAMES)
    msg.position = Q0.tolist()
    msg.velocity = QD.tolist()
    return msg


def wrench(t_ns: int) -> WrenchStamped:
    msg = stamped(t_ns, WrenchStamped())
    array_to_wrench(F_S, msg.wrench)
    return msg


@pytest.mark.parametrize('block', ['translation', 'rotation'])
def test_torque_is_the_control_law(harness, urdf_path, block):
    osm = controller_model(urdf_path)
    coeffs = osm.compute(Q0)
    task_msg = contact_task(coeffs.position, coeffs.rotation)
    task = decode_task(task_msg)
    Omega, Omega_tilde = task.spec.Omega, task.spec.Omega_tilde
    gains = gains_at(coeffs, task)
    assert gains.design is not None and gains.K_f[2, 2] > 0.0      # designed along z
    coeff_msg = coefficients_to_msg(coeffs, task, Omega, Omega_tilde, 1,
                                    joint_state(0).header.stamp, gains)

    servo = ServoNode(block)
    harness.add(servo)
    torques = harness.record(JointState, TOPICS[block], CONTROL_QOS)
    pubs = {
        'joints': harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS),
        'coefficients': harness.node.create_publisher(DynamicCoefficients,
                                                      '/dynamics/coefficients', CONTROL_QOS),
        'wrench': harness.node.create_publisher(WrenchStamped, '/force_sensor/wrench',
                                                CONTROL_QOS),
    }

    def feed(wrench_t_ns):
        def publish():
            pubs['coefficients'].publish(coeff_msg)
            if wrench_t_ns is not None:
                pubs['wrench'].publish(wrench(wrench_t_ns))
            pubs['joints'].publish(joint_state(0))
        return publish

    # lockstep: without the wrench of tick 0 there is no answer
    harness.spin_for(0.3, action=feed(None))
    assert torques == []
    harness.spin_until(lambda: torques, action=feed(0), what=f'{TOPICS[block]}')
    out = torques[0]
    assert stamp_to_ns(out.header.stamp) == 0
    assert list(out.name) == list(JOINT_NAMES)

    position, rotation = osm.contact_pose(Q0)
    reference = laws.TaskReference(Mode.CONTACT, Omega, Omega_tilde, task.position_d,
                                   task.rotation_d, task.twist_d, task.accel_d, task.wrench_d)
    state = laws.EndEffectorState(position, rotation, coeffs.J0 @ QD, F_S, np.zeros(6))
    # in contact the integrals (cosmos_control.integral): this first tick is within their
    # delay, as the servo's own
    rows = laws.BLOCK_ROWS[block]
    motion_unit, force_unit = INTEGRAL_UNITS[block]
    integral = IntegralAction(servo.params[f'integral_limit_{motion_unit}'],
                              servo.params[f'integral_limit_{force_unit}'],
                              servo.params['integral_delay_s'])
    terms = integral.update(Omega[rows, rows] @ laws.pose_error(reference, state, block),
                            Omega_tilde[rows, rows] @ (task.wrench_d - F_S)[rows],
                            gains.block(block), servo.period_ns * 1e-9)
    expected = laws.servo_contribution(block, coeffs, reference, state, gains.block(block),
                                       terms)
    compensation = laws.b_tilde_from_coefficients(coeffs.B_tilde, coeffs.C_tilde, QD) + coeffs.g
    if block == 'translation':
        expected = expected + compensation
    np.testing.assert_allclose(out.effort, expected, rtol=1e-12, atol=1e-9)
    # the law is exercised, not only gravity: motion and force errors contribute
    assert np.linalg.norm(np.asarray(out.effort) - compensation) > 0.1


def test_lockstep_tick_uses_the_coefficients_of_the_update_before_it(harness, urdf_path):
    # Decimation 2 (200 / 100 Hz): tick 2 is answered with the coefficients of tick 0 even
    # when those of tick 2 are already here, tick 3 with those of tick 2
    # (lockstep.coefficients_due: the dynamics node is off the tick's critical path).
    osm = controller_model(urdf_path)
    q1 = Q0 + np.array([0.2, -0.15, 0.1, 0.3, -0.2, 0.25])   # elsewhere: other J0, Lambda0
    c0, c2 = osm.compute(Q0), osm.compute(q1)
    task_msg = contact_task(c0.position, c0.rotation)
    task_msg.twist_d.linear.x = task_msg.twist_d.angular.y = 0.0     # x_d stays put
    task = decode_task(task_msg)
    Omega, Omega_tilde = task.spec.Omega, task.spec.Omega_tilde
    servo = harness.add(ServoNode('translation'))
    # what is told apart here is the coefficients: no ramp between their gains, no integral
    servo.set_parameters([Parameter('gain_ramp_s', value=0.0)])
    no_integral = dict.fromkeys(INTEGRAL_GAINS, 0.0)
    torques = harness.record(JointState, TOPICS['translation'], CONTROL_QOS)
    joints = harness.node.create_publisher(JointState, '/joint_states', CONTROL_QOS)
    coefficient_pub = harness.node.create_publisher(DynamicCoefficients,
                                                    '/dynamics/coefficients', CONTROL_QOS)
    wrenches = harness.node.create_publisher(WrenchStamped, '/force_sensor/wrench', CONTROL_QOS)
    for tick, c in ((0, c0), (2, c2)):
        msg = coefficients_to_msg(c, task, Omega, Omega_tilde, 1,
                                  joint_state(tick * TICK_NS).header.stamp,
                                  gains_at(c, task, **no_integral))
        harness.spin_until(lambda t=tick: t in servo.coeff_history,
                           action=lambda m=msg: coefficient_pub.publish(m),
                           what=f'the coefficients of tick {tick} taken')
    position, rotation = osm.contact_pose(Q0)

    def law(c):
        # the gains travel with the coefficients: those designed at c's configuration
        reference = laws.TaskReference(Mode.CONTACT, Omega, Omega_tilde, task.position_d,
                                       task.rotation_d, task.twist_d, task.accel_d,
                                       task.wrench_d)
        state = laws.EndEffectorState(position, rotation, c.J0 @ QD, F_S, np.zeros(6))
        tau = laws.servo_contribution('translation', c, reference, state,
                                      gains_at(c, task, **no_integral).block('translation'))
        return tau + laws.b_tilde_from_coefficients(c.B_tilde, c.C_tilde, QD) + c.g

    for tick, c, other in ((2, c0, c2), (3, c2, c0)):
        t_ns = tick * TICK_NS

        def feed(t_ns=t_ns):
            wrenches.publish(wrench(t_ns))
            joints.publish(joint_state(t_ns))
        harness.spin_until(lambda t_ns=t_ns: any(stamp_to_ns(m.header.stamp) == t_ns
                                                 for m in torques),
                           action=feed, what=f'the torque of tick {tick}')
        out = next(m for m in torques if stamp_to_ns(m.header.stamp) == t_ns)
        np.testing.assert_allclose(out.effort, law(c), rtol=1e-12, atol=1e-9)
        assert np.linalg.norm(law(c) - law(other)) > 1.0    # the two are told apart


def test_coefficients_from_before_the_latest_hold_are_not_used(harness, urdf_path):
    # None computed before the latest hold is used after it: those kept are forgotten when
    # the hold starts; those stamped with an earlier hold count come from a dynamics node
    # that had not heard of it (inputs.SafetyFollower.predates), and their task may be the
    # one the hold stopped: not taken, and out of the hold the servo requests the hold
    # again, naming why. Those of the latest count are taken.
    osm = controller_model(urdf_path)
    c0 = osm.compute(Q0)
    task = decode_task(contact_task(c0.position, c0.rotation))
    servo = harness.add(ServoNode('translation'))

    def coefficients(tick, holds):
        return coefficients_to_msg(c0, task, task.spec.Omega, task.spec.Omega_tilde, 1,
                                   joint_state(tick * TICK_NS).header.stamp,
                                   gains_at(c0, task), holds=holds)

    def safety(state, holds):
        servo._on_safety_state(DiagnosticStatus(values=[
            KeyValue(key='state', value=state), KeyValue(key='holds', value=str(holds))]))

    servo.on_coefficients(coefficients(0, 0))
    assert list(servo.coeff_history) == [0]
    safety('hold', 1)
    assert list(servo.coeff_history) == []       # forgotten: the task the hold stopped
    servo.on_coefficients(coefficients(2, 0))    # in the hold: not taken, nothing asked
    assert list(servo.coeff_history) == [] and servo.holds.count == 0
    servo.on_coefficients(coefficients(4, 1))    # computed in the hold: taken
    assert list(servo.coeff_history) == [4]
    safety('running', 1)
    assert servo.holds.count == 0 and list(servo.coeff_history) == [4]
    servo.on_coefficients(coefficients(6, 0))    # out of the hold, from before it
    assert servo.holds.count == 1 and list(servo.coeff_history) == [4]
    assert servo.holds.last_reason.startswith(
        '/dynamics/coefficients: computed before hold 1 (holds = 0)'), servo.holds.last_reason


def test_what_the_tick_decides_is_reported_held_and_subscribed(harness, urdf_path):
    # The node publishes what its ServoTick decides: the phase as the status, a lowering of
    # the force gains as a warning (with the scale), the hold it asks for on a sustained
    # oscillation; and it subscribes to the force rate once the rate gain is not 0.
    osm = controller_model(urdf_path)
    c0 = osm.compute(Q0)
    task = decode_task(contact_task(c0.position, c0.rotation))
    servo = harness.add(ServoNode('translation'))
    answers, reports = [], []
    servo.pub.publish = answers.append
    report = servo.status.report
    servo.status.report = lambda level, message, **values: (
        reports.append((level, message, values)), report(level, message, **values))
    gains = gains_at(c0, task, k_fdot=0.001)
    assert servo.rate_subscription is None
    for tick in range(200):
        t_ns = tick * TICK_NS
        if tick % 2 == 0:      # the dynamics node's updates (decimation 2)
            servo.on_coefficients(coefficients_to_msg(
                c0, task, task.spec.Omega, task.spec.Omega_tilde, 1,
                joint_state(t_ns).header.stamp, gains))
        servo.on_joint_state(joint_state(t_ns))
        swing = stamped(t_ns, WrenchStamped())     # +-3 N about F_d's -10 N, every tick
        array_to_wrench(np.array([0.0, 0.0, -13.0 if tick % 2 else -7.0, 0.0, 0.0, 0.2]),
                        swing.wrench)
        servo.on_wrench(swing)
        if servo.holds.count:
            break
    assert len(answers) == tick + 1                      # every tick answered
    assert servo.rate_subscription is not None           # k_fdot 0.001 s: the rate is read
    lowered = [(m, v) for level, m, v in reports if level == Status.WARN]
    scales = [0.5 ** (k + 1) for k in range(MAX_LOWERINGS)]
    assert [v['force_gain_scale'] for _, v in lowered] == scales
    assert all(m.startswith('force error oscillates') for m, _ in lowered)
    assert reports[0][:2] == (Status.OK, 'contact') and reports[0][2]['task_revision'] == 1
    assert servo.holds.count == 1 and servo.holds.last_reason.startswith(
        'force error oscillates'), servo.holds.last_reason


def test_inputs_too_large_are_bad_samples_refused_unread(harness, urdf_path, monkeypatch):
    osm = controller_model(urdf_path)
    c0 = osm.compute(Q0)
    task = decode_task(contact_task(c0.position, c0.rotation))
    servo = harness.add(ServoNode('translation'))
    answers = []
    servo.pub.publish = answers.append
    servo.on_coefficients(coefficients_to_msg(c0, task, task.spec.Omega, task.spec.Omega_tilde,
                                              1, joint_state(0).header.stamp,
                                              gains_at(c0, task)))
    servo.on_wrench(wrench(0))
    servo.on_joint_state(joint_state(0))
    assert len(answers) == 1
    kept = (servo.joint_msg, servo.wrench_msg, list(servo.coeff_history))
    read = []       # what was read from here on
    for module, name in ((node_module, 'read_joint_state'), (servo_module, 'read_wrench'),
                         (tick_servo_module, 'SerializedCoefficients')):
        monkeypatch.setattr(module, name, lambda *args, name=name: read.append(name))
    too_long = 'x' * (servo.params['max_string_bytes'] + 8)
    big_joints = joint_state(TICK_NS)
    big_joints.position = [0.0] * 1000
    big_coefficients = DynamicCoefficients(q=[0.0] * 10000)
    big_wrench = stamped(TICK_NS, WrenchStamped())
    big_wrench.header.frame_id = too_long
    for topic, callback, msg in (
            ('/joint_states', servo.on_joint_state, big_joints),
            ('/dynamics/coefficients', servo.on_coefficients, big_coefficients),
            ('/force_sensor/wrench', servo.on_wrench, big_wrench),
            ('/force_sensor/wrench_rate', servo.on_wrench_rate, big_wrench)):
        data = serialize_message(msg)
        monitor = servo.monitors[topic]
        total = monitor.total
        callback(data)
        assert monitor.total == total + 1, topic
        assert monitor.last_reason == servo.size_limits[topic].problem(len(data))
        assert monitor.last_reason.startswith(f'{topic}: {len(data)} bytes, beyond the limit')
    assert read == []
    assert len(answers) == 1 and servo.holds.count == 0
    assert (servo.joint_msg, servo.wrench_msg, list(servo.coeff_history)) == kept
