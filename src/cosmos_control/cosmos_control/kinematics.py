"""
Inverse kinematics of the operational frame within the joint limits (eq. 12's J0).

One solver serves the task validation (is a first target reachable at all, to 1 mm and
0.01 rad?) and the experiments (a start configuration to 1e-10 from a nearby seed).

Frames and units: the target pose is in R0 = the model's world frame (base_link): position
(3,) in m, rotation (3, 3) with the target frame's axes as columns. The residual is
e = [p_t - p(q); log3(R_t R(q)^T)] (m; rad, the rotation vector from R(q) to R_t in R0);
to first order a joint step dq changes it by -J0 dq, J0 with [v; omega] rows in R0
(Pinocchio ``LOCAL_WORLD_ALIGNED``).

Two stages:

1. Damped least squares from several seeds (``inverse_kinematics``): robust far from the
   solution and near singularities, but its damping slows the last digits down, so it
   stops at IK_POSITION_TOLERANCE, IK_ORIENTATION_TOLERANCE (or the caller's looser ones).
2. Undamped Newton steps dq = J0^-1 e from that configuration, only when the caller asks
   for tighter tolerances: quadratic convergence near a regular solution, so 1 mm goes to
   1e-10 in a few steps. From a nearby seed Newton alone reaches the same solution
   (test_kinematics): stage 1 only brings stage 2's start into that solution's basin.
"""

import math
from typing import Iterator, NamedTuple, Optional, Tuple

import numpy as np
import pinocchio as pin

from .operational_space import OperationalSpaceModel

#: Acceptance of the task validation: position residual (m) and rotation residual (rad).
IK_POSITION_TOLERANCE = 1e-3
IK_ORIENTATION_TOLERANCE = 1e-2
#: Damped least squares: damping lambda^2 (m^2, rad^2 mixed), iterations and seeds.
IK_DAMPING = 1e-3
IK_MAX_ITERATIONS = 60
IK_FIRST_ITERATIONS = 15
IK_KEPT_SEEDS = 2
IK_STALL_ITERATIONS = 10
IK_EXTRA_RANDOM_SEEDS = 4
#: Largest Cartesian step per damped iteration (m, rad): keeps the linearisation meaningful.
IK_MAX_STEP = (0.2, 0.5)
#: Undamped Newton refinement: iterations at most (a regular solution needs 3 or 4).
IK_NEWTON_ITERATIONS = 20

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class IKResult(NamedTuple):
    """
    Outcome of ``inverse_kinematics``.

    ``q`` (nq,) rad: the best configuration found, within the joint limits;
    ``converged``: residuals below the tolerances asked for; ``position_error`` (m) and
    ``orientation_error`` (rad): the residuals |p_t - p(q)| and |log3(R_t R(q)^T)|.
    """

    q: np.ndarray
    converged: bool
    position_error: float
    orientation_error: float


