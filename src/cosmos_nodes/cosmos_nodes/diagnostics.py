"""
A node's diagnostics and hold requests.

Its status on /diagnostics, the readiness line, callbacks that never raise, and requests
for the safe hold (docs/safety.md).
"""

from __future__ import annotations

import time
import traceback
from typing import Callable, Optional

from cosmos_nodes.topics import HOLD_REQUEST_TOPIC, STATUS_QOS
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node


class Throttle:
    """
    Say when a throttled log line is due: at most once per ``period_s`` (steady clock).

    rclpy's ``throttle_duration_sec`` finds the caller's file and line (inspect, realpath)
    before it looks at the time, on every call: under a flood of bad samples that took 8 %
    of a servo process. ``due()`` is checked first, and the logger is called only then.
    """

    def __init__(self, period_s: float):
        self.period_s = float(period_s)
        self._next = -float('inf')

    def is_due(self) -> bool:
        """Return whether a line may go out now (nothing is taken)."""
        return time.monotonic() >= self._next

    def due(self) -> bool:
        """Return whether a line may go out now, and if so take this period's one."""
        now = time.monotonic()
        if now < self._next:
            return False
        self._next = now + self.period_s
        return True


class Status:
    """Publishes this node's status on /diagnostics (diagnostic_msgs/DiagnosticArray)."""

    OK = DiagnosticStatus.OK
    WARN = DiagnosticStatus.WARN
    ERROR = DiagnosticStatus.ERROR

    def __init__(self, node: Node, hardware_id: str = ''):
        self._node = node
        self.hardware_id = hardware_id      # the robot's name
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', STATUS_QOS)
        self.level = self.OK
        self.message = 'starting'

    def report(self, level, message: str, **values) -> None:
        self.level, self.message = level, message
        status = DiagnosticStatus(level=level, name=self._node.get_name(), message=message,
                                  hardware_id=self.hardware_id)
        status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
        array = DiagnosticArray()
        array.header.stamp = self._node.get_clock().now().to_msg()
        array.status = [status]
        self._pub.publish(array)


def guarded(node: Node, status: Status, callback: Callable) -> Callable:
    """
    Wrap a callback: an exception is logged with its cause and reported, not raised.

    The process stays up; what the node then does (stop commanding) is the node's decision,
    through its ``on_callback_error`` method when it has one.
    """
    def wrapper(*args):
        try:
            return callback(*args)
        except Exception as err:  # noqa: BLE001 - a control node must not die on one sample
            node.get_logger().error(
                f'{callback.__name__} failed: {err!r}\n{traceback.format_exc()}')
            status.report(Status.ERROR, f'{callback.__name__} failed: {err!r}')
            handler = getattr(node, 'on_callback_error', None)
            if handler is not None:
                handler(err)
            return None
    wrapper.__name__ = getattr(callback, '__name__', 'callback')
    return wrapper


class ReadyLine:
    """
    Log one line, 'ready: ...', the first time the node has done its job.

    What a user waits for after `ros2 run` (README, 'Running nodes'): every node says when
    its first output went out, and the simulator when the graph is complete and ticking.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self.done = False

    def __call__(self, text: str) -> None:
        if not self.done:
            self.done = True
            self._node.get_logger().info(f'ready: {text}')


class HoldRequester:
    """
    Ask the drive for the safe hold: publishes on /safety/hold_request.

    DiagnosticStatus: level ERROR, name = this node, message = the reason. The same reason is
    logged once per run of requests (a persisting fault requests the hold every tick).
    """

    def __init__(self, node: Node, status: 'Status'):
        self._node = node
        self._status = status
        self._msg_type = DiagnosticStatus
        self._pub = node.create_publisher(DiagnosticStatus, HOLD_REQUEST_TOPIC, STATUS_QOS)
        self.last_reason: Optional[str] = None
        self.count = 0
        self._drop_log = Throttle(1.0)

    def request(self, reason: str) -> None:
        self.count += 1
        self._pub.publish(self._msg_type(level=self._msg_type.ERROR, name=self._node.get_name(),
                                         message=reason,
                                         hardware_id=self._status.hardware_id))
        if reason != self.last_reason:
            self._node.get_logger().error(f'hold requested: {reason}')
            self._status.report(Status.ERROR, f'hold requested: {reason}')
        self.last_reason = reason

    def clear(self) -> None:
        self.last_reason = None

    def drop(self, monitor, problem: str, label: str = '') -> None:
        """
        Drop a bad sample: log it (throttled), count it, report it on /diagnostics.

        ``monitor`` is the input's SampleMonitor; its max_consecutive bad samples in a row
        request the hold.
        """
        prefix = f'{label}: ' if label else ''
        if self._drop_log.due():
            self._node.get_logger().warning(f'{prefix}sample dropped: {problem}')
        too_many = monitor.bad(problem)
        self._status.report(Status.WARN, f'{prefix}bad sample dropped ({monitor.total} so '
                            f'far): {problem}')
        if too_many:
            self.request(monitor.describe())
