"""
task_spec: publish a task specification (cosmos_interfaces/TaskSpec) from the command line.

    task_spec move --position 0.55 -0.15 0.30 [--rpy 3.1416 0 0] [--velocity VX VY VZ]
    task_spec force --newtons 10 --direction 0 0 -1 [--free 1 1 0] [--mode contact]
                    [--velocity VX VY VZ [--duration S]] [--approach-speed 0.05]
    task_spec mode impact_transition|contact|free_motion [--approach-speed 0.05]
    task_spec show
    task_spec reset | tare | status
    task_spec pose --position X Y Z [--rpy R P Y] [--frame F]          (the task commander)
    task_spec wrench --newtons 5 [--direction 0 0 -1] [--torque MX MY MZ] [--frame F]
    task_spec path --file path.yaml [--newtons 5 [--direction 0 0 -1]] [--wait]

Frames: R0 (base_link), metres, radians, newtons, seconds. Every field of the specification
is set on purpose: what an option does not give is zero (velocity, acceleration, wrench) or
the current tip pose, never a leftover of the specification in force; 'mode' keeps only the
force frame, flags and wrench of the specification in force. Gains: the dynamics node's
(force gains designed from eq. 19-21) unless --gains gives the task its own (the others
then from the node's parameters), or --rise-time / --environment-stiffness ask the design
for this task. The specification is checked with the validation the dynamics node applies
before anything is published; a bad one is refused with the field, the value and the
limit, and nothing is sent. 'show' prints the specification and the gains in force.

The operator's commands: 'reset' calls /safety/reset (leave the safe hold: the simulator
refuses while the arm moves or an input is stale, and says why), 'tare' calls
/force_sensor/tare (the next readings become the sensor's bias), 'status' listens for a
second and prints the safety state and its reason, the task in force, the sensed against the
desired force along each force direction, the tip's position error and each stream's rate
and the age of its last message (cosmos_commander.graph_status).

'pose', 'wrench' and 'path' go to the task commander (cosmos_nodes.commander_node, which
bringup starts): a target pose reached in free motion on a straight line, a contact wrench
(force control along the force, approached at the commander's approach_speed_mps), a path
followed within the speed and acceleration limits keeping the wrench in force. 'path
--newtons N' applies N along --direction first (waits for contact), then follows the path;
--wait waits for the end of the motion and prints its tracking and force errors. Path files:
cosmos_commander.commander_client.load_path_file. The commander checks every message
(frames, finite values, reach, limits) and answers with its decision.

Exit status: 0 accepted by the dynamics node (its decision on /dynamics/task_status is
printed), or the service's success; 2 refused here, rejected by the node or refused by the
service (the reason is printed); 1 no graph or no decision within --timeout.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from typing import Dict, List, Optional, Sequence

from cosmos_commander.commander_client import CommanderClient, load_path_file
from cosmos_commander.graph_status import collect, describe as describe_status
from cosmos_commander.specs import find_decision, force_spec, motion_spec, Resender, with_gains
from cosmos_control.task_validation import GAIN_FIELDS, POSITIVE_GAINS
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.conversions import decode_task, quaternion_xyzw, vector3
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.topics import CONTROL_QOS, STATUS_QOS, TASK_QOS
from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import pinocchio as pin
import rclpy
from rclpy.parameter import parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from std_srvs.srv import Trigger

MODE_NAMES = {'free_motion': 0, 'impact_transition': 1, 'contact': 2}
#: Gains.msg fields a task may set (--gains NAME=VALUE): the gain table's
#: (cosmos_control.gains.GAINS).
TASK_GAINS = GAIN_FIELDS
APPROACH_SPEED_LIMIT = 0.5      # m/s: the fastest impact the experiments show bounce free


class OptionError(ValueError):
    """A command-line value outside its limits; the message names option, value and limit."""


def _finite(option: str, values: Sequence[float]) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if not np.isfinite(array).all():
        raise OptionError(f'{option} {list(values)}: every value must be finite')
    return array


def _positive(option: str, value: float, limit: Optional[float] = None) -> float:
    ok = math.isfinite(value) and value > 0.0 and (limit is None or value <= limit)
    if not ok:
        bound = f'in (0, {limit:g}]' if limit is not None else 'a finite number > 0'
        raise OptionError(f'{option} {value}: must be {bound}')
    return float(value)


def parse_gains(items: Optional[List[str]]) -> Dict[str, float]:
    """Return {name: value} of --gains NAME=VALUE ...; OptionError names the bad item."""
    gains: Dict[str, float] = {}
    for item in items or ():
        name, sep, text = item.partition('=')
        if not sep or name not in TASK_GAINS:
            raise OptionError(f'--gains {item!r}: expected NAME=VALUE with NAME one of '
                              f'{list(TASK_GAINS)}')
        try:
            value = float(text)
        except ValueError:
            raise OptionError(f'--gains {item!r}: {text!r} is not a number') from None
        low = '> 0' if name in POSITIVE_GAINS else '>= 0'
        if not math.isfinite(value) or value < 0.0 or (low == '> 0' and value == 0.0):
            raise OptionError(f'--gains {name}={value}: must be a finite number {low}')
        gains[name] = value
    return gains


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='task_spec', description='Publish a COSMOS task specification on /task_spec '
        '(frames: R0 = base_link; SI units). The specification is validated before it is sent.',
        epilog='Exit status: 0 accepted; 2 refused or rejected (the reason is printed); 1 no '
        'graph or no decision within --timeout.')
    sub = parser.add_subparsers(dest='command', required=True)

    move = sub.add_parser('move', help='free motion to (or along) a finger-tip pose')
    move.add_argument('--position', nargs=3, type=float, required=True, metavar=('X', 'Y', 'Z'),
                      help='contact-point position in R0, m')
    move.add_argument('--rpy', nargs=3, type=float, default=None, metavar=('R', 'P', 'Y'),
                      help='orientation in R0 as roll, pitch, yaw (rad); default: the '
                      'current tip orientation')
    move.add_argument('--velocity', nargs=3, type=float, default=None,
                      metavar=('VX', 'VY', 'VZ'), help='twist_d: the target then moves on at '
                      'this velocity, m/s (R0; default 0)')
    move.add_argument('--angular-velocity', nargs=3, type=float, default=None,
                      metavar=('WX', 'WY', 'WZ'), help='twist_d angular part, rad/s (default 0)')
    move.add_argument('--acceleration', nargs=3, type=float, default=None,
                      metavar=('AX', 'AY', 'AZ'), help='accel_d feed-forward, m/s^2 (default 0)')

    force = sub.add_parser('force', help='apply a force along a direction, free motion in '
                           'the other directions of the force frame')
    force.add_argument('--newtons', type=float, required=True,
                       help='force magnitude the finger applies to the environment, N')
    force.add_argument('--direction', nargs=3, type=float, required=True,
                       metavar=('DX', 'DY', 'DZ'),
                       help='direction of the applied force in R0 (becomes z_f)')
    force.add_argument('--free', nargs=3, type=int, default=[1, 1, 0],
                       metavar=('SX', 'SY', 'SZ'),
                       help='sigma_f flags in the force frame (1 = free motion); default 1 1 0')
    force.add_argument('--mode', choices=['contact', 'impact_transition'], default='contact',
                       help='contact (eq. 17, 22) or impact_transition (eq. 18) first')
    force.add_argument('--position', nargs=3, type=float, default=None,
                       metavar=('X', 'Y', 'Z'),
                       help='desired position for the free directions (default: the current '
                       'tip position)')
    force.add_argument('--rpy', nargs=3, type=float, default=None, metavar=('R', 'P', 'Y'),
                       help='desired orientation (default: the current tip orientation)')
    force.add_argument('--velocity', nargs=3, type=float, default=None,
                       metavar=('VX', 'VY', 'VZ'), help='velocity along the free directions '
                       '(sliding), m/s in R0; none along the force direction (default 0)')

    for p in (move, force):
        p.add_argument('--duration', type=float, default=None,
                       help='the velocity lasts this long, s; then the target holds still '
                       '(default: for ever)')

    mode = sub.add_parser('mode', help='switch mode, keeping the force frame, flags and '
                          'wrench in force; the desired pose is the current tip pose')
    mode.add_argument('mode', choices=sorted(MODE_NAMES))

    for p in (force, mode):
        p.add_argument('--approach-speed', type=float, default=0.05,
                       help='impact_transition: speed towards the surface along the force '
                       f'direction before contact, m/s (default 0.05, at most '
                       f'{APPROACH_SPEED_LIMIT:g})')
    for p in (move, force, mode):
        p.add_argument('--gains', nargs='+', default=None, metavar='NAME=VALUE',
                       help=f"the task's own gains ({', '.join(TASK_GAINS)}); the ones not "
                       "given are the dynamics node's parameters")
    for p in (force, mode):
        p.add_argument('--rise-time', type=float, default=None,
                       help='design the force gains (eq. 19-21) for this 10-90 %% rise time, s '
                       "(default: the dynamics node's force_rise_time_s)")
        p.add_argument('--environment-stiffness', type=float, default=None,
                       help='design the force gains for a surface of this stiffness k_e, N/m '
                       "(default: the dynamics node's environment_stiffness)")
    pose = sub.add_parser('pose', help='task commander: move to a pose (free motion)')
    pose.add_argument('--position', nargs=3, type=float, required=True,
                      metavar=('X', 'Y', 'Z'), help='contact-point position, m (--frame)')
    pose.add_argument('--rpy', nargs=3, type=float, default=None, metavar=('R', 'P', 'Y'),
                      help='orientation as roll, pitch, yaw, rad (default: the current tip '
                      'orientation; needed with --frame)')
    wrench = sub.add_parser('wrench', help='task commander: apply a contact wrench')
    wrench.add_argument('--torque', nargs=3, type=float, default=[0.0, 0.0, 0.0],
                        metavar=('MX', 'MY', 'MZ'), help='moment the finger applies, N m')
    path = sub.add_parser('path', help='task commander: follow a path keeping the wrench')
    path.add_argument('--file', required=True, help='YAML path file (frame_id, poses)')
    path.add_argument('--wait', action='store_true',
                      help='wait for the end of the motion and print its errors')
    for p in (wrench, path):
        p.add_argument('--newtons', type=float, default=None, required=p is wrench,
                       help='force the finger applies, N (path: applied first, until '
                       'contact)')
        p.add_argument('--direction', nargs=3, type=float, default=[0.0, 0.0, -1.0],
                       metavar=('DX', 'DY', 'DZ'), help='its direction (default 0 0 -1)')
    for p in (pose, wrench):
        p.add_argument('--frame', default='base_link',
                       help="frame of the values: base_link or a frame of the robot's model")
    show = sub.add_parser('show', help='print the specification and the gains in force')
    reset = sub.add_parser('reset', help='leave the safe hold (/safety/reset)')
    tare = sub.add_parser('tare', help='zero the force sensor (/force_sensor/tare)')
    status = sub.add_parser('status', help='safety, task, forces and each stream, listened '
                            'to for --listen seconds')
    status.add_argument('--listen', type=float, default=1.0,
                        help='seconds to listen to the graph (default 1)')
    for p in (move, force, mode, show, reset, tare, status, pose, wrench, path):
        p.add_argument('--timeout', type=float, default=10.0,
                       help='seconds to wait for the graph (default 10)')
    return parser


def check_options(args) -> None:
    """Raise OptionError for a value outside its limits (before the graph is asked)."""
    _positive('--timeout', args.timeout)
    if args.command == 'status':
        _positive('--listen', args.listen, 60.0)
    for option in ('position', 'rpy', 'velocity', 'angular_velocity', 'acceleration'):
        values = getattr(args, option, None)
        if values is not None:
            _finite(f'--{option.replace("_", "-")}', values)
    if args.command in COMMANDER_COMMANDS:
        return check_commander_options(args)
    if args.command in ('show', 'reset', 'tare', 'status'):
        return
    gains = parse_gains(args.gains)
    design = [o for o in ('rise_time', 'environment_stiffness')
              if getattr(args, o, None) is not None]
    for option in design:
        _positive(f'--{option.replace("_", "-")}', getattr(args, option))
    if gains and design:
        raise OptionError(f'--{design[0].replace("_", "-")}: the force design applies only to '
                          "the dynamics node's gains, not together with --gains")
    if args.command in ('force', 'mode'):
        _positive('--approach-speed', args.approach_speed, APPROACH_SPEED_LIMIT)
    if getattr(args, 'duration', None) is not None:
        _positive('--duration', args.duration)
        if args.velocity is None and getattr(args, 'angular_velocity', None) is None:
            raise OptionError(f'--duration {args.duration}: a duration needs --velocity (or '
                              '--angular-velocity): nothing would move')
    if args.command != 'force':
        return
    bad = [v for v in args.free if v not in (0, 1)]
    if bad:
        raise OptionError(f'--free {args.free}: flags must be 0 or 1')
    direction = _finite('--direction', args.direction)
    if np.linalg.norm(direction) < 1e-9:
        raise OptionError(f'--direction {args.direction}: must be a non-zero vector')
    if not (math.isfinite(args.newtons) and args.newtons >= 0.0):
        raise OptionError(f'--newtons {args.newtons}: must be a finite number >= 0')
    if args.velocity is not None:
        along = float(np.dot(args.velocity, direction / np.linalg.norm(direction)))
        if abs(along) > 1e-9:
            raise OptionError(f'--velocity {args.velocity}: has {along:g} m/s along '
                              '--direction (limit 0); the speed towards the surface is '
                              '--approach-speed')


#: The commands the task commander carries out (cosmos_commander.commander_client).
COMMANDER_COMMANDS = ('pose', 'wrench', 'path')


def check_commander_options(args) -> None:
    """Raise OptionError for a commander command's value outside its limits."""
    if args.command == 'pose' and args.frame != 'base_link' and args.rpy is None:
        raise OptionError(f'--frame {args.frame}: give --rpy too (the default orientation is '
                          'that of the tip in base_link)')
    if args.command in ('wrench', 'path'):
        _finite('--direction', args.direction)
        if np.linalg.norm(args.direction) < 1e-9:
            raise OptionError(f'--direction {args.direction}: must not be zero')
        if args.newtons is not None and not (math.isfinite(args.newtons)
                                             and args.newtons >= 0.0):
            raise OptionError(f'--newtons {args.newtons}: must be a finite number >= 0')
    if args.command == 'wrench':
        _finite('--torque', args.torque)
    if args.command == 'path' and not os.path.isfile(args.file):
        raise OptionError(f'--file {args.file}: no such file')


