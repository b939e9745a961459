"""
The dynamically consistent null space and a joint-space posture servo (Khatib 1987).

Not in Khatib & Burdick 1986, whose arm (the PUMA) has n = 6 joints. For a redundant arm
(n > 6), O. Khatib, "A unified approach for motion and force control of robot
manipulators: the operational space formulation", IEEE J. Robotics and Automation RA-3(1),
1987, in its treatment of redundant manipulators, adds a joint torque Gamma_0 through the
transpose of a null-space projector:

    Gamma = J0^T F + N^T Gamma_0,          N^T = I - J0^T Jbar^T,
    Jbar = M^-1 J0^T Lambda0,              Lambda0 = (J0 M^-1 J0^T)^-1

Jbar (n, 6) is the dynamically consistent generalized inverse of J0 (the M-weighted one:
the joint velocity of least kinetic energy that gives a twist). Any Gamma_0 then produces
no operational-space acceleration: with the joint equation M qdd + b + g = Gamma,
J0 M^-1 N^T = J0 M^-1 - (J0 M^-1 J0^T) Lambda0 J0 M^-1 = 0, so the end-effector
servo of eq. 14 (xddot = F*) is untouched while Gamma_0 moves the arm in its self-motion
(the elbow). N^T is idempotent (N^T N^T = N^T), N^T J0^T = 0 and J0 Jbar = I_6.

Frames and units
----------------
J0 (6, n) [v; omega] in R0, M (n, n) in kg m^2 and M^-1 in 1/(kg m^2) (revolute joints),
Lambda0 (6, 6) as in ``operational_space``. Jbar maps a twist (m/s, rad/s) to joint rates
(rad/s); N^T is dimensionless up to the joint units (N m to N m). Torques N m, q rad, qd rad/s.

With the clamped Lambda0 (singularities)
----------------------------------------
``projector_of`` uses the coefficients' Lambda0, which is the exact inverse of
Lambda0_inv = J0 M^-1 J0^T only where no eigenvalue of Lambda0_inv is below sigma_min
(``operational_space`` module docstring). Near a singularity, with
Lambda0_inv = V diag(l) V^T and Lambda0 = V diag(1 / max(l, sigma_min)) V^T:

    J0 Jbar = Lambda0_inv Lambda0 = V diag(l / max(l, sigma_min)) V^T,
    J0 M^-1 N^T Gamma_0 = V diag(1 - l / max(l, sigma_min)) V^T J0 M^-1 Gamma_0,

so along each clamped direction (l < sigma_min) the null-space torque keeps the fraction
1 - l / sigma_min of the operational acceleration Gamma_0 alone would give, N^T is no
longer idempotent and J0 Jbar is not I_6. The identities then hold only approximately;
the torques stay finite. Away from singularities they hold to rounding.

n = 6
-----
For a non-redundant arm (the PUMA) away from singularities J0 is square and invertible,
Jbar = J0^-1 and N^T = I - J0^T J0^-T = 0 to rounding: there is no null space and Gamma_0
has no effect.

The posture servo Gamma_0 (joint space)
---------------------------------------
An M-weighted PD to a posture q_posture, with joint-limit avoidance near the limits:

    Gamma_0 = M ( -k_p_posture (q - q_posture) - k_v_posture qd + a_limit(q) )

k_p_posture in 1/s^2, k_v_posture in 1/s, a_limit in rad/s^2. Why M-weighted (joint-space
decoupling): M is the joint-space kinetic energy matrix as Lambda0 is the operational one,
and Gamma_0 = M a is the joint-space counterpart of eq. 9's decoupled unit mass (computed
torque: with b and g compensated, M qdd = M a gives qdd = a). Applied alone, the posture
error e = q - q_posture then obeys qdd = -k_p e - k_v qd + a_limit, one decoupled loop per
joint with configuration-independent gains. Through the null space the joint acceleration
it gives is M^-1 N^T M a = (I - Jbar J0) a = N a: the same acceleration a, projected
(M-orthogonally) onto the self-motions that leave the end effector alone, so within the
null space the posture error follows qdd = -k_p e - k_v qd with gains that keep their
meaning (1/s^2, 1/s) at every configuration. An unweighted PD (Gamma_0 = -K e - D qd)
would have an effective stiffness and damping M^-1 K, M^-1 D varying with q and coupling
the joints.

Joint-limit avoidance (a_limit)
-------------------------------
Per joint i with position limits [lower_i, upper_i] and margin m = ``limit_margin_rad``,
d_lo = q_i - lower_i and d_up = upper_i - q_i:

    a_limit_i = k_limit max(0, m - d_lo) - k_limit max(0, m - d_up)

zero farther than m from both limits; inside the margin a repulsive acceleration growing
linearly as the joint nears the limit, k_limit m (rad/s^2) at the limit itself, and going
on growing past it (a joint the task pushed beyond is pulled back, as far as the null
space lets it). k_limit is in 1/s^2. Why this shape: it is minus the gradient of the
one-sided spring potential 1/2 k_limit max(0, m - d)^2, so it is continuous at the margin
(zero there, Lipschitz: no torque step as a joint enters the margin), damping-free (the
posture's k_v damps it) and bounded for a bounded excursion. Inside the margin a joint sees
the stiffness k_p + k_limit: the same second-order loop as the posture PD, so its damping ratio,
k_v / (2 sqrt(k_p + k_limit)), and its sampled stability are those of a PD. The FIRAS
potential of O. Khatib, "Real-time obstacle avoidance for manipulators and mobile robots",
IJRR 5(1), 1986, 1/2 eta (1/rho - 1/rho_0)^2, was not chosen: its gradient is unbounded at
the limit (rho -> 0), which no torque limit or sampled loop can honour. Where a joint's
range is narrower than 2 m both terms act and add (still continuous). An infinite limit
gives no term.

Defaults (``DEFAULT_POSTURE_GAINS``, written here once): k_p 25 1/s^2 and k_v 10 1/s,
critically damped (k_v = 2 sqrt(k_p), 5 rad/s); margin 0.2 rad; k_limit 100 1/s^2: at
the limit it gives 20 rad/s^2, four times what the posture PD gives over the same 0.2 rad,
so a posture placed at a limit itself is held 0.16 rad from it (25 d = 100 (0.2 - d));
inside the margin the loop s^2 + 10 s + 125 has damping ratio 0.45.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Tuple

import numpy as np
import pinocchio as pin

from .operational_space import Coefficients


def _square(name: str, value, n: int) -> np.ndarray:
    """Return ``value`` as a finite (n, n) array, or raise ValueError naming ``name``."""
    array = np.asarray(value, dtype=float)
    if array.shape != (n, n) or not np.isfinite(array).all():
        raise ValueError(f'{name}: expected a finite ({n}, {n}) matrix, got shape '
                         f'{array.shape} {np.asarray(value).tolist()!r}')
    return array


def _check_projection_inputs(
        J0, M_inv, Lambda0) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return J0 (m, n), M_inv (n, n), Lambda0 (m, m) as finite arrays, or raise ValueError."""
    J0 = np.asarray(J0, dtype=float)
    if J0.ndim != 2 or not np.isfinite(J0).all():
        raise ValueError(f'J0: expected a finite (6, n) Jacobian, got shape {J0.shape}')
    m, n = J0.shape
    return J0, _square('M_inv', M_inv, n), _square('Lambda0', Lambda0, m)


