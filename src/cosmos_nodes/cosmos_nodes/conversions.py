"""
Messages <-> numpy for the COSMOS nodes (the library itself never sees a message).

Frames: R0 = base_link. Quaternions on the wire are ROS order (x, y, z, w).
"""

from __future__ import annotations

import array
from dataclasses import dataclass
from typing import List, Optional, Tuple

# DecodedTask and the gain names live in the library; re-exported for existing users.
from cosmos_control import (  # noqa: F401
    DecodedTask,
    GAIN_FIELDS,
    GainsInForce,
    Mode,
    OperationalSpaceModel,
    POSITIVE_GAINS,
    TASK_MODES,
    TaskLimits,
    validate_task,
)
# The gain fields of the messages: the gain table's (cosmos_control.gains.GAINS). Gains.msg
# has TASK_GAINS; DynamicCoefficients every gain, the scalars as float64 and K_f, K_vf,
# K_m, K_vm (MATRIX_GAINS: field -> GainsInForce name) as 3 x 3 float64[] in R0.
from cosmos_control.gains import MATRIX_GAINS, SCALAR_GAINS, TASK_GAINS
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.cdr import Layout
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.wire import Header, Stamp
import numpy as np
import pinocchio as pin


def quaternion_xyzw(msg) -> np.ndarray:
    return np.array([msg.x, msg.y, msg.z, msg.w], dtype=float)


def vector3(msg) -> np.ndarray:
    return np.array([msg.x, msg.y, msg.z], dtype=float)


def rotation_to_quaternion_msg(R: np.ndarray, msg) -> None:
    x, y, z, w = pin.Quaternion(np.asarray(R, dtype=float)).coeffs()
    msg.x, msg.y, msg.z, msg.w = float(x), float(y), float(z), float(w)


def wrench_to_array(msg) -> np.ndarray:
    """geometry_msgs/Wrench -> (6,) [force; torque]."""
    return np.concatenate([vector3(msg.force), vector3(msg.torque)])


def array_to_wrench(values, msg) -> None:
    msg.force.x, msg.force.y, msg.force.z = (float(v) for v in values[:3])
    msg.torque.x, msg.torque.y, msg.torque.z = (float(v) for v in values[3:6])


def path_arrays(msg) -> Tuple[np.ndarray, np.ndarray, List[int]]:
    """
    Return a nav_msgs/Path's positions (N, 3), quaternions (N, 4, x y z w), stamps (ns).

    Every pose is in the path's frame: a pose's header.frame_id other than empty or the
    path's is refused (ValueError naming it). The values are not checked here
    (cosmos_control.commands.path_rotations does, all at once).
    """
    frame = msg.header.frame_id
    for i, stamped in enumerate(msg.poses):
        if stamped.header.frame_id and stamped.header.frame_id != frame:
            raise ValueError(f"path.poses[{i}].header.frame_id = '{stamped.header.frame_id}'"
                             f": differs from path.header.frame_id = '{frame}'")
    poses = [stamped.pose for stamped in msg.poses]
    positions = np.array([(p.position.x, p.position.y, p.position.z) for p in poses],
                         dtype=float).reshape(-1, 3)
    quaternions = np.array([(p.orientation.x, p.orientation.y, p.orientation.z,
                             p.orientation.w) for p in poses], dtype=float).reshape(-1, 4)
    stamps = [stamp_to_ns(stamped.header.stamp) for stamped in msg.poses]
    return positions, quaternions, stamps


