"""
Rules of the task commander (cosmos_nodes.commander_node), COSMOS's user-level program.

The commander turns standard ROS messages (a target pose, a desired contact wrench, a path)
into task specifications (eq. 1-4, 9, 22) with moving references. What it checks before
anything moves is stated here, without ROS:

- ``frame_pose``: a message's frame is base_link (R0) or a frame of the robot's model; the
  latter is converted with the model's forward kinematics at the current configuration
  (tf2 is not available from the wheels), so "5 cm below the tool" means below where the
  tool is when the message arrives.
- ``finite_vector``, ``to_base``: every value finite; poses and wrenches into R0.
- ``check_wrench_limits``: a desired wrench within max_force_n and max_moment_nm, component
  by component and in magnitude, before any frame is computed from it (``safe_norm``: a
  norm that does not overflow for finite values near the float range).
- ``path_rotations``: a path's positions finite and its quaternions of unit norm, all poses
  at once (numpy; a Path of thousands of poses in milliseconds), before anything is planned.
- ``wrench_selection``: the selection derived from a desired wrench (section 2): force
  control along the force's direction (z_f along it, sigma_f = (1, 1, 0)), free motion
  across it; moment control about the moment's axis likewise; none where it is zero.
- ``check_reachable``: every pose of a motion within the joint limits
  (kinematics.inverse_kinematics from the previous pose's solution).

Frames: R0 is base_link (z up). Units: m, rad, N, N m. Not in the paper: the paper's user
gives the specification itself (docs/commander.md).
"""

from typing import Callable, List, Sequence, Tuple

import numpy as np

from .kinematics import (IK_ORIENTATION_TOLERANCE, IK_POSITION_TOLERANCE,
                         inverse_kinematics)
from .operational_space import OperationalSpaceModel
from .task_specification import force_frame_from_normal, QUATERNION_NORM_TOLERANCE

#: The frame R0 of every specification.
BASE_FRAME = 'base_link'
#: |f| (N) or |m| (N m) below which a wrench has no force (moment) direction.
ZERO_WRENCH = 1e-9

Pose = Tuple[np.ndarray, np.ndarray]


def finite_vector(field: str, values, size: int) -> np.ndarray:
    """Return ``values`` as a float (size,) array; ValueError names the field and value."""
    array = np.asarray(values, dtype=float)
    if array.shape != (size,):
        raise ValueError(f'{field} = {np.asarray(values).tolist()}: expected {size} numbers')
    if not np.isfinite(array).all():
        raise ValueError(f'{field} = {array.tolist()}: every value must be finite')
    return array


def safe_norm(vector) -> float:
    """Return the Euclidean norm of a finite vector without overflow (scaled by max |v_i|)."""
    v = np.asarray(vector, dtype=float)
    scale = float(np.max(np.abs(v))) if v.size else 0.0
    if scale == 0.0 or not np.isfinite(scale):
        return scale
    return scale * float(np.linalg.norm(v / scale))


def check_wrench_limits(force, moment, max_force_n: float, max_moment_nm: float,
                        field: str = 'wrench') -> None:
    """
    Refuse a desired wrench beyond the limits (ValueError naming the field, value, limit).

    ``force``, ``moment``: (3,) finite, N and N m, in the message's frame: each component
    against its limit (naming it, e.g. ``wrench.force.z``), then the magnitude (which no
    frame changes). Called before any frame or selection is computed from the wrench.
    """
    for name, vector, limit, limit_name, unit in (
            ('force', force, max_force_n, 'max_force_n', 'N'),
            ('torque', moment, max_moment_nm, 'max_moment_nm', 'N m')):
        for axis, value in zip('xyz', np.asarray(vector, dtype=float)):
            if abs(value) > limit:
                raise ValueError(f'{field}.{name}.{axis} = {value:g} {unit} exceeds '
                                 f'{limit_name} {limit:g} {unit}')
        magnitude = safe_norm(vector)
        if magnitude > limit:
            raise ValueError(f'{field}.{name}: magnitude {magnitude:.6g} {unit} exceeds '
                             f'{limit_name} {limit:g} {unit}')


def path_rotations(positions, quaternions, field: str = 'path') -> np.ndarray:
    """
    Check a path's poses at once; return their rotations (N, 3, 3) (R_frame <- pose).

    ``positions`` (N, 3) m, ``quaternions`` (N, 4) in ROS order (x, y, z, w), both in the
    path's frame. ValueError names the first pose whose position is not finite or whose
    quaternion is not finite or not of unit norm within QUATERNION_NORM_TOLERANCE (the
    rule of task_specification.rotation_from_quaternion, vectorised).
    """
    p = np.asarray(positions, dtype=float).reshape(-1, 3)
    quat = np.asarray(quaternions, dtype=float).reshape(-1, 4)
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f'{field}.poses[{i}].pose.position = {p[i].tolist()}: every value '
                         'must be finite')
    bad = ~np.isfinite(quat).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f'{field}.poses[{i}].pose.orientation: quaternion must be finite, '
                         f'got {quat[i].tolist()!r}')
    scale = np.max(np.abs(quat), axis=1)
    norm = scale * np.linalg.norm(quat / np.where(scale > 0.0, scale, 1.0)[:, None], axis=1)
    bad = np.abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f'{field}.poses[{i}].pose.orientation: quaternion norm {norm[i]:.6g} '
                         f'differs from 1 by more than the limit {QUATERNION_NORM_TOLERANCE:g}'
                         f' (got {quat[i].tolist()!r})')
    x, y, z, w = (quat / norm[:, None]).T
    return np.stack([
        np.stack([1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)], -1),
        np.stack([2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)], -1),
        np.stack([2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)], -1),
    ], axis=1)