def dynamically_consistent_inverse(J0: np.ndarray, M_inv: np.ndarray,
                                   Lambda0: np.ndarray) -> np.ndarray:
    """
    Return Jbar = M^-1 J0^T Lambda0 (n, 6), the dynamically consistent inverse (Khatib 1987).

    :param J0: (6, n) basic Jacobian (eq. 12), [v; omega] in R0.
    :param M_inv: (n, n) inverse joint-space mass matrix, 1/(kg m^2).
    :param Lambda0: (6, 6) operational-space kinetic energy matrix (J0 M^-1 J0^T)^-1, or
        its singularity-clamped version (then J0 Jbar = I_6 only approximately, along the
        clamped directions; module docstring).
    :returns: Jbar (n, 6): twist (m/s, rad/s) to joint rates (rad/s); J0 Jbar = I_6.
    :raises ValueError: for inputs of the wrong shapes or not finite (naming them).
    """
    J0, M_inv, Lambda0 = _check_projection_inputs(J0, M_inv, Lambda0)
    return M_inv @ J0.T @ Lambda0


def null_space_projector(J0: np.ndarray, M_inv: np.ndarray,
                         Lambda0: np.ndarray) -> np.ndarray:
    """
    Return N^T = I - J0^T Jbar^T = I - J0^T Lambda0 J0 M^-1 (n, n) (Khatib 1987).

    J0 M^-1 N^T = 0: a torque N^T Gamma_0 gives no operational-space acceleration. Zero to
    rounding for n = 6 away from singularities. Inputs as
    ``dynamically_consistent_inverse``; with a clamped Lambda0 the identities hold only
    approximately (module docstring).

    :raises ValueError: for inputs of the wrong shapes or not finite (naming them).
    """
    J0, M_inv, Lambda0 = _check_projection_inputs(J0, M_inv, Lambda0)
    n = J0.shape[1]
    return np.eye(n) - J0.T @ (Lambda0 @ (J0 @ M_inv))


