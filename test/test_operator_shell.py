"""
The operator's `ros2` verbs against a running graph (the stand-in, cosmos_cli.verbs).

As an operator types them, through the `ros2` on PATH: the lists show the graph's topics
with their types, its nodes and services; `topic info -v` the endpoints' QoS; `echo --once`
prints a joint state that parses as YAML; `hz` of /joint_states in real time at 200 Hz is
the rate the simulator keeps (within 10 %); `param set` of a bad gain is refused with the node's
reason and changes nothing, a good one is taken; `topic pub` of a hold request latches the
safe hold and `service call /safety/reset` brings the arm back. `scripts/task_spec status`
shows the safety state, the task and every stream; `tare` and `reset` call their services,
and a refused reset says why; `scripts/watch` redraws the status until Ctrl-C.

The scenarios in lockstep share one graph (conftest.SharedGraph; the one in real time for
`hz` has its own, after them): before each, every process is up, the simulator is not
holding (/safety/reset if it is) and the dynamics node's kp_position is the value it
started with; the tare comes last.
"""

from __future__ import annotations

import os
import subprocess
import time

from conftest import get_parameters, REPO, reset_hold, set_parameters, SharedGraph
from cosmos_description import load_robot
from cosmos_nodes.topics import CONTROL_QOS, HOLD_REQUEST_TOPIC, SAFETY_RESET_SERVICE
import pytest
import yaml

NODES = ('/puma_sim', '/force_sensor', '/dynamics', '/position_servo', '/orientation_servo')


