"""
Fault-injection tests of the whole graph: the safe hold (docs/safety.md).

Every scenario checks, over all recorded joint states (effort = the torque the drive
applied): every torque finite, within the PUMA peak torque and within the drive's torque-rate
limit (TorqueGuard: |dGamma| <= rate * dt, dt the simulated time between the two records);
no process crashed; the fault is named (on /safety/state or /diagnostics); and once the
fault is gone /safety/reset brings the arm back under control (it holds its pose to 1 mm).
Tolerances: 1e-9 N m of rounding on the limits.

The bad samples and the bad sensor and coefficient samples (six scenarios with the shipped
configuration) share one graph (conftest.SharedGraph): before each, conftest.back_to_start
brings it back to where it started (not holding, the arm at rest at its start
configuration, the records emptied: each checks its own records); after a failed one the
next gets a fresh graph. The others start graphs of their own (the singularity and joint
limit too: after the six on their graph, its first target after the turn through the
wrist was refused in two runs of two, 0.43 and 0.47 rad from the dynamics node's pose,
while on a fresh graph, run beside it, it passed).
"""

from __future__ import annotations

import copy
import math
import random
import time

from conftest import BackToStart, SharedGraph, URDF
from cosmos_commander.specs import force_spec, motion_spec
from cosmos_control import load_model
from cosmos_description import load_robot
from cosmos_nodes.conversions import wrench_to_array
from cosmos_nodes.lockstep import stamp_to_ns
from fault_injection import BadSample, drop_random, drop_ticks, longest_run, spike, WrenchRelay
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from sensor_msgs.msg import JointState

PEAK_TORQUE = load_model(URDF, load_robot().load_cell_joints).effortLimit   # N m (the URDF)
RATE_LIMIT = PEAK_TORQUE / 0.01                                 # N m/s, puma_sim default
PERIOD = 0.005                                                  # s, 200 Hz
EPS = 1e-9
INJECTED = 'fault_injection'    # frame_id of the samples a test publishes itself


class Safety:
    """The test side of the safety interface (Observer: /safety/state and /safety/reset)."""

    def __init__(self, obs, graph):
        self.obs, self.graph = obs, graph

    @property
    def states(self) -> list:
        return self.obs.safety_states

    @property
    def holding(self) -> bool:
        return self.obs.holding

    @staticmethod
    def state(msg) -> str:
        return next(kv.value for kv in msg.values if kv.key == 'state')

    def wait_hold(self, timeout: float = 30.0) -> str:
        """Spin until the simulator holds; return the reason."""
        self.obs.spin_until(lambda: self.holding, timeout, 'safe hold', self.graph)
        return self.obs.hold_reason

    def reset(self, timeout: float = 30.0) -> str:
        """Call /safety/reset until it succeeds (the fault must be gone); return its message."""
        return self.obs.reset_hold(timeout=timeout, graph=self.graph)

    def diagnostics_since(self, n: int, text: str) -> list:
        return [s.message for s in self.obs.diagnostics[n:] if text in s.message]


def assert_torques_safe(obs) -> int:
    """Check every applied torque recorded so far; return how many ticks were checked."""
    by_tick = {}
    for js in obs.joint_states:
        if js.header.frame_id != INJECTED:     # the test's own bad samples
            by_tick[stamp_to_ns(js.header.stamp)] = np.asarray(js.effort, dtype=float)
    ticks = sorted(by_tick)
    tau = np.array([by_tick[t] for t in ticks])
    assert np.isfinite(tau).all()
    assert (np.abs(tau) <= PEAK_TORQUE + EPS).all(), np.abs(tau).max(axis=0)
    dt = np.diff(np.array(ticks)) * 1e-9
    rate_ok = np.abs(np.diff(tau, axis=0)) <= RATE_LIMIT * dt[:, None] + EPS
    assert rate_ok.all(), np.argwhere(~rate_ok)[:5]
    return len(ticks)


