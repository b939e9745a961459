"""
The faults across hosts of test_hosts_faults.py, run in a process of their own.

Fast DDS reads its profile once per process, at the first participant: the pytest process
already has participants on the loopback profile, so the scenarios run here, started with
``network.environment()`` (the operator's profile) by test_hosts_faults.py, which made the
network (HostNetwork.create) and removes it whatever happens. This process starts the graph
on the hosts (CosmosGraph hosts=, network=), runs the scenarios in sequence and writes what
it measured to ``--out`` (JSON, rewritten after every step, so that a failure keeps what was
measured before it), and every joint state recorded (stamp, applied torque) to
``--efforts`` (npz). It asserts nothing: the test does.

  planning   the planning host (dynamics, task commander) partitioned during contact:
             the servos' hold request, then heal, rediscovery, /safety/reset, a new step;
  control    the control host (the servos) partitioned: the simulator's lockstep watchdog
             holds; heal, reset, a new step;
  restart    every process of the control host killed, then restarted on it: hold, reset,
             a new step.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
import traceback

import numpy as np

#: The simulator's lockstep watchdog (PumaSimNode: create_timer(0.01, watchdog)): it
#: re-sends an unanswered tick and latches the lockstep hold; its period is no parameter.
WATCHDOG_PERIOD_S = 0.01
#: The simulator's missing-contribution limit in these runs (wall time, s): 0.5 s as in
#: test_safety's kill test rather than the default 2 s, for the time budget.
LOCKSTEP_TIMEOUT_S = 0.5
SCENARIOS = ('planning', 'control', 'restart')


class Recorder:
    """Wall-clock arrival of the hold requests and safety states (what Observer lacks)."""

    def __init__(self, obs):
        from cosmos_nodes.topics import (HOLD_REQUEST_TOPIC, SAFETY_STATE_QOS,
                                         SAFETY_STATE_TOPIC, STATUS_QOS)
        from diagnostic_msgs.msg import DiagnosticStatus
        self.requests = []      # (wall s, node, reason)
        self.states = []        # (wall s, state, tick, message)
        obs.node.create_subscription(
            DiagnosticStatus, HOLD_REQUEST_TOPIC,
            lambda m: self.requests.append((time.monotonic(), m.name, m.message)), STATUS_QOS)
        obs.node.create_subscription(DiagnosticStatus, SAFETY_STATE_TOPIC, self.on_state,
                                     SAFETY_STATE_QOS)

    def on_state(self, msg) -> None:
        values = {kv.key: kv.value for kv in msg.values}
        self.states.append((time.monotonic(), values.get('state'), int(values.get('tick', -1)),
                            msg.message))

    def first_hold_after(self, wall: float):
        return next((s for s in self.states if s[0] >= wall and s[1] == 'hold'), None)


def newest_tick(records, period_ns: int) -> int:
    """Return the tick of the newest stamp among ``records`` (-1: none)."""
    from cosmos_nodes.lockstep import stamp_to_ns
    if not records:
        return -1
    return max(int(round(stamp_to_ns(m.header.stamp) / period_ns)) for m in records)


def contact_force(obs, graph) -> float:
    """Press on the table with 10 N (test_safety.touch_table); return the true force z, N."""
    from test_safety import touch_table
    touch_table(obs, graph)
    from cosmos_nodes.conversions import wrench_to_array
    return float(wrench_to_array(obs.contact[-1].wrench)[2])


def wait_hold(obs, graph, rec, wall0: float, timeout: float) -> dict:
    """Spin until the simulator holds; return the hold's wall delay, tick and reason."""
    obs.spin_until(lambda: rec.first_hold_after(wall0) is not None, timeout, 'safe hold',
                   graph)
    wall, _, tick, message = rec.first_hold_after(wall0)
    return {'hold_wall_s': wall - wall0, 'hold_tick': tick, 'hold_reason': message}


def reset_and_control(obs, graph, out: dict, wall_up: float) -> None:
    """
    /safety/reset, then what the graph does by itself, then a new specification.

    After the reset and before the new specification: the tasks of the coefficients that
    came (revision, mode: docs/safety.md wants a hold of the pose, not the task pressing on
    the table before the fault, ``out['task_before']``) and the true contact force (N) in
    the hold just before the reset and 0.25 to 0.5 s after it.
    """
    obs.drain()
    out['contact_force_at_reset_n'] = float(np.mean(
        [m.wrench.force.z for m in obs.since(obs.contact, obs.sim_time - 0.05)] or [np.nan]))
    obs.reset_hold(timeout=60.0, graph=graph)
    out['reset_wall_s'] = time.monotonic() - wall_up
    n_coefficients, t_reset = len(obs.coefficients), obs.sim_time
    obs.run_for(0.5, graph)
    out['tasks_after_reset'] = sorted({(int(c.task_revision), int(c.mode))
                                       for c in obs.coefficients[n_coefficients:]})
    out['contact_force_after_reset_n'] = float(np.mean(
        [m.wrench.force.z for m in obs.since(obs.contact, t_reset + 0.25)] or [np.nan]))
    from test_safety import control_figures
    out.update(control_figures(obs, graph))


