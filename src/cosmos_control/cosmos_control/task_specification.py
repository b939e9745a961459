"""
Generalized position and force specification matrices (Khatib & Burdick, section 2).

Frames and convention
---------------------
R0 is the base frame (URDF ``base_link``: the mounting surface, z up). Every matrix this
module returns is expressed in R0.

The user gives the ORIENTATION of the force frame R_f in R0: the 3x3 rotation matrix
``R_f`` whose columns are x_f, y_f, z_f written in R0 coordinates, or the equivalent unit
quaternion in ROS order (x, y, z, w). The same holds for the moment frame R_r.

The paper's S_f maps R0 coordinates into R_f coordinates, so ``S_f = R_f.T``, and

    Omega       = blockdiag(S_f^T Sigma_f S_f,     S_r^T Sigma_r S_r)        (eq. 3)
                = blockdiag(R_f Sigma_f R_f^T,     R_r Sigma_r R_r^T)
    Omega_tilde = blockdiag(S_f^T Sigma_bar_f S_f, S_r^T Sigma_bar_r S_r)    (eq. 4)

with Sigma = diag(sigma_x, sigma_y, sigma_z) (eq. 1; sigma_i = 1: free motion along axis i
of the task frame, 0: force or moment control about it) and Sigma_bar = I - Sigma (eq. 2).
Omega selects the motion directions of the 6-vector [v; omega] (linear velocity of the
operational point, angular velocity, both in R0); Omega_tilde the force/moment directions.

Time- or configuration-varying specifications (section 2, last paragraph) are new
``TaskSpecification`` objects built each cycle, e.g. with ``force_frame_from_normal`` for
a force normal to a curved surface at the current contact point.
"""

import dataclasses
from typing import Optional, Sequence, Union

import numpy as np

#: Largest accepted | |q| - 1 | of a quaternion before it is refused (not just normalised).
QUATERNION_NORM_TOLERANCE = 1e-3
#: Largest accepted Frobenius norm of R^T R - I for a rotation matrix.
ROTATION_ORTHONORMALITY_TOLERANCE = 1e-6
#: Smallest accepted norm of a direction vector (force_frame_from_normal).
MIN_DIRECTION_NORM = 1e-9

ArrayLike = Union[np.ndarray, Sequence[float]]


def _flags_array(flags: ArrayLike, field: str) -> np.ndarray:
    """Validate three binary selection flags and return them as a float (3,) array."""
    try:
        values = np.asarray(flags, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{field}: expected 3 binary flags (0 or 1), got {flags!r}') from None
    if values.shape != (3,):
        raise ValueError(
            f'{field}: expected 3 binary flags (0 or 1), got {flags!r} with shape {values.shape}')
    if not np.all(np.isfinite(values)):
        raise ValueError(f'{field}: flags must be finite 0 or 1, got {flags!r}')
    bad = [float(v) for v in values if v not in (0.0, 1.0)]
    if bad:
        raise ValueError(
            f'{field}: flags must be exactly 0 or 1, got {flags!r} (offending value {bad[0]!r})')
    return values


def sigma_from_flags(flags: ArrayLike, field: str = 'sigma_f') -> np.ndarray:
    """
    Return the position (or rotation) specification matrix Sigma of eq. 1.

    Sigma = diag(sigma_x, sigma_y, sigma_z) in the task frame (R_f or R_r), dimensionless.

    :param flags: three numbers, each exactly 0 (force/moment control along that task axis)
        or 1 (free motion along it). Booleans are accepted.
    :param field: name of the input, used in error messages.
    :raises ValueError: naming ``field`` and the value, for a wrong length, a non-finite or
        a non-binary entry.
    """
    return np.diag(_flags_array(flags, field))


def validate_rotation(R: ArrayLike, field: str = 'rotation') -> np.ndarray:
    """
    Check a rotation matrix and return it as a float (3, 3) array.

    The matrix is the orientation of a frame in R0 (columns: its axes in R0). It is
    accepted when finite, ||R^T R - I||_F <= ROTATION_ORTHONORMALITY_TOLERANCE and
    det(R) > 0. The returned matrix is the nearest exact rotation (polar projection
    U V^T of the SVD), so selection matrices built from it satisfy Omega + Omega_tilde = I
    to machine precision.

    :raises ValueError: naming ``field``, the offending value and the limit.
    """
    try:
        R_arr = np.array(R, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{field}: expected a 3x3 rotation matrix, got {R!r}') from None
    if R_arr.shape != (3, 3):
        raise ValueError(f'{field}: expected a 3x3 rotation matrix, got shape {R_arr.shape}')
    if not np.all(np.isfinite(R_arr)):
        raise ValueError(f'{field}: rotation matrix must be finite, got {R_arr.tolist()!r}')
    error = float(np.linalg.norm(R_arr.T @ R_arr - np.eye(3)))
    if error > ROTATION_ORTHONORMALITY_TOLERANCE:
        raise ValueError(
            f'{field}: not orthonormal, ||R^T R - I|| = {error:.3g} exceeds the limit '
            f'{ROTATION_ORTHONORMALITY_TOLERANCE:g} (R = {R_arr.tolist()!r})')
    det = float(np.linalg.det(R_arr))
    if det <= 0.0:
        raise ValueError(
            f'{field}: det(R) = {det:.6g} must be > 0 (a reflection is not a rotation; '
            f'limit 0)')
    U, _, Vt = np.linalg.svd(R_arr)
    return U @ Vt


def rotation_from_quaternion(q_xyzw: ArrayLike, field: str = 'quaternion') -> np.ndarray:
    """
    Return the rotation matrix (3, 3) of a unit quaternion given in ROS order (x, y, z, w).

    The quaternion is the orientation of a frame in R0; the matrix columns are that frame's
    axes in R0. A quaternion whose norm differs from 1 by at most
    QUATERNION_NORM_TOLERANCE is normalised; a larger deviation is refused (it signals a
    bug upstream, not rounding).

    :raises ValueError: naming ``field``, the norm and the limit, or the non-finite value.
    """
    try:
        quat = np.array(q_xyzw, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{field}: expected a quaternion (x, y, z, w), got {q_xyzw!r}') from None
    if quat.shape != (4,):
        raise ValueError(
            f'{field}: expected a quaternion (x, y, z, w) of 4 numbers, got shape {quat.shape}')
    if not np.all(np.isfinite(quat)):
        raise ValueError(f'{field}: quaternion must be finite, got {quat.tolist()!r}')
    norm = float(np.linalg.norm(quat))
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        raise ValueError(
            f'{field}: quaternion norm {norm:.6g} differs from 1 by more than the limit '
            f'{QUATERNION_NORM_TOLERANCE:g} (got {quat.tolist()!r})')
    x, y, z, w = quat / norm
    return np.array([
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)],
        [2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)],
        [2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)],
    ])


