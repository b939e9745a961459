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

#: Gain sets of Gains.msg checked for a stable sampled servo: (stiffness k_p, damping k_v,
#: integral rate k_i); None: a damping-only loop (the force directions' K_vf of eq. 16, 18;
#: K_vm likewise), whose integral rate (k_if, k_im) must stay below the damping (Routh bound
#: of eq. 21's loop with the integral, cosmos_control.integral; configuration-free).
SAMPLED_PAIRS = (('kp_position', 'kv_position', 'ki_position'),
                 ('kp_orientation', 'kv_orientation', 'ki_orientation'),
                 (None, 'k_vf', 'k_if'), (None, 'k_vm', 'k_im'))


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


def sampled_servo_radius(kp: float, kv: float, period: float, ki: float = 0.0) -> float:
    """
    Return the spectral radius of the eq. 9 servo on the decoupled unit mass, sampled.

    xdd = F* = -kp x - kv xd (eq. 9 with k_p = kp in 1/s^2, k_v = kv in 1/s), computed from
    the state at t_k and held over one period T in s (zero-order hold):
    x_{k+1} = x_k + T xd_k + T^2 / 2 F*_k, xd_{k+1} = xd_k + T F*_k. Stable (every error
    decays) when the radius is < 1. kp = 0 is a pure damping loop (the force directions'
    K_vf of eq. 18 / 22): stable when kv T < 2.

    ki (1/s, not in the paper): the integral rate of ``integral.IntegralAction``,
    F*_k -= kp ki z_k with z_k = z_(k-1) + T x_k (a third state). The same model is the
    force loop of eq. 21 with the integral, normalized (f = k_zf z): kp = omega_n^2,
    kv = k_vf, ki = k_if.
    """
    T = float(period)
    if kp == 0.0:
        return abs(1.0 - T * kv)
    if ki == 0.0:
        A = np.array([[1.0 - 0.5 * T * T * kp, T - 0.5 * T * T * kv],
                      [-T * kp, 1.0 - T * kv]])
    else:
        # F* = -kp (1 + ki T) x - kv xd - kp ki z_prev; state (x, xd, z_prev)
        f = np.array([-kp * (1.0 + ki * T), -kv, -kp * ki])
        A = np.array([[1.0, T, 0.0], [0.0, 1.0, 0.0], [T, 0.0, 1.0]])
        A[0] += 0.5 * T * T * f
        A[1] += T * f
    return float(np.max(np.abs(np.linalg.eigvals(A))))


def check_sampled_gains(gains: Mapping, period: float, field: str) -> None:
    """
    Raise ValueError unless every gain set gives a stable sampled servo at ``period``.

    ``gains``: any of the Gains.msg names (missing sets are skipped, a missing integral
    rate is 0; ``SAMPLED_PAIRS``); ``period``: the servo period T, s; ``field`` names the
    input in the message, e.g. 'task_spec.gains' or 'parameter'. The force loop's own
    omega_n depends on the configuration: its integral rate is held to the Routh bound
    k_if < k_vf here, and to the sampled loop where the force gains are designed
    (``force_loop_radius``, ``gains.resolve_gains``).
    """
    for kp_name, kv_name, ki_name in SAMPLED_PAIRS:
        if kv_name not in gains or (kp_name is not None and kp_name not in gains):
            continue
        kp = 0.0 if kp_name is None else float(gains[kp_name])
        kv = float(gains[kv_name])
        ki = float(gains.get(ki_name, 0.0))
        if kp_name is None:
            if ki > 0.0 and ki >= kv:
                raise ValueError(
                    f'{field}.{ki_name} = {ki:g}: the integral rate of the force loop must '
                    f'be below its damping {kv_name} = {kv:g} 1/s (Routh bound of eq. 21 '
                    'with the integral)')
            ki = 0.0
        radius = sampled_servo_radius(kp, kv, period, ki)
        # A damping-only loop without damping (kv = 0, radius 1) is not unstable: eq. 22's
        # force feedback acts alone there.
        if radius >= 1.0 and (kp_name is not None or kv > 0.0):
            names = f'{kp_name} = {kp:g}, {kv_name}' if kp_name else kv_name
            integral = f', {ki_name} = {ki:g}' if ki else ''
            raise ValueError(
                f'{field}.{names} = {kv:g}{integral}: the eq. 9 servo sampled every '
                f'{period:g} s is unstable (spectral radius {radius:.3g}, limit < 1)')


def force_loop_radius(omega_n: float, k_vf: float, k_if: float, period: float) -> float:
    """
    Return the spectral radius of the sampled force loop of eq. 21 with its integral.

    omega_n (rad/s) = sqrt(k_zf (1 + k_f) / m) along the axis, k_vf (1/s), k_if (1/s, the
    integral rate), period T (s); ``sampled_servo_radius`` with kp = omega_n^2.
    """
    return sampled_servo_radius(float(omega_n) ** 2, float(k_vf), period, float(k_if))


__all__ = ['check_sampled_gains', 'force_loop_radius', 'peak_speed', 'SAMPLED_PAIRS',
           'sampled_servo_radius']
