"""
The drive's safety rule: what torque the simulated PUMA gets, tick by tick, and when it holds.

The simulator stands where a robot's drive would (README, 'Safety: the safe hold'). This
module is that drive's state machine, pure (numpy, Pinocchio for the arm's model and
cosmos_control.safety; no rclpy, no message types): puma_sim_node turns messages into
arrays, ticks and strings, calls ``Drive`` per contribution, per tick and per reset or
recovery request, and publishes what it returns.

The safe hold, g(q) - M(q) qd / T_d (the ``holder``, e.g. cosmos_control.HoldController),
replaces the commanded torque when any of these happens, and stays latched with its first
reason (HoldLatch) until ``reset`` succeeds:

- a hold request from any node (``request_hold``);
- a contribution whose torque is not finite or whose stamp is stale (going backwards, or
  older than contribution_timeout_ticks); max_bad_samples in a row from one topic with
  wrong names or length, a torque beyond a joint's peak torque (never clipped into the
  command) or a stamp ahead of the drive's tick (each bad one is dropped and counted,
  SampleMonitor);
- a contribution missing: in real time, none newer than contribution_timeout_ticks ticks;
  in lockstep, no complete tick for lockstep_timeout_s of wall time (``lockstep_stalled``);
- the commanded torque saturated for saturation_hold_s in a row;
- a joint moving outward that the hold would stop (q + qd T_d) within
  joint_limit_margin_rad of its limit, or past it;
- a joint faster than its velocity limit (the URDF's), or one that the torque about to be
  applied would carry past it before the hold, entering within the rate limit, could stop
  it (``velocity_prediction``); that tick's torque is then the hold's.

Every applied torque, commanded or hold, goes through one TorqueGuard: finite, within the
peak torques and within the rate limit of the last one, so the torque moves into and out
of the hold within that rate. ``reset`` leaves the hold only when every contribution is
fresh and valid, no hold was requested in the last contribution_timeout_ticks ticks, no
joint is inside its limit margin (or moving outward into it) and every joint is below
RESET_MAX_SPEED.

Recovery (``recover``, /safety/recover): a hold at a limit margin leaves a joint that no
task can move out (motions outward trip the hold, the inverse kinematics refuses targets
outside the limits). While holding, ``recover`` moves every joint closer to a limit than
joint_limit_margin_rad + RECOVERY_HYSTERESIS_RAD inward at recovery_speed_rps and holds the
others where they are. Its torque is the hold's with a reference velocity qd_ref, and the
Coriolis and centrifugal torques (so that two moving joints do not push each other past the
speed), through the same TorqueGuard:

    Gamma = g(q) + C(q, qd) qd - M(q) (qd - qd_ref) / T_d,

qd_ref = recovery_speed_rps inward on a moving joint, (q_held - q) /
(RECOVERY_POSITION_TIME_FACTOR T_d) on a held one (a critically damped position servo at
its position at the start). A moving joint margin + hysteresis inside gets qd_ref = 0 (it
stops within about T_d, never turning back); when all have and the arm is at rest the
recovery is 'done', still holding, and ``reset`` may leave the hold. It is 'aborted' when a
joint moves faster than RECOVERY_SPEED_TOLERANCE x recovery_speed_rps or the hold is asked
for again, and 'stalled' when it takes more than twice its expected time plus
RECOVERY_STALL_EXTRA_S (e.g. the simulated joint friction beats the servo: M-scaled gains
give the wrist joints milli-newton-metres against their 1 N m breakaway); either way the
plain hold goes on.

Ticks: tick k is simulated time k T (T = period_s). ``tick`` is the tick whose torque is
being decided; ``stepped`` moves on to the next. Units N m, rad, rad/s, s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from cosmos_control.safety import HoldLatch, SampleMonitor, TorqueGuard
import numpy as np
import pinocchio as pin

#: rad/s: the arm must be (nearly) at rest to leave the hold (every joint below it).
RESET_MAX_SPEED = 0.1
#: rad/s: a joint counts as moving outward (towards a limit) above this speed.
OUTWARD_MIN_SPEED = 0.05
#: relative rounding allowed on a contribution's peak torque (|effort_i| <= peak_i (1 + it)).
PEAK_TOLERANCE = 1e-9
#: rad: a recovery ends every joint this much beyond the limit margin (so reset, and the
#: next motion's first ticks, do not meet the margin again at once).
RECOVERY_HYSTERESIS_RAD = 0.02
#: a joint faster than this times recovery_speed_rps aborts the recovery.
RECOVERY_SPEED_TOLERANCE = 1.5
#: s: a recovery is stalled after twice its expected time plus this.
RECOVERY_STALL_EXTRA_S = 1.0
#: the recovery speed may be at most this fraction of the smallest velocity limit.
RECOVERY_SPEED_FRACTION = 0.5
#: a recovery holds its other joints at their positions with the time constant this times
#: T_d (4: the position loop around the hold's velocity loop is critically damped).
RECOVERY_POSITION_TIME_FACTOR = 4.0


class ArmDynamics:
    """
    The arm's model for the drive: M(q), g(q) (velocity watch) and C(q, qd) qd (recovery).

    :param model: the arm's model (the load cells locked, e.g. cosmos_control.load_model),
        joints in the drive's order.
    """

    def __init__(self, model: pin.Model) -> None:
        self.model = model
        self.data = model.createData()
        self._lower = np.tril_indices(model.nv, -1)
        # Older Pinocchio fills only the upper triangle of M and M^-1; 4.x fills both (then
        # no copy is needed: the symmetrising would cost more than the whole algorithm).
        probe = pin.crba(model, self.data, pin.randomConfiguration(model))
        self._upper_only = not np.any(probe[self._lower])

    def _symmetric(self, A: np.ndarray) -> np.ndarray:
        A = A.copy()
        if self._upper_only:
            A[self._lower] = A.T[self._lower]
        return A

    def mass_gravity(self, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (M(q), M(q)^-1, kg m^2 and its inverse; g(q), N m) at q (rad)."""
        M = self._symmetric(pin.crba(self.model, self.data, q))
        M_inv = self._symmetric(pin.computeMinverse(self.model, self.data, q))
        return M, M_inv, pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def mass_nonlinear(self, q: np.ndarray, qd: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Return (M(q), kg m^2; g(q) + C(q, qd) qd, N m) at (q, qd) (rad, rad/s)."""
        M = self._symmetric(pin.crba(self.model, self.data, q))
        return M, pin.nonLinearEffects(self.model, self.data, q, qd).copy()


def velocity_prediction(M: np.ndarray, M_inv: np.ndarray, g: np.ndarray, qd: np.ndarray,
                        qd_prev: Optional[np.ndarray], tau_prev: Optional[np.ndarray],
                        tau: np.ndarray, period_s: float, hold_time_constant: float,
                        max_step: np.ndarray, tau_max: np.ndarray
                        ) -> Tuple[np.ndarray, np.ndarray]:
    """
    Predict the joint speeds if ``tau`` is applied over this tick: (qd_next, peak), rad/s.

    The measured acceleration of the last tick, a = (qd - qd_prev) / T, holds what the drive
    does not model (gravity, Coriolis, the contact reaction, friction) as it was; only the
    change of applied torque is added through the model:

        qd_next = qd + T (a + M(q)^-1 (tau - tau_prev)).

    Without a last tick (``qd_prev`` None: the first tick) the arm is taken as at rest in
    free space: qd_next = qd + T M^-1 (tau - g). ``peak`` (per joint, >= |qd_next|) adds
    what the hold could not take away at once if it started on the next tick: the hold
    torque h = g - M qd_next / T_d (within the peak torques ``tau_max``) is reached from tau
    within ``max_step`` (N m per tick, the rate limit), and the torque beyond h on the way
    adds T M^-1 sum_j (t_j - h); beyond one tick nothing is extrapolated (the hold only
    brakes). Units rad/s, N m, s.
    """
    T = period_s
    if qd_prev is None or tau_prev is None:
        qd_next = qd + T * (M_inv @ (tau - g))
    else:
        qd_next = qd + (qd - qd_prev) + T * (M_inv @ (tau - tau_prev))
    hold = (g - M @ qd_next / hold_time_constant).clip(-tau_max, tau_max)
    gap = hold - tau
    ticks = int(np.ceil((np.abs(gap) / max_step).max()))
    peak = np.abs(qd_next)
    if ticks > 1:
        j = np.arange(1, ticks)[:, None]
        # t_j - h on the ramp t_j = tau + clip(h - tau, +-j max_step), j = 1 .. ticks - 1
        lag = (j * max_step).clip(None, np.abs(gap)) * np.sign(gap) - gap
        extra = T * (np.cumsum(lag, axis=0) @ M_inv)      # M^-1 symmetric
        peak = np.maximum(peak, np.abs(qd_next + extra).max(axis=0))
    return qd_next, peak


def recovery_speed_problem(speed: float, velocity_limits) -> Optional[str]:
    """Return why ``speed`` (rad/s) cannot be the recovery speed, or None."""
    limits = np.asarray(velocity_limits, dtype=float)
    top = RECOVERY_SPEED_FRACTION * float(limits.min())
    if not np.isfinite(speed) or not 0.0 < speed <= top:
        return (f'must be in (0, {top:.4g}] rad/s ({RECOVERY_SPEED_FRACTION} x the smallest '
                f'velocity limit, {float(limits.min()):.4g} rad/s)')
    return None


@dataclass
class ContributionDecision:
    """
    What became of one contribution.

    - ``taken``: it is now the topic's latest contribution (False for a dropped sample and,
      in lockstep, for the answer to a re-sent tick already taken).
    - ``dropped``: why the sample was dropped (None: not dropped); ``dropped_total``: the
      topic's bad samples so far.
    - ``hold``: the reason, when this contribution latched the hold (None otherwise).
    """

    taken: bool
    dropped: Optional[str] = None
    dropped_total: int = 0
    hold: Optional[str] = None


@dataclass
class TickDecision:
    """
    The torque of one tick and what was decided on the way.

    - ``torque`` (6,): N m, to apply over the tick (finite, within the peak torques and the
      rate limit).
    - ``warnings``: to report (the first saturated tick of a run names its joints).
    - ``hold``: the reason, when this tick latched the hold (None otherwise).
    - ``recovery``: when a recovery ended in this tick, what became of it (done, stalled,
      aborted; ``Drive.recovery_state``); None otherwise.
    """

    torque: np.ndarray
    warnings: List[str] = field(default_factory=list)
    hold: Optional[str] = None
    recovery: Optional[str] = None


@dataclass
class ResetDecision:
    """
    The answer to a reset request.

    ``success`` and ``message`` answer the request; ``left`` is True when the hold was left
    now (False when refused, or when there was no hold).
    """

    success: bool
    message: str
    left: bool = False


@dataclass
class RecoverDecision:
    """
    The answer to a recovery request.

    ``success`` and ``message`` answer the request; ``started`` is True when a recovery
    started now (False when refused, or when there was nothing to recover).
    """

    success: bool
    message: str
    started: bool = False


@dataclass
class Recovery:
    """
    A recovery from the limit margins in progress (``Drive.recover``).

    - ``direction`` (n,): +1 moving up from the lower limit, -1 down from the upper, 0 held
      (never moved, or at its target: margin + hysteresis inside).
    - ``held_at`` (n,): where a joint the recovery does not move is held, rad (its position
      at the start; NaN for the joints it moves: once there, only damped to rest).
    - ``moved``: the joints it moves (their names).
    - ``started_tick``, ``deadline_tick``: when it began, and when it counts as stalled.
    """

    direction: np.ndarray
    held_at: np.ndarray
    moved: List[str]
    started_tick: int
    deadline_tick: int


class Drive:
    """
    The drive-side safety of the simulated arm (module docstring): latch, guard, rules.

    :param sources: the contribution topics, in the order they are summed.
    :param joint_names: the joint names every contribution must carry, in order.
    :param joint_lower, joint_upper: (n,) position limits, rad.
    :param torque_limits: (n,) peak torques, N m (the saturation).
    :param torque_rate_limit: (n,) largest change of each applied torque, N m/s.
    :param period_s: T, the tick, s.
    :param holder: the safe hold: ``torque(q, qd)`` (N m) and ``time_constant`` (T_d, s),
        e.g. cosmos_control.HoldController.
    :param lockstep: lockstep (a tick is stepped when every contribution stamped with it
        has come) or real time (the latest contributions are applied).
    :param contribution_timeout_ticks: older contributions are stale.
    :param max_bad_samples: bad contributions in a row from one topic that mean hold.
    :param saturation_hold_s: time in a row with the command saturated that means hold, s.
    :param joint_limit_margin_rad: the joint-limit margin, rad.
    :param lockstep_timeout_s: wall time without a complete tick that means hold, s.
    :param dynamics: the arm's model: ``mass_gravity(q)`` (M, M^-1, g) and
        ``mass_nonlinear(q, qd)`` (M, g + C qd) (ArmDynamics).
    :param velocity_limits: (n,) joint velocity limits, rad/s (the URDF's).
    :param recovery_speed_rps: the speed of a recovery from the limit margins, rad/s
        (``recovery_speed_problem``).
    """

    def __init__(self, sources: Sequence[str], joint_names: Sequence[str], joint_lower,
                 joint_upper, torque_limits, torque_rate_limit, period_s: float, holder, *,
                 lockstep: bool, contribution_timeout_ticks: int, max_bad_samples: int,
                 saturation_hold_s: float, joint_limit_margin_rad: float,
                 lockstep_timeout_s: float, dynamics, velocity_limits,
                 recovery_speed_rps: float) -> None:
        self.sources = list(sources)
        self.joint_names = list(joint_names)
        self.joint_lower = np.asarray(joint_lower, dtype=float)
        self.joint_upper = np.asarray(joint_upper, dtype=float)
        self.period_s = float(period_s)
        self.holder = holder
        self.lockstep = bool(lockstep)
        self.timeout_ticks = int(contribution_timeout_ticks)
        self.saturation_hold_s = float(saturation_hold_s)
        self.margin = float(joint_limit_margin_rad)
        self.lockstep_timeout_s = float(lockstep_timeout_s)
        self.guard = TorqueGuard(torque_limits, torque_rate_limit, self.period_s)
        self.peak_accepted = self.guard.tau_max * (1.0 + PEAK_TOLERANCE)
        self.dynamics = dynamics
        n = len(self.joint_names)
        self.velocity_limits = np.asarray(velocity_limits, dtype=float)
        if (self.velocity_limits.shape != (n,) or not np.isfinite(self.velocity_limits).all()
                or (self.velocity_limits <= 0.0).any()):
            raise ValueError(f'velocity_limits = {self.velocity_limits.tolist()}: must be {n} '
                             'finite numbers > 0 (rad/s)')
        problem = recovery_speed_problem(float(recovery_speed_rps), self.velocity_limits)
        if problem is not None:
            raise ValueError(f'recovery_speed_rps = {recovery_speed_rps!r}: {problem}')
        self.recovery_speed = float(recovery_speed_rps)
        span = self.joint_upper - self.joint_lower
        narrow = np.flatnonzero(span <= 2.0 * (self.margin + RECOVERY_HYSTERESIS_RAD))
        if narrow.size:
            i = int(narrow[0])
            top = 0.5 * span[i] - RECOVERY_HYSTERESIS_RAD
            raise ValueError(f'joint_limit_margin_rad = {self.margin}: must be < {top:.4f} rad '
                             f'({self.joint_names[i]} spans {span[i]:.4f} rad: two margins '
                             f'and two recovery hystereses of {RECOVERY_HYSTERESIS_RAD} rad)')
        #: (tick, qd (n,), applied torque (n,)) of the last ``command``: the velocity watch's
        self.last_tick: Optional[Tuple[int, np.ndarray, np.ndarray]] = None
        self.recovery: Optional[Recovery] = None
        #: 'none', 'running', 'done', 'stalled' or 'aborted' (the last recovery), and why
        self.recovery_state = 'none'
        self.recovery_message = ''
        self.latch = HoldLatch()
        self.monitors: Dict[str, SampleMonitor] = {
            t: SampleMonitor(t, max_bad_samples) for t in self.sources}
        #: topic -> (tick, effort (n,)) of its latest accepted contribution, or None
        self.latest: Dict[str, Optional[Tuple[int, np.ndarray]]] = dict.fromkeys(self.sources)
        self.tick = 0
        self.saturated_run = 0
        self.last_request: Optional[Tuple[int, str]] = None   # (tick, 'who: reason')
        self.counts = {'saturated_ticks': 0, 'rate_limited_ticks': 0}
        #: real time: ticks stepped since the start, and of them those stepped with a topic's
        #: contribution of an earlier tick (it came after the step: the loop lost a period)
        self.realtime_ticks = 0
        self.late_ticks: Dict[str, int] = dict.fromkeys(self.sources, 0)

    # ------------------------------------------------------------------ state
    @property
    def holding(self) -> bool:
        """Return True while the hold is latched."""
        return self.latch.holding

    @property
    def reason(self) -> str:
        """Return why the hold is latched ('' while running)."""
        return self.latch.reason

    def hold(self, reason: str) -> bool:
        """
        Latch the hold with ``reason``; True when this call started it.

        Called from outside the rules (a node's request, an exception, shutting down), it
        also aborts a running recovery: the plain hold goes on.
        """
        self._abort_recovery(f'hold asked for: {reason}')
        return self.latch.trip(reason)

    def _latch(self, reason: str) -> bool:
        """Latch the hold for one of the drive's own rules; True when this call started it."""
        return self.latch.trip(reason)

    @property
    def recovering(self) -> bool:
        """Return True while a recovery from the limit margins is running."""
        return self.recovery is not None

    def missing(self) -> List[str]:
        """Return the topics without a contribution for the current tick."""
        return [t for t, v in self.latest.items() if v is None or v[0] != self.tick]

    def unheard(self) -> List[str]:
        """Return the topics that have not sent an accepted contribution yet."""
        return [t for t, v in self.latest.items() if v is None]

    def complete(self) -> bool:
        """Return True when every contribution of the current tick has come (lockstep)."""
        return all(v is not None and v[0] == self.tick for v in self.latest.values())

    def safety_values(self) -> Dict[str, object]:
        """Return the values of /safety/state: state, tick, counts, recovery, bad samples."""
        values = {'state': 'hold' if self.holding else 'running', 'tick': self.tick,
                  'holds': self.latch.count, **self.counts, 'recovery': self.recovery_state}
        if self.recovery_message:
            values['recovery detail'] = self.recovery_message
        values.update({f'bad_samples {t}': m.total for t, m in self.monitors.items()})
        return values

    # ------------------------------------------------------------------ contributions
    def contribution(self, topic: str, tick: int, names: Sequence[str],
                     effort: np.ndarray) -> ContributionDecision:
        """
        Take or drop one contribution: ``effort`` (N m) of ``topic``, stamped ``tick``.

        ``names`` are the joint names it carries. A dropped sample is counted; see
        ``contribution_problem`` for which problems latch the hold at once.
        """
        latest = self.latest[topic]
        problem = self.contribution_problem(names, effort, tick, latest)
        if problem is None and latest is not None and tick == latest[0] and self.lockstep:
            return ContributionDecision(False)      # the answer to a re-sent tick, taken
        monitor = self.monitors[topic]
        if problem is not None:
            text, hold_now = problem
            too_many = monitor.bad(text)
            hold = None
            if hold_now:
                hold = f'{topic}: {text}'
            elif too_many:
                hold = monitor.describe()
            if hold is not None and not self._latch(hold):
                hold = None
            return ContributionDecision(False, text, monitor.total, hold)
        monitor.good()
        self.latest[topic] = (tick, effort)
        return ContributionDecision(True)

    def contribution_problem(self, names: Sequence[str], effort: np.ndarray, tick: int,
                             latest) -> Optional[Tuple[str, bool]]:
        """
        Return (why a contribution is unacceptable, whether it means hold at once), or None.

        A torque that is not finite or a stale stamp (backwards, or older than
        contribution_timeout_ticks) means hold at once, as at a robot's drive; wrong names,
        a wrong size, a torque beyond a joint's peak torque (relative tolerance
        PEAK_TOLERANCE; a servo saturates its own contribution, the drive only the sum) or
        a stamp ahead of the drive count towards max_bad_samples.
        """
        if list(names) != self.joint_names:
            return f'name = {list(names)}: expected {self.joint_names}', False
        n = len(self.joint_names)
        if effort.shape != (n,):
            return f'effort has {effort.size} values: expected {n}', False
        if not np.isfinite(effort).all():
            return f'effort = {effort.tolist()}: not finite', True
        over = np.abs(effort) > self.peak_accepted
        if over.any():
            peak = self.guard.tau_max
            beyond = ', '.join(f'{self.joint_names[i]} = {effort[i]:.6g} N m (peak '
                               f'{peak[i]:.6g} N m)' for i in np.flatnonzero(over))
            return f'effort beyond the peak torque: {beyond}', False
        if latest is not None and tick == latest[0]:
            return None     # a repeat of the accepted tick
        if latest is not None and tick < latest[0]:
            return (f'stamp of tick {tick} goes backwards (last accepted tick {latest[0]})',
                    True)
        if tick > self.tick:
            # This drive has published no joint state of that tick: the contribution is
            # another publisher's, or the answer to a joint state another node published.
            return (f'stamp of tick {tick} is ahead of the simulator (tick {self.tick}): not '
                    f'the answer to a /joint_states of this simulator (a second publisher on '
                    f'/joint_states or on the contribution topic)', False)
        age = self.timeout_ticks
        if tick < self.tick - age:
            return (f'stamp of tick {tick} is stale: more than {age} ticks before {self.tick}',
                    True)
        return None

    def request_hold(self, request: str) -> Optional[str]:
        """Latch the hold on a node's request ('who: reason'); return it if it started it."""
        self.last_request = (self.tick, request)
        return request if self.hold(request) else None

    def lockstep_stalled(self, elapsed_s: float) -> Optional[str]:
        """
        Hold when no tick after tick 0 has completed for lockstep_timeout_s of wall time.

        ``elapsed_s``: wall time since the last progress (a step or a reset), s. Return the
        reason when this call latched the hold.
        """
        if self.tick == 0 or self.holding or not elapsed_s > self.lockstep_timeout_s:
            return None
        reason = (f'lockstep: no contribution from {self.missing()} for tick {self.tick} '
                  f'within {elapsed_s:.1f} s')
        return reason if self._latch(reason) else None

    # ------------------------------------------------------------------ ticks
    def command(self, q: np.ndarray, qd: np.ndarray) -> TickDecision:
        """
        Return the torque to apply over the current tick, at joint state (q, qd).

        The command is the sum of the contributions: in lockstep those of this tick (all of
        them; when one is missing, or while holding, the hold), in real time the latest of
        each (a topic without one for more than contribution_timeout_ticks ticks, or
        without any after tick 0, latches the hold). The command is guarded and watched
        for saturation and for the velocity limits (``watch_velocity``); while holding, the
        hold (or a running recovery's torque, ``recovery_torque``) is guarded instead.
        """
        holds: List[str] = []

        def hold(reason: str) -> None:
            if self._latch(reason):
                holds.append(reason)

        tau = None
        if self.lockstep:
            if self.complete():
                tau = sum(v[1] for v in self.latest.values())
        else:
            tau = np.zeros(len(self.joint_names))
            age = self.timeout_ticks
            self.realtime_ticks += 1
            for topic, v in self.latest.items():
                if v is None:
                    if self.tick > 0:
                        hold(f'{topic}: no contribution yet at tick {self.tick}')
                    continue
                if v[0] != self.tick:
                    self.late_ticks[topic] += 1
                if v[0] < self.tick - age:
                    hold(f'{topic}: no contribution for {self.tick - v[0]} ticks (limit '
                         f'{age})')
                tau = tau + v[1]
        warnings: List[str] = []
        guard = self.guard
        if tau is not None and not self.holding:
            previous = guard.last.copy()
            try:
                applied = guard.limit(tau)
            except ValueError as err:
                hold(f'commanded torque rejected: {err}')
            else:
                self._watch_saturation(warnings, hold)
                if not self.holding:
                    too_fast = self.watch_velocity(q, qd, applied)
                    if too_fast is not None:
                        hold(too_fast)
            if self.holding:
                guard.last = previous   # this tick's torque is the hold's, limited once
        ended = None
        if tau is None or self.holding:
            ended = self._recovery_progress(q, qd)
            applied = guard.limit(self.recovery_torque(q, qd))
        if guard.rate_limited.any():
            self.counts['rate_limited_ticks'] += 1
        self.last_tick = (self.tick, np.array(qd, dtype=float), applied.copy())
        return TickDecision(applied, warnings, holds[0] if holds else None, ended)

    def _watch_saturation(self, warnings: List[str], hold: Callable[[str], None]) -> None:
        clipped = self.guard.clipped
        if not clipped.any():
            self.saturated_run = 0
            return
        self.counts['saturated_ticks'] += 1
        self.saturated_run += 1
        if self.saturated_run == 1:
            joints = [self.joint_names[i] for i in np.flatnonzero(clipped)]
            warnings.append(f'commanded torque saturated at {joints}')
        if self.saturated_run * self.period_s >= self.saturation_hold_s - 1e-12:
            joints = [self.joint_names[i] for i in np.flatnonzero(clipped)]
            hold(f'commanded torque saturated for {self.saturated_run} ticks in a row '
                 f'(joints {joints} at their peak torques)')

    def watch_velocity(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> Optional[str]:
        """
        Name a joint past its velocity limit, or one that ``tau`` would carry past it.

        ``tau`` (N m) is the torque about to be applied over this tick at (q, qd) (rad,
        rad/s). A joint faster than its limit, or whose predicted speed
        (``velocity_prediction``: after this tick, and until the hold entering within the
        rate limit from the next tick could take over) passes it. The measured acceleration
        of the last tick stands for the forces the drive does not know (the contact's
        among them), so the rule needs no contact force. None: every joint stays within.
        """
        limits = self.velocity_limits
        speed = np.abs(qd)
        if (speed > limits).any():
            i = int(np.argmax(speed / limits))
            return (f'{self.joint_names[i]} at {qd[i]:.3f} rad/s: beyond its velocity limit '
                    f'{limits[i]:.3f} rad/s')
        M, M_inv, g = self.dynamics.mass_gravity(q)
        last = self.last_tick
        qd_prev = tau_prev = None
        if last is not None and last[0] == self.tick - 1:
            qd_prev, tau_prev = last[1], last[2]
        qd_next, peak = velocity_prediction(M, M_inv, g, qd, qd_prev, tau_prev, tau,
                                            self.period_s,
                                            self.holder.time_constant, self.guard.max_step,
                                            self.guard.tau_max)
        if not (peak > limits).any():
            return None
        i = int(np.argmax(peak / limits))
        return (f'{self.joint_names[i]} at {qd[i]:.3f} rad/s would pass its velocity limit '
                f'{limits[i]:.3f} rad/s: {qd_next[i]:.3f} rad/s after this tick of torque, '
                f'{peak[i]:.3f} rad/s (magnitude) before the hold could stop it')

    def stepped(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """
        Move on to the next tick, the arm now at (q, qd); check the joint limits.

        Return the reason when a joint moving outward latched the hold.
        """
        self.tick += 1
        outward = self.outward_at_limit(q, qd)
        if outward is not None and self._latch(outward):
            return outward
        return None

    def outward_at_limit(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """
        Name a joint that the hold could not stop before its limit margin, or None.

        A joint moving outward (faster than OUTWARD_MIN_SPEED) whose stopping point under
        the hold, q + qd T_d, lies inside joint_limit_margin_rad of its limit (or beyond it).
        """
        margin = self.margin
        lower, upper = self.joint_lower + margin, self.joint_upper - margin
        stop = q + qd * self.holder.time_constant
        outward = (((stop < lower) & (qd < -OUTWARD_MIN_SPEED))
                   | ((stop > upper) & (qd > OUTWARD_MIN_SPEED)))
        if not outward.any():
            return None
        i = int(np.argmax(outward))
        limit = self.joint_lower[i] if stop[i] < lower[i] else self.joint_upper[i]
        return (f'{self.joint_names[i]} = {q[i]:.4f} rad moving outward at {qd[i]:.3f} rad/s '
                f'(the hold stops it near {stop[i]:.4f} rad): within {margin} rad of its limit '
                f'{limit:.4f} rad')

    def limit_clearance(self, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """
        Return (clearance, direction) per joint at positions q (rad).

        ``clearance``: rad from the nearer limit, inward positive (negative: past it);
        ``direction``: +1 when the lower limit is the nearer, -1 the upper (inward).
        """
        below, above = q - self.joint_lower, self.joint_upper - q
        lower_nearer = below <= above
        return np.where(lower_nearer, below, above), np.where(lower_nearer, 1.0, -1.0)

    def inside_margin(self, q: np.ndarray) -> Optional[str]:
        """Name a joint inside joint_limit_margin_rad of its limit (or past it), or None."""
        clearance, direction = self.limit_clearance(q)
        inside = clearance < self.margin
        if not inside.any():
            return None
        i = int(np.argmin(clearance))
        limit = self.joint_lower[i] if direction[i] > 0 else self.joint_upper[i]
        where = (f'{clearance[i]:.4f} rad from' if clearance[i] >= 0.0
                 else f'{-clearance[i]:.4f} rad past')
        return (f'{self.joint_names[i]} = {q[i]:.4f} rad is {where} its limit {limit:.4f} rad, '
                f'inside the {self.margin} rad margin')

    # ------------------------------------------------------------------ recovery
    def recover(self, q: np.ndarray, qd: np.ndarray) -> RecoverDecision:
        """
        Start a recovery from the limit margins at joint state (q, qd) (module docstring).

        Accepted only while holding, with no recovery running and the arm at rest (every
        joint below RESET_MAX_SPEED). Every joint closer to a limit than
        joint_limit_margin_rad + RECOVERY_HYSTERESIS_RAD moves inward at recovery_speed_rps;
        with none, there is nothing to do (success, no recovery).
        """
        if not self.holding:
            return RecoverDecision(False, 'recovery refused: not holding (a recovery moves '
                                          'the arm only in the hold)')
        if self.recovery is not None:
            return RecoverDecision(False, f'recovery refused: one is running already '
                                          f'({self.recovery_message})')
        if np.abs(qd).max() > RESET_MAX_SPEED:
            return RecoverDecision(False, f'recovery refused: joint speeds up to '
                                          f'{np.abs(qd).max():.3f} rad/s (limit '
                                          f'{RESET_MAX_SPEED} rad/s): the hold has not '
                                          'stopped the arm yet')
        clear = self.margin + RECOVERY_HYSTERESIS_RAD
        clearance, direction = self.limit_clearance(q)
        moving = clearance < clear
        if not moving.any():
            return RecoverDecision(True, f'nothing to recover: every joint is at least '
                                         f'{clear:.3f} rad inside its limits; /safety/reset '
                                         'leaves the hold')
        speed = self.recovery_speed
        expected = float((clear - clearance[moving]).max()) / speed + 3.0 * \
            self.holder.time_constant
        allowed = 2.0 * expected + RECOVERY_STALL_EXTRA_S
        moved = [self.joint_names[i] for i in np.flatnonzero(moving)]
        self.recovery = Recovery(np.where(moving, direction, 0.0),
                                 np.where(moving, np.nan, q), moved, self.tick,
                                 self.tick + int(np.ceil(allowed / self.period_s - 1e-9)))
        self.recovery_state = 'running'
        parts = ', '.join(f'{self.joint_names[i]} ' + (
            f'{clearance[i]:.4f} rad from' if clearance[i] >= 0.0 else
            f'{-clearance[i]:.4f} rad past') + ' its limit' for i in np.flatnonzero(moving))
        self.recovery_message = (f'recovery started at tick {self.tick}: moving {parts} '
                                 f'inward at {speed} rad/s to {clear:.3f} rad inside, the '
                                 f'other joints held (expected {expected:.2f} s, stalled '
                                 f'after {allowed:.2f} s)')
        return RecoverDecision(True, self.recovery_message, True)

    def recovery_torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """
        Return the torque of the hold at (q, qd) (N m), with a running recovery's motion.

        With a recovery, g(q) + C(q, qd) qd - M(q) (qd - qd_ref) / T_d: qd_ref is
        recovery_speed_rps inward on the joints the recovery still moves, and
        (q_held - q) / (RECOVERY_POSITION_TIME_FACTOR T_d) on the joints it holds (module
        docstring); without one the plain hold, the ``holder``'s g(q) - M(q) qd / T_d.
        """
        rec = self.recovery
        if rec is None:
            return self.holder.torque(q, qd)
        T_d = self.holder.time_constant
        back = (rec.held_at - q) / (RECOVERY_POSITION_TIME_FACTOR * T_d)
        reference = np.where(rec.direction != 0.0, rec.direction * self.recovery_speed,
                             np.nan_to_num(back))
        M, nonlinear = self.dynamics.mass_nonlinear(q, qd)
        return nonlinear - M @ (qd - reference) / T_d

    def _recovery_progress(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """Advance a running recovery at (q, qd); return its end when it ends now."""
        rec = self.recovery
        if rec is None:
            return None
        speed = np.abs(qd)
        top = RECOVERY_SPEED_TOLERANCE * self.recovery_speed
        if (speed > top).any():
            i = int(np.argmax(speed))
            return self._end_recovery('aborted', f'{self.joint_names[i]} at {qd[i]:.3f} rad/s, '
                                                 f'faster than {RECOVERY_SPEED_TOLERANCE} x '
                                                 f'recovery_speed_rps ({self.recovery_speed} '
                                                 'rad/s)')
        clear = self.margin + RECOVERY_HYSTERESIS_RAD
        clearance, _ = self.limit_clearance(q)
        rec.direction = np.where(clearance >= clear, 0.0, rec.direction)
        if not rec.direction.any() and speed.max() < RESET_MAX_SPEED:
            return self._end_recovery('done', f'every joint at least {clear:.3f} rad inside its '
                                              f'limits ({", ".join(rec.moved)} moved); '
                                              '/safety/reset leaves the hold')
        if self.tick >= rec.deadline_tick:
            i = int(np.argmax(np.where(rec.direction != 0.0, clear - clearance, -np.inf)))
            elapsed = (self.tick - rec.started_tick) * self.period_s
            return self._end_recovery('stalled', f'{self.joint_names[i]} still '
                                                 f'{clearance[i]:.4f} rad from its limit '
                                                 f'after {elapsed:.2f} s (to reach '
                                                 f'{clear:.3f} rad)')
        return None

    def _end_recovery(self, state: str, why: str) -> str:
        self.recovery = None
        self.recovery_state = state
        self.recovery_message = f'recovery {state} at tick {self.tick}: {why}; still holding'
        return self.recovery_message

    def _abort_recovery(self, why: str) -> Optional[str]:
        if self.recovery is None:
            return None
        return self._end_recovery('aborted', why)

    # ------------------------------------------------------------------ reset
    def reset_problem(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """Return why the hold cannot be left now, at joint state (q, qd), or None."""
        if self.recovery is not None:
            return f'a recovery is running ({self.recovery_message}): wait until it is done'
        age = self.timeout_ticks
        if self.last_request is not None and self.last_request[0] >= self.tick - age:
            return (f'hold requested at tick {self.last_request[0]} (within {age} ticks): '
                    f'{self.last_request[1]}')
        inside = self.inside_margin(q)
        if inside is not None:
            return (f'{inside}: call /safety/recover to move it inward at '
                    f'{self.recovery_speed} rad/s, then /safety/reset')
        outward = self.outward_at_limit(q, qd)
        if outward is not None:
            return outward
        if np.abs(qd).max() > RESET_MAX_SPEED:
            return (f'joint speeds up to {np.abs(qd).max():.3f} rad/s (limit '
                    f'{RESET_MAX_SPEED} rad/s): the hold has not stopped the arm yet')
        for topic, latest in self.latest.items():
            monitor = self.monitors[topic]
            if latest is None or latest[0] < self.tick - age:
                last = 'none' if latest is None else f'tick {latest[0]}'
                return (f'{topic}: no contribution within {age} ticks of tick {self.tick} '
                        f'(last: {last})')
            if monitor.consecutive > 0:
                return monitor.describe()
        return None

    def reset(self, q: np.ndarray, qd: np.ndarray) -> ResetDecision:
        """Leave the hold if ``reset_problem`` finds nothing; say why not otherwise."""
        if not self.holding:
            return ResetDecision(True, 'not holding')
        problem = self.reset_problem(q, qd)
        if problem is not None:
            return ResetDecision(False, f'reset refused, still holding ({self.reason}): '
                                        f'{problem}')
        reason = self.reason
        self.latch.reset()
        self.saturated_run = 0
        return ResetDecision(True, f'hold left at tick {self.tick} (it was: {reason})', True)
