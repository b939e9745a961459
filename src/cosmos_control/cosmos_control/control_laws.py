"""
Motion, active force and unified control laws of Khatib & Burdick (eq. 9, 14-18, 22).

Conventions
-----------
- Every 6-vector is [translation; rotation] in R0 at the operational point: twists
  [v; omega] (m/s, rad/s), accelerations and decoupled commands F* [a; alpha] (m/s^2,
  rad/s^2: the decoupled end effector is a unit mass), wrenches [f; m] (N, N m).
- Wrenches F_d, F_s (desired and sensed) are the wrench the end effector APPLIES TO THE
  ENVIRONMENT, the same sign as the operational force F of eq. 6 (Gamma = J0^T F): pressing
  down on a table is f = (0, 0, -10) N.
- Gains are scalars, diagonals ((3,) or (6,)) or full matrices ((3, 3) or (6, 6)) in R0. A
  gain that is diagonal in the task frame R_f is R_f diag(k) R_f^T in R0; scalar gains per
  block (``block_gains``) are frame-independent.
- Modes follow cosmos_interfaces/TaskSpec: FREE_MOTION (eq. 14, Omega = I), IMPACT_TRANSITION
  (eq. 18), CONTACT (eq. 17 with eq. 22), plus APPROACH (see ``Mode``).
- ``coeffs`` arguments need only the attributes ``J0`` (6, n) and ``Lambda0`` (6, 6):
  ``operational_space.Coefficients`` or any message-decoded equivalent.

Two levels for the COSMOS servos: ``block_torque`` takes the decoupled commands F_m*, F_a*,
F_s*; ``servo_contribution`` computes those for one block from poses, wrenches and scalar
gains (what a servo processor does each tick) and calls ``block_torque``.
"""

import enum
from typing import Optional, Union

import numpy as np

# re-exported: a servo evaluates eq. 11 itself at servo rate (laws.b_tilde_from_coefficients)
from .operational_space import b_tilde_from_coefficients  # noqa: F401
from .operational_space import Coefficients, orientation_error

Gain = Union[float, np.ndarray]

_BLOCK_ROWS = {'translation': slice(0, 3), 'rotation': slice(3, 6)}


class Mode(enum.IntEnum):
    """
    Control mode; values 0-2 equal cosmos_interfaces/TaskSpec MODE_* constants.

    APPROACH (3) is not a TaskSpec mode: it is the phase of MODE_IMPACT_TRANSITION before
    contact is sensed (``transition.ImpactTransition``): motion control in every direction
    (eq. 14), but along the force directions only the velocity error acts, so the finger
    moves towards the surface at the commanded speed instead of stopping at a position.
    """

    FREE_MOTION = 0
    IMPACT_TRANSITION = 1
    CONTACT = 2
    APPROACH = 3

    @classmethod
    def parse(cls, value: Union['Mode', int, str]) -> 'Mode':
        """
        Return the Mode for a Mode, its integer value or its name (any case).

        The ImpactTransition phase names are accepted too: 'approach', 'transition'
        (= IMPACT_TRANSITION) and 'contact'.
        """
        if isinstance(value, cls):
            return value
        if isinstance(value, str):
            name = value.strip().upper()
            name = 'IMPACT_TRANSITION' if name == 'TRANSITION' else name
            try:
                return cls[name]
            except KeyError:
                pass
        else:
            try:
                return cls(int(value))
            except (ValueError, TypeError):
                pass
        raise ValueError(
            f'mode: expected one of {[m.name.lower() for m in cls]} or {[int(m) for m in cls]}'
            f', got {value!r}')


def _apply_gain(K: Gain, x: np.ndarray, field: str) -> np.ndarray:
    """Return K x for a scalar, diagonal (len(x),) or full (len(x), len(x)) gain K."""
    if type(K) is float:
        return K * x        # the servos' scalar gains: no array made for them
    K_arr = np.asarray(K, dtype=float)
    dim = x.shape[0]
    if K_arr.ndim == 0 or K_arr.shape == (dim,):
        return K_arr * x
    if K_arr.shape == (dim, dim):
        return K_arr @ x
    raise ValueError(f'{field}: expected a scalar, ({dim},) or ({dim}, {dim}) gain, '
                     f'got shape {K_arr.shape}')


