"""
Fixtures for whole-graph tests: the five nodes as separate processes, always stopped.

The test process has its own rclpy node (an Observer) that publishes task specifications and
records what the graph publishes, indexed by simulated time.
"""

from __future__ import annotations

import os
from typing import List

from cosmos_bringup.graph import CosmosGraph, start_observed_graph
from cosmos_control import inverse_kinematics, load_model, OperationalSpaceModel
from cosmos_description import load_robot
from cosmos_nodes.runtime import lint_tests_first
import numpy as np
import pytest
import rclpy

REPO = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
URDF = load_robot().urdf_path


@pytest.fixture(scope='session')
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


_RUNNING: List[CosmosGraph] = []


def start_graph(log_dir: str, overrides=None, order=None, wait: bool = True, name='observer',
                remaps=None, params_files=(), compose=(), robot=None, commander=False):
    """
    Start a graph and an Observer; the caller stops both (see the fixtures).

    robot: cosmos_description's robot of every node (None: the default, the PUMA).
    commander: the task commander too, as scripts/bringup starts it.

    Two graphs on one ROS domain would hear each other's topics: refuse a second one.
    """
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
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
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
