"""
The high-level processor's per-update rules (paper, section 5 and Fig. 3), pure.

The dynamics node (cosmos_nodes.dynamics_node) decodes messages, times its updates and
publishes; what it decides in between is here, without ROS or message types:

- ``update_due``: which joint states get coefficients (every decimation-th control tick);
- ``task_limits``: the TaskLimits a specification is judged by, from the node's parameters;
- ``reference_age_problem``: a streamed specification's reference too far from now;
- ``reference_jump_problem``: a streamed segment whose reference moves from the one in force
  faster than the speed limits (a commander that jumped ahead);
- ``TaskInForce``: the specification in force and its revisions (a streamed segment
  continues its task, continues_task), what the one before commanded, the hold of the
  current pose during and after the simulator's safe hold, and per update Omega and
  Omega_tilde (eq. 3, 4; identity and zero in free motion) and the gains in force;
- ``Decisions``: the decision on each stamped specification, for a repeat of it;
- ``SingularityWatch``: J0's smallest singular value crossing the warning threshold;
- ``describe_gains``: one line for the log of the gains in force.

Units SI: s, ns for stamps (int), N; frames R0.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any, Mapping, Optional, Tuple

import numpy as np

from .control_laws import Mode
from .gains import commanded_force, GainsInForce, resolve_gains
from .path import LIMIT_ROUNDING
from .task_validation import continues_task, DecodedTask, TaskLimits

#: the node parameters a TaskLimits takes (its fields, the servo period aside)
TASK_LIMIT_PARAMETERS = ('max_force_n', 'max_moment_nm', 'max_speed_mps',
                         'max_angular_speed_rps', 'kp_position', 'kv_position',
                         'kp_orientation', 'kv_orientation', 'force_damping_ratio')


def update_due(tick: int, last_tick: Optional[int], decimation: int, lockstep: bool) -> bool:
    """
    Return True when the joint state of control tick ``tick`` gets coefficients.

    In lockstep every ``decimation``-th tick (tick % decimation == 0: the ticks the servos
    wait for, lockstep.coefficients_due); in real time the first, then any at least
    ``decimation`` ticks after the last update (``last_tick``; None: none yet).
    """
    if lockstep:
        return tick % decimation == 0
    return last_tick is None or tick - last_tick >= decimation


def task_limits(params: Mapping[str, Any], servo_period_s: float) -> TaskLimits:
    """Return the limits of a task specification: the TASK_LIMIT_PARAMETERS, period T (s)."""
    return TaskLimits(servo_period_s=servo_period_s,
                      **{name: params[name] for name in TASK_LIMIT_PARAMETERS})


def reference_age_problem(reference_ns: int, now_ns: Optional[int],
                          limit_s: float) -> Optional[str]:
    """
    Return why a streamed reference's stamp is unusable (too far from now), or None.

    ``reference_ns``: TaskSpec.reference_stamp (0: not streamed, always usable);
    ``now_ns``: the stamp of the latest joint state (None: none yet, no clock); ``limit_s``:
    max_reference_age_s, s (simulated time).
    """
    if reference_ns == 0:
        return None
    if now_ns is None:
        return ('task_spec.reference_stamp: a streamed reference needs the clock of the graph '
                '(no joint state yet)')
    age = (now_ns - reference_ns) * 1e-9
    if abs(age) > limit_s:
        return (f'task_spec.reference_stamp = {reference_ns * 1e-9:.6f} s: {abs(age):.4g} s '
                f'{"before" if age > 0 else "after"} the latest joint state (limit '
                f'max_reference_age_s = {limit_s:g} s)')
    return None


def reference_jump_problem(previous: Optional[DecodedTask], previous_ns: Optional[int],
                           task: DecodedTask, reference_ns: int,
                           limits: TaskLimits) -> Optional[str]:
    """
    Return why a streamed segment's reference jumps, or None.

    ``task`` (TaskSpec.reference_stamp ``reference_ns``) continues ``previous``, the
    streamed task in force (its reference stamp ``previous_ns``; continues_task): its
    reference moves from x_d, R_d of ``previous`` to its own in reference_ns - previous_ns,
    at an implied speed |dx_d| / dt and angular speed |angle(R_prev^T R_d)| / dt that must be
    within max_speed_mps and max_angular_speed_rps (the limits of twist_d; relative rounding
    LIMIT_ROUNDING). A segment that moves at the same reference time (dt <= 0) jumps. Not
    streamed, nothing streamed before, or a new task: None (its first target is checked as
    any specification's).
    """
    if reference_ns == 0 or previous_ns is None or not continues_task(previous, task):
        return None
    dt = (reference_ns - previous_ns) * 1e-9
    moved = float(np.linalg.norm(task.position_d - previous.position_d))
    cos_turn = (float(np.trace(previous.rotation_d.T @ task.rotation_d)) - 1.0) / 2.0
    turned = float(np.arccos(np.clip(cos_turn, -1.0, 1.0)))
    for field, change, limit, name, unit in (
            ('task_spec.pose_d.position', moved, limits.max_speed_mps, 'max_speed_mps', 'm/s'),
            ('task_spec.pose_d.orientation', turned, limits.max_angular_speed_rps,
             'max_angular_speed_rps', 'rad/s')):
        if change > 0.0 and (dt <= 0.0 or change / dt > limit * (1.0 + LIMIT_ROUNDING)):
            speed = f'{change / dt:.4g} {unit}' if dt > 0.0 else 'without time'
            return (f'{field}: the streamed reference moves {change:.4g} '
                    f'{unit.split("/")[0]} in {max(dt, 0.0):.4g} s from the previous segment '
                    f'(reference_stamp {previous_ns * 1e-9:.6f} s), {speed}, beyond {name} = '
                    f'{limit:g} {unit}')
    return None


class TaskInForce:
    """
    The decoded task in force, its revision, and what the update does with it.

    - ``task``: the DecodedTask in force (None before the first update);
    - ``revision``: counts every task put in force (holds included), from 1;
    - ``phase_revision``: the revision the task in force continues (its own, unless it
      is a streamed segment of an earlier one: the servos keep their contact phase);
    - ``force_before`` (3,): N, R0, the force the task before it commanded (the force
      design starts its step from there);
    - ``hold_pending``: a safe hold began (or went by unseen): the next update puts a
      hold of the current pose in force;
    - ``gains_to_log``: the revision whose gains the next update logs (None: none).
    """

    def __init__(self) -> None:
        self.task: Optional[DecodedTask] = None
        self.revision = 0
        self.phase_revision = 0
        self.force_before = np.zeros(3)
        self.hold_pending = False
        self.gains_to_log: Optional[int] = None

    def put(self, task: DecodedTask, streamed: bool, decided: bool) -> bool:
        """
        Put ``task`` in force; return True when it continues the task in force.

        ``streamed``: a specification with a reference stamp (a commander's moving
        reference), which continues the task in force when it changes only its motion
        reference (continues_task); ``decided``: a specification the node decides and
        logs (a user's, or the first hold), whose gains the next update logs unless it
        continues.
        """
        continues = streamed and continues_task(self.task, task)
        if not continues:
            # the force step this task asks for starts from what the one before commanded
            self.force_before = commanded_force(self.task)
        self.task = task
        self.revision += 1
        if not continues:
            self.phase_revision = self.revision
            if decided:
                self.gains_to_log = self.revision
        return continues

    def needs_hold(self, holding: bool) -> bool:
        """Return True when the update holds the pose: no task yet, the hold, or after it."""
        return self.task is None or holding or self.hold_pending

    def matrices(self) -> Tuple[np.ndarray, np.ndarray]:
        """Return (Omega, Omega_tilde), 6x6, of the update (eq. 3, 4; free motion: I, 0)."""
        if self.task.mode is Mode.FREE_MOTION:
            return np.eye(6), np.zeros((6, 6))
        return self.task.spec.Omega, self.task.spec.Omega_tilde

    def gains(self, params: Mapping[str, Any], Lambda0_inv: np.ndarray, servo_period_s: float,
              Lambda0_bound: float) -> GainsInForce:
        """Return the gains in force for this update (cosmos_control.resolve_gains)."""
        return resolve_gains(params, self.task, Lambda0_inv, servo_period_s, Lambda0_bound,
                             self.force_before)

    def take_gains_log(self) -> bool:
        """Return True once, at the first update of the revision in ``gains_to_log``."""
        if self.revision != self.gains_to_log:
            return False
        self.gains_to_log = None
        return True


class Decisions:
    """The decision on each stamped specification (stamp ns, not 0), the latest ``size``."""

    def __init__(self, size: int = 32) -> None:
        self.size = int(size)
        self._kept: OrderedDict = OrderedDict()

    def get(self, stamp_ns: int):
        """Return the decision on the specification stamped ``stamp_ns``, or None."""
        return self._kept.get(stamp_ns)

    def keep(self, stamp_ns: int, decision) -> None:
        """Keep ``decision`` for a repeat of ``stamp_ns`` (0: unstamped, not kept)."""
        if stamp_ns != 0:
            self._kept[stamp_ns] = decision
            while len(self._kept) > self.size:
                self._kept.popitem(last=False)


class SingularityWatch:
    """Whether J0 is near a singularity: its smallest singular value below a threshold."""

    def __init__(self) -> None:
        self.singular = False

    def look(self, J0: np.ndarray, threshold: float, clamped: bool,
             Lambda0_bound: float) -> Optional[Tuple[bool, str]]:
        """
        Return (near, what to say) when J0 crossed ``threshold``, None when nothing changed.

        ``clamped``: Lambda0's inverse was clamped (eq. 12), at ``Lambda0_bound`` (1/sigma
        of the clamp, OperationalSpaceModel.Lambda0_bound).
        """
        sigma = float(np.linalg.svd(J0, compute_uv=False)[-1])
        singular = sigma < threshold
        change = None
        if singular and not self.singular:
            bounded = (f'; Lambda0 bounded at 1 / sigma_min = {Lambda0_bound:.0f}'
                       if clamped else '')
            change = (True, f'near a singularity: smallest singular value of J0 = '
                      f'{sigma:.4f} (warning below {threshold}){bounded}')
        elif self.singular and not singular:
            change = (False, 'away from singularities')
        self.singular = singular
        return change


def describe_gains(gains: GainsInForce) -> str:
    """One line for the log: the gains in force and, when designed, the design."""
    text = (f'gains kp {gains.kp_position:g}/{gains.kp_orientation:g} 1/s^2, kv '
            f'{gains.kv_position:g}/{gains.kv_orientation:g} 1/s (translation/rotation)')
    d = gains.design
    if d is None:
        return (f'{text}; force gains fixed: k_f {gains.K_f[0, 0]:g}, k_vf '
                f'{gains.K_vf[0, 0]:g} 1/s')
    axes = '; '.join(
        f'{"xyz"[i]}_f: m_eff {d.m_effective[i]:.4g} kg, k_f {d.k_f[i]:.4g}, k_vf '
        f'{d.k_vf[i]:.4g} 1/s{" (limited)" if d.limited[i] else ""}'
        for i in range(3) if d.m_effective[i] > 0.0)
    return (f'{text}; force gains designed (eq. 19-21, k_zf {d.k_zf:.5g} N/m, omega_n '
            f'{d.omega_design:.4g} rad/s, zeta {d.zeta:g}): {axes}')
