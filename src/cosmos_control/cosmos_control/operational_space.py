"""
End-effector dynamic model in operational space (Khatib & Burdick, sections 3 and 4).

Frames and units
----------------
- R0: the model's world frame, URDF ``base_link`` (mounting surface, z up).
- The operational point is the origin of a URDF frame, named by the robot description
  (cosmos_description's ``contact_frame``: ``finger_contact`` on the PUMA).
- Twists and the basic Jacobian J0 (eq. 12) are [v; omega]: v the linear velocity of the
  operational point in R0 (m/s), omega the angular velocity in R0 (rad/s); this is
  Pinocchio's ``LOCAL_WORLD_ALIGNED`` convention. Accelerations [a; alpha] are the
  classical (not spatial) accelerations of that point, in R0.
- Lambda0 (6 x 6): kg in the translation block, kg m in the coupling blocks, kg m^2 in
  the rotation block. B_tilde, C_tilde: N m s^2 (joint torque per rad^2/s^2). g: N m.

What the coefficients are
-------------------------
Eq. 14 drives the arm with

    Gamma = J0^T Lambda0 F* + b_tilde(q, qd) + g(q)

where b_tilde is the joint-space image of the END-EFFECTOR Coriolis/centrifugal vector
mu (eq. 10, 11): b_tilde = J0^T mu = b(q, qd) - J0^T Lambda0 Jdot0 qd, b being the joint
Coriolis/centrifugal torques (Pinocchio ``nonLinearEffects - gravity``). With the joint
equation M qdd + b + g = Gamma this gives xddot = J0 qdd + Jdot0 qd = F* exactly. b_tilde
is NOT b: the difference J0^T Lambda0 Jdot0 qd is what makes xddot = F* rather than
J0 qdd = F*.

b_tilde is a quadratic form in qd, so eq. 11 holds with
``b_tilde = B_tilde [qd qd] + C_tilde [qd^2]``; [qd qd] = (qd1 qd2, qd1 qd3, ..., qd1 qdn,
qd2 qd3, ..., qd_{n-1} qd_n) and [qd^2] = (qd1^2, ..., qdn^2). The columns follow from
polarisation: C_tilde[:, i] = b_tilde(e_i), B_tilde[:, (i, j)] = b_tilde(e_i + e_j) -
C_tilde[:, i] - C_tilde[:, j]. ``method='probe'`` evaluates exactly that (b from RNEA at
zero acceleration, Jdot0 v from second-order kinematics at zero acceleration: the
classical acceleration of the point); the default ``method='bilinear'`` gets the same
numbers from the n linear maps C(q, e_i) (Coriolis matrix) and Jdot0(q, e_i), about
twice as fast. The tests check both against each other and against finite differences.

Singularities
-------------
Lambda0_inv = J0 M^-1 J0^T is symmetric positive semi-definite; at a singular
configuration (PUMA: wrist q5 = 0, elbow stretched, wrist centre in the plane of the
joint-1 axis normal to the shoulder offset) it loses rank and its inverse does not exist.
We eigendecompose it, Lambda0_inv = V diag(l) V^T, and use

    Lambda0 = V diag(1 / max(l_i, sigma_min)) V^T.

Away from singularities (all l_i >= sigma_min) this IS the exact inverse; everywhere it
is continuous in q, symmetric positive definite and bounded: its largest eigenvalue is at
most 1 / sigma_min. Default sigma_min = 1e-3 (units 1/kg, 1/(kg m), 1/(kg m^2) mixed, as
in Lambda0_inv itself), so no effective mass or inertia exceeds 1000 kg (kg m^2). On the
PUMA 560 with the finger, the smallest eigenvalue stays above 7e-3 when |q5| >= 0.4 rad,
q3 is at least 0.4 rad from the elbow singularity and the wrist centre is at least
0.15 m out of the singular shoulder plane, so the clamp only acts near singularities.
Near and at a singularity the decoupling xddot = F* no longer holds along the clamped
directions (it cannot), but torques stay finite: along an eigenvector with l -> 0,
J0^T u -> 0 as sqrt(l).
"""