def _vec(value: Optional[np.ndarray], dim: int, field: str) -> np.ndarray:
    if value is None:
        return np.zeros(dim)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (dim,):
        raise ValueError(f'{field}: expected shape ({dim},), got {arr.shape}')
    return arr


def block_gains(k_translation: float, k_rotation: float) -> np.ndarray:
    """Return the diagonal (6,) [k_t, k_t, k_t, k_r, k_r, k_r] (e.g. k_f and k_m of Gains)."""
    return np.array([k_translation] * 3 + [k_rotation] * 3, dtype=float)


def motion_command(position: np.ndarray, rotation: np.ndarray, twist: np.ndarray,
                   position_d: np.ndarray, rotation_d: np.ndarray,
                   twist_d: Optional[np.ndarray], accel_d: Optional[np.ndarray],
                   kp_pos: Gain, kv_pos: Gain, kp_rot: Gain, kv_rot: Gain) -> np.ndarray:
    """
    Return F_m_star (6,) of eq. 9 for the unit-mass decoupled end effector, in R0.

    F_m* = xddot_d - k_p (x - x_d) - k_v (xdot - xdot_d), with the orientation error the
    instantaneous rotation vector delta_phi = log3(R R_d^T) (section 4).

    :param position: operational point in R0 (m); ``rotation``: its orientation in R0.
    :param twist: [v; omega] (R0, m/s, rad/s). ``twist_d``, ``accel_d`` may be None (0).
    :param kp_pos: 1/s^2, ``kv_pos``: 1/s (translation); ``kp_rot``, ``kv_rot`` likewise.
    :returns: [a; alpha] command (m/s^2, rad/s^2).
    """
    twist = _vec(twist, 6, 'twist')
    twist_d = _vec(twist_d, 6, 'twist_d')
    accel_d = _vec(accel_d, 6, 'accel_d')
    e_position = _vec(position, 3, 'position') - _vec(position_d, 3, 'position_d')
    delta_phi = orientation_error(rotation, rotation_d)
    e_twist = twist - twist_d
    F_m_star = accel_d.copy()
    F_m_star[:3] -= (_apply_gain(kp_pos, e_position, 'kp_pos')
                     + _apply_gain(kv_pos, e_twist[:3], 'kv_pos'))
    F_m_star[3:] -= (_apply_gain(kp_rot, delta_phi, 'kp_rot')
                     + _apply_gain(kv_rot, e_twist[3:], 'kv_rot'))
    return F_m_star


def active_force_command(F_s: np.ndarray, F_d: np.ndarray, Omega_tilde: np.ndarray,
                         K_f: Gain, Fdot_s: Optional[np.ndarray] = None,
                         K_fdot: Gain = 0.0) -> np.ndarray:
    """
    Return F_a_star (6,) = Omega_tilde (F_d + K_f (F_d - F_s) - K_fdot Fdot_s), in R0.

    The force part of eq. 22 (its first term), with the optional force-rate feedback
    mentioned after eq. 18 (Fdot_s in N/s, K_fdot in s). F_s, F_d: sensed and desired
    wrench applied to the environment (N, N m). Projecting with Omega_tilde keeps only the
    force-controlled directions (eq. 17 projects again; Omega_tilde is idempotent).
    """
    F_s = _vec(F_s, 6, 'F_s')
    F_d = _vec(F_d, 6, 'F_d')
    command = F_d + _apply_gain(K_f, F_d - F_s, 'K_f')
    if Fdot_s is not None:
        command = command - _apply_gain(K_fdot, _vec(Fdot_s, 6, 'Fdot_s'), 'K_fdot')
    return np.asarray(Omega_tilde, dtype=float) @ command


