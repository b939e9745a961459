"""
Whole-specification validation of a COSMOS task specification (Khatib & Burdick, section 2).

A task specification arrives as plain Python/numpy values (``validate_task``'s ``fields``;
``cosmos_nodes.conversions.decode_task`` builds them from a TaskSpec message). It is
checked as a whole before any part of it is returned, so a rejected specification never
takes effect: the caller keeps its previous task. Every rejection is a ValueError whose
message names the field as ``task_spec.<field>`` (the TaskSpec message path, e.g.
``task_spec.pose_d.orientation``), the offending value and the limit.

Frames and units: every vector and orientation is in R0 = base_link (mounting surface,
z up); quaternions are ROS order (x, y, z, w); SI units (m, rad, N, N m, s). wrench_d is
the wrench the finger APPLIES TO THE ENVIRONMENT (as in eq. 22 and TaskSpec.msg).

Checks, in order
----------------
1. Shape and type: every field present, numbers where numbers are expected, the right
   lengths; no unknown field.
2. ``mode`` is the code of one of ``TASK_MODES`` (TaskSpec MODE_*, decoded to a ``Mode``);
   quaternions of unit norm within ``task_specification.QUATERNION_NORM_TOLERANCE``;
   selection flags exactly 0 or 1 (eq. 1); every number finite; kp, kv of eq. 9 finite
   and > 0, the force gains of eq. 22 finite and >= 0.
3. With ``TaskLimits``: the magnitudes of the desired force and moment and of the desired
   linear and angular speed.
4. With ``TaskLimits``, an ``OperationalSpaceModel`` and the current joint positions q:
   the first target is reachable within the joint limits (``kinematics.inverse_kinematics``)
   and close enough to the current pose that the eq. 9 servo's response to it stays within
   the speed limits (``servo_analysis.peak_speed``); a task's own gains give a stable
   sampled servo (``servo_analysis.check_sampled_gains``).

Motion directions
-----------------
Only the motion-controlled directions of the first target count in step 4: Omega of
eq. 3 (Omega = I in free motion, whatever the flags). With p, R the current pose of the
operational frame (R0) and

    delta_p   = Omega_pos (p_d - p)                    (m, R0)
    delta_phi = Omega_rot log3(R_d R^T)                (rad, R0: rotation vector R -> R_d)

the target is p_t = p + delta_p, R_t = exp([delta_phi]) R. Along force (moment)
directions the environment holds the end effector where it is, so the current position
(orientation) is kept there. With all rotation directions motion-controlled R_t = R_d;
with none R_t = R.

The speed check assumes the arm at rest when the specification takes effect and perfect
decoupling (eq. 14: the end effector is a unit mass driven by F* of eq. 9), and ignores
the twist_d feed-forward, which twist_d's own limit bounds. With scalar gains the error
then stays along delta_p (a fixed-axis rotation about delta_phi), so each block moves as
the scalar system of ``peak_speed`` with d = |delta_p| (m) or |delta_phi| (rad).
"""

import dataclasses
import math
import numbers
from typing import Mapping, Optional

import numpy as np
import pinocchio as pin

from .control_laws import Mode, TASK_MODES
from .gain_design import (check_environment_stiffness, design_omega_n,
                          MAX_FORCE_RISE_TIME_S)
from .gains import DEFAULT_FORCE_DESIGN, DEFAULT_GAINS, POSITIVE_GAINS, TASK_GAINS
from .kinematics import (
    IK_EXTRA_RANDOM_SEEDS,
    IK_ORIENTATION_TOLERANCE,
    IK_POSITION_TOLERANCE,
    inverse_kinematics,
)
from .operational_space import OperationalSpaceModel
from .servo_analysis import check_sampled_gains, peak_speed
from .task_specification import (
    rotation_from_quaternion,
    sigma_from_flags,
    TaskSpecification,
)

#: Gains.msg, in message order (gains.GAINS); POSITIVE_GAINS (stiffness and damping of
#: eq. 9) must be > 0, the force gains of eq. 22 and the integral rates may be 0.
GAIN_FIELDS = TASK_GAINS