def projector_of(coeffs: Coefficients) -> np.ndarray:
    """Return N^T (n, n) from a ``Coefficients``' J0, M_inv and (clamped) Lambda0."""
    return null_space_projector(coeffs.J0, coeffs.M_inv, coeffs.Lambda0)


def null_space_torque(N_T: np.ndarray, Gamma_0: np.ndarray) -> np.ndarray:
    """
    Return N^T Gamma_0 (n,), N m: the part of Gamma_0 that leaves the end effector alone.

    :raises ValueError: for N_T not a finite (n, n) matrix or Gamma_0 not finite (n,).
    """
    Gamma_0 = np.asarray(Gamma_0, dtype=float)
    if Gamma_0.ndim != 1 or not np.isfinite(Gamma_0).all():
        raise ValueError(f'Gamma_0: expected a finite (n,) torque vector (N m), got shape '
                         f'{Gamma_0.shape}')
    N_T = _square('N_T', N_T, Gamma_0.shape[0])
    return N_T @ Gamma_0


def _positive_finite(name: str, value, unit: str, why: str, allow_zero: bool = False
                     ) -> float:
    """Return ``value`` as a float, or raise ValueError naming the field, value and limit."""
    limit = '>= 0' if allow_zero else '> 0'
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name} = {value!r}: must be a finite number {limit} {unit} '
                         f'({why})') from None
    if not (math.isfinite(number) and (number >= 0.0 if allow_zero else number > 0.0)):
        raise ValueError(f'{name} = {number!r}: must be a finite number {limit} {unit} '
                         f'({why})')
    return number


