"""
Build cosmos_interfaces/TaskSpec messages (used by the task_spec command, experiments, tests).

Frames: R0 (base_link). Units: m, rad, N. The force frame's z_f is aligned with the applied
force (paper, section 2).
"""

from __future__ import annotations

import math
import time
from typing import Iterable, Optional, Sequence

from cosmos_control import force_frame_from_normal
from cosmos_interfaces.msg import TaskSpec
from cosmos_nodes.conversions import rotation_to_quaternion_msg
import numpy as np

MODE_NAMES = {'free_motion': TaskSpec.MODE_FREE_MOTION,
              'impact_transition': TaskSpec.MODE_IMPACT_TRANSITION,
              'contact': TaskSpec.MODE_CONTACT}


def _set_vec(msg, values) -> None:
    msg.x, msg.y, msg.z = (float(v) for v in values)


def motion_spec(position: Sequence[float], rotation: np.ndarray,
                twist: Optional[Sequence[float]] = None,
                accel: Optional[Sequence[float]] = None) -> TaskSpec:
    """Free motion to (or along) a contact-frame pose in R0 (eq. 9 with Omega = I)."""
    spec = TaskSpec()
    spec.mode = TaskSpec.MODE_FREE_MOTION
    spec.force_frame.w = spec.moment_frame.w = 1.0
    spec.sigma_f = [1, 1, 1]
    spec.sigma_r = [1, 1, 1]
    _set_vec(spec.pose_d.position, position)
    rotation_to_quaternion_msg(rotation, spec.pose_d.orientation)
    if twist is not None:
        _set_vec(spec.twist_d.linear, twist[:3])
        _set_vec(spec.twist_d.angular, twist[3:])
    if accel is not None:
        _set_vec(spec.accel_d.linear, accel[:3])
        _set_vec(spec.accel_d.angular, accel[3:])
    return spec


def force_spec(newtons: float, direction: Sequence[float], position: Sequence[float],
               rotation: np.ndarray, mode: str = 'contact',
               sigma_f: Sequence[int] = (1, 1, 0),
               twist: Optional[Sequence[float]] = None) -> TaskSpec:
    """
    Apply `newtons` along `direction` (R0), free motion along the other axes of R_f.

    R_f has z_f along `direction`; sigma_f = (1, 1, 0) by default: force control along z_f,
    position control in the plane normal to it, full orientation control.
    """
    direction = np.asarray(direction, dtype=float)
    R_f = force_frame_from_normal(direction, field='direction')
    spec = motion_spec(position, rotation, twist=twist)
    spec.mode = MODE_NAMES[mode]
    rotation_to_quaternion_msg(R_f, spec.force_frame)
    spec.sigma_f = [int(v) for v in sigma_f]
    _set_vec(spec.wrench_d.force, newtons * R_f[:, 2])
    return spec


def with_gains(spec: TaskSpec, gains) -> TaskSpec:
    """Give a specification its own gains (use_gains; every Gains.msg field); return it."""
    spec.use_gains = True
    for name, value in gains.items():
        setattr(spec.gains, name, float(value))
    return spec


# --------------------------------------------------------------- publishing and the decision
def find_decision(statuses: Iterable, stamp_ns: int):
    """
    Return the decision on the message stamped stamp_ns, or None.

    The dynamics node's on a specification, or the task commander's on a command
    (/task_commander/command_status: the same values).

    statuses: the /dynamics/task_status messages received (diagnostic_msgs/DiagnosticStatus;
    level OK = accepted, values 'revision' and 'stamp'). Found by stamp: a restarted
    dynamics node counts its revisions from 1 again, so a revision is no mark to wait past.
    """
    stamp = str(stamp_ns)
    for status in statuses:
        if any(kv.key == 'stamp' and kv.value == stamp for kv in status.values):
            return status
    return None


class Resender:
    """
    Publish a specification again every period_s of wall time while its decision is awaited.

    The dynamics node reads /task_spec volatile, so what reaches it before its reader has
    matched is lost, and a long-lived publisher may count as matched the reader of a
    dynamics node that was killed (until its participant's lease ends). The node decides a
    stamp once and answers a repeat with the same decision (docs/safety.md, 'Kill and restart').
    sent: the caller has just published it (the first send is then due after period_s).
    """

    def __init__(self, pub, spec, period_s: float = 1.0, sent: bool = False) -> None:
        self.pub, self.spec, self.period_s = pub, spec, period_s
        self.last = time.monotonic() if sent else -math.inf

    def poll(self) -> None:
        """Publish now if period_s has passed since the last send."""
        if time.monotonic() - self.last > self.period_s:
            self.pub.publish(self.spec)
            self.last = time.monotonic()
