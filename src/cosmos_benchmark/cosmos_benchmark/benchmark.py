"""
scripts/benchmark: the library's costs, the graph in lockstep and in real time, and the limit.

Prints one table (Markdown) and writes every number as JSON to
``<output-dir>/<timestamp>.json`` (default results/benchmark/). Sections, all in one run so
that they share the machine's state (machines here are shared and noisy; read ratios):

1. library: coefficients and one servo tick, library against a straightforward reference
   (bench_library), on the PUMA 560 and a 7-dof Panda; the PUMA's coefficients state the
   host's speed (it varies up to 5x between hours here).
2. compute: each node's own work per lockstep tick, the five in one process with no
   middleware (bench_compute), and from it the compute limit of each layout.
3. for each layout (--layouts: split, one process per node; chain, the simulator, force
   sensor and both servos composed, the dynamics node apart; all, the five composed), in
   turn, --repeat times: the bare rclpy ping-pong of that layout (bench_limit, the graph's
   hops, messages and QoS, nothing computed: what rclpy and the middleware allow) and the
   graph in lockstep, ticks per second, against each other and against the compute limit;
   the chain composed against split, pair by pair.
4. the graph in real time at each of --realtime-rates (default 1 kHz, the target, and
   COSMOS's 200 Hz; dynamics at half), in each layout: rates, jitter, missed cycles,
   sensor-to-torque latency, CPU per process (bench_graph's definitions).
5. optional (--profile): the lockstep graph under py-spy, where each node spends its time.
6. optional (--hosts): the graph split over hosts, network namespaces (bench_hosts): one
   hop across them against one on loopback, the bare limit and the lockstep graph over
   them against the one-host split ones, pair by pair, and the graph over them in real
   time at each of --realtime-rates.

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
import signal
import statistics
import sys
import tempfile
import time
from typing import Callable, List, Optional

from cosmos_benchmark import bench_compute, bench_graph, bench_hosts, bench_library, bench_profile
from cosmos_benchmark.bench_hosts import assignment_of
from cosmos_benchmark.bench_profile import format_profile
from cosmos_bringup import hosts as bringup_hosts
from cosmos_description import load_robot
import rclpy
from rclpy.signals import SignalHandlerOptions

TARGETS = {
    'lockstep_ticks_per_s': 1000.0,
    'lockstep_fraction_of_limit': 0.7,
    'chain_over_split': 2.0,
    'wall_over_compute_limit': 1.3,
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


#: Short names of the nodes and stand-ins in the table.
_SHORT = {'puma_sim': 'sim', 'force_sensor': 'sensor', 'dynamics': 'dyn',
          'position_servo': 'pos', 'orientation_servo': 'ori', 'sim': 'sim', 'sensor': 'sensor'}


def _cpu(run: dict) -> str:
    """CPU of each process, % of a core; a composed one named by its nodes joined by '+'."""
    return ', '.join(f'{"+".join(_SHORT.get(m, m) for m in n.split("+"))} {s["cpu_pct"]:.0f}'
                     for n, s in run['nodes'].items() if 'cpu_pct' in s)


def _ticks_per_s(run: dict) -> float:
    return run['sim_ticks_per_s']


def paired_ratios(first_runs: List[dict], second_runs: List[dict],
                  value: Callable[[dict], float] = _ticks_per_s) -> Optional[dict]:
    """
    Return second's lockstep rate over first's for each pair of neighbouring runs.

    Run i of both follow each other and share the machine's state, which changes between
    pairs by more than the code's effect (the limit made 710 to 1667 ticks/s in one hour):
    a pair's ratio is steadier than best over best. None without a pair. ``value``: what
    is compared (default the lockstep rate; the hop rows: its delivery time).
    """
    each = [value(b) / value(a) for a, b in zip(first_runs, second_runs) if value(a) > 0]
    if not each:
        return None
    return {'each': [round(f, 3) for f in each], 'median': round(statistics.median(each), 3),
            'min': round(min(each), 3), 'max': round(max(each), 3)}


def paired_fractions(limit_runs: List[dict], lockstep_runs: List[dict]) -> Optional[dict]:
    """Return the graph's lockstep rate over the bare limit's, pair by pair (paired_ratios)."""
    return paired_ratios(limit_runs, lockstep_runs)


def _lockstep_rows(rows: List[List[str]], where: str, lay: dict,
                   compute_us: Optional[float], main: bool) -> None:
    """Rows of one layout's lockstep runs against its bare limit (and its compute limit)."""
    lock, limit = lay.get('lockstep'), lay.get('limit')
    if not lock and not limit:
        return
    graph_rate = lock['sim_ticks_per_s'] if lock else None
    limit_rate = limit['sim_ticks_per_s'] if limit else None
    fraction = graph_rate / limit_rate if lock and limit else None
    runs = len(lay.get('lockstep_runs', []))
    best = f', best of {runs}; ratio: median of the pairs' if runs > 1 else ''
    paired = lay.get('lockstep_fraction_paired')
    if paired:
        fraction = paired['median']     # the pairs' median: see paired_ratios
    rows.append([where, f'ticks per wall second (graph vs bare rclpy{best})',
                 _fmt(graph_rate, 0), f'{_fmt(limit_rate, 0)} (limit)', _fmt(fraction),
                 '>= 1000; >= 0.7 of limit' if main else '',
                 _met(graph_rate >= TARGETS['lockstep_ticks_per_s']
                      and fraction >= TARGETS['lockstep_fraction_of_limit'])
                 if fraction and main else ''])
    if paired and runs > 1:
        rows.append([where, 'graph / limit in each pair of runs (median; min - max)',
                     ', '.join(_fmt(f) for f in paired['each']), '',
                     f'{_fmt(paired["median"])}; {_fmt(paired["min"])} - '
                     f'{_fmt(paired["max"])}', '', ''])
    if lock and compute_us:
        wall_us = 1e6 / max(graph_rate, 1e-9)
        ratio = wall_us / compute_us
        chain = where.endswith('chain composed')
        rows.append([where, 'wall time per tick vs compute limit, us', _fmt(wall_us, 0),
                     f'{_fmt(compute_us, 0)} (compute limit)', _fmt(ratio),
                     f'<= {TARGETS["wall_over_compute_limit"]:g}x' if chain else '',
                     _met(ratio <= TARGETS['wall_over_compute_limit']) if chain else ''])
    rows.append([where, 'CPU per tick, ms (all processes)',
                 _fmt(_cpu_per_tick(lock)) if lock else 'n/a',
                 f'{_fmt(_cpu_per_tick(limit))} (limit)' if limit else '',
                 _fmt(_cpu_per_tick(lock) / _cpu_per_tick(limit)) if lock and limit
                 else '', '', ''])
    if lock and main:
        lat = lock['sensor_to_torque_both_ms']
        rows.append([where, 'sensor-to-torque p50 / p99, ms', f'{_fmt(lat["p50"])} / '
                     f'{_fmt(lat["p99"])}', '', '', '', ''])
        rows.append([where, 'CPU per process, %', _cpu(lock),
                     f'{_cpu(limit)} (limit)' if limit else '', '', '', ''])
        rows.append([where, 'machine busy (of it steal), % of 200',
                     f'{_fmt(lock["machine_busy_pct"], 0)} '
                     f'({_fmt(lock.get("steal_pct"), 0)})',
                     f'{_fmt(limit["machine_busy_pct"], 0)} '
                     f'({_fmt(limit.get("steal_pct"), 0)}) (limit)' if limit else '',
                     '', '', ''])


