"""
The compute limit of the graph: each node's own work per lockstep tick, without transport.

The five COSMOS nodes are built in one process, exactly as the container builds them
(cosmos_bringup.container.factories, the shipped params file and the benchmark's
overrides), and then nothing is spun: every publisher of the five is replaced by an
in-process delivery that queues (subscription callback, message) for the subscriptions of
the five on that topic, and one loop takes the queue in order. Every subscriber gets a
message of its own, as from the middleware: serialized at the publish, deserialized for
it (a raw subscription, the servos' coefficients, takes the bytes). So each callback runs
with the graph's messages, the graph's lockstep rule and the graph's checks, and costs what
it costs warm in one process, but no message crosses the middleware (that is the bare
limit, bench_limit).

Each callback's CPU time (CLOCK_THREAD_CPUTIME_ID) is charged to its node, less the
serialization inside its publishes; that and the deserialization are reported apart as
transport_us (what rclpy's message conversion costs per tick). A tick is one simulator
step. Per node: us of CPU per tick over ``--ticks`` ticks after ``--warmup``.
The compute limit of a layout (compute_limit_us) is the work on a tick's critical path.

Run: ``python -m cosmos_benchmark.bench_compute --rate HZ --decimation N --out FILE``
(ROS arguments after --ros-args: the params files).
"""

from __future__ import annotations

import argparse
from collections import deque
import json
import os
import subprocess
import sys
import tempfile
import time
from typing import Dict, Sequence

from cosmos_benchmark.bench_graph import graph_overrides
from cosmos_bringup.container import factories
from cosmos_bringup.graph import CosmosGraph, node_environment, NODES
import rclpy
from rclpy.serialization import deserialize_message, serialize_message

#: The tick's serial chain (docs/design.md, 'Lockstep'): the simulator, the force sensor,
#: then the two servos, which split, run side by side.
CHAIN = ('puma_sim', 'force_sensor')
SERVOS = ('position_servo', 'orientation_servo')


def compute_limit_us(work_us: Dict[str, float], compose: Sequence[Sequence[str]]) -> float:
    """
    Return the work on a lockstep tick's critical path for a layout, us per tick.

    work_us: each node's work per tick (run's 'work_us'). compose: the layout's composed
    groups (cosmos_bringup.graph.compose_groups). The tick is serial through the simulator
    and the force sensor; the servos answer side by side when each has a process of its
    own, one after the other when they share one; a node sharing a process with the chain
    (the dynamics node in 'all') adds its work to it, one in a process of its own is off the
    path (it answers for the next tick while the chain computes this one).
    """
    group_of = {node: tuple(g) for g in compose for node in g}
    chain_process = group_of.get('puma_sim', ('puma_sim',))
    on_path = set(CHAIN) | set(chain_process)
    total = sum(work_us[n] for n in on_path)
    apart = [work_us[s] for s in SERVOS if s not in on_path]
    if apart:
        together = len({group_of.get(s, (s,)) for s in SERVOS if s not in on_path}) == 1
        total += sum(apart) if together and len(apart) > 1 else max(apart)
    return total


