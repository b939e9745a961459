"""
scripts/demo: the paper's experiments on the simulated PUMA through the real five-node graph.

    scripts/demo                      every experiment (about 4 minutes on 2 cores)
    scripts/demo impact sliding       only these
    scripts/demo --quick              the short versions the tests run
    scripts/demo --backend mujoco     on the PUMA with its rotor inertias (MuJoCo plant)
    scripts/demo --compose all        the five nodes in one process (or 'chain', ...)
    scripts/demo --realtime           step response and sliding at 1 kHz in real time,
                                      the chain composed (what a real robot would see)
    scripts/demo --hosts              the nodes on three hosts (network namespaces, root)
    scripts/demo --list               what there is

Each experiment starts its own graph (fresh processes, lockstep), drives it with task
specifications on /task_spec exactly like a user, records every topic, stops the graph and
computes its metrics. At the end: a table (experiment, metric, the paper's value, this run's
value, target, PASS/FAIL) and, in results/<run>/: summary.json (every metric), table.txt,
plots/*.png, bags/<experiment>.mcap (rosbag2 MCAP: `ros2 bag info`, Foxglove) and logs/.
"""

from __future__ import annotations

import argparse
import datetime
import os
import signal
import sys
import time
from typing import List, Optional

from cosmos_bringup.graph import compose_groups, COMPOSE_HELP, graph_nodes, robots
from cosmos_bringup.hosts import (check_compose, DEFAULT_HOSTS, HostNetwork, HOSTS_HELP,
                                  load_assignment)
from cosmos_description import DEFAULT_ROBOT
from cosmos_experiments import load, NAMES, report
from cosmos_experiments.runner import run_experiment
import rclpy
from rclpy.signals import SignalHandlerOptions


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='scripts/demo', description='Run the COSMOS experiments (Khatib & Burdick, '
        'section 6, and more) on a simulated arm (the PUMA 560 by default) through the ROS 2 '
        'graph and compare with the paper.')
    parser.add_argument('names', nargs='*', metavar='NAME',
                        help=f'experiments to run (default: all): {", ".join(NAMES)}')
    parser.add_argument('--quick', action='store_true',
                        help='short versions (what scripts/test runs); fewer cases')
    parser.add_argument('--out', default='results',
                        help='directory for the runs (default: results)')
    parser.add_argument('--run', default=None,
                        help='name of this run (default: date-time, e.g. 20250101-120000)')
    parser.add_argument('--list', action='store_true', help='list the experiments and exit')
    parser.add_argument('--backend', choices=('pybullet', 'mujoco'), default='pybullet',
                        help='plant of the simulator: pybullet (default: the bare linkage) '
                        'or mujoco (the PUMA with its rotor inertias, config/cosmos_mujoco.yaml)')
    parser.add_argument('--compose', action='append', default=[], metavar='GROUP',
                        help=COMPOSE_HELP)
    parser.add_argument('--hosts', nargs='?', const=DEFAULT_HOSTS, default=None,
                        metavar='HOSTS', help=HOSTS_HELP)
    parser.add_argument('--robot', default=DEFAULT_ROBOT, choices=robots(),
                        help='the simulated arm (cosmos_description; default: '
                        f"{DEFAULT_ROBOT}, the paper's)")
    parser.add_argument('--realtime', action='store_true',
                        help='the experiments that have a real-time run (default: '
                        'step_response and sliding) at 1000 Hz with the graph in real time '
                        '(lockstep off), composed as --compose says (default: chain)')
    parser.add_argument('--strict', action='store_true',
                        help='exit with status 2 when a target is missed')
    return parser


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt(f'signal {signum}')


def start_hosts(hosts, run_dir: str):
    """
    Create the hosts of ``hosts`` ({host: executables}) and use the operator's profile.

    Before rclpy starts: Fast DDS reads its profile once per process. RuntimeError when
    the namespaces cannot be made here.
    """
    try:
        network = HostNetwork(list(hosts), run_dir).create()
    except RuntimeError as err:
        raise RuntimeError(f'--hosts: {err}') from None
    os.environ.update(network.environment())
    for host, members in hosts.items():
        print(f'demo: host {host} ({network.address(host)}): {", ".join(members)}',
              flush=True)
    return network


