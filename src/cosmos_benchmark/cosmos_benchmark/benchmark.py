"""
scripts/benchmark: the library's costs, the graph in lockstep and in real time, and the limit.

Prints one table (Markdown) and writes every number as JSON to
``<output-dir>/<timestamp>.json`` (default results/benchmark/). Sections, all in one run so
that they share the machine's state (machines here are shared and noisy; read ratios):

1. library: coefficients and one servo tick, library against a straightforward reference
   (bench_library), on the PUMA 560 and a 7-dof Panda.
2. limit: the bare rclpy ping-pong with the graph's hops, messages and QoS (bench_limit),
   lockstep: the most ticks per second rclpy allows here.
3. graph, lockstep: the five COSMOS processes, ticks per second and CPU per node, as a
   fraction of the limit.
4. graph, real time at each of --realtime-rates (default 1 kHz, the target, and COSMOS's
   200 Hz; dynamics at half): rates, jitter, missed cycles, sensor-to-torque latency, CPU
   per node (bench_graph's definitions).
5. optional (--profile): the lockstep graph under py-spy, where each node spends its time.

Every graph and limit run starts its processes afresh and stops them all; nothing observes
the graph while it is measured. Before each run the benchmark waits (up to --wait-quiet
seconds) for other load on the machine to end, and it reports how busy the machine was.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from typing import List, Optional

TARGETS = {
    'lockstep_ticks_per_s': 1000.0,
    'lockstep_fraction_of_limit': 0.7,
    'servo_rate_hz': 1000.0,
    'dynamics_rate_hz': 500.0,
    'jitter_p99_ms': 0.25,
    'missed_pct': 0.1,
    'latency_p99_ms': 1.0,
}


def _fmt(value, digits: int = 2) -> str:
    if value is None:
        return 'n/a'
    return f'{value:.{digits}f}' if isinstance(value, float) else str(value)


def _met(ok) -> str:
    return '' if ok is None else ('yes' if ok else 'NO')


def _cpu_per_tick(run: dict) -> float:
    """CPU time of all processes per tick, ms (robust against other load, unlike ticks/s)."""
    return 10.0 * run['cpu_total_pct'] / max(run['sim_ticks_per_s'], 1e-9)


def _cpu(run: dict) -> str:
    short = {'puma_sim': 'sim', 'force_sensor': 'sensor', 'dynamics': 'dyn',
             'position_servo': 'pos', 'orientation_servo': 'ori', 'sim': 'sim',
             'sensor': 'sensor'}
    return ', '.join(f'{short.get(n, n)} {s["cpu_pct"]:.0f}' for n, s in run['nodes'].items()
                     if 'cpu_pct' in s)


def paired_fractions(limit_runs: List[dict], lockstep_runs: List[dict]) -> Optional[dict]:
    """
    Return the graph's lockstep rate over the limit's for each pair of neighbouring runs.

    Run i of the limit and run i of the graph follow each other and share the machine's
    state, which changes between pairs by more than the code's effect (the limit made 710 to
    1667 ticks/s in one hour): a pair's ratio is steadier than best over best. None without
    a pair.
    """
    each = [g['sim_ticks_per_s'] / lim['sim_ticks_per_s']
            for lim, g in zip(limit_runs, lockstep_runs) if lim['sim_ticks_per_s'] > 0]
    if not each:
        return None
    return {'each': [round(f, 3) for f in each], 'median': round(statistics.median(each), 3),
            'min': round(min(each), 3), 'max': round(max(each), 3)}


def table(results: dict) -> str:
    """Return the benchmark's Markdown table."""
    rows: List[List[str]] = []
    lib = results.get('library')
    if lib:
        for arm in lib['arms']:
            for item in ('coefficients', 'servo tick'):
                r = arm[item]
                rows.append([f'library, {arm["arm"]} ({arm["dof"]} dof)', f'{item}, us',
                             _fmt(r['library_us'], 1), f'{_fmt(r["reference_us"], 1)} '
                             '(reference)', f'{r["speedup"]:.2f}x faster', '', ''])
        for item, g in lib['growth_7_over_6'].items():
            rows.append(['library, 7 dof / 6 dof', f'{item}: cost ratio', _fmt(g), '', '',
                         '', ''])
        if lib.get('note'):
            rows.append(['library', lib['note'], '', '', '', '', ''])
    for suffix, label in (('', ''), ('_single', ', SingleThreadedExecutor'),
                          ('_events', ', EventsExecutor')):
        lock, limit = results.get('lockstep' + suffix), results.get('limit' + suffix)
        if not lock and not limit:
            continue
        graph_rate = lock['sim_ticks_per_s'] if lock else None
        limit_rate = limit['sim_ticks_per_s'] if limit else None
        fraction = graph_rate / limit_rate if lock and limit else None
        runs = len(results.get('lockstep_runs', [])) if not suffix else 1
        best = f', best of {runs}; ratio: median of the pairs' if runs > 1 else ''
        paired = results.get('lockstep_fraction_paired') if not suffix else None
        if paired:
            fraction = paired['median']     # the pairs' median: see paired_fractions
        rows.append([f'lockstep{label}', f'ticks per wall second (graph vs bare rclpy{best})',
                     _fmt(graph_rate, 0), f'{_fmt(limit_rate, 0)} (limit)',
                     _fmt(fraction), '>= 1000; >= 0.7 of limit' if not suffix else '',
                     _met(graph_rate >= 1000 and fraction >= 0.7) if fraction and not suffix
                     else ''])
        if paired:
            rows.append(['lockstep', 'graph / limit in each pair of runs (median; min - max)',
                         ', '.join(_fmt(f) for f in paired['each']), '',
                         f'{_fmt(paired["median"])}; {_fmt(paired["min"])} - '
                         f'{_fmt(paired["max"])}', '', ''])
        rows.append([f'lockstep{label}', 'CPU per tick, ms (all processes)',
                     _fmt(_cpu_per_tick(lock)) if lock else 'n/a',
                     f'{_fmt(_cpu_per_tick(limit))} (limit)' if limit else '',
                     _fmt(_cpu_per_tick(lock) / _cpu_per_tick(limit)) if lock and limit
                     else '', '', ''])
        if lock and not suffix:
            lat = lock['sensor_to_torque_both_ms']
            rows.append(['lockstep', 'sensor-to-torque p50 / p99, ms', f'{_fmt(lat["p50"])} / '
                         f'{_fmt(lat["p99"])}', '', '', '', ''])
            rows.append(['lockstep', 'CPU per node, %', _cpu(lock),
                         f'{_cpu(limit)} (limit)' if limit else '', '', '', ''])
            rows.append(['lockstep', 'machine busy (of it steal), % of 200',
                         f'{_fmt(lock["machine_busy_pct"], 0)} '
                         f'({_fmt(lock.get("steal_pct"), 0)})',
                         f'{_fmt(limit["machine_busy_pct"], 0)} '
                         f'({_fmt(limit.get("steal_pct"), 0)}) (limit)' if limit else '',
                         '', '', ''])
    for rt in results.get('realtime', []):
        rate = rt['servo_rate_hz']
        where = f'real time {rate:g} Hz'
        for node in ('position_servo', 'orientation_servo', 'dynamics', 'force_sensor',
                     'puma_sim'):
            s = rt['nodes'].get(node, {})
            jitter = (s.get('jitter_ms') or {}).get('p99')
            missed = s.get('missed_pct')
            nominal = rate / 2 if node == 'dynamics' else rate
            ok = None
            if node in ('position_servo', 'orientation_servo', 'dynamics'):
                ok = (s.get('rate_hz', 0.0) >= 0.995 * nominal and jitter is not None
                      and jitter <= TARGETS['jitter_p99_ms']
                      and (missed or 0.0) < TARGETS['missed_pct'])
            target = (f'{nominal:g} Hz; <= 0.25 ms; < 0.1 %' if ok is not None else '')
            rows.append([where, f'{node}: rate Hz; jitter p99 ms; missed %',
                         f'{_fmt(s.get("rate_hz"), 1)}; {_fmt(jitter, 3)}; '
                         f'{_fmt(missed, 3)}', '', '', target, _met(ok)])
        lat = rt['sensor_to_torque_both_ms']
        ok = lat['p99'] is not None and lat['p99'] <= TARGETS['latency_p99_ms']
        rows.append([where, 'sensor-to-torque p50 / p99 / max, ms',
                     f'{_fmt(lat["p50"], 3)} / {_fmt(lat["p99"], 3)} / {_fmt(lat["max"], 3)}',
                     '', '', 'p99 <= 1 ms', _met(ok)])
        rows.append([where, 'CPU per node, %', _cpu(rt), '', '', '', ''])
        rows.append([where, 'CPU per tick, ms; machine busy (of it steal), % of 200',
                     f'{_fmt(10.0 * rt["cpu_total_pct"] / rate)}; '
                     f'{_fmt(rt["machine_busy_pct"], 0)} ({_fmt(rt.get("steal_pct"), 0)})',
                     '', '', '', ''])
    prio = results.get('realtime_priority') or {}
    if any(k in results for k in ('lockstep', 'limit', 'realtime')):
        fifo = prio.get('critical_path') or prio.get('dynamics')
        rows.insert(0, ['graph and limit', 'scheduling (realtime_priority)',
                        f'SCHED_FIFO {prio["critical_path"]}, dynamics {prio["dynamics"]}'
                        if fifo else 'normal (0)', '', '', '', ''])
    header = ['what', 'quantity', 'measured', 'reference', 'ratio', 'target', 'met']
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(r) + ' |' for r in rows]
    return '\n'.join(lines)


