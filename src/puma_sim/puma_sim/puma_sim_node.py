"""
puma_sim: the PUMA 560 in PyBullet as a ROS 2 node (the plant of Fig. 3).

Torque-controlled; the arm torque applied over a control tick is the SUM of the latest
contributions on the topics in 'contributions' (position and orientation servo: their sum is
the full command of eq. 17), saturated at the PUMA's peak torques.

Modes (shared parameter 'lockstep'):
  lockstep  the simulator publishes tick k and advances to k+1 only when every contribution
            stamped t_k has arrived; an unanswered tick is re-sent every resend_period_s and,
            after lockstep_timeout_s of wall time, reported as a fault on /diagnostics and
            in the log (naming the missing contributions) while the simulation stays frozen.
  real time wall-clock paced at servo_rate_hz; the latest contributions are applied.

Publishes (stamp = simulated time t_k = k / servo_rate_hz):
  /joint_states        sensor_msgs/JointState (rad, rad/s, applied N m)
  /finger_sensor/raw   geometry_msgs/WrenchStamped, frame 'finger': load-cell forces
                       r = k_s * deflection (N), the force the environment exerts on the tip
  /wrist_sensor/raw    geometry_msgs/WrenchStamped, frame 'wrist_ft_sensor'
  /puma_sim/contact    geometry_msgs/WrenchStamped, frame base_link: true contact force the
                       tip applies to the environment (ground truth for metrics, never fed
                       back to the controller)
  /clock               rosgraph_msgs/Clock
  /diagnostics
Subscribes:
  contributions        sensor_msgs/JointState, effort = joint torques (N m)
  /puma_sim/external_force  geometry_msgs/WrenchStamped (frame base_link): a force applied
                       to the finger tip until replaced (zero-force experiment pushes).
"""

from __future__ import annotations

import time

from cosmos_nodes.common import (check_rates, CONTROL_QOS, declare_parameters,
                                 default_urdf_path, existing_file, finite_list, guarded,
                                 JOINT_NAMES, non_negative, ns_to_stamp, one_of, ParamSpec,
                                 period_ns,
                                 positive, run_node, shared_rate_specs, stamp_to_ns, Status)
from cosmos_nodes.conversions import array_to_wrench, vector3
from cosmos_nodes.timing import TickRecorder
from geometry_msgs.msg import WrenchStamped
import numpy as np
from puma_sim.simulation import default_environment, PumaSimulation, SimulationConfig
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

ENV_OBJECTS = ('table', 'incline', 'cylinder')
CONTACT_KEYS = ('stiffness', 'damping', 'friction')


def environment_specs() -> list:
    """Parameters of the environment bodies (defaults: puma_sim.simulation)."""
    defaults = default_environment()
    specs = []
    for obj in ENV_OBJECTS:
        d = defaults[obj]
        specs.append(ParamSpec(f'{obj}.enabled', True, f'Create the {obj}.',
                               one_of(True, False), True))
        if d.shape == 'box':
            specs += [
                ParamSpec(f'{obj}.center', list(d.center), f'{obj} box centre in R0, m.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.size', list(d.size), f'{obj} box full extents, m.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.rpy', list(d.rpy), f'{obj} box roll, pitch, yaw in R0, rad.',
                          finite_list(3), True),
            ]
        else:
            specs += [
                ParamSpec(f'{obj}.center', list(d.center), f'{obj} centre in R0, m.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.axis', list(d.axis), f'{obj} axis direction in R0.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.radius', d.radius, f'{obj} radius, m.', positive, True),
                ParamSpec(f'{obj}.length', d.length, f'{obj} length, m.', positive, True),
            ]
        specs += [
            ParamSpec(f'{obj}.stiffness', d.stiffness, f'{obj} contact stiffness k_e, N/m.',
                      positive, True),
            ParamSpec(f'{obj}.damping', d.damping, f'{obj} contact damping, N s/m.',
                      positive, True),
            ParamSpec(f'{obj}.friction', d.friction, f'{obj} Coulomb friction coefficient.',
                      non_negative, True),
        ]
    return specs


