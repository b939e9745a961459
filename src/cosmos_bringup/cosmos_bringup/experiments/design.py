"""
What a user works out before sending a task: force-loop gains, start configurations.

Gains (paper, section 6, eq. 19-21): along the force direction z_f the decoupled end effector
on the finger sensor and the surface is a mass on a spring, k_zf = (1/k_s + 1/k_e)^-1. The
paper designs with m_zf = u^T Lambda u (eq. 20); under the unified law of eq. 17 the force
term is not premultiplied by Lambda0, so the loop really sees the effective mass
1 / (u^T Lambda0^-1 u) (cosmos_control.gain_design). The gains here are designed with that
effective mass (eq. 20's m_zf is reported next to it): k_f = omega_n^2 m / k_zf - 1,
k_vf = 2 zeta omega_n, omega_n from the wanted 10-90 % rise time of the model.

Pure numpy + cosmos_control (no ROS).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import math
from typing import Dict, Optional, Tuple

from cosmos_control import (effective_mass, k_zf, m_zf, omega_n_for_rise_time,
                            orientation_error, rise_time_10_90)
import numpy as np

#: Motion gains (eq. 9) of config/cosmos.yaml, used in every task that carries gains.
MOTION_GAINS = {'kp_position': 400.0, 'kv_position': 40.0, 'kp_orientation': 400.0,
                'kv_orientation': 40.0, 'k_m': 1.0, 'k_vm': 40.0}
#: Design targets of the force loop: a model rise time with margin under the paper's 18 ms,
#: and zeta = 0.7 (4.6 % overshoot in the model; the environment's damping adds more).
RISE_TIME_S = 0.015
ZETA = 0.7
#: The smallest k_f the task message accepts (gains must be > 0).
K_F_MIN = 0.01


@dataclass(frozen=True)
class ForceDesign:
    """Force-loop gains for one direction and environment (module docstring); SI units."""

    k_s: float              # N/m, finger load-cell stiffness
    k_e: float              # N/m, environment stiffness along z_f
    k_zf: float             # N/m, eq. 20
    m_zf_eq20: float        # kg, u^T Lambda0 u (eq. 20, reported)
    m_effective: float      # kg, 1 / (u^T Lambda0^-1 u) (used)
    omega_n: float          # rad/s of the designed loop
    zeta: float
    k_f: float
    k_vf: float             # 1/s
    model_rise_time_s: float
    limited: bool           # True: k_f was raised to K_F_MIN (omega_n then higher)
    accel_limited: bool = False   # True: omega_n lowered for the acceleration limit

    def as_dict(self) -> Dict[str, float]:
        return {k: (bool(v) if isinstance(v, bool) else float(v))
                for k, v in asdict(self).items()}

    def gains(self) -> Dict[str, float]:
        """All eight Gains fields of a TaskSpec."""
        return {**MOTION_GAINS, 'k_f': self.k_f, 'k_vf': self.k_vf}


def design_force_gains(Lambda0: np.ndarray, Lambda0_inv: np.ndarray, direction,
                       k_s: float, k_e: float, rise_time_s: float = RISE_TIME_S,
                       zeta: float = ZETA, accel_limit_mps2: Optional[float] = None,
                       force_step_n: float = 10.0) -> ForceDesign:
    """
    Return k_f, k_vf placing the force loop along ``direction`` (R0) at the wanted rise time.

    When the open loop is already faster than the design (k_f would be <= 0), k_f is
    K_F_MIN and omega_n follows from it (``limited``). With ``accel_limit_mps2``, omega_n
    is at most sqrt(a_max k_zf / force_step_n): a force step df on a spring k_zf needs a
    travel df / k_zf, and a loop at omega_n asks for accelerations of about
    omega_n^2 df / k_zf to make it; on a soft surface the designed rise time would ask for
    more than the actuators give (``accel_limited``).
    """
    m_eq20 = m_zf(Lambda0, direction)
    m_eff = effective_mass(Lambda0_inv, direction)
    k = k_zf(k_s, k_e)
    omega_n = omega_n_for_rise_time(rise_time_s, zeta)
    accel_limited = False
    if accel_limit_mps2 is not None:
        omega_max = math.sqrt(accel_limit_mps2 * k / force_step_n)
        if omega_max < omega_n:
            omega_n, accel_limited = omega_max, True
    k_f = omega_n ** 2 * m_eff / k - 1.0
    limited = k_f < K_F_MIN
    if limited:
        k_f = K_F_MIN
        omega_n = math.sqrt(k * (1.0 + k_f) / m_eff)
    return ForceDesign(k_s, k_e, k, m_eq20, m_eff, omega_n, zeta, k_f, 2.0 * zeta * omega_n,
                       rise_time_10_90(omega_n, zeta), limited, accel_limited)


def transition_damping_ratio(design: ForceDesign) -> float:
    """Return zeta of eq. 18 on the contact spring: k_vf / (2 sqrt(k_zf / m))."""
    return design.k_vf / (2.0 * math.sqrt(design.k_zf / design.m_effective))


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


def config_value(params: dict, key: str, default: Optional[float] = None):
    """Return params[key] or default; KeyError naming the key when neither exists."""
    if key in params:
        return params[key]
    if default is None:
        raise KeyError(f'config/cosmos.yaml has no {key!r}')
    return default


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
    A servo rate with the gains and sensor filter chosen for it.

    rise_time_s: force-loop design (design_force_gains); kp_motion, kv_motion: eq. 9 gains
    of translation and rotation (1/s^2, 1/s); cutoff_hz: the force sensor's low-pass.
    """

    label: str
    servo_hz: float
    rise_time_s: float
    kp_motion: float
    kv_motion: float
    cutoff_hz: float

    def overrides(self) -> Dict[str, Dict[str, float]]:
        """Return the CosmosGraph overrides: the shared rates and the sensor cut-off."""
        return {'/**': {'servo_rate_hz': self.servo_hz,
                        'dynamics_rate_hz': min(100.0, self.servo_hz)},
                'force_sensor': {'cutoff_hz': self.cutoff_hz}}

    def gains(self, design: ForceDesign) -> Dict[str, float]:
        return {**design.gains(), 'kp_position': self.kp_motion, 'kv_position': self.kv_motion,
                'kp_orientation': self.kp_motion, 'kv_orientation': self.kv_motion}


#: The paper's 200 Hz servo with config/cosmos.yaml's motion gains and sensor filter.
PAPER_SETUP = Setup('200hz', 200.0, RISE_TIME_S, 400.0, 40.0, 60.0)
#: A 1000 Hz servo: a 6 ms force loop (k_f ~ 25-35 on the table), motion gains for
#: omega = 50 rad/s, the sensor cut-off raised to 200 Hz (below the load cells' 250 Hz
#: resonance). What friction coupled into the force loop (sliding) asks for.
FAST_SETUP = Setup('1000hz_fast', 1000.0, 0.006, 2500.0, 100.0, 200.0)