def ros2(*args, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(['ros2', *args], capture_output=True, text=True, timeout=timeout)


def ros2_together(*commands, timeout: float = 60.0):
    """
    Run several verbs at once, each as ``ros2`` alone would; their CompletedProcesses in order.

    Each verb spins discovery for its whole --spin-time (cosmos_cli.verbs.SPIN_TIME_S):
    six one after another took 37.5 s of a fresh clone's run, side by side they wait once.
    """
    procs = [subprocess.Popen(['ros2', *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True) for args in commands]
    deadline = time.monotonic() + timeout
    results = []
    try:
        for proc in procs:
            out, err = proc.communicate(timeout=max(0.1, deadline - time.monotonic()))
            results.append(subprocess.CompletedProcess(proc.args, proc.returncode, out, err))
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    return results


def ros2_while_spinning(obs, graph, *args, timeout: float = 60.0):
    """Run a verb while the observer spins (lockstep goes on without it, but its reads do)."""
    proc = subprocess.Popen(['ros2', *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + timeout
    try:
        while proc.poll() is None:
            if time.monotonic() > deadline:
                raise TimeoutError(f'ros2 {" ".join(args)}: still running after {timeout} s')
            obs.run_for(0.02, graph)
        out, err = proc.communicate()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


class ShellReset:
    """The known state of the shared graph (module docstring)."""

    def __init__(self):
        self.kp_position = None       # the dynamics node's, when the graph started

    def __call__(self, graph, obs) -> None:
        reset_hold(graph, obs)
        kp, = get_parameters(obs, graph, 'dynamics', 'kp_position')
        if kp != self.kp_position:
            assert set_parameters(obs, graph, 'dynamics',
                                  kp_position=self.kp_position) == [(True, '')]

    def on_start(self, graph, obs) -> None:
        self.kp_position, = get_parameters(obs, graph, 'dynamics', 'kp_position')


@pytest.fixture(scope='module')
def shell(ros, tmp_path_factory):
    """Yield the lockstep scenarios' graph (SharedGraph): stopped after the module."""
    reset = ShellReset()
    shared = SharedGraph(str(tmp_path_factory.mktemp('shell')), reset=reset,
                         on_start=reset.on_start)
    yield shared
    shared.close()


@pytest.fixture
def shell_graph(shell, request):
    """Yield the shared graph (graph, observer) in its known state (module docstring)."""
    yield from shell.scenario(request)


def test_the_lists_and_infos_show_the_graph(shell_graph):
    graph, obs = shell_graph
    topics, nodes, info, services, endpoint, missing = ros2_together(
        ('topic', 'list', '-t'), ('node', 'list'), ('node', 'info', '/puma_sim'),
        ('service', 'list', '-t'), ('topic', 'info', '/joint_states', '-v'),
        ('node', 'info', '/no_such_node'))
    assert topics.returncode == 0, topics.stderr
    lines = set(topics.stdout.splitlines())
    for line in ('/joint_states [sensor_msgs/msg/JointState]',
                 '/dynamics/coefficients [cosmos_interfaces/msg/DynamicCoefficients]',
                 '/force_sensor/wrench [geometry_msgs/msg/WrenchStamped]',
                 '/safety/state [diagnostic_msgs/msg/DiagnosticStatus]',
                 '/task_spec [cosmos_interfaces/msg/TaskSpec]'):
        assert line in lines, topics.stdout
    assert set(NODES) <= set(nodes.stdout.split()), nodes.stdout
    assert info.returncode == 0, info.stderr
    servers = info.stdout.split('Service Servers:')[1]
    assert f'{SAFETY_RESET_SERVICE}: std_srvs/srv/Trigger' in servers, info.stdout
    assert '/joint_states: sensor_msgs/msg/JointState' in info.stdout.split('Publishers:')[1]
    assert '/force_sensor/tare [std_srvs/srv/Trigger]' in services.stdout.splitlines()
    assert 'Type: sensor_msgs/msg/JointState' in endpoint.stdout
    assert 'Publisher count: 1' in endpoint.stdout, endpoint.stdout
    publisher = endpoint.stdout.split('Subscription count:')[0]
    assert 'Node name: puma_sim' in publisher and 'Endpoint type: PUBLISHER' in publisher
    assert f'Reliability: {CONTROL_QOS.reliability.name}' in publisher, endpoint.stdout
    assert missing.returncode == 1 and "Unable to find node '/no_such_node'" in missing.stderr


def test_echo_once_prints_a_joint_state_and_a_field(shell_graph):
    graph, obs = shell_graph
    echo = ros2_while_spinning(obs, graph, 'topic', 'echo', '/joint_states', '--once',
                               '--timeout', '20')
    assert echo.returncode == 0, echo.stderr
    document = echo.stdout.split('\n---')[0]
    msg = yaml.safe_load(document)
    assert msg['name'] == list(load_robot().arm_joints)
    assert len(msg['position']) == len(msg['velocity']) == 6
    stamp = ros2_while_spinning(obs, graph, 'topic', 'echo', '/joint_states', '--once',
                                '--field', 'header.stamp', '--timeout', '20')
    assert set(yaml.safe_load(stamp.stdout.split('\n---')[0])) == {'sec', 'nanosec'}
    bad = ros2('topic', 'echo', '/joint_states', '--once', '--field', 'header.stamps',
               '--timeout', '5')
    assert bad.returncode == 2 and "'stamps' is not a field" in bad.stderr, bad


def test_param_set_is_judged_by_the_node(shell_graph):
    graph, obs = shell_graph
    before = ros2('param', 'get', '/dynamics', 'kp_position')
    assert before.returncode == 0 and before.stdout.startswith('Double value is: '), before
    refused = ros2('param', 'set', '/dynamics', 'kp_position', '-5')
    assert refused.returncode == 2, refused
    assert refused.stderr.startswith('Setting parameter failed: '), refused.stderr
    assert "'kp_position'" in refused.stderr and '-5' in refused.stderr, refused.stderr
    assert ros2('param', 'get', '/dynamics', 'kp_position').stdout == before.stdout
    taken = ros2('param', 'set', '/dynamics', 'kp_position', '300')
    assert taken.returncode == 0 and taken.stdout.strip() == 'Set parameter successful'
    assert ros2('param', 'get', '/dynamics', 'kp_position').stdout.strip() == \
        'Double value is: 300.0'
    names = ros2('param', 'list', '/dynamics')
    assert '  kp_position' in names.stdout.splitlines() and names.returncode == 0
    assert ros2('param', 'get', '/no_such_node', 'x', '--timeout', '2').returncode == 1
    unknown = ros2('param', 'get', '/dynamics', 'no_such_parameter')
    assert unknown.returncode == 1 and unknown.stdout.strip() == 'Parameter not set.'


def test_a_published_hold_request_holds_and_the_reset_service_releases(shell_graph):
    graph, obs = shell_graph
    pub = ros2_while_spinning(
        obs, graph, 'topic', 'pub', '--once', HOLD_REQUEST_TOPIC,
        'diagnostic_msgs/msg/DiagnosticStatus', '{name: operator, message: shell test}')
    assert pub.returncode == 0, pub.stderr
    obs.spin_until(lambda: obs.holding, 20.0, 'the hold', graph)
    assert 'operator: shell test' in obs.hold_reason
    obs.run_for(0.3, graph)          # the hold brings the arm to rest
    for _ in range(10):
        call = ros2_while_spinning(obs, graph, 'service', 'call', SAFETY_RESET_SERVICE,
                                   'std_srvs/srv/Trigger')
        assert call.returncode == 0, call.stderr
        if 'success=True' in call.stdout:
            break
        obs.run_for(0.2, graph)
    assert 'response:\nstd_srvs.srv.Trigger_Response(success=True' in call.stdout, call.stdout
    obs.spin_until(lambda: not obs.holding, 20.0, 'running again', graph)


@pytest.mark.parametrize('args, code, message', [
    (('topic', 'pub', '--once', '/x', 'geometry_msgs/msg/WrenchStamped', '{wrench: {forse: 1}}'),
     2, "field 'wrench.forse': not a field of geometry_msgs/msg/Wrench"),
    (('service', 'call', '/x', 'std_srvs/srv/Nope'), 2, "type 'std_srvs/srv/Nope'"),
    (('topic', 'echo', '/no_such_topic', '--timeout', '1'), 1,
     'topic [/no_such_topic] does not appear to be published yet'),
])
def test_bad_input_is_named(args, code, message):
    result = ros2(*args)
    assert result.returncode == code, result
    assert message in result.stderr, result.stderr


def test_watch_redraws_the_status_and_stops_on_ctrl_c(shell_graph):
    import signal
    graph, obs = shell_graph
    proc = subprocess.Popen([os.path.join(REPO, 'scripts', 'watch'), '--period', '0.25'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        obs.run_for(1.0, graph)
        # Ctrl-C after 8 s of redraws, and only once its node is up: on a loaded host the
        # start of the process (its imports) alone can take that long (rich draws to a
        # pipe at the end only, so the output cannot tell)
        start = time.monotonic()
        while time.monotonic() < start + 8.0 or 'watch' not in obs.node.get_node_names():
            assert time.monotonic() < start + 60.0 and proc.poll() is None, \
                'scripts/watch: no node after 60 s'
            obs.run_for(0.05, graph)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    assert 'safety: running' in out, out
    assert '/joint_states' in out and ' Hz, last ' in out, out
    bad = subprocess.run([os.path.join(REPO, 'scripts', 'watch'), '--period', '0.01'],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and '--period = 0.01: must be in [0.05, 600] s' in bad.stderr


TASK_SPEC = os.path.join(REPO, 'scripts', 'task_spec')


def task_spec(obs, graph, *args: str) -> subprocess.CompletedProcess:
    """Run scripts/task_spec as the operator does (the observer spins meanwhile)."""
    proc = subprocess.Popen([TASK_SPEC, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.monotonic() + 60.0
    while proc.poll() is None:
        assert time.monotonic() < deadline, f'task_spec {args} did not end'
        obs.run_for(0.02, graph)
    out, err = proc.communicate()
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def test_task_spec_status_tare_and_reset(shell_graph):
    graph, obs = shell_graph
    status = task_spec(obs, graph, 'status')
    assert status.returncode == 0, status.stderr
    lines = status.stdout.splitlines()
    assert lines[0] == 'safety: running', status.stdout
    assert lines[1].startswith('task: specification ') and 'free_motion' in lines[1], lines
    for topic in ('/joint_states', '/force_sensor/wrench', '/dynamics/coefficients',
                  '/position_servo/torque', '/orientation_servo/torque'):
        row = next(line for line in lines if line.split()[:1] == [topic])
        assert ' Hz, last ' in row and 'SILENT' not in row, row
    tare = task_spec(obs, graph, 'tare')
    assert tare.returncode == 0 and 'as the bias' in tare.stdout, tare
    assert task_spec(obs, graph, 'reset').stdout.strip() == \
        'task_spec: /safety/reset: not holding'

    pub = ros2_while_spinning(
        obs, graph, 'topic', 'pub', '--once', HOLD_REQUEST_TOPIC,
        'diagnostic_msgs/msg/DiagnosticStatus', '{name: operator, message: status test}')
    assert pub.returncode == 0, pub.stderr
    obs.spin_until(lambda: obs.holding, 20.0, 'the hold', graph)
    held = task_spec(obs, graph, 'status')
    assert held.stdout.splitlines()[0].startswith('safety: HOLD: operator: status test'), \
        held.stdout
    for _ in range(10):
        reset = task_spec(obs, graph, 'reset')
        if reset.returncode == 0:
            break
        assert reset.returncode == 2 and '/safety/reset refused: ' in reset.stderr, reset
        obs.run_for(0.2, graph)
    assert reset.returncode == 0, reset
    obs.spin_until(lambda: not obs.holding, 20.0, 'running again', graph)


def test_hz_of_joint_states_in_real_time_is_the_simulators_rate(make_graph):
    # In real time at 200 Hz the simulator publishes a joint state per tick of its timer;
    # the rate it keeps is measured here too, from the stamps it sends (ticks of simulated
    # time per second of wall time while hz ran), so a loaded host does not fail the tool.
    graph, obs = make_graph({'/**': {'lockstep': False}})
    obs.run_for(0.2, graph)
    wall0, sim0 = time.monotonic(), obs.sim_time
    hz = ros2_while_spinning(obs, graph, 'topic', 'hz', '/joint_states', '--timeout', '5')
    wall1, sim1 = time.monotonic(), obs.sim_time
    assert hz.returncode == 0, hz.stderr
    rates = [float(line.split()[-1]) for line in hz.stdout.splitlines()
             if line.startswith('average rate:')]
    assert rates, hz.stdout
    kept = (sim1 - sim0) * 200.0 / (wall1 - wall0)      # the simulator's ticks per second
    assert abs(rates[-1] - kept) <= 0.1 * kept, (kept, hz.stdout)
    assert kept <= 200.0 * 1.1, kept