#: fields key -> (message path named in errors, expected length or None).
FIELD_PATHS = {
    'mode': ('task_spec.mode', None),
    'force_frame': ('task_spec.force_frame', 4),
    'sigma_f': ('task_spec.sigma_f', 3),
    'moment_frame': ('task_spec.moment_frame', 4),
    'sigma_r': ('task_spec.sigma_r', 3),
    'position_d': ('task_spec.pose_d.position', 3),
    'orientation_d': ('task_spec.pose_d.orientation', 4),
    'twist_d': ('task_spec.twist_d', 6),
    'accel_d': ('task_spec.accel_d', 6),
    'wrench_d': ('task_spec.wrench_d', 6),
    'use_gains': ('task_spec.use_gains', None),
    'gains': ('task_spec.gains', None),
    'twist_duration_s': ('task_spec.twist_duration_s', None),
    'environment_stiffness': ('task_spec.environment_stiffness', None),
    'force_rise_time_s': ('task_spec.force_rise_time_s', None),
}
#: Fields that may be left out (0: the dynamics node's parameter; gains: use_gains false).
OPTIONAL_FIELDS = ('gains', 'twist_duration_s', 'environment_stiffness', 'force_rise_time_s')


@dataclasses.dataclass(frozen=True)
class DecodedTask:
    """
    A validated task specification in library terms (section 2 and 5, 'program decoding').

    All quantities in R0, SI units. ``mode`` is one of ``TASK_MODES``; constructed with
    anything ``Mode.parse`` takes, it is stored as the Mode.
    """

    mode: Mode
    spec: TaskSpecification          # Omega, Omega_tilde (eq. 3, 4)
    position_d: np.ndarray           # (3,) m
    rotation_d: np.ndarray           # (3, 3)
    twist_d: np.ndarray              # (6,) [v; omega], m/s, rad/s
    accel_d: np.ndarray              # (6,) m/s^2, rad/s^2
    wrench_d: np.ndarray             # (6,) N, N m, applied by the finger on the environment
    gains: Optional[dict]            # None: the dynamics node's gains (gains.resolve_gains)
    twist_duration_s: float = 0.0        # s the twist lasts, then the reference holds (0: always)
    environment_stiffness: float = 0.0   # N/m, k_e of the force design (0: the node's)
    force_rise_time_s: float = 0.0       # s, rise time of the force design (0: the node's)

    def __post_init__(self) -> None:
        """Store the mode as a Mode; refuse one that is no task mode (APPROACH)."""
        mode = Mode.parse(self.mode)
        if mode not in TASK_MODES:
            raise ValueError(f'mode = {mode}: a task has one of {[m.label for m in TASK_MODES]}')
        object.__setattr__(self, 'mode', mode)


@dataclasses.dataclass(frozen=True)
class TaskLimits:
    """
    Limits a task specification must respect, and the servo gains it is judged with.

    - ``max_force_n`` (N), ``max_moment_nm`` (N m): largest |f_d|, |m_d| of wrench_d. The
      WHOLE force and moment vectors are limited, not only their parts along Omega_tilde
      (eq. 4): the projection would let a nonsense value along a motion direction (a
      unit or frame bug upstream) through unnoticed, and would make the limit depend on
      the flags.
    - ``max_speed_mps`` (m/s), ``max_angular_speed_rps`` (rad/s): largest |v_d|, |omega_d|
      of twist_d, and largest predicted peak speed of the eq. 9 servo moving to the first
      target (``peak_speed``).
    - ``kp_position`` (1/s^2), ``kv_position`` (1/s), ``kp_orientation``,
      ``kv_orientation``: the servo's configured eq. 9 gains, used for the peak speed when
      the specification does not bring its own (use_gains false). Defaults: the servo
      node's defaults (critically damped, natural frequency 20 rad/s).
    - ``servo_period_s`` (s): the servo's sampling period T; a specification's own gains
      must give a stable sampled servo at it (``sampled_servo_radius``), and its own force
      rise time a designed damping of at most 1 / T (``gain_design.design_omega_n``).
    - ``force_damping_ratio``: zeta of the force design (eq. 21) the node uses.

    Every value must be a finite number > 0 (ValueError naming the field otherwise).
    """

    max_force_n: float = 50.0
    max_moment_nm: float = 5.0
    max_speed_mps: float = 1.0
    max_angular_speed_rps: float = 3.0
    kp_position: float = DEFAULT_GAINS['kp_position']
    kv_position: float = DEFAULT_GAINS['kv_position']
    kp_orientation: float = DEFAULT_GAINS['kp_orientation']
    kv_orientation: float = DEFAULT_GAINS['kv_orientation']
    servo_period_s: float = 0.005
    force_damping_ratio: float = DEFAULT_FORCE_DESIGN['force_damping_ratio']

    def __post_init__(self) -> None:
        """Check every limit: a finite number > 0."""
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not _is_real(value) or not math.isfinite(value) or value <= 0.0:
                raise ValueError(
                    f'TaskLimits.{field.name} = {value!r}: must be a finite number > 0')
            object.__setattr__(self, field.name, float(value))


