"""
Whole-graph tests: five nodes as separate processes in lockstep (issue: the COSMOS graph).

Tolerances:
- free motion 1 mm / 0.5 deg: the targets of the task; with exact decoupling the error decays
  as a critically damped second-order system (k_p = 400 1/s^2, omega_n = 20 rad/s), so after
  2 s the transient is below 1e-12 of the step and what remains is the model mismatch
  between the controller's rigid model and the plant's compliant finger (micrometres).
"""

from __future__ import annotations

import math

from cosmos_commander.specs import motion_spec
from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np
import pytest

SERVO_HZ = 200.0
DYNAMICS_HZ = 100.0


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rotation_angle(R: np.ndarray) -> float:
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))


@pytest.fixture(scope='module')
def free_graph(ros, tmp_path_factory):
    from conftest import start_graph
    graph, observer = start_graph(str(tmp_path_factory.mktemp('free_graph')), name='free')
    yield graph, observer
    observer.destroy()
    graph.stop()


def unique_stamps(records, t0_ns: int, t1_ns: int):
    stamps = {stamp_to_ns(m.header.stamp) for m in records}
    return sorted(s for s in stamps if t0_ns <= s < t1_ns)


def test_every_node_publishes_at_its_rate_in_sim_time(free_graph):
    graph, obs = free_graph
    tick_ns = int(round(1e9 / SERVO_HZ))
    t0 = (int(round(obs.sim_time * SERVO_HZ)) + 20) * tick_ns   # integer ns, on a tick
    t1 = t0 + 1_000_000_000
    obs.run_for(1.3, graph)
    counts = {
        '/joint_states': unique_stamps(obs.joint_states, t0, t1),
        '/force_sensor/wrench': unique_stamps(obs.wrench, t0, t1),
        '/position_servo/torque': unique_stamps(obs.torques['/position_servo/torque'], t0, t1),
        '/orientation_servo/torque': unique_stamps(obs.torques['/orientation_servo/torque'],
                                                   t0, t1),
        '/dynamics/coefficients': unique_stamps(obs.coefficients, t0, t1),
    }
    expected = {k: SERVO_HZ for k in counts}
    expected['/dynamics/coefficients'] = DYNAMICS_HZ
    for topic, stamps in counts.items():
        period_ns = int(round(1e9 / expected[topic]))
        steps = np.diff(stamps)
        # Every interval between stamps a whole number of periods, most of them exactly one;
        # a test-side subscriber may miss samples (depth-1 QoS), never see extra ones.
        assert np.all(steps % period_ns == 0), topic
        assert np.median(steps) == period_ns, topic
        assert 0.9 * expected[topic] <= len(stamps) <= expected[topic], (topic, len(stamps))


def test_free_motion_reaches_commanded_pose(free_graph):
    graph, obs = free_graph
    p0, R0 = obs.tip_pose()
    p_d = p0 + np.array([0.05, 0.03, 0.04])
    R_d = R0 @ rot_x(0.15)
    obs.send_task(motion_spec(p_d, R_d), graph)
    obs.run_for(2.0, graph)
    p, R = obs.tip_pose()
    assert np.linalg.norm(p - p_d) < 1e-3
    assert math.degrees(rotation_angle(R @ R_d.T)) < 0.5


def test_bad_task_spec_is_rejected_and_previous_stays(free_graph):
    graph, obs = free_graph
    obs.run_for(0.1, graph)
    revision = obs.revision()
    before = list(obs.coefficients[-1].position_d)
    p0, R0 = obs.tip_pose()
    bad = motion_spec(p0 + np.array([0.0, 0.0, 0.1]), R0)
    bad.force_frame.x, bad.force_frame.y, bad.force_frame.z, bad.force_frame.w = 0, 0, 0, 0.5
    n_diag = len(obs.diagnostics)
    obs.send_task(bad, graph, expect_accept=False)
    obs.spin_until(lambda: any('rejected' in s.message for s in obs.diagnostics[n_diag:]),
                   20.0, 'rejection reported on /diagnostics', graph)
    reason = next(s.message for s in obs.diagnostics[n_diag:] if 'rejected' in s.message)
    assert 'task_spec.force_frame' in reason and '0.5' in reason
    obs.run_for(0.5, graph)
    assert obs.revision() == revision
    assert list(obs.coefficients[-1].position_d) == before
    p, _ = obs.tip_pose()
    assert abs(p[2] - p0[2]) < 1e-3      # the arm did not go for the rejected target
    log = open(f'{graph.log_dir}/dynamics.log').read()
    assert 'task_spec.force_frame' in log


def task_spec_cli(*args: str):
    """Run `task_spec` (python -m cosmos_commander.task_cli) against the graph; the result."""
    import subprocess
    import sys
    return subprocess.run([sys.executable, '-m', 'cosmos_commander.task_cli', *args,
                           '--timeout', '30'], capture_output=True, text=True, timeout=120)


def test_task_spec_command_line(free_graph):
    # What a user runs (scripts/task_spec): accepted -> status 0 and the arm goes there;
    # rejected by the dynamics node (out of reach) -> status 2 with its reason, arm stays.
    graph, obs = free_graph
    obs.run_for(0.1, graph)
    p0, _ = obs.tip_pose()
    target = p0 + np.array([0.0, -0.02, 0.02])
    done = task_spec_cli('move', '--position', *(f'{v:.6f}' for v in target))
    assert done.returncode == 0, done.stderr
    assert 'accepted: free_motion' in done.stdout, done.stdout
    obs.run_for(2.0, graph)
    p, _ = obs.tip_pose()
    assert np.linalg.norm(p - target) < 1e-3, p - target
    far = task_spec_cli('move', '--position', '3.0', '0.0', '0.5')
    assert far.returncode == 2, (far.returncode, far.stdout, far.stderr)
    assert 'rejected' in far.stderr and 'task_spec.pose_d' in far.stderr, far.stderr
    obs.run_for(0.5, graph)
    p_after, _ = obs.tip_pose()
    assert np.linalg.norm(p_after - p) < 1e-3