@dataclasses.dataclass(frozen=True)
class PostureGains:
    """
    The posture servo's gains (module docstring); validated on construction.

    - ``k_p``: k_p_posture, 1/s^2, finite and > 0.
    - ``k_v``: k_v_posture, 1/s, finite and > 0 (critically damped at 2 sqrt(k_p)).
    - ``k_limit``: 1/s^2, finite and >= 0 (0: no joint-limit avoidance).
    - ``limit_margin_rad``: rad, finite and > 0, the distance from a limit where the
      joint-limit term starts.

    Error messages name the gains as in the formula (k_p_posture, k_v_posture, k_limit,
    limit_margin_rad), with the value and the limit.
    """

    k_p: float
    k_v: float
    k_limit: float
    limit_margin_rad: float

    def __post_init__(self) -> None:
        """Validate (``check``) and store the gains as floats."""
        for field, value in self.check().items():
            object.__setattr__(self, field, value)

    def check(self) -> dict:
        """
        Return the gains as floats by field, or raise ValueError naming the first bad one.

        Only signs and finiteness are required (k_v > 0, not k_v >= 2 sqrt(k_p)): an
        underdamped posture is stable, only slower to settle.
        """
        return {
            'k_p': _positive_finite('k_p_posture', self.k_p, '1/s^2',
                                    'zero or negative stiffness holds no posture'),
            'k_v': _positive_finite('k_v_posture', self.k_v, '1/s',
                                    'zero or negative damping pumps energy into the '
                                    'null-space motion'),
            'k_limit': _positive_finite('k_limit', self.k_limit, '1/s^2',
                                        'a negative gain pulls the joint into its limit',
                                        allow_zero=True),
            'limit_margin_rad': _positive_finite('limit_margin_rad', self.limit_margin_rad,
                                                 'rad', 'the joint-limit term starts that '
                                                 'far from a limit'),
        }


#: The posture servo's defaults (module docstring): critically damped at 5 rad/s
#: (k_v = 2 sqrt(k_p)), joint-limit term from 0.2 rad, 20 rad/s^2 at the limit.
DEFAULT_POSTURE_GAINS = PostureGains(k_p=25.0, k_v=10.0, k_limit=100.0,
                                     limit_margin_rad=0.2)


