"""
Fixtures for whole-graph tests: the five nodes as separate processes, always stopped.

The test process has its own rclpy node (an Observer) that publishes task specifications and
records what the graph publishes, indexed by simulated time.
"""

from __future__ import annotations

import os
from typing import List

from cosmos_bringup.graph import CosmosGraph, start_observed_graph
from cosmos_commander.specs import motion_spec
from cosmos_control import inverse_kinematics, load_model, OperationalSpaceModel
from cosmos_description import load_robot
from cosmos_nodes.runtime import lint_tests_first
import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters, SetParameters
import rclpy
from rclpy.parameter import Parameter, parameter_value_to_python
from sensor_msgs.msg import JointState

REPO = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
URDF = load_robot().urdf_path


@pytest.fixture(scope='session')
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


_RUNNING: List[CosmosGraph] = []
_SHARED: List['SharedGraph'] = []


def start_graph(log_dir: str, overrides=None, order=None, wait: bool = True, name='observer',
                remaps=None, params_files=(), compose=(), robot=None, commander=False):
    """
    Start a graph and an Observer; the caller stops both (see the fixtures).

    robot: cosmos_description's robot of every node (None: the default, the PUMA).
    commander: the task commander too, as scripts/bringup starts it.

    Two graphs on one ROS domain would hear each other's topics: refuse a second one. A
    module's shared graph (SharedGraph) is stopped first (its next scenario starts anew).
    """
    for shared in _SHARED:
        shared.stop()
    running = [g for g in _RUNNING if any(p.popen.poll() is None for p in g.processes)]
    assert not running, 'another graph is still running in this domain'
    graph, observer = start_observed_graph(log_dir, overrides, order, wait,
                                           name=f'graph_test_{name}',
                                           urdf=URDF if robot is None else None,
                                           remaps=remaps, params_files=params_files,
                                           compose=compose, robot=robot, commander=commander)
    _RUNNING.append(graph)
    return graph, observer


def set_parameters(obs, graph, node: str, **values):
    """
    Set parameters of ``node`` through its parameter service (`ros2 param set`).

    Returns [(successful, reason)], one per parameter, in the order given.
    """
    client = obs.node.create_client(SetParameters, f'/{node}/set_parameters')
    obs.spin_until(client.service_is_ready, 20.0, f'{node} parameter service', graph)
    future = client.call_async(SetParameters.Request(
        parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]))
    obs.spin_until(future.done, 20.0, f'{node} set_parameters', graph)
    return [(r.successful, r.reason) for r in future.result().results]


@pytest.fixture
def make_graph(ros, tmp_path):
    """Return a factory starting graphs with parameter overrides; all are stopped after."""
    started = []

    def factory(overrides=None, order=None, wait: bool = True, remaps=None, params_files=(),
                compose=(), robot=None):
        pair = start_graph(str(tmp_path / f'graph{len(started)}'), overrides, order, wait,
                           name=f'observer{len(started)}', remaps=remaps,
                           params_files=params_files, compose=compose, robot=robot)
        started.append(pair)
        return pair

    yield factory
    for graph, observer in started:
        observer.destroy()
        graph.stop()


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    """Keep each phase's report on the test item (SharedGraph.scenario reads the call's)."""
    outcome = yield
    report = outcome.get_result()
    setattr(item, f'report_{report.when}', report)


class SharedGraph:
    """
    One graph for the scenarios of a module that it suits (one simulation for many tests).

    scenario(request) is a function-scoped fixture's body: it yields (graph, observer), the
    module's graph started for its first scenario; before every later one ``reset(graph,
    observer)`` brings it back to a known state (raising when it cannot: that scenario
    fails, and the next gets a fresh graph); after a scenario that failed, the next one gets
    a fresh graph too. ``on_start(graph, observer)``, given, is called on every graph
    started (to note the state a reset returns to). ``start`` are start_graph's arguments.
    stop() ends the graph (start_graph calls it before starting another), close() too and
    forgets this one (the module fixture's finalizer: always called).
    """

    def __init__(self, log_dir: str, reset=None, on_start=None, **start):
        self.log_dir, self.reset, self.on_start, self.start = log_dir, reset, on_start, start
        self.pair = None
        self.ok = False
        self.started = 0
        _SHARED.append(self)

    def stop(self) -> None:
        if self.pair is not None:
            graph, observer = self.pair
            self.pair, self.ok = None, False
            observer.destroy()
            graph.stop()

    def close(self) -> None:
        """Stop the graph; this one is done (the module fixture's finalizer)."""
        self.stop()
        if self in _SHARED:
            _SHARED.remove(self)

    def get(self):
        """Return the graph and its Observer, reset or fresh (class docstring)."""
        if self.pair is not None and self.ok:
            self.ok = False             # until the reset and the scenario have passed
            if self.reset is not None:
                self.reset(*self.pair)
        else:
            self.stop()
            self.started += 1
            self.pair = start_graph(os.path.join(self.log_dir, f'graph{self.started}'),
                                    name=f'shared{self.started}', **self.start)
            if self.on_start is not None:
                self.on_start(*self.pair)
        return self.pair

    def scenario(self, request):
        pair = self.get()
        yield pair
        report = getattr(request.node, 'report_call', None)
        self.ok = report is not None and report.passed


class BackToStart:
    """A SharedGraph's reset: back_to_start, to the joint positions the graph started at."""

    def __init__(self, latest=None):
        self.latest = latest or (lambda obs: obs.joint_states[-1])
        self.start_q = None

    def on_start(self, graph, obs) -> None:
        self.start_q = np.asarray(self.latest(obs).position, dtype=float)

    def __call__(self, graph, obs) -> None:
        back_to_start(graph, obs, self.start_q, latest=lambda: self.latest(obs))