def _realtime_rows(rows: List[List[str]], rt: dict, compute_us: Optional[float],
                   label: Optional[str] = None) -> None:
    """Rows of one real-time run: rates, jitter, missed ticks, latency, CPU."""
    rate = rt['servo_rate_hz']
    where = f'real time {rate:g} Hz, {label or LAYOUT_LABEL[rt.get("layout", "split")]}'
    if rt.get('held'):
        rows.append([where, 'safe hold while measured (bench_graph.holds_in_window)',
                     rt['held'], '', '', 'no hold', 'HELD: no figures'])
        return
    if compute_us:
        period_us = 1e6 / rate
        room = compute_us < period_us
        rows.append([where, 'compute limit vs the period, us', _fmt(compute_us, 0),
                     f'{_fmt(period_us, 0)} (period)', _fmt(compute_us / period_us),
                     '', 'room' if room else 'NO ROOM: the targets cannot be met here'])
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
    rows.append([where, 'CPU per process, %', _cpu(rt), '', '', '', ''])
    rows.append([where, 'CPU per tick, ms; machine busy (of it steal), % of 200',
                 f'{_fmt(10.0 * rt["cpu_total_pct"] / rate)}; '
                 f'{_fmt(rt["machine_busy_pct"], 0)} ({_fmt(rt.get("steal_pct"), 0)})',
                 '', '', '', ''])


