"""
task_commander: COSMOS's user-level program, from standard ROS messages to task specifications.

The paper's user writes task specifications (section 2: Omega, Omega_tilde, eq. 1-4); this
node writes them from what ROS users send (docs/commander.md):

- ``~/target_pose`` (geometry_msgs/PoseStamped): move the contact frame to the pose, in free
  motion (Omega = I), on a straight line within the speed and acceleration limits.
- ``~/target_wrench`` (geometry_msgs/WrenchStamped): the desired contact wrench F_d (eq. 22),
  the finger pushing on the environment; the selection is derived from it
  (cosmos_control.commands.wrench_selection: force control along the force, free motion
  across it, the same for the moment). Away from contact the tip approaches along the force
  at approach_speed_mps (eq. 18's impact transition) for approach_travel_m at most; in
  contact (the sensed force along it above contact_threshold_n) the wrench applies at once
  (eq. 17, 22). A zero wrench goes back to free motion where the tip is.
- ``~/path`` (nav_msgs/Path): follow the poses (corner blends, time scaling:
  cosmos_control.path) keeping the wrench in force along its directions; the path's
  coordinate along a force direction is left to the force loop (commands.project_out). Pose
  stamps all zero: the path goes at speed_mps; otherwise they give each pose's time from the
  first, which the limits must allow.

Every message's frame_id is base_link or a frame of the robot's model (converted with the
model's kinematics at the current configuration: commands.frame_pose); an unknown frame, a
value that is not finite, a pose out of reach within the joint limits, a path beyond the
speed or acceleration limits, or a command while a motion is in progress is refused on
``~/command_status`` with the field, the value and the limit, and the motion in progress goes
on. A command is accepted once the dynamics node has accepted its first specification.

Streaming: at every /dynamics/coefficients update (100 Hz; the graph's clock) the node
publishes on /task_spec the interpolant's pose, twist and acceleration at that update's
time, stamped with it (TaskSpec.reference_stamp), for extrapolate_s at most: the servos
move the reference on between updates, and consecutive segments of one motion change only
the motion reference, so they continue the task in force (cosmos_control.continues_task:
the contact phase and the integrals go on). When the motion ends a last segment holds its
end. The rest of the graph is unchanged. The motion state machine (approach, contact,
settle, finish, stop) is cosmos_control.commander_motion's; this node decodes and checks
the messages, feeds it plain values and publishes what it decides.

Publishes ``~/status`` (diagnostic_msgs/DiagnosticStatus at every update while a motion is
in progress, every tenth otherwise): state, progress, tracking error (m, in the motion
directions), force error along the force (N), and the RMS and largest tracking and force
errors of the motion so far.

Subscribes: ~/target_pose, ~/target_wrench, ~/path, /dynamics/coefficients,
            /dynamics/task_status, /force_sensor/wrench, /safety/state.
Publishes:  /task_spec, ~/status, ~/command_status (diagnostic_msgs/DiagnosticStatus: OK
            accepted, WARN refused; values: command, stamp of the command message).
"""

from __future__ import annotations

from typing import Optional

from cosmos_control import OperationalSpaceModel
from cosmos_control.commander_motion import (CommanderMotion, MotionPlanner, MotionSettings,
                                             Segment, start_pose)
from cosmos_control.commands import finite_vector, frame_pose, to_base
from cosmos_control.path import PathLimits
from cosmos_control.task_specification import rotation_from_quaternion
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.bounds import header_stamp_ns
from cosmos_nodes.conversions import rotation_to_quaternion_msg, SerializedCoefficients
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import decimation, stamp_to_ns
from cosmos_nodes.node import CosmosNode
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
#: The inputs and their types (their size limits: cosmos_nodes.bounds).
INPUTS = {'~/target_pose': PoseStamped, '~/target_wrench': WrenchStamped, '~/path': Path,
          '/dynamics/coefficients': DynamicCoefficients,
          '/dynamics/task_status': DiagnosticStatus, '/force_sensor/wrench': WrenchStamped}