def control_figures(obs, graph, seconds: float = 0.5) -> dict:
    """
    Measure what assert_under_control checks: the pose held, then a 1 cm step taken.

    Returns the drift over ``seconds`` (m), whether the tip moved towards the task's x_d
    instead (the motion integral in contact), the step's revision and final error (m), and
    whether the simulator holds after it.
    """
    obs.run_for(0.1, graph)
    p0, R0 = obs.tip_pose()
    obs.run_for(seconds, graph)
    p1, _ = obs.tip_pose()
    p_d = np.array(next(c for c in reversed(obs.coefficients)
                        if c.header.frame_id == 'base_link').position_d)
    target = p1 + np.array([0.0, 0.0, 0.01])
    revision = obs.send_task(motion_spec(target, R0), graph)
    obs.run_for(1.0, graph)
    p2, _ = obs.tip_pose()
    return {'drift_m': float(np.linalg.norm(p1 - p0)),
            'towards_reference': bool(np.linalg.norm(p1 - p_d) < np.linalg.norm(p0 - p_d)),
            'step_revision': int(revision), 'step_error_m': float(np.linalg.norm(p2 - target)),
            'holding_after_step': bool(obs.holding)}


def assert_under_control(obs, graph, seconds: float = 0.5) -> None:
    """
    Check that the arm holds its pose (to 1 mm) and answers a 1 cm step (to 1 mm).

    In contact, a pose a disturbance left the tip at is taken back by the motion integral
    (cosmos_control.integral) against the table's friction: the tip may then move further,
    but only towards the task's reference x_d (the dynamics node's latest coefficients).
    """
    figures = control_figures(obs, graph, seconds)
    assert figures['drift_m'] < 1e-3 or figures['towards_reference'], figures
    assert figures['step_error_m'] < 1e-3, figures


def real_latest(obs) -> JointState:
    """Return the simulator's newest joint state (not one this test published)."""
    return next(js for js in reversed(obs.joint_states) if js.header.frame_id != INJECTED)


@pytest.fixture(scope='module')
def default_shared(ros, tmp_path_factory):
    """Yield the graph of the scenarios with the shipped configuration (SharedGraph)."""
    reset = BackToStart(real_latest)
    shared = SharedGraph(str(tmp_path_factory.mktemp('safety')), reset=reset,
                         on_start=reset.on_start)
    yield shared
    shared.close()


@pytest.fixture
def default_graph(default_shared, request):
    """Yield the shared graph (graph, observer), back where it started (docstring)."""
    yield from default_shared.scenario(request)


def inject_until(obs, graph, pub, make_bad, seen, tries: int = 40) -> None:
    """
    Publish make_bad(tick) (marked INJECTED) every 50 ms of sim time until seen() holds.

    The readers keep one sample (depth 1): the next good one may replace an injected sample
    before it is read, so it is sent again, at most `tries` times; the caller asserts seen().
    """
    for _ in range(tries):
        bad = make_bad(tick_now(obs))
        bad.header.frame_id = INJECTED
        pub.publish(bad)
        obs.run_for(0.05, graph)
        if seen():
            return


def touch_table(obs, graph, newtons: float = 10.0) -> None:
    p0, R0 = obs.tip_pose()
    obs.send_task(force_spec(newtons, [0.0, 0.0, -1.0], p0, R0, mode='impact_transition',
                             twist=[0.0, 0.0, -0.05, 0.0, 0.0, 0.0]), graph)
    obs.run_for(1.5, graph)
    true = wrench_to_array(obs.contact[-1].wrench)
    assert abs(true[2] + newtons) < 0.5, true


def tick_now(obs) -> int:
    return int(round(obs.sim_time / PERIOD))


def test_kill_each_node_in_turn_during_contact(make_graph):
    graph, obs = make_graph({'puma_sim': {'lockstep_timeout_s': 0.5}})
    safety = Safety(obs, graph)
    for exe in ('position_servo', 'orientation_servo', 'force_sensor', 'dynamics'):
        touch_table(obs, graph)
        graph.kill(exe)
        reason = safety.wait_hold(timeout=60.0)
        expected = {'position_servo': '/position_servo/torque',
                    'orientation_servo': '/orientation_servo/torque',
                    'force_sensor': '/force_sensor/wrench',
                    'dynamics': '/dynamics/coefficients'}[exe]
        assert expected in reason, (exe, reason)
        graph.restart(exe)
        # A restarted node does not resume motion by itself: still holding 1 s later.
        obs.run_for(1.0, graph)
        assert safety.holding, safety.states[-1].message
        safety.reset(timeout=60.0)
        assert_under_control(obs, graph)
    assert assert_torques_safe(obs) > 1000


