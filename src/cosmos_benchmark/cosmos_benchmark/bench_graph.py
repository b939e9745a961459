"""
Graph benchmarks: the five COSMOS processes, and the bare rclpy limit, measured from outside.

Nothing subscribes to the graph while it is measured: every process records its own ticks
(cosmos_nodes.timing, enabled by COSMOS_TIMING_DIR) and writes them when it is stopped;
CPU time comes from /proc/<pid>/stat. The measuring window starts after a warm-up and ends
before the processes are stopped.

Definitions (T = 1 / servo_rate_hz, all times wall clock, CLOCK_MONOTONIC):
- rate: distinct ticks a node answered per second of the window.
- jitter: |period - nominal period| between successive answers of a node (servos: T;
  dynamics: decimation * T; simulator: the period of its steps), percentiles in ms.
- missed cycle (real time): the simulator stepped tick k without the contribution of
  that servo stamped k (it applied an older torque); dynamics: a due tick (k a multiple of
  the decimation) without coefficients; force_sensor: a tick without a wrench.
- sensor-to-torque latency: from the simulator publishing the load-cell reading of tick w
  to the simulator receiving the servo torque computed with the wrench of tick w; 'both'
  is the later of the two servos for each tick.
"""

from __future__ import annotations

from dataclasses import dataclass
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Optional, Tuple

from cosmos_benchmark.bench_limit import READY_ENV
from cosmos_bringup.graph import compose_groups, CosmosGraph, processes_of
from cosmos_bringup.hosts import host_of
from cosmos_nodes.timing import ENV_VAR, TickRecorder
import numpy as np
import rclpy

SERVOS = ('position_servo', 'orientation_servo')
PERCENTILES = (50, 99, 99.9)


# ----------------------------------------------------------------------------- processes

