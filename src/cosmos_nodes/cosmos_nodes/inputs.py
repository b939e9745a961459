"""
The stamp and flood rules every reader of a control topic applies (pure: ticks and seconds).

Why (docs/safety.md, 'Stamps and floods'): a reader compares each sample's stamp with the
newest one it accepted, so that an old sample never replaces a newer one. If a sample
stamped far in the future were accepted, every later valid sample would "go backwards"
and be refused for ever: one message would take the graph out of service. So a sample may
become the reference only if its stamp is plausible against the receiver's own clock:

- ``ReceiverClock``: the receiver's simulated time in ticks, the tick of its newest
  accepted trigger (the joint state of tick k), advanced by the wall time since then at
  the servo rate (in real time and in the safe hold the simulator steps with the wall
  clock; in lockstep it only waits for the receiver, so the allowance only loosens).
- ``StampRule``: one input's stamps. A sample stamped before the input's newest accepted
  one goes backwards; one stamped more than ``lead`` ticks after the receiver's clock is
  ahead. Either is dropped before it changes anything, and never becomes the reference; a
  sample taken ahead of the receiver's newest trigger makes that trigger's tick the
  reference (``accept``'s cap), not its own, and a sample taken while the receiver has no
  clock yet (before its first trigger) is no reference at all: only a stamp judged against
  the clock can become one. ``lead`` is how far the input can legitimately run ahead of
  the receiver: one tick for what is computed from the same joint state (a wrench,
  coefficients, a raw reading, the joint state itself at a node the simulator waits for),
  a high-level period plus one tick for the dynamics node's joint states (it is off the
  tick's critical path: lockstep.coefficients_due) and the commander's coefficients.
- The trigger stream may jump ahead (a node whose clock was set by a late trigger, behind
  a simulator running with the wall clock: it is ahead by the difference of two latencies):
  a trigger refused as ahead is taken once CONFIRM_RUN triggers in a row, each 1 to
  ``lead`` ticks plus the wall time since the one before (at the servo rate) after it,
  have continued it, and only if it is at most MAX_JUMP_S ahead of the clock
  (``confirms``). Copies of one sample never advance; a single outlier followed by the
  stream where it was never continues it; a stamp far ahead (100 s, sec = 2^31 - 1) is
  never taken, however plausibly it advances; and a hostile run that is taken makes the
  genuine stream go backwards for MAX_JUMP_S at most: it is taken again after that.
- ``FloodGuard``: one input's budget of samples: ``burst`` at most, refilled by one per
  tick the receiver's clock advances and by the servo rate in wall time (a publisher sends
  one sample a tick, and re-sends of an unanswered tick come resend_period_s apart, far
  slower). A sample beyond the budget is excess: dropped and counted, not a bad sample, so
  a flood degrades the input while it lasts and leaves no fault behind.

``rearm()`` forgets the references (and refills the budget), not the clock: a node re-arms
its inputs when the safe hold starts and when it is left, so that no reference survives a
hold. After it a trigger may go back to any tick (a restarted simulator counts from 0)
but never beyond the clock, which goes on with the wall time through the hold: whatever
reference bad samples left, the hold they cause undoes it, and the next genuine trigger
sets the clock where the simulator is, so ``/safety/reset`` can leave the hold once good
samples flow. The first trigger a node ever takes sets its clock whatever its stamp (the
node knows nothing before it); a wrong one is undone the same way.
"""

from __future__ import annotations

from typing import Optional, Tuple

#: Triggers in a row that confirm a jump of the trigger stream ahead of the clock: the one
#: refused as ahead and two that continue it (module docstring). Two of them dropped cost a
#: lagging node two ticks, within the simulator's contribution timeout (4 ticks).
CONFIRM_RUN = 3
#: The farthest ahead of the clock a confirmed jump may be, s of simulated time: the
#: latency of the trigger that set the clock, less the latest's. Those of this graph are
#: milliseconds (UDP on the loopback; the shared-memory stalls of 0.16-2 s are why it is
#: not used: docs/safety.md, 'Kill and restart'); 0.5 s is 25 times the 4 ticks at 200 Hz
#: (20 ms) a node's answer may be late before the simulator holds.
MAX_JUMP_S = 0.5