def test_force_stream_drops_gaps_nan_and_spike(make_graph):
    remaps = {'force_sensor': {'/force_sensor/wrench': '/fault/force_sensor/wrench',
                               '/finger_sensor/raw': '/fault/finger_sensor/raw'}}
    graph, obs = make_graph(remaps=remaps, wait=False)
    mode = {'wrench': None, 'raw': None}

    def via(key):
        def transform(tick, msg):
            return msg if mode[key] is None else mode[key](tick, msg)
        return transform
    WrenchRelay(obs.node, '/fault/force_sensor/wrench', '/force_sensor/wrench', via('wrench'))
    WrenchRelay(obs.node, '/finger_sensor/raw', '/fault/finger_sensor/raw', via('raw'))
    graph.wait_until_publishing(obs.node, timeout=90.0, executor=obs.executor)
    obs.spin_until(lambda: obs.coefficients and obs.joint_states, 30.0,
                   'first coefficients and joint states', graph)
    safety = Safety(obs, graph)
    touch_table(obs, graph)

    def force_error(seconds: float) -> float:
        t0 = obs.sim_time
        obs.run_for(seconds, graph)
        fz = np.array([m.wrench.force.z for m in obs.since(obs.contact, t0)])
        return float(np.sqrt(np.mean((fz + 10.0) ** 2)))

    baseline = force_error(1.0)
    # 10 % of the wrench samples dropped at random: no hold, the force error within 1.2 x.
    start = tick_now(obs)
    mode['wrench'] = drop_random(0.1, seed=5)
    with_drops = force_error(1.0)
    mode['wrench'] = None
    assert not safety.holding, safety.states[-1].message
    dropped = [drop_random(0.1, seed=5)(k, True) is None for k in range(start, tick_now(obs))]
    assert 0.05 < np.mean(dropped) < 0.15 and longest_run(dropped) < 5
    assert with_drops <= 1.2 * baseline + 1e-3, (with_drops, baseline)

    # One 1000 N spike in the raw load-cell reading: dropped by the sensor node, named.
    n_diag = len(obs.diagnostics)
    mode['raw'] = spike(tick_now(obs) + 5, 1000.0)
    obs.run_for(0.2, graph)
    mode['raw'] = None
    assert safety.diagnostics_since(n_diag, 'beyond the sensor range'), obs.diagnostics[-3:]
    assert not safety.holding
    assert max(abs(m.wrench.force.z) for m in obs.contact[-40:]) < 20.0

    # The force-sensor stream stopped for 25 ms (5 ticks in a row at 200 Hz): hold.
    gap = int(round(0.025 / PERIOD))
    first = tick_now(obs) + 5
    mode['wrench'] = drop_ticks(range(first, first + gap))
    reason = safety.wait_hold()
    assert '/force_sensor/wrench' in reason and 'in a row' in reason, reason
    mode['wrench'] = None
    safety.reset()
    assert_under_control(obs, graph)

    # Five non-finite wrench samples in a row: each dropped, then hold.
    touch_table(obs, graph)
    first = tick_now(obs) + 5
    mode['wrench'] = lambda k, m: (BadSample.nan(m, k) if first <= k < first + 5 else m)
    reason = safety.wait_hold()
    assert '/force_sensor/wrench' in reason and 'not finite' in reason, reason
    mode['wrench'] = None
    safety.reset()
    assert_under_control(obs, graph)
    assert assert_torques_safe(obs) > 1000


BAD_KINDS = ('nan', 'inf', 'wrong_length', 'stale')


