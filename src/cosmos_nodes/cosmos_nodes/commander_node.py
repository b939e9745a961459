"""
task_commander: COSMOS's user-level program, from standard ROS messages to task specifications.

The paper's user writes task specifications (section 2: Omega, Omega_tilde, eq. 1-4); this
node writes them from what ROS users send (docs/commander.md):

- ``~/target_pose`` (geometry_msgs/PoseStamped): move the contact frame to the pose in free
  motion (Omega = I), on a straight line within the speed and acceleration limits.
- ``~/target_wrench`` (geometry_msgs/WrenchStamped): the desired contact wrench F_d (eq.
  22); force control along the force, free motion across it (commands.wrench_selection).
  Away from contact the tip approaches along the force (eq. 18) for approach_travel_m at
  most; in contact the wrench applies at once (eq. 17, 22). A zero wrench: free motion.
- ``~/path`` (nav_msgs/Path): follow the poses (cosmos_control.path) keeping the wrench in
  force; pose stamps all zero: at speed_mps, else each pose's time from the first.

Frames: base_link or a frame of the robot's model (commands.frame_pose). Refused on
``~/command_status`` with the field, the value and the limit, the motion in progress going
on: an unknown frame, a value not finite, a wrench beyond max_force_n or max_moment_nm, a
pose out of reach, a path beyond the speed or acceleration limits, a command while one is
planned or in progress. A message larger than its limit is refused unread
(cosmos_nodes.bounds), a Path while busy unread too; then the message's checks and the
busy check; only then is the motion planned, in a thread of its own
(cosmos_nodes.background: the updates stream on meanwhile). A command is accepted once
the dynamics node has accepted its first specification.

Streaming: at every /dynamics/coefficients update (100 Hz; the graph's clock) the node
publishes on /task_spec the interpolant's pose, twist and acceleration at that update's
time (TaskSpec.reference_stamp), which the servos move on for extrapolate_s at most;
consecutive segments continue the task in force (cosmos_control.continues_task). After a
gap between updates the motion resumes where the servos held it, from rest. The motion
state machine is cosmos_control.commander_motion's (docs/commander.md); this node decodes
and checks the messages, feeds it plain values and publishes what it decides, and
``~/status`` (state, progress, tracking and force errors, their RMS and largest so far).

Subscribes: ~/target_pose, ~/target_wrench, ~/path, /dynamics/coefficients,
            /dynamics/task_status, /force_sensor/wrench, /safety/state.
Publishes:  /task_spec, ~/status, ~/command_status (diagnostic_msgs/DiagnosticStatus: OK
            accepted, WARN refused; values: command, stamp of the command message).
"""

from __future__ import annotations

from typing import Optional

from cosmos_control import OperationalSpaceModel
from cosmos_control.commander_motion import (CommanderMotion, MotionPlanner, MotionSettings,
                                             Segment, start_pose, TIMED_START_M)
from cosmos_control.commands import (check_wrench_limits, finite_vector, frame_pose,
                                     path_rotations, to_base)
from cosmos_control.path import PathLimits
from cosmos_control.task_specification import rotation_from_quaternion
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.background import Background
from cosmos_nodes.bounds import header_stamp_ns
from cosmos_nodes.conversions import (path_arrays, segment_to_task_spec,
                                      SerializedCoefficients)
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import decimation, stamp_to_ns
from cosmos_nodes.node import CosmosNode, SERIALIZED
# the defaults of speed_mps and blend_radius_m, for the commander's users
from cosmos_nodes.parameter_tables import (BLEND_RADIUS_M, own_specs,  # noqa: F401
                                           SPEED_MPS)
from cosmos_nodes.runtime import run_node
from cosmos_nodes.topics import CONTROL_QOS, STATUS_QOS, TASK_QOS
from cosmos_nodes.wire import read_wrench
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Path
import numpy as np

NAME = 'task_commander'
COEFFICIENTS = '/dynamics/coefficients'
#: The inputs and their types (their size limits: cosmos_nodes.bounds).
INPUTS = {'~/target_pose': PoseStamped, '~/target_wrench': WrenchStamped, '~/path': Path,
          COEFFICIENTS: DynamicCoefficients,
          '/dynamics/task_status': DiagnosticStatus, '/force_sensor/wrench': WrenchStamped}