#: How the table names a layout (bench_graph.LAYOUTS).
LAYOUT_LABEL = {'split': 'split', 'chain': 'chain composed', 'all': 'all composed'}


def _best(runs: List[dict], value: Callable[[dict], float] = _ticks_per_s,
          lowest: bool = False) -> Optional[dict]:
    if not runs:
        return None
    return (min if lowest else max)(runs, key=value)


def _hop_p50(run: dict) -> float:
    return run['hop_ms']['p50']


def _pairs_row(rows: List[List[str]], where: str, quantity: str,
               paired: Optional[dict]) -> None:
    if paired and len(paired['each']) > 1:
        rows.append([where, f'{quantity} in each pair of runs (median; min - max)',
                     ', '.join(_fmt(f) for f in paired['each']), '',
                     f'{_fmt(paired["median"])}; {_fmt(paired["min"])} - '
                     f'{_fmt(paired["max"])}', '', ''])


def hosts_label(hosts: dict) -> str:
    """How the table names the graph over hosts: 'split over robot, control, planning'."""
    return f'split over hosts {"/".join(hosts["assignment"])}'


def _hosts_rows(rows: List[List[str]], hosts: dict, compute_us: Optional[float],
                one_host_realtime: List[dict]) -> None:
    """Rows of --hosts: the hop, the limit, the lockstep graph, real time (bench_hosts)."""
    label = hosts_label(hosts)
    where = f'hosts, {label}'
    rows.append([where, 'assignment (network namespaces on a bridge, UDPv4, peer list)',
                 '; '.join(f'{h}: {", ".join(_SHORT.get(m, m) for m in members)}'
                           for h, members in hosts['assignment'].items()),
                 '', '', '', ''])
    hop, hop_ref = hosts.get('hop_runs', []), hosts.get('hop_loopback_runs', [])
    if hop and hop_ref:
        best, ref = _best(hop, _hop_p50, True), _best(hop_ref, _hop_p50, True)
        paired = hosts.get('hop_paired') or {}
        rows.append([f'hop, {hop[0]["where"]}', 'one delivery (half a ping-pong round trip) '
                     'p50 / p99, us (hosts vs loopback, best of '
                     f'{len(hop)}; ratio: p50, median of the pairs)',
                     f'{best["hop_ms"]["p50"] * 1e3:.0f} / {best["hop_ms"]["p99"] * 1e3:.0f}',
                     f'{ref["hop_ms"]["p50"] * 1e3:.0f} / {ref["hop_ms"]["p99"] * 1e3:.0f} '
                     '(loopback)', _fmt(paired.get('median')), '', ''])
        _pairs_row(rows, f'hop, {hop[0]["where"]}', 'hosts / loopback p50', paired)
    limit, limit_ref = hosts.get('limit_runs', []), hosts.get('limit_loopback_runs', [])
    if limit and limit_ref:
        paired = hosts.get('limit_paired') or {}
        rows.append([f'limit, {label}', 'bare rclpy ticks/s (hosts vs one host, split; best '
                     f'of {len(limit)}; ratio: median of the pairs)',
                     _fmt(_best(limit)['sim_ticks_per_s'], 0),
                     f'{_fmt(_best(limit_ref)["sim_ticks_per_s"], 0)} (one host)',
                     _fmt(paired.get('median')), '', ''])
        _pairs_row(rows, f'limit, {label}', 'hosts / one host', paired)
    lock, lock_ref = hosts.get('lockstep_runs', []), hosts.get('lockstep_loopback_runs', [])
    if lock and lock_ref:
        paired = hosts.get('lockstep_paired') or {}
        best, ref = _best(lock), _best(lock_ref)
        where = f'lockstep, {label}'
        rows.append([where, 'ticks per wall second (graph over hosts vs one-host split; best '
                     f'of {len(lock)}; ratio: median of the pairs)',
                     _fmt(best['sim_ticks_per_s'], 0),
                     f'{_fmt(ref["sim_ticks_per_s"], 0)} (one host)',
                     _fmt(paired.get('median')), '', ''])
        _pairs_row(rows, where, 'hosts / one host', paired)
        fraction = hosts.get('lockstep_fraction_paired')
        if fraction:
            rows.append([where, 'graph over hosts / limit over hosts (median of the pairs)',
                         ', '.join(_fmt(f) for f in fraction['each']), '',
                         _fmt(fraction['median']), '', ''])
        rows.append([where, 'CPU per tick, ms (all processes)', _fmt(_cpu_per_tick(best)),
                     f'{_fmt(_cpu_per_tick(ref))} (one host)',
                     _fmt(_cpu_per_tick(best) / _cpu_per_tick(ref)), '', ''])
        lat, lat_ref = best['sensor_to_torque_both_ms'], ref['sensor_to_torque_both_ms']
        rows.append([where, 'sensor-to-torque p50 / p99, ms',
                     f'{_fmt(lat["p50"])} / {_fmt(lat["p99"])}',
                     f'{_fmt(lat_ref["p50"])} / {_fmt(lat_ref["p99"])} (one host)', '', '',
                     ''])
        rows.append([where, 'CPU per process, %', _cpu(best), f'{_cpu(ref)} (one host)', '',
                     '', ''])
        rows.append([where, 'machine busy (of it steal), % of 200',
                     f'{_fmt(best["machine_busy_pct"], 0)} ({_fmt(best.get("steal_pct"), 0)})',
                     f'{_fmt(ref["machine_busy_pct"], 0)} ({_fmt(ref.get("steal_pct"), 0)}) '
                     '(one host)', '', '', ''])
    for rt in hosts.get('realtime', []):
        _realtime_rows(rows, rt, compute_us, label)
        ref = next((r for r in one_host_realtime if r.get('layout', 'split') == 'split'
                    and r['servo_rate_hz'] == rt['servo_rate_hz']), None)
        if ref is None or rt.get('held') or ref.get('held'):
            continue
        lat, lat_ref = rt['sensor_to_torque_both_ms']['p99'], ref[
            'sensor_to_torque_both_ms']['p99']
        missed = [rt['nodes'].get(s, {}).get('missed_pct') for s in SERVOS]
        missed_ref = [ref['nodes'].get(s, {}).get('missed_pct') for s in SERVOS]
        rows.append([f'real time {rt["servo_rate_hz"]:g} Hz, {label}',
                     'servos missed % (position, orientation); sensor-to-torque p99, ms: '
                     'hosts vs one host',
                     f'{_fmt(missed[0], 3)}, {_fmt(missed[1], 3)}; {_fmt(lat, 3)}',
                     f'{_fmt(missed_ref[0], 3)}, {_fmt(missed_ref[1], 3)}; '
                     f'{_fmt(lat_ref, 3)} (one host, split, this run)',
                     _fmt(lat / lat_ref) if lat and lat_ref else '', '', ''])