@pytest.mark.parametrize('topic,reader,word,holds', [
    ('/joint_states', 'position_servo', {'nan': 'not finite', 'inf': 'not finite',
                                         'wrong_length': 'expected 6', 'stale': 'backwards'},
     ()),
    # At the drive a non-finite torque or a stale stamp means hold at once.
    ('/position_servo/torque', 'puma_sim', {'nan': 'not finite', 'inf': 'not finite',
                                            'wrong_length': 'expected 6', 'stale': 'tick'},
     ('nan', 'inf', 'stale')),
    ('/orientation_servo/torque', 'puma_sim', {'nan': 'not finite', 'inf': 'not finite',
                                               'wrong_length': 'expected 6', 'stale': 'tick'},
     ('nan', 'inf', 'stale')),
])
def test_bad_samples_are_dropped_counted_and_named(default_graph, topic, reader, word, holds):
    graph, obs = default_graph
    safety = Safety(obs, graph)
    store = obs.joint_states if topic == '/joint_states' else obs.torques[topic]
    pub = obs.node.create_publisher(JointState, topic, 10)
    for kind in BAD_KINDS:
        obs.run_for(0.1, graph)
        n_diag = len(obs.diagnostics)

        def named():
            return [s for s in obs.diagnostics[n_diag:] if s.name == reader
                    and topic in s.message and word[kind] in s.message]
        inject_until(obs, graph, pub, lambda k: getattr(BadSample, kind)(store[-1], k), named)
        assert named(), f'{reader} did not name the bad {kind} sample on {topic}'
        if kind in holds:
            reason = safety.wait_hold()
            assert topic in reason and word[kind] in reason, reason
            safety.reset()
        else:
            obs.run_for(0.2, graph)
            assert not safety.holding, safety.states[-1].message   # counted, no hold
    # Wrong joint names in the simulator's own stream are refused the same way.
    n_diag = len(obs.diagnostics)
    inject_until(obs, graph, pub, lambda k: BadSample.wrong_names(store[-1], k),
                 lambda: safety.diagnostics_since(n_diag, "expected ['joint1'"))
    assert safety.diagnostics_since(n_diag, "expected ['joint1'"), obs.diagnostics[-3:]
    assert_under_control(obs, graph)
    assert assert_torques_safe(obs) > 100


def spoil(template, kind: str, tick: int):
    """Return a bad copy of a WrenchStamped or DynamicCoefficients sample (kind of BAD_KINDS)."""
    from fault_injection import stamp_tick
    if isinstance(template, WrenchStamped):
        return getattr(BadSample, kind)(template, tick)
    msg = copy.deepcopy(template)           # DynamicCoefficients
    j0 = list(msg.j0)
    if kind == 'stale':
        return stamp_tick(msg, tick - 10)
    if kind == 'wrong_length':
        msg.j0 = j0[:-1]
    else:
        j0[0] = float('nan') if kind == 'nan' else float('inf')
        msg.j0 = j0
    return msg


@pytest.mark.parametrize('topic,reader,words', [
    ('/force_sensor/wrench', 'position_servo',
     {'nan': 'not finite', 'inf': 'not finite', 'stale': 'backwards'}),
    ('/finger_sensor/raw', 'force_sensor',
     {'nan': 'not finite', 'inf': 'not finite', 'stale': 'backwards'}),
    ('/dynamics/coefficients', 'position_servo',
     {'nan': 'must be finite', 'inf': 'must be finite', 'wrong_length': 'values: expected',
      'stale': 'backwards'}),
])
def test_bad_sensor_and_coefficient_samples_are_named(default_graph, topic, reader, words):
    from fault_injection import wrench
    from cosmos_interfaces.msg import DynamicCoefficients
    graph, obs = default_graph
    safety = Safety(obs, graph)
    is_wrench = topic != '/dynamics/coefficients'
    pub = obs.node.create_publisher(WrenchStamped if is_wrench else DynamicCoefficients,
                                    topic, 10)

    def template():
        if topic == '/finger_sensor/raw':
            return wrench(tick_now(obs))      # an ordinary load-cell reading, frame finger
        return obs.wrench[-1] if is_wrench else obs.coefficients[-1]
    for kind, word in words.items():
        obs.run_for(0.1, graph)
        n_diag = len(obs.diagnostics)

        def named():
            return [s for s in obs.diagnostics[n_diag:] if s.name == reader
                    and topic.lstrip('/') in s.message and word in s.message]
        inject_until(obs, graph, pub, lambda k: spoil(template(), kind, k), named)
        assert named(), f'{reader} did not name the bad {kind} sample on {topic}'
    obs.run_for(0.2, graph)
    assert not safety.holding, safety.states[-1].message   # single bad samples: no hold
    assert_under_control(obs, graph)
    assert assert_torques_safe(obs) > 100


