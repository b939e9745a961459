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

Safety (the drive side; cosmos_control.safety): every applied torque is finite, within the
joint's peak torque and within torque_rate_limit of the last one (TorqueGuard). The safe
hold, g(q) - M(q) qd / hold_time_constant_s (joint damping plus gravity compensation), replaces
the commanded torque, rate limited, when any of these happens, and stays latched until the
service /safety/reset succeeds:
  - a hold request on /safety/hold_request from any node (its name and reason are kept);
  - a contribution whose torque is not finite or whose stamp is stale (going backwards,
    or older than contribution_timeout_ticks); max_bad_samples in a row with wrong names
    or length or a stamp ahead of the simulator; each bad one is dropped and counted;
  - a contribution missing: in real time, none newer than contribution_timeout_ticks ticks;
    in lockstep, no complete tick for lockstep_timeout_s of wall time (a stalled process);
  - the commanded torque saturated for saturation_hold_s in a row;
  - a joint moving outward that the hold (q + qd T_d) would not stop before
    joint_limit_margin_rad of its limit.
In the hold the simulator keeps stepping (in lockstep at the servo rate of the wall clock:
there is no contribution to wait for). Reset succeeds only when every contribution is fresh
and valid again; the torque then moves from the hold to the command within the rate limit.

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
  /safety/state        diagnostic_msgs/DiagnosticStatus (reliable, transient local): OK
                       running / ERROR hold, message = the reason, values: state, tick, holds,
                       bad samples per contribution, saturated and rate-limited ticks
Services:
  /safety/reset        std_srvs/Trigger: leave the hold (refused, with the reason, while a
                       contribution is missing, stale or bad)
Subscribes:
  contributions        sensor_msgs/JointState, effort = joint torques (N m)
  /puma_sim/external_force  geometry_msgs/WrenchStamped (frame base_link): a force applied
                       to the finger tip until replaced (zero-force experiment pushes).
  /safety/hold_request diagnostic_msgs/DiagnosticStatus: name = requesting node, message =
                       the reason; latches the hold