def damping_command(twist: np.ndarray, K_vf: Gain) -> np.ndarray:
    """
    Return F_s_star (6,) = -K_vf twist: the velocity damping vector of eq. 16-18 (R0).

    Units m/s^2 and rad/s^2 (it is multiplied by Lambda0 Omega_tilde in eq. 17); K_vf in
    1/s. Equals the k_vf term of eq. 21/22.
    """
    return -_apply_gain(K_vf, _vec(twist, 6, 'twist'), 'K_vf')


def free_motion_torque(coeffs: Coefficients, F_m_star: np.ndarray, b_tilde: np.ndarray,
                       g: np.ndarray) -> np.ndarray:
    """Return Gamma (n,, N m) of eq. 14: J0^T Lambda0 F_m* + b_tilde + g."""
    return coeffs.J0.T @ (coeffs.Lambda0 @ F_m_star) + b_tilde + g


def unified_torque(coeffs: Coefficients, Omega: np.ndarray, Omega_tilde: np.ndarray,
                   F_m_star: np.ndarray, F_a_star: np.ndarray, F_s_star: np.ndarray,
                   b_tilde: np.ndarray, g: np.ndarray) -> np.ndarray:
    """
    Return Gamma (n,, N m) of eq. 17, the unified motion and active force control.

    Gamma = J0^T [Lambda0 (Omega F_m* + Omega_tilde F_s*) + Omega_tilde F_a*] + b_tilde + g

    F_m* from ``motion_command`` (eq. 9), F_a* from ``active_force_command`` (N, N m),
    F_s* from ``damping_command``; b_tilde (eq. 11) and g in joint space.
    """
    operational = (coeffs.Lambda0 @ (Omega @ F_m_star + Omega_tilde @ F_s_star)
                   + Omega_tilde @ F_a_star)
    return coeffs.J0.T @ operational + b_tilde + g


def impact_transition_torque(coeffs: Coefficients, Omega: np.ndarray,
                             Omega_tilde: np.ndarray, F_m_star: np.ndarray,
                             F_s_star: np.ndarray, b_tilde: np.ndarray,
                             g: np.ndarray) -> np.ndarray:
    """
    Return Gamma (n,, N m) during impact transition control, eq. 18.

    F_a = Lambda0 Omega_tilde F_s*: pure dissipation along the force directions, no force
    feed-forward or feedback; motion control (Omega F_m*) in the other directions.
    """
    operational = coeffs.Lambda0 @ (Omega @ F_m_star + Omega_tilde @ F_s_star)
    return coeffs.J0.T @ operational + b_tilde + g


def commanded_torque(mode: Union[Mode, int, str], coeffs: Coefficients, Omega: np.ndarray,
                     Omega_tilde: np.ndarray, F_m_star: np.ndarray, F_a_star: np.ndarray,
                     F_s_star: np.ndarray, b_tilde: np.ndarray,
                     g: np.ndarray) -> np.ndarray:
    """
    Return Gamma (n,, N m) for the mode: eq. 14 (Omega = I), eq. 18 or eq. 17.

    FREE_MOTION and APPROACH ignore the specification matrices and F_a*, F_s* (APPROACH
    differs from FREE_MOTION only in F_m*, see ``servo_contribution``); IMPACT_TRANSITION
    ignores F_a*.
    """
    mode = Mode.parse(mode)
    if mode in (Mode.FREE_MOTION, Mode.APPROACH):
        return free_motion_torque(coeffs, F_m_star, b_tilde, g)
    if mode is Mode.IMPACT_TRANSITION:
        return impact_transition_torque(coeffs, Omega, Omega_tilde, F_m_star, F_s_star,
                                        b_tilde, g)
    return unified_torque(coeffs, Omega, Omega_tilde, F_m_star, F_a_star, F_s_star,
                          b_tilde, g)


