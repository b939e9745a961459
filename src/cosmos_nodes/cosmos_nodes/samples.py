"""
Checks of received samples (pure: messages are read by their fields, no rclpy).

Every subscriber checks what it receives on arrival (docs/safety.md, 'Input checks'); a bad
sample is dropped and counted, and the reason names the field, the value and the limit.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

from cosmos_nodes.lockstep import stamp_to_ns


def joint_state_problem(msg, last, names: Sequence[str]) -> Optional[str]:
    """
    Return why a sensor_msgs/JointState is unacceptable, or None.

    Names and order must be ``names`` (the robot's arm joints), position and velocity one
    finite value per joint, and the stamp must not go backwards from ``last`` (the previous
    accepted one, or None).
    """
    if list(msg.name) != list(names):
        return f'name = {list(msg.name)}: expected {list(names)}'
    for field in ('position', 'velocity'):
        values = getattr(msg, field)
        if len(values) != len(names):
            return f'{field} has {len(values)} values: expected {len(names)}'
        if not all(math.isfinite(v) for v in values):
            return f'{field} = {list(values)}: not finite'
    if last is not None and stamp_to_ns(msg.header.stamp) < stamp_to_ns(last.header.stamp):
        return (f'stamp {stamp_to_ns(msg.header.stamp) * 1e-9:.3f} s goes backwards (last '
                f'{stamp_to_ns(last.header.stamp) * 1e-9:.3f} s)')
    return None
