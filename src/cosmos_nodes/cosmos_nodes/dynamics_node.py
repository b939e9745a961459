"""
dynamics: the COSMOS high-level processor (paper section 5, Fig. 3).

At dynamics_rate_hz (COSMOS: 100 Hz; every servo_rate_hz / dynamics_rate_hz control ticks)
it computes the configuration-dependent coefficients J0, Lambda0, B_tilde, C_tilde, g and the
contact-frame pose for the latest joint state (eq. 10, 11, 12, 14) and decodes the current
task specification into Omega and Omega_tilde (eq. 3, 4: 'run time program decoding').
For a redundant arm (n > 6) it adds the dynamically consistent null-space projector
N^T = I - J0^T Jbar^T and M(q) (Khatib 1987; cosmos_control.nullspace), configuration-
dependent coefficients like eq. 11's, for the posture servo.
In lockstep the servos use the coefficients of tick k from tick k + 1 on
(lockstep.coefficients_due), so this node works beside a tick's chain, not in it; it reads
/joint_states keeping two samples (topics.DYNAMICS_JOINT_QOS), since tick k + 1 may then
arrive before it has taken tick k.

Task specifications are checked as a whole (cosmos_control.validate_task: numbers, frames,
flags, modes, gains, and the limits max_force_n, max_moment_nm, max_speed_mps,
max_angular_speed_rps, the first target reachable within the joint limits and not too far
for the speed limits) against the latest joint state before any part takes effect; every
decision is published on /dynamics/task_status (accepted or rejected, with the reason naming
field, value and limit) and a rejected one leaves the previous specification in force.
A streamed specification (TaskSpec.reference_stamp: a commander's moving reference) must be
stamped within max_reference_age_s of the latest joint state; one that changes only the
motion reference of the task in force continues it (cosmos_control.continues_task): the
coefficients keep its phase_revision, so the servos go on with their contact phase; its
reference must not move from the one in force faster than max_speed_mps and
max_angular_speed_rps (high_level.reference_jump_problem: a commander that jumped ahead).

The gains travel with the coefficients (cosmos_control.resolve_gains), the integral rates of
contact (ki_position, ki_orientation, k_if, k_im; not in the paper, docs/beyond_paper.md)
among them; a rate the sampled loops cannot hold is refused as a parameter or in a task. The
model carries the tool of tool_mass_kg / tool_cog_m (read-only), so g(q) and Lambda0
include it.

Safety (docs/safety.md): while the simulator holds (/safety/state) the task in force is a
free-motion hold of the current pose, renewed every update, and user specifications are
refused; after /safety/reset that hold stays in force until a new specification arrives, so
nothing resumes motion by itself. Near a singularity (Lambda0's inverse clamped, eq. 12) the
status says so. Bad joint states (JointStateCheck; stamps going backwards or more than a
high-level period ahead of this node's clock, cosmos_nodes.inputs) are dropped and counted,
floods cut to their budget; max_bad_samples in a row or an exception in a callback request
the hold. The inputs are re-armed when the hold starts and ends.

Subscribes: /joint_states (sensor_msgs/JointState), /task_spec (cosmos_interfaces/TaskSpec),
            /safety/state (diagnostic_msgs/DiagnosticStatus).
Publishes:  /dynamics/coefficients (cosmos_interfaces/DynamicCoefficients: the coefficients,
            the decoded task and the gains in force, what a servo uses),
            /dynamics/task (cosmos_interfaces/TaskSpec, latched: the specification in force,
            on every change),
            /dynamics/task_status (diagnostic_msgs/DiagnosticStatus: OK accepted / WARN
            rejected; values: revision, stamp of the specification; a specification sent
            again with the same non-zero stamp gets the same decision again and is not
            re-applied), /diagnostics.
"""

from __future__ import annotations

from typing import Optional

from cosmos_control import check_sampled_gains, design_omega_n, OperationalSpaceModel
from cosmos_control.high_level import (Decisions, describe_gains, reference_age_problem,
                                       reference_jump_problem, SingularityWatch, task_limits,
                                       TaskInForce, update_due)