def joint_position_limits(model: pin.Model) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (lower (n,), upper (n,)) rad, the position limits of the model's joints.

    From the URDF, as Pinocchio read it (``model.lowerPositionLimit``,
    ``upperPositionLimit``), in the order of the model's velocity vector; for the
    controller's model (``load_model``, locked joints removed) these are the arm's joints.

    :raises ValueError: for a joint that is not one-dof revolute or prismatic (nq = nv = 1:
        a continuous or free joint has no position limits), naming it.
    """
    lower = np.empty(model.nv)
    upper = np.empty(model.nv)
    for k in range(1, model.njoints):
        joint = model.joints[k]
        if joint.nq != 1 or joint.nv != 1:
            raise ValueError(f'joint {model.names[k]!r}: nq = {joint.nq}, nv = {joint.nv}; '
                             'expected a one-dof revolute or prismatic joint with position '
                             'limits')
        lower[joint.idx_v] = model.lowerPositionLimit[joint.idx_q]
        upper[joint.idx_v] = model.upperPositionLimit[joint.idx_q]
    return lower, upper


def _vector(name: str, value, n: int, unit: str, allow_infinite: bool = False
            ) -> np.ndarray:
    """Return ``value`` as an (n,) array, finite (or not NaN), or raise ValueError."""
    array = np.asarray(value, dtype=float)
    ok = ~np.isnan(array) if allow_infinite else np.isfinite(array)
    if array.shape != (n,) or not ok.all():
        kind = 'not NaN' if allow_infinite else 'finite'
        raise ValueError(f'{name} = {np.asarray(value).tolist()!r}: expected shape ({n},), '
                         f'{kind} ({unit}), got shape {array.shape}')
    return array


def _configuration(q) -> np.ndarray:
    """Return q as a finite (n,) array (rad), or raise ValueError naming it."""
    array = np.asarray(q, dtype=float)
    if array.ndim != 1 or not np.isfinite(array).all():
        raise ValueError(f'q = {np.asarray(q).tolist()!r}: expected a finite (n,) vector '
                         f'(rad), got shape {array.shape}')
    return array


def _check_limits(lower, upper, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """Return (lower, upper) as (n,) arrays, lower <= upper, or raise ValueError."""
    lower = _vector('lower', lower, n, 'rad', allow_infinite=True)
    upper = _vector('upper', upper, n, 'rad', allow_infinite=True)
    bad = np.flatnonzero(~(lower <= upper))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f'lower[{i}] = {float(lower[i])!r}, upper[{i}] = '
                         f'{float(upper[i])!r}: expected lower <= upper (rad)')
    return lower, upper


def joint_limit_acceleration(q: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                             gains: PostureGains = DEFAULT_POSTURE_GAINS) -> np.ndarray:
    """
    Return a_limit(q) (n,), rad/s^2, the joint-limit avoidance term (module docstring).

    a_limit_i = k_limit (max(0, m - (q_i - lower_i)) - max(0, m - (upper_i - q_i))),
    m = gains.limit_margin_rad: zero farther than m from both limits, pushing away from
    the nearer one inside the margin, continuous everywhere.

    :param q: (n,) rad. ``lower``, ``upper``: (n,) rad, lower <= upper (infinite: none).
    :raises ValueError: naming the field, its value and what was expected.
    """
    if not isinstance(gains, PostureGains):
        raise ValueError(f'gains = {gains!r}: expected a PostureGains')
    q = _configuration(q)
    lower, upper = _check_limits(lower, upper, q.shape[0])
    return _limit_acceleration(q, lower, upper, gains)


def _limit_acceleration(q, lower, upper, gains: PostureGains) -> np.ndarray:
    """a_limit(q) of joint_limit_acceleration, on inputs already checked."""
    margin = gains.limit_margin_rad
    push_up = np.maximum(0.0, margin - (q - lower))     # q finite: an infinite limit gives 0
    push_down = np.maximum(0.0, margin - (upper - q))
    return gains.k_limit * (push_up - push_down)


def posture_acceleration(q: np.ndarray, qd: np.ndarray, q_posture: np.ndarray,
                         gains: PostureGains, lower: np.ndarray,
                         upper: np.ndarray) -> np.ndarray:
    """
    Return a = -k_p (q - q_posture) - k_v qd + a_limit(q) (n,), rad/s^2, without checks.

    Gamma_0 = M a (``posture_torque``). For a caller that has checked every input once (a
    node: q, qd on arrival, q_posture and the limits when set; ``posture_torque`` checks them
    at every call): float (n,) arrays, lower <= upper.
    """
    return (-gains.k_p * (q - q_posture) - gains.k_v * qd
            + _limit_acceleration(q, lower, upper, gains))


def posture_torque(q: np.ndarray, qd: np.ndarray, q_posture: np.ndarray, M: np.ndarray,
                   gains: PostureGains, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """
    Return Gamma_0 = M (-k_p (q - q_posture) - k_v qd + a_limit(q)) (n,), N m.

    The posture servo of the module docstring (Khatib 1987, joint space, M-weighted); map
    it into the null space with ``null_space_torque(N_T, Gamma_0)``.

    :param q: (n,) rad, the configuration; ``qd`` (n,) rad/s.
    :param q_posture: (n,) rad, the posture the self-motion is pulled to.
    :param M: (n, n) joint-space mass matrix at q, kg m^2 (``Coefficients.M``).
    :param gains: ``PostureGains`` (``DEFAULT_POSTURE_GAINS``).
    :param lower: (n,) rad, upper (n,) rad: the joints' position limits
        (``joint_position_limits``); infinite: no limit.
    :raises ValueError: naming the field, its value and what was expected.
    """
    if not isinstance(gains, PostureGains):
        raise ValueError(f'gains = {gains!r}: expected a PostureGains')
    q = _configuration(q)
    n = q.shape[0]
    qd = _vector('qd', qd, n, 'rad/s')
    q_posture = _vector('q_posture', q_posture, n, 'rad')
    M = _square('M', M, n)
    lower, upper = _check_limits(lower, upper, n)
    return M @ posture_acceleration(q, qd, q_posture, gains, lower, upper)
