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
end. The rest of the graph is unchanged.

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

from dataclasses import dataclass, field
import math
from typing import List, Optional

from cosmos_control import OperationalSpaceModel
from cosmos_control.commands import (check_reachable, finite_vector, frame_pose, project_out,
                                     streamed_reference, to_base, wrench_selection)
from cosmos_control.path import PathLimits, plan_path
from cosmos_control.task_specification import rotation_from_quaternion
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.conversions import rotation_to_quaternion_msg, SerializedCoefficients
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import decimation, stamp_to_ns
from cosmos_nodes.node import CosmosNode
from cosmos_nodes.parameter_tables import own_specs
from cosmos_nodes.runtime import run_node
from cosmos_nodes.topics import CONTROL_QOS, STATUS_QOS, TASK_QOS
from cosmos_nodes.wire import read_wrench
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Path
import numpy as np

NAME = 'task_commander'
#: Path poses between workspace checks, m (each an inverse kinematics from the last).
REACH_CHECK_STEP_M = 0.01
#: A timed path's first pose is where the motion starts, within this, m.
TIMED_START_M = 1e-3
#: A wrench is carried out once the sensed force is within this fraction of it, at least
#: WRENCH_SETTLE_S after contact (the servos' transition_duration_s is 0.05 s), or
#: WRENCH_SETTLE_TIMEOUT_S after contact (s).
WRENCH_SETTLE_BAND = 0.1
WRENCH_SETTLE_S = 0.1
WRENCH_SETTLE_TIMEOUT_S = 1.0
#: send(): this segment is free motion, whatever the motion's wrench.
FREE = object()


@dataclass
class ForceTask:
    """The wrench in force: selection, F_d and the frames' quaternion messages (R0)."""

    mode: int                       # TaskSpec.MODE_IMPACT_TRANSITION or MODE_CONTACT
    direction: Optional[np.ndarray]  # unit force direction, R0 (None: a moment only)
    wrench: np.ndarray              # (6,) N, N m
    R_f: np.ndarray
    sigma_f: np.ndarray
    R_r: np.ndarray
    sigma_r: np.ndarray


@dataclass
class Motion:
    """One command being carried out."""

    command: str                    # 'pose', 'wrench' or 'path'
    stamp_ns: int                   # the command message's stamp (its decision's key)
    interpolant: object             # cosmos_control.path.PathInterpolant
    force: Optional[ForceTask]
    approach: bool                  # approaching the surface along the force
    start_ns: Optional[int] = None  # the update it started at (sim time)
    along: float = 0.0              # m travelled along the force while approaching
    first_ns: int = 0               # ns, clock of this node: its first segment's stamp
    contact_ns: Optional[int] = None  # the update contact was sensed at (a wrench)
    last_sample: object = None      # the interpolant's sample at the latest update
    errors: List[float] = field(default_factory=list)         # m, per update
    force_errors: List[float] = field(default_factory=list)   # N, per update in contact