"""

from __future__ import annotations

import time
from typing import Optional

from cosmos_control import (DEFAULT_FORCE_DESIGN, HoldController, HoldLatch, load_model,
                            SampleMonitor, TorqueGuard)
from cosmos_nodes.common import (check_rates, CONTROL_QOS, declare_parameters, default_urdf_path,
                                 existing_file, finite_list, guarded, HOLD_REQUEST_TOPIC, in_range,
                                 JOINT_NAMES, non_negative, ns_to_stamp, one_of, ParameterError,
                                 ParamSpec, period_ns, positive, ReadyLine, run_node,
                                 SAFETY_RESET_SERVICE, SAFETY_STATE_QOS, SAFETY_STATE_TOPIC,
                                 shared_rate_specs, stamp_to_ns, Status, STATUS_QOS)
from cosmos_nodes.conversions import array_to_wrench, vector3
from cosmos_nodes.timing import TickRecorder
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
import numpy as np
from puma_sim.simulation import default_environment, PumaSimulation, Q_HOME, SimulationConfig
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

LOCKED_JOINTS = ('finger_load_cell_x', 'finger_load_cell_y', 'finger_load_cell_z')
PEAK_TORQUE = [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]     # N m (PUMA560.md)
# Default torque-rate limit: the peak torque reached in no less than two 200 Hz ticks
# (10 ms), N m/s. A 7 cm free-motion step asks up to 14000 N m/s of joint 1 on its first
# tick (measured): the limit spreads that over two ticks.
TORQUE_RATE_LIMIT = [t / 0.01 for t in PEAK_TORQUE]
RESET_MAX_SPEED = 0.1      # rad/s: the arm must be (nearly) at rest to leave the hold
ENV_OBJECTS = ('table', 'incline', 'cylinder')
CONTACT_KEYS = ('stiffness', 'damping', 'friction')


def environment_specs() -> list:
    """Parameters of the environment bodies (defaults: puma_sim.simulation)."""
    defaults = default_environment()
    specs = []
    for obj in ENV_OBJECTS:
        d = defaults[obj]
        specs.append(ParamSpec(f'{obj}.enabled', False, f'Create the {obj} (config/cosmos.yaml '
                               "does: the experiments' scene).", one_of(True, False), True))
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


def safety_specs() -> list:
    """Parameters of the drive-side safety (module docstring)."""
    return [
        ParamSpec('torque_rate_limit', TORQUE_RATE_LIMIT, 'Largest change of each applied '
                  'joint torque, N m/s (default: the peak torque in 10 ms).', positive_list(6)),
        ParamSpec('hold_time_constant_s', 0.05, 'T_d of the safe hold g(q) - M(q) qd / T_d, s '
                  '(at least two control periods).', positive),
        ParamSpec('contribution_timeout_ticks', 4, 'A contribution older than this many ticks '
                  'is stale; in real time, none newer means hold.', in_range(1, 1000)),
        ParamSpec('max_bad_samples', 5, 'Bad contributions in a row from one topic that mean '
                  'hold.', in_range(1, 1000)),
        ParamSpec('saturation_hold_s', 0.2, 'Time in a row with the commanded torque '
                  'saturated that means hold, s (simulated; the experiments saturate for up '
                  'to 50 ms when a fast motion starts).', positive),
        ParamSpec('joint_limit_margin_rad', 0.1, 'Hold when a joint moving outward would stop '
                  'this close to its limit (or past it) under the hold, rad.', non_negative),
    ]


def positive_list(length: int):
    base = finite_list(length)

    def check(value):
        problem = base(value)
        if problem is None and not all(float(v) > 0.0 for v in value):
            problem = f'must be a list of {length} finite numbers > 0'
        return problem
    return check


def parameter_specs() -> list:
    """Return every parameter of the simulator, with its default (the one place of it)."""
    return shared_rate_specs() + [
        ParamSpec('urdf_path', default_urdf_path(), 'Robot description (URDF).',
                  existing_file, True),
        ParamSpec('gui', False, 'Open the PyBullet GUI instead of DIRECT.',
                  one_of(True, False), True),
        ParamSpec('physics_dt', 0.0005, 'Physics step, s (<= 1 ms; the servo period must '
                  'be a whole number of steps).', positive, True),
        ParamSpec('initial_q', list(Q_HOME), 'Initial joint positions, rad (default: the '
                  'finger tip 5 cm over the table).', finite_list(6), True),
        ParamSpec('contributions', ['/position_servo/torque', '/orientation_servo/torque'],
                  'Topics whose joint torques are summed into the applied torque.',
                  None, True),
        ParamSpec('lockstep_timeout_s', 2.0, 'Wall time without a complete tick before a '
                  'lockstep fault is reported, s.', positive),
        ParamSpec('resend_period_s', 0.02, 'Wall time after which an unanswered tick is '
                  'published again, s.', positive),
        ParamSpec('joint_friction', False, 'Coulomb, viscous and static breakaway joint '
                  'friction (PUMA560.md).', one_of(True, False), True),
        ParamSpec('finger_stiffness', DEFAULT_FORCE_DESIGN['finger_stiffness'],
                  'k_s of each finger load cell, N/m.', positive, True),
    ] + safety_specs() + environment_specs()


class PumaSimNode(Node):
    """The simulated PUMA 560: lockstep or real-time torque-controlled plant."""

    def __init__(self):
        super().__init__('puma_sim')
        self.status = Status(self)
        self.ready = ReadyLine(self)
        specs = parameter_specs()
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
        # Drive-side safety (module docstring).
        period = self.period_ns * 1e-9
        if self.params['hold_time_constant_s'] < 2.0 * period:
            raise ParameterError(
                f"parameter 'hold_time_constant_s' = {self.params['hold_time_constant_s']!r}: "
                f'must be at least two control periods ({2.0 * period} s)')
        self.guard = TorqueGuard(self.sim.torque_limits, self.params['torque_rate_limit'],
                                 period)
        self.holder = HoldController(
            load_model(self.params['urdf_path'], locked_joints=LOCKED_JOINTS),
            self.params['hold_time_constant_s'])
        self.latch = HoldLatch()
        self.monitors = {t: SampleMonitor(t, self.params['max_bad_samples'])
                         for t in self.sources}
        self.saturated_run = 0
        self.last_request = None    # (tick, who: reason) of the last hold request
        self.counts = {'saturated_ticks': 0, 'rate_limited_ticks': 0}
        self.hold_timer = None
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
        self.pub_safety = self.create_publisher(DiagnosticStatus, SAFETY_STATE_TOPIC,
                                                SAFETY_STATE_QOS)
        self.create_subscription(DiagnosticStatus, HOLD_REQUEST_TOPIC,
                                 guarded(self, self.status, self.on_hold_request), STATUS_QOS)
        self.create_service(Trigger, SAFETY_RESET_SERVICE, self.on_reset)
        self.publish_safety()
        if self.params['lockstep']:
            self.create_timer(0.01, guarded(self, self.status, self.watchdog))
            self.publish_state()
        else:
            self.create_timer(self.period_ns * 1e-9,
                              guarded(self, self.status, self.realtime_tick))
        self.status.report(Status.OK, 'running', mode='lockstep' if self.params['lockstep']
                           else 'real time')
        scene = [obj for obj in ENV_OBJECTS if self.params[f'{obj}.enabled']]
        self.get_logger().info(
            f'up: publishing tick 0 ({", ".join(scene) or "free space"}); the graph is '
            f'complete when every contribution has come ({", ".join(self.sources)})')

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
        tick = int(round(stamp_to_ns(msg.header.stamp) / self.period_ns))
        latest = self.latest[topic]
        problem = self.contribution_problem(msg, effort, tick, latest)
        if problem is None and latest is not None and tick == latest[0] and self.params[
                'lockstep']:
            return      # the answer to a re-sent tick, already taken
        if problem is not None:
            self.bad_sample(topic, *problem)
            return
        self.monitors[topic].good()
        if self.timing is not None:
            self.timing.mark(TickRecorder.RECEIVE, tick, self.sources.index(topic))
        self.latest[topic] = (tick, effort)
        if self.params['lockstep'] and not self.latch.holding:
            self.try_advance()

    def contribution_problem(self, msg: JointState, effort: np.ndarray, tick: int, latest):
        """
        Return (why a contribution is unacceptable, whether it means hold at once), or None.

        A torque that is not finite or a stale stamp (backwards, or older than
        contribution_timeout_ticks) means hold at once, as at a robot's drive; wrong names,
        a wrong size or a stamp ahead of the simulator count towards max_bad_samples.
        """
        if list(msg.name) != list(JOINT_NAMES):
            return f'name = {list(msg.name)}: expected {list(JOINT_NAMES)}', False
        if effort.shape != (6,):
            return f'effort has {effort.size} values: expected 6', False
        if not np.isfinite(effort).all():
            return f'effort = {effort.tolist()}: not finite', True
        if latest is not None and tick == latest[0]:
            return None     # a repeat of the accepted tick
        if latest is not None and tick < latest[0]:
            return (f'stamp of tick {tick} goes backwards (last accepted tick {latest[0]})',
                    True)
        if tick > self.tick:
            return f'stamp of tick {tick} is ahead of the simulator (tick {self.tick})', False
        age = self.params['contribution_timeout_ticks']
        if tick < self.tick - age:
            return (f'stamp of tick {tick} is stale: more than {age} ticks before {self.tick}',
                    True)
        return None

    def bad_sample(self, topic: str, problem: str, hold_now: bool = False) -> None:
        monitor = self.monitors[topic]
        too_many = monitor.bad(problem)
        self.get_logger().warning(f'{topic}: bad contribution dropped ({monitor.total} so '
                                  f'far): {problem}', throttle_duration_sec=1.0)
        if not self.latch.holding:
            self.status.report(Status.WARN, f'{topic}: bad contribution dropped '
                               f'({monitor.total} so far): {problem}', tick=self.tick)
        if hold_now:
            self.hold(f'{topic}: {problem}')
        elif too_many:
            self.hold(monitor.describe())

    # ------------------------------------------------------------------ safety
    def hold(self, reason: str) -> None:
        """Latch the safe hold with its reason; see the module docstring."""
        if not self.latch.trip(reason):
            return
        self.get_logger().error(f'safe hold at tick {self.tick}: {reason}')
        self.status.report(Status.ERROR, f'hold: {reason}', tick=self.tick)
        self.publish_safety()
        if self.params['lockstep'] and self.hold_timer is None:
            # Nothing to wait for in the hold: step at the servo rate of the wall clock.
            self.hold_timer = self.create_timer(self.period_ns * 1e-9,
                                                guarded(self, self.status, self.hold_tick))

    def hold_tick(self) -> None:
        if self.latch.holding:
            self.advance(None)

    def on_hold_request(self, msg: DiagnosticStatus) -> None:
        self.last_request = (self.tick, f'{msg.name}: {msg.message}')
        self.hold(f'{msg.name}: {msg.message}')

    def reset_problem(self):
        """Return why the hold cannot be left now, or None."""
        age = self.params['contribution_timeout_ticks']
        if self.last_request is not None and self.last_request[0] >= self.tick - age:
            return (f'hold requested at tick {self.last_request[0]} (within {age} ticks): '
                    f'{self.last_request[1]}')
        q, qd = self.sim.joint_state()
        outward = self.outward_at_limit(q, qd)
        if outward is not None:
            return outward
        if np.abs(qd).max() > RESET_MAX_SPEED:
            return (f'joint speeds up to {np.abs(qd).max():.3f} rad/s (limit '
                    f'{RESET_MAX_SPEED} rad/s): the hold has not stopped the arm yet')
        for topic, latest in self.latest.items():
            monitor = self.monitors[topic]
            if latest is None or latest[0] < self.tick - age:
                last = 'none' if latest is None else f'tick {latest[0]}'
                return (f'{topic}: no contribution within {age} ticks of tick {self.tick} '
                        f'(last: {last})')
            if monitor.consecutive > 0:
                return monitor.describe()
        return None

    def on_reset(self, request, response):
        if not self.latch.holding:
            response.success, response.message = True, 'not holding'
            return response
        problem = self.reset_problem()
        if problem is not None:
            response.success = False
            response.message = f'reset refused, still holding ({self.latch.reason}): {problem}'
            self.get_logger().warning(response.message)
            return response
        reason = self.latch.reason
        self.latch.reset()
        self.saturated_run = 0
        if self.hold_timer is not None:
            self.destroy_timer(self.hold_timer)
            self.hold_timer = None
        self.last_progress = time.monotonic()
        response.success = True
        response.message = f'hold left at tick {self.tick} (it was: {reason})'
        self.get_logger().info(response.message)
        self.status.report(Status.OK, 'running', tick=self.tick)
        self.publish_safety()
        if self.params['lockstep']:
            self.publish_state()    # the servos answer this tick; then lockstep goes on
            self.try_advance()      # ... or have answered it already, during the hold
        return response

    def publish_safety(self) -> None:
        holding = self.latch.holding
        values = {'state': 'hold' if holding else 'running', 'tick': self.tick,
                  'holds': self.latch.count, **self.counts}
        values.update({f'bad_samples {t}': m.total for t, m in self.monitors.items()})
        self.pub_safety.publish(DiagnosticStatus(
            level=DiagnosticStatus.ERROR if holding else DiagnosticStatus.OK,
            name=self.get_name(), message=self.latch.reason if holding else 'running',
            hardware_id='puma560',
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))

    def outward_at_limit(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """
        Name a joint that the hold could not stop before its limit margin, or None.

        A joint moving outward (faster than 0.05 rad/s) whose stopping point under the hold,
        q + qd T_d, lies inside joint_limit_margin_rad of its limit (or beyond it).
        """
        margin = self.params['joint_limit_margin_rad']
        lower, upper = self.sim.joint_lower + margin, self.sim.joint_upper - margin
        stop = q + qd * self.params['hold_time_constant_s']
        outward = ((stop < lower) & (qd < -0.05)) | ((stop > upper) & (qd > 0.05))
        if not outward.any():
            return None
        i = int(np.argmax(outward))
        limit = self.sim.joint_lower[i] if stop[i] < lower[i] else self.sim.joint_upper[i]
        return (f'{JOINT_NAMES[i]} = {q[i]:.4f} rad moving outward at {qd[i]:.3f} rad/s '
                f'(the hold stops it near {stop[i]:.4f} rad): within {margin} rad of its limit '
                f'{limit:.4f} rad')

    def check_joint_limits(self, q: np.ndarray, qd: np.ndarray) -> None:
        outward = self.outward_at_limit(q, qd)
        if outward is not None:
            self.hold(outward)

    def on_shutdown(self) -> None:
        """Ctrl-C: the last command is the hold; say so before the process exits."""
        self.hold('shutting down')
        time.sleep(0.1)     # let the reliable state message leave before the process ends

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

    def advance(self, tau: Optional[np.ndarray]) -> None:
        """Step one tick with the commanded torque tau, or the hold (tau None or holding)."""
        if self.timing is not None:
            missing = sum(1 << i for i, v in enumerate(self.latest.values())
                          if v is None or v[0] != self.tick)
            self.timing.mark(TickRecorder.STEP, self.tick, missing)
        if tau is not None and not self.latch.holding:
            previous = self.guard.last.copy()
            try:
                applied = self.guard.limit(tau)
            except ValueError as err:
                self.hold(f'commanded torque rejected: {err}')
            else:
                self.watch_saturation()
            if self.latch.holding:
                self.guard.last = previous   # this tick's torque is the hold's, limited once
        if tau is None or self.latch.holding:
            q, qd = self.sim.joint_state()
            applied = self.guard.limit(self.holder.torque(q, qd))
        if self.guard.rate_limited.any():
            self.counts['rate_limited_ticks'] += 1
        self.applied = self.sim.step(applied)
        if not self.ready.done and all(v is not None for v in self.latest.values()):
            mode = 'lockstep' if self.params['lockstep'] else 'real time'
            self.ready(f'graph complete: tick {self.tick} had every contribution '
                       f'({", ".join(self.sources)}); ticking ({mode}, '
                       f'{self.params["servo_rate_hz"]:g} Hz)')
        self.tick += 1
        self.last_progress = time.monotonic()
        if self.fault:
            self.fault = False
            self.status.report(Status.OK, 'running', tick=self.tick)
        self.publish_state()
        self.check_joint_limits(*self.sim.joint_state())

    def watch_saturation(self) -> None:
        if not self.guard.clipped.any():
            self.saturated_run = 0
            return
        self.counts['saturated_ticks'] += 1
        self.saturated_run += 1
        if self.saturated_run == 1:
            joints = [JOINT_NAMES[i] for i in np.flatnonzero(self.guard.clipped)]
            self.status.report(Status.WARN, f'commanded torque saturated at {joints}',
                               tick=self.tick)
        if self.saturated_run * self.period_ns * 1e-9 >= self.params['saturation_hold_s'] - 1e-12:
            joints = [JOINT_NAMES[i] for i in np.flatnonzero(self.guard.clipped)]
            self.hold(f'commanded torque saturated for {self.saturated_run} ticks in a row '
                      f'(joints {joints} at their peak torques)')

    def watchdog(self) -> None:
        now = time.monotonic()
        if self.tick == 0:
            # Start-up: the other nodes may still be loading; say what we wait for.
            if now - self.last_progress > 1.0:
                missing = [s for s, v in self.latest.items() if v is None]
                self.status.report(Status.WARN, f'waiting for first contributions: {missing}')
                self.get_logger().info(f'tick 0: waiting for the first contributions from '
                                       f'{missing}', throttle_duration_sec=5.0)
                self.last_progress = now
        elif (now - self.last_progress > self.params['lockstep_timeout_s']
              and not self.latch.holding):
            missing = [s for s, v in self.latest.items() if v is None or v[0] != self.tick]
            self.hold(f'lockstep: no contribution from {missing} for tick {self.tick} within '
                      f'{now - self.last_progress:.1f} s')
        if now - self.last_sent > self.params['resend_period_s'] and not self.latch.holding:
            self.publish_state()

    def realtime_tick(self) -> None:
        tau = np.zeros(6)
        age = self.params['contribution_timeout_ticks']
        for topic, v in self.latest.items():
            if v is None:
                if self.tick > 0:
                    self.hold(f'{topic}: no contribution yet at tick {self.tick}')
                continue
            if v[0] < self.tick - age:
                self.hold(f'{topic}: no contribution for {self.tick - v[0]} ticks (limit '
                          f'{age})')
            tau = tau + v[1]
        self.advance(tau)


def main(args=None):
    run_node(PumaSimNode, args)


if __name__ == '__main__':
    main()