def main(argv=None) -> int:
    """Run the benchmark; the table goes to stdout, the JSON path to stderr."""
    parser = argparse.ArgumentParser(
        prog='benchmark', description='COSMOS performance: library costs, the graph in '
        'lockstep and real time, and the bare rclpy limit (one table, one JSON file).')
    parser.add_argument('--seconds', type=float, default=8.0,
                        help='measuring window of each graph/limit run, s (default 8)')
    parser.add_argument('--warmup', type=float, default=2.0,
                        help='wall time after start-up before measuring, s (default 2)')
    parser.add_argument('--rate', type=float, default=1000.0,
                        help='servo_rate_hz of the lockstep and limit runs (default 1000; '
                        'dynamics at half)')
    parser.add_argument('--realtime-rates', type=float, nargs='+', default=[1000.0, 200.0],
                        help='servo_rate_hz of the real-time runs (default 1000 200: the '
                        "target, and COSMOS's own 200 Hz)")
    parser.add_argument('--wait-quiet', type=float, default=30.0,
                        help='before each run wait up to this long for the rest of the machine '
                        'to use less than 25 %% of one core (default 30 s; 0: do not wait)')
    parser.add_argument('--executor', choices=('events', 'single'), default='events',
                        help='executor of the graph and the limit (COSMOS_EXECUTOR)')
    parser.add_argument('--compare-executors', action='store_true',
                        help='also run the limit and the lockstep graph with the other one')
    parser.add_argument('--repeat', type=int, default=2,
                        help='runs of the limit and of the lockstep graph, alternating; the '
                        'best rate of each is reported, the fraction of the limit as the '
                        'median over the pairs of runs; all are in the JSON (default 2)')
    parser.add_argument('--profile', action='store_true',
                        help='also run the lockstep graph under py-spy and print where each '
                        'node spends its time (needs py-spy; not timed)')
    parser.add_argument('--skip', action='append', default=[],
                        choices=('library', 'limit', 'lockstep', 'realtime'),
                        help='leave a section out (may be repeated)')
    parser.add_argument('--realtime-priority', type=int, default=0,
                        help='SCHED_FIFO priority of the processes of the graph and of the '
                        'limit (their realtime_priority parameter; 0: normal scheduling, the '
                        'default)')
    parser.add_argument('--dynamics-priority', type=int, default=None,
                        help='that of the dynamics node, which is off the critical path of a '
                        'tick (default: one below --realtime-priority)')
    parser.add_argument('--output-dir', default=os.path.join('results', 'benchmark'),
                        help='where the JSON goes (default results/benchmark)')
    args = parser.parse_args(argv)
    if (args.seconds <= 0 or args.warmup < 0 or args.rate <= 0 or args.wait_quiet < 0
            or min(args.realtime_rates) <= 0 or args.repeat < 1):
        parser.error('--seconds and the rates must be > 0, --warmup and --wait-quiet >= 0, '
                     '--repeat >= 1')
    if args.dynamics_priority is None:
        args.dynamics_priority = max(args.realtime_priority - 1, 0)
    for flag, value in (('--realtime-priority', args.realtime_priority),
                        ('--dynamics-priority', args.dynamics_priority)):
        if not 0 <= value <= 98:
            parser.error(f'{flag} = {value}: must be in [0, 98]')

    import rclpy

    from cosmos_benchmark import bench_graph, bench_library
    from cosmos_description import load_robot
    started = time.monotonic()
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    log_dir = tempfile.mkdtemp(prefix=f'cosmos_benchmark_{stamp}_')
    with open('/proc/loadavg') as f:
        load_before = f.read().split()[:3]
    results = {'timestamp': stamp,
               'command': ' '.join(['scripts/benchmark'] + (argv or sys.argv[1:])),
               'machine': {'cpus': os.cpu_count(), 'python': platform.python_version(),
                           'loadavg_before': load_before,
                           'ros_domain_id': os.environ.get('ROS_DOMAIN_ID', '0')},
               'targets': TARGETS, 'log_dir': log_dir,
               'realtime_priority': {'critical_path': args.realtime_priority,
                                     'dynamics': args.dynamics_priority}}
    decimation = 2
    other = 'single' if args.executor == 'events' else 'events'

    def say(text: str) -> None:
        print(f'[benchmark {time.monotonic() - started:5.0f} s] {text}', file=sys.stderr,
              flush=True)

    def quiet() -> None:
        waited = bench_graph.wait_quiet(args.wait_quiet)
        if waited > 1.0:
            say(f'waited {waited:.0f} s for other load to end')

    if 'library' not in args.skip:
        say('library: PUMA 560 and Panda, library against reference')
        results['library'] = bench_library.run(load_robot())
    rclpy.init()
    try:
        window = {'warmup': args.warmup, 'seconds': args.seconds, 'log_dir': log_dir,
                  'priority': (args.realtime_priority, args.dynamics_priority)}
        # Alternating limit and graph runs; the best of each is the least disturbed one.
        for attempt in range(args.repeat):
            if 'limit' not in args.skip:
                quiet()
                say(f'limit: bare rclpy ping-pong, {args.executor} executor '
                    f'({attempt + 1}/{args.repeat})')
                results.setdefault('limit_runs', []).append(bench_graph.run_limit(
                    args.rate, decimation, executor=args.executor, **window))
            if 'lockstep' not in args.skip:
                quiet()
                say(f'graph, lockstep, {args.executor} executor ({attempt + 1}/{args.repeat})')
                results.setdefault('lockstep_runs', []).append(bench_graph.run_graph(
                    args.rate, args.rate / decimation, True, executor=args.executor, **window))
        for key in ('limit', 'lockstep'):
            if f'{key}_runs' in results:
                results[key] = max(results[f'{key}_runs'], key=lambda r: r['sim_ticks_per_s'])
        paired = paired_fractions(results.get('limit_runs', []),
                                  results.get('lockstep_runs', []))
        if paired:
            results['lockstep_fraction_paired'] = paired
        if args.compare_executors and 'limit' not in args.skip:
            quiet()
            say(f'limit: bare rclpy ping-pong, {other} executor')
            results[f'limit_{other}'] = bench_graph.run_limit(
                args.rate, decimation, executor=other, **window)
        if args.compare_executors and 'lockstep' not in args.skip:
            quiet()
            say(f'graph, lockstep, {other} executor')
            results[f'lockstep_{other}'] = bench_graph.run_graph(
                args.rate, args.rate / decimation, True, executor=other, **window)
        if args.profile:
            from cosmos_benchmark import bench_profile
            quiet()
            say('profile: lockstep graph under py-spy')
            results['profile'] = bench_profile.profile_graph(
                args.rate, args.rate / decimation, executor=args.executor, **window)
        if 'realtime' not in args.skip:
            results['realtime'] = []
            for rate in args.realtime_rates:
                quiet()
                say(f'graph, real time at {rate:g} Hz, {args.executor} executor')
                results['realtime'].append(bench_graph.run_graph(
                    rate, rate / decimation, False, executor=args.executor, **window))
    finally:
        rclpy.try_shutdown()
    with open('/proc/loadavg') as f:
        results['machine']['loadavg_after'] = f.read().split()[:3]
    results['duration_s'] = round(time.monotonic() - started, 1)
    text = table(results)
    results['table'] = text
    os.makedirs(args.output_dir, exist_ok=True)
    path = os.path.join(args.output_dir, f'{stamp}.json')
    with open(path, 'w') as f:
        json.dump(results, f, indent=1)
    print(text)
    if 'profile' in results:
        from cosmos_benchmark.bench_profile import format_profile
        print('\nWhere the time goes (lockstep, py-spy, share of samples):')
        print(format_profile(results['profile']))
    say(f'done in {results["duration_s"]:.0f} s; JSON: {path}; load average before '
        f'{" ".join(load_before)}, after {" ".join(results["machine"]["loadavg_after"])}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