def reset_hold(graph, obs) -> None:
    """Bring the graph to a known state: every process up, the simulator not holding."""
    graph.check_alive()
    if obs.holding:
        obs.reset_hold(graph=graph)
    assert not obs.holding, obs.hold_reason


START_TOLERANCE_M = 1e-3     # back at the start: the tip within this of its start, ...
START_TOLERANCE_RAD = 1e-2   # ... every joint within this of its start (the same branch),
START_REST_RPS = 1e-2        # ... and slower than this


def back_to_start(graph, obs, start_q, latest=None, timeout: float = 15.0) -> None:
    """
    Bring a shared graph back to where it started: a known state for the next scenario.

    Every process up, the simulator not holding (/safety/reset, and /safety/recover if a
    refusal asks for it), the tip moved back to its start pose (free motion, eq. 9) and at
    rest there: START_TOLERANCE_M, every joint within START_TOLERANCE_RAD of ``start_q``
    (rad) and slower than START_REST_RPS. Then the Observer's records are emptied (the
    /safety/state history stays: the holding flag is its latest), so that a scenario's
    checks cover its own records (and the move back). latest(): the newest joint state
    of the simulator (default: the Observer's newest; a test publishing joint states of
    its own leaves those out). Raises (AssertionError, TimeoutError) when it cannot.
    """
    latest = latest or (lambda: obs.joint_states[-1])
    reset_hold(graph, obs)
    start_q = np.asarray(start_q, dtype=float)
    p0, R0 = obs.tip_pose(_state(start_q))
    obs.send_task(motion_spec(p0, R0), graph, timeout=timeout)

    def at_start() -> bool:
        js = latest()
        q = np.asarray(js.position, dtype=float)
        return (np.linalg.norm(obs.tip_pose(js)[0] - p0) < START_TOLERANCE_M
                and np.abs(q - start_q).max() < START_TOLERANCE_RAD
                and np.abs(np.asarray(js.velocity, dtype=float)).max() < START_REST_RPS)
    obs.spin_until(at_start, timeout, 'the arm at rest where the graph started', graph)
    assert not obs.holding, obs.hold_reason
    for records in (obs.joint_states, obs.coefficients, obs.wrench, obs.contact,
                    obs.diagnostics, *obs.torques.values()):
        records.clear()
    obs.spin_until(lambda: obs.joint_states and obs.coefficients, timeout,
                   'joint states and coefficients again', graph)


def _state(q) -> JointState:
    msg = JointState()
    msg.position = [float(v) for v in q]
    return msg


def get_parameters(obs, graph, node: str, *names: str) -> list:
    """Return the values of parameters of ``node`` (`ros2 param get`), in the order given."""
    client = obs.node.create_client(GetParameters, f'/{node}/get_parameters')
    obs.spin_until(client.service_is_ready, 20.0, f'{node} parameter service', graph)
    future = client.call_async(GetParameters.Request(names=list(names)))
    obs.spin_until(future.done, 20.0, f'{node} get_parameters', graph)
    obs.node.destroy_client(client)
    return [parameter_value_to_python(v) for v in future.result().values]


#: config/cosmos_mujoco.yaml: the MuJoCo plant with the rotor inertias, in every model too.
MUJOCO_FILES = (os.path.join(REPO, 'config', 'cosmos_mujoco.yaml'),)


def simulator_params() -> dict:
    """Return the simulator's parameters with config/cosmos.yaml (defaults and the file)."""
    from cosmos_bringup.graph import simulator_parameters
    return simulator_parameters([os.path.join(REPO, 'config', 'cosmos.yaml')])


def incline_start():
    """Return a configuration 4 cm above the incline's top centre, finger along -normal."""
    params = simulator_params()
    roll, pitch, yaw = params['incline.rpy']
    import pinocchio as pin
    R_incline = pin.rpy.rpyToMatrix(roll, pitch, yaw)
    normal = R_incline[:, 2]
    top = np.asarray(params['incline.center']) + normal * params['incline.size'][2] / 2
    robot = load_robot()
    kin = OperationalSpaceModel(load_model(URDF, robot.load_cell_joints),
                                frame=robot.contact_frame)
    q_home = np.asarray(params['initial_q'])
    _, R_home = kin.contact_pose(q_home)
    p_start = top + 0.04 * normal
    R_start = R_incline @ R_home
    q = inverse_kinematics(kin, q_home, p_start, R_start, position_tolerance=1e-12,
                           orientation_tolerance=1e-12).q
    return q, p_start, R_start, normal


def pytest_collection_modifyitems(config, items):
    """Run the lint tests first (cosmos_nodes.runtime.lint_tests_first says why)."""
    lint_tests_first(items)


TASK_SPEC = os.path.join(REPO, 'scripts', 'task_spec')


def run_task_spec(graph, obs, *args: str, expect: int = 0, wall_s: float = 120.0) -> str:
    """
    Run scripts/task_spec (a process of its own) while the Observer records; return its output.

    Asserts its exit status is ``expect`` and that it ends within ``wall_s`` of wall time.
    """
    import subprocess
    import time
    proc = subprocess.Popen([TASK_SPEC, *args, '--timeout', '60'], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + wall_s
    while proc.poll() is None:
        assert time.monotonic() < deadline, f'task_spec {args} did not end'
        graph.check_alive()
        obs.executor.spin_once(timeout_sec=0.01)
        for _ in range(50):
            obs.executor.spin_once(timeout_sec=0.0)
    out = proc.stdout.read()
    assert proc.returncode == expect, (args, proc.returncode, out)
    return out