def task_in_force(obs) -> list:
    """Return (revision, mode) of the newest coefficients."""
    return [int(obs.coefficients[-1].task_revision), int(obs.coefficients[-1].mode)]


def planning_partition(obs, graph, network, rec, period_ns: int) -> dict:
    """Partition the planning host during contact (module docstring); return the figures."""
    out = {'contact_force_n': contact_force(obs, graph), 'task_before': task_in_force(obs)}
    obs.drain()
    out['sim_down_s'] = obs.sim_time
    out['last_coefficients_tick_before'] = newest_tick(obs.coefficients, period_ns)
    n_requests = len(rec.requests)
    wall0 = time.monotonic()
    network.set_link('planning', False)
    # The graph ran on while set_link ran (tens of ms of wall time): the link went down
    # between sim_down_s and sim_down_after_s.
    obs.drain()
    out['sim_down_after_s'] = obs.sim_time
    out.update(wait_hold(obs, graph, rec, wall0, 60.0))
    first = next((r for r in rec.requests[n_requests:] if r[0] >= wall0), None)
    if first is not None:
        out['request_wall_s'] = first[0] - wall0
        out['request_node'], out['request_reason'] = first[1], first[2]
        age = re.search(r'newest are ([0-9.]+) s old', first[2])
        out['request_age_s'] = float(age.group(1)) if age else None
    # The coefficients the observer last heard before the link went down (the servos heard
    # the same stream over the same link; those that arrived late belong to before it).
    out['last_coefficients_tick'] = newest_tick(obs.coefficients, period_ns)
    out['hold_sim_after_down_s'] = out['hold_tick'] * period_ns * 1e-9 - out['sim_down_s']
    out['hold_sim_after_down_late_s'] = (out['hold_tick'] * period_ns * 1e-9
                                         - out['sim_down_after_s'])
    n_coefficients = len(obs.coefficients)
    obs.run_for(0.2, graph)     # partitioned and holding: the hold goes on
    out['coefficients_while_down'] = len(obs.coefficients) - n_coefficients
    n_coefficients = len(obs.coefficients)
    return heal(obs, graph, network, 'planning', out,
                lambda: len(obs.coefficients) > n_coefficients, 'coefficients')


def heal(obs, graph, network, host: str, out: dict, arrived, what: str) -> dict:
    """Bring ``host``'s link up; time until ``arrived()`` (what: its samples); reset."""
    wall_up = time.monotonic()
    network.set_link(host, True)
    obs.spin_until(arrived, 60.0, f'{what} after the link came up', graph)
    out['rediscovery_wall_s'] = time.monotonic() - wall_up
    out['holding_at_rediscovery'] = bool(obs.holding)
    reset_and_control(obs, graph, out, wall_up)
    return out


def control_partition(obs, graph, network, rec, period_ns: int) -> dict:
    """Partition the control host during contact (the simulator's watchdog holds)."""
    out = {'contact_force_n': contact_force(obs, graph), 'task_before': task_in_force(obs)}
    obs.drain()
    out['sim_down_s'] = obs.sim_time
    topics = list(obs.torques)
    wall0 = time.monotonic()
    network.set_link('control', False)
    out.update(wait_hold(obs, graph, rec, wall0, 30.0))
    out['last_torque_tick'] = min(newest_tick(obs.torques[t], period_ns) for t in topics)
    obs.run_for(0.2, graph)
    counts = {t: len(obs.torques[t]) for t in topics}
    return heal(obs, graph, network, 'control', out,
                lambda: all(len(obs.torques[t]) > counts[t] for t in topics), 'contributions')


def control_restart(obs, graph, network, rec, period_ns: int) -> dict:
    """Kill every process of the control host during contact, then restart them on it."""
    out = {'contact_force_n': contact_force(obs, graph), 'task_before': task_in_force(obs)}
    names = graph.processes_on('control')
    out['processes'] = names
    obs.drain()
    out['sim_down_s'] = obs.sim_time
    topics = list(obs.torques)
    wall0 = time.monotonic()
    for name in names:
        graph.kill(name)
    out['killed_wall_s'] = time.monotonic() - wall0
    out['namespace_pids_after_kill'] = len(network.pids('control'))
    out.update(wait_hold(obs, graph, rec, wall0, 30.0))
    out['last_torque_tick'] = min(newest_tick(obs.torques[t], period_ns) for t in topics)
    counts = {t: len(obs.torques[t]) for t in topics}
    wall_up = time.monotonic()
    for name in names:
        graph.restart(name)
    out['restarted_on'] = sorted({graph.host_of(n) for n in names})
    out['namespace_pids_after_restart'] = len(network.pids('control'))
    obs.spin_until(lambda: all(len(obs.torques[t]) > counts[t] for t in topics), 90.0,
                   'contributions of the restarted processes', graph)
    out['first_torque_wall_s'] = time.monotonic() - wall_up
    obs.run_for(1.0, graph)
    out['holding_1s_after_restart'] = bool(obs.holding)
    reset_and_control(obs, graph, out, wall_up)
    return out