#: The servos, as the real-time runs name them.
SERVOS = ('position_servo', 'orientation_servo')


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
    compute = results.get('compute')
    limits = (compute or {}).get('limit_us', {})
    if compute:
        work = compute['work_us']
        rows.append(['compute (one process, no middleware)', 'work per tick, us',
                     ', '.join(f'{_SHORT.get(n, n)} {v:.0f}' for n, v in work.items()),
                     '', '', '', ''])
        rows.append(['compute (one process, no middleware)',
                     "rclpy's message conversion per tick, us", _fmt(compute['transport_us'], 0),
                     '', '', '', ''])
        for layout, us in limits.items():
            rows.append([f'compute limit, {LAYOUT_LABEL[layout]}',
                         'work on the critical path per tick, us (ticks/s)',
                         f'{_fmt(us, 0)} ({_fmt(1e6 / us, 0)})', '', '', '', ''])
    layouts = results.get('layouts', {})
    for layout, lay in layouts.items():
        _lockstep_rows(rows, f'lockstep, {LAYOUT_LABEL[layout]}', lay, limits.get(layout),
                       True)
    speedup = results.get('chain_over_split')
    if speedup:
        ok = speedup['median'] >= TARGETS['chain_over_split']
        rows.append(['lockstep, chain composed / split', 'ticks per second, each pair of runs',
                     ', '.join(_fmt(f) for f in speedup['each']), '',
                     f'{_fmt(speedup["median"])} (median)',
                     f'>= {TARGETS["chain_over_split"]:g}x', _met(ok)])
    for executor, lay in results.get('other_executor', {}).items():
        _lockstep_rows(rows, f'lockstep, split, {executor} executor', lay, None, False)
    for rt in results.get('realtime', []):
        _realtime_rows(rows, rt, limits.get(rt.get('layout', 'split')))
    if results.get('hosts'):
        _hosts_rows(rows, results['hosts'], limits.get('split'), results.get('realtime', []))
    prio = results.get('realtime_priority') or {}
    if layouts or results.get('realtime') or results.get('hosts'):
        fifo = prio.get('critical_path') or prio.get('dynamics')
        rows.insert(0, ['graph and limit', 'scheduling (realtime_priority)',
                        f'SCHED_FIFO {prio["critical_path"]}, dynamics {prio["dynamics"]}'
                        if fifo else 'normal (0)', '', '', '', ''])
    if lib:
        puma = lib['arms'][0]['coefficients']['library_us']
        rows.insert(0, ['host', "speed: the library's PUMA coefficients, us (fast host about "
                        '85, slow up to 470)', _fmt(puma, 1), '', '', '', ''])
    header = ['what', 'quantity', 'measured', 'reference', 'ratio', 'target', 'met']
    lines = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(r) + ' |' for r in rows]
    return '\n'.join(lines)