import dataclasses
import functools
import math
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

from cosmos_control.payload import tool_problem
import numpy as np
import pinocchio as pin

#: Default eigenvalue floor of Lambda0_inv; Lambda0's eigenvalues stay <= 1 / sigma_min.
DEFAULT_SIGMA_MIN = 1e-3

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def load_model(urdf_path: Union[str, Path], locked_joints: Sequence[str] = (),
               reference_configuration: Optional[np.ndarray] = None,
               armature: Optional[Sequence[float]] = None) -> pin.Model:
    """
    Build a Pinocchio model from a URDF, locking the named joints.

    :param urdf_path: path of the URDF file (fixed base; its root link is R0).
    :param locked_joints: joint names to remove (pin.buildReducedModel); they are frozen at
        ``reference_configuration`` (default: pin.neutral, i.e. 0 for revolute/prismatic).
    :param armature: (nv,) kg m^2 (or kg), the reflected rotor inertia of each remaining
        joint (``model.armature``: added to the diagonal of M(q) by crba, aba and
        computeMinverse, hence to Lambda0 of eq. 7); None: none (the bare linkage).
    :raises ValueError: if a locked joint does not exist (naming it), or for an armature of
        the wrong length, not finite or negative.
    """
    full = pin.buildModelFromUrdf(str(urdf_path))
    ids = []
    for name in locked_joints:
        if not full.existJointName(name):
            raise ValueError(f'locked_joints: no joint named {name!r} in {urdf_path}')
        ids.append(full.getJointId(name))
    model = full
    if ids:
        q_ref = pin.neutral(full) if reference_configuration is None else np.asarray(
            reference_configuration, dtype=float)
        model = pin.buildReducedModel(full, ids, q_ref)
    if armature is not None:
        values = np.asarray(armature, dtype=float)
        if values.shape != (model.nv,) or not np.isfinite(values).all() or (values < 0).any():
            raise ValueError(f'armature = {values.tolist()}: expected {model.nv} finite values '
                             '>= 0 (kg m^2, one per joint of the model)')
        model.armature = values.copy()
    return model


def attach_payload(model: pin.Model, frame: str, mass: float, cog: Sequence[float],
                   inertia: Optional[np.ndarray] = None) -> pin.Model:
    """
    Return a copy of ``model`` carrying a rigid payload (a tool) fixed to ``frame``.

    Not in the paper: the end-effector load of the controller's model (what franka_ros2
    users set as the load's mass and centre of mass). The payload becomes part of the body
    of the joint that carries ``frame`` (Pinocchio ``appendBodyToJoint``: that joint's
    inertia is the sum of both), so g(q), M(q), Lambda0 (eq. 7, 10), b and the coefficient
    bounds (CoefficientBounds.of) all include it. Kinematics and the frames are unchanged.

    :param frame: the frame the payload is fixed to (the contact frame ``finger_contact``).
    :param mass: kg (0 <= mass <= cosmos_control.payload.TOOL_MASS_MAX_KG); 0 returns
        ``model`` itself, unchanged (``frame`` is then not looked up).
    :param cog: (3,) m, the payload's centre of gravity in ``frame`` (within
        cosmos_control.payload.TOOL_COG_MAX_M of its origin).
    :param inertia: (3, 3) kg m^2 about the centre of gravity, ``frame`` axes; None: a
        point mass (zero).
    :raises ValueError: naming the field, the value and the limit; a frame not in the
        model, or one fixed to the world (nothing would carry the payload).
    """
    problem = tool_problem(mass, cog)
    if problem is not None:
        raise ValueError(problem)
    I_c = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    if (I_c.shape != (3, 3) or not np.isfinite(I_c).all() or not np.allclose(I_c, I_c.T)
            or np.linalg.eigvalsh(I_c).min() < -1e-12):
        raise ValueError(f'inertia = {np.asarray(inertia).tolist()}: must be a symmetric '
                         'positive semi-definite (3, 3) matrix (kg m^2)')
    if float(mass) == 0.0:
        return model
    if not model.existFrame(frame):
        raise ValueError(f'frame = {frame!r}: not a frame of the model')
    placed = model.frames[model.getFrameId(frame)]
    if placed.parentJoint == 0:
        raise ValueError(f'frame = {frame!r}: fixed to the world, no joint carries it')
    out = pin.Model(model)
    body = pin.Inertia(float(mass), np.asarray(cog, dtype=float), I_c)
    out.appendBodyToJoint(placed.parentJoint, body, placed.placement)
    return out


