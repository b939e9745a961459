"""
Checks of received samples' values (pure: messages are read by their fields, no rclpy).

Every subscriber checks what it receives on arrival (docs/safety.md, 'Input checks'); a bad
sample is dropped and counted, and the reason names the field, the value and the limit.
Stamps are judged by cosmos_nodes.inputs (StampRule), values here.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

#: rad: how far past a position limit a joint state may report a joint. The drive holds
#: before a joint reaches its limit margin and the plant's limit stops it; a joint reported
#: further out than this did not come from the arm.
POSITION_SLACK_RAD = 0.5
#: A joint state may report at most this many times a joint's velocity limit: the drive
#: holds before a joint passes its limit (impacts have thrown joints to 1.8 times theirs).
VELOCITY_SLACK = 10.0


class JointStateCheck:
    """
    The values of a sensor_msgs/JointState: the arm's joints, finite, physically possible.

    :param names: the arm's joints, in order (every JointState of the graph names them).
    :param lower, upper: (n,) position limits, rad (the URDF's; +-inf for none).
    :param velocity_limit: (n,) rad/s (the URDF's; inf for none).
    """

    def __init__(self, names: Sequence[str], lower, upper, velocity_limit) -> None:
        self.names = list(names)
        self.lower = np.asarray(lower, dtype=float) - POSITION_SLACK_RAD
        self.upper = np.asarray(upper, dtype=float) + POSITION_SLACK_RAD
        self.speed = VELOCITY_SLACK * np.asarray(velocity_limit, dtype=float)
        self._bounds = (tuple(self.lower.tolist()), tuple(self.upper.tolist()),
                        tuple(self.speed.tolist()))

    @classmethod
    def of(cls, model) -> 'JointStateCheck':
        """Build the check from a Pinocchio model (names, limits: the URDF's)."""
        return cls(tuple(model.names[1:]), model.lowerPositionLimit, model.upperPositionLimit,
                   model.velocityLimit)

    def problem(self, msg) -> Optional[str]:
        """Return why a JointState's names or values are unacceptable, or None."""
        if list(msg.name) != self.names:
            return f'name = {list(msg.name)}: expected {self.names}'
        n = len(self.names)
        for field in ('position', 'velocity'):
            length = len(getattr(msg, field))
            if length != n:
                return f'{field} has {length} values: expected {n}'
        if self._within(msg.position, msg.velocity):
            return None
        q, qd = values = np.array((msg.position, msg.velocity), dtype=float)
        for field, row in zip(('position', 'velocity'), values):
            if not np.isfinite(row).all():
                return f'{field} = {row.tolist()}: not finite'
        outside = (q < self.lower) | (q > self.upper)
        if outside.any():
            i = int(np.argmax(outside))
            return (f"position[{i}] = {q[i]:.6g} rad: beyond {self.names[i]}'s limits "
                    f'[{self.lower[i] + POSITION_SLACK_RAD:.4g}, '
                    f'{self.upper[i] - POSITION_SLACK_RAD:.4g}] by more than '
                    f'{POSITION_SLACK_RAD} rad')
        i = int(np.argmax(np.abs(qd) > self.speed))
        return (f'velocity[{i}] = {qd[i]:.6g} rad/s: more than {VELOCITY_SLACK:g} '
                f"times {self.names[i]}'s limit {self.speed[i] / VELOCITY_SLACK:.4g} rad/s")

    def jump_problem(self, position, ticks: int, previous, period_s: float) -> Optional[str]:
        """
        Return why a joint state cannot follow the last one taken, or None.

        A joint cannot move further between two joint states than the largest speed a
        joint state may report (``problem``) carries it in the ticks between their stamps
        (``ticks`` >= 1): a state that jumps further did not come from the arm.
        ``previous``: the positions of the last state taken (rad), or None (nothing to
        follow: the first state, or one after a re-arm).
        """
        if previous is None:
            return None
        reach = self._bounds[2]
        step = max(1, ticks) * period_s
        for i, (x, x0, speed) in enumerate(zip(position, previous, reach)):
            if abs(x - x0) > speed * step:
                return (f'position[{i}] = {x:.6g} rad: {abs(x - x0):.4g} rad from the last '
                        f'joint state taken ({x0:.6g} rad, {max(1, ticks)} tick(s) before), '
                        f"more than {VELOCITY_SLACK:g} times {self.names[i]}'s limit "
                        f'{speed / VELOCITY_SLACK:.4g} rad/s can move it')
        return None

    def _within(self, position, velocity) -> bool:
        # Plain Python on six floats: a fifth of numpy's cost per call (every tick, every
        # node); a NaN fails every comparison.
        for x, low, high in zip(position, self._bounds[0], self._bounds[1]):
            if not low <= x <= high:
                return False
        for x, speed in zip(velocity, self._bounds[2]):
            if not -speed <= x <= speed:
                return False
        return True
