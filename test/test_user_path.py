"""
The path the README gives a user, and the README's figures on it.

The five nodes are started as the README says (`ros2 run <pkg> <exe> --ros-args
--params-file config/cosmos.yaml`, nothing else; for the PUMA with rotors
`--params-file config/cosmos_mujoco.yaml` after it), they are driven only with
`scripts/task_spec` (a process of its own per command), and the test process only records
(an Observer, like any subscriber a user would run). The targets are the README's, on the
TRUE contact force (/puma_sim/contact), in the README's column of each plant:

- a force step 10 -> 20 N: rise <= 18 ms (the paper's); the table friction holding the
  tip, coupled into the force direction through Lambda0^-1 (cosmos_control.
  coupled_force_error with the dynamics node's Lambda0 and k_f: what eq. 22 alone would
  leave), is made up by the force integral (cosmos_control.integral) to a tenth, and on the
  bare linkage (PyBullet) the error is at most 0.05 N with an overshoot <= 10 %;
- impacts with eq. 18 at 0.1, 0.3, 0.5 m/s (with rotors: 0.1 m/s, the paper's limit): no
  loss of contact after the first touch (the force never falls back to 0.01 N, a
  thousandth of the command), no safe hold;
- `move` after an impact rises to its target (it must not keep the approach's velocity);
- sliding at 5 cm/s pressing 10 N: the README's sliding row (normal-force RMS error
  <= 0.3 N, in-plane RMS error <= 1 mm); the integrals make up the friction coupled through
  Lambda0^-1 (coupled_force_error on the recorded states) to a tenth, as the demo's
  sliding experiment reports.

Readiness: every node logs `ready: ...`, the simulator `ready: graph complete`.
test_parameters.py checks the README's `-p` after config/cosmos.yaml.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Optional, Tuple

from conftest import REPO, run_task_spec, start_graph
from cosmos_commander.coefficients import gains_in_force, lambda0_inverse, latest_at
from cosmos_commander.metrics import bounces, step_metrics
from cosmos_control import coupled_force_error
from cosmos_nodes.conversions import wrench_to_array
from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np
import pytest

CONFIG = os.path.join(REPO, 'config', 'cosmos.yaml')
MUJOCO = os.path.join(REPO, 'config', 'cosmos_mujoco.yaml')
DOWN = np.array([0.0, 0.0, -1.0])
TABLE_TOP = 0.25                 # m, config/cosmos.yaml's table
CONTACT_LOST_N = 0.01            # a thousandth of the 10 N command


def task_spec(graph, obs, *args: str, expect: int = 0) -> str:
    """Run scripts/task_spec while the Observer records (conftest.run_task_spec)."""
    return run_task_spec(graph, obs, *args, expect=expect)


def contact_series(obs, t0: float, t1: float = np.inf):
    """(t, force along -z0) of the true contact force between t0 and t1 (sim time, s)."""
    t, f = [], []
    seen = set()
    for m in obs.contact:
        ts = stamp_to_ns(m.header.stamp) * 1e-9
        if t0 <= ts < t1 and ts not in seen:
            seen.add(ts)
            t.append(ts)
            f.append(float(wrench_to_array(m.wrench)[:3] @ DOWN))
    order = np.argsort(t)
    return np.asarray(t)[order], np.asarray(f)[order]


def revision_time(obs, revision: int) -> float:
    return min(stamp_to_ns(c.header.stamp) * 1e-9 for c in obs.coefficients
               if c.task_revision == revision)


def latest_force(obs) -> float:
    return float(wrench_to_array(obs.contact[-1].wrench)[:3] @ DOWN) if obs.contact else 0.0


@dataclasses.dataclass(frozen=True)
class Column:
    """A plant's column of the README's table: its params files and its figures."""

    extra_files: Tuple[str, ...]        # after config/cosmos.yaml
    overshoot_pct: Optional[float]      # target of the force step (None: none)
    steady_state_n: Optional[float]     # target of the force step's error (None: none)
    impact_speeds: Tuple[float, ...]    # bounce-free with eq. 18, m/s


COLUMNS = {'pybullet': Column((), 10.0, 0.05, (0.1, 0.3, 0.5)),
           'mujoco': Column((MUJOCO,), None, None, (0.1,))}


@pytest.fixture(scope='module', params=sorted(COLUMNS))
def user_graph(ros, tmp_path_factory, request):
    column = COLUMNS[request.param]
    graph, obs = start_graph(str(tmp_path_factory.mktemp(f'user_graph_{request.param}')),
                             name='user', params_files=column.extra_files)
    yield graph, obs, column
    obs.destroy()
    graph.stop()


def assert_made_up(measured, predicted) -> None:
    """Assert the integral made up the coupled friction (coupled_force_error) to a tenth."""
    mean, model = float(np.mean(measured)), float(np.mean(predicted))
    assert abs(mean) < 0.1 * abs(model) + 0.05, (mean, model)


def lambda0_inv(obs, ns: int) -> np.ndarray:
    """Lambda0^-1 (R0) of the dynamics node's last update at or before ``ns``: its model."""
    return lambda0_inverse(latest_at(obs.coefficients, ns))


