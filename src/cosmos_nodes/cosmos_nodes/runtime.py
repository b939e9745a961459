"""
A node's process: scheduling, the executor, the spin loop, a clean exit.

SCHED_FIFO on request, rclpy's EventsExecutor, and Ctrl-C or SIGTERM ending the spin loop
without an exception (ros2/demos' main()).
"""

from __future__ import annotations

import os
import resource
import signal
import sys
from typing import Callable, Optional, Sequence

from cosmos_nodes.parameters import ParameterError
import rclpy
import rclpy.executors
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions


def set_realtime_priority(priority: int) -> Optional[str]:
    """
    Put every thread of this process under SCHED_FIFO at ``priority`` (0: leave as it is).

    Applied to each thread in /proc/self/task, so the middleware's receive threads (created
    with the node) are scheduled like the executor's: a real-time executor fed by a
    normal-priority receive thread would wait for it behind every other process. Returns
    None, or the reason it could not be done (the threads keep their scheduling).
    """
    def every_thread(policy: int, value: int) -> None:
        for tid in os.listdir('/proc/self/task'):
            try:
                os.sched_setscheduler(int(tid), policy, os.sched_param(value))
            except ProcessLookupError:
                pass            # a thread that has just ended

    if priority <= 0:
        return None
    try:
        every_thread(os.SCHED_FIFO, priority)
    except OSError as err:
        every_thread(os.SCHED_OTHER, 0)     # none left half-way
        return (f"parameter 'realtime_priority' = {priority}: SCHED_FIFO refused ({err}); it "
                'needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least this priority (limit '
                f'{_rtprio_limit()}); running on the normal scheduler')
    return None


def _rtprio_limit() -> str:
    soft, _ = resource.getrlimit(resource.RLIMIT_RTPRIO)
    return 'unlimited' if soft == resource.RLIM_INFINITY else str(soft)


def make_executor():
    """
    Return the executor that spins a COSMOS node (environment variable COSMOS_EXECUTOR).

    'events' (default): rclpy.experimental.EventsExecutor, whose dispatch is C++; 'single':
    rclpy's SingleThreadedExecutor, which rebuilds its wait set in Python on every callback
    and so costs several times more CPU per message (scripts/benchmark measures both).
    """
    choice = os.environ.get('COSMOS_EXECUTOR', 'events')
    if choice == 'events':
        return EventsExecutor()
    if choice == 'single':
        return rclpy.executors.SingleThreadedExecutor()
    raise ValueError(f"COSMOS_EXECUTOR = {choice!r}: must be 'events' or 'single'")


class _StopRequest:
    """Set by SIGINT / SIGTERM; the spin loop ends at its next turn (no exception raised)."""

    def __init__(self) -> None:
        self.signal = None

    def __call__(self, signum, frame) -> None:
        self.signal = signum


def spin(executor, stop: Optional[_StopRequest] = None) -> None:
    """
    Spin ``executor`` until its context shuts down or ``stop`` is set (Ctrl-C).

    spin_once with a finite timeout: in these wheels (rclpy 7.1.6) EventsExecutor.spin() and
    spin_once() without a timeout busy-wait without running any callback.
    """
    while executor.context.ok() and (stop is None or stop.signal is None):
        executor.spin_once(timeout_sec=0.1)


def run_node(factory: Callable[[], Node], args=None) -> None:
    """ros2/demos main() for one node: ``run_nodes([factory], args)``."""
    run_nodes([factory], args)


def run_nodes(factories: Sequence[Callable[[], Node]], args=None) -> None:
    """
    ros2/demos main(): init, spin, clean shutdown on Ctrl-C or external shutdown.

    The nodes are built in order and spun together by one ``make_executor()`` (composition:
    several nodes in one process, each unchanged, talking over the same topics). A
    ParameterError at construction is printed as one clear line and exits with status 2 (the
    nodes built before it are destroyed). The process takes the largest realtime_priority
    any of its nodes asks for (one process, one scheduling class). On Ctrl-C every node's
    on_shutdown() runs, in order.
    """
    # rclpy's own SIGINT handler would shut the context down before the node could send its
    # last message, and a KeyboardInterrupt raised inside a callback is logged as a fatal
    # error with a traceback. Instead SIGINT / SIGTERM set a flag, the spin loop ends, and the
    # node's on_shutdown() (simulator: latch the hold; servos: request it) still publishes.
    stop = _StopRequest()
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    try:
        for factory in factories:
            nodes.append(factory())
        priority = max(getattr(n, 'params', {}).get('realtime_priority', 0) for n in nodes)
        problem = set_realtime_priority(priority)
        if problem is not None:
            nodes[0].get_logger().warning(problem)
        executor = make_executor()
        for node in nodes:
            executor.add_node(node)
        spin(executor, stop)
        if stop.signal is not None:
            for node in nodes:
                handler = getattr(node, 'on_shutdown', None)
                if handler is not None and rclpy.ok():
                    handler()
    except ParameterError as err:
        print(f'error: {err}', file=sys.stderr)
        for node in nodes:
            node.destroy_node()
        nodes = []
        rclpy.try_shutdown()
        sys.exit(2)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def lint_tests_first(items: list) -> None:
    """
    Sort pytest's collected items so that the lint tests (marker ``linter``) run first.

    flake8 forks worker processes; a fork of a process whose rclpy and middleware threads
    run copies the locks they hold, and a worker can hang on one of them. A test package
    whose tests start rclpy calls this from its conftest's pytest_collection_modifyitems.
    """
    items.sort(key=lambda item: item.get_closest_marker('linter') is None)
