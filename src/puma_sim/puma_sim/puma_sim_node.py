"""
puma_sim: the PUMA 560 in PyBullet as a ROS 2 node (the plant of Fig. 3).

Torque-controlled; the arm torque applied over a control tick is the SUM of the latest
contributions on the topics in 'contributions' (position and orientation servo: their sum is
the full command of eq. 17), saturated at the PUMA's peak torques (the URDF's effort limits).
The robot's facts (home pose, load cells, k_s, sensor frames, URDF) are the robot
description's (cosmos_description).

Modes (shared parameter 'lockstep'):
  lockstep  the simulator publishes tick k and advances to k+1 only when every contribution
            stamped t_k has arrived; an unanswered tick is re-sent every resend_period_s and,
            after lockstep_timeout_s of wall time, reported as a fault on /diagnostics and
            in the log (naming the missing contributions) while the simulation stays frozen.
  real time wall-clock paced at servo_rate_hz; the latest contributions are applied. It
            starts once every contribution has answered tick 0 (re-sent until then).

Safety (the drive side): the rule is puma_sim.drive.Drive, whose module docstring says when
the safe hold g(q) - M(q) qd / hold_time_constant_s replaces the commanded torque (a request
on /safety/hold_request, a bad, stale or missing contribution, saturation, a joint near its
limit or too fast), latched until /safety/reset succeeds; every applied torque is finite,
within the joint's peak torque and within torque_rate_limit of the last one. This node is its
glue (puma_sim.assembly builds plant and drive from the parameters, puma_sim.pacing keeps the
wall clock's rules). A contribution topic beyond its flood budget (cosmos_nodes.inputs.
FloodGuard: one sample a tick plus the servo rate in wall time) has its excess dropped and
reported, not counted. In the hold the simulator keeps stepping (in lockstep at the servo
rate of the wall clock: there is no contribution to wait for). A joint inside its limit
margin is first moved out by /safety/recover (at recovery_speed_rps, the others held).

Topics, QoS, services and diagnostics: docs/nodes/puma_sim.md. It publishes, stamped with
the simulated time t_k = k / servo_rate_hz, /joint_states (rad, rad/s, applied N m), the
sensors' raw readings /finger_sensor/raw (the load cells' k_s * deflection, N: the force the
environment exerts on the tip) and /wrist_sensor/raw, the true contact force
/puma_sim/contact (ground truth for metrics, never fed back), /clock, /diagnostics and
/safety/state; it takes the contributions (effort = joint torques, N m),
/puma_sim/external_force (the zero-force experiment's pushes) and /safety/hold_request, and
serves /safety/reset and /safety/recover.
"""

from __future__ import annotations

import time

from cosmos_nodes.bounds import clip_text
from cosmos_nodes.conversions import vector3
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import ns_to_stamp
from cosmos_nodes.node import CosmosNode
from cosmos_nodes.parameters import check_rates, ParameterError
from cosmos_nodes.runtime import run_node
from cosmos_nodes.timing import TickRecorder
from cosmos_nodes.topics import (CONTROL_QOS, HOLD_REQUEST_TOPIC, SAFETY_RECOVER_SERVICE,
                                 SAFETY_RESET_SERVICE, SAFETY_STATE_QOS, SAFETY_STATE_TOPIC,
                                 STATUS_QOS)
from cosmos_nodes.wire import JointStateWriter, WrenchWriter
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
import numpy as np
from puma_sim.assembly import assemble, AssemblyError
from puma_sim.config import ENV_OBJECTS
from puma_sim.pacing import (latch_hold, missing_mask, Pacer, read_contribution,
                             realtime_counts)
# the parameters: their table (default_contributions, parameter_specs: for their users)
from puma_sim.parameters import (default_contributions, node_specs,  # noqa: F401
                                 parameter_specs)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger


