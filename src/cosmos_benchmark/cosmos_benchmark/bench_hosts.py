"""
scripts/benchmark --hosts: the graph split over hosts (network namespaces), against one host.

The hosts are cosmos_bringup.hosts' (a HostNetwork: one network namespace per host on a
bridge, Fast DDS over UDPv4 between their addresses, discovery by peer list, no shared
memory); which node runs where is its assignment (load_assignment: the default split
robot = simulator + force sensor, control = the servos, planning = the dynamics node, or a
YAML file). What runs over them, each next to the same on the loopback interface of one
host, in neighbouring runs (ratios are taken pair by pair):

- hop: the two-process ping-pong of bench_hop, the ping end on the first host, the pong
  end on the second, against both ends on loopback: one delivery across the bridge against
  one on loopback.
- limit: bench_limit's stand-ins, each on the host of the node it stands in for.
- lockstep: the five nodes, each on its host, ticks per wall second against the one-host
  split graph's (every node its own process on loopback).
- real time: the graph over the hosts at each real-time rate.

Fast DDS reads its profile once per process, at its first participant: the benchmark's own
rclpy uses the loopback profile, so a graph over the hosts is started and observed from a
child process that uses the operator's profile from its start
(``python -m cosmos_benchmark.bench_hosts graph ...``, run_graph_on_hosts). The benchmark
creates the network and removes it (with everything running in it) in a finally.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
from typing import Dict, Optional, Sequence, Tuple

from cosmos_benchmark.bench_graph import _stop, run_graph
from cosmos_bringup.graph import NODES
from cosmos_bringup.hosts import HostNetwork, load_assignment
import rclpy
from rclpy.signals import SignalHandlerOptions

Assignment = Dict[str, Tuple[str, ...]]


def graph_executables() -> Tuple[str, ...]:
    """Return the executables of the benchmark's graph (the PUMA's five nodes, no commander)."""
    return tuple(n[1] for n in NODES)


def assignment_of(spec: Optional[str]) -> Assignment:
    """Return --hosts ``spec``'s assignment for the benchmark's graph (ValueError: why not)."""
    return load_assignment(spec, graph_executables())


def hop_hosts(assignment: Assignment) -> Tuple[str, str]:
    """Return the hosts of the hop's ping and pong ends: the first two (one host: it twice)."""
    hosts = list(assignment)
    return hosts[0], hosts[1 if len(hosts) > 1 else 0]


def network_arguments(network, assignment: Assignment) -> list:
    """Return the arguments that rebuild ``network`` and ``assignment`` in a child process."""
    return ['--network-index', str(network.index), '--run-dir', network.run_dir,
            '--hosts-order', ','.join(network.hosts), '--assignment', json.dumps(assignment)]


def run_hop(warmup: float, seconds: float, log_dir: str, network=None,
            ends: Optional[Tuple[str, str]] = None, timeout: float = 90.0) -> dict:
    """
    Run bench_hop's ping-pong: on loopback (network None), or its ends on two hosts.

    ``ends``: (ping host, pong host) of ``network``. Returns the ping end's JSON with
    'where' added.
    """
    run_dir = tempfile.mkdtemp(prefix='hop_', dir=log_dir)
    out = os.path.join(run_dir, 'ping.json')
    procs = []
    try:
        for role in ('pong', 'ping'):
            cmd = [sys.executable, '-m', 'cosmos_benchmark.bench_hop', role]
            env = dict(os.environ, PYTHONUNBUFFERED='1')
            if role == 'ping':
                cmd += ['--warmup', str(warmup), '--seconds', str(seconds), '--out', out,
                        '--timeout', str(timeout)]
            if network is not None:
                host = ends[0] if role == 'ping' else ends[1]
                cmd = network.exec_prefix(host) + cmd
                env = network.environment(host, env)
            with open(os.path.join(run_dir, f'{role}.log'), 'w') as log:
                procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                              stdin=subprocess.DEVNULL, env=env,
                                              start_new_session=True))
        code = procs[1].wait(timeout=timeout + warmup + seconds + 30.0)
    finally:
        _stop(procs)
    if code != 0 or not os.path.isfile(out):
        raise RuntimeError(f'bench_hop ping exited with {code} (logs in {run_dir})')
    with open(out) as f:
        result = json.load(f)
    result['where'] = 'loopback' if network is None else f'{ends[0]} -> {ends[1]}'
    return result