def segment_to_task_spec(segment, stamp, reference_stamp) -> TaskSpec:
    """
    Return the TaskSpec of a streamed segment (cosmos_control.commander_motion.Segment).

    In R0 (frame_id base_link), SI units; ``stamp`` (builtin_interfaces/Time) when it is
    issued, ``reference_stamp`` the update whose time the reference moves on from.
    """
    force = segment.force
    spec = TaskSpec()
    spec.header.stamp = stamp
    spec.header.frame_id = 'base_link'
    if force is None:
        spec.mode = TaskSpec.MODE_FREE_MOTION
        spec.force_frame.w = spec.moment_frame.w = 1.0
        spec.sigma_f = spec.sigma_r = [1, 1, 1]
    else:
        spec.mode = int(force.mode)     # Mode's values are TaskSpec's MODE_* constants
        rotation_to_quaternion_msg(force.R_f, spec.force_frame)
        rotation_to_quaternion_msg(force.R_r, spec.moment_frame)
        spec.sigma_f = [int(v) for v in force.sigma_f]
        spec.sigma_r = [int(v) for v in force.sigma_r]
        array_to_wrench(force.wrench, spec.wrench_d)
    p = spec.pose_d.position
    p.x, p.y, p.z = (float(v) for v in segment.position)
    rotation_to_quaternion_msg(segment.rotation, spec.pose_d.orientation)
    for vec, values in ((spec.twist_d.linear, segment.twist[:3]),
                        (spec.twist_d.angular, segment.twist[3:]),
                        (spec.accel_d.linear, segment.accel[:3]),
                        (spec.accel_d.angular, segment.accel[3:])):
        vec.x, vec.y, vec.z = (float(v) for v in values)
    spec.twist_duration_s = float(segment.duration_s)
    spec.reference_stamp.sec = reference_stamp.sec
    spec.reference_stamp.nanosec = reference_stamp.nanosec
    return spec


def _finite(field: str, values) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if not np.isfinite(array).all():    # the method: np.all() adds a Python-level wrapper
        raise ValueError(f'{field} = {array.tolist()}: every value must be finite')
    return array


def task_fields(msg: TaskSpec) -> dict:
    """Return a TaskSpec's fields as the plain values cosmos_control.validate_task takes."""
    return {
        'mode': int(msg.mode),
        'force_frame': quaternion_xyzw(msg.force_frame),
        'sigma_f': [int(v) for v in msg.sigma_f],
        'moment_frame': quaternion_xyzw(msg.moment_frame),
        'sigma_r': [int(v) for v in msg.sigma_r],
        'position_d': vector3(msg.pose_d.position),
        'orientation_d': quaternion_xyzw(msg.pose_d.orientation),
        'twist_d': np.concatenate([vector3(msg.twist_d.linear), vector3(msg.twist_d.angular)]),
        'accel_d': np.concatenate([vector3(msg.accel_d.linear), vector3(msg.accel_d.angular)]),
        'twist_duration_s': float(msg.twist_duration_s),
        'wrench_d': wrench_to_array(msg.wrench_d),
        'use_gains': bool(msg.use_gains),
        'gains': {name: float(getattr(msg.gains, name)) for name in TASK_GAINS},
        'environment_stiffness': float(msg.environment_stiffness),
        'force_rise_time_s': float(msg.force_rise_time_s),
    }


def decode_task(msg: TaskSpec, limits: Optional[TaskLimits] = None,
                model: Optional[OperationalSpaceModel] = None, q=None) -> DecodedTask:
    """
    Check a TaskSpec as a whole and decode it; ValueError names the field and value.

    Nothing of a rejected message takes effect: the caller keeps its previous task. The
    checks are cosmos_control.validate_task's: with ``limits`` also the wrench and speed
    limits, with ``model`` and the current joint positions ``q`` (rad) also the
    reachability of the first target and the servo's predicted peak speed.
    """
    return validate_task(task_fields(msg), limits=limits, model=model, q=q)


def hold_task_msg(position, rotation) -> TaskSpec:
    """Free motion holding a pose: the task in force before any user specification."""
    msg = TaskSpec()
    msg.mode = TaskSpec.MODE_FREE_MOTION
    msg.force_frame.w = 1.0
    msg.moment_frame.w = 1.0
    msg.sigma_f = [1, 1, 1]
    msg.sigma_r = [1, 1, 1]
    msg.pose_d.position.x, msg.pose_d.position.y, msg.pose_d.position.z = (
        float(v) for v in position)
    rotation_to_quaternion_msg(rotation, msg.pose_d.orientation)
    return msg


def _doubles(values) -> array.array:
    """Return a float64[] message field of an array (one copy of the bytes, no floats)."""
    return array.array('d', np.ascontiguousarray(values, dtype=float).tobytes())


