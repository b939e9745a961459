"""
`scripts/demo --realtime`: the force steps and sliding with the graph in real time.

Run as the README gives it (the demo's command line, --quick for the short versions): the
1000 Hz set-up, lockstep off, the chain composed (simulator, sensor and servos in one
process; the dynamics node in its own). In real time a torque that comes after its tick was
stepped is applied one period late; the simulator counts those ticks and the experiments
report them (late_ticks_pct). Checked against the physics, whatever that share is on the
host: a force step still settles on its command (eq. 22 has no steady-state error without
friction) within the README's 18 ms, and sliding's normal-force error is within the
README's 0.3 N, with the table friction coupled through Lambda0^-1
(cosmos_control.coupled_force_error: what eq. 22 alone would leave) made up by the
integrals of contact.
"""

from __future__ import annotations

import json
import subprocess
import sys

from cosmos_experiments import tasks
import pytest


@pytest.fixture(scope='module')
def summary(ros, tmp_path_factory):
    out = tmp_path_factory.mktemp('realtime')
    done = subprocess.run([sys.executable, '-m', 'cosmos_experiments.demo', '--realtime',
                           '--quick', '--out', str(out), '--run', 'rt'],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    with open(out / 'rt' / 'summary.json') as f:
        content = json.load(f)
    assert content['arguments']['realtime'] is True
    assert content['arguments']['compose'] == ['chain']
    assert set(content['experiments']) == {'step_response', 'sliding'}
    return content['experiments']


def test_real_time_force_steps_settle_on_their_commands(summary):
    from cosmos_experiments.step_response import QUICK, REALTIME_RUNS
    label = REALTIME_RUNS[0].label
    metrics = summary['step_response']['metrics']
    assert 0.0 <= metrics[f'{label}_late_ticks_pct'] <= 100.0
    steps = metrics[f'{label}_steps']
    assert len(steps) == QUICK.steps
    for step in steps:
        assert step['steady_state_error_n'] < 0.05, step
        assert 0.0 < step['rise_time_s'] <= 0.018, step


def test_real_time_sliding_makes_up_the_coupled_friction(summary):
    from cosmos_experiments.sliding import QUICK, REALTIME_RUNS
    label = REALTIME_RUNS[0].label
    metrics = summary['sliding']['metrics']
    assert 0.0 <= metrics[f'{label}_late_ticks_pct'] <= 100.0
    friction = float(tasks.sim_param('table.friction'))
    assert abs(metrics[f'{label}_friction_ratio'] - friction) < 0.03
    measured = metrics[f'{label}_normal_force_mean_error_n']
    predicted = metrics[f'{label}_predicted_mean_error_n']
    # the integrals make up what eq. 22 alone would leave (coupled_force_error) to a tenth
    assert abs(measured) < 0.1 * abs(predicted) + 0.05
    assert metrics[f'{label}_normal_force_rms_error_n'] <= 0.3
    assert metrics[f'{label}_distance_travelled_m'] > QUICK.distance_m - 0.04