class ReceiverClock:
    """
    A receiver's simulated time, in ticks (module docstring).

    :param period_s: the control period T, s (the shared servo rate's).
    """

    def __init__(self, period_s: float) -> None:
        if not period_s > 0.0:
            raise ValueError(f'period_s = {period_s!r}: must be > 0')
        self.period_s = float(period_s)
        self.tick: Optional[int] = None       # the newest accepted trigger's tick
        self.wall: float = 0.0                # wall time (s) when it was accepted

    def now(self, wall: float) -> Optional[float]:
        """Return the clock at wall time ``wall`` (s), in ticks; None before any trigger."""
        if self.tick is None:
            return None
        return self.tick + max(0.0, wall - self.wall) / self.period_s

    def take(self, tick: int, wall: float) -> None:
        """Take an accepted trigger of ``tick`` at wall time ``wall`` (s)."""
        self.tick, self.wall = int(tick), float(wall)


class StampRule:
    """
    The stamps of one input (module docstring): not backwards, not ahead of the clock.

    :param topic: the input's name, for the reasons.
    :param lead: how many ticks a sample may be stamped after the receiver's clock.
    :param period_s: the control period, s (the reasons give stamps in s).
    :param trigger: the input is the receiver's trigger: it sets the clock, may jump ahead
        when a run confirms it (``confirms``), and is its own reference without a cap.
    """

    def __init__(self, topic: str, lead: int, period_s: float, trigger: bool = False) -> None:
        if int(lead) < 0:
            raise ValueError(f'lead = {lead!r}: must be >= 0 ticks')
        self.topic = topic
        self.lead = int(lead)
        self.period_s = float(period_s)
        self.trigger = bool(trigger)
        self.reference: Optional[int] = None  # the newest accepted sample's tick
        # the run of triggers refused as ahead so far: (its length, last tick, its wall)
        self.run: Optional[Tuple[int, int, float]] = None

    def problem(self, tick: int, clock: Optional[float], wall: float = 0.0) -> Optional[str]:
        """
        Return why a sample stamped ``tick`` arriving at wall time ``wall`` (s) is refused.

        None: it may be accepted. ``clock``: the receiver's clock (ReceiverClock.now), None
        before its first trigger (then only the backwards rule applies, and ``accept``
        makes no reference of a sample that is not the trigger).
        """
        T = self.period_s
        if self.reference is not None and tick < self.reference:
            self.run = None
            return (f'{self.topic}: stamp {tick * T:.3f} s (tick {tick}) goes backwards (newest '
                    f'accepted: tick {self.reference})')
        if clock is not None and tick > clock + self.lead + 1e-6:   # 1e-6: rounding of now()
            if self.confirms(tick, clock, wall):
                return None         # the stream has jumped: a run has continued it
            return (f'{self.topic}: stamp {tick * T:.3f} s (tick {tick}) is ahead of this '
                    f"node's clock, tick {clock:.0f} (limit: {self.lead} tick"
                    f'{"s" if self.lead != 1 else ""} ahead)')
        self.run = None
        return None

    def confirms(self, tick: int, clock: float, wall: float) -> bool:
        """
        Note a sample ahead of ``clock``; return True when it completes a confirming run.

        A trigger continues the run when it is stamped 1 to ``lead`` ticks plus the wall
        time since the run's last one (at 1 / period_s) after it; otherwise it starts a run
        of its own. CONFIRM_RUN in a row confirm the jump. Inputs that are not the trigger
        never jump, nor does a trigger more than MAX_JUMP_S ahead of the clock.
        """
        if not self.trigger or tick > clock + MAX_JUMP_S / self.period_s:
            return False
        run = self.run
        if run is not None:
            length, last, since = run
            allowed = self.lead + max(0.0, wall - since) / self.period_s + 1e-6
            if 0 < tick - last <= allowed:
                if length + 1 >= CONFIRM_RUN:
                    return True
                self.run = (length + 1, int(tick), float(wall))
                return False
        self.run = (1, int(tick), float(wall))
        return False

    def accept(self, tick: int, cap: Optional[int] = None) -> None:
        """
        Take a sample of ``tick`` (after ``problem`` found none).

        The trigger becomes its own reference. Another input's reference is at most
        ``cap``, the receiver's newest trigger tick (ReceiverClock.tick): a sample stamped
        ahead of it (within ``lead``) is taken, but the reference stops at the tick the
        receiver is at, so a sample of the next tick that races in before this tick's own
        (from a second publisher) does not make this tick's own go backwards. With no cap
        (no trigger yet, no clock) it is no reference.
        """
        if self.trigger:
            self.reference = int(tick)
        elif cap is not None:
            self.reference = min(int(tick), int(cap))
        self.run = None

    def rearm(self) -> None:
        """Forget the reference: the next sample is judged against the clock only."""
        self.reference = self.run = None


