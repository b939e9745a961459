"""
Force-loop gain design on the mass/spring model of section 6 (eq. 19-21).

Along a force-controlled direction z_f (unit vector in R0) the decoupled end effector with
the finger sensor is a mass on a spring (eq. 19):

    m_zf z'' + k_zf z = f_za,      m_zf = u^T Lambda0 u, u = [z_f; 0]   (eq. 20)
                                   k_zf = (1/k_s + 1/k_e)^-1

and the force law of eq. 21, f_za = f_d + k_f (f_d - f) - m_zf k_vf z', with the sensed
force f = k_zf z, closes the loop

    m_zf z'' + m_zf k_vf z' + k_zf (1 + k_f) z = (1 + k_f) f_d,

i.e. f'' + 2 zeta omega_n f' + omega_n^2 f = omega_n^2 f_d with

    omega_n^2 = k_zf (1 + k_f) / m_zf,     2 zeta omega_n = k_vf.

The steady state is f = f_d exactly (the model has no friction; the paper attributes its
measured 0.67 N steady-state error to joint stiction). Units: kg, N/m, rad/s, 1/s, s, N.

Which mass? eq. 20's u^T Lambda0 u is the mass along z_f when the other five directions
are held rigidly. Under the unified law of eq. 17 with eq. 22 the force term
Omega_tilde F_a* is NOT premultiplied by Lambda0, so along z_f (a single force direction,
rotations motion-controlled, frictionless point contact, R0 components)

    z'' = -k_vf z' + (u^T Lambda0^-1 u) (1 + k_f) (f_d - f)

exactly: the loop sees the effective mass 1 / (u^T Lambda0^-1 u) (``effective_mass``;
Khatib's later "effective mass" m_u), which is never larger than u^T Lambda0 u. On the
PUMA with the 0.2 m finger it is often an order of magnitude smaller (0.20 kg against
3.35 kg at the configuration of test_force_loop.py): a force at the finger tip also turns
the light wrist. The motion servos then correct that rotation, but their commands
Omega F_m* have no component along z_f, so whatever their gains they do not enter the
z_f dynamics.
Gains designed with eq. 20 then give a much faster, under-damped force loop; design with
``effective_mass`` to get the intended omega_n and zeta (test_force_loop.py shows both).
"""

import math
from typing import Tuple

import numpy as np


def _positive(value: float, field: str, allow_inf: bool = False) -> float:
    value = float(value)
    if math.isnan(value) or value <= 0.0 or (math.isinf(value) and not allow_inf):
        raise ValueError(f'{field}: must be {"> 0" if allow_inf else "finite and > 0"}, '
                         f'got {value!r}')
    return value


def m_zf(Lambda0: np.ndarray, z_f: np.ndarray) -> float:
    """
    Return the effective mass m_zf = u^T Lambda0 u, u = [z_f; 0] (eq. 20), in kg.

    :param Lambda0: operational-space kinetic energy matrix (6, 6) at the contact point, R0.
    :param z_f: force direction in R0 (normalised here; must be finite and non-zero).
    """
    z = np.asarray(z_f, dtype=float)
    norm = float(np.linalg.norm(z)) if z.shape == (3,) else float('nan')
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f'z_f: expected a finite non-zero 3-vector, got {z_f!r}')
    u = np.concatenate((z / norm, np.zeros(3)))
    return float(u @ np.asarray(Lambda0, dtype=float) @ u)


def effective_mass(Lambda0_inv: np.ndarray, z_f: np.ndarray) -> float:
    """
    Return the effective mass 1 / (u^T Lambda0^-1 u), u = [z_f; 0], in kg.

    The mass a pure force along z_f (at the operational point, R0) accelerates when no
    other force or moment acts; it governs the force loop of eq. 17 with eq. 22 (module
    docstring). ``Lambda0_inv`` = J0 M^-1 J0^T (``Coefficients.Lambda0_inv``). Never larger
    than m_zf of eq. 20 (Cauchy-Schwarz); infinite along a singular direction.
    """
    z = np.asarray(z_f, dtype=float)
    norm = float(np.linalg.norm(z)) if z.shape == (3,) else float('nan')
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f'z_f: expected a finite non-zero 3-vector, got {z_f!r}')
    u = np.concatenate((z / norm, np.zeros(3)))
    mobility = float(u @ np.asarray(Lambda0_inv, dtype=float) @ u)
    return 1.0 / mobility if mobility > 0.0 else float('inf')


def k_zf(k_s: float, k_e: float) -> float:
    """
    Return the equivalent stiffness (1/k_s + 1/k_e)^-1 (eq. 20), N/m.

    k_s: sensor stiffness, k_e: environment stiffness along z_f (may be inf: rigid).
    """
    k_s = _positive(k_s, 'k_s', allow_inf=True)
    k_e = _positive(k_e, 'k_e', allow_inf=True)
    return 1.0 / (1.0 / k_s + 1.0 / k_e)