def run_commander(node, args) -> int:
    """Carry out pose, wrench or path with the task commander; the exit status (main)."""
    client = CommanderClient(node, lambda s: rclpy.spin_once(node, timeout_sec=s))
    if args.command == 'path':
        coeffs, _ = in_force(node, args.timeout)
        positions, rotations, times, frame = load_path_file(args.file, tip_rotation(coeffs))
    if args.command == 'pose':
        rpy = args.rpy
        rotation = _rotation(rpy, tip_rotation(in_force(node, args.timeout)[0]))
        answers = [('pose', lambda: client.pose(args.position, rotation, args.frame,
                                                args.timeout))]
    else:
        direction = np.asarray(args.direction, dtype=float)
        force = (args.newtons or 0.0) * direction / np.linalg.norm(direction)
        answers = []
        if args.newtons is not None:
            torque = getattr(args, 'torque', (0.0, 0.0, 0.0))
            answers.append(('wrench', lambda: client.wrench(
                force, torque, getattr(args, 'frame', 'base_link'), args.timeout)))
        if args.command == 'path':
            answers.append(('path', lambda: client.path(positions, rotations, times, frame,
                                                        args.timeout)))
    for i, (name, call) in enumerate(answers):
        if i > 0:
            # the path waits for the wrench's approach to end (one command at a time)
            ended = client.wait_idle(APPROACH_WAIT_S)
            if ended is None or not ended.get('last_result', '').endswith('done'):
                why = 'no answer' if ended is None else ended.get('last_result')
                print(f'task_spec: the wrench did not end in contact ({why}); the path is '
                      'not sent', file=sys.stderr)
                return 2 if ended is not None else 1
        answer = call()
        if answer is None:
            print(f'task_spec: no decision from /task_commander within {args.timeout} s: is '
                  'the task commander up? (scripts/bringup starts it; or ros2 run '
                  'cosmos_nodes task_commander)', file=sys.stderr)
            return 1
        accepted, message = answer
        print(f'task_spec: {name}: {message}', file=sys.stderr if not accepted else sys.stdout)
        if not accepted:
            return 2
    if getattr(args, 'wait', False):
        ended = client.wait_idle(3600.0)
        print('task_spec: ' + ', '.join(f'{k} {v}' for k, v in ended.items()
                                        if k in ENDED_KEYS))
    return 0