def take_sample(rule: StampRule, clock: ReceiverClock, tick: int,
                wall: float) -> Optional[str]:
    """
    Judge one sample of ``rule``'s input stamped ``tick``, arriving at wall time ``wall``.

    None: taken (``StampRule.accept``, capped at the clock's trigger; a trigger sets the
    clock). Otherwise the problem, and nothing has changed but the run of samples ahead.
    """
    problem = rule.problem(tick, clock.now(wall), wall)
    if problem is None:
        rule.accept(tick, clock.tick)
        if rule.trigger:
            clock.take(tick, wall)
    return problem


class FloodGuard:
    """
    The sample budget of one input (module docstring).

    :param topic: the input's name, for the report.
    :param rate_hz: the wall-time refill, samples/s (the servo rate).
    :param burst: the budget's size, samples.
    """

    def __init__(self, topic: str, rate_hz: float, burst: int = 4) -> None:
        if not rate_hz > 0.0 or int(burst) < 1:
            raise ValueError(f'rate_hz = {rate_hz!r}, burst = {burst!r}: must be > 0 and >= 1')
        self.topic = topic
        self.rate_hz = float(rate_hz)
        self.burst = int(burst)
        self.tokens = float(self.burst)
        self.last_wall: Optional[float] = None
        self.last_clock: Optional[float] = None
        self.excess = 0               # samples dropped as excess so far
        self.reported = 0             # ... of which ``report`` has told

    def admit(self, clock: Optional[float], wall: float) -> bool:
        """
        Return True when a sample arriving now fits the budget (and take it from it).

        ``clock``: the receiver's clock in ticks (None: none yet); ``wall``: s.
        """
        refill = 0.0
        if self.last_wall is not None:
            refill += max(0.0, wall - self.last_wall) * self.rate_hz
        if clock is not None and self.last_clock is not None:
            refill += max(0.0, clock - self.last_clock)
        self.last_wall, self.last_clock = wall, clock
        self.tokens = min(float(self.burst), self.tokens + refill)
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        self.excess += 1
        return False

    def report(self) -> Optional[str]:
        """Return a line on the excess since the last report, or None when there is none."""
        new = self.excess - self.reported
        if new == 0:
            return None
        self.reported = self.excess
        return (f'{self.topic}: flood: {new} samples beyond the budget dropped ({self.excess} '
                f'so far; budget: one per tick, {self.rate_hz:g} per s of wall time, '
                f'bursts of {self.burst})')

    def rearm(self) -> None:
        """Refill the budget and forget the times."""
        self.tokens = float(self.burst)
        self.last_wall = self.last_clock = None


class SafetyFollower:
    """
    The simulator's safe hold as a node follows it on /safety/state ('state', 'holds').

    ``/safety/state`` keeps one sample (reliable, depth 1): a node cut off while the hold
    started (its host partitioned) can be sent the 'running' of the reset without ever
    getting the 'hold' before it. The count of holds in every sample shows it: a 'running'
    whose count is past the newest known means a whole hold went by unseen, and the node
    acts on its start and its end (``follow``). ``count`` is the newest count; a lower one
    is a restarted simulator, taken as it is. Coefficients stamped with a count before it
    (DynamicCoefficients.holds) were computed by a dynamics node that had not heard of the
    latest hold: its task may be the one the hold stopped (``predates``), and a servo uses
    none of them (docs/safety.md, 'A hold a node did not see').
    """

    def __init__(self) -> None:
        self.holding = False
        self.count = 0

    def follow(self, holding: bool, count: Optional[int]) -> list:
        """
        Take one /safety/state sample (``count``: its 'holds', None if it has none).

        Returns the changes to act on, in order: [True] the hold started, [False] it ended,
        [True, False] a whole hold missed, [] nothing new.
        """
        missed = (not holding and not self.holding and count is not None
                  and count > self.count)
        if count is not None:
            self.count = int(count)
        if missed:
            return [True, False]
        if holding != self.holding:
            self.holding = holding
            return [holding]
        return []

    def predates(self, holds: int) -> bool:
        """Return whether coefficients stamped with ``holds`` predate the latest hold."""
        return int(holds) < self.count