def parse_args(argv=None) -> argparse.Namespace:
    """
    Return the benchmark's arguments, checked; a bad one exits (status 2) naming it.

    --hosts: args.assignment is its assignment (cosmos_bringup.hosts.load_assignment), and
    the namespaces must be possible here (hosts.unavailable_reason), checked before anything
    runs. Without --hosts, args.assignment is None.
    """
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
                        choices=('library', 'compute', 'limit', 'lockstep', 'realtime', 'hop'),
                        help='leave a section out (may be repeated; hop: the one-hop '
                        'ping-pong of --hosts; limit, lockstep, realtime: also those over '
                        'the hosts)')
    parser.add_argument('--layouts', nargs='+', default=['split', 'chain', 'all'],
                        choices=('split', 'chain', 'all'),
                        help='process layouts to measure: split (one process per node), chain '
                        '(simulator, force sensor and servos composed, dynamics apart), all '
                        '(the five composed); default all three')
    parser.add_argument('--realtime-priority', type=int, default=0,
                        help='SCHED_FIFO priority of the processes of the graph and of the '
                        'limit (their realtime_priority parameter; 0: normal scheduling, the '
                        'default)')
    parser.add_argument('--dynamics-priority', type=int, default=None,
                        help='that of the dynamics node, which is off the critical path of a '
                        'tick (default: one below --realtime-priority)')
    parser.add_argument('--output-dir', default=os.path.join('results', 'benchmark'),
                        help='where the JSON goes (default results/benchmark)')
    parser.add_argument('--hosts', nargs='?', const=bringup_hosts.DEFAULT_HOSTS, default=None,
                        metavar='HOSTS', help='also the graph split over hosts, each node '
                        'one process on its host, against one host in the same run: one hop '
                        'across them against one on loopback, the bare limit, the lockstep '
                        'graph and the graph in real time over them. '
                        + bringup_hosts.HOSTS_HELP)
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
    args.assignment = None
    if args.hosts is not None:
        try:
            args.assignment = assignment_of(args.hosts)
        except ValueError as err:
            parser.error(str(err))
        reason = bringup_hosts.unavailable_reason()
        if reason:
            parser.error(f'--hosts: cannot make the hosts here: {reason}')
    return args