#: The end-of-motion status values 'path --wait' prints.
ENDED_KEYS = ('last_result', 'start_time_s', 'length_m', 'duration_s', 'tracking_rms_m',
              'tracking_max_m', 'force_rms_n')
#: Wall time 'path --newtons' waits for the approach to end, s.
APPROACH_WAIT_S = 120.0


def tip_rotation(coeffs) -> np.ndarray:
    """Return the tip's rotation (3, 3, R0) of a DynamicCoefficients."""
    x, y, z, w = quaternion_xyzw(coeffs.tip_pose.orientation)
    return pin.Quaternion(w, x, y, z).toRotationMatrix()


def _rotation(rpy, default: np.ndarray) -> np.ndarray:
    if rpy is None:
        return default
    return pin.rpy.rpyToMatrix(*[float(v) for v in rpy])


def _twist(linear=None, angular=None) -> np.ndarray:
    return np.r_[np.zeros(3) if linear is None else linear,
                 np.zeros(3) if angular is None else angular].astype(float)


def make_spec(args, coeffs, in_force, node_gains: Optional[Dict[str, float]] = None):
    """
    Return the TaskSpec the command asks for (module docstring: every field on purpose).

    coeffs: the latest /dynamics/coefficients (the tip pose); in_force: the specification in
    force (/dynamics/task); node_gains: the dynamics node's gain parameters, for the gains
    --gains leaves out.
    """
    p_tip = vector3(coeffs.tip_pose.position)
    x, y, z, w = quaternion_xyzw(coeffs.tip_pose.orientation)
    R_tip = pin.Quaternion(w, x, y, z).toRotationMatrix()
    if args.command == 'move':
        spec = motion_spec(args.position, _rotation(args.rpy, R_tip),
                           twist=_twist(args.velocity, args.angular_velocity),
                           accel=_twist(args.acceleration))
    elif args.command == 'force':
        direction = np.asarray(args.direction, dtype=float)
        direction /= np.linalg.norm(direction)
        twist = _twist(args.velocity)
        if args.mode == 'impact_transition':
            twist[:3] += args.approach_speed * direction
        spec = force_spec(args.newtons, direction,
                          p_tip if args.position is None else args.position,
                          _rotation(args.rpy, R_tip), mode=args.mode, sigma_f=args.free,
                          twist=twist)
    else:
        spec = motion_spec(p_tip, R_tip)
        spec.mode = MODE_NAMES[args.mode]
        if args.mode != 'free_motion':
            spec.force_frame, spec.sigma_f = in_force.force_frame, list(in_force.sigma_f)
            spec.moment_frame, spec.sigma_r = in_force.moment_frame, list(in_force.sigma_r)
            spec.wrench_d = in_force.wrench_d
        if args.mode == 'impact_transition':
            spec.twist_d.linear.x, spec.twist_d.linear.y, spec.twist_d.linear.z = (
                float(v) for v in args.approach_speed * approach_direction(decode_task(spec)))
    gains = parse_gains(args.gains)
    if gains:
        with_gains(spec, {name: gains.get(name, (node_gains or {})[name])
                          for name in TASK_GAINS})
    spec.twist_duration_s = float(getattr(args, 'duration', None) or 0.0)
    spec.force_rise_time_s = float(getattr(args, 'rise_time', None) or 0.0)
    spec.environment_stiffness = float(getattr(args, 'environment_stiffness', None) or 0.0)
    return spec