def force_loop_gains(m_zf: float, k_zf: float, omega_n: float,
                     zeta: float) -> Tuple[float, float]:
    """
    Return (k_f, k_vf) placing the eq. 19 + 21 closed loop at omega_n (rad/s), zeta.

    k_f = omega_n^2 m_zf / k_zf - 1 (dimensionless), k_vf = 2 zeta omega_n (1/s).

    :raises ValueError: naming omega_n when it would need k_f < 0 (omega_n below the
        open-loop sqrt(k_zf / m_zf)), or for non-positive inputs.
    """
    m = _positive(m_zf, 'm_zf')
    k = _positive(k_zf, 'k_zf')
    omega_n = _positive(omega_n, 'omega_n')
    zeta = _positive(zeta, 'zeta')
    k_f = omega_n ** 2 * m / k - 1.0
    if k_f < 0.0:
        raise ValueError(
            f'omega_n: {omega_n:.6g} rad/s would need k_f = {k_f:.6g} < 0; the smallest '
            f'achievable omega_n is sqrt(k_zf / m_zf) = {math.sqrt(k / m):.6g} rad/s')
    return k_f, 2.0 * zeta * omega_n


def closed_loop_parameters(m_zf: float, k_zf: float, k_f: float,
                           k_vf: float) -> Tuple[float, float]:
    """Return (omega_n, zeta) of the eq. 19 + 21 loop for given gains (inverse design)."""
    m = _positive(m_zf, 'm_zf')
    k = _positive(k_zf, 'k_zf')
    if not (np.isfinite(k_f) and k_f > -1.0):
        raise ValueError(f'k_f: must be finite and > -1, got {k_f!r}')
    omega_n = math.sqrt(k * (1.0 + k_f) / m)
    return omega_n, float(k_vf) / (2.0 * omega_n)


def _unit_free_response(tau: np.ndarray, zeta: float) -> np.ndarray:
    """s(tau) with s'' + 2 zeta s' + s = 0, s(0) = 1, s'(0) = 0 (tau = omega_n t)."""
    if abs(zeta - 1.0) < 1e-9:
        return (1.0 + tau) * np.exp(-tau)
    if zeta < 1.0:
        wd = math.sqrt(1.0 - zeta ** 2)
        return np.exp(-zeta * tau) * (np.cos(wd * tau) + zeta / wd * np.sin(wd * tau))
    root = math.sqrt(zeta ** 2 - 1.0)
    r1, r2 = -zeta + root, -zeta - root  # r1 is the slow pole
    return (r2 * np.exp(r1 * tau) - r1 * np.exp(r2 * tau)) / (r2 - r1)


def force_step_response(t: np.ndarray, f_d: float, omega_n: float, zeta: float,
                        f_0: float = 0.0) -> np.ndarray:
    """
    Return the closed-loop contact force f(t) (N) for a step of f_d from rest at f_0.

    Closed form of f'' + 2 zeta omega_n f' + omega_n^2 f = omega_n^2 f_d with f(0) = f_0,
    f'(0) = 0 (t in s; f = f_0 for t < 0).
    """
    omega_n = _positive(omega_n, 'omega_n')
    zeta = _positive(zeta, 'zeta')
    t = np.asarray(t, dtype=float)
    s = _unit_free_response(np.maximum(t, 0.0) * omega_n, zeta)
    return np.where(t < 0.0, f_0, f_d + (f_0 - f_d) * s)


def _first_crossing(level: float, zeta: float) -> float:
    """First tau at which the unit step response 1 - s(tau) reaches ``level``."""
    slow = 1.0 if zeta <= 1.0 else zeta - math.sqrt(zeta ** 2 - 1.0)
    h = 0.02 / slow
    lo = 0.0
    hi = h
    while 1.0 - _unit_free_response(np.array(hi), zeta) < level:
        lo, hi = hi, hi + h
    for _ in range(80):  # bisection to machine precision on a monotonic bracket
        mid = 0.5 * (lo + hi)
        if 1.0 - _unit_free_response(np.array(mid), zeta) < level:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def rise_time_10_90(omega_n: float, zeta: float) -> float:
    """Return the 10 %-90 % rise time (s) of the closed-loop force step response."""
    omega_n = _positive(omega_n, 'omega_n')
    zeta = _positive(zeta, 'zeta')
    return (_first_crossing(0.9, zeta) - _first_crossing(0.1, zeta)) / omega_n


def omega_n_for_rise_time(t_rise: float, zeta: float) -> float:
    """Return the omega_n (rad/s) giving a 10-90 % rise time t_rise (s) at damping zeta."""
    return rise_time_10_90(1.0, zeta) / _positive(t_rise, 't_rise')