def rotate_about_joint5(obs, graph, speed: float, seconds: float) -> None:
    """Turn the finger about joint 5's axis (J0's angular column 5, R0) at `speed` rad/s."""
    q = np.asarray(obs.joint_states[-1].position)
    axis = obs.kin.compute(q).J0[3:, 4]
    p, R = obs.tip_pose()
    obs.send_task(motion_spec(p, R, twist=np.r_[0.0, 0.0, 0.0, speed * axis]), graph)
    obs.run_for(seconds, graph)


def test_singularity_joint_limit_gains_and_exception(make_graph):
    from cosmos_commander.specs import with_gains
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    graph, obs = make_graph()
    safety = Safety(obs, graph)

    # Through the wrist singularity (q5 = 0): finite, limited torques; the status says why.
    n_diag = len(obs.diagnostics)
    rotate_about_joint5(obs, graph, 0.5, 1.6)
    q5 = [js.position[4] for js in obs.joint_states]
    assert min(q5) < 0.0 < max(q5)
    assert safety.diagnostics_since(n_diag, 'near a singularity')
    if safety.holding:
        safety.reset()
    p, R = obs.tip_pose()
    obs.send_task(motion_spec(p, R), graph)
    assert_under_control(obs, graph)

    # Into a joint limit: hold before joint 5 reaches it, named.
    rotate_about_joint5(obs, graph, -1.0, 0.1)
    reason = safety.wait_hold(timeout=60.0)
    assert 'joint5' in reason and 'limit' in reason, reason
    assert min(js.position[4] for js in obs.joint_states) > -math.radians(100.0)
    # Reset leaves the hold only outside the limit margin: a joint held inside it is first
    # moved inward by /safety/recover (Safety.reset calls it when a refusal asks for it).
    model = load_model(URDF, load_robot().load_cell_joints)
    lower, margin = model.lowerPositionLimit[4], 0.1       # joint_limit_margin_rad
    inside = obs.joint_states[-1].position[4] < lower + margin
    n_states = len(safety.states)
    safety.reset()
    recoveries = [kv.value for st in safety.states[n_states:] for kv in st.values
                  if kv.key == 'recovery']
    assert obs.joint_states[-1].position[4] >= lower + margin - 1e-3
    if inside:
        assert 'done' in recoveries, recoveries
    assert_under_control(obs, graph)
    rotate_about_joint5(obs, graph, 1.0, 0.6)      # further from the limit
    p, R = obs.tip_pose()
    obs.send_task(motion_spec(p, R), graph)
    obs.run_for(0.5, graph)
    assert not safety.holding, safety.states[-1].message

    # Gains 100 x too high: the sampled servo would be unstable. Refused at both entrances,
    # the specification (named field and limit, the previous one stays in force) and the
    # dynamics node's gain parameters, so the arm never runs them.
    p, R = obs.tip_pose()
    gains = {'kp_position': 40000.0, 'kv_position': 4000.0, 'kp_orientation': 40000.0,
             'kv_orientation': 4000.0, 'k_f': 1.0, 'k_vf': 60.0, 'k_m': 1.0, 'k_vm': 40.0}
    revision = obs.revision()
    with pytest.raises(ValueError, match='task_spec.gains.kp_position = 40000, kv_position '
                       '= 4000: .*unstable'):
        obs.send_task(with_gains(motion_spec(p, R), gains), graph)
    obs.run_for(0.2, graph)
    assert obs.revision() == revision and not safety.holding
    client = obs.node.create_client(SetParameters, '/dynamics/set_parameters')
    obs.spin_until(client.service_is_ready, 20.0, 'parameter service', graph)
    future = client.call_async(SetParameters.Request(parameters=[
        Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                                  double_value=gains[name]))
        for name in ('kp_position', 'kv_position')]))
    obs.spin_until(future.done, 20.0, 'parameters answered', graph)
    results = future.result().results
    assert not any(r.successful for r in results)
    assert any('unstable' in r.reason and 'kp_position' in r.reason for r in results), results
    assert_under_control(obs, graph)

    # An exception inside a servo callback: logged with its cause, hold, process stays up.
    client = obs.node.create_client(SetParameters, '/orientation_servo/set_parameters')
    obs.spin_until(client.service_is_ready, 20.0, 'parameter service', graph)
    value = ParameterValue(type=ParameterType.PARAMETER_INTEGER,
                           integer_value=tick_now(obs) + 20)
    future = client.call_async(SetParameters.Request(parameters=[
        Parameter(name='fault_injection_exception_tick', value=value)]))
    obs.spin_until(future.done, 20.0, 'parameter set', graph)
    assert future.result().results[0].successful
    reason = safety.wait_hold()
    assert 'orientation_servo' in reason and 'fault injection' in reason, reason
    graph.check_alive()
    safety.reset()
    assert_under_control(obs, graph)
    assert assert_torques_safe(obs) > 1000