def approach_direction(task) -> np.ndarray:
    """Return the unit direction (R0) of the desired force, else the last force axis."""
    f = task.spec.Omega_tilde[:3, :3] @ task.wrench_d[:3]
    if np.linalg.norm(f) > 1e-9:
        return f / np.linalg.norm(f)
    axes = [i for i in range(3) if not task.spec.sigma_f[i]]
    if not axes:
        raise OptionError('mode impact_transition: the specification in force has no force '
                          'direction to approach along (sigma_f = 1 1 1)')
    return task.spec.R_f[:, axes[-1]]


def in_force(node, timeout: float):
    """
    Return (the latest /dynamics/coefficients, the specification on /dynamics/task).

    The coefficients give the tip pose and the gains in force; /dynamics/task (latched)
    the whole specification in force.
    """
    coefficients: List = []
    tasks: List = []
    subs = [node.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                     coefficients.append, CONTROL_QOS),
            node.create_subscription(TaskSpec, '/dynamics/task', tasks.append, TASK_QOS)]
    deadline = time.monotonic() + timeout
    while not (coefficients and tasks) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    for sub in subs:
        node.destroy_subscription(sub)
    if not (coefficients and tasks):
        missing = '/dynamics/coefficients' if not coefficients else '/dynamics/task'
        raise TimeoutError(f'no {missing} within {timeout} s: is the graph up?')
    return coefficients[-1], tasks[-1]


