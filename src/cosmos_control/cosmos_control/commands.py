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
from .task_specification import force_frame_from_normal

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
        if float(np.linalg.norm(vector)) > ZERO_WRENCH:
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


__all__ = ['BASE_FRAME', 'check_reachable', 'finite_vector', 'frame_names', 'frame_pose',
           'project_out', 'streamed_reference', 'to_base', 'wrench_selection', 'ZERO_WRENCH']