def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process and its threads, s (/proc/<pid>/stat)."""
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def machine_busy_seconds(steal_only: bool = False) -> float:
    """
    CPU time of all cores outside idle and iowait since boot, s (/proc/stat).

    It includes steal (time the hypervisor gave another machine): this one is shared too.
    steal_only: return the steal alone.
    """
    with open('/proc/stat') as f:
        values = [int(v) for v in f.readline().split()[1:]]
    if steal_only:
        return values[7] / os.sysconf('SC_CLK_TCK')
    idle = values[3] + values[4]
    return (sum(values[:8]) - idle) / os.sysconf('SC_CLK_TCK')


@dataclass
class Window:
    """The measuring window: wall times and CPU seconds per process at both ends."""

    t0_ns: int
    t1_ns: int
    cpu: Dict[str, float]
    machine_busy: float
    steal: float = 0.0

    @property
    def seconds(self) -> float:
        return (self.t1_ns - self.t0_ns) * 1e-9


def measure_window(pids: Dict[str, int], warmup: float, seconds: float,
                   check=None) -> Window:
    """Sleep through the warm-up, then measure CPU of ``pids`` over ``seconds``."""
    deadline = time.monotonic() + warmup
    while time.monotonic() < deadline:
        if check is not None:
            check()
        time.sleep(0.1)
    c0 = {name: cpu_seconds(pid) for name, pid in pids.items()}
    m0, s0 = machine_busy_seconds(), machine_busy_seconds(steal_only=True)
    t0 = time.monotonic_ns()
    time.sleep(seconds)
    t1 = time.monotonic_ns()
    c1 = {name: cpu_seconds(pid) for name, pid in pids.items()}
    m1, s1 = machine_busy_seconds(), machine_busy_seconds(steal_only=True)
    if check is not None:
        check()
    span = (t1 - t0) * 1e-9
    return Window(t0, t1, {n: 100.0 * (c1[n] - c0[n]) / span for n in pids},
                  100.0 * (m1 - m0) / span, 100.0 * (s1 - s0) / span)


def wait_quiet(timeout: float, threshold_pct: float = 25.0) -> float:
    """
    Wait until the machine's busy CPU over 1 s is below ``threshold_pct`` (of one core).

    Machines here are shared: this keeps a run from starting inside someone else's burst.
    Returns the seconds waited (at most ``timeout`` plus the last sample).
    """
    start = time.monotonic()
    while True:
        b0, t0 = machine_busy_seconds(), time.monotonic()
        time.sleep(1.0)
        busy = 100.0 * (machine_busy_seconds() - b0) / (time.monotonic() - t0)
        waited = time.monotonic() - start
        if busy < threshold_pct or waited >= timeout:
            return waited - 1.0


def load_records(directory: str) -> Dict[str, np.ndarray]:
    """Return {node name: rows} of every record a node wrote into ``directory``."""
    out = {}
    for name in sorted(os.listdir(directory)):
        if name.endswith('.npy') and '.tmp' not in name:
            out[name[:-4]] = np.load(os.path.join(directory, name))
    return out


# ----------------------------------------------------------------------------- analysis

def percentiles_ms(values_ns: np.ndarray) -> Dict[str, Optional[float]]:
    """Return p50, p99, p99.9 and max of nanosecond values, in ms (None when empty)."""
    values = np.asarray(values_ns, dtype=float) * 1e-6
    keys = [f'p{p:g}' for p in PERCENTILES] + ['max']
    if values.size == 0:
        return dict.fromkeys(keys)
    stats = list(np.percentile(values, PERCENTILES)) + [float(values.max())]
    return {k: round(float(v), 4) for k, v in zip(keys, stats)}


def first_times(rows: np.ndarray, event: int, window: Window) -> Dict[int, int]:
    """Return {tick: time of its first ``event`` row}, for rows inside the window."""
    sel = rows[(rows[:, 0] == event) & (rows[:, 3] >= window.t0_ns)
               & (rows[:, 3] <= window.t1_ns)]
    out: Dict[int, int] = {}
    for tick, t in zip(sel[:, 1].tolist(), sel[:, 3].tolist()):
        out.setdefault(tick, t)
    return out


def period_stats(times: Dict[int, int], nominal_ns: float, every: int = 1) -> dict:
    """Rate, jitter |period - nominal| and gaps of a node's answers ({tick: time})."""
    ticks = np.array(sorted(times))
    if ticks.size < 2:
        return {'answers': int(ticks.size)}
    t = np.array([times[k] for k in ticks], dtype=np.int64)
    consecutive = np.diff(ticks) == every
    periods = np.diff(t)[consecutive]
    span_ticks = int(ticks[-1] - ticks[0]) // every + 1
    return {'answers': int(ticks.size),
            'missing_ticks': span_ticks - int(ticks.size),
            'period_mean_ms': round(float(np.mean(periods)) * 1e-6, 4) if periods.size else None,
            'jitter_ms': percentiles_ms(np.abs(periods - nominal_ns))}