def node_gain_parameters(node, timeout: float) -> Dict[str, float]:
    """Return the dynamics node's gain parameters (its parameter service)."""
    client = AsyncParameterClient(node, 'dynamics')
    if not client.wait_for_services(timeout_sec=timeout):
        raise TimeoutError(f'no parameter service of the dynamics node within {timeout} s')
    future = client.get_parameters(list(TASK_GAINS))
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if not future.done() or future.result() is None:
        raise TimeoutError(f'the dynamics node did not answer get_parameters within {timeout} s')
    return {name: float(parameter_value_to_python(v))
            for name, v in zip(TASK_GAINS, future.result().values)}


def publish_until_decided(node, spec, timeout: float, republish_s: float = 1.0):
    """
    Publish `spec` until the dynamics node decides it; return (accepted, message) or None.

    The decision is the /dynamics/task_status entry carrying the specification's stamp;
    the same specification (same stamp) goes out again every republish_s until it comes
    (specs.Resender: the dynamics node reads /task_spec volatile).
    """
    stamp = stamp_to_ns(spec.header.stamp)
    statuses: List = []
    node.create_subscription(DiagnosticStatus, '/dynamics/task_status', statuses.append,
                             STATUS_QOS)
    pub = node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
    deadline = time.monotonic() + timeout
    while pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    resend = Resender(pub, spec, republish_s)
    while time.monotonic() < deadline:
        status = find_decision(statuses, stamp)
        if status is not None:
            return status.level == DiagnosticStatus.OK, status.message
        resend.poll()
        rclpy.spin_once(node, timeout_sec=0.05)
    return None