class PumaSimNode(Node):
    """The simulated PUMA 560: lockstep or real-time torque-controlled plant."""

    def __init__(self):
        super().__init__('puma_sim')
        self.status = Status(self)
        specs = shared_rate_specs() + [
            ParamSpec('urdf_path', default_urdf_path(), 'Robot description (URDF).',
                      existing_file, True),
            ParamSpec('gui', False, 'Open the PyBullet GUI instead of DIRECT.',
                      one_of(True, False), True),
            ParamSpec('physics_dt', 0.0005, 'Physics step, s (<= 1 ms; the servo period must '
                      'be a whole number of steps).', positive, True),
            ParamSpec('initial_q', [0.0, 0.5301, -3.2017, 0.0, -0.47, 3.141592653589793],
                      'Initial joint positions, rad.', finite_list(6), True),
            ParamSpec('contributions', ['/position_servo/torque', '/orientation_servo/torque'],
                      'Topics whose joint torques are summed into the applied torque.',
                      None, True),
            ParamSpec('lockstep_timeout_s', 2.0, 'Wall time without a complete tick before a '
                      'lockstep fault is reported, s.', positive),
            ParamSpec('resend_period_s', 0.02, 'Wall time after which an unanswered tick is '
                      'published again, s.', positive),
            ParamSpec('joint_friction', False, 'Coulomb, viscous and static breakaway joint '
                      'friction (PUMA560.md).', one_of(True, False), True),
            ParamSpec('finger_stiffness', 5.0e4, 'k_s of each finger load cell, N/m.',
                      positive, True),
        ] + environment_specs()
        self.params = declare_parameters(self, specs, cross_check=check_rates)
        self.period_ns = period_ns(self.params)
        self.sim = PumaSimulation(self._sim_config())
        self.sim.reset(np.asarray(self.params['initial_q'], dtype=float))

        self.tick = 0
        self.sources = list(self.params['contributions'])
        self.latest = dict.fromkeys(self.sources)     # topic -> (tick, effort array)
        self.applied = np.zeros(6)
        self.last_progress = time.monotonic()
        self.last_sent = 0.0
        self.fault = False
        self.timing = TickRecorder.from_environment(self.get_name())   # benchmark only
        # One message object per published topic, refilled every tick: publish() serializes
        # at once, and building nested messages costs more than filling them.
        self.js_msg = JointState()
        self.js_msg.name = list(JOINT_NAMES)
        self.wrench_msgs = {}

        self.pub_js = self.create_publisher(JointState, '/joint_states', CONTROL_QOS)
        self.pub_finger = self.create_publisher(WrenchStamped, '/finger_sensor/raw',
                                                CONTROL_QOS)
        self.pub_wrist = self.create_publisher(WrenchStamped, '/wrist_sensor/raw', CONTROL_QOS)
        self.pub_contact = self.create_publisher(WrenchStamped, '/puma_sim/contact',
                                                 CONTROL_QOS)
        self.pub_clock = self.create_publisher(Clock, '/clock', CONTROL_QOS)
        for topic in self.sources:
            self.create_subscription(
                JointState, topic,
                guarded(self, self.status, lambda msg, t=topic: self.on_contribution(t, msg)),
                CONTROL_QOS)
        self.create_subscription(WrenchStamped, '/puma_sim/external_force',
                                 guarded(self, self.status, self.on_external_force), 10)
        if self.params['lockstep']:
            self.create_timer(0.01, guarded(self, self.status, self.watchdog))
            self.publish_state()
        else:
            self.create_timer(self.period_ns * 1e-9,
                              guarded(self, self.status, self.realtime_tick))
        self.status.report(Status.OK, 'running', mode='lockstep' if self.params['lockstep']
                           else 'real time')

    def _sim_config(self) -> SimulationConfig:
        p = self.params
        env = {}
        for obj in ENV_OBJECTS:
            if p[f'{obj}.enabled']:
                prefix = f'{obj}.'
                env[obj] = {k[len(prefix):]: v for k, v in p.items()
                            if k.startswith(prefix) and k != f'{obj}.enabled'}
        return SimulationConfig(
            urdf_path=p['urdf_path'], gui=p['gui'], control_period=self.period_ns * 1e-9,
            physics_dt=p['physics_dt'], friction_enabled=p['joint_friction'],
            k_s=p['finger_stiffness'], environment=env)

    # ------------------------------------------------------------------ I/O
    def stamp_ns(self) -> int:
        return self.tick * self.period_ns

    def publish_state(self) -> None:
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, self.tick)
        ns = self.stamp_ns()
        q, qd = self.sim.joint_state()
        js = self.js_msg
        ns_to_stamp(ns, js.header.stamp)
        js.position, js.velocity, js.effort = q.tolist(), qd.tolist(), self.applied.tolist()
        # Only the readings someone subscribes to (force_sensor takes its selected sensor,
        # observers the contact force and /clock): a publish costs more than the control
        # computation of a tick (scripts/benchmark). A reader that starts later is served
        # from its match on; in lockstep a tick it missed is re-sent.
        for pub, frame, reading in (
                (self.pub_finger, 'finger', self.finger_reading),
                (self.pub_wrist, 'wrist_ft_sensor', self.sim.wrist_wrench),
                (self.pub_contact, 'base_link', self.sim.contact_wrench_true)):
            if pub.get_subscription_count() == 0:
                continue
            msg = self.wrench_msgs.get(frame)
            if msg is None:
                msg = self.wrench_msgs[frame] = WrenchStamped()
                msg.header.frame_id = frame
            msg.header.stamp = js.header.stamp
            array_to_wrench(reading(), msg.wrench)
            pub.publish(msg)
        self.pub_js.publish(js)
        if self.pub_clock.get_subscription_count() > 0:
            clock = Clock()
            clock.clock = js.header.stamp
            self.pub_clock.publish(clock)
        self.last_sent = time.monotonic()

    def finger_reading(self) -> tuple:
        """Return the finger load cells as a wrench (forces r, N; no moments)."""
        rx, ry, rz = self.sim.load_cell_readings()
        return (rx, ry, rz, 0.0, 0.0, 0.0)

    def on_contribution(self, topic: str, msg: JointState) -> None:
        effort = np.asarray(msg.effort, dtype=float)
        if list(msg.name) != list(JOINT_NAMES) or effort.shape != (6,) or not np.isfinite(
                effort).all():
            self.get_logger().error(f'{topic}: bad contribution dropped (names {list(msg.name)}'
                                    f', {effort.size} efforts, finite: '
                                    f'{bool(np.all(np.isfinite(effort)))})')
            return
        tick = int(round(stamp_to_ns(msg.header.stamp) / self.period_ns))
        if self.timing is not None:
            self.timing.mark(TickRecorder.RECEIVE, tick, self.sources.index(topic))
        self.latest[topic] = (tick, effort)
        if self.params['lockstep']:
            self.try_advance()

    def on_external_force(self, msg: WrenchStamped) -> None:
        force = vector3(msg.wrench.force)
        if not np.all(np.isfinite(force)):
            self.get_logger().error(f'external_force = {force.tolist()}: not finite, ignored')
            return
        self.sim.set_external_force(force)

    # ------------------------------------------------------------------ stepping
    def try_advance(self) -> None:
        if any(v is None or v[0] != self.tick for v in self.latest.values()):
            return
        self.advance(sum(v[1] for v in self.latest.values()))

    def advance(self, tau: np.ndarray) -> None:
        if self.timing is not None:
            missing = sum(1 << i for i, v in enumerate(self.latest.values())
                          if v is None or v[0] != self.tick)
            self.timing.mark(TickRecorder.STEP, self.tick, missing)
        self.applied = self.sim.step(tau)
        self.tick += 1
        self.last_progress = time.monotonic()
        if self.fault:
            self.fault = False
            self.status.report(Status.OK, 'running', tick=self.tick)
        self.publish_state()

    def watchdog(self) -> None:
        now = time.monotonic()
        if self.tick == 0:
            # Start-up: the other nodes may still be loading; say what we wait for.
            if now - self.last_progress > 1.0:
                missing = [s for s, v in self.latest.items() if v is None]
                self.status.report(Status.WARN, f'waiting for first contributions: {missing}')
                self.last_progress = now
        elif now - self.last_progress > self.params['lockstep_timeout_s'] and not self.fault:
            missing = [s for s, v in self.latest.items() if v is None or v[0] != self.tick]
            self.fault = True
            reason = (f'lockstep fault at tick {self.tick}: no contribution from {missing} for '
                      f'{now - self.last_progress:.1f} s; simulation frozen')
            self.get_logger().error(reason)
            self.status.report(Status.ERROR, reason, tick=self.tick)
        if now - self.last_sent > self.params['resend_period_s']:
            self.publish_state()

    def realtime_tick(self) -> None:
        tau = np.zeros(6)
        for v in self.latest.values():
            if v is not None:
                tau = tau + v[1]
        self.advance(tau)


def main(args=None):
    run_node(PumaSimNode, args)


if __name__ == '__main__':
    main()
