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

from dataclasses import dataclass
from functools import lru_cache
import math
from typing import Tuple

import numpy as np


#: The environment stiffnesses k_e a force design takes, N/m (a task's
#: environment_stiffness, the dynamics node's parameter): from a surface that gives way
#: 0.1 m (the commander's approach travel) under the experiments' 10 N press, a hand or a
#: foam (the experiments go down to 1e3 N/m), to steel on steel (1e8 to 1e9 N/m). Beyond it
#: the series stiffness k_zf = (1/k_s + 1/k_e)^-1 of eq. 20 no longer changes (k_s = 5e4
#: N/m: by 5e-5 of itself from 1e9 N/m to a rigid surface): a larger value tells the design
#: nothing and is an error upstream (a unit, a "rigid" meant as 1e308).
ENVIRONMENT_STIFFNESS_RANGE = (1.0e2, 1.0e9)
#: The longest 10-90 % force rise time a design takes, s. The shortest is the servo's
#: (``design_omega_n``: the damping at most 1 / T). At 1 s omega_n is 2.1 rad/s (zeta 0.7),
#: already slower than the finger's own loop on the softest surface of the range
#: (sqrt(k_zf / m) = 4.1 rad/s at 1e2 N/m and 6 kg): the design gives k_f = 0 there and a
#: longer rise time only takes the damping 2 zeta omega_n away (1e308 s: omega_n 2e-308
#: rad/s, k_vf 0, and the pressed force fell from 10 N to 0.99 N: issue 32); and the
#: commander waits 1 s at most after contact for a force to settle (WRENCH_SETTLE_TIMEOUT_S).
MAX_FORCE_RISE_TIME_S = 1.0


def check_environment_stiffness(k_e: float, field: str = 'environment_stiffness') -> float:
    """Return k_e (N/m) if within ENVIRONMENT_STIFFNESS_RANGE; ValueError naming ``field``."""
    lo, hi = ENVIRONMENT_STIFFNESS_RANGE
    value = float(k_e)
    if not lo <= value <= hi:
        raise ValueError(f'{field} = {value:g} N/m: outside the environment stiffnesses a '
                         f'force design takes, [{lo:g}, {hi:g}] N/m (a softer surface gives '
                         "way more than 0.1 m under 10 N; above it k_zf is the sensor's k_s)")
    return value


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


@lru_cache(maxsize=64)
def _unit_rise_time(zeta: float) -> float:
    """
    Return the 10-90 % rise time in tau = omega_n t: a function of zeta alone.

    Cached: a task in force designs its loop at every update of the dynamics node (100 Hz),
    with the zeta of its parameters, and the bisections took 1.3 ms a design (15 % of the
    dynamics process's py-spy samples during test_hostile's rounds).
    """
    return _first_crossing(0.9, zeta) - _first_crossing(0.1, zeta)


def rise_time_10_90(omega_n: float, zeta: float) -> float:
    """Return the 10 %-90 % rise time (s) of the closed-loop force step response."""
    omega_n = _positive(omega_n, 'omega_n')
    zeta = _positive(zeta, 'zeta')
    return _unit_rise_time(float(zeta)) / omega_n


def omega_n_for_rise_time(t_rise: float, zeta: float) -> float:
    """Return the omega_n (rad/s) giving a 10-90 % rise time t_rise (s) at damping zeta."""
    return rise_time_10_90(1.0, zeta) / _positive(t_rise, 't_rise')


# ----------------------------------------------------------------------------- per task
@dataclass(frozen=True)
class ForceDesign:
    """
    The force loop of eq. 19-21 designed along each force axis of R_f (translation block).

    K_f and K_vf are in R0 (3 x 3: R_f diag(k) R_f^T over the force axes, 0 along the
    motion axes); the per-axis arrays follow the axes x_f, y_f, z_f of R_f (0 on motion
    axes). ``limited`` marks an axis on which the wanted loop could not be placed: its open
    loop is already faster (k_f = 0, omega_n = sqrt(k_zf / m)), or its damping was capped
    at one over the servo period.
    """

    K_f: np.ndarray              # (3, 3), dimensionless
    K_vf: np.ndarray             # (3, 3), 1/s
    k_f: np.ndarray              # (3,)
    k_vf: np.ndarray             # (3,), 1/s
    m_effective: np.ndarray      # (3,), kg: 1 / (u^T Lambda0^-1 u)
    omega_n: np.ndarray          # (3,), rad/s of each axis's loop
    k_zf: float                  # N/m, eq. 20
    omega_design: float          # rad/s, from the rise time (and the acceleration limit)
    zeta: float
    limited: np.ndarray          # (3,) bool