def coefficients_to_msg(coeffs, task: DecodedTask, Omega, Omega_tilde, revision: int,
                        stamp, gains: GainsInForce,
                        out: Optional[DynamicCoefficients] = None,
                        null_space_t: Optional[np.ndarray] = None,
                        phase_revision: Optional[int] = None,
                        reference_stamp=None, holds: int = 0) -> DynamicCoefficients:
    """
    Fill a DynamicCoefficients (``out``, refilled in place, or a new one) and return it.

    ``task``: the specification in force, decoded (validate_task); ``gains``: the gains in
    force (cosmos_control.resolve_gains), with their design. ``null_space_t``: N^T of a
    redundant arm (cosmos_control.nullspace), sent with M(q); None: both fields empty.
    ``phase_revision``: the revision the task continues (None: ``revision``, it continues
    none); ``reference_stamp``: its TaskSpec.reference_stamp (None: 0, not streamed).
    ``holds``: the simulator's hold count the dynamics node knows of (SafetyFollower.count).

    Refilling one message saves building its nested messages (TaskSpec, Pose, Header) at
    every update, which cost more than the rest of the conversion (scripts/benchmark).
    """
    msg = DynamicCoefficients() if out is None else out
    msg.header.stamp.sec, msg.header.stamp.nanosec = stamp.sec, stamp.nanosec
    msg.header.frame_id = 'base_link'
    n = int(coeffs.q.shape[0])
    msg.n = n
    msg.q = _doubles(coeffs.q)
    msg.j0 = _doubles(coeffs.J0)
    msg.lambda0 = _doubles(coeffs.Lambda0)
    msg.b_tilde = _doubles(coeffs.B_tilde)
    msg.c_tilde = _doubles(coeffs.C_tilde)
    msg.g = _doubles(coeffs.g)
    p = msg.tip_pose.position
    p.x, p.y, p.z = (float(v) for v in coeffs.position)
    rotation_to_quaternion_msg(coeffs.rotation, msg.tip_pose.orientation)
    msg.omega = _doubles(Omega)
    msg.omega_tilde = _doubles(Omega_tilde)
    msg.task_revision = int(revision)
    msg.phase_revision = int(revision if phase_revision is None else phase_revision)
    msg.holds = int(holds)
    msg.mode = int(task.mode)
    msg.position_d = _doubles(task.position_d)
    msg.rotation_d = _doubles(task.rotation_d)
    msg.twist_d = _doubles(task.twist_d)
    msg.twist_duration_s = float(task.twist_duration_s)
    msg.reference_stamp.sec, msg.reference_stamp.nanosec = (
        (0, 0) if reference_stamp is None else (reference_stamp.sec, reference_stamp.nanosec))
    msg.accel_d = _doubles(task.accel_d)
    msg.wrench_d = _doubles(task.wrench_d)
    for name in SCALAR_GAINS:
        setattr(msg, name, getattr(gains, name))
    for field, name in MATRIX_GAINS.items():
        setattr(msg, field, _doubles(getattr(gains, name)))
    d = gains.design
    msg.force_gains = (DynamicCoefficients.FORCE_GAINS_FIXED if d is None
                       else DynamicCoefficients.FORCE_GAINS_DESIGNED)
    msg.m_effective = _doubles(np.zeros(3) if d is None else d.m_effective)
    msg.k_zf, msg.omega_n, msg.zeta = (0.0, 0.0, 0.0) if d is None else (
        d.k_zf, d.omega_design, d.zeta)
    empty = np.zeros(0)
    msg.null_space_t = _doubles(empty if null_space_t is None else null_space_t)
    msg.mass_matrix = _doubles(empty if null_space_t is None else coeffs.M)
    return msg