def test_shuffled_start_and_conflicting_publishers(make_graph):
    order = ['puma_sim', 'dynamics', 'position_servo', 'orientation_servo', 'force_sensor']
    random.Random(11).shuffle(order)
    graph, obs = make_graph(order=order)
    safety = Safety(obs, graph)
    obs.run_for(0.3, graph)
    assert not safety.holding
    p0, R0 = obs.tip_pose()
    targets = [p0 + np.array([0.0, 0.02, 0.0]), p0 + np.array([0.0, -0.02, 0.0])]
    from cosmos_interfaces.msg import TaskSpec
    from cosmos_nodes.topics import TASK_QOS
    second = obs.node.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
    before = obs.revision()
    obs.task_pub.publish(motion_spec(targets[0], R0))
    second.publish(motion_spec(targets[1], R0))
    # The subscription keeps one (depth 1): one or both are taken, each as a whole.
    obs.spin_until(lambda: obs.revision() > before, 20.0, 'a specification taken', graph)
    obs.run_for(1.5, graph)
    # Each specification is taken whole: the one in force is one of the two, not a mix.
    final = np.asarray(obs.coefficients[-1].position_d)
    assert min(np.linalg.norm(final - t) for t in targets) < 1e-12
    p, _ = obs.tip_pose()
    assert np.linalg.norm(p - final) < 1e-3
    assert assert_torques_safe(obs) > 100


def test_ctrl_c_on_bringup_ends_with_a_hold(ros, tmp_path):
    import os
    import shutil
    import signal
    import subprocess
    import sys

    from conftest import REPO
    from cosmos_commander.observer import Observer
    params = tmp_path / 'cosmos.yaml'
    shutil.copy(os.path.join(REPO, 'config', 'cosmos.yaml'), params)
    log_dir = tmp_path / 'logs'
    proc = subprocess.Popen([sys.executable, '-m', 'cosmos_bringup.graph', '--params-file',
                             str(params), '--log-dir', str(log_dir)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, text=True)
    obs = Observer('ctrl_c_observer')
    states = obs.safety_states
    lines = []
    try:
        # Ctrl-C once the bring-up says every node is up (and this observer sees them).
        deadline = time.monotonic() + 120.0
        while not any('every node is up' in line for line in lines):
            assert proc.poll() is None and time.monotonic() < deadline, lines
            lines.append(proc.stdout.readline())
        obs.spin_until(lambda: len(obs.coefficients) > 10 and states, 120.0, 'graph running')
        os.killpg(proc.pid, signal.SIGINT)
        deadline = time.monotonic() + 30.0
        while proc.poll() is None and time.monotonic() < deadline:
            obs.executor.spin_once(timeout_sec=0.05)
        for _ in range(20):
            obs.executor.spin_once(timeout_sec=0.05)
        output = ''.join(lines) + proc.communicate(timeout=30.0)[0]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        obs.destroy()
    assert proc.returncode == 0, output
    assert states and Safety.state(states[-1]) == 'hold', [s.message for s in states]
    logs = ''.join(open(p).read() for p in log_dir.iterdir())
    assert 'Traceback' not in logs and 'Traceback' not in output
    leftovers = []
    for pid in os.listdir('/proc'):
        if pid.isdigit():
            try:
                with open(f'/proc/{pid}/cmdline', 'rb') as f:
                    if str(params).encode() in f.read():
                        leftovers.append(pid)
            except OSError:
                pass
    assert not leftovers