def analyse(records: Dict[str, np.ndarray], window: Window, rate_hz: float,
            decimation: int, lockstep: bool, sim: str = 'puma_sim',
            servos=SERVOS, sensor: str = 'force_sensor', dynamics: str = 'dynamics') -> dict:
    """Turn the nodes' records into the benchmark's numbers (module docstring)."""
    T = 1e9 / rate_hz
    span = window.seconds
    sim_rows = records[sim]
    published = first_times(sim_rows, TickRecorder.PUBLISH, window)
    steps = sim_rows[(sim_rows[:, 0] == TickRecorder.STEP) & (sim_rows[:, 3] >= window.t0_ns)
                     & (sim_rows[:, 3] <= window.t1_ns)]
    pub_all = sim_rows[sim_rows[:, 0] == TickRecorder.PUBLISH]
    in_window = (pub_all[:, 3] >= window.t0_ns) & (pub_all[:, 3] <= window.t1_ns)
    out = {
        'window_s': round(span, 3),
        'sim_ticks_per_s': round(len(published) / span, 1),
        'sim_x_realtime': round(len(published) / span / rate_hz, 3),
        'resent_ticks': int(in_window.sum()) - len(published),
        'nodes': {},
    }
    if steps.size:
        step_times = dict(zip(steps[:, 1].tolist(), steps[:, 3].tolist()))
        out['nodes'][sim] = period_stats(step_times, T)
        out['nodes'][sim]['rate_hz'] = round(len(step_times) / span, 1)
    # Receipt of each servo's contribution stamped k, at the simulator.
    received = {}
    for index, servo in enumerate(servos):
        rows = sim_rows[(sim_rows[:, 0] == TickRecorder.RECEIVE) & (sim_rows[:, 2] == index)]
        received[servo] = {}
        for tick, t in zip(rows[:, 1].tolist(), rows[:, 3].tolist()):
            received[servo].setdefault(tick, t)
    latency_both: Dict[int, int] = {}
    for index, servo in enumerate(servos):
        if servo not in records:
            continue
        rows = records[servo]
        answers = rows[(rows[:, 0] == TickRecorder.ANSWER) & (rows[:, 3] >= window.t0_ns)
                       & (rows[:, 3] <= window.t1_ns)]
        times = dict(zip(answers[:, 1].tolist(), answers[:, 3].tolist()))
        stats = period_stats(times, T)
        stats['rate_hz'] = round(len(times) / span, 1)
        lat = []
        for tick, wrench_tick in zip(answers[:, 1].tolist(), answers[:, 2].tolist()):
            t_in, t_reading = received[servo].get(tick), published.get(wrench_tick)
            if t_in is not None and t_reading is not None:
                lat.append(t_in - t_reading)
                latency_both[wrench_tick] = max(latency_both.get(wrench_tick, 0),
                                                t_in - t_reading)
        stats['sensor_to_torque_ms'] = percentiles_ms(np.array(lat))
        if steps.size:
            missed = (steps[:, 2] >> index) & 1
            stats['missed_cycles'] = int(missed.sum())
            stats['missed_pct'] = round(100.0 * float(missed.mean()), 4)
        out['nodes'][servo] = stats
    out['sensor_to_torque_both_ms'] = percentiles_ms(np.array(list(latency_both.values())))
    for node, every in ((sensor, 1), (dynamics, decimation)):
        if node not in records:
            continue
        times = first_times(records[node], TickRecorder.PUBLISH, window)
        stats = period_stats(times, every * T, every)
        stats['rate_hz'] = round(len(times) / span, 1)
        if not lockstep and stats.get('answers', 0) > 1:
            stats['missed_pct'] = round(
                100.0 * stats['missing_ticks'] / (stats['missing_ticks'] + stats['answers']), 4)
        out['nodes'][node] = stats
    for name, cpu in window.cpu.items():
        out['nodes'].setdefault(name, {})['cpu_pct'] = round(cpu, 1)
    out['cpu_total_pct'] = round(sum(window.cpu.values()), 1)
    out['machine_busy_pct'] = round(window.machine_busy, 1)
    out['steal_pct'] = round(window.steal, 1)
    return out


# ----------------------------------------------------------------------------- runs

#: Graph node -> bench_limit role; the dynamics node is the one off the tick's critical path.
ROLE_OF = {'puma_sim': 'sim', 'force_sensor': 'sensor', 'dynamics': 'dynamics',
           'position_servo': 'position_servo', 'orientation_servo': 'orientation_servo'}


#: The layouts the benchmark measures: one process per node (the default, the mission's
#: distributed graph), and the container's groups (cosmos_bringup.executables.GROUPS).
LAYOUTS = ('split', 'chain', 'all')


def layout_groups(layout: str) -> Tuple[Tuple[str, ...], ...]:
    """Return a layout's composed groups of executables (compose_groups); split: none."""
    if layout not in LAYOUTS:
        raise ValueError(f'layout {layout!r}: not one of {", ".join(LAYOUTS)}')
    return () if layout == 'split' else compose_groups([layout])


def priority_of(role: str, priority: Tuple[int, int]) -> int:
    """realtime_priority of a node or role: priority = (critical path, dynamics)."""
    return priority[1] if role == 'dynamics' else priority[0]


def graph_overrides(rate_hz: float, dynamics_hz: float, lockstep: bool,
                    priority: Tuple[int, int] = (0, 0)) -> dict:
    """Parameter overrides of config/cosmos.yaml for one benchmark run."""
    overrides = {'/**': {'servo_rate_hz': float(rate_hz),
                         'dynamics_rate_hz': float(dynamics_hz), 'lockstep': bool(lockstep)}}
    for node in ROLE_OF:
        if priority_of(node, priority):
            overrides[node] = {'realtime_priority': priority_of(node, priority)}
    return overrides