@functools.lru_cache(maxsize=None)
def _pair_indices(n: int) -> Tuple[np.ndarray, np.ndarray]:
    """Return index arrays (i, j), i < j, in the order of eq. 11's [qd qd]."""
    i, j = np.triu_indices(n, 1)  # row-major: (0,1), (0,2), ..., (0,n-1), (1,2), ...
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def qd_products(qd: np.ndarray) -> np.ndarray:
    """
    Return [qd qd] of eq. 11: (qd1 qd2, qd1 qd3, ..., qd1 qdn, qd2 qd3, ..., qd_{n-1} qdn).

    Length n(n-1)/2, units rad^2/s^2.
    """
    qd = np.asarray(qd, dtype=float)
    i, j = _pair_indices(qd.shape[0])
    return qd[i] * qd[j]


@dataclasses.dataclass(eq=False)
class Coefficients:
    """
    Configuration-dependent dynamic coefficients at one q (eq. 10-14).

    - ``q`` (nq,): rad, the configuration.
    - ``J0`` (6, n): basic Jacobian of eq. 12 at the operational point, [v; omega] in R0.
    - ``Lambda0`` (6, 6): operational-space kinetic energy matrix for J0 (eq. 14),
      singularity-clamped (module docstring).
    - ``Lambda0_inv`` (6, 6): J0 M^-1 J0^T, unclamped.
    - ``B_tilde`` (n, n(n-1)/2), ``C_tilde`` (n, n): eq. 11 (N m s^2).
    - ``g`` (n,): gravity joint torques (N m).
    - ``M``, ``M_inv`` (n, n): joint-space mass matrix and its inverse.
    - ``position`` (3,): operational point in R0 (m). ``rotation`` (3, 3): orientation of
      the operational frame in R0 (columns: its axes in R0).
    - ``singularity_measure``: smallest eigenvalue of Lambda0_inv (mixed units; 0 at a
      singularity, where rounding can make it a tiny negative number, ~-1e-13).
    - ``clamped``: True when it is below ``sigma_min`` (Lambda0 is then not the exact
      inverse).
    """

    q: np.ndarray
    J0: np.ndarray
    Lambda0: np.ndarray
    Lambda0_inv: np.ndarray
    B_tilde: np.ndarray
    C_tilde: np.ndarray
    g: np.ndarray
    M: np.ndarray
    M_inv: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    singularity_measure: float
    clamped: bool


