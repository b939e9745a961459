"""
One hop's delivery time: a bare rclpy ping-pong of two processes, nothing computed.

The ping end publishes the tick's joint states (a JointState of the PUMA's six joints, as
bytes, as the simulator sends them) on /hop/ping with the graph's QoS (CONTROL_QOS); the
pong end publishes the same bytes back on /hop/pong from inside its callback; the ping end
takes the round trip from its publish to the reply's arrival (CLOCK_MONOTONIC, in the ping
process alone) and sends the next one from inside its callback. Half a round trip is one
hop: a delivery from one process's publish to another's callback, executor included.

The two ends run in whatever network the caller puts them in: both on the loopback
interface, or on two hosts (cosmos_bringup.hosts); scripts/benchmark --hosts runs both.
A reply lost (the QoS is best effort, as the graph's) is sent again after --resend.

``python -m cosmos_benchmark.bench_hop pong`` runs until SIGINT;
``python -m cosmos_benchmark.bench_hop ping --warmup W --seconds S --out FILE`` waits for
the pong end, warms up W s, measures S s, writes its JSON to FILE and exits.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from cosmos_description import load_robot
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.runtime import make_executor, spin
from cosmos_nodes.topics import CONTROL_QOS
from cosmos_nodes.wire import JointStateWriter, read_joint_state
import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

PING, PONG = '/hop/ping', '/hop/pong'
PERCENTILES = (50, 99, 99.9)


class PongNode(Node):
    """Send every ping back, from inside its callback."""

    def __init__(self):
        super().__init__('hop_pong')
        self.pub = self.create_publisher(JointState, PONG, CONTROL_QOS)
        self.create_subscription(JointState, PING, self.pub.publish, CONTROL_QOS, raw=True)


class PingNode(Node):
    """Send a ping, take its round trip when the reply comes, send the next one."""

    def __init__(self, warmup: float, seconds: float, resend: float, timeout: float):
        super().__init__('hop_ping')
        self.writer = JointStateWriter(load_robot().arm_joints)
        self.q = np.linspace(0.1, 0.6, 6).tolist()
        self.pub = self.create_publisher(JointState, PING, CONTROL_QOS)
        self.create_subscription(JointState, PONG, self.on_pong, CONTROL_QOS, raw=True)
        self.warmup, self.seconds, self.resend, self.timeout = warmup, seconds, resend, timeout
        self.created = time.monotonic()
        self.start = None        # when the pong end was matched both ways
        self.seq = 0
        self.sent_ns = 0
        self.rtt_ns = []
        self.resent = 0
        self.done = None         # the result, when measured
        self.create_timer(0.005, self.watch)

    def send(self) -> None:
        self.sent_ns = time.monotonic_ns()
        self.pub.publish(self.writer.write(self.seq, self.q, self.q, self.q))

    def on_pong(self, data: bytes) -> None:
        now = time.monotonic_ns()
        if stamp_to_ns(read_joint_state(data).header.stamp) != self.seq or self.done is not None:
            return      # a late reply to a ping sent again
        elapsed = now * 1e-9 - self.start
        if elapsed >= self.warmup:
            if elapsed >= self.warmup + self.seconds:
                self.finish()
                return
            self.rtt_ns.append(now - self.sent_ns)
        self.seq += 1
        self.send()

    def watch(self) -> None:
        now = time.monotonic()
        if self.start is None:
            if self.pub.get_subscription_count() and self.count_publishers(PONG):
                self.start = now
                self.send()
            elif now - self.created > self.timeout:
                self.done = {'error': f'no pong end after {self.timeout:g} s'}
            return
        if self.done is None and now - self.sent_ns * 1e-9 > self.resend:
            self.resent += 1
            self.send()

    def finish(self) -> None:
        rtt = np.array(self.rtt_ns, dtype=float) * 1e-6
        keys = [f'p{p:g}' for p in PERCENTILES]
        stats = dict(zip(keys, np.percentile(rtt, PERCENTILES))) if rtt.size else {}
        self.done = {
            'round_trips': int(rtt.size), 'round_trips_per_s': round(rtt.size / self.seconds, 1),
            'round_trip_ms': {k: round(float(v), 4) for k, v in stats.items()},
            'hop_ms': {k: round(float(v) / 2, 4) for k, v in stats.items()},
            'resent': self.resent, 'window_s': self.seconds}


def main(argv=None) -> int:
    """Run one end: pong until SIGINT, or ping until measured (its JSON to --out)."""
    parser = argparse.ArgumentParser(prog='bench_hop', description=__doc__.split('\n\n')[0])
    parser.add_argument('role', choices=('ping', 'pong'))
    parser.add_argument('--warmup', type=float, default=1.0, help='s after matching')
    parser.add_argument('--seconds', type=float, default=5.0, help='measuring window, s')
    parser.add_argument('--resend', type=float, default=0.02,
                        help='send a ping again after this long without its reply, s')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='give up after this long without the pong end, s')
    parser.add_argument('--out', help='ping: where the JSON goes (default stdout)')
    args, ros_args = parser.parse_known_args(argv)
    rclpy.init(args=[sys.argv[0]] + ros_args)
    node = None
    try:
        node = (PongNode() if args.role == 'pong'
                else PingNode(args.warmup, args.seconds, args.resend, args.timeout))
        executor = make_executor()
        executor.add_node(node)
        if args.role == 'pong':
            spin(executor)
            return 0
        while node.done is None and executor.context.ok():
            executor.spin_once(timeout_sec=0.1)
        text = json.dumps(node.done)
        if args.out:
            with open(args.out, 'w') as f:
                f.write(text)
        else:
            print(text)
        return 1 if node.done is None or 'error' in node.done else 0
    except (KeyboardInterrupt, ExternalShutdownException):
        return 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
