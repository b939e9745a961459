"""
What a user works out before sending a task: start configurations, geometry, set-ups.

The force-loop gains are not among them any more: the dynamics node designs them from
eq. 19-21 at every update (cosmos_control.gains) and reports them in every
/dynamics/coefficients message (cosmos_commander.coefficients reads them off it).

Pure numpy + cosmos_control (no ROS).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
from typing import Tuple

from cosmos_bringup.graph import share_dir
import cosmos_control
import numpy as np


def inverse_kinematics(kin, q0, position, rotation) -> np.ndarray:
    """
    Return q with the contact frame at (position, rotation) in R0, from q0 (to 1e-10).

    The validation's solver (cosmos_control.inverse_kinematics, within the joint limits),
    asked for residuals of 1e-10 m and rad; ValueError when it does not get there.
    """
    result = cosmos_control.inverse_kinematics(kin, q0, position, rotation,
                                               position_tolerance=1e-10,
                                               orientation_tolerance=1e-10)
    if not result.converged:
        raise ValueError(f'inverse kinematics: no convergence to {list(position)} (residual '
                         f'{result.position_error:.3g} m, {result.orientation_error:.3g} rad)')
    return result.q


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def surface_frame(normal) -> Tuple[np.ndarray, np.ndarray]:
    """Return two unit tangents (t1, t2) of a surface with the given normal (R0)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = helper - (helper @ n) * n
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def cylinder_point(center, axis, radius: float, angle: float,
                   along: float = 0.0) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (surface point, outward normal) of a cylinder at ``angle`` from its top line.

    The top line is the one nearest +z0; ``angle`` (rad) turns about ``axis`` (right hand),
    ``along`` (m) moves along the axis from the centre.
    """
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    up = np.array([0.0, 0.0, 1.0]) - a[2] * a
    up /= np.linalg.norm(up)
    side = np.cross(a, up)
    normal = math.cos(angle) * up + math.sin(angle) * side
    return np.asarray(center, dtype=float) + along * a + radius * normal, normal


@dataclass(frozen=True)
class Setup:
    """
    A servo rate with the parameters shipped for it.

    config/cosmos.yaml and, after it, ``params_files`` (names in share/cosmos_bringup/
    config), as a user starts the graph.
    """

    label: str
    servo_hz: float
    params_files: Tuple[str, ...] = ()

    def paths(self) -> Tuple[str, ...]:
        """Return where the params files are installed (they follow config/cosmos.yaml)."""
        return tuple(os.path.join(share_dir(), 'config', f) for f in self.params_files)


#: The paper's 200 Hz servo: config/cosmos.yaml alone.
PAPER_SETUP = Setup('200hz', 200.0)
#: A 1000 Hz servo: config/cosmos_1khz.yaml after it (a 5 ms force loop, k_f ~ 35-50 on the
#: table; motion gains for omega = 50 rad/s; the sensor's cut-off raised to 200 Hz, below
#: the load cells' 250 Hz resonance). What friction coupled into the force loop asks for.
FAST_SETUP = Setup('1000hz_fast', 1000.0, ('cosmos_1khz.yaml',))
