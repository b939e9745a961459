"""
scripts/watch: the graph's status, redrawn in the terminal four times a second.

    scripts/watch [--period 0.25] [--history 10]

What `scripts/task_spec status` prints (cosmos_commander.graph_status), kept current with
the `rich` terminal library: the safety state first (in red, with its reason and how to
leave it, while the simulator holds), the task in force and the tip's position error, the
sensed and desired force along each force direction with a line of the last --history
seconds of sensed force, and each stream's rate and the age of its last message. Ctrl-C
ends it (exit status 0).
"""

from __future__ import annotations

import argparse
from collections import deque
import signal
import sys
import time
from typing import Deque, List, Optional, Tuple

from cosmos_commander.graph_status import describe, Listener
import rclpy
from rclpy.signals import SignalHandlerOptions
from rich.console import Group
from rich.live import Live
from rich.panel import Panel
from rich.text import Text

#: The characters of the force line, low to high.
BARS = '▁▂▃▄▅▆▇█'


def sparkline(values, low: float, high: float, width: int = 40) -> str:
    """Return the last ``width`` values as a line of bars between ``low`` and ``high``."""
    values = list(values)[-width:]
    if not values:
        return ''
    span = max(high - low, 1e-9)
    top = len(BARS) - 1
    return ''.join(BARS[min(top, max(0, int(round((v - low) / span * top))))] for v in values)


def render(status, history: Deque[Tuple[float, float, float]]):
    """Return the rich renderable of one status and the force history."""
    lines = describe(status)
    parts: List = []
    safety = lines[0]
    if status.holding:
        parts.append(Panel(Text(safety, style='bold white on red'), title='SAFE HOLD'))
    else:
        parts.append(Text(safety, style='bold green' if status.holding is False else 'yellow'))
    for line in lines[1:]:
        style = 'red' if line.rstrip().endswith('SILENT') else None
        parts.append(Text(line, style=style))
    if history:
        sensed = [h[1] for h in history]
        desired = history[-1][2]
        low = min(min(sensed), desired, 0.0)
        high = max(max(sensed), desired, 1e-3)
        parts.append(Text(f'sensed force, last {history[-1][0] - history[0][0]:.0f} s '
                          f'({low:.1f} .. {high:.1f} N): {sparkline(sensed, low, high)}'))
    return Group(*parts)


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(prog='watch', description=__doc__.split('\n\n')[0])
    parser.add_argument('--period', type=float, default=0.25,
                        help='seconds between redraws, listening meanwhile (default 0.25)')
    parser.add_argument('--history', type=float, default=10.0,
                        help='seconds of force shown in the line (default 10)')
    args = parser.parse_args(argv)
    for name in ('period', 'history'):
        value = getattr(args, name)
        if not 0.05 <= value <= 600.0:
            parser.error(f'--{name} = {value}: must be in [0.05, 600] s')

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('watch')
    listener = Listener(node, window_s=1.0)
    history: Deque[Tuple[float, float, float]] = deque()

    # Ctrl-C / SIGTERM set a flag that the loop reads: an exception raised by the signal
    # inside rclpy's take of a message comes out as a RuntimeError, not KeyboardInterrupt.
    stop = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.append(True))

    def spin(seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end and not stop:
            rclpy.spin_once(node, timeout_sec=0.02)
    try:
        listener.wait_matched(spin, 5.0)
        with Live(refresh_per_second=max(1.0, 1.0 / args.period), transient=False) as live:
            while not stop:
                spin(args.period)
                status = listener.status()
                forces = status.force_along_directions()
                now = time.monotonic()
                if forces:
                    history.append((now, forces[0][1], forces[0][2]))
                while history and now - history[0][0] > args.history:
                    history.popleft()
                live.update(render(status, history))
        return 0
    finally:
        listener.destroy()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
