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
- Gains are scalars, diagonals or full matrices in R0 with as many rows as the command they
  act on: (3,) or (3, 3) for one block, (6,) or (6, 6) for all six rows. A gain that is
  diagonal in the task frame R_f is R_f diag(k) R_f^T in R0 (the force gains K_f, K_vf
  arrive so, 3 x 3); scalar gains are frame-independent.
- Modes follow cosmos_interfaces/TaskSpec: FREE_MOTION (eq. 14, Omega = I), IMPACT_TRANSITION
  (eq. 18), CONTACT (eq. 17 with eq. 22), plus the phases APPROACH and CONTACT_LOST (see
  ``Mode``).
- ``coeffs`` arguments need only the attributes ``J0`` (6, n) and ``Lambda0`` (6, 6),
  numpy arrays: ``operational_space.Coefficients`` or any message-decoded equivalent.

Rows and blocks
---------------
Omega and Omega_tilde are block diagonal (eq. 3, 4), so every law separates into the
'translation' block (rows 0:3 of each 6-vector, Omega[0:3, 0:3]) and the 'rotation' block
(rows 3:6). The commands of eq. 9 (``motion_command``), eq. 16 (``damping_command``) and
eq. 22 (``active_force_command``) compute one block's rows, or all six with block None.
Their inputs are grouped under the paper's names: ``TaskReference`` (mode, Omega,
Omega_tilde, x_d, xdot_d, xddot_d, F_d), ``EndEffectorState`` (x, xdot, F_s, Fdot_s) and
``BlockGains`` (k_p, k_v, K_f, K_vf, K_fdot; defaults: ``gains.DEFAULT_GAINS``).