class TaskCommanderNode(CosmosNode):
    """The task commander (module docstring): messages in, commander_motion's decisions out."""

    def __init__(self, **node_options):
        super().__init__(NAME, own_specs(NAME), **node_options)
        self.kin = OperationalSpaceModel(self.load_model(self.params['urdf_path']),
                                         frame=self.params['contact_frame'])
        self.core = CommanderMotion()   # the motion, the wrench in force, the reference
        self.coeffs = None              # the latest SerializedCoefficients
        self.wrench = np.zeros(6)       # the latest sensed wrench F_s, N, N m
        self.updates = 0
        self.pub_spec = self.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
        self.pub_status = self.create_publisher(DiagnosticStatus, '~/status', STATUS_QOS)
        self.pub_decision = self.create_publisher(DiagnosticStatus, '~/command_status',
                                                  STATUS_QOS)
        self.watch_safety()
        # Raw, every input: its size is judged before it is read (CosmosNode.read_bounded).
        for topic, msg_type in INPUTS.items():
            self.bound_input(topic, msg_type)
        self.create_subscription(PoseStamped, '~/target_pose', self.guard(self.on_pose),
                                 STATUS_QOS, raw=True)
        self.create_subscription(WrenchStamped, '~/target_wrench', self.guard(self.on_wrench),
                                 STATUS_QOS, raw=True)
        self.create_subscription(Path, '~/path', self.guard(self.on_path), STATUS_QOS, raw=True)
        self.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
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
        """Check and start a command; a refusal names the field and leaves all as it was."""
        stamp = stamp_to_ns(msg.header.stamp)
        busy = self.core.motion is not None
        try:
            # the message is checked first: a bad one is refused for what is wrong with it
            self.refuse_if_unready()
            if not busy and stamp_to_ns(self.coeffs.reference_stamp) == 0:
                # a specification from elsewhere is in force (task_spec, the safe hold's):
                # the wrench this node had in force no longer is, nor its reference
                self.core.forget_task()
            motion = build(msg)
            self.core.check_idle(stamp_to_ns(self.coeffs.header.stamp))
        except ValueError as err:
            return self.decide(name, stamp, False, f'refused: {err}; the motion in progress '
                               'goes on' if busy else f'refused: {err}')
        self.core.accept(name, motion, stamp, stamp_to_ns(self.get_clock().now().to_msg()))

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
        return MotionPlanner(self.kin, self.q(), limits, p['speed_mps'], p['blend_radius_m'])

    def pose_in_base(self, field: str, frame: str, pose, frame_field: str):
        """Return (p, R) in R0 of a geometry_msgs/Pose given in ``frame`` (``frame_field``)."""
        p = finite_vector(f'{field}.position', (pose.position.x, pose.position.y,
                                                pose.position.z), 3)
        o = pose.orientation
        R = rotation_from_quaternion((o.x, o.y, o.z, o.w), f'{field}.orientation')
        return to_base(frame_pose(self.kin, self.q(), frame, frame_field), p, R)

    def build_pose(self, msg: PoseStamped):
        target = self.pose_in_base('pose', msg.header.frame_id, msg.pose, 'header.frame_id')
        return self.planner().pose(self.start(), target)

    def build_wrench(self, msg: WrenchStamped):
        f = finite_vector('wrench.force', (msg.wrench.force.x, msg.wrench.force.y,
                                           msg.wrench.force.z), 3)
        m = finite_vector('wrench.torque', (msg.wrench.torque.x, msg.wrench.torque.y,
                                            msg.wrench.torque.z), 3)
        _, R_F = frame_pose(self.kin, self.q(), msg.header.frame_id, 'header.frame_id')
        return self.planner().wrench(R_F @ f, R_F @ m, self.start(), self.wrench,
                                     self.params['contact_threshold_n'])

    def build_path(self, msg: Path):
        if not msg.poses:
            raise ValueError('path.poses: empty (at least one pose)')
        positions, rotations, stamps = [], [], []
        for i, stamped in enumerate(msg.poses):
            frame = stamped.header.frame_id or msg.header.frame_id
            if stamped.header.frame_id and stamped.header.frame_id != msg.header.frame_id:
                raise ValueError(f"path.poses[{i}].header.frame_id = '{frame}': differs from "
                                 f"path.header.frame_id = '{msg.header.frame_id}'")
            p, R = self.pose_in_base(f'path.poses[{i}].pose', frame, stamped.pose,
                                     f'path.poses[{i}].header.frame_id'
                                     if stamped.header.frame_id else 'path.header.frame_id')
            positions.append(p)
            rotations.append(R)
            stamps.append(stamp_to_ns(stamped.header.stamp))
        return self.planner().path(positions, rotations, stamps, self.start(), self.core.force)

    # ------------------------------------------------------------------ streaming
    def on_coefficients(self, data) -> None:
        if self.refused_by_size('/dynamics/coefficients', data):
            return
        msg = SerializedCoefficients(data) if isinstance(data, (bytes, bytearray)) else data
        if np.asarray(msg.q).size != self.kin.n:
            return                      # another arm's dynamics node: nothing to command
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
        """Publish one segment as a TaskSpec stamped with the update's time (R0, SI)."""
        force = segment.force
        spec = TaskSpec()
        spec.header.stamp = self.get_clock().now().to_msg()
        spec.header.frame_id = 'base_link'
        if force is None:
            spec.mode = TaskSpec.MODE_FREE_MOTION
            spec.force_frame.w = spec.moment_frame.w = 1.0
            spec.sigma_f = spec.sigma_r = [1, 1, 1]
        else:
            spec.mode = int(force.mode)     # Mode's values are TaskSpec's MODE_* constants
            rotation_to_quaternion_msg(force.R_f, spec.force_frame)
            rotation_to_quaternion_msg(force.R_r, spec.moment_frame)
            spec.sigma_f = [int(v) for v in force.sigma_f]
            spec.sigma_r = [int(v) for v in force.sigma_r]
            f, t = spec.wrench_d.force, spec.wrench_d.torque
            f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in force.wrench)
        p = spec.pose_d.position
        p.x, p.y, p.z = (float(v) for v in segment.position)
        rotation_to_quaternion_msg(segment.rotation, spec.pose_d.orientation)
        for vec, values in ((spec.twist_d.linear, segment.twist[:3]),
                            (spec.twist_d.angular, segment.twist[3:]),
                            (spec.accel_d.linear, segment.accel[:3]),
                            (spec.accel_d.angular, segment.accel[3:])):
            vec.x, vec.y, vec.z = (float(v) for v in values)
        spec.twist_duration_s = float(segment.duration_s)
        stamp = self.coeffs.header.stamp
        spec.reference_stamp.sec, spec.reference_stamp.nanosec = stamp.sec, stamp.nanosec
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