def describe(coeffs, spec) -> str:
    """Return the specification (``spec``) and the gains in force, as 'show' prints them."""
    task = decode_task(spec)
    K_f = np.asarray(coeffs.k_f).reshape(3, 3)
    K_vf = np.asarray(coeffs.k_vf).reshape(3, 3)
    lines = [f'task specification {coeffs.task_revision}: {task.mode}',
             f'  tip position (R0, m): {np.round(vector3(coeffs.tip_pose.position), 5)}',
             f'  pose_d position (m): {np.round(task.position_d, 5)}; twist_d: '
             f'{np.round(task.twist_d, 5)}',
             f'  wrench_d (N, N m): {np.round(task.wrench_d, 4)}; sigma_f '
             f'{task.spec.sigma_f.astype(int).tolist()}, sigma_r '
             f'{task.spec.sigma_r.astype(int).tolist()}',
             f'  gains: kp {coeffs.kp_position:g}/{coeffs.kp_orientation:g} 1/s^2, kv '
             f'{coeffs.kv_position:g}/{coeffs.kv_orientation:g} 1/s (translation/rotation)']
    if coeffs.force_gains == coeffs.FORCE_GAINS_DESIGNED:
        R_f = task.spec.R_f
        for i in range(3):
            if coeffs.m_effective[i] > 0.0:
                u = R_f[:, i]
                lines.append(f'  force gains designed along {"xyz"[i]}_f = {np.round(u, 4)}: '
                             f'k_f {u @ K_f @ u:.4g}, k_vf {u @ K_vf @ u:.4g} 1/s (m_eff '
                             f'{coeffs.m_effective[i]:.4g} kg, k_zf {coeffs.k_zf:.5g} N/m, '
                             f'omega_n {coeffs.omega_n:.4g} rad/s, zeta {coeffs.zeta:g})')
    else:
        lines.append(f'  force gains fixed: k_f {K_f[0, 0]:g}, k_vf {K_vf[0, 0]:g} 1/s')
    return '\n'.join(lines)


