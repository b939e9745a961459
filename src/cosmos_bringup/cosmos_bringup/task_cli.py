"""
task_spec: publish a task specification (cosmos_interfaces/TaskSpec) from the command line.

    task_spec move --position 0.55 -0.15 0.30 [--rpy 3.1416 0 0]
    task_spec force --newtons 10 --direction 0 0 -1 [--free 1 1 0] [--mode contact]
    task_spec mode impact_transition|contact|free_motion

Frames: R0 (base_link), metres, radians, newtons. The specification is checked with the same
validation the dynamics node applies before anything is published; a bad one is refused
with the field, the value and the limit, and nothing is sent. 'force' and 'mode' start from
the specification in force (read from /dynamics/coefficients) so the rest of it is kept.

Exit status: 0 accepted by the dynamics node (its decision on /dynamics/task_status is
printed); 2 refused here or rejected by the node (the reason is printed); 1 no graph or no
decision within --timeout.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import List, Optional

import numpy as np

MODE_NAMES = {'free_motion': 0, 'impact_transition': 1, 'contact': 2}


def _rotation_from_rpy(rpy) -> np.ndarray:
    import pinocchio as pin
    return pin.rpy.rpyToMatrix(*[float(v) for v in rpy])


def _quat_msg(R, msg) -> None:
    from cosmos_nodes.conversions import rotation_to_quaternion_msg
    rotation_to_quaternion_msg(R, msg)


def force_frame_from_direction(direction) -> np.ndarray:
    """Return an R_f whose z_f is the given direction (eq. 3: z_f aligned with f_d)."""
    from cosmos_control import force_frame_from_normal
    return force_frame_from_normal(np.asarray(direction, dtype=float), field='--direction')


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='task_spec', description='Publish a COSMOS task specification on /task_spec '
        '(frames: R0 = base_link; SI units). The specification is validated before it is sent.',
        epilog='Exit status: 0 accepted; 2 refused or rejected (the reason is printed); 1 no '
        'graph or no decision within --timeout.')
    sub = parser.add_subparsers(dest='command', required=True)

    move = sub.add_parser('move', help='free motion to a finger-tip pose')
    move.add_argument('--position', nargs=3, type=float, required=True, metavar=('X', 'Y', 'Z'),
                      help='contact-point position in R0, m')
    move.add_argument('--rpy', nargs=3, type=float, default=None, metavar=('R', 'P', 'Y'),
                      help='orientation in R0 as roll, pitch, yaw (rad); default: keep the '
                      'current desired orientation')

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
    force.add_argument('--approach-speed', type=float, default=0.05,
                       help='impact_transition: speed towards the surface along the force '
                       'direction before contact, m/s (default 0.05)')
    force.add_argument('--position', nargs=3, type=float, default=None,
                       metavar=('X', 'Y', 'Z'),
                       help='desired position for the free directions (default: current)')

    mode = sub.add_parser('mode', help='switch mode, keeping the rest of the specification')
    mode.add_argument('mode', choices=sorted(MODE_NAMES))

    for p in (move, force, mode):
        p.add_argument('--timeout', type=float, default=10.0,
                       help='seconds to wait for the graph (default 10)')
    return parser


def current_task(node, timeout: float):
    """Return the specification in force and the tip pose, from /dynamics/coefficients."""
    import rclpy
    from cosmos_interfaces.msg import DynamicCoefficients
    from cosmos_nodes.common import CONTROL_QOS
    got: List = []
    sub = node.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                   got.append, CONTROL_QOS)
    deadline = time.monotonic() + timeout
    while not got and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_subscription(sub)
    if not got:
        raise TimeoutError(f'no /dynamics/coefficients within {timeout} s: is the graph up?')
    return got[-1]


def publish_until_decided(node, spec, timeout: float, republish_s: float = 1.0):
    """
    Publish `spec` until the dynamics node decides it; return (accepted, message) or None.

    The decision is the /dynamics/task_status entry carrying the specification's stamp;
    the same specification (same stamp) goes out again every republish_s until it comes
    (specs.Resender: the dynamics node reads /task_spec volatile).
    """
    import rclpy
    from cosmos_bringup.specs import find_decision, Resender
    from cosmos_interfaces.msg import TaskSpec
    from cosmos_nodes.common import stamp_to_ns, STATUS_QOS, TASK_QOS
    from diagnostic_msgs.msg import DiagnosticStatus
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


def make_spec(args, coeffs) -> 'object':
    from cosmos_interfaces.msg import TaskSpec
    spec = TaskSpec() if coeffs is None else coeffs.task
    if args.command == 'move':
        spec.mode = MODE_NAMES['free_motion']
        spec.pose_d.position.x, spec.pose_d.position.y, spec.pose_d.position.z = args.position
        if args.rpy is not None:
            _quat_msg(_rotation_from_rpy(args.rpy), spec.pose_d.orientation)
        spec.sigma_f = [1, 1, 1]
        spec.sigma_r = [1, 1, 1]
        spec.wrench_d.force.x = spec.wrench_d.force.y = spec.wrench_d.force.z = 0.0
    elif args.command == 'force':
        direction = np.asarray(args.direction, dtype=float)
        R_f = force_frame_from_direction(direction)
        if not math.isfinite(args.newtons):
            raise ValueError(f'--newtons = {args.newtons}: must be finite')
        f = args.newtons * direction / np.linalg.norm(direction)
        spec.mode = MODE_NAMES[args.mode]
        _quat_msg(R_f, spec.force_frame)
        spec.sigma_f = [int(v) for v in args.free]
        spec.wrench_d.force.x, spec.wrench_d.force.y, spec.wrench_d.force.z = (float(v) for v in f)
        if args.position is not None:
            (spec.pose_d.position.x, spec.pose_d.position.y,
             spec.pose_d.position.z) = args.position
        v = args.approach_speed * f / np.linalg.norm(f) if args.mode == 'impact_transition' \
            else np.zeros(3)
        spec.twist_d.linear.x, spec.twist_d.linear.y, spec.twist_d.linear.z = (float(c) for c in v)
    else:
        spec.mode = MODE_NAMES[args.mode]
    return spec


def main(argv: Optional[List[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.timeout <= 0:
        parser.error(f'--timeout {args.timeout}: must be > 0')
    if args.command == 'force':
        bad = [v for v in args.free if v not in (0, 1)]
        if bad:
            parser.error(f'--free {args.free}: flags must be 0 or 1')
        if not np.all(np.isfinite(args.direction)) or np.linalg.norm(args.direction) < 1e-9:
            parser.error(f'--direction {args.direction}: must be a finite non-zero vector')
        if not (math.isfinite(args.newtons) and 0.0 <= args.newtons <= 100.0):
            parser.error(f'--newtons {args.newtons}: must be between 0 and 100 N')
        if not (math.isfinite(args.approach_speed) and 0.0 < args.approach_speed <= 0.5):
            parser.error(f'--approach-speed {args.approach_speed}: must be in (0, 0.5] m/s')

    import rclpy
    from cosmos_nodes.conversions import decode_task

    rclpy.init()
    node = rclpy.create_node('task_spec_cli')
    try:
        coeffs = current_task(node, args.timeout)
        spec = make_spec(args, coeffs)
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