def null_space_from_msg(msg, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return (N^T, M), (n, n) each, of a DynamicCoefficients for an n-joint redundant arm.

    ValueError names the field: empty (a non-redundant arm's, or a dynamics node for
    another arm), the wrong size, or not finite.
    """
    out = []
    for field in ('null_space_t', 'mass_matrix'):
        values = _finite(f'coefficients.{field}', getattr(msg, field))
        if values.size != n * n:
            raise ValueError(f'coefficients.{field} has {values.size} values: expected '
                             f'{n * n} ({n} x {n}; the dynamics node sends it for n > 6)')
        out.append(values.reshape(n, n))
    return out[0], out[1]


class SerializedCoefficients:
    """
    A DynamicCoefficients received raw, read from its bytes (cosmos_nodes.cdr).

    Has the attributes coefficients_from_msg and the servos use: header.stamp, n, the
    float64 arrays (read-only numpy views into the bytes), the task's scalars and
    task_revision.
    """

    ARRAYS = ('q', 'j0', 'lambda0', 'b_tilde', 'c_tilde', 'g', 'omega', 'omega_tilde',
              'position_d', 'rotation_d', 'twist_d', 'accel_d', 'wrench_d',
              *MATRIX_GAINS, 'null_space_t', 'mass_matrix')
    SCALARS = ('n', 'task_revision', 'phase_revision', 'holds', 'mode', 'twist_duration_s',
               'force_gains') + SCALAR_GAINS
    _layout = None

    def __init__(self, data: bytes) -> None:
        if SerializedCoefficients._layout is None:
            SerializedCoefficients._layout = Layout(
                DynamicCoefficients, ('header.stamp.sec', 'header.stamp.nanosec',
                                      'reference_stamp.sec', 'reference_stamp.nanosec')
                + self.SCALARS + self.ARRAYS)
        fields = self._layout.read(data)
        self.data = data
        self.header = Header(Stamp(fields['header.stamp.sec'],
                                   fields['header.stamp.nanosec']))
        self.reference_stamp = Stamp(fields['reference_stamp.sec'],
                                     fields['reference_stamp.nanosec'])
        for name in self.SCALARS + self.ARRAYS:
            setattr(self, name, fields[name])


@dataclass
class CoefficientArrays:
    """DynamicCoefficients unpacked into numpy arrays (eq. 10, 11, 14) and the gains."""

    q: np.ndarray
    J0: np.ndarray
    Lambda0: np.ndarray
    B_tilde: np.ndarray
    C_tilde: np.ndarray
    g: np.ndarray
    Omega: np.ndarray
    Omega_tilde: np.ndarray
    gains: GainsInForce


@dataclass(frozen=True)
class ServoTask:
    """The task a servo follows, as the coefficients carry it (R0, SI; eq. 9, 22)."""

    revision: int
    mode: Mode
    position_d: np.ndarray       # (3,) m
    rotation_d: np.ndarray       # (3, 3)
    twist_d: np.ndarray          # (6,)
    twist_duration_s: float      # s (0: for ever)
    accel_d: np.ndarray          # (6,)
    wrench_d: np.ndarray         # (6,) F_d, N and N m
    phase_revision: int = 0      # the revision it continues (DynamicCoefficients)
    reference_ns: int = 0        # ns: x_d, twist_d are the reference then (0: not streamed)


#: The task's arrays a DynamicCoefficients carries, by shape (task_from_msg).
TASK_SHAPES = {'position_d': (3,), 'rotation_d': (3, 3), 'twist_d': (6,), 'accel_d': (6,),
               'wrench_d': (6,)}


def task_from_msg(msg) -> ServoTask:
    """Return the decoded task a DynamicCoefficients carries; ValueError names the field."""
    arrays = {}
    for field, shape in TASK_SHAPES.items():
        values = _finite(f'coefficients.{field}', getattr(msg, field))
        if values.size != int(np.prod(shape)):
            raise ValueError(f'coefficients.{field} has {values.size} values: expected '
                             f'{int(np.prod(shape))}')
        arrays[field] = values.reshape(shape)
    mode = int(msg.mode)
    if mode not in TASK_MODES:
        raise ValueError(f'coefficients.mode = {mode}: must be one of '
                         f'{[int(m) for m in TASK_MODES]}')
    duration = float(msg.twist_duration_s)
    if not (np.isfinite(duration) and duration >= 0.0):
        raise ValueError(f'coefficients.twist_duration_s = {duration}: must be finite, >= 0')
    return ServoTask(int(msg.task_revision), Mode(mode), twist_duration_s=duration,
                     phase_revision=int(msg.phase_revision),
                     reference_ns=stamp_to_ns(msg.reference_stamp), **arrays)


#: Message field -> the CoefficientBounds field that bounds it (the others: finite only).
BOUNDED_FIELDS = {'j0': 'J0', 'lambda0': 'Lambda0', 'b_tilde': 'B_tilde', 'c_tilde': 'C_tilde',
                  'g': 'g', 'omega': 'Omega', 'omega_tilde': 'Omega_tilde'}
_ENTRY_BOUNDS = {}      # (id(bounds), n) -> the flat bound of every entry, in message order


def _coefficient_shapes(n: int) -> dict:
    pairs = n * (n - 1) // 2
    return {'q': (n,), 'j0': (6, n), 'lambda0': (6, 6), 'b_tilde': (n, pairs),
            'c_tilde': (n, n), 'g': (n,), 'omega': (6, 6), 'omega_tilde': (6, 6),
            **{field: (3, 3) for field in MATRIX_GAINS}}


def coefficient_sizes(n: int) -> dict:
    """
    Return field -> the most values of each float64[] of a DynamicCoefficients, n joints.

    As coefficients_to_msg fills them (null_space_t and mass_matrix: n x n for a redundant
    arm, empty otherwise); cosmos_nodes.bounds bounds the message with them.
    """
    shapes = {**_coefficient_shapes(n), **TASK_SHAPES, 'm_effective': (3,),
              'null_space_t': (n, n), 'mass_matrix': (n, n)}
    return {field: int(np.prod(shape)) for field, shape in shapes.items()}


def _entry_bounds(bounds, n: int) -> np.ndarray:
    key = (id(bounds), n)
    if key not in _ENTRY_BOUNDS:
        per_field = bounds.field_bounds()
        parts = []
        for field, shape in _coefficient_shapes(n).items():
            name = BOUNDED_FIELDS.get(field)
            limit = np.inf if name is None else per_field[name]
            parts.append(np.broadcast_to(limit, shape).ravel())
        _ENTRY_BOUNDS[key] = (bounds, np.concatenate(parts))
    return _ENTRY_BOUNDS[key][1]


def coefficients_from_msg(msg: DynamicCoefficients, n_expected: int,
                          bounds=None) -> CoefficientArrays:
    """
    Unpack and check sizes, finiteness and (with ``bounds``) magnitudes; ValueError names it.

    ``bounds``: the receiver's cosmos_control.CoefficientBounds (its model's): an entry
    beyond them did not come from the model.
    """
    n = int(msg.n)
    if n != n_expected:
        raise ValueError(f'coefficients.n = {n}: expected {n_expected} joints')
    shapes = _coefficient_shapes(n)
    arrays = {}
    for field, shape in shapes.items():
        flat = np.asarray(getattr(msg, field), dtype=float)
        size = shape[0] * shape[1] if len(shape) == 2 else shape[0]
        if flat.size != size:
            raise ValueError(f'coefficients.{field} has {flat.size} values: expected {size}')
        arrays[field] = flat.reshape(shape)
    # One check for all (servo rate); the slow path names the offending field.
    scalars = np.array([getattr(msg, name) for name in SCALAR_GAINS], dtype=float)
    entries = np.concatenate([a.ravel() for a in arrays.values()])
    within = (bounds is None or (np.abs(entries) <= _entry_bounds(bounds, n)).all())
    if not (within and np.isfinite(entries).all() and np.isfinite(scalars).all()):
        for field, values in arrays.items():
            _finite(f'coefficients.{field}', values)
        for name, value in zip(SCALAR_GAINS, scalars):
            _finite(f'coefficients.{name}', value)
        problem = bounds.problem(**{BOUNDED_FIELDS[f]: arrays[f] for f in BOUNDED_FIELDS})
        raise ValueError(f'coefficients.{problem}')
    gains = GainsInForce(**{name: float(v) for name, v in zip(SCALAR_GAINS, scalars)},
                         **{name: arrays[f] for f, name in MATRIX_GAINS.items()})
    return CoefficientArrays(arrays['q'], arrays['j0'], arrays['lambda0'], arrays['b_tilde'],
                             arrays['c_tilde'], arrays['g'], arrays['omega'],
                             arrays['omega_tilde'], gains)