def design_omega_n(rise_time_s: float, zeta: float, servo_period_s: float,
                   field: str = 'force_rise_time_s') -> float:
    """
    Return omega_n (rad/s) of a force loop with this 10-90 % rise time, checked against T.

    The loop's damping K_vf = 2 zeta omega_n (eq. 21) acts on the decoupled unit mass
    sampled every T: above 1 / T it removes more than the whole velocity in one period
    and the velocity changes sign every tick. ValueError names ``field``, the value and the
    shortest rise time the servo rate allows, or the longest, MAX_FORCE_RISE_TIME_S.
    """
    rise_time_s = _positive(rise_time_s, field)
    if rise_time_s > MAX_FORCE_RISE_TIME_S:
        raise ValueError(f'{field} = {rise_time_s:g}: above the longest force rise time '
                         f'{MAX_FORCE_RISE_TIME_S:g} s (a slower loop is slower than the '
                         'finger on the softest surface: the design would only remove its '
                         'damping)')
    zeta = _positive(zeta, 'zeta')
    period = _positive(servo_period_s, 'servo_period_s')
    omega_n = omega_n_for_rise_time(rise_time_s, zeta)
    if 2.0 * zeta * omega_n * period > 1.0 + 1e-12:
        shortest = rise_time_10_90(1.0 / (2.0 * zeta * period), zeta)
        raise ValueError(
            f'{field} = {rise_time_s:g}: the designed damping K_vf = 2 zeta omega_n = '
            f'{2.0 * zeta * omega_n:.4g} 1/s exceeds 1 / T = {1.0 / period:.4g} 1/s of the '
            f'servo (T = {period:g} s); the shortest rise time at zeta {zeta:g} is '
            f'{shortest:.4g} s')
    return omega_n


def design_force_gains(Lambda0_inv: np.ndarray, R_f: np.ndarray, sigma_f, k_s: float,
                       k_e: float, rise_time_s: float, zeta: float, servo_period_s: float,
                       force_step_n: float = 0.0, accel_limit_mps2: float = 0.0,
                       max_mass: float = 1e3) -> ForceDesign:
    """
    Design K_f and K_vf of eq. 22 along every force axis of R_f (section 6, eq. 19-21).

    For each axis u of R_f with sigma_f = 0 (a force direction, eq. 1, 2): the effective
    mass m = 1 / (u^T Lambda0^-1 u) (``effective_mass``, at most ``max_mass``: the
    singularity clamp of Lambda0), k_zf = (1/k_s + 1/k_e)^-1, and the loop of eq. 19 + 21
    placed at omega_n (``design_omega_n`` from the rise time) and zeta:

        k_f = omega_n^2 m / k_zf - 1,     k_vf = 2 zeta omega_n.

    With ``accel_limit_mps2`` > 0 and a force step ``force_step_n`` > 0, omega_n is at most
    sqrt(a_max k_zf / df): a step df on the spring k_zf needs a travel df / k_zf, which a
    loop at omega_n covers with accelerations of about omega_n^2 df / k_zf; on a soft
    surface the wanted rise time would ask for more than the actuators give. When the open
    loop is already faster than omega_n (k_f would be < 0), k_f = 0 and that axis's loop
    runs at sqrt(k_zf / m); k_vf is at most 1 / T.

    :param Lambda0_inv: (6, 6) J0 M^-1 J0^T at the operational point, R0.
    :param R_f: (3, 3) orientation of the force frame in R0 (columns x_f, y_f, z_f).
    :param sigma_f: the three flags of eq. 1 (1: motion, 0: force).
    :param k_s: N/m, sensor stiffness; ``k_e``: N/m, environment stiffness along the axes.
    :param rise_time_s: s; ``zeta``: damping ratio; ``servo_period_s``: T, s.
    """
    R_f = np.asarray(R_f, dtype=float)
    flags = [int(v) for v in sigma_f]
    period = _positive(servo_period_s, 'servo_period_s')
    stiffness = k_zf(k_s, k_e)
    omega = design_omega_n(rise_time_s, zeta, period)
    if accel_limit_mps2 > 0.0 and force_step_n > 0.0:
        omega = min(omega, math.sqrt(accel_limit_mps2 * stiffness / force_step_n))
    k_f, k_vf, masses, omegas = (np.zeros(3) for _ in range(4))
    limited = np.zeros(3, dtype=bool)
    for i in range(3):
        if flags[i]:
            continue
        masses[i] = min(effective_mass(Lambda0_inv, R_f[:, i]), max_mass)
        omegas[i] = omega
        k_f[i] = omega ** 2 * masses[i] / stiffness - 1.0
        if k_f[i] < 0.0:
            k_f[i], omegas[i], limited[i] = 0.0, math.sqrt(stiffness / masses[i]), True
        k_vf[i] = 2.0 * zeta * omegas[i]
        if k_vf[i] > 1.0 / period:
            k_vf[i], limited[i] = 1.0 / period, True
    return ForceDesign((R_f * k_f) @ R_f.T, (R_f * k_vf) @ R_f.T, k_f, k_vf, masses, omegas,
                       stiffness, omega, float(zeta), limited)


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