class TaskCommanderNode(CosmosNode):
    """The task commander (module docstring)."""

    def __init__(self, **node_options):
        super().__init__(NAME, own_specs(NAME), **node_options)
        self.kin = OperationalSpaceModel(self.load_model(self.params['urdf_path']),
                                         frame=self.params['contact_frame'])
        self.motion: Optional[Motion] = None
        self.force: Optional[ForceTask] = None    # the wrench in force (None: free motion)
        self.reference = None           # (p, R) the last segment ends at, R0
        self.coeffs = None              # the latest SerializedCoefficients
        self.wrench = np.zeros(6)       # the latest sensed wrench F_s, N, N m
        self.updates = 0
        self.last_result = ''           # how the last motion ended
        # (command, its message's stamp, its first segment's stamp): awaiting the dynamics
        # node's decision on that segment, which decides the command
        self.pending = None
        self.pending_motion: Optional[Motion] = None
        self.pub_spec = self.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
        self.pub_status = self.create_publisher(DiagnosticStatus, '~/status', STATUS_QOS)
        self.pub_decision = self.create_publisher(DiagnosticStatus, '~/command_status',
                                                  STATUS_QOS)
        self.watch_safety()
        self.create_subscription(PoseStamped, '~/target_pose', self.guard(self.on_pose),
                                 STATUS_QOS)
        self.create_subscription(WrenchStamped, '~/target_wrench', self.guard(self.on_wrench),
                                 STATUS_QOS)
        self.create_subscription(Path, '~/path', self.guard(self.on_path), STATUS_QOS)
        self.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                 self.guard(self.on_coefficients), CONTROL_QOS, raw=True)
        self.create_subscription(DiagnosticStatus, '/dynamics/task_status',
                                 self.guard(self.on_task_status), STATUS_QOS)
        self.create_subscription(WrenchStamped, '/force_sensor/wrench',
                                 self.guard(self.on_sensed_wrench), CONTROL_QOS, raw=True)
        self.status.report(Status.OK, 'waiting for coefficients')

    def on_callback_error(self, err: Exception) -> None:
        """End the motion on an exception in a callback (the graph holds its last segment)."""
        self.get_logger().error(f'exception in a callback: {err!r}')
        self.stop(f'stopped by an exception in a callback: {err!r}')

    # ------------------------------------------------------------------ inputs
    def limits(self) -> PathLimits:
        """Return the motion limits of the parameters."""
        return PathLimits(self.params['max_speed_mps'], self.params['max_accel_mps2'],
                          self.params['max_angular_speed_rps'])

    def on_sensed_wrench(self, msg) -> None:
        try:
            self.wrench = np.array(read_wrench(msg).values, dtype=float)
        except ValueError:
            pass                        # the servos count bad samples; the next one will do

    def on_safety_change(self, holding: bool, reason: str) -> None:
        """End the motion in progress when the simulator holds (the dynamics node refuses)."""
        if holding:
            self.stop(f'ended by the safe hold ({reason})')
            self.force, self.reference = None, None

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

    def refuse_if_busy(self) -> None:
        if self.motion is not None:
            m = self.motion
            progress = self.progress(m)
            raise ValueError(f'a {m.command} is in progress ({100 * progress:.0f} % done; '
                             'commands are taken one at a time)')

    def command(self, name: str, msg, build) -> None:
        """Check and start a command; a refusal names the field and leaves all as it was."""
        stamp = stamp_to_ns(msg.header.stamp)
        try:
            # the message is checked first: a bad one is refused for what is wrong with it
            self.refuse_if_unready()
            if self.motion is None and stamp_to_ns(self.coeffs.reference_stamp) == 0:
                # a specification from elsewhere is in force (task_spec, the safe hold's):
                # the wrench this node had in force no longer is, nor its reference
                self.force, self.reference = None, None
            motion = build(msg)
            self.refuse_if_busy()
        except ValueError as err:
            return self.decide(name, stamp, False, f'refused: {err}; the motion in progress '
                               'goes on' if self.motion is not None else f'refused: {err}')
        motion.stamp_ns = stamp
        motion.first_ns = stamp_to_ns(self.get_clock().now().to_msg())
        self.motion, self.pending, self.pending_motion = motion, (name, stamp, None), motion
        self.last_result = ''

    def on_pose(self, msg: PoseStamped) -> None:
        self.command('target_pose', msg, self.build_pose)

    def on_wrench(self, msg: WrenchStamped) -> None:
        self.command('target_wrench', msg, self.build_wrench)

    def on_path(self, msg: Path) -> None:
        self.command('path', msg, self.build_path)

    # ------------------------------------------------------------------ commands
    def q(self) -> np.ndarray:
        return np.asarray(self.coeffs.q, dtype=float)

    def start_pose(self):
        """
        Return where a new motion starts (R0): the reference the task in force holds.

        The last segment's end while the task in force is this node's (a streamed one);
        after a specification from elsewhere (task_spec, the safe hold's; ``command``
        forgets the reference) its held pose, or the tip's pose while that one moves.
        """
        c = self.coeffs
        if self.reference is not None:
            return self.reference
        if not np.any(np.asarray(c.twist_d)):
            return (np.array(c.position_d, dtype=float),
                    np.array(c.rotation_d, dtype=float).reshape(3, 3))
        return self.kin.contact_pose(self.q())

    def pose_in_base(self, field: str, frame: str, pose, frame_field: str):
        """Return (p, R) in R0 of a geometry_msgs/Pose given in ``frame`` (``frame_field``)."""
        p = finite_vector(f'{field}.position', (pose.position.x, pose.position.y,
                                                pose.position.z), 3)
        o = pose.orientation
        R = rotation_from_quaternion((o.x, o.y, o.z, o.w), f'{field}.orientation')
        return to_base(frame_pose(self.kin, self.q(), frame, frame_field), p, R)

    def plan(self, positions, rotations, times=None, field: str = 'path'):
        """Plan the interpolant from the start pose and check its reach (module doc)."""
        limits = self.limits()
        speed = self.params['speed_mps']
        if speed > limits.max_speed_mps:
            raise ValueError(f'parameter speed_mps = {speed:g} m/s: above max_speed_mps = '
                             f'{limits.max_speed_mps:g} m/s')
        interpolant = plan_path(positions, rotations, limits, speed,
                                self.params['blend_radius_m'], times=times, field=field)
        steps = max(1, int(math.ceil(interpolant.length / REACH_CHECK_STEP_M)))
        samples = [interpolant.sample(interpolant.duration * k / steps)
                   for k in range(1, steps + 1)]
        check_reachable(self.kin, self.q(), [(s.position, s.rotation) for s in samples],
                        lambda i: f'{field} at {100 * (i + 1) / steps:.0f} % of its length')
        return interpolant

    def build_pose(self, msg: PoseStamped) -> Motion:
        p, R = self.pose_in_base('pose', msg.header.frame_id, msg.pose, 'header.frame_id')
        p0, R0 = self.start_pose()
        interpolant = self.plan([p0, p], [R0, R], field='pose')
        return Motion('pose', 0, interpolant, None, False)

    def build_wrench(self, msg: WrenchStamped) -> Motion:
        f = finite_vector('wrench.force', (msg.wrench.force.x, msg.wrench.force.y,
                                           msg.wrench.force.z), 3)
        m = finite_vector('wrench.torque', (msg.wrench.torque.x, msg.wrench.torque.y,
                                            msg.wrench.torque.z), 3)
        _, R_F = frame_pose(self.kin, self.q(), msg.header.frame_id, 'header.frame_id')
        f, m = R_F @ f, R_F @ m
        p0, R0 = self.start_pose()
        hold = plan_path([p0], [R0], self.limits(), self.params['speed_mps'])
        if np.linalg.norm(np.r_[f, m]) == 0.0:
            return Motion('wrench', 0, hold, None, False)
        R_f, sigma_f, R_r, sigma_r = wrench_selection(f, m)
        direction = f / np.linalg.norm(f) if np.linalg.norm(f) > 0.0 else None
        contact = direction is not None and float(self.wrench[:3] @ direction) >= \
            self.params['contact_threshold_n']
        approach = direction is not None and not contact
        mode = TaskSpec.MODE_IMPACT_TRANSITION if approach else TaskSpec.MODE_CONTACT
        force = ForceTask(mode, direction, np.r_[f, m], R_f, sigma_f, R_r, sigma_r)
        return Motion('wrench', 0, hold, force, approach)

    def build_path(self, msg: Path) -> Motion:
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
        p0, R0 = self.start_pose()
        force = self.force
        if force is not None and force.direction is not None:
            positions = list(project_out(np.array(positions), force.direction, p0))
        times = None
        if any(stamps):
            # a timed path starts at its first pose, at that pose's stamp: where the motion
            # starts (the reference the last segment left), within TIMED_START_M
            times = [(stamp - stamps[0]) * 1e-9 for stamp in stamps]
            # the stamps are checked against the limits first, on the poses as given
            plan_path(positions, rotations, self.limits(), self.params['speed_mps'],
                      self.params['blend_radius_m'], times=times, field='path')
            gap = float(np.linalg.norm(positions[0] - p0))
            if gap > TIMED_START_M:
                raise ValueError(f'path.poses[0].pose.position: a timed path (stamped poses) '
                                 f'starts where the motion starts, {np.round(p0, 4).tolist()} '
                                 f'm; it is {gap:.4g} m away (limit {TIMED_START_M:g} m): '
                                 'send a target_pose to it first')
            positions[0] = p0
        else:
            positions, rotations = [p0] + positions, [R0] + rotations
        interpolant = self.plan(positions, rotations, times, field='path')
        return Motion('path', 0, interpolant, self.force, False)

    # ------------------------------------------------------------------ streaming
    def progress(self, m: Motion) -> float:
        if m.start_ns is None or self.coeffs is None:
            return 0.0
        t = (stamp_to_ns(self.coeffs.header.stamp) - m.start_ns) * 1e-9
        return m.interpolant.sample(t).progress

    def on_coefficients(self, data) -> None:
        msg = SerializedCoefficients(data) if isinstance(data, (bytes, bytearray)) else data
        if np.asarray(msg.q).size != self.kin.n:
            return                      # another arm's dynamics node: nothing to command
        self.coeffs = msg
        self.updates += 1
        if not self.ready.done:
            self.ready('first coefficients received')
        m = self.motion
        if m is None or self.holding:
            if self.updates % 10 == 0:
                self.publish_status(None, None)
            return
        now = stamp_to_ns(msg.header.stamp)
        if m.start_ns is None:
            m.start_ns = now
        sample = m.last_sample = m.interpolant.sample((now - m.start_ns) * 1e-9)
        u = None if m.force is None else m.force.direction
        if m.approach:
            if float(self.wrench[:3] @ u) >= self.params['contact_threshold_n']:
                m.approach = False      # in contact: the servos have taken over (eq. 18, 17)
            elif m.along >= self.params['approach_travel_m']:
                return self.finish(m, sample, 'no contact within approach_travel_m = '
                                   f"{self.params['approach_travel_m']:g} m: holding in free "
                                   'motion', failed=True)
            else:
                m.along = min(m.along + self.params['approach_speed_mps']
                              * self.update_period(), self.params['approach_travel_m'])
        if (now - m.start_ns) * 1e-9 >= m.interpolant.duration and not m.approach \
                and self.settled(m, now):
            return self.finish(m, sample, 'done')
        position, twist, accel = streamed_reference(
            sample.position, sample.twist, sample.accel, u, m.along,
            self.params['approach_speed_mps'] if m.approach else 0.0)
        self.send(m, position, sample.rotation, twist, accel, self.params['extrapolate_s'])
        self.track(m, position, u)
        self.publish_status(m, sample)

    def settled(self, m: Motion, now: int) -> bool:
        """
        Return whether a wrench is carried out: the sensed force has settled on it.

        A path sent then starts from the wrench, not from the impact: within
        WRENCH_SETTLE_BAND of it and
        at least WRENCH_SETTLE_S after contact (eq. 18's transition is over), or
        WRENCH_SETTLE_TIMEOUT_S after contact whatever the force.
        """
        if m.command != 'wrench' or m.force is None or m.force.direction is None:
            return True
        if m.contact_ns is None:
            m.contact_ns = now
        since = (now - m.contact_ns) * 1e-9
        f_d = float(m.force.wrench[:3] @ m.force.direction)
        sensed = float(self.wrench[:3] @ m.force.direction)
        return (since >= WRENCH_SETTLE_S and abs(sensed - f_d) <= WRENCH_SETTLE_BAND * f_d) \
            or since >= WRENCH_SETTLE_TIMEOUT_S

    def update_period(self) -> float:
        """Return the dynamics node's update period, s (the coefficients' stamps' spacing)."""
        return decimation(self.params) * self.period_ns * 1e-9

    def send(self, m: Motion, position, rotation, twist, accel, duration: float,
             force: Optional[ForceTask] = None) -> None:
        """Publish one segment of ``m``: its task with this moving reference (R0, SI)."""
        force = m.force if force is None else force
        spec = TaskSpec()
        spec.header.stamp = self.get_clock().now().to_msg()
        spec.header.frame_id = 'base_link'
        if force is None or force is FREE:
            spec.mode = TaskSpec.MODE_FREE_MOTION
            spec.force_frame.w = spec.moment_frame.w = 1.0
            spec.sigma_f = spec.sigma_r = [1, 1, 1]
        else:
            spec.mode = force.mode
            rotation_to_quaternion_msg(force.R_f, spec.force_frame)
            rotation_to_quaternion_msg(force.R_r, spec.moment_frame)
            spec.sigma_f = [int(v) for v in force.sigma_f]
            spec.sigma_r = [int(v) for v in force.sigma_r]
            f, t = spec.wrench_d.force, spec.wrench_d.torque
            f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in force.wrench)
        p = spec.pose_d.position
        p.x, p.y, p.z = (float(v) for v in position)
        rotation_to_quaternion_msg(rotation, spec.pose_d.orientation)
        for vec, values in ((spec.twist_d.linear, twist[:3]), (spec.twist_d.angular, twist[3:]),
                            (spec.accel_d.linear, accel[:3]), (spec.accel_d.angular, accel[3:])):
            vec.x, vec.y, vec.z = (float(v) for v in values)
        spec.twist_duration_s = float(duration)
        stamp = self.coeffs.header.stamp
        spec.reference_stamp.sec, spec.reference_stamp.nanosec = stamp.sec, stamp.nanosec
        if self.pending is not None and self.pending[2] is None:
            self.pending = (*self.pending[:2], stamp_to_ns(spec.header.stamp))
        self.pub_spec.publish(spec)
        self.reference = (np.asarray(position, dtype=float), np.asarray(rotation, dtype=float))

    def stop(self, result: str) -> None:
        """
        End the motion in progress where it is, without a last segment, saying why.

        The last segment sent moves the reference on for extrapolate_s at most, then it
        holds (the safe hold, a refusal: the graph no longer takes this node's segments).
        """
        m = self.motion
        if m is None:
            return
        self.motion = None
        self.last_result = f'{m.command}: {result}'
        self.get_logger().error(self.last_result)
        self.publish_status(m, m.last_sample, ended=True)

    def finish(self, m: Motion, sample, result: str, failed: bool = False) -> None:
        """End the motion with a last segment holding its end (failed: in free motion)."""
        u = None if m.force is None else m.force.direction
        position, _, _ = streamed_reference(sample.position, np.zeros(6), np.zeros(6), u,
                                            m.along)
        self.send(m, position, sample.rotation, np.zeros(6), np.zeros(6), 0.0,
                  FREE if failed else None)
        if failed:
            self.force = None
        self.last_result = f'{m.command}: {result}'
        self.motion = None
        self.publish_status(m, sample, ended=True)

    def on_task_status(self, msg: DiagnosticStatus) -> None:
        """Take the dynamics node's decisions: the first segment's decides the command."""
        stamp = next((int(kv.value) for kv in msg.values if kv.key == 'stamp'), None)
        accepted = msg.level == DiagnosticStatus.OK
        if self.pending is not None and stamp == self.pending[2]:
            name, command_stamp, _ = self.pending
            self.pending = None
            if accepted:
                m = self.pending_motion
                if name == 'target_wrench':
                    self.force = m.force
                elif name == 'target_pose':
                    self.force = None
                self.decide(name, command_stamp, True, f'accepted: {m.interpolant.length:.4g} '
                            f'm in {m.interpolant.duration:.4g} s')
                return
            self.decide(name, command_stamp, False,
                        f'refused by the dynamics node: {msg.message}')
        if not accepted and self.motion is not None and stamp is not None \
                and stamp >= self.motion.first_ns:
            self.stop(f'stopped, the dynamics node refused a segment: {msg.message}')
            self.reference = None

    # ------------------------------------------------------------------ status
    def track(self, m: Motion, position, u) -> None:
        """Record this update's tracking error (motion directions) and force error."""
        p_tip, _ = self.kin.contact_pose(self.q())
        error = np.asarray(position) - p_tip
        if u is not None:
            error = error - (error @ u) * u
        m.errors.append(float(np.linalg.norm(error)))
        if m.force is not None and u is not None and not m.approach:
            m.force_errors.append(float(m.force.wrench[:3] @ u - self.wrench[:3] @ u))

    def publish_status(self, m: Optional[Motion], sample, ended: bool = False) -> None:
        """Publish ~/status (module docstring)."""
        force = 0.0 if self.force is None else float(np.linalg.norm(self.force.wrench[:3]))
        state = 'idle' if m is None or ended else ('approaching' if m.approach else 'moving')
        values = {'state': state, 'last_result': self.last_result,
                  'force_in_force_n': f'{force:.6g}'}
        if m is not None:
            values.update(command=m.command, length_m=f'{m.interpolant.length:.6g}',
                          duration_s=f'{m.interpolant.duration:.6g}',
                          progress=f'{0.0 if sample is None else sample.progress:.6g}',
                          start_time_s=f'{(m.start_ns or 0) * 1e-9:.9f}')
            if m.errors:
                e = np.asarray(m.errors)
                values.update(tracking_error_m=f'{e[-1]:.6g}',
                              tracking_rms_m=f'{math.sqrt(np.mean(e ** 2)):.6g}',
                              tracking_max_m=f'{e.max():.6g}')
            if m.force_errors:
                f = np.asarray(m.force_errors)
                values.update(force_error_n=f'{f[-1]:.6g}',
                              force_rms_n=f'{math.sqrt(np.mean(f ** 2)):.6g}')
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=self.get_name(),
                                  message=state, hardware_id=self.robot.name)
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        self.pub_status.publish(status)


def main(args=None):
    run_node(TaskCommanderNode, args)


if __name__ == '__main__':
    main()