def frame_names(model: OperationalSpaceModel) -> List[str]:
    """Return the frames a message may be given in: base_link and the model's frames."""
    names = [frame.name for frame in model.model.frames if frame.name != 'universe']
    return [BASE_FRAME] + [name for name in names if name != BASE_FRAME]


def frame_pose(model: OperationalSpaceModel, q: np.ndarray, frame: str, field: str) -> Pose:
    """
    Return (p (3,) m, R (3, 3)) of ``frame`` in R0 at the configuration q (rad).

    ``frame``: base_link or a frame of the model. ValueError names ``field`` (e.g.
    'path.header.frame_id'), the value and the frames it may be.
    """
    if frame == BASE_FRAME:
        return np.zeros(3), np.eye(3)
    known = frame_names(model)
    if frame not in known:
        shown = ', '.join(known[:12]) + (', ...' if len(known) > 12 else '')
        raise ValueError(f"{field} = '{frame}': not base_link nor a frame of the robot's "
                         f'model ({shown})')
    return model.frame_poses(q, [frame])[0]


def to_base(pose_of_frame: Pose, position: np.ndarray, rotation: np.ndarray) -> Pose:
    """Return a pose given in a frame F as a pose in R0: (p_F + R_F p, R_F R)."""
    p_F, R_F = pose_of_frame
    return p_F + R_F @ position, R_F @ rotation


def wrench_selection(force: np.ndarray, moment: np.ndarray, x_hint=None):
    """
    Return (R_f, sigma_f, R_r, sigma_r) derived from a desired wrench in R0 (eq. 1-4).

    Force control along the force (z_f along it, sigma_f = (1, 1, 0)) and free motion in
    the plane normal to it; a zero force: free motion along every axis (R_f = R0). The same
    for the moment. ``x_hint``: x_f of the frame in force, so that a new frame for the
    same direction is the same frame (force_frame_from_normal).
    """
    frames = []
    for vector in (force, moment):
        if safe_norm(vector) > ZERO_WRENCH:
            frames += [force_frame_from_normal(vector, x_hint=x_hint), np.array([1, 1, 0])]
        else:
            frames += [np.eye(3), np.array([1, 1, 1])]
    return tuple(frames)


def check_reachable(model: OperationalSpaceModel, q: np.ndarray, poses: Sequence[Pose],
                    field_of: Callable[[int], str]) -> np.ndarray:
    """
    Refuse a motion with a pose out of reach within the joint limits; return the last q.

    Each pose (R0) is solved from the previous pose's solution (q, rad, for the first), so
    a sequence of nearby poses costs a few iterations each. ValueError names
    ``field_of(i)`` of the first pose out of reach, its residuals and the tolerances.
    """
    for i, (position, rotation) in enumerate(poses):
        result = inverse_kinematics(model, q, position, rotation)
        if not result.converged:
            raise ValueError(
                f'{field_of(i)}: the pose at {np.round(position, 4).tolist()} m is out of '
                f'reach within the joint limits (best residual {result.position_error:.4g} m, '
                f'{result.orientation_error:.4g} rad; limits {IK_POSITION_TOLERANCE:g} m, '
                f'{IK_ORIENTATION_TOLERANCE:g} rad)')
        q = result.q
    return q


def project_out(points: np.ndarray, direction: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """
    Return ``points`` (N, 3) moved along the unit ``direction`` into the plane through origin.

    Along a force direction the force loop decides where the tip is (eq. 17: Omega removes
    the motion part there), so a path followed with a force keeps only its motion in the
    plane normal to the force: p - u (u . (p - origin)).
    """
    points = np.asarray(points, dtype=float)
    return points - np.outer((points - origin) @ direction, direction)


def streamed_reference(position: np.ndarray, twist: np.ndarray, accel: np.ndarray,
                       direction=None, along: float = 0.0, approach_speed: float = 0.0):
    """
    Return (x_d (3,), xdot_d (6,), xddot_d (6,)) of one streamed segment (eq. 9 inputs, R0).

    ``position``, ``twist``, ``accel``: the interpolant's sample. With a force ``direction``
    (unit, R0) the motion along it is the approach alone: the reference is moved ``along``
    metres along it and, while approaching, moves on at ``approach_speed`` (m/s) towards
    the surface (eq. 18's approach; after contact Omega removes that part).
    """
    twist, accel = np.array(twist, dtype=float), np.array(accel, dtype=float)
    position = np.array(position, dtype=float)
    if direction is not None:
        u = np.asarray(direction, dtype=float)
        position = position + along * u
        twist[:3] += (approach_speed - twist[:3] @ u) * u
        accel[:3] -= (accel[:3] @ u) * u
    return position, twist, accel


__all__ = ['BASE_FRAME', 'check_reachable', 'check_wrench_limits', 'finite_vector',
           'frame_names', 'frame_pose', 'path_rotations', 'project_out', 'safe_norm',
           'streamed_reference', 'to_base', 'wrench_selection', 'ZERO_WRENCH']