def run(rate_hz: float, decimation: int, ticks: int, warmup: int, ros_args) -> dict:
    """Build the five nodes, deliver in-process for warmup + ticks ticks; return the costs."""
    names = [n[1] for n in NODES]      # the PUMA's five (FACTORIES has the posture servo too)
    rclpy.init(args=['bench_compute'] + list(ros_args))
    nodes = []
    try:
        nodes = [make() for make in factories(names)]
        sim = nodes[names.index('puma_sim')]
        queue: deque = deque()
        subscribers: Dict[str, list] = {}
        for name, node in zip(names, nodes):
            for sub in node.subscriptions:
                subscribers.setdefault(sub.topic_name, []).append((name, sub))

        clock = time.thread_time_ns
        spent = {'transport': 0}

        def deliver(topic: str):
            targets = subscribers.get(topic, [])

            def publish(msg) -> None:
                c0 = clock()
                if not targets:
                    data = None
                elif isinstance(msg, bytes):
                    data = msg              # written as bytes already (cosmos_nodes.wire)
                else:
                    data = serialize_message(msg)
                for name, sub in targets:
                    queue.append((name, sub, data))
                spent['transport'] += clock() - c0
            return publish

        for node in nodes:
            for pub in node.publishers:
                pub.publish = deliver(pub.topic_name)
        cpu = dict.fromkeys(names, 0)
        calls = dict.fromkeys(names, 0)
        sim.publish_state()                  # the first tick, now that delivery is in place
        start_tick, t0 = None, None
        stop_at = warmup + ticks
        while queue and sim.tick < stop_at:
            if start_tick is None and sim.tick >= warmup:
                start_tick, t0 = sim.tick, time.perf_counter_ns()
                cpu = dict.fromkeys(names, 0)
                calls = dict.fromkeys(names, 0)
                spent['transport'] = spent['taking'] = 0
            name, sub, data = queue.popleft()
            c0 = clock()
            msg = data if sub.raw else deserialize_message(data, sub.msg_type)
            c1 = clock()
            transport = spent['transport']
            sub.callback(msg)
            c2 = clock()
            spent['taking'] = spent.get('taking', 0) + c1 - c0
            cpu[name] += c2 - c1 - (spent['transport'] - transport)
            calls[name] += 1
        if start_tick is None or sim.tick < stop_at:
            raise RuntimeError(f'the in-process lockstep stopped at tick {sim.tick} of '
                               f'{stop_at} (queue empty: a node did not answer)')
        wall = (time.perf_counter_ns() - t0) * 1e-9
        done = sim.tick - start_tick
        return {'ticks': done, 'wall_s': round(wall, 3),
                'work_us': {n: round(cpu[n] * 1e-3 / done, 2) for n in names},
                'callbacks_per_tick': {n: round(calls[n] / done, 3) for n in names},
                'transport_us': round((spent['transport'] + spent['taking']) * 1e-3 / done, 2),
                'servo_rate_hz': rate_hz, 'decimation': decimation}
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def measure(rate_hz: float, dynamics_hz: float, log_dir: str, ticks: int = 3000,
            warmup: int = 300) -> dict:
    """
    Run this module in a process of its own with the graph's parameters; return its result.

    The parameters are those of a lockstep benchmark run (bench_graph.graph_overrides over
    the shipped params file); the process's output goes to <log_dir>/compute.log.
    """
    work = tempfile.mkdtemp(prefix='compute_', dir=log_dir)
    graph = CosmosGraph(overrides=graph_overrides(rate_hz, dynamics_hz, True), log_dir=work)
    out = os.path.join(work, 'compute.json')
    with open(os.path.join(work, 'compute.log'), 'w') as log:
        code = subprocess.call(
            [sys.executable, '-m', 'cosmos_benchmark.bench_compute', '--rate', str(rate_hz),
             '--decimation', str(int(round(rate_hz / dynamics_hz))), '--ticks', str(ticks),
             '--warmup', str(warmup), '--out', out, '--ros-args',
             *graph.parameter_arguments()],
            stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=node_environment(), timeout=600)
    if code != 0:
        raise RuntimeError(f'bench_compute exited with {code} (log: {work}/compute.log)')
    with open(out) as f:
        return json.load(f)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []
    own = argv[:len(argv) - len(ros_args)]
    parser = argparse.ArgumentParser(prog='bench_compute', description=__doc__.split('\n\n')[0])
    parser.add_argument('--rate', type=float, default=1000.0, help='servo_rate_hz')
    parser.add_argument('--decimation', type=int, default=2, help='ticks per coefficients')
    parser.add_argument('--ticks', type=int, default=3000, help='measured ticks')
    parser.add_argument('--warmup', type=int, default=300, help='ticks before measuring')
    parser.add_argument('--out', required=True, help='JSON file for the result')
    args = parser.parse_args(own)
    if args.ticks < 1 or args.warmup < 0:
        parser.error(f'--ticks = {args.ticks} must be >= 1 and --warmup = {args.warmup} >= 0')
    result = run(args.rate, args.decimation, args.ticks, args.warmup, ros_args)
    with open(args.out, 'w') as f:
        json.dump(result, f, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