def main(argv=None) -> int:
    """Run the benchmark; the table goes to stdout, the JSON path to stderr."""
    args = parse_args(argv)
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

    if args.hosts is not None:
        # Ctrl-C and SIGTERM raise KeyboardInterrupt here, whatever runs: the finally
        # below then removes the network and what runs on it (rclpy's handlers would only
        # shut its context down).
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.default_int_handler)
        init_options = {'signal_handler_options': SignalHandlerOptions.NO}
    else:
        init_options = {}
    network = None
    if 'library' not in args.skip:
        say('library: PUMA 560 and Panda, library against reference')
        results['library'] = bench_library.run(load_robot())
    rclpy.init(**init_options)
    try:
        window = {'warmup': args.warmup, 'seconds': args.seconds, 'log_dir': log_dir,
                  'priority': (args.realtime_priority, args.dynamics_priority)}
        if 'compute' not in args.skip:
            quiet()
            say('compute: the five nodes in one process, delivery without middleware')
            results['compute'] = bench_compute.measure(args.rate, args.rate / decimation,
                                                       log_dir)
            results['compute']['limit_us'] = {
                layout: round(bench_compute.compute_limit_us(
                    results['compute']['work_us'], bench_graph.layout_groups(layout)), 1)
                for layout in args.layouts}
        # Each attempt runs every layout's limit and graph in turn; the best of each is the
        # least disturbed one, ratios are taken within an attempt.
        layouts = results['layouts'] = {layout: {} for layout in args.layouts}
        for attempt in range(args.repeat):
            for layout in args.layouts:
                lay = layouts[layout]
                if 'limit' not in args.skip:
                    quiet()
                    say(f'limit: bare rclpy ping-pong, {layout}, {args.executor} executor '
                        f'({attempt + 1}/{args.repeat})')
                    lay.setdefault('limit_runs', []).append(bench_graph.run_limit(
                        args.rate, decimation, executor=args.executor, layout=layout,
                        **window))
                if 'lockstep' not in args.skip:
                    quiet()
                    say(f'graph, lockstep, {layout}, {args.executor} executor '
                        f'({attempt + 1}/{args.repeat})')
                    lay.setdefault('lockstep_runs', []).append(bench_graph.run_graph(
                        args.rate, args.rate / decimation, True, executor=args.executor,
                        layout=layout, **window))
        for lay in layouts.values():
            for key in ('limit', 'lockstep'):
                if f'{key}_runs' in lay:
                    lay[key] = max(lay[f'{key}_runs'], key=lambda r: r['sim_ticks_per_s'])
            paired = paired_fractions(lay.get('limit_runs', []), lay.get('lockstep_runs', []))
            if paired:
                lay['lockstep_fraction_paired'] = paired
        if 'split' in layouts and 'chain' in layouts:
            speedup = paired_ratios(layouts['split'].get('lockstep_runs', []),
                                    layouts['chain'].get('lockstep_runs', []))
            if speedup:
                results['chain_over_split'] = speedup
        if args.compare_executors:
            lay = results.setdefault('other_executor', {}).setdefault(other, {})
            if 'limit' not in args.skip:
                quiet()
                say(f'limit: bare rclpy ping-pong, split, {other} executor')
                lay['limit'] = bench_graph.run_limit(args.rate, decimation, executor=other,
                                                     **window)
            if 'lockstep' not in args.skip:
                quiet()
                say(f'graph, lockstep, split, {other} executor')
                lay['lockstep'] = bench_graph.run_graph(
                    args.rate, args.rate / decimation, True, executor=other, **window)
        if args.profile:
            quiet()
            say('profile: lockstep graph under py-spy')
            results['profile'] = bench_profile.profile_graph(
                args.rate, args.rate / decimation, executor=args.executor, **window)
        if 'realtime' not in args.skip:
            results['realtime'] = []
            for layout in args.layouts:
                for rate in args.realtime_rates:
                    quiet()
                    say(f'graph, real time at {rate:g} Hz, {layout}, {args.executor} executor')
                    results['realtime'].append(bench_graph.run_graph(
                        rate, rate / decimation, False, executor=args.executor, layout=layout,
                        **window))
        if args.hosts is not None:
            network = bringup_hosts.HostNetwork(list(args.assignment),
                                                os.path.join(log_dir, 'hosts'))
            network.create()
            results['hosts'] = run_hosts(args, network, window, decimation, quiet, say)
    finally:
        rclpy.try_shutdown()
        if network is not None:
            for error in network.remove():
                say(f'hosts: {error}')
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
        print('\nWhere the time goes (lockstep, py-spy, share of samples):')
        print(format_profile(results['profile']))
    say(f'done in {results["duration_s"]:.0f} s; JSON: {path}; load average before '
        f'{" ".join(load_before)}, after {" ".join(results["machine"]["loadavg_after"])}')
    return 0