def parameters() -> dict:
    """Return the periods and limits the scenarios are judged by (defaults, this run's)."""
    from cosmos_bringup.graph import simulator_parameters
    from cosmos_nodes.servo_node import input_safety_specs
    sim = simulator_parameters()
    servo = {s.name: s.default for s in input_safety_specs()}
    return {'servo_rate_hz': float(sim['servo_rate_hz']),
            'dynamics_rate_hz': float(sim['dynamics_rate_hz']),
            'lockstep': bool(sim['lockstep']),
            'resend_period_s': float(sim['resend_period_s']),
            'lockstep_timeout_s': LOCKSTEP_TIMEOUT_S,
            'watchdog_period_s': WATCHDOG_PERIOD_S,
            'coefficient_timeout_s': float(servo['coefficient_timeout_s']),
            'missing_input_resends': int(servo['missing_input_resends'])}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--run-dir', required=True, help="the HostNetwork's run_dir")
    parser.add_argument('--hosts', required=True, help='its hosts, in order, by commas')
    parser.add_argument('--index', type=int, required=True, help='its network index')
    parser.add_argument('--log-dir', required=True)
    parser.add_argument('--out', required=True, help='the measurements (JSON)')
    parser.add_argument('--efforts', required=True, help='the joint states recorded (npz)')
    parser.add_argument('--scenarios', default=','.join(SCENARIOS))
    args = parser.parse_args(argv)

    from cosmos_bringup.graph import start_observed_graph
    from cosmos_bringup.hosts import DEFAULT_ASSIGNMENT, HostNetwork
    from cosmos_nodes.lockstep import stamp_to_ns
    import rclpy
    # The network is the caller's (created and removed there): this one only names it.
    network = HostNetwork(args.hosts.split(','), args.run_dir, index=args.index)
    result = {'parameters': parameters(), 'scenarios': {}, 'phases': {}}
    params = result['parameters']
    period_ns = int(round(1e9 / params['servo_rate_hz']))

    def write():
        tmp = args.out + '.tmp'
        with open(tmp, 'w') as f:
            json.dump(result, f, indent=1)
        os.replace(tmp, args.out)

    rclpy.init()
    graph = obs = None
    try:
        wall = time.monotonic()
        graph, obs = start_observed_graph(
            args.log_dir, overrides={'puma_sim': {'lockstep_timeout_s': LOCKSTEP_TIMEOUT_S}},
            name='hosts_faults_observer', commander=True,
            hosts={h: list(n) for h, n in DEFAULT_ASSIGNMENT.items()}, network=network)
        rec = Recorder(obs)
        result['startup_wall_s'] = time.monotonic() - wall
        result['hosts'] = {h: list(m) for h, m in graph.hosts.items()}
        write()
        run = {'planning': planning_partition, 'control': control_partition,
               'restart': control_restart}
        for name in args.scenarios.split(','):
            wall, t0 = time.monotonic(), obs.sim_time
            result['scenarios'][name] = run[name](obs, graph, network, rec, period_ns)
            result['scenarios'][name]['wall_s'] = time.monotonic() - wall
            result['phases'][name] = [t0, obs.sim_time]
            print(f'hosts_scenarios: {name}: {json.dumps(result["scenarios"][name])}',
                  flush=True)
            write()
        graph.check_alive()
        result['done'] = True
    except BaseException:
        result['error'] = traceback.format_exc()
        print(result['error'], file=sys.stderr, flush=True)
    finally:
        if obs is not None:
            stamps = np.array([stamp_to_ns(js.header.stamp) for js in obs.joint_states],
                              dtype=np.int64)
            efforts = np.array([list(js.effort) for js in obs.joint_states], dtype=float)
            np.savez(args.efforts, stamps_ns=stamps, efforts=efforts)
            obs.destroy()
        if graph is not None:
            graph.stop()
            result['left_running'] = [p.name for p in graph.processes if p.popen.poll() is None]
        write()
        rclpy.try_shutdown()
    return 0 if result.get('done') else 1


if __name__ == '__main__':
    sys.exit(main())
