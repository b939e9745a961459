"""
When the simulator steps, re-sends and reports, by the wall clock: its rules beside the drive's.

puma_sim_node keeps the timers and publishes; puma_sim.drive.Drive decides the torque and the
hold. What is left is decided here, pure (no ROS), from the drive's state and wall times
(s, time.monotonic) the node passes in:

- ``Pacer.watchdog``: in lockstep, tick 0 waiting for the first contributions (reported
  once a second), a stalled graph (Drive.lockstep_stalled) and an unanswered tick to send
  again (resend_period_s);
- ``Pacer.realtime_waits``: real time starts once every contribution has answered tick 0;
- ``Pacer.counts_due`` and ``realtime_counts``: the real-time counts, once a simulated
  second;
- ``latch_hold``: a hold asked for from outside the drive's rules, and the recovery it ends;
- ``missing_mask``: the contributions a stepped tick lacked (the timing record's);
- ``read_contribution``: what the drive judges of one contribution sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Tuple

from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.wire import read_joint_state
import numpy as np
from puma_sim.drive import Drive

#: s of wall time between two reports of tick 0 still waiting for its contributions
WAITING_REPORT_S = 1.0


@dataclass
class Watch:
    """
    What one watchdog look found.

    - ``waiting``: at tick 0, the contributions not heard yet, when it is time to say so
      (None otherwise);
    - ``stalled``: the reason when this look latched the hold (lockstep stalled), or None;
    - ``resend``: the current tick's state is to be published again.
    """

    waiting: Optional[List[str]] = None
    stalled: Optional[str] = None
    resend: bool = False


class Pacer:
    """
    The simulator's wall-clock bookkeeping: the last progress and the last publish.

    :param drive: the drive whose tick and contributions are paced.
    :param resend_period_s: wall time after which an unanswered tick is sent again, s.
    :param rate_hz: the servo rate (ticks per simulated second).
    :param now: the wall time at the start, s.
    """

    def __init__(self, drive: Drive, resend_period_s: float, rate_hz: float,
                 now: float) -> None:
        self.drive = drive
        self.resend_period_s = float(resend_period_s)
        self.ticks_per_second = max(1, round(rate_hz))
        self.last_progress = now      # wall time of the last step or reset (or report)
        self.last_sent = 0.0          # wall time of the last publish of the state

    def progressed(self, now: float) -> None:
        """Note a step or a reset at wall time ``now``."""
        self.last_progress = now

    def sent(self, now: float) -> None:
        """Note a publish of the state at wall time ``now``."""
        self.last_sent = now

    def watchdog(self, now: float) -> Watch:
        """
        Look at the graph at wall time ``now`` (the lockstep watchdog's timer).

        At tick 0 (the other nodes may still be loading) say every WAITING_REPORT_S what
        is awaited; later, latch the hold when no tick has completed for the drive's
        lockstep_timeout_s. Not holding, re-send the state after resend_period_s.
        """
        drive, watch = self.drive, Watch()
        if drive.tick == 0:
            if now - self.last_progress > WAITING_REPORT_S:
                watch.waiting = drive.unheard()
                self.last_progress = now
        else:
            watch.stalled = drive.lockstep_stalled(now - self.last_progress)
        watch.resend = now - self.last_sent > self.resend_period_s and not drive.holding
        return watch

    def realtime_waits(self) -> bool:
        """Return True while real time waits at tick 0 for a contribution not heard yet."""
        drive = self.drive
        return drive.tick == 0 and bool(drive.unheard()) and not drive.holding

    def counts_due(self) -> bool:
        """Return True on a whole simulated second (the real-time counts' report)."""
        return self.drive.tick % self.ticks_per_second == 0


def realtime_counts(drive: Drive) -> dict:
    """Return the real-time counts of /diagnostics: ticks, and late ticks per topic."""
    out = {'realtime_ticks': drive.realtime_ticks}
    out.update({f'late_ticks {topic}': n for topic, n in drive.late_ticks.items()})
    return out


def latch_hold(drive: Drive, reason: str, request: bool = False
               ) -> Tuple[Optional[str], Optional[str]]:
    """
    Latch the hold from outside the drive's rules; return (hold started, recovery ended).

    ``request``: a node's hold request ('who: reason', Drive.request_hold), else an
    exception or a shutdown (Drive.hold). The first is the reason when this call started
    the hold; the second, when it did not but ended a running recovery, what became of
    it (Drive.recovery_message). Both None: already holding, nothing changed.
    """
    recovering = drive.recovering
    if request:
        started = drive.request_hold(reason)
    else:
        started = reason if drive.hold(reason) else None
    if started is not None:
        return started, None
    if recovering and not drive.recovering:
        return None, drive.recovery_message
    return None, None


def missing_mask(drive: Drive) -> int:
    """Return the contributions the current tick lacks as bits (bit i: the i-th source)."""
    return sum(1 << i for i, v in enumerate(drive.latest.values())
               if v is None or v[0] != drive.tick)


def read_contribution(msg, period_ns: int, tick: int, problem: Optional[str] = None
                      ) -> Tuple[Tuple[str, ...], np.ndarray, int]:
    """
    Return (names, effort N m, tick) of a contribution: serialized bytes or a JointState.

    Bytes no JointState publisher writes, or a sample refused by its size (``problem``,
    cosmos_nodes.bounds: not read), are a bad sample like a wrong one: a name saying why,
    no effort, the current ``tick`` (the drive drops and counts it).
    """
    try:
        if problem is not None:
            raise ValueError(problem)
        msg = read_joint_state(msg)
        return (msg.name, np.asarray(msg.effort, dtype=float),
                int(round(stamp_to_ns(msg.header.stamp) / period_ns)))
    except ValueError as err:
        return (f'(unreadable: {err})',), np.zeros(0), tick