def _is_real(value) -> bool:
    """Tell whether ``value`` is a real number (bools are not)."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _numeric_array(path: str, value) -> np.ndarray:
    """Return ``value`` as a float array if it holds numbers only; ValueError otherwise."""
    try:
        raw = np.asarray(value)
        if raw.dtype.kind not in 'biuf':
            raise TypeError
        return raw.astype(float)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f'{path} = {value!r}: expected numbers') from None


def _vector(path: str, value, size: int) -> np.ndarray:
    """Return a finite float vector of ``size`` numbers; ValueError naming ``path``."""
    array = _numeric_array(path, value)
    if array.shape != (size,):
        raise ValueError(f'{path} = {value!r}: expected {size} numbers, got shape '
                         f'{array.shape}')
    if not np.isfinite(array).all():
        raise ValueError(f'{path} = {array.tolist()}: every value must be finite')
    return array


def _mode(value) -> Mode:
    """Return the Mode of a TaskSpec mode code (an integer, one of ``TASK_MODES``)."""
    integral = isinstance(value, (numbers.Integral, np.integer)) and not isinstance(
        value, (bool, np.bool_))
    codes = [int(mode) for mode in TASK_MODES]
    if not integral or int(value) not in codes:
        shown = int(value) if integral else repr(value)
        raise ValueError(f'task_spec.mode = {shown}: must be one of {codes} '
                         f'({", ".join(mode.label for mode in TASK_MODES)})')
    return Mode(int(value))


def _gains(value) -> dict:
    """Check the eq. 9 and eq. 22 gains of Gains.msg; return them as floats."""
    if not isinstance(value, Mapping):
        raise ValueError(f'task_spec.gains = {value!r}: expected a mapping of the gains '
                         f'{list(GAIN_FIELDS)}')
    unknown = sorted(str(name) for name in value if name not in GAIN_FIELDS)
    if unknown:
        raise ValueError(f'task_spec.gains: unknown gain(s) {unknown}; expected '
                         f'{list(GAIN_FIELDS)}')
    gains = {}
    for name in GAIN_FIELDS:
        if name not in value:
            raise ValueError(f'task_spec.gains.{name}: missing (use_gains is true)')
        raw = value[name]
        # Stiffness and damping of eq. 9 must be positive; the force gains of eq. 22
        # may be zero (as the servos' own parameters allow).
        bound = '> 0' if name in POSITIVE_GAINS else '>= 0'
        if not _is_real(raw):
            raise ValueError(f'task_spec.gains.{name} = {raw!r}: must be a finite number '
                             f'{bound}')
        gain = float(raw)
        if not math.isfinite(gain) or gain < 0.0 or (name in POSITIVE_GAINS and gain == 0.0):
            raise ValueError(f'task_spec.gains.{name} = {gain}: must be a finite number '
                             f'{bound}')
        gains[name] = gain
    return gains


#: The longest twist_duration_s, s: an hour. The motions asked here last seconds (a
#: commander's segment extrapolate_s, a path's lap, an experiment's move) to minutes (the
#: demo); a longer one is a unit error upstream (ms, ns for s), which the reachability of
#: the motion's end cannot catch when the twist is zero (and with a twist, its end is then
#: metres away, not a number the servo should integrate towards).
MAX_TWIST_DURATION_S = 3600.0

#: The largest value of each optional number field (0 < value <= it; the environment
#: stiffness also has a smallest, gain_design.ENVIRONMENT_STIFFNESS_RANGE), and its unit.
DESIGN_MAXIMA = {'twist_duration_s': (MAX_TWIST_DURATION_S, 's'),
                 'force_rise_time_s': (MAX_FORCE_RISE_TIME_S, 's')}

#: What 0 means in an optional number field.
ZERO_MEANS = {'twist_duration_s': 'for ever',
              'environment_stiffness': "the dynamics node's parameter",
              'force_rise_time_s': "the dynamics node's parameter"}


def _design_field(key: str, raw, use_gains: bool) -> float:
    """
    Check an optional number: finite and >= 0, 0 when the task has gains (design).

    A value > 0 is within its physical range: the environment stiffness within
    gain_design.ENVIRONMENT_STIFFNESS_RANGE, a rise time and a duration at most their
    DESIGN_MAXIMA (the shortest rise time is the servo's: ``design_omega_n``, with limits).
    """
    path = FIELD_PATHS[key][0]
    if not _is_real(raw) or not math.isfinite(float(raw)) or float(raw) < 0.0:
        raise ValueError(f'{path} = {raw!r}: must be a finite number >= 0 (0: '
                         f'{ZERO_MEANS[key]})')
    if use_gains and float(raw) > 0.0:
        raise ValueError(f'{path} = {float(raw):g}: the force design applies only without '
                         "the task's own gains (use_gains is true; limit 0)")
    value = float(raw)
    if value > 0.0 and key == 'environment_stiffness':
        check_environment_stiffness(value, path)
    elif key in DESIGN_MAXIMA and value > DESIGN_MAXIMA[key][0]:
        limit, unit = DESIGN_MAXIMA[key]
        raise ValueError(f'{path} = {value:g} {unit}: above the limit {limit:g} {unit} '
                         f'(0: {ZERO_MEANS[key]})')
    return value


def _check_fields(fields) -> None:
    """Check that ``fields`` is a mapping with exactly the known keys."""
    if not isinstance(fields, Mapping):
        raise ValueError(f'task_spec: expected a mapping of fields, got {fields!r}')
    unknown = sorted(str(key) for key in fields if key not in FIELD_PATHS)
    if unknown:
        raise ValueError(f'task_spec.{unknown[0]}: not a task specification field '
                         f'(unknown {unknown}; expected {sorted(FIELD_PATHS)})')
    for key, (path, _) in FIELD_PATHS.items():
        if key in OPTIONAL_FIELDS:
            continue
        if key not in fields:
            raise ValueError(f'{path}: missing')


def _magnitude_limit(path: str, vector: np.ndarray, limit: float, limit_name: str,
                     unit: str) -> None:
    """Refuse |vector| > limit, naming ``path``, the vector, its norm and the limit."""
    magnitude = float(np.linalg.norm(vector))
    if magnitude > limit:
        raise ValueError(f'{path} = {vector.tolist()}: magnitude {magnitude:.6g} {unit} '
                         f'exceeds the limit {limit_name} = {limit:g} {unit}')


def _servo_gains(gains: Optional[dict], limits: TaskLimits):
    """Return (kp_pos, kv_pos, kp_rot, kv_rot) of eq. 9: the task's own, else the limits'."""
    source = gains if gains is not None else dataclasses.asdict(limits)
    return (source['kp_position'], source['kv_position'], source['kp_orientation'],
            source['kv_orientation'])


def _check_first_target(task: DecodedTask, limits: TaskLimits, model: OperationalSpaceModel,
                        q) -> None:
    """Refuse a first target out of reach or too far for the speed limits (module doc)."""
    q_array = _numeric_array('q', q)
    nq = model.model.nq
    if q_array.shape != (nq,) or not np.isfinite(q_array).all():
        raise ValueError(f'q = {q_array.tolist()}: expected {nq} finite joint positions '
                         f'(rad)')
    Omega = np.eye(6) if task.mode is Mode.FREE_MOTION else task.spec.Omega
    position, rotation = model.contact_pose(q_array)
    delta_p = Omega[:3, :3] @ (task.position_d - position)
    delta_phi = Omega[3:, 3:] @ pin.log3(task.rotation_d @ rotation.T)
    target_p = position + delta_p
    target_R = pin.exp3(delta_phi) @ rotation

    # (a) reachable within the joint limits
    result = inverse_kinematics(model, q_array, target_p, target_R)
    if not result.converged:
        lower = model.model.lowerPositionLimit.tolist()
        upper = model.model.upperPositionLimit.tolist()
        why = (f'inverse kinematics from q and {IK_EXTRA_RANDOM_SEEDS + 1} other seeds found '
               f'no configuration within the joint limits (lower {lower}, upper {upper} '
               f'rad) reaching it: best residual {result.position_error:.4g} m '
               f'(limit {IK_POSITION_TOLERANCE:g} m) and {result.orientation_error:.4g} rad '
               f'(limit {IK_ORIENTATION_TOLERANCE:g} rad)')
        if result.position_error >= IK_POSITION_TOLERANCE:
            raise ValueError(f'task_spec.pose_d.position = {task.position_d.tolist()}: '
                             f'target {target_p.tolist()} (motion directions) is out of '
                             f'the workspace: {why}')
        raise ValueError(f'task_spec.pose_d.orientation: target rotation vector '
                         f'{delta_phi.tolist()} rad from the current orientation is out '
                         f'of reach: {why}')

    # (a') with a duration, where the motion ends is reachable too (the twist along the
    # motion directions, for that long)
    if task.twist_duration_s > 0.0:
        T = task.twist_duration_s
        end_p = target_p + Omega[:3, :3] @ task.twist_d[:3] * T
        end_R = pin.exp3(Omega[3:, 3:] @ task.twist_d[3:] * T) @ target_R
        end = inverse_kinematics(model, result.q, end_p, end_R)
        if not end.converged:
            raise ValueError(
                f'task_spec.twist_duration_s = {T:g}: the motion ends at {end_p.tolist()} '
                f'(twist_d for {T:g} s), out of the workspace within the joint limits: best '
                f'residual {end.position_error:.4g} m (limit {IK_POSITION_TOLERANCE:g} m) and '
                f'{end.orientation_error:.4g} rad (limit {IK_ORIENTATION_TOLERANCE:g} rad)')

    # (b) the servo of eq. 9 moving to it stays within the speed limits
    kp_pos, kv_pos, kp_rot, kv_rot = _servo_gains(task.gains, limits)
    for path, step, kp, kv, limit, limit_name, unit, sunit in (
            ('task_spec.pose_d.position', delta_p, kp_pos, kv_pos, limits.max_speed_mps,
             'max_speed_mps', 'm', 'm/s'),
            ('task_spec.pose_d.orientation', delta_phi, kp_rot, kv_rot,
             limits.max_angular_speed_rps, 'max_angular_speed_rps', 'rad', 'rad/s')):
        distance = float(np.linalg.norm(step))
        v_peak = peak_speed(distance, kp, kv)
        if v_peak > limit:
            raise ValueError(
                f'{path}: first target {distance:.6g} {unit} from the current pose (motion '
                f'directions) gives a predicted peak speed {v_peak:.6g} {sunit} of the '
                f'eq. 9 servo (kp = {kp:g} 1/s^2, kv = {kv:g} 1/s), above the limit '
                f'{limit_name} = {limit:g} {sunit}; at most '
                f'{distance * limit / v_peak:.4g} {unit} per step')


def validate_task(fields: Mapping, limits: Optional[TaskLimits] = None,
                  model: Optional[OperationalSpaceModel] = None, q=None) -> DecodedTask:
    """
    Check a whole task specification and decode it (module docstring: checks, frames).

    :param fields: mapping with the keys 'mode' (int, a TaskSpec MODE_* code: the value of
        one of ``TASK_MODES``), 'force_frame'
        and 'moment_frame' (quaternions x, y, z, w: orientation of R_f, R_r in R0),
        'sigma_f' and 'sigma_r' (3 flags each, eq. 1), 'position_d' (3, m),
        'orientation_d' (quaternion x, y, z, w), 'twist_d' ([v; omega], m/s, rad/s),
        'accel_d' (m/s^2, rad/s^2), 'wrench_d' ([f; m], N, N m), 'use_gains' (bool) and,
        when use_gains is true, 'gains' (mapping of the 12 ``GAIN_FIELDS``); optionally
        'environment_stiffness' (N/m) and 'force_rise_time_s' (s) of the force design
        (0 or absent: the dynamics node's).
    :param limits: if given, the magnitude limits of wrench_d and twist_d are enforced
        (the whole force and moment vectors, see ``TaskLimits``).
    :param model: with ``q`` (current joint positions, rad) and ``limits``: the first
        target must be reachable within the joint limits and reachable by the eq. 9
        servo without exceeding the speed limits (module docstring, ``peak_speed``).
    :returns: the DecodedTask; nothing is returned unless every check passed.
    :raises ValueError: naming the field (``task_spec.<field>``), value and limit.
    """
    if (model is None) != (q is None):
        raise ValueError('model, q: the reachability and speed checks need both the model '
                         'and the current joint positions q')
    if model is not None and limits is None:
        raise ValueError('limits: the reachability and speed checks need TaskLimits')
    if limits is not None and not isinstance(limits, TaskLimits):
        raise ValueError(f'limits = {limits!r}: expected a TaskLimits')
    _check_fields(fields)
    mode = _mode(fields['mode'])
    frames = {}
    for key in ('force_frame', 'moment_frame', 'orientation_d'):
        path = FIELD_PATHS[key][0]
        frames[key] = rotation_from_quaternion(_numeric_array(path, fields[key]), field=path)
    flags = {}
    for key in ('sigma_f', 'sigma_r'):
        path = FIELD_PATHS[key][0]
        _numeric_array(path, fields[key])
        flags[key] = np.diag(sigma_from_flags(fields[key], field=path))
    spec = TaskSpecification.from_flags(R_f=frames['force_frame'], sigma_f=flags['sigma_f'],
                                        R_r=frames['moment_frame'], sigma_r=flags['sigma_r'])
    vectors = {key: _vector(FIELD_PATHS[key][0], fields[key], FIELD_PATHS[key][1])
               for key in ('position_d', 'twist_d', 'accel_d', 'wrench_d')}
    use_gains = fields['use_gains']
    if not isinstance(use_gains, (bool, np.bool_)):
        raise ValueError(f'task_spec.use_gains = {use_gains!r}: must be true or false')
    gains = _gains(fields.get('gains')) if use_gains else None
    design = {key: _design_field(key, fields.get(key, 0.0), use_gains)
              for key in ('environment_stiffness', 'force_rise_time_s')}
    design['twist_duration_s'] = _design_field('twist_duration_s',
                                               fields.get('twist_duration_s', 0.0), False)
    task = DecodedTask(mode, spec, vectors['position_d'], frames['orientation_d'],
                       vectors['twist_d'], vectors['accel_d'], vectors['wrench_d'], gains,
                       **design)
    if limits is None:
        return task

    if task.force_rise_time_s > 0.0:
        design_omega_n(task.force_rise_time_s, limits.force_damping_ratio,
                       limits.servo_period_s, field='task_spec.force_rise_time_s')

    _magnitude_limit('task_spec.wrench_d.force', task.wrench_d[:3], limits.max_force_n,
                     'max_force_n', 'N')
    _magnitude_limit('task_spec.wrench_d.torque', task.wrench_d[3:], limits.max_moment_nm,
                     'max_moment_nm', 'N m')
    _magnitude_limit('task_spec.twist_d.linear', task.twist_d[:3], limits.max_speed_mps,
                     'max_speed_mps', 'm/s')
    _magnitude_limit('task_spec.twist_d.angular', task.twist_d[3:],
                     limits.max_angular_speed_rps, 'max_angular_speed_rps', 'rad/s')
    if gains is not None:
        check_sampled_gains(gains, limits.servo_period_s, 'task_spec.gains')
    if model is not None:
        _check_first_target(task, limits, model, q)
    return task


def continues_task(previous: Optional[DecodedTask], task: DecodedTask) -> bool:
    """
    Return True when ``task`` changes only the motion reference of ``previous``.

    A commander streaming a moving reference (a path) sends a specification per segment:
    the same mode, force and moment frames and flags (Omega, Omega_tilde of eq. 3, 4),
    desired wrench (eq. 22), gains and force design, with a new x_d, xdot_d, xddot_d (eq. 9)
    and duration. Such a specification continues the one in force: the servos keep their
    contact phase (eq. 17/18), integrals and oscillation monitor instead of starting them
    afresh as for a new task. Not in the paper (docs/beyond_paper.md).
    """
    if previous is None or previous.mode is not task.mode:
        return False
    a, b = previous.spec, task.spec
    same = all(np.array_equal(x, y) for x, y in (
        (a.R_f, b.R_f), (a.sigma_f, b.sigma_f), (a.R_r, b.R_r), (a.sigma_r, b.sigma_r),
        (previous.wrench_d, task.wrench_d)))
    return (same and previous.gains == task.gains
            and previous.environment_stiffness == task.environment_stiffness
            and previous.force_rise_time_s == task.force_rise_time_s)


__all__ = [
    'continues_task', 'DecodedTask', 'FIELD_PATHS', 'GAIN_FIELDS', 'OPTIONAL_FIELDS',
    'POSITIVE_GAINS', 'TaskLimits', 'validate_task',
]
