"""
Faults across hosts (issue 21): partitions of the planning and control hosts, a restart.

The planning or the control host partitioned, the control host's processes killed and
restarted on it. The graph runs on the default split
(cosmos_bringup.hosts.DEFAULT_ASSIGNMENT: robot = simulator + force sensor, control = the
servos, planning = dynamics + task commander), each host a network namespace. One run of
hosts_scenarios.py (a process of its own, on the operator's Fast DDS profile: Fast DDS
reads a profile once per process, and this one's participants are on the loopback profile)
takes the scenarios in sequence, planning partition -> heal, reset -> control partition ->
heal, reset -> control host killed and restarted -> reset; the tests below assert on what
it measured, each naming its figure.

The bounds come from the periods and limits (hosts_scenarios.parameters: the declared
defaults, the simulator's lockstep_timeout_s of this run), at servo period T (200 Hz) and
dynamics decimation D = servo_rate_hz / dynamics_rate_hz:

- planning partitioned: the servos answer a tick with coefficients at most
  coefficient_timeout_s old (sim time), so the hold is requested at the first tick whose
  newest coefficients are older: (tick - tick of the last coefficients) T in
  (coefficient_timeout_s, coefficient_timeout_s + T] as the servo reports it (seen from
  the observer's coefficients, D T more either way: the last update may have reached one
  and not the other). In lockstep each such tick waits for
  missing_input_resends re-sends of the simulator (resend_period_s apart, checked every
  watchdog period) before it is answered: the wall time is at most that per tick;
- control partitioned (and its processes killed): the simulator waits on the first tick
  without contributions and latches the hold after lockstep_timeout_s of wall time without
  a complete tick (checked every watchdog period); no simulated time passes meanwhile;
- every scenario: the hold named, healed or restarted processes do not resume motion by
  themselves (after the reset the task in force is a hold of the pose: docs/safety.md),
  /safety/reset succeeds, the arm holds its pose to 1 mm (or moves towards its reference,
  as test_safety.assert_under_control allows) and takes a 1 cm step to 1 mm;
- every applied torque (the joint states' effort) finite, within the peak torque and the
  torque-rate limit (test_safety.assert_torques_safe's check).

SCHED_S and TIMER_LATENESS_S are the allowances not derived from the graph: what the
operating system may delay a process's timer or delivery by on a machine shared with other
work (this one: two cores). After the run no namespace, link or node process of the network
is left.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time

from cosmos_bringup.hosts import DEFAULT_ASSIGNMENT, HostNetwork, unavailable_reason
import numpy as np
import pytest
from test_safety import EPS, PEAK_TORQUE, RATE_LIMIT

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, 'hosts_scenarios.py')
#: Wall-time allowance for the operating system's scheduling of timers and deliveries (s).
SCHED_S = 0.25
#: The same for each firing of a periodic timer (s): how late one may run on this machine.
TIMER_LATENESS_S = 0.005
#: Fast DDS's default heartbeat period (s; the profiles of cosmos_bringup.hosts keep it):
#: a partition shorter than the participants' lease (20 s) leaves them matched, so after
#: the link comes up a best-effort sample crosses at once and a reliable one at the
#: writer's next heartbeat at the latest: the bound of the time to the first sample.
HEARTBEAT_PERIOD_S = 3.0
#: The whole run's ceiling (wall time, s): beyond it the scenario process is stopped.
RUN_TIMEOUT_S = 240.0


def leftovers(network: HostNetwork, marker: str) -> dict:
    """Return the network's namespaces, links and node processes still there (none, after)."""
    ns = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    links = subprocess.run(['ip', '-o', 'link'], capture_output=True, text=True).stdout
    mine = re.compile(rf'^cosmos{network.index}(-|h\d|$|@|:)')
    procs = subprocess.run(['pgrep', '-af', 'puma_sim|cosmos_nodes'], capture_output=True,
                           text=True).stdout.splitlines()
    return {
        'namespaces': [n.split()[0] for n in ns.splitlines() if n and mine.match(n.split()[0])],
        'links': [w for line in links.splitlines() for w in line.split()[1:2]
                  if mine.match(w.rstrip(':').split('@')[0])],
        # ours: started with this run's files (every node has its overrides file)
        'processes': [p for p in procs if marker in p],
        'other_node_processes': [p for p in procs if marker not in p],
    }


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """Run hosts_scenarios.py on a network of its own; remove the network on every exit."""
    reason = unavailable_reason()
    if reason:
        pytest.skip(f'hosts (network namespaces) unavailable here: {reason}')
    base = tmp_path_factory.mktemp('hosts_faults')
    out, efforts = str(base / 'result.json'), str(base / 'efforts.npz')
    network = HostNetwork(list(DEFAULT_ASSIGNMENT), str(base / 'hosts'))
    wall = time.monotonic()
    network.create()
    proc = None
    try:
        with open(base / 'scenarios.log', 'w') as log:
            proc = subprocess.Popen(
                [sys.executable, SCRIPT, '--run-dir', network.run_dir, '--hosts',
                 ','.join(network.hosts), '--index', str(network.index), '--log-dir',
                 str(base / 'logs'), '--out', out, '--efforts', efforts],
                env=network.environment(), stdout=log, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, start_new_session=True)
            try:
                proc.wait(timeout=RUN_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                pass
    finally:
        if proc is not None and proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait(timeout=10)
        errors = network.remove()
    result = {}
    if os.path.exists(out):
        with open(out) as f:
            result = json.load(f)
    result['run_wall_s'] = time.monotonic() - wall
    result['returncode'] = proc.returncode
    result['remove_errors'] = errors
    result['leftovers'] = leftovers(network, str(base))
    result['log'] = (base / 'scenarios.log').read_text(errors='replace')[-4000:]
    logs = sorted((base / 'logs').glob('*.log')) if (base / 'logs').is_dir() else []
    result['tracebacks'] = [p.name for p in logs if 'Traceback' in p.read_text(errors='replace')]
    data = np.load(efforts) if os.path.exists(efforts) else None
    result['efforts'] = (data['stamps_ns'], data['efforts']) if data is not None else None
    print(f'\ntest_hosts_faults: run {result["run_wall_s"]:.1f} s wall (start-up '
          f'{result.get("startup_wall_s", float("nan")):.1f} s), exit {proc.returncode}')
    for name, figures in result.get('scenarios', {}).items():
        print(f'test_hosts_faults: {name}: {json.dumps(figures)}')
    return result


def scenario(run, name: str) -> dict:
    """Return the figures of one scenario; fail with the run's error if it did not end."""
    figures = run.get('scenarios', {}).get(name)
    assert figures is not None and 'step_error_m' in figures, (
        f'scenario {name!r} did not complete (exit {run["returncode"]}): '
        f'{run.get("error") or run["log"]}')
    return figures


def period(run) -> float:
    return 1.0 / run['parameters']['servo_rate_hz']


def decimation(run) -> int:
    p = run['parameters']
    return int(round(p['servo_rate_hz'] / p['dynamics_rate_hz']))


def assert_names_control_host(run, reason: str) -> None:
    """Check that the lockstep hold names missing contributions, each a control-host one."""
    import ast
    named = re.search(r'lockstep: no contribution from (\[[^]]*\])', reason)
    assert named, f"not the lockstep watchdog's hold: {reason!r}"
    missing = set(ast.literal_eval(named.group(1)))
    control = {f'/{exe}/torque' for exe in run['hosts']['control']}
    assert missing and missing <= control, (
        f'the hold names {sorted(missing)} missing, expected some of {sorted(control)}')


def assert_recovered(name: str, s: dict) -> None:
    """After heal/restart and /safety/reset: the pose held, the new 1 cm step reached."""
    assert s['drift_m'] < 1e-3 or s['towards_reference'], (
        f'{name}: after reset the tip drifted {s["drift_m"] * 1e3:.3f} mm, away from x_d')
    assert s['step_error_m'] < 1e-3 and not s['holding_after_step'], (
        f'{name}: new specification (revision {s["step_revision"]}) reached to '
        f'{s["step_error_m"] * 1e3:.3f} mm (limit 1 mm), holding={s["holding_after_step"]}')


def test_planning_partition_holds_within_coefficient_timeout(run):
    s = scenario(run, 'planning')
    p, T, D = run['parameters'], period(run), decimation(run)
    timeout = p['coefficient_timeout_s']
    print(f'planning partition: contact {s["contact_force_n"]:.2f} N; hold requested by '
          f'{s.get("request_node")} {s.get("request_wall_s", float("nan")):.3f} s wall after '
          f'the link went down (hold latched {s["hold_wall_s"]:.3f} s), '
          f'{s["hold_sim_after_down_s"]:.3f} s sim ({s["hold_sim_after_down_late_s"]:.3f} s '
          f'from the first state after set_link); coefficient age at the hold '
          f'{(s["hold_tick"] - s["last_coefficients_tick"]) * T:.3f} s (reported '
          f'{s.get("request_age_s")} s, limit {timeout} s); rediscovery '
          f'{s["rediscovery_wall_s"]:.3f} s wall; reset {s["reset_wall_s"]:.3f} s after link '
          f'up; step error {s["step_error_m"] * 1e3:.3f} mm')
    assert abs(s['contact_force_n'] + 10.0) < 0.5, s['contact_force_n']
    assert s.get('request_node') in DEFAULT_ASSIGNMENT['control'], (
        f'the hold was requested by {s.get("request_node")!r}, not a servo: '
        f'{s.get("request_reason")!r}')
    assert '/dynamics/coefficients' in s['hold_reason'], s['hold_reason']
    # The observer heard the coefficients over the same link as the servos, but the last
    # update may have reached one and not the other when the link went down: D ticks either
    # way. The servo's own figure has no such doubt.
    age = (s['hold_tick'] - s['last_coefficients_tick']) * T
    assert timeout - D * T - EPS < age <= timeout + T + D * T + EPS, (
        f'coefficient age at the hold {age:.4f} s sim, expected in ({timeout - D * T:.4f}, '
        f'{timeout + T + D * T:.4f}] (coefficient_timeout_s - D T, + T + D T)')
    assert timeout < s['request_age_s'] <= timeout + T + EPS, (
        f'the servo reported coefficients {s["request_age_s"]} s old, expected in '
        f'({timeout}, {timeout + T}] (coefficient_timeout_s, + T)')
    # From the link-down tick (the observer's newest joint state; the simulator is at most
    # one tick on in lockstep): the servos' last coefficients are of an update within D
    # ticks of it, one more update may have been lost in flight. The link went down while
    # set_link ran, between the observer's newest state before it (sim_down_s) and after
    # it (sim_down_after_s), and the graph runs on meanwhile: the hold is at least `low`
    # after the first and at most `high` after the second (seen: 3 ticks apart).
    low, high = timeout - 2 * D * T, timeout + T + D * T
    early, late = s['hold_sim_after_down_s'], s['hold_sim_after_down_late_s']
    assert early >= low - EPS and late <= high + EPS, (
        f"hold {early:.4f} s sim after the observer's last state before the link went down "
        f'and {late:.4f} s after its first state after, expected at least {low:.4f} s and '
        f'at most {high:.4f} s')
    # Each tick past the last coefficients waits missing_input_resends re-sends of the
    # simulator: one at the first watchdog firing more than resend_period_s after the last
    # send. Ticks up to the hold: timeout / T + 1, and D more the observer may not have
    # seen; the first D after the last update have their coefficients and do not wait.
    ticks = int(np.ceil(timeout / T - EPS)) + 1 + D
    waited = int(np.ceil(timeout / T - EPS)) + 1 - 2 * D
    per_tick = p['missing_input_resends'] * (p['resend_period_s'] + p['watchdog_period_s']
                                             + TIMER_LATENESS_S)
    low = waited * p['missing_input_resends'] * p['resend_period_s']
    high = ticks * per_tick + SCHED_S
    assert low <= s['request_wall_s'] <= high, (
        f'hold requested {s["request_wall_s"]:.3f} s wall after the link went down, expected '
        f'in [{low:.3f}, {high:.3f}] s ({waited} to {ticks} ticks of missing_input_resends '
        f're-sends each)')
    assert s['coefficients_while_down'] == 0, (
        f'{s["coefficients_while_down"]} coefficients crossed the partition')
    assert s['holding_at_rediscovery'], 'the hold ended by itself when the link came up'


def test_planning_partition_heals_resets_and_takes_a_new_task(run):
    s = scenario(run, 'planning')
    print(f'planning heal: rediscovery {s["rediscovery_wall_s"]:.3f} s wall, reset '
          f'{s["reset_wall_s"]:.3f} s after link up, drift {s["drift_m"] * 1e3:.3f} mm, '
          f'step error {s["step_error_m"] * 1e3:.3f} mm')
    assert s['rediscovery_wall_s'] <= HEARTBEAT_PERIOD_S + SCHED_S, (
        f'first coefficients {s["rediscovery_wall_s"]:.3f} s wall after the link came up, '
        f'limit {HEARTBEAT_PERIOD_S + SCHED_S} s')
    assert_recovered('planning', s)


def test_control_partition_holds_within_lockstep_timeout(run):
    s = scenario(run, 'control')
    p, T = run['parameters'], period(run)
    limit = p['lockstep_timeout_s']
    print(f'control partition: contact {s["contact_force_n"]:.2f} N; simulator held '
          f'{s["hold_wall_s"]:.3f} s wall after the link went down (limit {limit} s), at tick '
          f'{s["hold_tick"]} (last contributions seen: tick {s["last_torque_tick"]}); '
          f'rediscovery {s["rediscovery_wall_s"]:.3f} s wall; reset {s["reset_wall_s"]:.3f} s '
          f'after link up; step error {s["step_error_m"] * 1e3:.3f} mm; {s["hold_reason"]!r}')
    assert abs(s['contact_force_n'] + 10.0) < 0.5, s['contact_force_n']
    assert_names_control_host(run, s['hold_reason'])
    assert limit - T <= s['hold_wall_s'] <= limit + p['watchdog_period_s'] + SCHED_S, (
        f'simulator held {s["hold_wall_s"]:.3f} s wall after the link went down, expected '
        f'in [{limit - T:.3f}, {limit + p["watchdog_period_s"] + SCHED_S:.3f}] s')
    # The tick waited on is the one after the last answered: no simulated time passed.
    frozen = s['hold_tick'] - s['last_torque_tick']
    assert 1 <= frozen <= 2, (
        f'held at tick {s["hold_tick"]}, {frozen} ticks after the last contributions seen '
        f'({frozen * T:.3f} s sim), expected 1 (2: one in flight when the link went down)')
    assert s['holding_at_rediscovery'], 'the hold ended by itself when the link came up'


def test_control_partition_heals_resets_and_takes_a_new_task(run):
    s = scenario(run, 'control')
    print(f'control heal: rediscovery {s["rediscovery_wall_s"]:.3f} s wall, reset '
          f'{s["reset_wall_s"]:.3f} s after link up, step error {s["step_error_m"] * 1e3:.3f} mm')
    assert s['rediscovery_wall_s'] <= HEARTBEAT_PERIOD_S + SCHED_S, (
        f'first contributions {s["rediscovery_wall_s"]:.3f} s wall after the link came up, '
        f'limit {HEARTBEAT_PERIOD_S + SCHED_S} s')
    assert_recovered('control', s)


def test_control_host_killed_and_restarted_holds_then_recovers(run):
    s = scenario(run, 'restart')
    p = run['parameters']
    limit = p['lockstep_timeout_s']
    print(f'control host restart: killed {s["processes"]} in {s["killed_wall_s"]:.3f} s; '
          f'held {s["hold_wall_s"]:.3f} s wall after the kill (limit {limit} s) at tick '
          f'{s["hold_tick"]}; restarted on {s["restarted_on"]}, first torques '
          f'{s["first_torque_wall_s"]:.3f} s wall after; reset {s["reset_wall_s"]:.3f} s after '
          f'the restart; step error {s["step_error_m"] * 1e3:.3f} mm')
    assert sorted(s['processes']) == sorted(run['hosts']['control']), s['processes']
    assert s['namespace_pids_after_kill'] == 0, s['namespace_pids_after_kill']
    assert s['restarted_on'] == ['control'] and s['namespace_pids_after_restart'] > 0, s
    assert_names_control_host(run, s['hold_reason'])
    assert s['hold_wall_s'] <= s['killed_wall_s'] + limit + p['watchdog_period_s'] + SCHED_S, (
        f'simulator held {s["hold_wall_s"]:.3f} s wall after the kill, limit '
        f'{s["killed_wall_s"] + limit + p["watchdog_period_s"] + SCHED_S:.3f} s')
    assert 1 <= s['hold_tick'] - s['last_torque_tick'] <= 2, s
    assert s['holding_1s_after_restart'], 'the restarted servos resumed motion by themselves'
    assert_recovered('restart', s)


@pytest.mark.parametrize('name', ['planning', 'control', 'restart'])
def test_after_reset_the_task_in_force_is_a_hold_of_the_pose(run, name):
    """docs/safety.md: after a reset nothing resumes motion by itself (the pose is held)."""
    from cosmos_interfaces.msg import TaskSpec
    s = scenario(run, name)
    before, after = s['task_before'], s['tasks_after_reset']
    print(f'{name}: task before the fault (revision, mode) {before}, tasks of the coefficients '
          f'in the 0.5 s after the reset {after}; contact force {s["contact_force_n"]:.2f} N '
          f'before the fault, {s["contact_force_at_reset_n"]:.2f} N in the hold at the reset, '
          f'{s["contact_force_after_reset_n"]:.2f} N after it')
    assert after, f'{name}: no coefficients after the reset'
    resumed = [t for t in after if t[0] == before[0] or t[1] != TaskSpec.MODE_FREE_MOTION]
    assert not resumed, (
        f'{name}: after the reset the graph runs {resumed} (revision, mode), not a hold of '
        f'the pose: the task before the fault was {before} (contact force '
        f'{s["contact_force_n"]:.2f} N before the fault, {s["contact_force_at_reset_n"]:.2f} N '
        f'in the hold, {s["contact_force_after_reset_n"]:.2f} N after the reset)')


def test_every_applied_torque_finite_and_within_limits(run):
    assert run['efforts'] is not None, run.get('error') or run['log']
    stamps, tau = run['efforts']
    ticks, first = np.unique(stamps, return_index=True)
    tau = tau[first]
    assert len(ticks) > 1000, len(ticks)
    phases = run.get('phases', {})
    for name in ('planning', 'control', 'restart'):
        assert name in phases, f'scenario {name} has no record'
        t0, t1 = (int(round(t * 1e9)) for t in phases[name])
        assert ((ticks >= t0) & (ticks <= t1)).sum() > 500, (name, phases[name])
    finite = np.isfinite(tau)
    assert finite.all(), f'{(~finite).sum()} non-finite torques'
    peak = np.abs(tau).max(axis=0)
    dt = np.diff(ticks) * 1e-9
    rate = (np.abs(np.diff(tau, axis=0)) / dt[:, None]).max(axis=0)
    print(f'torques: {len(ticks)} ticks; peak |tau| / limit {np.round(peak / PEAK_TORQUE, 3)}; '
          f'peak rate / limit {np.round(rate / RATE_LIMIT, 3)}')
    assert (peak <= PEAK_TORQUE + EPS).all(), (peak, PEAK_TORQUE)
    rate_ok = np.abs(np.diff(tau, axis=0)) <= RATE_LIMIT * dt[:, None] + EPS
    assert rate_ok.all(), (f'torque rate beyond {RATE_LIMIT} N m/s at ticks '
                           f'{ticks[1:][~rate_ok.all(axis=1)][:5]}', rate)


def test_no_process_crashed_and_nothing_left(run):
    left = run['leftovers']
    print(f'after the run: {left}; the whole file ran {run["run_wall_s"]:.1f} s wall')
    assert run['returncode'] == 0 and run.get('done'), run.get('error') or run['log']
    assert not run.get('left_running'), run.get('left_running')
    assert not run['remove_errors'], run['remove_errors']
    assert not run['tracebacks'], f'tracebacks in the node logs: {run["tracebacks"]}'
    assert not left['namespaces'] and not left['links'] and not left['processes'], left