#: The simulator's log line when the drive latches the safe hold (puma_sim_node.on_hold_started).
SAFE_HOLD = re.compile(r'safe hold at tick (\d+): (.*)')


def safe_holds(log_dir: str) -> List[Tuple[int, str]]:
    """Return (tick, reason) of every safe hold the graph's logs (<log_dir>/*.log) report."""
    found = []
    if not os.path.isdir(log_dir):
        return found
    for name in sorted(os.listdir(log_dir)):
        if name.endswith('.log'):
            with open(os.path.join(log_dir, name), errors='replace') as log:
                for line in log:
                    match = SAFE_HOLD.search(line)
                    if match:
                        found.append((int(match.group(1)), match.group(2).strip()))
    return sorted(found)


def holds_in_window(log_dir: str, records: Dict[str, np.ndarray], window: Window,
                    sim: str = 'puma_sim') -> List[str]:
    """
    Return the safe holds latched up to the end of the measuring window ('tick k: reason').

    A held graph steps its arm without the servos: its figures are not a running graph's.
    The hold every stop latches ('shutting down', and the lockstep's missing contributions
    of nodes already stopped) comes at the window's last published tick or after it;
    without the simulator's record every hold counts.
    """
    rows = records.get(sim)
    last = None
    if rows is not None:
        published = rows[(rows[:, 0] == TickRecorder.PUBLISH) & (rows[:, 3] <= window.t1_ns)]
        last = int(published[:, 1].max()) if published.size else -1
    # latched at tick k: the state of k was out, its torque not yet decided; a graph that
    # held in the window published later states (the hold steps on)
    return [f'tick {tick}: {reason}' for tick, reason in safe_holds(log_dir)
            if last is None or tick < last]


def run_graph(rate_hz: float, dynamics_hz: float, lockstep: bool, warmup: float,
              seconds: float, executor: str, log_dir: str,
              priority: Tuple[int, int] = (0, 0), layout: str = 'split',
              hosts: Optional[Dict[str, Tuple[str, ...]]] = None, network=None) -> dict:
    """
    Start the five nodes in ``layout``, measure a window unobserved, stop, analyse.

    hosts, network: CosmosGraph's (each node on its host of a HostNetwork); this process's
    rclpy must then use the operator's profile (bench_hosts.run_graph_on_hosts does that).
    """
    timing_dir = tempfile.mkdtemp(prefix='timing_', dir=log_dir)
    env = dict(os.environ, COSMOS_EXECUTOR=executor, **{ENV_VAR: timing_dir})
    graph = CosmosGraph(overrides=graph_overrides(rate_hz, dynamics_hz, lockstep, priority),
                        log_dir=os.path.join(log_dir, os.path.basename(timing_dir)), env=env,
                        compose=layout_groups(layout), hosts=hosts, network=network)
    node = rclpy.create_node('cosmos_benchmark')
    try:
        graph.start()
        graph.wait_until_publishing(node, timeout=90.0)   # its subscriptions are then gone
        node.destroy_node()
        node = None
        pids = {p.name: p.popen.pid for p in graph.processes}
        window = measure_window(pids, warmup, seconds, graph.check_alive)
    finally:
        if node is not None:
            node.destroy_node()
        graph.stop()
    records = load_records(timing_dir)
    about = dict(mode='lockstep' if lockstep else 'real time', servo_rate_hz=rate_hz,
                 layout=layout, **({'hosts': dict(hosts)} if hosts else {}),
                 dynamics_rate_hz=dynamics_hz, executor=executor, records_dir=timing_dir)
    held = holds_in_window(graph.log_dir, records, window)
    if held and lockstep:
        raise RuntimeError(f'{layout}, lockstep at {rate_hz:g} Hz: the graph went into the '
                           f'safe hold while it was measured ({held[0]}; logs in '
                           f'{graph.log_dir})')
    if held:
        # real time: the run is reported as held, with its first hold, and no figures
        return dict(about, held=held[0], log_dir=graph.log_dir)
    missing = sorted(set(ROLE_OF) - set(records))
    if missing:
        raise RuntimeError(f'no timing record from {missing} (logs in {graph.log_dir})')
    decimation = int(round(rate_hz / dynamics_hz))
    result = analyse(records, window, rate_hz, decimation, lockstep)
    result.update(about)
    return result