Two levels for the COSMOS servos: ``block_torque`` takes the decoupled commands F_m*, F_a*,
F_s* (6-vectors); ``servo_contribution`` computes one block's rows of them with the three
command functions (what a servo processor does each tick) and splits the same way.
"""

import enum
from typing import NamedTuple, Optional, Union

import numpy as np

# re-exported: a servo evaluates eq. 11 itself at servo rate (laws.b_tilde_from_coefficients)
from .operational_space import b_tilde_from_coefficients  # noqa: F401
from .operational_space import Coefficients, orientation_error

Gain = Union[float, np.ndarray]

#: Rows of each block in a 6-vector [translation; rotation], and in Omega, Omega_tilde.
BLOCK_ROWS = {'translation': slice(0, 3), 'rotation': slice(3, 6)}
_ALL_ROWS = slice(0, 6)
#: format() type characters that ask for Mode's integer value rather than its label.
_INTEGER_FORMATS = frozenset('bcdnoxX')


class Mode(enum.IntEnum):
    """
    Control mode; values 0-2 equal cosmos_interfaces/TaskSpec MODE_* constants.

    APPROACH (3) is not a TaskSpec mode: it is the phase of MODE_IMPACT_TRANSITION before
    contact is sensed (``transition.ImpactTransition``): motion control in every direction
    (eq. 14), but along the force directions only the velocity error acts, so the finger
    moves towards the surface at the commanded speed instead of stopping at a position.

    CONTACT_LOST (4, not in the paper) is the phase of a CONTACT task whose surface is gone
    (``transition.ImpactTransition``): motion control in every direction (eq. 14), along the
    force directions towards the lost surface at a set speed for a set distance at most
    (``transition.lost_contact_reference``), until contact is sensed again.

    ``str(mode)`` and f-string formatting give the ``label`` ('free_motion',
    'impact_transition', 'contact', 'approach'), so logs and error messages read as words;
    an integer format (f'{mode:d}') and ``int(mode)`` give the TaskSpec code.
    """

    FREE_MOTION = 0
    IMPACT_TRANSITION = 1
    CONTACT = 2
    APPROACH = 3
    CONTACT_LOST = 4

    @property
    def label(self) -> str:
        """Return the mode's name in logs and messages: the member name in lower case."""
        return self.name.lower()

    def __str__(self) -> str:
        """Return the label (IntEnum's own str is the integer)."""
        return self.name.lower()

    def __format__(self, format_spec: str) -> str:
        """Format the label; with an integer type ('d', 'x', ...) the integer value."""
        if format_spec[-1:] in _INTEGER_FORMATS:
            return format(int(self), format_spec)
        return format(self.name.lower(), format_spec)

    @classmethod
    def parse(cls, value: Union['Mode', int, str]) -> 'Mode':
        """
        Return the Mode for a Mode, its integer value or its label (any case).

        The ImpactTransition phase name 'transition' is accepted for IMPACT_TRANSITION.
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
            f'mode: expected one of {[m.label for m in cls]} or {[int(m) for m in cls]}'
            f', got {value!r}')


#: The modes a task specification may have (TaskSpec MODE_*); APPROACH is a phase of one.
TASK_MODES = (Mode.FREE_MOTION, Mode.IMPACT_TRANSITION, Mode.CONTACT)
#: Modes without force control: eq. 14 with F_m* alone.
_MOTION_ONLY = (Mode.FREE_MOTION, Mode.APPROACH, Mode.CONTACT_LOST)


class TaskReference(NamedTuple):
    """
    What the task asks of the operational point at one instant (sections 2 and 4), in R0.

    - ``mode``: a ``Mode`` (or what ``Mode.parse`` takes).
    - ``Omega``, ``Omega_tilde`` (6, 6): the generalized specification matrices of eq. 3,
      4, block diagonal; Omega = I and Omega_tilde = 0 in free motion.
    - ``position_d`` (3,) m and ``rotation_d`` (3, 3): x_d, the desired pose (rotation: the
      operational frame's desired axes in R0).
    - ``twist_d`` (6,) xdot_d [v; omega] (m/s, rad/s), ``accel_d`` (6,) xddot_d (m/s^2,
      rad/s^2), ``F_d`` (6,) the desired wrench applied to the environment (N, N m); None
      is zero.
    """

    mode: Mode
    Omega: np.ndarray
    Omega_tilde: np.ndarray
    position_d: np.ndarray
    rotation_d: np.ndarray
    twist_d: Optional[np.ndarray] = None
    accel_d: Optional[np.ndarray] = None
    F_d: Optional[np.ndarray] = None


class EndEffectorState(NamedTuple):
    """
    The operational point as measured at one instant, in R0.

    - ``position`` (3,) m and ``rotation`` (3, 3): x, the pose of the operational frame.
    - ``twist`` (6,): xdot = J0 qd, [v; omega] (m/s, rad/s).
    - ``F_s`` (6,): the sensed wrench the finger applies to the environment (N, N m);
      ``Fdot_s`` (6,): its rate (N/s, N m/s). None is zero (no force-rate feedback).
    """

    position: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    F_s: Optional[np.ndarray] = None
    Fdot_s: Optional[np.ndarray] = None


class BlockGains(NamedTuple):
    """
    The servo gains of one block (or of all six rows), R0 (module docstring: shapes).

    - ``k_p`` (1/s^2), ``k_v`` (1/s): stiffness and damping of eq. 9.
    - ``K_f`` (dimensionless): force feedback gain of eq. 22 (k_m for the rotation block).
    - ``K_vf`` (1/s): velocity damping of eq. 16, 18, 22 (k_vm for the rotation block).
    - ``K_fdot`` (s): force-rate feedback (after eq. 18).
    - ``k_i``, ``K_if`` (1/s): the integral rates of the motion and force errors, in contact
      (not in the paper; ``integral.IntegralAction``); 0: none.

    No defaults for the paper's gains here: ``gains.DEFAULT_GAINS`` holds them
    (``gains.default_block_gains``), ``gains.GainsInForce.block`` gives the gains of one
    update.
    """

    k_p: Gain
    k_v: Gain
    K_f: Gain
    K_vf: Gain
    K_fdot: Gain
    k_i: Gain = 0.0
    K_if: Gain = 0.0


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
    """Return ``value`` as a float (dim,) array, zeros for None; ValueError naming field."""
    if value is None:
        return np.zeros(dim)
    arr = np.asarray(value, dtype=float)
    if arr.shape != (dim,):
        raise ValueError(f'{field}: expected shape ({dim},), got {arr.shape}')
    return arr


def _rows(block: Optional[str]) -> slice:
    """Return the rows of ``block`` ('translation', 'rotation'; None: all six)."""
    if block is None:
        return _ALL_ROWS
    return _servo_rows(block)


def _servo_rows(block: str) -> slice:
    """Return the rows of a servo's block; ValueError for anything else."""
    rows = BLOCK_ROWS.get(block) if isinstance(block, str) else None
    if rows is None:
        raise ValueError(f'block: expected one of {sorted(BLOCK_ROWS)}, got {block!r}')
    return rows


def block_gains(k_translation: float, k_rotation: float) -> np.ndarray:
    """Return the diagonal (6,) [k_t, k_t, k_t, k_r, k_r, k_r] (e.g. k_f and k_m of Gains)."""
    return np.array([k_translation] * 3 + [k_rotation] * 3, dtype=float)


def pose_error(reference: TaskReference, state: EndEffectorState,
               block: Optional[str] = None) -> np.ndarray:
    """
    Return e of eq. 9, the block's rows: x - x_d (m) and/or delta_phi = log3(R R_d^T) (rad).

    In R0: (3,) for a block, (6,) [translation; rotation] for block None.
    """
    if block == 'translation':
        return (_vec(state.position, 3, 'state.position')
                - _vec(reference.position_d, 3, 'reference.position_d'))
    if block == 'rotation':
        return orientation_error(state.rotation, reference.rotation_d)
    _rows(block)
    return np.concatenate((_vec(state.position, 3, 'state.position')
                           - _vec(reference.position_d, 3, 'reference.position_d'),
                           orientation_error(state.rotation, reference.rotation_d)))


def motion_command(reference: TaskReference, state: EndEffectorState, gains: BlockGains,
                   block: Optional[str] = None) -> np.ndarray:
    """
    Return F_m_star of eq. 9 for the unit-mass decoupled end effector: the block's rows.

    F_m* = xddot_d - k_p e - k_v (xdot - xdot_d), with e = x - x_d (translation, m) or the
    instantaneous rotation vector delta_phi = log3(R R_d^T) (rotation, rad; section 4).

    In APPROACH, e is projected on Omega: no position error along the force directions (nor
    orientation error about the moment directions), only the velocity error, so the finger
    keeps moving towards the surface at xdot_d.

    :param reference: mode, Omega (APPROACH only), x_d, xdot_d, xddot_d (R0).
    :param state: x and xdot (R0).
    :param gains: ``k_p`` (1/s^2) and ``k_v`` (1/s) of the rows.
    :param block: 'translation' (rows 0:3), 'rotation' (rows 3:6) or None (all six).
    :returns: [a] or [alpha] (3,) for a block, [a; alpha] (6,) for all rows (m/s^2, rad/s^2).
    """
    rows = _rows(block)
    error = pose_error(reference, state, block)
    if Mode.parse(reference.mode) is Mode.APPROACH:
        error = np.asarray(reference.Omega, dtype=float)[rows, rows] @ error
    e_twist = (_vec(state.twist, 6, 'state.twist')[rows]
               - _vec(reference.twist_d, 6, 'reference.twist_d')[rows])
    return (_vec(reference.accel_d, 6, 'reference.accel_d')[rows]
            - _apply_gain(gains.k_p, error, 'gains.k_p')
            - _apply_gain(gains.k_v, e_twist, 'gains.k_v'))


def damping_command(state: EndEffectorState, gains: BlockGains,
                    block: Optional[str] = None) -> np.ndarray:
    """
    Return F_s_star = -K_vf xdot: the velocity damping vector of eq. 16, the block's rows.

    In R0, m/s^2 and rad/s^2 (eq. 17 and 18 multiply it by Lambda0 Omega_tilde);
    ``gains.K_vf`` in 1/s. Equals the k_vf term of eq. 21/22.

    :param block: 'translation' (rows 0:3), 'rotation' (rows 3:6) or None (all six).
    """
    rows = _rows(block)
    return -_apply_gain(gains.K_vf, _vec(state.twist, 6, 'state.twist')[rows], 'gains.K_vf')


def active_force_command(reference: TaskReference, state: EndEffectorState,
                         gains: BlockGains, block: Optional[str] = None) -> np.ndarray:
    """
    Return F_a_star = Omega_tilde (F_d + K_f (F_d - F_s) - K_fdot Fdot_s): the block's rows.

    The force part of eq. 22 (its first term), with the force-rate feedback mentioned after
    eq. 18 (Fdot_s in N/s, K_fdot in s; none when ``state.Fdot_s`` is None). F_d, F_s:
    desired and sensed wrench applied to the environment (N, N m, R0). Projecting with
    Omega_tilde keeps only the force-controlled directions (eq. 17 projects again;
    Omega_tilde is idempotent).

    :param block: 'translation' (rows 0:3), 'rotation' (rows 3:6) or None (all six).
    """
    rows = _rows(block)
    F_d = _vec(reference.F_d, 6, 'reference.F_d')[rows]
    F_s = _vec(state.F_s, 6, 'state.F_s')[rows]
    command = F_d + _apply_gain(gains.K_f, F_d - F_s, 'gains.K_f')
    if state.Fdot_s is not None:
        command = command - _apply_gain(
            gains.K_fdot, _vec(state.Fdot_s, 6, 'state.Fdot_s')[rows], 'gains.K_fdot')
    return np.asarray(reference.Omega_tilde, dtype=float)[rows, rows] @ command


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

    FREE_MOTION, APPROACH and CONTACT_LOST ignore the specification matrices and F_a*,
    F_s* (APPROACH and CONTACT_LOST differ from FREE_MOTION only in F_m*, see
    ``motion_command`` and ``transition.lost_contact_reference``); IMPACT_TRANSITION
    ignores F_a*.
    """
    mode = Mode.parse(mode)
    if mode in _MOTION_ONLY:
        return free_motion_torque(coeffs, F_m_star, b_tilde, g)
    if mode is Mode.IMPACT_TRANSITION:
        return impact_transition_torque(coeffs, Omega, Omega_tilde, F_m_star, F_s_star,
                                        b_tilde, g)
    return unified_torque(coeffs, Omega, Omega_tilde, F_m_star, F_a_star, F_s_star,
                          b_tilde, g)


def check_block_diagonal(Omega: np.ndarray, Omega_tilde: np.ndarray) -> None:
    """
    Refuse an Omega or Omega_tilde that couples translation and rotation (no split).

    ValueError naming the matrix and its largest off-diagonal-block entry. The servos
    judge every coefficients message with it on arrival, and the split torque on use.
    """
    for name, matrix in (('Omega', Omega), ('Omega_tilde', Omega_tilde)):
        # .any() first: the entries' magnitude only for the message (checked every tick)
        if matrix[:3, 3:].any() or matrix[3:, :3].any():
            coupling = max(np.abs(matrix[:3, 3:]).max(), np.abs(matrix[3:, :3]).max())
            raise ValueError(f'{name}: must be block diagonal (eq. 3, 4) to split servos; '
                             f'largest off-diagonal-block entry {coupling:g}')


def _split_torque(rows: slice, coeffs: Coefficients, mode: Mode, Omega: np.ndarray,
                  Omega_tilde: np.ndarray, F_m_star: np.ndarray, F_a_star: np.ndarray,
                  F_s_star: np.ndarray) -> np.ndarray:
    """Return one block's share of eq. 17/18/14 from its rows of F* (``block_torque``)."""
    if mode in _MOTION_ONLY:
        y = F_m_star
        force = None
    else:
        Omega = np.asarray(Omega, dtype=float)
        Omega_tilde = np.asarray(Omega_tilde, dtype=float)
        check_block_diagonal(Omega, Omega_tilde)
        Omega_tilde_rows = Omega_tilde[rows, rows]
        y = Omega[rows, rows] @ F_m_star + Omega_tilde_rows @ F_s_star
        force = Omega_tilde_rows @ F_a_star if mode is Mode.CONTACT else None
    operational = coeffs.Lambda0[:, rows] @ y
    if force is not None:
        operational[rows] += force
    return coeffs.J0.T @ operational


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

    with y = Omega F_m* + Omega_tilde F_s* (or y = F_m* in FREE_MOTION, APPROACH and
    CONTACT_LOST; no F_a* term except in CONTACT). Only the block's three entries of each
    6-vector are read.
    translation + rotation + b_tilde + g equals ``commanded_torque`` for the same mode (up
    to floating-point rounding).

    :raises ValueError: for an unknown block, or an Omega / Omega_tilde that is not block
        diagonal.
    """
    rows = _servo_rows(block)
    mode = Mode.parse(mode)
    F_m = np.asarray(F_m_star, dtype=float)[rows]
    if mode in _MOTION_ONLY:
        return _split_torque(rows, coeffs, mode, Omega, Omega_tilde, F_m, None, None)
    F_s = np.asarray(F_s_star, dtype=float)[rows]
    F_a = np.asarray(F_a_star, dtype=float)[rows] if mode is Mode.CONTACT else None
    return _split_torque(rows, coeffs, mode, Omega, Omega_tilde, F_m, F_a, F_s)


def servo_contribution(block: str, coeffs: Coefficients, reference: TaskReference,
                       state: EndEffectorState, gains: BlockGains,
                       integral: Optional[tuple] = None) -> np.ndarray:
    """
    Return one COSMOS servo's joint torques (n,, N m): its rows of eq. 17/18/14.

    What the position ('translation') or orientation ('rotation') processor computes each
    tick, using only its own three rows and gains:

    - F_m* of eq. 9 (``motion_command``; in APPROACH the position error only along Omega),
    - F_s* = -K_vf xdot of eq. 16 (``damping_command``; not in the motion-only modes),
    - F_a* of eq. 22 with the force-rate feedback (``active_force_command``; CONTACT only),
    - split as ``block_torque`` does. b_tilde + g are NOT included: exactly one servo (or
      the caller) adds them, so the two servos plus b_tilde + g give ``commanded_torque``.

    ``integral`` (CONTACT only; not in the paper): (a_I, f_I), the block's (3,) integral
    contributions of ``integral.IntegralAction.update``: F_m* - a_I (m/s^2, rad/s^2) and
    F_a* + Omega_tilde f_I (N, N m). None: the paper's laws.

    :param block: 'translation' (rows 0:3) or 'rotation' (rows 3:6).
    :param coeffs: ``J0`` (6, n) and ``Lambda0`` (6, 6) arrays (module docstring).
    :param reference: the task at this tick (R0); ``state``: the measured x, xdot, F_s,
        Fdot_s (R0); ``gains``: this block's ``BlockGains`` (scalars, (3,) or (3, 3)).
    :raises ValueError: naming the field, for an unknown block or mode, a wrong shape, or an
        Omega / Omega_tilde that is not block diagonal.

    Example (the position servo in contact)::

        tau = servo_contribution(
            'translation', coeffs,
            TaskReference(Mode.CONTACT, Omega, Omega_tilde, position_d, rotation_d,
                          twist_d, accel_d, F_d),
            EndEffectorState(position, rotation, coeffs.J0 @ qd, F_s, Fdot_s),
            gains_in_force.block('translation'))
    """
    rows = _servo_rows(block)
    mode = Mode.parse(reference.mode)
    F_m_star = motion_command(reference, state, gains, block)
    if mode in _MOTION_ONLY:
        return _split_torque(rows, coeffs, mode, None, None, F_m_star, None, None)
    F_s_star = damping_command(state, gains, block)
    F_a_star = (active_force_command(reference, state, gains, block)
                if mode is Mode.CONTACT else None)
    if integral is not None and mode is Mode.CONTACT:
        a_I, f_I = integral
        F_m_star = F_m_star - a_I
        F_a_star = F_a_star + np.asarray(reference.Omega_tilde, dtype=float)[rows, rows] @ f_I
    return _split_torque(rows, coeffs, mode, reference.Omega, reference.Omega_tilde,
                         F_m_star, F_a_star, F_s_star)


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