def block_torque(block: str, coeffs: Coefficients, Omega: np.ndarray,
                 Omega_tilde: np.ndarray, F_m_star: np.ndarray, F_a_star: np.ndarray,
                 F_s_star: np.ndarray,
                 mode: Union[Mode, int, str] = Mode.CONTACT) -> np.ndarray:
    """
    Return one COSMOS low-level servo's joint torques (n,, N m) from F* (section 5, Fig. 3).

    COSMOS runs the position and the orientation servos on separate processors. Because
    Omega and Omega_tilde are block diagonal (eq. 3, 4), the operational command of eq. 17
    splits by columns of Lambda0:

    - 'translation': J0^T [Lambda0[:, :3] y_t + (Omega_tilde F_a*)_t], uses entries 0:3,
    - 'rotation':    J0^T [Lambda0[:, 3:] y_r + (Omega_tilde F_a*)_r], uses entries 3:6,

    with y = Omega F_m* + Omega_tilde F_s* (or y = F_m* in FREE_MOTION and APPROACH; no
    F_a* term except in CONTACT). Only the block's three entries of each 6-vector are read.
    translation + rotation + b_tilde + g equals ``commanded_torque`` for the same mode (up
    to floating-point rounding).

    :raises ValueError: for an unknown block, or an Omega / Omega_tilde that is not block
        diagonal.
    """
    if block not in _BLOCK_ROWS:
        raise ValueError(f'block: expected one of {sorted(_BLOCK_ROWS)}, got {block!r}')
    mode = Mode.parse(mode)
    rows = _BLOCK_ROWS[block]
    F_m = np.asarray(F_m_star, dtype=float)[rows]
    if mode in (Mode.FREE_MOTION, Mode.APPROACH):
        y = F_m
        force = None
    else:
        Omega = np.asarray(Omega, dtype=float)
        Omega_tilde = np.asarray(Omega_tilde, dtype=float)
        for name, matrix in (('Omega', Omega), ('Omega_tilde', Omega_tilde)):
            # .any() first: the entries' magnitude only for the message (a servo calls this
            # every tick, and np.abs(...).max() four times costs about 8 us)
            if matrix[:3, 3:].any() or matrix[3:, :3].any():
                coupling = max(np.abs(matrix[:3, 3:]).max(), np.abs(matrix[3:, :3]).max())
                raise ValueError(f'{name}: must be block diagonal (eq. 3, 4) to split servos; '
                                 f'largest off-diagonal-block entry {coupling:g}')
        Omega_tilde_rows = Omega_tilde[rows, rows]
        y = Omega[rows, rows] @ F_m + Omega_tilde_rows @ np.asarray(F_s_star, dtype=float)[rows]
        force = (Omega_tilde_rows @ np.asarray(F_a_star, dtype=float)[rows]
                 if mode is Mode.CONTACT else None)
    operational = coeffs.Lambda0[:, rows] @ y
    if force is not None:
        operational[rows] += force
    return coeffs.J0.T @ operational


