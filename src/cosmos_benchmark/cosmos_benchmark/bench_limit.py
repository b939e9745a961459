"""
The physical limit of the lockstep graph: a bare rclpy ping-pong with the graph's shape.

Five processes stand in for the five COSMOS nodes. They exchange the same messages (types,
sizes, topics, QoS) along the same hops and with the same lockstep rule as the graph
(docs/design.md, 'Lockstep and QoS'), resend included, and compute nothing:

    sim --joint_states, finger raw--> sensor --wrench--> servo x2 --torque--> sim
    sim --joint_states--> dynamics --coefficients (every decimation ticks)--> servo x2
                                     (used from the next tick on: lockstep.coefficients_due)

The servos take the coefficients raw and read them from the bytes, as the COSMOS servos do;
the joint states, the wrenches and the torques are written and read as bytes
(cosmos_nodes.wire), as the COSMOS nodes do.

As in the graph, the simulator's other readings (wrist, contact, /clock) and the force rate
are published only while something subscribes to them, which nothing does here.

Every stand-in answers from inside its subscription callbacks, spun by the executor the
graph nodes use (cosmos_nodes.runtime.make_executor and spin), so the ticks per second it
reaches is what rclpy and the middleware themselves allow on this machine.

Run one role, or several in one process (a composed layout):
``python -m cosmos_benchmark.bench_limit ROLE [ROLE ...] --rate HZ --decimation N``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients
from cosmos_nodes.conversions import SerializedCoefficients
from cosmos_nodes.lockstep import (CoefficientHistory, coefficients_due, ns_to_stamp,
                                   stamp_to_ns, tick_of)
from cosmos_nodes.runtime import make_executor, set_realtime_priority, spin
from cosmos_nodes.timing import TickRecorder
from cosmos_nodes.topics import CONTROL_QOS, DYNAMICS_JOINT_QOS
from cosmos_nodes.wire import JointStateWriter, read_joint_state, read_wrench, WrenchWriter
from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

ROLES = ('sim', 'sensor', 'dynamics', 'position_servo', 'orientation_servo')
#: What the simulator publishes each tick (puma_sim_node.PumaSimNode.publish_state).
SIM_WRENCHES = (('/finger_sensor/raw', 'finger'), ('/wrist_sensor/raw', 'wrist_ft_sensor'),
                ('/puma_sim/contact', 'base_link'))
CONTRIBUTIONS = ('/position_servo/torque', '/orientation_servo/torque')
#: Environment variable: a file the sim stand-in creates when READY_TICKS ticks went round.
READY_ENV = 'COSMOS_LIMIT_READY'
READY_TICKS = 50
JOINT_NAMES = load_robot().arm_joints
N_JOINTS = len(JOINT_NAMES)
ZERO_WRENCH = (0.0,) * 6


def coefficients_template() -> DynamicCoefficients:
    """Return a DynamicCoefficients of the graph's size for the 6 joints of the PUMA."""
    n = N_JOINTS
    msg = DynamicCoefficients()
    msg.header.frame_id = 'base_link'
    msg.n = n
    msg.q = np.zeros(n).tolist()
    msg.j0 = np.zeros(6 * n).tolist()
    msg.lambda0 = np.eye(6).ravel().tolist()
    msg.b_tilde = np.zeros(n * n * (n - 1) // 2).tolist()
    msg.c_tilde = np.zeros(n * n).tolist()
    msg.g = np.zeros(n).tolist()
    msg.tip_pose.orientation.w = 1.0
    msg.omega = np.eye(6).ravel().tolist()
    msg.omega_tilde = np.zeros(36).tolist()
    msg.task_revision = 1
    msg.position_d = np.zeros(3).tolist()          # the decoded task, as the servos read it
    msg.rotation_d = np.eye(3).ravel().tolist()
    for name in ('twist_d', 'accel_d', 'wrench_d'):
        setattr(msg, name, np.zeros(6).tolist())
    for name in ('k_f', 'k_vf', 'k_m', 'k_vm'):     # the gains in force, 3 x 3 each
        setattr(msg, name, np.eye(3).ravel().tolist())
    msg.m_effective = np.zeros(3).tolist()
    return msg


class LimitNode(Node):
    """One stand-in; its behaviour is chosen by ``role``."""

    def __init__(self, role: str, rate_hz: float, decimation: int, resend_s: float):
        super().__init__(f'limit_{role}')
        self.role = role
        self.period_ns = int(round(1e9 / rate_hz))
        self.decimation = decimation
        self.timing = TickRecorder.from_environment(self.get_name())
        self.joint = None
        getattr(self, f'_setup_{role.split("_")[-1]}')(resend_s)

    # ------------------------------------------------------------------ sim
    def _setup_sim(self, resend_s: float) -> None:
        self.tick = 0
        self.resend_s = resend_s
        self.latest = dict.fromkeys(CONTRIBUTIONS, -1)
        self.pub_wrench = [(self.create_publisher(WrenchStamped, t, CONTROL_QOS), f)
                           for t, f in SIM_WRENCHES]
        self.pub_js = self.create_publisher(JointState, '/joint_states', CONTROL_QOS)
        self.pub_clock = self.create_publisher(Clock, '/clock', CONTROL_QOS)
        self.js_writer = JointStateWriter(JOINT_NAMES)
        self.wrench_writers = {frame: WrenchWriter(frame) for _, frame in SIM_WRENCHES}
        for topic in CONTRIBUTIONS:
            self.create_subscription(JointState, topic,
                                     lambda m, t=topic: self.on_torque(t, m), CONTROL_QOS,
                                     raw=True)
        self.create_timer(0.01, self.watchdog)
        # READY_ENV: a file to create once READY_TICKS ticks went round (run_limit waits).
        self.ready_path = os.environ.get(READY_ENV)
        self.ready_tick = READY_TICKS if self.ready_path else -1
        self.q = np.zeros(N_JOINTS)
        self.last_sent = 0.0
        self.publish_state()

    def publish_state(self) -> None:
        ns = self.tick * self.period_ns
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, self.tick)
        q = self.q.tolist()
        for pub, frame in self.pub_wrench:
            if pub.get_subscription_count() == 0:
                continue    # as the simulator: only what someone subscribes to
            pub.publish(self.wrench_writers[frame].write(ns, ZERO_WRENCH))
        self.pub_js.publish(self.js_writer.write(ns, q, q, q))
        if self.pub_clock.get_subscription_count() > 0:
            clock = Clock()
            ns_to_stamp(ns, clock.clock)
            self.pub_clock.publish(clock)
        self.last_sent = time.monotonic()

    def on_torque(self, topic: str, data: bytes) -> None:
        tick = tick_of(read_joint_state(data).header.stamp, self.period_ns)
        if self.timing is not None:
            self.timing.mark(TickRecorder.RECEIVE, tick, CONTRIBUTIONS.index(topic))
        self.latest[topic] = tick
        if all(k == self.tick for k in self.latest.values()):
            if self.timing is not None:
                self.timing.mark(TickRecorder.STEP, self.tick, 0)
            self.tick += 1
            self.publish_state()
            if self.tick == self.ready_tick:
                open(self.ready_path, 'w').close()

    def watchdog(self) -> None:
        if time.monotonic() - self.last_sent > self.resend_s:
            self.publish_state()

    # ------------------------------------------------------------------ sensor
    def _setup_sensor(self, resend_s: float) -> None:
        self.raw = None
        self.last_tick = None
        self.outs = None
        self.writer = WrenchWriter('base_link')
        self.pubs = [self.create_publisher(WrenchStamped, t, CONTROL_QOS)
                     for t in ('/force_sensor/wrench', '/force_sensor/wrench_rate')]
        self.create_subscription(WrenchStamped, '/finger_sensor/raw', self.on_raw, CONTROL_QOS,
                                 raw=True)
        self.create_subscription(JointState, '/joint_states', self.on_sensor_joint,
                                 CONTROL_QOS, raw=True)

    def on_raw(self, data: bytes) -> None:
        self.raw = read_wrench(data)
        self.sensor_answer(False)

    def on_sensor_joint(self, data: bytes) -> None:
        self.joint = read_joint_state(data)
        self.sensor_answer(True)

    def sensor_answer(self, resend: bool) -> None:
        if self.raw is None or self.joint is None:
            return
        tick = tick_of(self.joint.header.stamp, self.period_ns)
        if tick == self.last_tick:
            if resend and self.outs is not None:
                for pub, out in zip(self.pubs, self.outs):
                    pub.publish(out)
            return
        if tick_of(self.raw.header.stamp, self.period_ns) != tick:
            return
        self.last_tick = tick
        self.outs = []
        for pub in self.pubs:
            if pub is self.pubs[1] and pub.get_subscription_count() == 0:
                break       # as force_sensor: the rate only while someone subscribes
            out = self.writer.write(stamp_to_ns(self.joint.header.stamp), ZERO_WRENCH)
            pub.publish(out)
            self.outs.append(out)
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, tick)

    # ------------------------------------------------------------------ dynamics
    def _setup_dynamics(self, resend_s: float) -> None:
        self.template = coefficients_template()
        self.last_tick = None
        self.last_msg = None
        self.pub = self.create_publisher(DynamicCoefficients, '/dynamics/coefficients',
                                         CONTROL_QOS)
        self.create_subscription(JointState, '/joint_states', self.on_dynamics_joint,
                                 DYNAMICS_JOINT_QOS, raw=True)

    def on_dynamics_joint(self, data: bytes) -> None:
        msg = read_joint_state(data)
        tick = tick_of(msg.header.stamp, self.period_ns)
        if tick == self.last_tick:
            if self.last_msg is not None:
                self.pub.publish(self.last_msg)
            return
        if tick % self.decimation:
            return
        self.last_tick = tick
        out = self.template
        out.header.stamp.sec = msg.header.stamp.sec
        out.header.stamp.nanosec = msg.header.stamp.nanosec
        out.q = list(msg.position)
        self.last_msg = out
        self.pub.publish(out)
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, tick)

    # ------------------------------------------------------------------ servo
    def _setup_servo(self, resend_s: float) -> None:
        self.coeffs = CoefficientHistory()    # by tick, as the servos keep them
        self.wrench = None
        self.last = None
        self.writer = JointStateWriter(JOINT_NAMES, frame_id=self.get_name())
        self.pub = self.create_publisher(JointState, f'/{self.role}/torque', CONTROL_QOS)
        self.create_subscription(JointState, '/joint_states', self.on_servo_joint, CONTROL_QOS,
                                 raw=True)
        # Raw and read from the bytes, as the servos take it (SerializedCoefficients).
        self.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                 self.on_coefficients, CONTROL_QOS, raw=True)
        self.create_subscription(WrenchStamped, '/force_sensor/wrench', self.on_wrench,
                                 CONTROL_QOS, raw=True)

    def on_servo_joint(self, data: bytes) -> None:
        self.joint = read_joint_state(data)
        self.servo_answer(True)

    def on_coefficients(self, data: bytes) -> None:
        coeff = SerializedCoefficients(data)
        self.coeffs.add(tick_of(coeff.header.stamp, self.period_ns), coeff)
        self.servo_answer(False)

    def on_wrench(self, data: bytes) -> None:
        self.wrench = read_wrench(data)
        self.servo_answer(False)

    def servo_answer(self, resend: bool) -> None:
        if self.joint is None or self.wrench is None:
            return
        tick = tick_of(self.joint.header.stamp, self.period_ns)
        if self.last is not None and self.last[0] == tick:
            if resend:
                self.pub.publish(self.last[1])
            return
        if (coefficients_due(tick, self.decimation) not in self.coeffs
                or tick_of(self.wrench.header.stamp, self.period_ns) != tick):
            return
        out = self.writer.write(stamp_to_ns(self.joint.header.stamp),
                                effort=self.joint.position)
        self.last = (tick, out)
        self.pub.publish(out)
        if self.timing is not None:
            self.timing.mark(TickRecorder.ANSWER, tick,
                             tick_of(self.wrench.header.stamp, self.period_ns))