class PumaSimNode(CosmosNode):
    """The simulated PUMA 560: lockstep or real-time torque-controlled plant."""

    def __init__(self):
        super().__init__('puma_sim', node_specs, cross_check=check_rates)
        params = self.params
        # Drive-side safety (module docstring): the rule is the Drive's; this node feeds it
        # messages as arrays and ticks and publishes what it decides.
        try:
            self.sim, self.drive = assemble(params, self.robot, self.period_ns * 1e-9)
        except AssemblyError as err:
            raise ParameterError(str(err)) from None
        self.sources = list(params['contributions'])
        self.pacer = Pacer(self.drive, params['resend_period_s'], params['servo_rate_hz'],
                           time.monotonic())
        self.hold_timer = None
        # The tick's messages are written as bytes (cosmos_nodes.wire: rclpy's conversion of
        # a message costs more than the middleware's delivery of it).
        self.js_writer = JointStateWriter(self.robot.arm_joints)

        self.pub_js = self.create_publisher(JointState, '/joint_states', CONTROL_QOS)
        frames, sim = self.robot.sensor_frames, self.sim
        self.readings = [      # publisher, its writer, the plant's reading
            (self.create_publisher(WrenchStamped, topic, CONTROL_QOS), WrenchWriter(frame), get)
            for topic, frame, get in (
                ('/finger_sensor/raw', frames['finger'], sim.load_cell_wrench),
                ('/wrist_sensor/raw', frames['wrist'], sim.wrist_wrench),
                ('/puma_sim/contact', 'base_link', sim.contact_wrench_true))]
        self.pub_clock = self.create_publisher(Clock, '/clock', CONTROL_QOS)
        for topic in self.sources:
            self.declare_input(topic, JointState)   # flood, size (the drive: the stamps)
            self.create_subscription(
                JointState, topic,
                self.guard(lambda msg, t=topic: self.on_contribution(t, msg)),
                CONTROL_QOS, raw=True)
        self.bound_input('/puma_sim/external_force', WrenchStamped)  # raw: size judged first
        self.bound_input(HOLD_REQUEST_TOPIC, DiagnosticStatus)
        self.create_subscription(WrenchStamped, '/puma_sim/external_force',
                                 self.guard(self.on_external_force), 10, raw=True)
        self.pub_safety = self.create_publisher(DiagnosticStatus, SAFETY_STATE_TOPIC,
                                                SAFETY_STATE_QOS)
        self.create_subscription(DiagnosticStatus, HOLD_REQUEST_TOPIC,
                                 self.guard(self.on_hold_request), STATUS_QOS, raw=True)
        self.create_service(Trigger, SAFETY_RESET_SERVICE, self.on_reset)
        self.create_service(Trigger, SAFETY_RECOVER_SERVICE, self.on_recover)
        self.publish_safety()
        if self.params['lockstep']:
            self.create_timer(0.01, self.guard(self.watchdog))
            self.publish_state()
        else:
            self.create_timer(self.period_ns * 1e-9,
                              self.guard(self.realtime_tick))
        self.status.report(Status.OK, 'running', mode='lockstep' if self.params['lockstep']
                           else 'real time')
        scene = [obj for obj in ENV_OBJECTS if self.params[f'{obj}.enabled']]
        self.get_logger().info(
            f'up: publishing tick 0 ({", ".join(scene) or "free space"}); the graph is '
            f'complete when every contribution has come ({", ".join(self.sources)})')

    @property
    def tick(self) -> int:
        """Return the drive's current tick: the one whose torque is being decided."""
        return self.drive.tick

    # ------------------------------------------------------------------ I/O
    def stamp_ns(self) -> int:
        return self.tick * self.period_ns

    def publish_state(self) -> None:
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, self.tick)
        ns = self.stamp_ns()
        q, qd = self.sim.joint_state()
        # Only the readings someone subscribes to (force_sensor takes its selected sensor,
        # observers the contact force and /clock): a publish costs more than the control
        # computation of a tick (scripts/benchmark). A reader that starts later is served
        # from its match on; in lockstep a tick it missed is re-sent.
        for pub, writer, reading in self.readings:
            if pub.get_subscription_count() > 0:
                pub.publish(writer.write(ns, reading()))
        self.pub_js.publish(self.js_writer.write(ns, q.tolist(), qd.tolist(),
                                                 self.sim.applied_torque().tolist()))
        if self.pub_clock.get_subscription_count() > 0:
            clock = Clock()
            ns_to_stamp(ns, clock.clock)
            self.pub_clock.publish(clock)
        self.pacer.sent(time.monotonic())

    def on_contribution(self, topic: str, msg) -> None:
        """Take a servo's contribution: serialized bytes (the subscription) or a JointState."""
        if self.flooded(topic, clock=float(self.tick)):
            return      # beyond the topic's budget (cosmos_nodes.inputs): dropped, reported
        names, effort, tick = read_contribution(msg, self.period_ns, self.tick,
                                                self.oversize(topic, msg))
        was_holding = self.drive.holding
        decision = self.drive.contribution(topic, tick, names, effort)
        if decision.dropped is not None:
            text = (f'{topic}: bad contribution dropped ({decision.dropped_total} so far): '
                    f'{decision.dropped}')
            self.warn_throttled(topic, text)
            if not was_holding:
                self.status.report(Status.WARN, text, tick=self.tick)
            if decision.hold is not None:
                self.on_hold_started(decision.hold)
            return
        if not decision.taken:
            return      # the answer to a re-sent tick, already taken
        if self.timing is not None:
            self.timing.mark(TickRecorder.RECEIVE, tick, self.sources.index(topic))
        if self.params['lockstep'] and not self.drive.holding:
            self.try_advance()

    # ------------------------------------------------------------------ safety
    def on_callback_error(self, err: Exception) -> None:
        """Latch the hold after an exception in a callback (the drive side holds itself)."""
        self.hold(f'exception in a callback: {err!r}')

    def hold(self, reason: str) -> None:
        """Latch the safe hold with its reason (a running recovery ends); module docstring."""
        self.on_latched(*latch_hold(self.drive, reason))

    def on_latched(self, started, ended) -> None:
        """Say what a hold asked for did (puma_sim.pacing.latch_hold)."""
        if started is not None:
            self.on_hold_started(started)
        elif ended is not None:
            self.on_recovery_ended(ended)

    def on_hold_started(self, reason: str) -> None:
        """Say that the drive has latched the hold, and step on without contributions."""
        self.get_logger().error(f'safe hold at tick {self.tick}: {reason}')
        self.status.report(Status.ERROR, f'hold: {reason}', tick=self.tick)
        self.publish_safety()
        if self.params['lockstep'] and self.hold_timer is None:
            # Nothing to wait for in the hold: step at the servo rate of the wall clock.
            self.hold_timer = self.create_timer(self.period_ns * 1e-9,
                                                self.guard(self.hold_tick))

    def hold_tick(self) -> None:
        if self.drive.holding:
            self.advance()

    def on_hold_request(self, data) -> None:
        """Latch the hold on a request; one too large or unreadable holds all the same."""
        unread = []
        msg = self.read_bounded(HOLD_REQUEST_TOPIC, data, DiagnosticStatus,
                                lambda problem, _: unread.append(f'{problem}; held all the same'))
        reason = unread[0] if unread else f'{msg.name}: {msg.message}'
        self.on_latched(*latch_hold(self.drive, reason, request=True))

    def on_recover(self, request, response):
        q, qd = self.sim.joint_state()
        decision = self.drive.recover(q, qd)
        response.success, response.message = decision.success, decision.message
        if not decision.success:
            self.get_logger().warning(response.message)
        elif decision.started:
            self.get_logger().info(response.message)
            self.status.report(Status.ERROR, f'hold: {self.drive.reason}; {response.message}',
                               tick=self.tick)
            self.publish_safety()
        return response

    def on_recovery_ended(self, message: str) -> None:
        """Say how a recovery ended (done: info; stalled, aborted: error), still holding."""
        if self.drive.recovery_state == 'done':
            self.get_logger().info(message)
        else:
            self.get_logger().error(message)
        self.status.report(Status.ERROR, f'hold: {self.drive.reason}; {message}',
                           tick=self.tick)
        self.publish_safety()

    def on_reset(self, request, response):
        q, qd = self.sim.joint_state()
        decision = self.drive.reset(q, qd)
        response.success, response.message = decision.success, decision.message
        if not decision.success:
            self.get_logger().warning(response.message)
            return response
        if not decision.left:
            return response     # not holding
        if self.hold_timer is not None:
            self.destroy_timer(self.hold_timer)
            self.hold_timer = None
        self.pacer.progressed(time.monotonic())
        self.get_logger().info(response.message)
        self.status.report(Status.OK, 'running', tick=self.tick)
        self.publish_safety()
        if self.params['lockstep']:
            self.publish_state()    # the servos answer this tick; then lockstep goes on
            self.try_advance()      # ... or have answered it already, during the hold
        return response

    def publish_safety(self) -> None:
        holding = self.drive.holding
        values = self.drive.safety_values()
        self.pub_safety.publish(DiagnosticStatus(
            level=DiagnosticStatus.ERROR if holding else DiagnosticStatus.OK,
            name=self.get_name(), message=clip_text(self.drive.reason, self.params[
                'max_text_bytes']) if holding else 'running',
            hardware_id=self.robot.name,
            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()]))

    def on_shutdown(self) -> None:
        """Ctrl-C: the last command is the hold; say so before the process exits."""
        self.hold('shutting down')
        time.sleep(0.1)     # let the reliable state message leave before the process ends

    def on_external_force(self, data) -> None:
        msg = self.read_bounded('/puma_sim/external_force', data, WrenchStamped)
        if msg is None:
            return
        force = vector3(msg.wrench.force)
        if not np.all(np.isfinite(force)):
            self.get_logger().error(f'external_force = {force.tolist()}: not finite, ignored')
            return
        self.sim.set_external_force(force)

    # ------------------------------------------------------------------ stepping
    def try_advance(self) -> None:
        if self.drive.complete():
            self.advance()

    def advance(self) -> None:
        """Step one tick with the torque the drive decides (the command, or the hold)."""
        if self.timing is not None:
            self.timing.mark(TickRecorder.STEP, self.tick, missing_mask(self.drive))
        q, qd = self.sim.joint_state()
        decision = self.drive.command(q, qd)
        for warning in decision.warnings:
            self.status.report(Status.WARN, warning, tick=self.tick)
        if decision.hold is not None:
            self.on_hold_started(decision.hold)
        if decision.recovery is not None:
            self.on_recovery_ended(decision.recovery)
        self.sim.step(decision.torque)
        if not self.ready.done and not self.drive.unheard():
            mode = 'lockstep' if self.params['lockstep'] else 'real time'
            self.ready(f'graph complete: tick {self.tick} had every contribution '
                       f'({", ".join(self.sources)}); ticking ({mode}, '
                       f'{self.params["servo_rate_hz"]:g} Hz)')
        outward = self.drive.stepped(*self.sim.joint_state())
        self.pacer.progressed(time.monotonic())
        self.publish_state()
        if outward is not None:
            self.on_hold_started(outward)

    def watchdog(self) -> None:
        watch = self.pacer.watchdog(time.monotonic())
        if watch.waiting is not None:
            # Start-up: the other nodes may still be loading; say what we wait for.
            self.status.report(Status.WARN, f'waiting for first contributions: {watch.waiting}')
            self.get_logger().info(f'tick 0: waiting for the first contributions from '
                                   f'{watch.waiting}', throttle_duration_sec=5.0)
        if watch.stalled is not None:
            self.on_hold_started(watch.stalled)
        if watch.resend:
            self.publish_state()

    def realtime_tick(self) -> None:
        """Step one tick of the wall clock; at start-up, wait at tick 0 for the graph."""
        if self.pacer.realtime_waits():
            # Real time begins once every contribution has answered tick 0 (the servos may
            # still be loading); until then tick 0 is re-sent, as lockstep does.
            self.watchdog()
            return
        self.advance()
        if self.pacer.counts_due():
            # Once a simulated second: how many ticks lost a period (puma_sim.drive.Drive).
            self.status.report(self.status.level, self.status.message,
                               **realtime_counts(self.drive))


def main(args=None):
    run_node(PumaSimNode, args)


if __name__ == '__main__':
    main()
