"""
What a /dynamics/coefficients message tells a user: the gains in force and their design.

Every update carries the gains the servos apply (the task's own, or the dynamics node's with
K_f and K_vf designed from eq. 19-21 at that configuration) and the design behind them
(cosmos_interfaces/DynamicCoefficients). Pure: the message is read by its fields.
"""

from __future__ import annotations

import math
from typing import Dict, Sequence

from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np


def lambda0_inverse(coefficients) -> np.ndarray:
    """Return Lambda0^-1 (6 x 6, R0) of a message: the dynamics node's model at its q."""
    return np.linalg.inv(np.reshape(np.asarray(coefficients.lambda0, dtype=float), (6, 6)))


def latest_at(messages, t_ns: int):
    """Return the last of the coefficients ``messages`` stamped at or before t_ns (sim ns)."""
    return max((m for m in messages if stamp_to_ns(m.header.stamp) <= t_ns),
               key=lambda m: stamp_to_ns(m.header.stamp))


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