class OperationalSpaceModel:
    """
    Compute the COSMOS high-level coefficients (Lambda0, B_tilde, C_tilde, g, J0) of an arm.

    The model is constant; the object owns its Pinocchio ``Data`` scratch, so one instance
    must not be used from two threads at once. The arm must be fixed-base and
    non-redundant for the operational-space interpretation (n = 6 here); other n work
    numerically (Lambda0 is then the redundant-arm kinetic energy matrix).
    """

    def __init__(self, model: pin.Model, frame: str,
                 sigma_min: float = DEFAULT_SIGMA_MIN, method: str = 'bilinear') -> None:
        """
        Prepare scratch data.

        :param model: Pinocchio model (e.g. ``load_model(robot.urdf_path,
            robot.load_cell_joints)`` with cosmos_description's ``load_robot()``), gravity
            in ``model.gravity`` (R0, m/s^2).
        :param frame: URDF frame whose origin is the operational point (the robot's
            ``contact_frame``).
        :param sigma_min: eigenvalue floor of Lambda0_inv (> 0); bound 1/sigma_min on
            Lambda0's eigenvalues.
        :param method: how B_tilde, C_tilde are extracted: 'bilinear' (default, Coriolis
            matrix and Jacobian time variation at the n unit velocities) or 'probe'
            (polarisation with n(n+1)/2 RNEA and second-order kinematics calls). Same
            result to rounding; 'probe' is kept as an independent cross-check.
        """
        if method not in ('bilinear', 'probe'):
            raise ValueError(f"method: expected 'bilinear' or 'probe', got {method!r}")
        self.method = method
        if not model.existFrame(frame):
            raise ValueError(f'frame: no frame named {frame!r} in model {model.name!r}')
        if not (np.isfinite(sigma_min) and sigma_min > 0.0):
            raise ValueError(f'sigma_min: must be finite and > 0, got {sigma_min!r}')
        self.model = model
        self.data = model.createData()
        self.frame = frame
        self.frame_id = model.getFrameId(frame)
        self._frame_ids = {frame: self.frame_id}     # frame_poses: name -> id
        self.sigma_min = float(sigma_min)
        self.n = model.nv
        # A zero-gravity copy: RNEA on it at zero acceleration is exactly b(q, v).
        self._model_no_gravity = model.copy()
        self._model_no_gravity.gravity = pin.Motion.Zero()
        self._data_no_gravity = self._model_no_gravity.createData()
        n = self.n
        self._zero = np.zeros(n)
        i, j = _pair_indices(n)
        eye = np.eye(n)
        # Probe velocities of the polarisation: e_0..e_{n-1}, then e_i + e_j (i < j).
        self._probes = ([eye[k].copy() for k in range(n)]
                        + [eye[a] + eye[b] for a, b in zip(i, j)])
        self._pair_i, self._pair_j = i, j
        self._lower = np.tril_indices(n, -1)
        # bilinear extraction: [qd^2 | qd qd] columns are flat[:, first] (+ flat[:, second])
        diagonal = np.arange(n)
        self._first_columns = np.concatenate((diagonal * n + diagonal, i * n + j))
        self._second_columns = j * n + i

    @property
    def Lambda0_bound(self) -> float:
        """Upper bound on Lambda0's eigenvalues, 1 / sigma_min."""
        return 1.0 / self.sigma_min

    def _check_q(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        # ndarray.all(): np.all() costs a Python-level wrapper (~4 us here, servo rate)
        if q.shape != (self.model.nq,) or not np.isfinite(q).all():
            raise ValueError(
                f'q: expected {self.model.nq} finite joint positions, got {np.asarray(q)!r}')
        return q

    def clamp_inverse(self, Lambda0_inv: np.ndarray) -> Tuple[np.ndarray, float, bool]:
        """
        Return (Lambda0, smallest eigenvalue, clamped) from Lambda0_inv (module docstring).

        Lambda0 = V diag(1 / max(l, sigma_min)) V^T; exact inverse when nothing is clamped.
        """
        sym = 0.5 * (Lambda0_inv + Lambda0_inv.T)
        eigenvalues, V = np.linalg.eigh(sym)
        smallest = float(eigenvalues[0])
        Lambda0 = (V / np.maximum(eigenvalues, self.sigma_min)) @ V.T
        Lambda0 = 0.5 * (Lambda0 + Lambda0.T)  # exact symmetry for consumers
        return Lambda0, smallest, smallest < self.sigma_min

    def compute(self, q: np.ndarray) -> Coefficients:
        """Compute all coefficients at configuration q (rad); about 0.1 ms for 6 joints."""
        q = self._check_q(q)
        model, data, fid = self.model, self.data, self.frame_id
        pin.computeAllTerms(model, data, q, self._zero)  # M, J (all joints), nle(v=0)=g
        M = data.M.copy()
        M[self._lower] = M.T[self._lower]  # CRBA's contract is the upper triangle only
        g = data.nle.copy()
        placement = pin.updateFramePlacement(model, data, fid)
        J0 = pin.getFrameJacobian(model, data, fid, _LWA)
        M_inv = np.linalg.inv(M)
        Lambda0_inv = J0 @ M_inv @ J0.T
        Lambda0, smallest, clamped = self.clamp_inverse(Lambda0_inv)

        b_quad, jdot_quad = (self._quadratic_forms_bilinear(q) if self.method == 'bilinear'
                             else self._quadratic_forms_probe(q))
        # eq. 11 columns: [C_tilde | B_tilde] = b-part - J0^T Lambda0 (Jdot0 v)-part
        b_tilde_columns = b_quad - J0.T @ (Lambda0 @ jdot_quad)
        C_tilde = b_tilde_columns[:, :self.n].copy()
        B_tilde = b_tilde_columns[:, self.n:].copy()
        return Coefficients(
            q=q.copy(), J0=J0, Lambda0=Lambda0, Lambda0_inv=Lambda0_inv, B_tilde=B_tilde,
            C_tilde=C_tilde, g=g, M=M, M_inv=M_inv, position=placement.translation.copy(),
            rotation=placement.rotation.copy(), singularity_measure=smallest,
            clamped=clamped)

    def coefficient_bounds(self) -> 'CoefficientBounds':
        """Return the bounds every coefficient of this model obeys at any q (CoefficientBounds)."""
        return CoefficientBounds.of(self.model, self.frame_id, self.Lambda0_bound)

    def _quadratic_forms_probe(self, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the [qd^2 | qd qd] coefficient columns of b(q, .) and Jdot0(q, .) (.).

        Polarisation with n(n+1)/2 probe velocities: b(v) by RNEA at zero acceleration on
        the zero-gravity model, Jdot0 v as the classical acceleration of the frame from
        second-order kinematics at zero acceleration. Column i (i < n) is the value at
        e_i; column n + k (pair (i, j)) is f(e_i + e_j) - f(e_i) - f(e_j).
        """
        m0, d0, zero, fid = self._model_no_gravity, self._data_no_gravity, self._zero, \
            self.frame_id
        rnea, fk = pin.rnea, pin.forwardKinematics
        classical = pin.getFrameClassicalAcceleration
        b_list, jdot_v_list = [], []
        for v in self._probes:  # lists, then one array: cheaper than column assignments
            b_list.append(rnea(m0, d0, q, v, zero))
            fk(m0, d0, q, v, zero)
            jdot_v_list.append(classical(m0, d0, fid, _LWA).vector)
        out = []
        for values in (np.array(b_list).T, np.array(jdot_v_list).T):
            squares = values[:, :self.n]
            pairs = values[:, self.n:] - squares[:, self._pair_i] - squares[:, self._pair_j]
            out.append(np.hstack((squares, pairs)))
        return out[0], out[1]

    def _quadratic_forms_bilinear(self, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return the same columns as ``_quadratic_forms_probe`` from n linear maps.

        b(v) = C(q, v) v with Pinocchio's Coriolis matrix C linear in v, and
        Jdot0(q, v) v with the frame Jacobian time variation linear in v, so with
        C_i = C(q, e_i), D_i = Jdot0(q, e_i): the qd_i^2 column is C_i[:, i] and the
        qd_i qd_j column (i < j) is C_i[:, j] + C_j[:, i] (the same for D). n calls of each
        instead of n(n+1)/2 probes: about twice as fast, equal to rounding.
        """
        m0, d0, fid = self._model_no_gravity, self._data_no_gravity, self.frame_id
        coriolis, jdot = [], []
        for e in self._probes[:self.n]:
            coriolis.append(pin.computeCoriolisMatrix(m0, d0, q, e).copy())
            pin.computeJointJacobiansTimeVariation(m0, d0, q, e)
            jdot.append(pin.getFrameJacobianTimeVariation(m0, d0, fid, _LWA))
        out = []
        for maps in (coriolis, jdot):
            # row r, column k * n + c of ``flat`` is maps[k][r, c]
            flat = np.hstack(maps)
            columns = flat[:, self._first_columns]
            columns[:, self.n:] += flat[:, self._second_columns]
            out.append(columns)
        return out[0], out[1]

    def contact_pose(self, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return (position (3,) m, rotation (3, 3)) of the operational frame in R0.

        Forward kinematics only (about 2 us): for servo-rate pose feedback between two
        ``compute`` calls.
        """
        q = self._check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return placement.translation.copy(), placement.rotation.copy()

    def frame_poses(self, q: np.ndarray, frames: Sequence[str]
                    ) -> List[Tuple[np.ndarray, np.ndarray]]:
        """
        Return [(position (3,) m, rotation (3, 3))] in R0 of each named frame, in order.

        One forward kinematics for all of them (sensor processing needs the sensor frame
        and the contact point at every tick). An unknown frame raises ValueError.
        """
        q = self._check_q(q)
        ids = []
        for name in frames:
            frame_id = self._frame_ids.get(name)
            if frame_id is None:
                if not self.model.existFrame(name):
                    raise ValueError(f'frames: no frame named {name!r} in model '
                                     f'{self.model.name!r}')
                frame_id = self._frame_ids[name] = self.model.getFrameId(name)
            ids.append(frame_id)
        pin.forwardKinematics(self.model, self.data, q)
        poses = []
        for frame_id in ids:
            placement = pin.updateFramePlacement(self.model, self.data, frame_id)
            poses.append((placement.translation.copy(), placement.rotation.copy()))
        return poses

    def coriolis_centrifugal(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Return the JOINT Coriolis/centrifugal torques b(q, qd) = nle - g (N m)."""
        q = self._check_q(q)
        return pin.rnea(self._model_no_gravity, self._data_no_gravity, q,
                        np.asarray(qd, dtype=float), self._zero).copy()

    def jdot_qd(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Return Jdot0 qd: the classical acceleration [a; alpha] (R0) at qdd = 0."""
        q = self._check_q(q)
        m0, d0 = self._model_no_gravity, self._data_no_gravity
        pin.forwardKinematics(m0, d0, q, np.asarray(qd, dtype=float), self._zero)
        return pin.getFrameClassicalAcceleration(m0, d0, self.frame_id, _LWA).vector.copy()

    def b_tilde_direct(self, q: np.ndarray, qd: np.ndarray,
                       coeffs: Optional[Coefficients] = None) -> np.ndarray:
        """
        Return b_tilde = b - J0^T Lambda0 Jdot0 qd (N m) without the eq. 11 expansion.

        ``coeffs`` (from ``compute(q)``) supplies J0 and Lambda0; computed if omitted.
        """
        if coeffs is None:
            coeffs = self.compute(q)
        return (self.coriolis_centrifugal(q, qd)
                - coeffs.J0.T @ (coeffs.Lambda0 @ self.jdot_qd(q, qd)))


@dataclasses.dataclass(frozen=True)
class CoefficientBounds:
    """
    Largest magnitude any entry of the coefficients of one arm can have, at any q.

    For the readers of coefficients sent over a network: an entry beyond its bound did not
    come from this model. Derived from the model, not sampled (revolute or prismatic joints
    in a chain; R = ``reach``, an upper bound on the distance between any joint origin and
    any point of the arm: the sum of the joint offsets plus the farthest of the operational
    frame and the centres of mass from their joints):

    - ``J0_linear`` = max(R, 1): a revolute column is z x (p - o), |p - o| <= R; a prismatic
      one is z. ``J0_angular`` = 1 (z or 0).
    - ``Lambda0``: the clamp's 1 / sigma_min bounds the eigenvalues, so every entry (eq. 12).
    - ``g`` = |g0| sum(m) max(R, 1): g_i = sum_l m_l g0 . dc_l/dq_i (eq. 10).
    - ``C_tilde``, ``B_tilde`` (eq. 11): with K = sum_l (m_l R^2 + lambda_max(I_l)) and, for
      velocities of 1-norm s, body accelerations of at most 4 s^2 R (linear) and s^2
      (angular): |b| <= 4 s^2 K, |Jdot0 v| <= s^2 sqrt(16 R^2 + 1); the J0^T Lambda0 Jdot0
      part adds sqrt(R^2 + 1) Lambda0 sqrt(16 R^2 + 1) s^2. C_tilde columns are the
      values at e_i (s = 1), B_tilde columns f(e_i + e_j) - f(e_i) - f(e_j) (s = 2 and
      twice s = 1: 6 times the single bound).
    - ``Omega`` = 1: Omega and Omega_tilde are orthogonal projections (eq. 3, 4).

    Units: m, kg, N m, N m s^2 as the coefficients (module docstring).
    """

    reach: float
    J0_linear: float
    J0_angular: float
    Lambda0: float
    g: float
    C_tilde: float
    B_tilde: float
    Omega: float = 1.0

    @classmethod
    def of(cls, model: pin.Model, frame_id: int, Lambda0_bound: float) -> 'CoefficientBounds':
        """Derive the bounds of ``model`` with operational frame ``frame_id`` (docstring)."""
        offsets = sum(float(np.linalg.norm(model.jointPlacements[k].translation))
                      for k in range(2, model.njoints))
        farthest = max([float(np.linalg.norm(model.frames[frame_id].placement.translation))]
                       + [float(np.linalg.norm(model.inertias[k].lever))
                          for k in range(1, model.njoints)])
        R = offsets + farthest
        masses = sum(float(model.inertias[k].mass) for k in range(1, model.njoints))
        K = sum(float(model.inertias[k].mass) * R * R
                + float(np.linalg.eigvalsh(model.inertias[k].inertia).max())
                for k in range(1, model.njoints))
        arm = max(R, 1.0)
        jdot = math.sqrt(16.0 * R * R + 1.0)
        single = 4.0 * K + math.sqrt(R * R + 1.0) * Lambda0_bound * jdot
        return cls(reach=R, J0_linear=arm, J0_angular=1.0, Lambda0=float(Lambda0_bound),
                   g=float(np.linalg.norm(model.gravity.linear)) * masses * arm,
                   C_tilde=single, B_tilde=6.0 * single)

    def field_bounds(self) -> Dict[str, np.ndarray]:
        """Return field -> bound of each entry, for J0 (6, n) and the other coefficients."""
        return {'J0': np.array([[self.J0_linear]] * 3 + [[self.J0_angular]] * 3),
                'Lambda0': np.array(self.Lambda0), 'B_tilde': np.array(self.B_tilde),
                'C_tilde': np.array(self.C_tilde), 'g': np.array(self.g),
                'Omega': np.array(self.Omega * (1.0 + 1e-9)),
                'Omega_tilde': np.array(self.Omega * (1.0 + 1e-9))}

    def problem(self, **arrays: np.ndarray) -> Optional[str]:
        """
        Return the first entry beyond its bound, named (field, index, value, limit), or None.

        ``arrays``: any of J0, Lambda0, B_tilde, C_tilde, g, Omega, Omega_tilde (numpy).
        """
        bounds = self.field_bounds()
        for name, values in arrays.items():
            values = np.asarray(values, dtype=float)
            limit = np.broadcast_to(bounds[name], values.shape)
            beyond = ~(np.abs(values) <= limit)
            if beyond.any():
                index = tuple(int(i) for i in np.argwhere(beyond)[0])
                return (f'{name}{list(index)} = {values[index]:.6g}: beyond the largest value '
                        f"this arm's model can give, {limit[index]:.6g}")
        return None


def b_tilde_from_coefficients(B_tilde: np.ndarray, C_tilde: np.ndarray,
                              qd: np.ndarray) -> np.ndarray:
    """
    Evaluate eq. 11, B_tilde [qd qd] + C_tilde [qd^2] (N m), from the two matrices.

    For servos that receive B_tilde, C_tilde at the dynamics rate and the current qd
    (rad/s) at the servo rate.
    """
    qd = np.asarray(qd, dtype=float)
    return B_tilde @ qd_products(qd) + C_tilde @ (qd * qd)


def b_tilde(coeffs: Coefficients, qd: np.ndarray) -> np.ndarray:
    """
    Evaluate eq. 11: B_tilde [qd qd] + C_tilde [qd^2] (N m, joint space).

    This is the joint-space image J0^T mu of the end-effector Coriolis/centrifugal forces,
    equal to b(q, qd) - J0^T Lambda0 Jdot0 qd; not the joint Coriolis vector b itself.
    """
    return b_tilde_from_coefficients(coeffs.B_tilde, coeffs.C_tilde, qd)


def mu_and_p(coeffs: Coefficients, qd: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """
    Return the operational-space mu (eq. 5, Coriolis/centrifugal) and p (gravity), in R0.

    mu = J0^{-T} b_tilde and p = J0^{-T} g (N and N m, at the operational point, [f; m]).
    They are computed with the dynamically consistent inverse J0bar^T = Lambda0 J0 M^-1,
    which equals J0^{-T} when J0 is invertible and Lambda0 is not clamped. At a singularity
    J0^{-T} does not exist; the clamped Lambda0 keeps mu and p finite, but then J0^T p is
    no longer g (gravity has a part J0^T cannot produce from an end-effector force). That
    is why the torque laws (eq. 14, 17) use g and b_tilde in joint space, never J0^T p.
    """
    J0_bar_T = coeffs.Lambda0 @ coeffs.J0 @ coeffs.M_inv
    return J0_bar_T @ b_tilde(coeffs, qd), J0_bar_T @ coeffs.g


def orientation_error(R: np.ndarray, R_d: np.ndarray) -> np.ndarray:
    """
    Return the instantaneous rotation vector delta_phi (3,, rad, in R0) of section 4.

    R = exp([delta_phi]) R_d, i.e. delta_phi = log3(R R_d^T): the rotation, in R0, that
    takes the desired orientation R_d to the actual orientation R (both orientations of the
    operational frame in R0). |delta_phi| <= pi.
    """
    return pin.log3(np.asarray(R, dtype=float) @ np.asarray(R_d, dtype=float).T)


def E_xr_quaternion(quat_xyzw: np.ndarray) -> np.ndarray:
    """
    Return E_xr (4, 3) of eq. 13 for Euler parameters (unit quaternion, ROS order x, y, z, w).

    Maps the angular velocity omega (rad/s, in R0) to the quaternion rate:
    d(quat)/dt = E_xr omega, from d(quat)/dt = 1/2 (0, omega) * quat (Hamilton product,
    quat = orientation of the operational frame in R0). With quat = (v, w):
    d(v)/dt = 1/2 (w I - [v]x) omega and d(w)/dt = -1/2 v^T omega.
    """
    x, y, z, w = np.asarray(quat_xyzw, dtype=float)
    return 0.5 * np.array([
        [w, z, -y],
        [-z, w, x],
        [y, -x, w],
        [-x, -y, -z],
    ])


def jacobian_for_representation(J0: np.ndarray, E: np.ndarray) -> np.ndarray:
    """
    Return J = E_xr J0 (eq. 13) for a chosen orientation representation.

    :param J0: basic Jacobian (6, n), [v; omega] in R0.
    :param E: either the full (m, 6) matrix E_xr, or only its orientation block (k, 3)
        (e.g. ``E_xr_quaternion``), in which case E_xr = blockdiag(I_3, E): positions are
        Cartesian coordinates of the operational point, whose rate is v.
    :returns: (m, n), or (3 + k, n) for the block form.
    """
    J0 = np.asarray(J0, dtype=float)
    E = np.asarray(E, dtype=float)
    if E.ndim == 2 and E.shape[1] == 6:
        return E @ J0
    if E.ndim == 2 and E.shape[1] == 3:
        return np.vstack((J0[:3], E @ J0[3:]))
    raise ValueError(f'E: expected shape (m, 6) or (k, 3), got {E.shape}')