#: The operator's service commands: command -> service (std_srvs/Trigger).
SERVICES = {'reset': '/safety/reset', 'tare': '/force_sensor/tare'}


def call_trigger(node, service: str, timeout: float) -> int:
    """Call a std_srvs/Trigger service; print its answer; exit status 0, 2 refused, 1 none."""
    client = node.create_client(Trigger, service)
    if not client.wait_for_service(timeout_sec=timeout):
        print(f'task_spec: no {service} within {timeout} s: is the graph up?', file=sys.stderr)
        return 1
    future = client.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if not future.done() or future.result() is None:
        print(f'task_spec: {service} did not answer within {timeout} s', file=sys.stderr)
        return 1
    answer = future.result()
    if not answer.success:
        print(f'task_spec: {service} refused: {answer.message}', file=sys.stderr)
        return 2
    print(f'task_spec: {service}: {answer.message}')
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        check_options(args)
    except OptionError as err:
        parser.error(str(err))

    rclpy.init()
    node = rclpy.create_node('task_spec_cli')
    try:
        if args.command in SERVICES:
            return call_trigger(node, SERVICES[args.command], args.timeout)
        if args.command == 'status':
            def spin(seconds: float) -> None:
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    rclpy.spin_once(node, timeout_sec=0.05)
            print('\n'.join(describe_status(collect(node, args.listen, spin))))
            return 0
        if args.command in COMMANDER_COMMANDS:
            return run_commander(node, args)
        coeffs, spec_in_force = in_force(node, args.timeout)
        if args.command == 'show':
            print(describe(coeffs, spec_in_force))
            return 0
        node_gains = node_gain_parameters(node, args.timeout) if args.gains else None
        spec = make_spec(args, coeffs, spec_in_force, node_gains)
        spec.header.stamp = node.get_clock().now().to_msg()
        try:
            decode_task(spec)
        except ValueError as err:
            print(f'task_spec: refused, nothing published: {err}', file=sys.stderr)
            return 2
        decision = publish_until_decided(node, spec, args.timeout)
        if decision is None:
            print(f'task_spec: published, but no decision from the dynamics node within '
                  f'{args.timeout} s (see its log)', file=sys.stderr)
            return 1
        accepted, message = decision
        if not accepted:
            print(f'task_spec: {message}', file=sys.stderr)
            return 2
        print(f'task_spec: {message}')
        return 0
    except TimeoutError as err:
        print(f'task_spec: {err}', file=sys.stderr)
        return 1
    except ValueError as err:
        print(f'task_spec: refused, nothing published: {err}', file=sys.stderr)
        return 2
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
