"""
Drive the task commander (cosmos_nodes.commander_node) from Python: pose, wrench, path.

    client = CommanderClient(node)              # any rclpy node of one's own
    client.pose([0.55, -0.15, 0.30], rotation)   # -> (accepted, message)
    client.wrench([0, 0, -5])                     # press 5 N down (R0)
    client.path(points, rotations)                # follow it, keeping the wrench
    client.wait_idle(timeout)                     # the commander's last ~/status

Messages are the commander's standard ones (geometry_msgs/PoseStamped, WrenchStamped,
nav_msgs/Path) in base_link (R0) unless a frame of the robot's model is given; every call
stamps its message and waits for the commander's decision on it (~/command_status, found by
stamp). ``load_path_file`` reads the YAML path files of ``task_spec path --file``.

Frames: R0 (base_link) unless ``frame`` says otherwise. Units: m, rad, N, N m, s.
"""

from __future__ import annotations

import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from cosmos_commander.specs import find_decision
from cosmos_nodes.conversions import rotation_to_quaternion_msg
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.topics import STATUS_QOS
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Path
import numpy as np
import pinocchio as pin
import rclpy
import yaml

COMMANDER = '/task_commander'


def _point(msg, values) -> None:
    msg.x, msg.y, msg.z = (float(v) for v in values)


def pose_msg(position: Sequence[float], rotation: np.ndarray, frame: str = 'base_link'):
    """Return a geometry_msgs/PoseStamped of a contact-frame pose (``frame``; m)."""
    msg = PoseStamped()
    msg.header.frame_id = frame
    _point(msg.pose.position, position)
    rotation_to_quaternion_msg(np.asarray(rotation, dtype=float), msg.pose.orientation)
    return msg


def wrench_msg(force: Sequence[float], torque: Sequence[float] = (0.0, 0.0, 0.0),
               frame: str = 'base_link'):
    """Return a geometry_msgs/WrenchStamped: the wrench the finger applies (N, N m)."""
    msg = WrenchStamped()
    msg.header.frame_id = frame
    _point(msg.wrench.force, force)
    _point(msg.wrench.torque, torque)
    return msg


def path_msg(positions: Sequence[Sequence[float]], rotations: Sequence[np.ndarray],
             times: Optional[Sequence[float]] = None, frame: str = 'base_link'):
    """
    Return a nav_msgs/Path of contact-frame poses (``frame``; m).

    ``times``: each pose's time from the first, s (its stamp; None: all zero, the commander
    goes at its speed_mps).
    """
    msg = Path()
    msg.header.frame_id = frame
    for i, (p, R) in enumerate(zip(positions, rotations)):
        stamped = PoseStamped()
        stamped.header.frame_id = frame
        if times is not None:
            # a stamp of 0 means "not timed": the first pose is at 1 s, the others after it
            t = 1.0 + float(times[i]) - float(times[0])
            stamped.header.stamp.sec = int(t)
            stamped.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
        _point(stamped.pose.position, p)
        rotation_to_quaternion_msg(np.asarray(R, dtype=float), stamped.pose.orientation)
        msg.poses.append(stamped)
    return msg


def load_path_file(path: str, default_rotation: np.ndarray):
    """
    Read a path file (YAML); return (positions, rotations, times or None, frame).

    Format::

        frame_id: base_link            # optional (default base_link)
        poses:                         # each [x, y, z], or a mapping
          - [0.55, -0.15, 0.25]
          - {position: [0.56, -0.15, 0.25], rpy: [3.1416, 0, 0], t: 0.5}

    ``t`` (s from the first pose) on every pose or on none; ``rpy`` (roll, pitch, yaw, rad)
    defaults to ``default_rotation``. ValueError names the file, the entry and the value.
    """
    with open(path) as f:
        data = yaml.safe_load(f)
    if not isinstance(data, dict) or not isinstance(data.get('poses'), list) \
            or not data['poses']:
        raise ValueError(f'{path}: expected a mapping with a non-empty list "poses"')
    positions, rotations, times = [], [], []
    for i, entry in enumerate(data['poses']):
        where = f'{path}: poses[{i}]'
        if not isinstance(entry, dict):
            entry = {'position': entry}
        unknown = set(entry) - {'position', 'rpy', 't'}
        if unknown:
            raise ValueError(f'{where}: unknown keys {sorted(unknown)} (position, rpy, t)')
        try:
            p = np.asarray(entry.get('position'), dtype=float)
        except (TypeError, ValueError):
            p = np.zeros(0)
        if p.shape != (3,) or not np.isfinite(p).all():
            raise ValueError(f'{where}.position = {entry.get("position")!r}: expected 3 '
                             'finite numbers (m)')
        positions.append(p)
        rpy = entry.get('rpy')
        if rpy is None:
            rotations.append(np.asarray(default_rotation, dtype=float))
        else:
            r = np.asarray(rpy, dtype=float)
            if r.shape != (3,) or not np.isfinite(r).all():
                raise ValueError(f'{where}.rpy = {rpy!r}: expected 3 finite angles (rad)')
            rotations.append(pin.rpy.rpyToMatrix(*r))
        times.append(entry.get('t'))
    given = [t is not None for t in times]
    if any(given) and not all(given):
        raise ValueError(f'{path}: t is given on {sum(given)} of {len(times)} poses: on every '
                         'pose or on none')
    frame = str(data.get('frame_id', 'base_link'))
    return positions, rotations, ([float(t) for t in times] if all(given) else None), frame