class TaskCommanderNode(CosmosNode):
    """The task commander (module docstring): messages in, commander_motion's decisions out."""

    def __init__(self, **node_options):
        super().__init__(NAME, own_specs(NAME), **node_options)
        self.kin = OperationalSpaceModel(self.load_model(self.params['urdf_path']),
                                         frame=self.params['contact_frame'])
        # the planning thread's own model (a model's data is not shared between threads)
        self.plan_kin = OperationalSpaceModel(self.load_model(self.params['urdf_path']),
                                              frame=self.params['contact_frame'])
        # planning off the executor's thread: job key (command, stamp, start pose)
        self.planning = Background(self, self.guard(self.on_planned))
        self.core = CommanderMotion()   # the motion, the wrench in force, the reference
        self.coeffs = None              # the latest SerializedCoefficients
        self.wrench = np.zeros(6)       # the latest sensed wrench F_s, N, N m
        self.updates = 0
        # the commander's clock: the coefficients, one update every decimation ticks
        self.declare_input(COEFFICIENTS, DynamicCoefficients, lead=decimation(self.params) + 1,
                           trigger=True)
        self.pub_spec = self.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
        self.pub_status = self.create_publisher(DiagnosticStatus, '~/status', STATUS_QOS)
        self.pub_decision = self.create_publisher(DiagnosticStatus, '~/command_status',
                                                  STATUS_QOS)
        self.watch_safety()
        for topic, msg_type in INPUTS.items():      # raw, every one: read_bounded
            self.bound_input(topic, msg_type)
        self.create_subscription(PoseStamped, '~/target_pose', self.guard(self.on_pose),
                                 STATUS_QOS, raw=True)
        self.create_subscription(WrenchStamped, '~/target_wrench', self.guard(self.on_wrench),
                                 STATUS_QOS, raw=True)
        self.create_subscription(Path, '~/path', self.guard(self.on_path), STATUS_QOS, raw=True)
        self.create_subscription(DynamicCoefficients, COEFFICIENTS,
                                 self.guard(self.on_coefficients), CONTROL_QOS, raw=True)
        self.create_subscription(DiagnosticStatus, '/dynamics/task_status',
                                 self.guard(self.on_task_status), STATUS_QOS, raw=True)
        self.create_subscription(WrenchStamped, '/force_sensor/wrench',
                                 self.guard(self.on_sensed_wrench), CONTROL_QOS, raw=True)
        self.status.report(Status.OK, 'waiting for coefficients')

    def on_callback_error(self, err: Exception) -> None:
        """End the motion on an exception in a callback (the graph holds its last segment)."""
        self.get_logger().error(f'exception in a callback: {err!r}')
        self.stop(f'stopped by an exception in a callback: {err!r}')
        self.planning.forget()
        self.core.planning = None

    # ------------------------------------------------------------------ inputs
    def on_sensed_wrench(self, msg) -> None:
        if self.refused_by_size('/force_sensor/wrench', msg):
            return
        try:
            self.wrench = np.array(read_wrench(msg).values, dtype=float)
        except ValueError:
            pass                        # the servos count bad samples; the next one will do

    def on_safety_change(self, holding: bool, reason: str) -> None:
        """End the motion in progress when the simulator holds (the dynamics node refuses)."""
        if holding:
            self.stop(f'ended by the safe hold ({reason})')
            self.core.forget_task()

    def decide(self, command: str, stamp_ns: int, accepted: bool, text: str) -> None:
        """Publish the decision on a command message (~/command_status)."""
        status = DiagnosticStatus(level=DiagnosticStatus.OK if accepted else DiagnosticStatus.WARN,
                                  name=self.get_name(), message=text,
                                  hardware_id=self.robot.name)
        status.values = [KeyValue(key='command', value=command),
                         KeyValue(key='stamp', value=str(stamp_ns))]
        self.pub_decision.publish(status)
        # one call site per severity (rclpy refuses a severity change at a call site)
        if accepted:
            self.get_logger().info(f'{command}: {text}')
        else:
            self.get_logger().error(f'{command}: {text}')

    def refuse_if_unready(self) -> None:
        if self.coeffs is None:
            raise ValueError('no /dynamics/coefficients yet: is the graph up?')
        if self.holding:
            raise ValueError('the safe hold is latched; call /safety/reset first')

    def command(self, name: str, msg, build) -> None:
        """
        Check a command, then plan it in a thread of its own (on_planned starts it).

        Refused at once, all left as it was: unready, a bad message (``build``'s checks:
        frames, finiteness, ranges; it returns the planning to do), busy (check_idle).
        """
        stamp = stamp_to_ns(msg.header.stamp)
        busy = self.core.motion is not None or self.core.planning is not None
        try:
            self.refuse_if_unready()
            work = build(msg)
            self.core.check_idle()
        except ValueError as err:
            return self.decide(name, stamp, False, f'refused: {err}; the motion in progress '
                               'goes on' if busy else f'refused: {err}')
        if stamp_to_ns(self.coeffs.reference_stamp) == 0:
            self.core.forget_task()     # a specification from elsewhere is in force
        start = self.start()
        self.core.planning = name
        self.planning.start((name, stamp, start), work, self.planner(), start, self.core.force)

    def on_planned(self) -> None:
        """Start the command just planned, or refuse it (the executor's thread)."""
        job = self.planning.take()
        if job is None:
            return
        self.core.planning = None
        (name, stamp, start), result = job.key, job.result
        try:
            if isinstance(result, Exception):
                raise result            # not a ValueError: on_callback_error
            self.refuse_if_unready()
            moved = float(np.linalg.norm(self.start()[0] - start[0]))
            if moved > TIMED_START_M:
                raise ValueError(f'the start moved {moved:.4g} m while the command was '
                                 f'planned (limit {TIMED_START_M:g} m): send it again')
        except ValueError as err:
            return self.decide(name, stamp, False, f'refused: {err}')
        self.core.accept(name, result, stamp, stamp_to_ns(self.get_clock().now().to_msg()))

    def read_command(self, name: str, data, msg_type):
        """Return the command message of ``data``; None: refused by its size, unread."""
        return self.read_bounded(f'~/{name}', data, msg_type, lambda problem, raw: self.decide(
            name, header_stamp_ns(raw), False, f'refused: {problem}'))

    def on_pose(self, data) -> None:
        msg = self.read_command('target_pose', data, PoseStamped)
        if msg is not None:
            self.command('target_pose', msg, self.build_pose)

    def on_wrench(self, data) -> None:
        msg = self.read_command('target_wrench', data, WrenchStamped)
        if msg is not None:
            self.command('target_wrench', msg, self.build_wrench)

    def on_path(self, data) -> None:
        """Take a Path: its size, then busy unread (10000 poses read: 0.2-1 s), then the rest."""
        if isinstance(data, SERIALIZED) and self.oversize('~/path', data) is None:
            try:
                self.core.check_idle()
            except ValueError as err:
                return self.decide('path', header_stamp_ns(data), False,
                                   f'refused: {err}; the motion in progress goes on')
        msg = self.read_command('path', data, Path)
        if msg is not None:
            self.command('path', msg, self.build_path)

    # ------------------------------------------------------------------ commands
    def q(self) -> np.ndarray:
        return np.asarray(self.coeffs.q, dtype=float)

    def start(self):
        """Return where a new motion starts (commander_motion.start_pose), R0."""
        c = self.coeffs
        held = (c.position_d, c.rotation_d)
        return start_pose(self.core.reference, held, bool(np.any(np.asarray(c.twist_d))),
                          self.kin.contact_pose(self.q()))

    def planner(self) -> MotionPlanner:
        """Return the planner of the parameters' limits at the current configuration."""
        p = self.params
        limits = PathLimits(p['max_speed_mps'], p['max_accel_mps2'], p['max_angular_speed_rps'])
        return MotionPlanner(self.plan_kin, self.q().copy(), limits, p['speed_mps'],
                             p['blend_radius_m'])

    def pose_in_base(self, field: str, frame: str, pose, frame_field: str):
        """Return (p, R) in R0 of a geometry_msgs/Pose given in ``frame`` (``frame_field``)."""
        p = finite_vector(f'{field}.position', (pose.position.x, pose.position.y,
                                                pose.position.z), 3)
        o = pose.orientation
        R = rotation_from_quaternion((o.x, o.y, o.z, o.w), f'{field}.orientation')
        return to_base(frame_pose(self.kin, self.q(), frame, frame_field), p, R)

    def build_pose(self, msg: PoseStamped):
        target = self.pose_in_base('pose', msg.header.frame_id, msg.pose, 'header.frame_id')
        return lambda planner, start, force: planner.pose(start, target)

    def build_wrench(self, msg: WrenchStamped):
        w = msg.wrench
        f = finite_vector('wrench.force', (w.force.x, w.force.y, w.force.z), 3)
        m = finite_vector('wrench.torque', (w.torque.x, w.torque.y, w.torque.z), 3)
        check_wrench_limits(f, m, self.params['max_force_n'], self.params['max_moment_nm'])
        _, R_F = frame_pose(self.kin, self.q(), msg.header.frame_id, 'header.frame_id')
        sensed, threshold = self.wrench.copy(), self.params['contact_threshold_n']
        return lambda planner, start, force: planner.wrench(R_F @ f, R_F @ m, start, sensed,
                                                            threshold)

    def build_path(self, msg: Path):
        """Check every pose at once (commands.path_rotations); return the planning."""
        if not msg.poses:
            raise ValueError('path.poses: empty (at least one pose)')
        positions, quaternions, stamps = path_arrays(msg)
        rotations = path_rotations(positions, quaternions)
        p_F, R_F = frame_pose(self.kin, self.q(), msg.header.frame_id, 'path.header.frame_id')

        def plan(planner, start, force):
            # into R0 (commands.to_base for every pose), then planned
            return planner.path(list(p_F + positions @ R_F.T), list(R_F @ rotations), stamps,
                                start, force)
        return plan

    # ------------------------------------------------------------------ streaming
    def on_coefficients(self, data) -> None:
        if self.refused_by_size(COEFFICIENTS, data):
            return
        msg = SerializedCoefficients(data) if isinstance(data, (bytes, bytearray)) else data
        if np.asarray(msg.q).size != self.kin.n or self.flooded(COEFFICIENTS):
            return                      # another arm's dynamics node, or beyond the budget
        problem = self.take_stamp(COEFFICIENTS, msg.header.stamp)
        if problem is not None:         # the stamp rules (cosmos_nodes.inputs): not taken
            return self.warn_throttled(COEFFICIENTS, problem)
        self.coeffs = msg
        self.updates += 1
        if not self.ready.done:
            self.ready('first coefficients received')
        if self.core.motion is None or self.holding:
            if self.updates % 10 == 0:
                self.publish_status(self.core.status(None, None))
            return
        p_tip, _ = self.kin.contact_pose(self.q())
        period = decimation(self.params) * self.period_ns * 1e-9    # the updates' spacing, s
        step = self.core.update(stamp_to_ns(msg.header.stamp), self.wrench, p_tip,
                                MotionSettings.of(self.params, period))
        self.send(step.segment)
        self.publish_status(step.status)

    def send(self, segment: Segment) -> None:
        """Publish one segment, stamped now, for the update it moves on from (R0, SI)."""
        spec = segment_to_task_spec(segment, self.get_clock().now().to_msg(),
                                    self.coeffs.header.stamp)
        self.core.sent(stamp_to_ns(spec.header.stamp))
        self.pub_spec.publish(spec)

    def stop(self, result: str) -> None:
        """End the motion in progress where it is (CommanderMotion.stop), saying why."""
        self.ended(self.core.stop(result))

    def ended(self, values: Optional[dict]) -> None:
        """Log how a stopped motion ended and publish its status (None: none was stopped)."""
        if values is not None:
            self.get_logger().error(self.core.last_result)
            self.publish_status(values)

    def on_task_status(self, data) -> None:
        """Take the dynamics node's decisions: the first segment's decides the command."""
        msg = self.read_bounded('/dynamics/task_status', data, DiagnosticStatus)
        if msg is None:
            return
        stamp = next((int(kv.value) for kv in msg.values if kv.key == 'stamp'), None)
        decision, stopped = self.core.on_task_status(stamp, msg.level == DiagnosticStatus.OK,
                                                     msg.message)
        if decision is not None:
            self.decide(*decision)
        self.ended(stopped)

    # ------------------------------------------------------------------ status
    def publish_status(self, values: dict) -> None:
        """Publish ~/status (module docstring; values: CommanderMotion.status)."""
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=self.get_name(),
                                  message=values['state'], hardware_id=self.robot.name)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        self.pub_status.publish(status)


def main(args=None):
    run_node(TaskCommanderNode, args)


if __name__ == '__main__':
    main()