def main(argv: Optional[List[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list:
        for name in NAMES:
            print(f'{name:16s} {load(name).TITLE}')
        return 0
    unknown = [n for n in args.names if n not in NAMES]
    if unknown:
        parser.error(f'unknown experiment(s) {", ".join(unknown)}; known: {", ".join(NAMES)}')
    realtime = [n for n in NAMES if getattr(load(n), 'REALTIME', False)]
    if args.realtime:
        other = [n for n in args.names if n not in realtime]
        if other:
            parser.error(f'--realtime: {", ".join(other)} has no real-time run; those that '
                         f'have: {", ".join(realtime)}')
        names = args.names or realtime
        args.compose = args.compose or ['chain']
    else:
        names = args.names or list(NAMES)
    hosts = None
    try:
        compose = compose_groups(args.compose, graph_nodes(args.robot))
        if args.hosts is not None:
            # the task commander too: the sessions that drive it place it on its host
            hosts = load_assignment(args.hosts, [
                n[1] for n in graph_nodes(args.robot, commander=True)])
            check_compose(hosts, compose)
    except ValueError as err:
        parser.error(str(err))

    run = args.run or datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    out_dir = os.path.abspath(os.path.join(args.out, run))
    os.makedirs(out_dir, exist_ok=True)
    summary_path = os.path.join(out_dir, 'summary.json')
    print(f'demo: {len(names)} experiment(s) -> {out_dir}', flush=True)

    def log(text: str) -> None:
        print(text, flush=True)

    # Ctrl-C and SIGTERM become KeyboardInterrupt here: every graph is stopped on the way out.
    signal.signal(signal.SIGTERM, _raise_interrupt)
    started = time.monotonic()
    results = []
    interrupted = False
    network = None
    try:
        if hosts is not None:
            network = start_hosts(hosts, os.path.join(out_dir, 'hosts'))
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        for index, name in enumerate(names, start=1):
            result = run_experiment(load(name), out_dir, quick=args.quick, index=index,
                                    total=len(names), log=log, backend=args.backend,
                                    compose=compose, realtime=args.realtime,
                                    robot=args.robot, hosts=hosts, network=network)
            results.append(result)
            report.write_summary(summary_path, report.summary(
                results, run, time.monotonic() - started, vars(args)))
            if result.status == 'interrupted':
                interrupted = True
                print('demo: interrupted; its graph is stopped', flush=True)
                break
    except KeyboardInterrupt:      # between experiments
        interrupted = True
    except RuntimeError as err:    # the hosts could not be made (start_hosts removed them)
        print(f'demo: {err}', file=sys.stderr, flush=True)
        return 1
    finally:
        rclpy.try_shutdown()
        if network is not None:
            for error in network.remove():
                print(f'demo: {error}', file=sys.stderr, flush=True)
    wall = time.monotonic() - started
    content = report.summary(results, run, wall, vars(args))
    report.write_summary(summary_path, content)
    table = report.format_table(report.table_rows(results))
    notes = report.notes(results)
    with open(os.path.join(out_dir, 'table.txt'), 'w') as f:
        f.write(table + '\n\nNotes:\n' + '\n'.join(notes) + '\n')
    print('\n' + table)
    if notes:
        print('\nNotes:\n  ' + '\n  '.join(notes))
    print(f'\nresults: {summary_path}')
    print(f'plots:   {os.path.join(out_dir, "plots")}')
    print(f'bags:    {os.path.join(out_dir, "bags")}  (ros2 bag info <file>.mcap; Foxglove)')
    print(f'targets: {content["targets_passed"]} passed, {content["targets_failed"]} missed')
    print(f'total wall time: {wall:.1f} s ({wall / 60:.1f} min)')
    if interrupted:
        return 130
    if any(r.status != 'ok' for r in results):
        return 1
    if args.strict and content['targets_failed']:
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
