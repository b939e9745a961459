"""
Slow work of a node off its executor's thread: one job at a time, its end a callback.

A node that must keep a rate (the task commander streams a reference at every dynamics
update) hands a slow computation (planning a Path of thousands of poses: seconds) to a
daemon thread; while it runs, a timer of the node on the steady clock (every POLL_S; not
the graph's clock, which may stand still) looks on the executor's thread whether it has
ended, and then runs the node's callback, which takes the finished job (``take``). A guard
condition triggered by the thread would be the direct way, but rclpy's EventsExecutor
(cosmos_nodes.runtime) refuses guard conditions ('Guard conditions not supported', rclpy
7.1.6). Meanwhile the node's other callbacks run as before: the work holds the GIL only
between the interpreter's switches (sys.getswitchinterval, 5 ms).
"""

from __future__ import annotations

from dataclasses import dataclass
import threading
from typing import Any, Callable, Optional

from rclpy.clock import Clock, ClockType

#: How often the executor's thread looks whether the work has ended, s (steady clock).
POLL_S = 0.005


@dataclass
class Job:
    """One piece of work: what it is for (``key``, e.g. the command), its result."""

    key: Any
    result: Any = None          # what the work returned, or the exception it raised
    done: bool = False


class Background:
    """One job at a time in a daemon thread; ``callback`` runs on the executor at its end."""

    def __init__(self, node, callback: Callable[[], None]) -> None:
        """Create the timer of ``node`` that runs ``callback`` (guard it) at a job's end."""
        self.job: Optional[Job] = None
        self.callback = callback
        self.timer = node.create_timer(POLL_S, self._poll,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.timer.cancel()

    @property
    def busy(self) -> bool:
        return self.job is not None

    def start(self, key, work: Callable, *args) -> None:
        """Run ``work(*args)`` in a thread of its own (ValueError: a job is running)."""
        if self.job is not None:
            raise ValueError(f'{self.job.key!r} is still being worked on')
        job = self.job = Job(key)
        threading.Thread(target=self._run, args=(job, work, args), daemon=True).start()
        self.timer.reset()

    def _run(self, job: Job, work: Callable, args) -> None:
        try:
            job.result = work(*args)
        except Exception as err:  # noqa: BLE001 - handed to the executor's thread (take)
            job.result = err
        job.done = True

    def _poll(self) -> None:
        if self.job is None or self.job.done:
            self.timer.cancel()
            if self.job is not None:
                self.callback()

    def take(self) -> Optional[Job]:
        """Return the finished job and forget it (None: none has finished)."""
        job = self.job
        if job is None or not job.done:
            return None
        self.job = None
        return job

    def forget(self) -> None:
        """Forget the job in progress: its result is dropped when it ends."""
        self.job = None


__all__ = ['Background', 'Job', 'POLL_S']