def main(argv=None) -> int:
    """Run stand-ins until SIGINT: one role, or several in one process (a composed layout)."""
    parser = argparse.ArgumentParser(prog='bench_limit', description=__doc__.split('\n\n')[0])
    parser.add_argument('roles', nargs='+', choices=ROLES, metavar='ROLE',
                        help=f'one or more of {", ".join(ROLES)}: several are spun by one '
                        'executor in one process, as the container composes the nodes')
    parser.add_argument('--rate', type=float, default=1000.0, help='tick rate, Hz')
    parser.add_argument('--decimation', type=int, default=2,
                        help='ticks per coefficient message')
    parser.add_argument('--resend', type=float, default=0.02, help='resend period, s')
    parser.add_argument('--realtime-priority', type=int, default=0,
                        help='SCHED_FIFO priority of the process, as the nodes use their '
                        'realtime_priority parameter (0: normal scheduling)')
    args, ros_args = parser.parse_known_args(argv)
    if not 0 <= args.realtime_priority <= 98:
        parser.error(f'--realtime-priority = {args.realtime_priority}: must be in [0, 98]')
    if len(set(args.roles)) != len(args.roles):
        parser.error(f'roles {args.roles}: each at most once')
    rclpy.init(args=[sys.argv[0]] + ros_args)
    nodes = []
    try:
        # The simulator last: it publishes its first tick when it is built.
        for role in sorted(args.roles, key=lambda r: r == 'sim'):
            nodes.append(LimitNode(role, args.rate, args.decimation, args.resend))
        problem = set_realtime_priority(args.realtime_priority)
        if problem is not None:
            nodes[0].get_logger().warning(problem)
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        spin(executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            if node.timing is not None:
                node.timing.save()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
