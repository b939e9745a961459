"""
What a user works out before sending a task: start configurations, geometry, set-ups.

The force-loop gains are not among them any more: the dynamics node designs them from
eq. 19-21 at every update (cosmos_control.gains) and reports them in every
/dynamics/coefficients message; ``gains_in_force`` reads them off it for the reports.

Pure numpy + cosmos_control (no ROS).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Dict, Sequence, Tuple

from cosmos_control import orientation_error
import numpy as np


def gains_in_force(coefficients, direction: Sequence[float]) -> Dict[str, float]:
    """
    Return the force-loop gains a DynamicCoefficients message carries along ``direction``.

    k_f = u^T K_f u and k_vf = u^T K_vf u for the unit u along direction (R0); with designed
    gains also the design: the effective mass along the force axis, k_zf, omega_n, zeta.
    """
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    K_f = np.asarray(coefficients.k_f, dtype=float).reshape(3, 3)
    K_vf = np.asarray(coefficients.k_vf, dtype=float).reshape(3, 3)
    report = {'k_f': float(u @ K_f @ u), 'k_vf': float(u @ K_vf @ u),
              'designed': coefficients.force_gains == coefficients.FORCE_GAINS_DESIGNED}
    if report['designed']:
        report.update({'m_effective': float(max(coefficients.m_effective)),
                       'k_zf': float(coefficients.k_zf), 'omega_n': float(coefficients.omega_n),
                       'zeta': float(coefficients.zeta)})
    return report


def transition_damping_ratio(gains: Dict[str, float]) -> float:
    """Return zeta of eq. 18 on the contact spring: k_vf / (2 sqrt(k_zf / m)) (designed)."""
    return gains['k_vf'] / (2.0 * math.sqrt(gains['k_zf'] / gains['m_effective']))


def inverse_kinematics(kin, q0, position, rotation, iterations: int = 200,
                       tolerance: float = 1e-10) -> np.ndarray:
    """
    Return q with the contact frame at (position, rotation) in R0, by Newton steps from q0.

    ``kin`` is a cosmos_control.OperationalSpaceModel. Raises ValueError when it does not
    converge (out of reach, singular).
    """
    q = np.array(q0, dtype=float)
    err = np.full(6, np.inf)
    for _ in range(iterations):
        p, R = kin.contact_pose(q)
        err = np.r_[p - np.asarray(position, dtype=float), orientation_error(R, rotation)]
        if np.linalg.norm(err) < tolerance:
            return q
        J0 = kin.compute(q).J0
        step = np.linalg.lstsq(J0, err, rcond=None)[0]
        scale = min(1.0, 0.2 / max(1e-12, float(np.abs(step).max())))  # <= 0.2 rad a step
        q = q - scale * step
    raise ValueError(f'inverse kinematics: no convergence to {list(position)} '
                     f'(residual {np.linalg.norm(err):.3g})')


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


def coupled_force_error(Lambda0_inv: np.ndarray, u, f_tangential, k_f: float) -> float:
    """
    Return the steady normal-force error N - N_d (N) that a tangential force causes.

    Along the force direction u (unit, R0) the decoupled end effector of eq. 17 / 22
    accelerates by u^T Lambda0^-1 (Omega_tilde F_a* - F_c); a tangential contact force f_t
    (friction, applied by the tip, R0) enters through the off-diagonal u^T Lambda0^-1 f_t.
    At rest along u, (1 + k_f)(N_d - N) u^T Lambda0^-1 u = u^T Lambda0^-1 f_t, so

        N - N_d = -(u^T Lambda0^-1 f_t) / ((u^T Lambda0^-1 u) (1 + k_f)).

    On the PUMA with its 0.2 m finger a force along the table turns the wrist, so this
    coupling can exceed the normal direction's own mobility (ratio ~2 at the sliding start).
    """
    u = np.asarray(u, dtype=float)
    u = u / np.linalg.norm(u)
    Li = np.asarray(Lambda0_inv, dtype=float)[:3, :3]
    return -float(u @ Li @ np.asarray(f_tangential, dtype=float)) / (
        float(u @ Li @ u) * (1.0 + k_f))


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
        import os

        from cosmos_bringup.graph import share_dir
        return tuple(os.path.join(share_dir(), 'config', f) for f in self.params_files)


#: The paper's 200 Hz servo: config/cosmos.yaml alone.
PAPER_SETUP = Setup('200hz', 200.0)
#: A 1000 Hz servo: config/cosmos_1khz.yaml after it (a 5 ms force loop, k_f ~ 35-50 on the
#: table; motion gains for omega = 50 rad/s; the sensor's cut-off raised to 200 Hz, below
#: the load cells' 250 Hz resonance). What friction coupled into the force loop asks for.
FAST_SETUP = Setup('1000hz_fast', 1000.0, ('cosmos_1khz.yaml',))
