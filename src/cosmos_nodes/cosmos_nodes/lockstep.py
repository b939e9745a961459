"""
Simulated-time ticks and the lockstep rules every node that answers ticks follows.

Pure Python (no rclpy, no message types: a stamp is anything with ``sec`` and ``nanosec``).

Time: every control message is stamped with the simulated time of the joint state it
belongs to, t_k = k T (T = 1 / servo_rate_hz); the integer k is the control tick. In
lockstep the simulator publishes tick k and steps only when every contribution for k has
come; a node answers tick k only with inputs of tick k (the coefficients: of the last
high-level update before k, ``coefficients_due``), so what the graph computes from its ticks
is the same on a slow or a loaded machine (a task specification is bound to no tick: it
takes effect at the first dynamics update after it arrives; an experiment that paces
lockstep holds it while its specification is decided: docs/deployment.md). A tick nobody
answered is published again after resend_period_s, and every node answers a re-sent tick
again with the same answer (``TickAnswers``): a lost sample delays a tick and changes
nothing in the result (docs/design.md, 'Lockstep and QoS').
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, Optional

#: Coefficient messages a servo keeps by tick: the ones in use (coefficients_due), those of
#: the update that may already be there, one spare.
COEFFICIENT_HISTORY = 3


def stamp_to_ns(stamp) -> int:
    """Return a builtin_interfaces/Time as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int, stamp) -> None:
    """Fill a builtin_interfaces/Time in place from integer nanoseconds."""
    stamp.sec = int(ns // 1_000_000_000)
    stamp.nanosec = int(ns % 1_000_000_000)


def tick_of(stamp, period_ns: int) -> int:
    """Return the control tick k of a stamp t_k = k * period."""
    return int(round(stamp_to_ns(stamp) / period_ns))


def decimation(values: Dict[str, Any]) -> int:
    """Return the control ticks per high-level (dynamics) update of the rate parameters."""
    return int(round(values['servo_rate_hz'] / values['dynamics_rate_hz']))


def period_ns(values: Dict[str, Any]) -> int:
    """Return the control period of the rate parameters in integer nanoseconds."""
    return int(round(1e9 / values['servo_rate_hz']))


def coefficients_due(tick: int, decimation: int) -> int:
    """
    Return the tick whose coefficients the servos use to answer ``tick`` (lockstep).

    The dynamics node computes coefficients from the joint state of every ``decimation``-th
    tick; the servos take them from the NEXT tick on, up to and including the next update's
    tick: tick k uses those of the last update tick before k (tick 0 those of tick 0). As in
    COSMOS (section 5), where the high-level processor's result reaches the servos after it
    has been computed, the dynamics node is never on a tick's critical path: its
    computation overlaps the sensor and servo work of the same tick.
    """
    return 0 if tick <= 0 else decimation * ((tick - 1) // decimation)


class CoefficientHistory:
    """
    The coefficients a servo keeps, by the tick they belong to (oldest first).

    ``add(tick, item)`` keeps ``item`` for ``tick`` and drops what it supersedes: a repeat of
    the tick, or ticks after it (a restarted dynamics node starts again from an earlier
    tick), then the oldest beyond ``size`` (COEFFICIENT_HISTORY: those in use, those of the
    update that may already be there, one spare). Iterating gives the ticks, as
    ``pick_coefficients`` and ``choose_inputs`` take them.
    """

    def __init__(self, size: int = COEFFICIENT_HISTORY) -> None:
        self.size = int(size)
        self._items: Dict[int, Any] = {}      # insertion order is tick order

    def add(self, tick: int, item: Any) -> None:
        for old in [k for k in self._items if k >= tick]:
            del self._items[old]
        self._items[tick] = item
        while len(self._items) > self.size:
            del self._items[next(iter(self._items))]

    def __getitem__(self, tick: int) -> Any:
        return self._items[tick]

    def __contains__(self, tick: int) -> bool:
        return tick in self._items

    def __iter__(self):
        return iter(list(self._items))

    def clear(self) -> None:
        """Forget every item (the safe hold started: none is used after it)."""
        self._items.clear()

    def __len__(self) -> int:
        return len(self._items)


class TickAnswers:
    """
    Answer each tick once; answer a re-sent tick again, with the same answer.

    ``see(tick)`` when the tick's trigger arrives (the joint state of tick k); it tells a
    re-send (the same tick again) and counts them. ``record(tick, answer)`` once the answer
    is out; ``due(tick)`` says whether it still has to be computed, ``answer`` is the one to
    publish again for a re-sent tick.
    """

    def __init__(self) -> None:
        self.seen: Optional[int] = None       # the tick of the latest trigger
        self.resends = 0                      # times ``seen`` has come again
        self.tick: Optional[int] = None       # the tick answered last
        self.answer: Any = None

    def see(self, tick: int) -> bool:
        """Note the trigger of ``tick``; return True when it repeats the one before."""
        repeat = tick == self.seen
        self.resends = self.resends + 1 if repeat else 0
        self.seen = tick
        return repeat

    def due(self, tick: int) -> bool:
        """Return True while ``tick`` has not been answered."""
        return tick != self.tick

    def record(self, tick: int, answer: Any) -> None:
        """Keep the answer of ``tick`` (to publish again when the tick is re-sent)."""
        self.tick, self.answer = tick, answer


def pick_coefficients(due: int, ticks: Iterable[int]) -> int:
    """
    Return the tick of the coefficients to use: ``due``, else the newest before it.

    ``ticks`` are the ticks of the coefficients kept (oldest first, at least one); with none
    before ``due`` (a dynamics node that restarted ahead), the newest.
    """
    ticks = list(ticks)
    if due in ticks:
        return due
    older = [k for k in ticks if k < due]
    return older[-1] if older else ticks[-1]


def choose_inputs(tick: int, wrench_tick: int, coefficient_ticks: Iterable[int],
                  decimation: int, lockstep: bool, resends: int,
                  missing_input_resends: int) -> Optional[int]:
    """
    Return the tick of the coefficients a servo answers ``tick`` with, or None: wait.

    Lockstep: the exact inputs, the wrench of ``tick`` and the coefficients due for it
    (``coefficients_due``); when the simulator has re-sent the tick ``resends`` >=
    ``missing_input_resends`` times and an input is still missing, the tick is answered
    with what is there (the caller counts the missing input and checks its age). A wrench
    stamped after ``tick`` means the tick is stale: wait for the next trigger.
    Real time: the wrench of ``tick`` is awaited while it is on its way (the latest one is
    of the tick before); an older one means the sensor is late or gone, and the tick is
    answered with the newest coefficients at once.
    """
    ticks = list(coefficient_ticks)
    if lockstep:
        due = coefficients_due(tick, decimation)
        chosen = pick_coefficients(due, ticks)
        exact = chosen == due and wrench_tick == tick
        if not exact and (wrench_tick > tick or resends < missing_input_resends):
            return None
        return chosen
    if wrench_tick == tick - 1:
        return None
    return ticks[-1]