def test_the_nodes_are_started_as_the_readme_says_and_say_when_ready(user_graph):
    graph, obs, column = user_graph
    files = [os.path.realpath(f) for f in (CONFIG, *column.extra_files)]
    for proc in graph.processes:
        command = proc.popen.args
        assert command[1:4] == ['run', graph_package(proc.name), proc.name], command
        assert command[4] == '--ros-args' and command[5::2] == ['--params-file'] * len(files)
        assert [os.path.realpath(f) for f in command[6::2]] == files, command
        obs.spin_until(lambda p=proc: 'ready: ' in p.log_tail(200), 30.0, f'{proc.name} ready')
    sim = next(p for p in graph.processes if p.name == 'puma_sim').log_tail(200)
    assert 'ready: graph complete' in sim and 'ticking (lockstep, 200 Hz)' in sim, sim


def graph_package(executable: str) -> str:
    from cosmos_bringup.graph import NODES
    return next(package for package, exe, _ in NODES if exe == executable)


def test_force_step_and_impacts_as_a_user_drives_them(user_graph):
    graph, obs, column = user_graph
    # touch the table from the home pose (5 cm above it) with eq. 18, 10 N
    out = task_spec(graph, obs, 'force', '--newtons', '10', '--direction', '0', '0', '-1',
                    '--mode', 'impact_transition')
    assert 'accepted: impact_transition' in out, out
    obs.spin_until(lambda: latest_force(obs) > 9.0, 60.0, 'contact at 10 N', graph)
    obs.run_for(0.5, graph)
    # the designed gains are in force and reported (eq. 19-21)
    gains = gains_in_force(obs.coefficients[-1], DOWN)
    assert gains['designed'] and gains['k_f'] > 0.5, gains
    shown = task_spec(graph, obs, 'show')
    assert 'impact_transition' in shown and 'force gains designed along z_f' in shown, shown
    # --- the step 10 -> 20 N
    before = obs.revision()
    task_spec(graph, obs, 'force', '--newtons', '20', '--direction', '0', '0', '-1')
    obs.spin_until(lambda: obs.revision() > before, 30.0, 'the step in force', graph)
    t_step = revision_time(obs, obs.revision())
    obs.run_for(0.6, graph)
    t, f = contact_series(obs, t_step - 0.05)
    initial = float(f[t < t_step].mean())
    step = step_metrics(t, f, t_step, t_step + 0.6, 20.0, initial)
    assert step.rise_time_s is not None and step.rise_time_s <= 0.018, step
    if column.overshoot_pct is not None:
        assert step.overshoot_pct <= column.overshoot_pct, step
    if column.steady_state_n is not None:
        assert step.steady_state_error <= column.steady_state_n, step
    # the friction holding the tip, through Lambda0^-1 (eq. 17 / 22), made up by the integral
    k_f = gains_in_force(obs.coefficients[-1], DOWN)['k_f']
    measured, predicted = [], []
    for m in obs.contact:
        ns = stamp_to_ns(m.header.stamp)
        if t_step + 0.5 <= ns * 1e-9 < t_step + 0.6:
            w = wrench_to_array(m.wrench)[:3]
            measured.append(float(w @ DOWN) - 20.0)
            predicted.append(coupled_force_error(lambda0_inv(obs, ns), DOWN,
                                                 w - (w @ DOWN) * DOWN, k_f))
    assert_made_up(measured, predicted)

    # --- impacts with eq. 18, each from a height that lets the approach reach its speed
    p_tip, _ = obs.tip_pose()
    for speed in column.impact_speeds:
        height = 0.01 + 0.1 * speed
        task_spec(graph, obs, 'move', '--position', f'{p_tip[0]:.5f}', f'{p_tip[1]:.5f}',
                  f'{TABLE_TOP + height:.5f}')
        obs.spin_until(lambda: latest_force(obs) < CONTACT_LOST_N, 30.0, 'off the table',
                       graph)
        obs.run_for(0.8, graph)
        before = obs.revision()
        task_spec(graph, obs, 'force', '--newtons', '10', '--direction', '0', '0', '-1',
                  '--mode', 'impact_transition', '--approach-speed', f'{speed}')
        obs.spin_until(lambda: obs.revision() > before, 30.0, 'the approach in force', graph)
        t_start = revision_time(obs, obs.revision())
        obs.spin_until(lambda: latest_force(obs) > 5.0, 60.0, f'contact at {speed} m/s',
                       graph)
        obs.run_for(0.4, graph)
        assert not obs.holding, obs.hold_reason
        t, f = contact_series(obs, t_start)
        assert bounces(t, f, CONTACT_LOST_N) == 0, (speed, f.max())
        assert abs(f[t > t[-1] - 0.1].mean() - 10.0) < 0.1, speed

    # --- `move` after an impact: up to its target, no velocity left over, no hold
    target = np.array([p_tip[0], p_tip[1], TABLE_TOP + 0.05])
    task_spec(graph, obs, 'move', '--position', *(f'{v:.5f}' for v in target))
    obs.run_for(1.5, graph)
    p, _ = obs.tip_pose()
    assert not obs.holding, obs.hold_reason
    assert np.linalg.norm(p - target) < 1e-3, p - target
    assert not np.any(obs.coefficients[-1].twist_d)       # the move carries no velocity