def run_graph_on_hosts(network, assignment: Assignment, rate_hz: float, dynamics_hz: float,
                       lockstep: bool, warmup: float, seconds: float, executor: str,
                       log_dir: str, priority: Tuple[int, int] = (0, 0),
                       timeout: float = 300.0) -> dict:
    """
    Return bench_graph.run_graph of the graph over ``network``'s hosts, run by a child.

    The child uses the operator's profile from its start (the module docstring); it stops
    its graph on SIGINT as the benchmark does. Should it hang or this process be
    interrupted, the child is stopped here and what runs in the namespaces goes with the
    network (HostNetwork.remove).
    """
    out = tempfile.mkstemp(prefix='hosts_graph_', suffix='.json', dir=log_dir)[1]
    cmd = [sys.executable, '-m', 'cosmos_benchmark.bench_hosts', 'graph',
           *network_arguments(network, assignment), '--rate', str(rate_hz),
           '--dynamics-rate', str(dynamics_hz), '--warmup', str(warmup),
           '--seconds', str(seconds), '--executor', executor, '--log-dir', log_dir,
           '--priority', f'{priority[0]},{priority[1]}', '--out', out]
    if lockstep:
        cmd.append('--lockstep')
    log_path = out[:-len('.json')] + '.log'
    with open(log_path, 'w') as log:
        child = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, env=network.environment(),
                                 start_new_session=True)
    try:
        code = child.wait(timeout=timeout)
    except BaseException:
        # Interrupted, or hung: SIGINT lets the child stop its graph, then SIGKILL.
        child.send_signal(signal.SIGINT)
        try:
            child.wait(timeout=15.0)
        except BaseException:
            child.kill()
            child.wait()
        raise
    with open(log_path, errors='replace') as f:
        tail = ''.join(f.readlines()[-15:])
    if code != 0:
        raise RuntimeError(f'graph over hosts failed ({code}; {log_path}):\n{tail}')
    with open(out) as f:
        return json.load(f)


def _child_network(args):
    network = HostNetwork(args.hosts_order.split(','), args.run_dir, index=args.network_index)
    assignment = {h: tuple(m) for h, m in json.loads(args.assignment).items()}
    return network, assignment


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the child: one graph over the hosts (run_graph_on_hosts), its JSON to --out."""
    parser = argparse.ArgumentParser(prog='bench_hosts', description=__doc__.split('\n\n')[0])
    parser.add_argument('what', choices=('graph',))
    parser.add_argument('--network-index', type=int, required=True)
    parser.add_argument('--run-dir', required=True)
    parser.add_argument('--hosts-order', required=True)
    parser.add_argument('--assignment', required=True)
    parser.add_argument('--rate', type=float, required=True)
    parser.add_argument('--dynamics-rate', type=float, required=True)
    parser.add_argument('--lockstep', action='store_true')
    parser.add_argument('--warmup', type=float, required=True)
    parser.add_argument('--seconds', type=float, required=True)
    parser.add_argument('--executor', default='events')
    parser.add_argument('--log-dir', required=True)
    parser.add_argument('--priority', default='0,0')
    parser.add_argument('--out', required=True)
    args = parser.parse_args(argv)
    network, assignment = _child_network(args)
    # Before rclpy starts: Fast DDS reads the profile once, at the first participant.
    os.environ.update(network.environment())
    # SIGINT and SIGTERM raise KeyboardInterrupt: run_graph's finally stops the graph.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        result = run_graph(args.rate, args.dynamics_rate, args.lockstep, args.warmup,
                           args.seconds, args.executor, args.log_dir,
                           tuple(int(p) for p in args.priority.split(',')),
                           hosts=assignment, network=network)
    finally:
        rclpy.try_shutdown()
    with open(args.out, 'w') as f:
        json.dump(result, f)
    return 0


if __name__ == '__main__':
    sys.exit(main())