def rotation_from_input(value: ArrayLike, field: str) -> np.ndarray:
    """Accept a 3x3 rotation matrix or an (x, y, z, w) quaternion; return a checked matrix."""
    try:
        shape = np.shape(value)
    except ValueError:  # ragged nested sequence: let validate_rotation word the error
        shape = None
    if shape == (4,):
        return rotation_from_quaternion(value, field)
    return validate_rotation(value, field)


def force_frame_from_normal(n: ArrayLike, field: str = 'normal',
                            x_hint: Optional[ArrayLike] = None) -> np.ndarray:
    """
    Build the orientation R_f (3, 3, in R0) of a force frame whose z_f lies along ``n``.

    Used for configuration-varying specifications (section 2): e.g. ``n`` is the surface
    normal at the current contact point (R0, any length > MIN_DIRECTION_NORM; it is
    normalised). x_f is the part of ``x_hint`` (default x0) orthogonal to n, so consecutive
    frames built with the previous x_f as hint turn continuously; if ``x_hint`` is
    (nearly) parallel to n, y0 (or z0) is used instead. y_f = z_f x x_f.

    :raises ValueError: naming ``field`` for a non-finite, wrong-shape or zero vector.
    """
    try:
        z = np.array(n, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{field}: expected a 3-vector, got {n!r}') from None
    if z.shape != (3,) or not np.all(np.isfinite(z)):
        raise ValueError(f'{field}: expected a finite 3-vector, got {n!r}')
    # scaled by max |z_i| first: the norm of a finite vector near the float range would
    # overflow to inf (and z / inf = 0, no direction)
    scale = float(np.max(np.abs(z)))
    norm = scale * float(np.linalg.norm(z / scale)) if scale > 0.0 else 0.0
    if norm < MIN_DIRECTION_NORM:
        raise ValueError(
            f'{field}: direction norm {norm:.3g} is below the limit {MIN_DIRECTION_NORM:g}')
    z = (z / scale) / (norm / scale)
    candidates = [np.array([1.0, 0.0, 0.0]) if x_hint is None else np.asarray(x_hint, float),
                  np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])]
    for hint in candidates:
        x = hint - np.dot(hint, z) * z
        if np.all(np.isfinite(x)) and np.linalg.norm(x) > 1e-6:
            break
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack((x, y, z))


