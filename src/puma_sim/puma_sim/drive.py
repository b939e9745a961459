"""
The drive's safety rule: what torque the simulated PUMA gets, tick by tick, and when it holds.

The simulator stands where a robot's drive would (README, 'Safety: the safe hold'). This
module is that drive's state machine, pure (numpy and cosmos_control.safety; no rclpy, no
message types): puma_sim_node turns messages into arrays, ticks and strings, calls
``Drive`` per contribution, per tick and per reset request, and publishes what it returns.

The safe hold, g(q) - M(q) qd / T_d (the ``holder``, e.g. cosmos_control.HoldController),
replaces the commanded torque when any of these happens, and stays latched with its first
reason (HoldLatch) until ``reset`` succeeds:

- a hold request from any node (``request_hold``);
- a contribution whose torque is not finite or whose stamp is stale (going backwards, or
  older than contribution_timeout_ticks); max_bad_samples in a row from one topic with
  wrong names or length or a stamp ahead of the drive's tick (each bad one is dropped and
  counted, SampleMonitor);
- a contribution missing: in real time, none newer than contribution_timeout_ticks ticks;
  in lockstep, no complete tick for lockstep_timeout_s of wall time (``lockstep_stalled``);
- the commanded torque saturated for saturation_hold_s in a row;
- a joint moving outward that the hold would stop (q + qd T_d) within
  joint_limit_margin_rad of its limit, or past it.

Every applied torque, commanded or hold, goes through one TorqueGuard: finite, within the
peak torques and within the rate limit of the last one, so the torque moves into and out
of the hold within that rate. ``reset`` leaves the hold only when every contribution is
fresh and valid, no hold was requested in the last contribution_timeout_ticks ticks, no
joint is moving outward inside its margin and every joint is below RESET_MAX_SPEED.

Ticks: tick k is simulated time k T (T = period_s). ``tick`` is the tick whose torque is
being decided; ``stepped`` moves on to the next. Units N m, rad, rad/s, s.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from cosmos_control.safety import HoldLatch, SampleMonitor, TorqueGuard
import numpy as np

#: rad/s: the arm must be (nearly) at rest to leave the hold (every joint below it).
RESET_MAX_SPEED = 0.1
#: rad/s: a joint counts as moving outward (towards a limit) above this speed.
OUTWARD_MIN_SPEED = 0.05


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
    """

    torque: np.ndarray
    warnings: List[str] = field(default_factory=list)
    hold: Optional[str] = None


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
    """

    def __init__(self, sources: Sequence[str], joint_names: Sequence[str], joint_lower,
                 joint_upper, torque_limits, torque_rate_limit, period_s: float, holder, *,
                 lockstep: bool, contribution_timeout_ticks: int, max_bad_samples: int,
                 saturation_hold_s: float, joint_limit_margin_rad: float,
                 lockstep_timeout_s: float) -> None:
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
        self.latch = HoldLatch()
        self.monitors: Dict[str, SampleMonitor] = {
            t: SampleMonitor(t, max_bad_samples) for t in self.sources}
        #: topic -> (tick, effort (n,)) of its latest accepted contribution, or None
        self.latest: Dict[str, Optional[Tuple[int, np.ndarray]]] = dict.fromkeys(self.sources)
        self.tick = 0
        self.saturated_run = 0
        self.last_request: Optional[Tuple[int, str]] = None   # (tick, 'who: reason')
        self.counts = {'saturated_ticks': 0, 'rate_limited_ticks': 0}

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
        """Latch the hold with ``reason``; True when this call started it."""
        return self.latch.trip(reason)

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
        """Return the counters of /safety/state: state, tick, holds, counts, bad samples."""
        values = {'state': 'hold' if self.holding else 'running', 'tick': self.tick,
                  'holds': self.latch.count, **self.counts}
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
            if hold is not None and not self.hold(hold):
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
        a wrong size or a stamp ahead of the drive count towards max_bad_samples.
        """
        if list(names) != self.joint_names:
            return f'name = {list(names)}: expected {self.joint_names}', False
        n = len(self.joint_names)
        if effort.shape != (n,):
            return f'effort has {effort.size} values: expected {n}', False
        if not np.isfinite(effort).all():
            return f'effort = {effort.tolist()}: not finite', True
        if latest is not None and tick == latest[0]:
            return None     # a repeat of the accepted tick
        if latest is not None and tick < latest[0]:
            return (f'stamp of tick {tick} goes backwards (last accepted tick {latest[0]})',
                    True)
        if tick > self.tick:
            return f'stamp of tick {tick} is ahead of the simulator (tick {self.tick})', False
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
        return reason if self.hold(reason) else None

    # ------------------------------------------------------------------ ticks
    def command(self, q: np.ndarray, qd: np.ndarray) -> TickDecision:
        """
        Return the torque to apply over the current tick, at joint state (q, qd).

        The command is the sum of the contributions: in lockstep those of this tick (all of
        them; when one is missing, or while holding, the hold), in real time the latest of
        each (a topic without one for more than contribution_timeout_ticks ticks, or
        without any after tick 0, latches the hold). The command is guarded and watched
        for saturation; while holding, the hold is guarded instead.
        """
        holds: List[str] = []

        def hold(reason: str) -> None:
            if self.hold(reason):
                holds.append(reason)

        tau = None
        if self.lockstep:
            if self.complete():
                tau = sum(v[1] for v in self.latest.values())
        else:
            tau = np.zeros(len(self.joint_names))
            age = self.timeout_ticks
            for topic, v in self.latest.items():
                if v is None:
                    if self.tick > 0:
                        hold(f'{topic}: no contribution yet at tick {self.tick}')
                    continue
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
            if self.holding:
                guard.last = previous   # this tick's torque is the hold's, limited once
        if tau is None or self.holding:
            applied = guard.limit(self.holder.torque(q, qd))
        if guard.rate_limited.any():
            self.counts['rate_limited_ticks'] += 1
        return TickDecision(applied, warnings, holds[0] if holds else None)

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

    def stepped(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """
        Move on to the next tick, the arm now at (q, qd); check the joint limits.

        Return the reason when a joint moving outward latched the hold.
        """
        self.tick += 1
        outward = self.outward_at_limit(q, qd)
        if outward is not None and self.hold(outward):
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

    # ------------------------------------------------------------------ reset
    def reset_problem(self, q: np.ndarray, qd: np.ndarray) -> Optional[str]:
        """Return why the hold cannot be left now, at joint state (q, qd), or None."""
        age = self.timeout_ticks
        if self.last_request is not None and self.last_request[0] >= self.tick - age:
            return (f'hold requested at tick {self.last_request[0]} (within {age} ticks): '
                    f'{self.last_request[1]}')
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