def run_limit(rate_hz: float, decimation: int, warmup: float, seconds: float,
              executor: str, log_dir: str, priority: Tuple[int, int] = (0, 0),
              layout: str = 'split', hosts: Optional[Dict[str, Tuple[str, ...]]] = None,
              network=None, ready_timeout: Optional[float] = None) -> dict:
    """
    Run the bare rclpy ping-pong (bench_limit) in lockstep in ``layout``, measured alike.

    hosts, network: each stand-in runs on the host of the node it stands in for
    (cosmos_bringup.hosts: {host: executables}, a created HostNetwork), with its profile.
    ready_timeout: the warm-up starts when the stand-ins' first ticks went round (up to
    this long; discovery over hosts and start-up on a loaded machine took longer than the
    warm-up); None: when they are started.
    """
    timing_dir = tempfile.mkdtemp(prefix='limit_', dir=log_dir)
    ready = os.path.join(timing_dir, 'ready')
    env = dict(os.environ, COSMOS_EXECUTOR=executor, PYTHONUNBUFFERED='1',
               **{ENV_VAR: timing_dir})
    if ready_timeout is not None:
        env[READY_ENV] = ready
    procs: List[subprocess.Popen] = []
    names = []
    try:
        for members in processes_of(list(ROLE_OF), layout_groups(layout)):
            roles = [ROLE_OF[m] for m in members]
            role = '+'.join(roles)
            prio = max(priority_of(r, priority) for r in roles)
            log = open(os.path.join(timing_dir, f'{role}.log'), 'w')
            prefix, proc_env = [], env
            if hosts is not None:
                host = host_of(hosts, members[0])
                prefix, proc_env = network.exec_prefix(host), network.environment(host, env)
            procs.append(subprocess.Popen(
                prefix + [sys.executable, '-m', 'cosmos_benchmark.bench_limit', *roles,
                          '--rate', str(rate_hz), '--decimation', str(decimation),
                          '--realtime-priority', str(prio)],
                stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=proc_env,
                start_new_session=True))
            log.close()
            names.append(role)

        def check():
            for name, proc in zip(names, procs):
                if proc.poll() is not None:
                    raise RuntimeError(f'bench_limit {name} exited with {proc.returncode}')
        if ready_timeout is not None:
            deadline = time.monotonic() + ready_timeout
            while not os.path.exists(ready):
                check()
                if time.monotonic() > deadline:
                    raise RuntimeError(f'bench_limit: no tick went round in {ready_timeout:g} s '
                                       f'(logs in {timing_dir})')
                time.sleep(0.05)
        window = measure_window({n: p.pid for n, p in zip(names, procs)}, warmup, seconds,
                                check)
    finally:
        _stop(procs)
    records = {k[len('limit_'):]: v for k, v in load_records(timing_dir).items()}
    if 'sim' not in records:
        raise RuntimeError(f'bench_limit: no record from the sim stand-in ({timing_dir})')
    result = analyse(records, window, rate_hz, decimation, True, sim='sim',
                     sensor='sensor', dynamics='dynamics')
    result.update(mode='lockstep', servo_rate_hz=rate_hz, executor=executor,
                  records_dir=timing_dir, layout=layout,
                  **({'hosts': dict(hosts)} if hosts else {}))
    return result


def _stop(procs: List[subprocess.Popen]) -> None:
    """SIGINT, then SIGKILL, every process group; wait for each."""
    for sig, wait in ((signal.SIGINT, 5.0), (signal.SIGKILL, 2.0)):
        alive = [p for p in procs if p.poll() is None]
        for proc in alive:
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        for proc in alive:
            try:
                proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