from cosmos_control.nullspace import projector_of
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.bounds import clip_text, header_stamp_ns
from cosmos_nodes.conversions import coefficients_to_msg, decode_task, hold_task_msg
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import decimation, stamp_to_ns, tick_of, TickAnswers
from cosmos_nodes.node import CosmosNode
from cosmos_nodes.parameter_tables import own_specs
from cosmos_nodes.parameters import check_rates, ParameterError
from cosmos_nodes.runtime import run_node
from cosmos_nodes.timing import TickRecorder
from cosmos_nodes.topics import (CONTROL_QOS, DYNAMICS_JOINT_QOS, STATUS_QOS, TASK_QOS,
                                 TASK_READER_QOS)
from cosmos_nodes.wire import read_joint_state
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
import numpy as np
from sensor_msgs.msg import JointState


def check_gains(values) -> None:
    """Shared rates; gains and a force design the sampled servo can run (eq. 9, 21)."""
    check_rates(values)
    period = 1.0 / values['servo_rate_hz']
    try:
        check_sampled_gains(values, period, 'parameter')
        design_omega_n(values['force_rise_time_s'], values['force_damping_ratio'], period,
                       field="parameter 'force_rise_time_s'")
    except ValueError as err:
        raise ParameterError(str(err)) from None


class DynamicsNode(CosmosNode):
    """High-level processor: dynamic coefficients and task decoding."""

    def __init__(self, **node_options):
        super().__init__('dynamics', own_specs('dynamics'), on_change=self._on_params,
                         cross_check=check_gains, **node_options)
        self.osm = OperationalSpaceModel(self.load_model(self.params['urdf_path']),
                                         frame=self.params['contact_frame'])
        self._on_params({})

        # The task in force, its revisions and the per-update rules: cosmos_control.high_level
        self.in_force = TaskInForce()
        self.task_msg = None          # its TaskSpec (validated)
        self.reference_stamp = None   # its TaskSpec.reference_stamp (None: not streamed)
        self.update_msg = None        # the joint state of the latest update
        self.decided = Decisions()    # stamp -> its decision (DiagnosticStatus), for repeats
        self.last_tick = None         # tick of the latest coefficients
        self.ticks = TickAnswers()    # the answer to a re-sent tick: the latest coefficients
        self.out_msg = DynamicCoefficients()
        self.joint_msg = None
        self.singularity = SingularityWatch()
        self.monitor = self.monitor_of('/joint_states')
        # Off the tick's critical path, this node may be a high-level period behind the
        # simulator (lockstep.coefficients_due): the joint states may be that far ahead.
        self.declare_input('/joint_states', JointState, lead=self.decimation + 1)
        self.bound_input('/task_spec', TaskSpec)
        self.pub = self.create_publisher(DynamicCoefficients, '/dynamics/coefficients',
                                         CONTROL_QOS)
        self.pub_task = self.create_publisher(TaskSpec, '/dynamics/task', TASK_QOS)
        self.pub_task_status = self.create_publisher(DiagnosticStatus, '/dynamics/task_status',
                                                     STATUS_QOS)
        self.watch_safety()
        self.create_subscription(JointState, '/joint_states', self.guard(self.on_joint_state),
                                 DYNAMICS_JOINT_QOS, raw=True)
        self.create_subscription(TaskSpec, '/task_spec', self.guard(self.on_task_spec),
                                 TASK_READER_QOS, raw=True)
        self.status.report(Status.OK, 'waiting for joint states')
        self.get_logger().info(
            f'dynamics: coefficients every {self.decimation} control ticks '
            f'({self.params["dynamics_rate_hz"]} Hz at {self.params["servo_rate_hz"]} Hz)')

    def _on_params(self, changed) -> None:
        self.decimation = decimation(self.params)
        if '/joint_states' in self.inputs:
            self.inputs['/joint_states'].stamps.lead = self.decimation + 1

    def on_safety_change(self, holding: bool, reason: str) -> None:
        """Make the task in force a hold of the current pose (from the next update on)."""
        if holding:
            # also for a hold not seen until it had ended (SafetyFollower): the task it
            # stopped does not come back with the reset
            self.in_force.hold_pending = True
            self.get_logger().warning(f'the simulator holds ({reason}): the task in force is '
                                      'a hold of the current pose')
        elif self.in_force.hold_pending and self.update_msg is not None:
            # a hold that ended unseen: the servos take none of the coefficients sent
            # since it began (they predate it), so the latest update is sent again at once
            self.update(self.update_msg, tick_of(self.update_msg.header.stamp, self.period_ns))

    def task_decision(self, msg: TaskSpec, accepted: bool, text: str, keep: bool = True,
                      stamp: Optional[int] = None) -> None:
        """Publish a decision on /dynamics/task_status; ``keep``: for its repeats."""
        status = DiagnosticStatus(
            level=DiagnosticStatus.OK if accepted else DiagnosticStatus.WARN,
            name=self.get_name(), message=clip_text(text, self.params['max_text_bytes']),
            hardware_id=self.robot.name)
        stamp = stamp_to_ns(msg.header.stamp) if stamp is None else stamp
        status.values = [KeyValue(key='revision', value=str(self.in_force.revision)),
                         KeyValue(key='stamp', value=str(stamp))]
        self.pub_task_status.publish(status)
        if keep:
            self.decided.keep(stamp, status)

    def refuse_unread(self, problem: str, data) -> None:
        """Refuse a specification unread (its size, or unreadable): decided, not kept."""
        self.report_limited(lambda: f'task specification rejected: {problem}')
        self.task_decision(None, False, f'task specification rejected: {problem}; the '
                           'previous one stays in force', False, header_stamp_ns(data))

    def on_task_spec(self, data) -> None:
        msg = self.read_bounded('/task_spec', data, TaskSpec, self.refuse_unread)
        if msg is None:
            return
        # A publisher that saw no decision sends the same specification again (same stamp):
        # it is decided once; a repeat gets the same decision again, nothing is re-applied.
        repeat = self.decided.get(stamp_to_ns(msg.header.stamp))
        if repeat is not None:
            return self.pub_task_status.publish(repeat)
        if self.holding:
            return self.reject(msg, 'the safe hold is latched; call /safety/reset first')
        limits = task_limits(self.params, self.period_ns * 1e-9)
        q = None
        if self.joint_msg is not None:
            q = np.asarray(self.joint_msg.position, dtype=float)
        try:
            task = decode_task(msg, limits, self.osm if q is not None else None, q)
        except ValueError as err:
            return self.reject(msg, str(err))
        problem = self.reference_problem(msg, task, limits)
        if problem is not None:
            return self.reject(msg, problem)
        self.accept(msg, task)

    def reference_problem(self, msg: TaskSpec, task, limits):
        """Return why a streamed reference is unusable (too far from now, a jump), or None."""
        now = None if self.joint_msg is None else stamp_to_ns(self.joint_msg.header.stamp)
        reference = stamp_to_ns(msg.reference_stamp)
        previous = None if self.reference_stamp is None else stamp_to_ns(self.reference_stamp)
        return (reference_age_problem(reference, now, self.params['max_reference_age_s'])
                or reference_jump_problem(self.in_force.task, previous, task, reference,
                                          limits))

    def reject(self, msg: TaskSpec, problem: str) -> None:
        reason = f'task specification rejected: {problem}; the previous one stays in force'
        self.get_logger().error(reason)
        self.status.report(Status.WARN, reason, task_revision=self.in_force.revision)
        self.task_decision(msg, False, reason)

    def accept(self, msg: TaskSpec, task, log: bool = True) -> None:
        """Put ``task`` in force; ``log``: a user's (decided and logged)."""
        streamed = log and stamp_to_ns(msg.reference_stamp) != 0
        continues = self.in_force.put(task, streamed, decided=log)
        revision = self.in_force.revision
        self.task_msg = msg
        self.reference_stamp = msg.reference_stamp if streamed else None
        if log or not self.holding:
            self.pub_task.publish(msg)      # the hold's renewals during a hold are not sent
        text = f'task specification {revision} accepted: {task.mode}'
        if continues:
            # a streamed reference's next segment (continues_task): decided, not logged
            self.task_decision(msg, True, f'{text} (continues {self.in_force.phase_revision})')
        elif log:
            # its gains are logged at its first update (TaskInForce.gains_to_log)
            self.get_logger().info(text)
            self.status.report(Status.OK, f'task specification {revision} accepted',
                               mode=task.mode)
            self.task_decision(msg, True, text)

    def on_joint_state(self, msg) -> None:
        """Take a joint state: serialized bytes (the subscription) or a JointState."""
        topic = '/joint_states'
        if self.flooded(topic):
            return
        problem = self.oversize(topic, msg)
        if problem is not None:
            return self.drop(self.monitor, problem, topic)
        try:
            msg = read_joint_state(msg)
        except ValueError as err:
            return self.drop(self.monitor, f'{topic}: {err}', topic)
        problem = self.joint_state_problem(msg)
        if problem is not None:
            return self.drop(self.monitor, problem, topic)
        self.monitor.good()
        self.joint_msg = msg
        tick = tick_of(msg.header.stamp, self.period_ns)
        due = update_due(tick, self.last_tick, self.decimation, self.params['lockstep'])
        if self.ticks.see(tick):
            # The simulator re-sent a tick nobody answered (it may be a tick between two
            # updates): a subscriber may have missed our coefficients (e.g. it started
            # late), so send the latest again.
            if self.ticks.answer is not None:
                self.pub.publish(self.ticks.answer)
            return
        if not due:
            return
        self.update(msg, tick)

    def update(self, msg, tick: int) -> None:
        """Compute and publish the coefficients of the joint state ``msg`` of ``tick``."""
        self.update_msg = msg
        q = np.asarray(msg.position, dtype=float)    # checked above (joint_state_problem)
        coeffs = self.osm.compute(q)
        in_force = self.in_force
        if in_force.needs_hold(self.holding):
            # Before any user specification, and during the safe hold: free motion holding
            # the pose we find (so that leaving the hold starts from no error).
            hold = hold_task_msg(coeffs.position, coeffs.rotation)
            self.accept(hold, decode_task(hold), log=self.task_msg is None)
            in_force.hold_pending = False
        change = self.singularity.look(coeffs.J0, self.params['singularity_warning'],
                                       coeffs.clamped, self.osm.Lambda0_bound)
        if change is not None:      # J0 near a singularity (Lambda0 of eq. 12 grows), or away
            self.status.report(Status.WARN if change[0] else Status.OK, change[1], tick=tick)
        self.last_tick = tick
        Omega, Omega_tilde = in_force.matrices()
        gains = in_force.gains(self.params, coeffs.Lambda0_inv, self.period_ns * 1e-9,
                               self.osm.Lambda0_bound)
        if in_force.take_gains_log():
            self.get_logger().info(f'task specification {in_force.revision}: '
                                   f'{describe_gains(gains)}')
        # One message refilled at every update (the answer kept is always the latest).
        # a redundant arm: the null-space projector of its posture servo (Khatib 1987)
        N_T = projector_of(coeffs) if self.osm.n > 6 else None
        out = coefficients_to_msg(coeffs, in_force.task, Omega, Omega_tilde,
                                  in_force.revision, msg.header.stamp, gains, self.out_msg,
                                  N_T, in_force.phase_revision, self.reference_stamp,
                                  self.safety.count)
        self.ticks.record(tick, out)
        self.pub.publish(out)
        if not self.ready.done:
            self.ready(f'first coefficients published (tick {tick}; every {self.decimation} '
                       'ticks)')
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, tick)


def main(args=None):
    run_node(DynamicsNode, args)


if __name__ == '__main__':
    main()