def _seeds(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> Iterator[np.ndarray]:
    """Yield IK seeds: q clamped to the limits, mid-range, then fixed pseudo-random ones."""
    yield np.clip(q, lower, upper)
    yield 0.5 * (lower + upper)
    rng = np.random.default_rng(0)   # fixed: the same seeds, so the same verdict, each call
    for _ in range(IK_EXTRA_RANDOM_SEEDS):
        yield rng.uniform(lower, upper)


def _residual(model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray,
              position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Return e = [p_t - p(q); log3(R_t R(q)^T)] (R0; m, rad), Jacobians computed at q."""
    pin.computeJointJacobians(model, data, q)
    placement = pin.updateFramePlacement(model, data, frame_id)
    return np.concatenate((position - placement.translation,
                           pin.log3(rotation @ placement.rotation.T)))


class _DampedLeastSquares:
    """One damped-least-squares descent from one seed (``inverse_kinematics``)."""

    def __init__(self, model: pin.Model, data: pin.Data, frame_id: int, seed: np.ndarray,
                 position: np.ndarray, rotation: np.ndarray, lower: np.ndarray,
                 upper: np.ndarray, tolerances: Tuple[float, float]) -> None:
        """Start at ``seed`` (within the limits) towards the pose (position, rotation)."""
        self.model, self.data, self.frame_id = model, data, frame_id
        self.position, self.rotation, self.lower, self.upper = position, rotation, lower, upper
        self.tolerances = tolerances
        self.q = seed.copy()
        self.costs = []
        self.best: Optional[IKResult] = None
        self.done = False
        self.damping = IK_DAMPING * np.eye(6)

    def run(self, iterations: int) -> IKResult:
        """Take up to ``iterations`` steps; return the best result so far."""
        model, data, frame_id = self.model, self.data, self.frame_id
        lower, upper = self.lower, self.upper
        position_tolerance, orientation_tolerance = self.tolerances
        q = self.q
        for _ in range(iterations):
            if self.done:
                break
            error = _residual(model, data, frame_id, q, self.position, self.rotation)
            e_pos = math.sqrt(error[:3] @ error[:3])
            e_rot = math.sqrt(error[3:] @ error[3:])
            cost = _cost(e_pos, e_rot)
            if self.best is None or cost < self.cost:
                self.best = IKResult(q.copy(), False, e_pos, e_rot)
            if e_pos < position_tolerance and e_rot < orientation_tolerance:
                self.best = IKResult(q.copy(), True, e_pos, e_rot)
                self.done = True
                break
            self.costs.append(cost)
            # stalled: less than 5 % better than IK_STALL_ITERATIONS steps ago
            if (len(self.costs) > IK_STALL_ITERATIONS
                    and cost > 0.95 * self.costs[-1 - IK_STALL_ITERATIONS]):
                self.done = True
                break
            scale = min(1.0, IK_MAX_STEP[0] / max(e_pos, 1e-12),
                        IK_MAX_STEP[1] / max(e_rot, 1e-12))
            J = pin.getFrameJacobian(model, data, frame_id, _LWA)
            target = scale * error
            J_free = J
            free = np.ones(q.shape[0], dtype=bool)
            for _ in range(3):
                # joints that would cross a limit go to it and are frozen; the others are
                # solved again for what is left of the step
                dq = J_free.T @ np.linalg.solve(J_free @ J_free.T + self.damping, target)
                q_next = q + dq
                crossing = free & ((q_next > upper) | (q_next < lower))
                if not crossing.any():
                    break
                to_limit = np.where(crossing, np.clip(q_next, lower, upper) - q, 0.0)
                target = target - J @ to_limit
                free &= ~crossing
                J_free = J * free
                q = q + to_limit
            q = np.clip(q_next, lower, upper)
        self.q = q
        if len(self.costs) >= IK_MAX_ITERATIONS:
            self.done = True
        return self.best

    @property
    def cost(self) -> float:
        """Return the weighted residual of the best configuration so far."""
        return _cost(self.best.position_error, self.best.orientation_error)


def _cost(e_pos: float, e_rot: float) -> float:
    """Weigh the residuals: 1 mm counts as much as 0.01 rad (the validation's tolerances)."""
    return e_pos / IK_POSITION_TOLERANCE + e_rot / IK_ORIENTATION_TOLERANCE


def _newton(model: pin.Model, data: pin.Data, frame_id: int, start: IKResult,
            position: np.ndarray, rotation: np.ndarray, lower: np.ndarray, upper: np.ndarray,
            tolerances: Tuple[float, float]) -> IKResult:
    """
    Refine ``start`` by undamped Newton steps dq = J0^+ e until within ``tolerances``.

    J0^+ is the least-squares solution (the inverse for a square, regular J0). Steps are
    clipped to the joint limits. Returns the best configuration seen, ``converged`` when it
    meets the tolerances.
    """
    position_tolerance, orientation_tolerance = tolerances
    q = start.q.copy()
    best = start
    for step in range(IK_NEWTON_ITERATIONS + 1):
        error = _residual(model, data, frame_id, q, position, rotation)
        e_pos = math.sqrt(error[:3] @ error[:3])
        e_rot = math.sqrt(error[3:] @ error[3:])
        if e_pos < position_tolerance and e_rot < orientation_tolerance:
            return IKResult(q, True, e_pos, e_rot)
        if _cost(e_pos, e_rot) < _cost(best.position_error, best.orientation_error):
            best = IKResult(q.copy(), False, e_pos, e_rot)
        if step == IK_NEWTON_ITERATIONS:
            break
        J = pin.getFrameJacobian(model, data, frame_id, _LWA)
        q = np.clip(q + np.linalg.lstsq(J, error, rcond=None)[0], lower, upper)
    return best._replace(converged=False)


def reach_bound(model: OperationalSpaceModel) -> Optional[float]:
    """
    Return an upper bound (m) on the distance from joint 1's origin to the operational point.

    For a serial chain of revolute joints the distance between consecutive joint origins
    is constant, so by the triangle inequality the operational point stays within the sum
    of those distances plus its offset from the last joint (R0, any q). None when the
    model is not such a chain (a prismatic joint, a branch): no bound is then used.
    """
    pin_model = model.model
    n = pin_model.njoints
    revolute = all(pin_model.joints[i].shortname().startswith('JointModelR')
                   for i in range(1, n))
    chain = all(pin_model.parents[i] == i - 1 for i in range(1, n))
    frame = pin_model.frames[model.frame_id]
    parent = frame.parentJoint if hasattr(frame, 'parentJoint') else frame.parent
    if not (n > 1 and revolute and chain and parent == n - 1):
        return None
    return float(sum(np.linalg.norm(pin_model.jointPlacements[i].translation)
                     for i in range(2, n)) + np.linalg.norm(frame.placement.translation))


def _check_tolerance(name: str, value: float) -> float:
    """Return ``value`` as a float if it is a finite number > 0; ValueError otherwise."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f'{name} = {value!r}: must be a finite number > 0')
    return number


def inverse_kinematics(model: OperationalSpaceModel, q: np.ndarray, position: np.ndarray,
                       rotation: np.ndarray,
                       position_tolerance: float = IK_POSITION_TOLERANCE,
                       orientation_tolerance: float = IK_ORIENTATION_TOLERANCE) -> IKResult:
    """
    Find a configuration within the joint limits placing the operational frame at a pose.

    Stage 1, damped least squares on J0 (eq. 12, [v; omega] in R0): each step
    dq = J0^T (J0 J0^T + lambda^2 I)^-1 e with e = [p_t - p(q); log3(R_t R(q)^T)] (R0; m,
    rad), the Cartesian step capped at ``IK_MAX_STEP``; joints that would cross a limit
    are moved to it and frozen for the step, the others solved again for the rest, so q
    stays within [model.lowerPositionLimit, upperPositionLimit]. It stops when
    |p_t - p(q)| < max(position_tolerance, IK_POSITION_TOLERANCE) and
    |log3(R_t R(q)^T)| < max(orientation_tolerance, IK_ORIENTATION_TOLERANCE).

    Seeds: q clamped to the limits, the middle of the joint ranges and
    IK_EXTRA_RANDOM_SEEDS fixed pseudo-random in-limit configurations (the same every
    call, so the verdict is deterministic). Each gets IK_FIRST_ITERATIONS steps, then the
    IK_KEPT_SEEDS best continue up to IK_MAX_ITERATIONS more; a descent stops early when
    its residual improved by less than 5 % in IK_STALL_ITERATIONS steps. So a reachable
    target is not refused because of one local minimum. A target farther from joint 1
    than ``reach_bound`` is refused without iterating.

    Stage 2, only with tolerances tighter than the defaults: at most
    IK_NEWTON_ITERATIONS undamped Newton steps dq = J0^-1 e (least squares if J0 is not
    square), clipped to the limits, from stage 1's solution until both residuals are below
    the tolerances. With position_tolerance = orientation_tolerance = 1e-10 from a nearby
    seed this is the solution plain Newton from that seed converges to.

    Cost: typically well under 1 ms for a reachable target near q, about 5 ms for an
    unreachable one within the reach bound. Uses its own Pinocchio Data, not the model's
    scratch (thread-safe with the model's own computations).

    :param model: the arm; its ``model`` (pin.Model) gives the joint limits (rad) and
        ``frame_id`` the operational frame.
    :param q: (nq,) rad, the configuration to start from (may lie outside the limits).
    :param position: (3,) m in R0; ``rotation``: (3, 3), the target frame's axes in R0.
    :param position_tolerance: m, accepted |p_t - p(q)| (> 0; default 1 mm, the
        validation's).
    :param orientation_tolerance: rad, accepted |log3(R_t R(q)^T)| (> 0; default 0.01).
    :returns: the converged solution of the first seed that converges, else the best
        (smallest residual) configuration over all seeds, ``converged`` False.
    """
    tolerances = (_check_tolerance('position_tolerance', position_tolerance),
                  _check_tolerance('orientation_tolerance', orientation_tolerance))
    # stage 1 stops at the defaults at the tightest: damping makes the last digits slow
    coarse = (max(tolerances[0], IK_POSITION_TOLERANCE),
              max(tolerances[1], IK_ORIENTATION_TOLERANCE))
    pin_model = model.model
    lower = np.asarray(pin_model.lowerPositionLimit, dtype=float)
    upper = np.asarray(pin_model.upperPositionLimit, dtype=float)
    q = np.asarray(q, dtype=float)
    if q.shape != (pin_model.nq,) or not np.isfinite(q).all():
        raise ValueError(f'q = {q.tolist()}: expected {pin_model.nq} finite joint positions '
                         f'(rad)')
    position = np.asarray(position, dtype=float)
    rotation = np.asarray(rotation, dtype=float)
    data = pin_model.createData()
    bound = reach_bound(model)
    if bound is not None:
        origin = pin_model.jointPlacements[1].translation
        distance = float(np.linalg.norm(position - origin))
        if distance > bound + coarse[0]:
            # Out of reach for every configuration: no seed can converge.
            pin.framesForwardKinematics(pin_model, data, np.clip(q, lower, upper))
            current = data.oMf[model.frame_id]
            return IKResult(np.clip(q, lower, upper), False,
                            float(np.linalg.norm(position - current.translation)),
                            float(np.linalg.norm(pin.log3(rotation @ current.rotation.T))))
    found = _damped_least_squares(pin_model, data, model.frame_id, q, position, rotation,
                                  lower, upper, coarse)
    if not found.converged or coarse == tolerances:
        return found
    return _newton(pin_model, data, model.frame_id, found, position, rotation, lower, upper,
                   tolerances)


def _damped_least_squares(pin_model: pin.Model, data: pin.Data, frame_id: int, q: np.ndarray,
                          position: np.ndarray, rotation: np.ndarray, lower: np.ndarray,
                          upper: np.ndarray, tolerances: Tuple[float, float]) -> IKResult:
    """Run stage 1 of ``inverse_kinematics`` over the seeds; return the first converged."""
    # Every seed gets IK_FIRST_ITERATIONS steps (a reachable target near a seed converges
    # in fewer); the IK_KEPT_SEEDS best then continue up to IK_MAX_ITERATIONS steps.
    runs = []
    for seed in _seeds(q, lower, upper):
        run = _DampedLeastSquares(pin_model, data, frame_id, seed, position, rotation,
                                  lower, upper, tolerances)
        if run.run(IK_FIRST_ITERATIONS).converged:
            return run.best
        runs.append(run)
    runs.sort(key=lambda run: run.cost)
    for run in runs[:IK_KEPT_SEEDS]:
        if run.run(IK_MAX_ITERATIONS).converged:
            return run.best
    return min(runs, key=lambda run: run.cost).best


__all__ = [
    'IK_DAMPING', 'IK_EXTRA_RANDOM_SEEDS', 'IK_FIRST_ITERATIONS', 'IK_KEPT_SEEDS',
    'IK_MAX_ITERATIONS', 'IK_MAX_STEP', 'IK_NEWTON_ITERATIONS', 'IK_ORIENTATION_TOLERANCE',
    'IK_POSITION_TOLERANCE', 'IK_STALL_ITERATIONS', 'IKResult', 'inverse_kinematics',
    'reach_bound',
]