def run_hosts(args: argparse.Namespace, network, window: dict, decimation: int,
              quiet: Callable[[], None], say: Callable[[str], None]) -> dict:
    """
    Run the --hosts section (bench_hosts) over a created ``network``; return its results.

    --repeat times in turn, each pair next to each other: the hop on loopback and across
    two hosts, the bare limit on one host and over the hosts, the lockstep graph split on
    one host and over the hosts; then the graph over the hosts in real time at each of
    --realtime-rates. Every run's processes are stopped by the run; what might be left in
    the namespaces goes with the network (the caller's finally).
    """
    assignment = args.assignment
    ends = bench_hosts.hop_hosts(assignment)
    out = {'spec': args.hosts, 'assignment': {h: list(m) for h, m in assignment.items()},
           'network': {'index': network.index, 'bridge': network.bridge,
                       'addresses': {h: network.address(h) for h in network.hosts},
                       'operator': network.address()}}
    label = ', '.join(f'{h} {"+".join(_SHORT.get(m, m) for m in members)}'
                      for h, members in assignment.items())
    say(f'hosts: {label} (namespaces {network.namespace("*")}, bridge {network.bridge})')
    over = {'hosts': assignment, 'network': network}
    for attempt in range(args.repeat):
        of = f'({attempt + 1}/{args.repeat})'
        if 'hop' not in args.skip:
            quiet()
            say(f'hosts: one hop, ping-pong on loopback {of}')
            out.setdefault('hop_loopback_runs', []).append(bench_hosts.run_hop(
                window['warmup'], window['seconds'], window['log_dir']))
            quiet()
            say(f'hosts: one hop, ping-pong {ends[0]} -> {ends[1]} {of}')
            out.setdefault('hop_runs', []).append(bench_hosts.run_hop(
                window['warmup'], window['seconds'], window['log_dir'], network, ends))
        if 'limit' not in args.skip:
            for key, extra, where in (('limit_loopback_runs', {}, 'one host'),
                                      ('limit_runs', over, 'over the hosts')):
                quiet()
                say(f'hosts: limit, bare rclpy ping-pong, split, {where} {of}')
                out.setdefault(key, []).append(bench_graph.run_limit(
                    args.rate, decimation, executor=args.executor, ready_timeout=90.0,
                    **window, **extra))
        if 'lockstep' not in args.skip:
            quiet()
            say(f'hosts: graph, lockstep, split, one host {of}')
            out.setdefault('lockstep_loopback_runs', []).append(bench_graph.run_graph(
                args.rate, args.rate / decimation, True, executor=args.executor, **window))
            quiet()
            say(f'hosts: graph, lockstep, split, over the hosts {of}')
            out.setdefault('lockstep_runs', []).append(bench_hosts.run_graph_on_hosts(
                network, assignment, args.rate, args.rate / decimation, True,
                executor=args.executor, **window))
    for key, first, second, value in (
            ('hop_paired', 'hop_loopback_runs', 'hop_runs', _hop_p50),
            ('limit_paired', 'limit_loopback_runs', 'limit_runs', _ticks_per_s),
            ('lockstep_paired', 'lockstep_loopback_runs', 'lockstep_runs', _ticks_per_s),
            ('lockstep_fraction_paired', 'limit_runs', 'lockstep_runs', _ticks_per_s)):
        paired = paired_ratios(out.get(first, []), out.get(second, []), value)
        if paired:
            out[key] = paired
    if 'realtime' not in args.skip:
        out['realtime'] = []
        for rate in args.realtime_rates:
            quiet()
            say(f'hosts: graph, real time at {rate:g} Hz, split, over the hosts')
            out['realtime'].append(bench_hosts.run_graph_on_hosts(
                network, assignment, rate, rate / decimation, False, executor=args.executor,
                **window))
    return out


if __name__ == '__main__':
    sys.exit(main())
