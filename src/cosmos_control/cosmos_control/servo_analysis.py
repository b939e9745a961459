"""
What the eq. 9 servo does with a set of gains: peak speed of a step, stability when sampled.

Eq. 9 on the decoupled end effector of eq. 14 (a unit mass per direction) is, along one
direction with the error x - x_d,

    xddot = F* = xddot_d - k_p (x - x_d) - k_v (xdot - xdot_d),

k_p in 1/s^2 and k_v in 1/s (m or rad: the same law per translation or rotation block).
The task validation uses ``peak_speed`` to bound the speed the servo reaches moving to a
first target, and ``check_sampled_gains`` to refuse gains the servo period cannot hold;
the dynamics node checks its own parameters with ``check_sampled_gains`` too.
"""

import math
from typing import Mapping

import numpy as np

#: Gain pairs of Gains.msg checked for a stable sampled servo: (stiffness k_p, damping k_v);
#: None: a damping-only loop (the force directions' K_vf of eq. 16, 18; K_vm likewise).
SAMPLED_PAIRS = (('kp_position', 'kv_position'), ('kp_orientation', 'kv_orientation'),
                 (None, 'k_vf'), (None, 'k_vm'))


def peak_speed(distance: float, kp: float, kv: float) -> float:
    """
    Return the peak speed of the eq. 9 servo moving a unit mass by a step ``distance``.

    Eq. 9 with the decoupled unit-mass end effector (xddot = F*, eq. 14) and a target x_d
    stepped by d at rest (xdot_d = xddot_d = 0) is, along the step direction,

        xddot = -kv xdot - kp (x - d),    x(0) = 0, xdot(0) = 0,

    with omega_n = sqrt(kp), zeta = kv / (2 sqrt(kp)). Its speed v(t) rises from 0 and
    reaches its largest value where dv/dt = 0 for the first time:

    - under-damped, zeta < 1: v = d omega_n / s e^(-zeta omega_n t) sin(s omega_n t),
      s = sqrt(1 - zeta^2); the peak is at s omega_n t = arccos(zeta) and
      v_peak = d omega_n exp(-zeta arccos(zeta) / s)  (= d omega_n for zeta = 0);
    - critically damped, zeta = 1: v = d omega_n^2 t e^(-omega_n t), the peak is at
      t = 1/omega_n and v_peak = d omega_n / e = d sqrt(kp) / e;
    - over-damped, zeta > 1: v = d omega_n / s e^(-zeta omega_n t) sinh(s omega_n t),
      s = sqrt(zeta^2 - 1); the peak is at s omega_n t = arccosh(zeta) and
      v_peak = d omega_n exp(-zeta arccosh(zeta) / s)  (-> d kp / kv for zeta >> 1).

    Both exponents tend to -1 as zeta -> 1, so v_peak is continuous in the gains.

    :param distance: |d| (m for translation, rad for a fixed-axis rotation); >= 0.
    :param kp: k_p of eq. 9, 1/s^2; ``kv``: k_v, 1/s; both > 0.
    :returns: the peak speed (m/s or rad/s), >= 0.
    """
    distance, kp, kv = float(distance), float(kp), float(kv)
    if not (math.isfinite(distance) and distance >= 0.0):
        raise ValueError(f'distance = {distance!r}: must be a finite number >= 0')
    for name, value in (('kp', kp), ('kv', kv)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f'{name} = {value!r}: must be a finite number > 0')
    omega_n = math.sqrt(kp)
    zeta = kv / (2.0 * omega_n)
    if abs(zeta - 1.0) < 1e-7:   # the closed forms lose digits there; error O(|zeta - 1|)
        exponent = -1.0
    elif zeta < 1.0:
        exponent = -zeta * math.acos(zeta) / math.sqrt(1.0 - zeta * zeta)
    else:
        exponent = -zeta * math.acosh(zeta) / math.sqrt(zeta * zeta - 1.0)
    return distance * omega_n * math.exp(exponent)


def sampled_servo_radius(kp: float, kv: float, period: float) -> float:
    """
    Return the spectral radius of the eq. 9 servo on the decoupled unit mass, sampled.

    xdd = F* = -kp x - kv xd (eq. 9 with k_p = kp in 1/s^2, k_v = kv in 1/s), computed from
    the state at t_k and held over one period T in s (zero-order hold):
    x_{k+1} = x_k + T xd_k + T^2 / 2 F*_k, xd_{k+1} = xd_k + T F*_k. Stable (every error
    decays) when the radius is < 1. kp = 0 is a pure damping loop (the force directions'
    K_vf of eq. 18 / 22): stable when kv T < 2.
    """
    T = float(period)
    A = np.array([[1.0 - 0.5 * T * T * kp, T - 0.5 * T * T * kv],
                  [-T * kp, 1.0 - T * kv]])
    if kp == 0.0:
        return abs(1.0 - T * kv)
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def check_sampled_gains(gains: Mapping, period: float, field: str) -> None:
    """
    Raise ValueError unless every gain pair gives a stable sampled servo at ``period``.

    ``gains``: any of the Gains.msg names (missing pairs are skipped; ``SAMPLED_PAIRS``);
    ``period``: the servo period T, s; ``field`` names the input in the message, e.g.
    'task_spec.gains' or 'parameter'.
    """
    for kp_name, kv_name in SAMPLED_PAIRS:
        if kv_name not in gains or (kp_name is not None and kp_name not in gains):
            continue
        kp = 0.0 if kp_name is None else float(gains[kp_name])
        kv = float(gains[kv_name])
        radius = sampled_servo_radius(kp, kv, period)
        # A damping-only loop without damping (kv = 0, radius 1) is not unstable: eq. 22's
        # force feedback acts alone there.
        if radius >= 1.0 and (kp_name is not None or kv > 0.0):
            names = f'{kp_name} = {kp:g}, {kv_name}' if kp_name else kv_name
            raise ValueError(
                f'{field}.{names} = {kv:g}: the eq. 9 servo sampled every {period:g} s is '
                f'unstable (spectral radius {radius:.3g}, limit < 1)')


__all__ = ['check_sampled_gains', 'peak_speed', 'SAMPLED_PAIRS', 'sampled_servo_radius']