def servo_contribution(block: str, mode: Union[Mode, int, str], J0: np.ndarray,
                       Lambda0: np.ndarray, Omega: np.ndarray, Omega_tilde: np.ndarray,
                       position: np.ndarray, rotation: np.ndarray, twist: np.ndarray,
                       position_d: np.ndarray, rotation_d: np.ndarray,
                       twist_d: Optional[np.ndarray] = None,
                       accel_d: Optional[np.ndarray] = None,
                       F_d: Optional[np.ndarray] = None, F_s: Optional[np.ndarray] = None,
                       Fdot_s: Optional[np.ndarray] = None, kp: Gain = 0.0, kv: Gain = 0.0,
                       k_force: Gain = 0.0, k_damping: Gain = 0.0,
                       k_rate: Gain = 0.0) -> np.ndarray:
    """
    Return one COSMOS servo's joint torques (n,, N m): its rows of eq. 17/18/14.

    What the position ('translation') or orientation ('rotation') processor computes each
    tick, using only its own three rows and gains:

    - F_m* rows of eq. 9: accel_d - kp e - kv (twist - twist_d), e = position - position_d
      (translation) or delta_phi = log3(R R_d^T) (rotation). In APPROACH, e is projected
      on Omega (no position error along the force directions).
    - F_s* = -k_damping twist (eq. 16), F_a* = Omega_tilde (F_d + k_force (F_d - F_s)
      - k_rate Fdot_s) (eq. 22 and the force-rate feedback after eq. 18).
    - then ``block_torque``. b_tilde + g are NOT included: exactly one servo (or the
      caller) adds them, so the two servos plus b_tilde + g give ``commanded_torque``.

    Gains are this block's (1/s^2, 1/s, -, 1/s, s); scalars, (3,) or (3, 3). Poses, twists
    and wrenches are in R0 at the operational point (module docstring); twist_d, accel_d,
    F_d, F_s, Fdot_s may be None (zero).
    """
    if block not in _BLOCK_ROWS:
        raise ValueError(f'block: expected one of {sorted(_BLOCK_ROWS)}, got {block!r}')
    mode = Mode.parse(mode)
    rows = _BLOCK_ROWS[block]
    twist = _vec(twist, 6, 'twist')
    if block == 'translation':
        error = _vec(position, 3, 'position') - _vec(position_d, 3, 'position_d')
    else:
        error = orientation_error(rotation, rotation_d)
    Omega = np.asarray(Omega, dtype=float)
    Omega_tilde = np.asarray(Omega_tilde, dtype=float)
    if mode is Mode.APPROACH:
        error = Omega[rows, rows] @ error
    F_m_star = np.zeros(6)
    F_m_star[rows] = (_vec(accel_d, 6, 'accel_d')[rows] - _apply_gain(kp, error, 'kp')
                      - _apply_gain(kv, twist[rows] - _vec(twist_d, 6, 'twist_d')[rows], 'kv'))
    F_s_star = np.zeros(6)
    F_s_star[rows] = -_apply_gain(k_damping, twist[rows], 'k_damping')
    F_a_star = np.zeros(6)
    if mode is Mode.CONTACT:
        F_d_rows = _vec(F_d, 6, 'F_d')[rows]
        F_s_rows = _vec(F_s, 6, 'F_s')[rows]
        force = (F_d_rows + _apply_gain(k_force, F_d_rows - F_s_rows, 'k_force')
                 - _apply_gain(k_rate, _vec(Fdot_s, 6, 'Fdot_s')[rows], 'k_rate'))
        F_a_star[rows] = Omega_tilde[rows, rows] @ force
    return block_torque(block, _JacobianPair(J0, Lambda0), Omega, Omega_tilde, F_m_star,
                        F_a_star, F_s_star, mode)


class _JacobianPair:
    """The two coefficients block_torque needs, from separate arrays."""

    def __init__(self, J0: np.ndarray, Lambda0: np.ndarray) -> None:
        self.J0 = np.asarray(J0, dtype=float)
        self.Lambda0 = np.asarray(Lambda0, dtype=float)


def saturate(tau: np.ndarray, limits: np.ndarray, method: str = 'clip') -> np.ndarray:
    """
    Limit joint torques to |tau_i| <= limits_i (N m).

    'clip' clips each joint independently (distorts the direction of the command);
    'scale' multiplies the whole vector by one factor <= 1, preserving its direction.

    :raises ValueError: for non-positive or non-finite limits, or an unknown method.
    """
    tau = np.asarray(tau, dtype=float)
    limits = np.broadcast_to(np.asarray(limits, dtype=float), tau.shape)
    if not np.all(np.isfinite(limits)) or np.any(limits <= 0.0):
        raise ValueError(f'limits: must be finite and > 0, got {limits.tolist()!r}')
    if method == 'clip':
        return np.clip(tau, -limits, limits)
    if method == 'scale':
        ratio = np.max(np.abs(tau) / limits) if tau.size else 0.0
        return tau / ratio if ratio > 1.0 else tau.copy()
    raise ValueError(f"method: expected 'clip' or 'scale', got {method!r}")