def selection_block(R: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """Return S^T diag(sigma) S = R diag(sigma) R^T (3, 3, in R0), the blocks of eq. 3/4."""
    block = (R * sigma) @ R.T
    return 0.5 * (block + block.T)


@dataclasses.dataclass(frozen=True, eq=False)
class TaskSpecification:
    """
    A validated COSMOS task specification (eq. 1-4) with Omega and Omega_tilde in R0.

    Attributes (all read-only numpy arrays after construction):

    - ``R_f`` (3, 3): orientation of the force frame in R0 (columns x_f, y_f, z_f).
    - ``sigma_f`` (3,): eq. 1 flags along x_f, y_f, z_f (1 = free motion, 0 = force).
    - ``R_r`` (3, 3): orientation of the moment frame in R0.
    - ``sigma_r`` (3,): flags about x_r, y_r, z_r (1 = free rotation, 0 = moment).

    The constructor also accepts (x, y, z, w) quaternions for ``R_f``/``R_r`` and raises
    ValueError naming the field for any invalid input. Defaults: free motion (Omega = I).
    """

    R_f: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))
    sigma_f: np.ndarray = dataclasses.field(default_factory=lambda: np.ones(3))
    R_r: np.ndarray = dataclasses.field(default_factory=lambda: np.eye(3))
    sigma_r: np.ndarray = dataclasses.field(default_factory=lambda: np.ones(3))
    _Omega: np.ndarray = dataclasses.field(init=False, repr=False)
    _Omega_tilde: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Validate the inputs, freeze them and build Omega, Omega_tilde (eq. 3, 4)."""
        R_f = rotation_from_input(self.R_f, 'R_f')
        R_r = rotation_from_input(self.R_r, 'R_r')
        sigma_f = _flags_array(self.sigma_f, 'sigma_f')
        sigma_r = _flags_array(self.sigma_r, 'sigma_r')
        Omega = np.zeros((6, 6))
        Omega_tilde = np.zeros((6, 6))
        Omega[:3, :3] = selection_block(R_f, sigma_f)
        Omega[3:, 3:] = selection_block(R_r, sigma_r)
        Omega_tilde[:3, :3] = selection_block(R_f, 1.0 - sigma_f)
        Omega_tilde[3:, 3:] = selection_block(R_r, 1.0 - sigma_r)
        for name, value in (('R_f', R_f), ('sigma_f', sigma_f), ('R_r', R_r),
                            ('sigma_r', sigma_r), ('_Omega', Omega),
                            ('_Omega_tilde', Omega_tilde)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def from_flags(cls, R_f: Optional[ArrayLike] = None, sigma_f: ArrayLike = (1, 1, 1),
                   R_r: Optional[ArrayLike] = None,
                   sigma_r: ArrayLike = (1, 1, 1)) -> 'TaskSpecification':
        """
        Build a specification from frames (matrices or xyzw quaternions) and flags.

        ``None`` for a frame means R0 itself (the paper: "R_f is assumed to be identical
        to R0" for unconstrained motion).
        """
        return cls(R_f=np.eye(3) if R_f is None else R_f, sigma_f=sigma_f,
                   R_r=np.eye(3) if R_r is None else R_r, sigma_r=sigma_r)

    @classmethod
    def free_motion(cls) -> 'TaskSpecification':
        """Return the free-motion specification: Omega = I, Omega_tilde = 0."""
        return cls()

    def with_force_frame(self, R_f: ArrayLike) -> 'TaskSpecification':
        """Return a copy with a new force frame (time/configuration-varying tasks)."""
        return dataclasses.replace(self, R_f=R_f)

    @property
    def Sigma_f(self) -> np.ndarray:
        """Return the position specification matrix Sigma_f of eq. 1 (3, 3, in R_f)."""
        return np.diag(self.sigma_f)

    @property
    def Sigma_r(self) -> np.ndarray:
        """Return the rotation specification matrix Sigma_r: 3x3, in R_r."""
        return np.diag(self.sigma_r)

    @property
    def S_f(self) -> np.ndarray:
        """Return the paper's S_f, mapping R0 coordinates into R_f coordinates (= R_f^T)."""
        return self.R_f.T

    @property
    def S_r(self) -> np.ndarray:
        """Return the paper's S_r, mapping R0 coordinates into R_r coordinates (= R_r^T)."""
        return self.R_r.T

    @property
    def Omega(self) -> np.ndarray:
        """Return the generalized motion specification matrix Omega of eq. 3 (6, 6, R0)."""
        return self._Omega

    @property
    def Omega_tilde(self) -> np.ndarray:
        """Return the generalized force specification matrix Omega_tilde, eq. 4 (6, 6, R0)."""
        return self._Omega_tilde