class CommanderClient:
    """Publish commands to the task commander and wait for its answers (module doc)."""

    def __init__(self, node, spin: Optional[Callable[[float], None]] = None,
                 namespace: str = COMMANDER) -> None:
        """
        ``node``: an rclpy node; ``spin(seconds)``: how to spin it (default spin_once).

        The publishers and the readers of ~/command_status and ~/status are made here.
        """
        self.node = node
        self._spin = spin or (lambda s: rclpy.spin_once(node, timeout_sec=s))
        self.decisions: List = []
        self.statuses: List = []
        self.publishers = {
            'target_pose': node.create_publisher(PoseStamped, f'{namespace}/target_pose',
                                                 STATUS_QOS),
            'target_wrench': node.create_publisher(WrenchStamped,
                                                   f'{namespace}/target_wrench', STATUS_QOS),
            'path': node.create_publisher(Path, f'{namespace}/path', STATUS_QOS)}
        node.create_subscription(DiagnosticStatus, f'{namespace}/command_status',
                                 self.decisions.append, STATUS_QOS)
        node.create_subscription(DiagnosticStatus, f'{namespace}/status',
                                 self.statuses.append, STATUS_QOS)

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        """Spin until ``predicate`` holds (True) or ``timeout`` s of wall time pass."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                return False
            self._spin(0.02)
        return True

    def send(self, command: str, msg, timeout: float = 10.0) -> Optional[Tuple[bool, str]]:
        """
        Stamp ``msg``, publish it on the commander's ``command`` topic, await the decision.

        Returns (accepted, message), or None when the commander did not answer within
        ``timeout`` s (no commander, or no graph).
        """
        pub = self.publishers[command]
        if not self.spin_until(lambda: pub.get_subscription_count() > 0, timeout):
            return None
        msg.header.stamp = self.node.get_clock().now().to_msg()
        stamp = stamp_to_ns(msg.header.stamp)
        pub.publish(msg)
        found: List = []

        def decided() -> bool:
            found[:] = [find_decision(self.decisions, stamp)]
            return found[0] is not None
        if not self.spin_until(decided, timeout):
            return None
        return found[0].level == DiagnosticStatus.OK, found[0].message

    def pose(self, position, rotation, frame: str = 'base_link', timeout: float = 10.0):
        """Move the contact frame to a pose in free motion (``send``'s answer)."""
        return self.send('target_pose', pose_msg(position, rotation, frame), timeout)

    def wrench(self, force, torque=(0.0, 0.0, 0.0), frame: str = 'base_link',
               timeout: float = 10.0):
        """Press with a force and moment (approaching the surface first if not in contact)."""
        return self.send('target_wrench', wrench_msg(force, torque, frame), timeout)

    def path(self, positions, rotations, times=None, frame: str = 'base_link',
             timeout: float = 10.0):
        """Follow a path keeping the wrench in force (``send``'s answer)."""
        return self.send('path', path_msg(positions, rotations, times, frame), timeout)

    def latest_status(self) -> Dict[str, str]:
        """Return the commander's latest ~/status as {key: value} (message: 'state')."""
        if not self.statuses:
            return {}
        status = self.statuses[-1]
        return {'state': status.message, **{kv.key: kv.value for kv in status.values}}

    def wait_idle(self, timeout: float) -> Optional[Dict[str, str]]:
        """
        Wait until the commander's motion ends; return its last status (None: timeout).

        The status a motion ends with is 'idle' with that motion's figures (key 'command');
        its 'last_result' says how it ended ('...: done' when it was carried out).
        """
        first = len(self.statuses)
        ended: List = []

        def done() -> bool:
            ended[:] = [s for s in self.statuses[first:] if s.message == 'idle'
                        and any(kv.key == 'command' for kv in s.values)]
            return bool(ended)
        if not self.spin_until(done, timeout):
            return None
        return {'state': ended[0].message, **{kv.key: kv.value for kv in ended[0].values}}
