"""
The desired motion of a task specification over time (x_d, xdot_d of eq. 9).

A specification gives the desired pose x_d and twist xdot_d = [v_d; omega_d] (R0) at the
moment it takes effect; the reference then moves on with that constant twist:

    p_d(t) = p_d + v_d t,        R_d(t) = exp([omega_d] t) R_d,

t the time since the specification took effect (s), for the specification's duration T
when it gives one (then the reference holds still at p_d + v_d T, with zero twist). A zero
twist holds the pose; a constant twist is a straight line at constant speed and a rotation
at constant rate about a fixed axis of R0. Along force-controlled directions the motion
part is removed by Omega (eq. 17), so a twist along the force direction (an approach
speed) moves nothing there.
"""

from typing import Tuple

import numpy as np
import pinocchio as pin


def moving_reference(position_d: np.ndarray, rotation_d: np.ndarray, twist_d: np.ndarray,
                     elapsed: float, duration: float = 0.0
                     ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Return (p_d(t), R_d(t), xdot_d(t)) after ``elapsed`` s of the reference (module doc).

    :param position_d: (3,) m, R0; ``rotation_d``: (3, 3), R0 <- desired frame.
    :param twist_d: (6,) [v; omega] in R0, m/s and rad/s.
    :param elapsed: s since the specification took effect (finite, >= 0).
    :param duration: s the twist lasts (> 0), after which the reference holds still; 0: for
        ever.
    """
    elapsed = float(elapsed)
    if not (np.isfinite(elapsed) and elapsed >= 0.0):
        raise ValueError(f'elapsed: must be finite and >= 0 s, got {elapsed!r}')
    if not (np.isfinite(duration) and duration >= 0.0):
        raise ValueError(f'duration: must be finite and >= 0 s, got {duration!r}')
    position_d = np.asarray(position_d, dtype=float)
    rotation_d = np.asarray(rotation_d, dtype=float)
    twist_d = np.asarray(twist_d, dtype=float)
    if twist_d.shape != (6,):
        raise ValueError(f'twist_d: expected shape (6,), got {twist_d.shape}')
    if duration > 0.0 and elapsed >= duration:
        elapsed, twist_now = duration, np.zeros(6)
    else:
        twist_now = twist_d
    position = position_d + twist_d[:3] * elapsed
    if not np.any(twist_d[3:]):
        return position, rotation_d.copy(), twist_now
    return position, pin.exp3(twist_d[3:] * elapsed) @ rotation_d, twist_now