def test_sliding_as_a_user_drives_it(user_graph):
    """0.2 m at 5 cm/s pressing 10 N: the README's sliding row; the coupling made up."""
    graph, obs, _ = user_graph
    start = np.array([0.45, obs.tip_pose()[0][1], TABLE_TOP + 0.01])
    task_spec(graph, obs, 'move', '--position', *(f'{v:.5f}' for v in start))
    obs.run_for(1.0, graph)
    task_spec(graph, obs, 'force', '--newtons', '10', '--direction', '0', '0', '-1',
              '--mode', 'impact_transition')
    obs.spin_until(lambda: latest_force(obs) > 9.0, 60.0, 'contact', graph)
    obs.run_for(0.3, graph)
    before = obs.revision()
    task_spec(graph, obs, 'force', '--newtons', '10', '--direction', '0', '0', '-1',
              '--velocity', '0.05', '0', '0', '--duration', '4')
    obs.spin_until(lambda: obs.revision() > before, 30.0, 'the slide in force', graph)
    t0 = revision_time(obs, obs.revision())
    t1 = t0 + 4.0                         # the reference stops there by itself
    obs.spin_until(lambda: obs.sim_time > t1 + 0.5, 120.0, 'slid 0.2 m', graph)
    assert not obs.holding, obs.hold_reason
    # steady sliding: from 0.5 s after the start (the velocity step's transient) to the stop
    states = {stamp_to_ns(m.header.stamp): m for m in obs.joint_states}
    k_f = {stamp_to_ns(c.header.stamp): gains_in_force(c, DOWN)['k_f']
           for c in obs.coefficients}
    k_f_t = np.array(sorted(k_f))
    slide = next(c for c in obs.coefficients if c.task_revision == obs.revision())
    p_d0 = np.array(slide.position_d)
    measured, predicted, in_plane = [], [], []
    for m in obs.contact:
        ns = stamp_to_ns(m.header.stamp)
        if not (t0 + 0.5 <= ns * 1e-9 < t1) or ns not in states:
            continue
        w = wrench_to_array(m.wrench)[:3]
        gain = k_f[int(k_f_t[np.searchsorted(k_f_t, ns, side='right') - 1])]
        f_t = w - (w @ DOWN) * DOWN
        measured.append(float(w @ DOWN) - 10.0)
        predicted.append(coupled_force_error(lambda0_inv(obs, ns), DOWN, f_t, gain))
        desired = p_d0 + np.array([0.05, 0.0, 0.0]) * (ns * 1e-9 - t0)
        in_plane.append(np.linalg.norm((obs.tip_pose(states[ns])[0] - desired)[:2]))
    assert len(measured) > 400            # 3.5 s at 200 Hz, a few samples missed at most
    assert float(np.sqrt(np.mean(np.square(measured)))) <= 0.3      # the README's targets
    assert float(np.sqrt(np.mean(np.square(in_plane)))) <= 1e-3
    assert_made_up(measured, predicted)
    # the reference stopped 0.2 m on, and so did the tip: the motion integral made up the
    # friction's lag, to the README's 1 mm
    ends = [obs.tip_pose(m)[0][0] for m in obs.joint_states
            if t1 + 0.2 <= stamp_to_ns(m.header.stamp) * 1e-9]
    assert max(ends) - min(ends) < 1e-3, (min(ends), max(ends))
    assert abs(ends[-1] - p_d0[0] - 0.2) < 1e-3, ends[-1] - p_d0[0]
