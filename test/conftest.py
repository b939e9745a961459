"""Fixtures for whole-graph tests: the five nodes as separate processes, always stopped.

The test process has its own rclpy node (an Observer) that publishes task specifications and
records what the graph publishes, indexed by simulated time.
"""

from __future__ import annotations

import os
import time
from typing import Callable, Dict, List, Optional

import numpy as np
import pytest

import rclpy  # noqa: E402
import rclpy.executors  # noqa: E402

from cosmos_bringup.graph import CosmosGraph  # noqa: E402
from cosmos_control import OperationalSpaceModel, load_puma_model  # noqa: E402
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec  # noqa: E402
from cosmos_nodes.common import CONTROL_QOS, STATUS_QOS, TASK_QOS, stamp_to_ns  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
URDF = os.path.join(REPO, 'urdf', 'puma560.urdf')


@pytest.fixture(scope='session')
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


class Observer:
    """Records the graph's topics; spins until conditions on simulated time hold."""

    def __init__(self, name: str = 'graph_test_observer'):
        self.node = rclpy.create_node(name)
        self.executor = rclpy.executors.SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.kin = OperationalSpaceModel(load_puma_model(URDF), frame='finger_contact')
        self.joint_states: List[JointState] = []
        self.coefficients: List[DynamicCoefficients] = []
        self.wrench: List[WrenchStamped] = []
        self.contact: List[WrenchStamped] = []
        self.torques: Dict[str, List[JointState]] = {'/position_servo/torque': [],
                                                     '/orientation_servo/torque': []}
        self.diagnostics: List = []
        n = self.node
        n.create_subscription(JointState, '/joint_states', self.joint_states.append, CONTROL_QOS)
        n.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                              self.coefficients.append, CONTROL_QOS)
        n.create_subscription(WrenchStamped, '/force_sensor/wrench', self.wrench.append,
                              CONTROL_QOS)
        n.create_subscription(WrenchStamped, '/puma_sim/contact', self.contact.append,
                              CONTROL_QOS)
        for topic, store in self.torques.items():
            n.create_subscription(JointState, topic, store.append, CONTROL_QOS)
        n.create_subscription(DiagnosticArray, '/diagnostics',
                              lambda m: self.diagnostics.extend(m.status), STATUS_QOS)
        self.task_pub = n.create_publisher(TaskSpec, '/task_spec', TASK_QOS)

    # ------------------------------------------------------------------ time
    @property
    def sim_time(self) -> float:
        if not self.joint_states:
            return -1.0
        return stamp_to_ns(self.joint_states[-1].header.stamp) * 1e-9

    def spin_until(self, predicate: Callable[[], bool], timeout: float, what: str,
                   graph: Optional[CosmosGraph] = None) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if graph is not None:
                graph.check_alive()
            if time.monotonic() > deadline:
                raise TimeoutError(f'{what}: not reached within {timeout} s wall time '
                                   f'(sim time {self.sim_time:.3f} s)')
            self.executor.spin_once(timeout_sec=0.01)
            for _ in range(50):         # drain what is ready: one callback per spin_once
                self.executor.spin_once(timeout_sec=0.0)

    def run_for(self, sim_seconds: float, graph: CosmosGraph, timeout: float = 120.0) -> None:
        target = self.sim_time + sim_seconds
        self.spin_until(lambda: self.sim_time >= target, timeout,
                        f'sim time {target:.3f} s', graph)

    # ------------------------------------------------------------------ tasks
    def revision(self) -> int:
        return self.coefficients[-1].task_revision if self.coefficients else -1

    def send_task(self, spec: TaskSpec, graph: CosmosGraph, expect_accept: bool = True,
                  timeout: float = 30.0) -> None:
        before = self.revision()
        self.spin_until(lambda: self.task_pub.get_subscription_count() > 0, timeout,
                        'dynamics subscribed to /task_spec', graph)
        self.task_pub.publish(spec)
        if expect_accept:
            self.spin_until(lambda: self.revision() > before, timeout,
                            'task specification accepted', graph)

    # ------------------------------------------------------------------ readings
    def tip_pose(self, js: Optional[JointState] = None):
        js = js or self.joint_states[-1]
        return self.kin.contact_pose(np.asarray(js.position, dtype=float))

    def since(self, records: list, t0: float) -> list:
        return [m for m in records if stamp_to_ns(m.header.stamp) * 1e-9 >= t0 - 1e-12]

    def destroy(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


_RUNNING: List[CosmosGraph] = []


def start_graph(log_dir: str, overrides=None, order=None, wait: bool = True, name='observer'):
    """Start a graph and an Observer; the caller stops both (see the fixtures).

    Two graphs on one ROS domain would hear each other's topics: refuse a second one.
    """
    running = [g for g in _RUNNING if any(p.popen.poll() is None for p in g.processes)]
    assert not running, 'another graph is still running in this domain'
    graph = CosmosGraph(overrides=overrides or {}, order=order, log_dir=log_dir)
    observer = None
    _RUNNING.append(graph)
    try:
        graph.start()
        observer = Observer(f'graph_test_{name}')
        if wait:
            graph.wait_until_publishing(observer.node, timeout=90.0,
                                        executor=observer.executor)
            observer.spin_until(lambda: len(observer.coefficients) > 0, 30.0,
                                'first coefficients', graph)
    except BaseException:
        if observer is not None:
            observer.destroy()
        graph.stop()
        raise
    return graph, observer


@pytest.fixture
def make_graph(ros, tmp_path):
    """Factory: start a graph with parameter overrides; every graph is stopped afterwards."""
    started = []

    def factory(overrides=None, order=None, wait: bool = True):
        pair = start_graph(str(tmp_path / f'graph{len(started)}'), overrides, order, wait,
                           name=f'observer{len(started)}')
        started.append(pair)
        return pair

    yield factory
    for graph, observer in started:
        observer.destroy()
        graph.stop()


def config_params(node: str) -> dict:
    """The parameters config/cosmos.yaml gives a node (merged with the '/**' section)."""
    import yaml
    with open(os.path.join(REPO, 'config', 'cosmos.yaml')) as f:
        data = yaml.safe_load(f)
    return {**data['/**']['ros__parameters'], **data.get(node, {}).get('ros__parameters', {})}


def inverse_kinematics(kin: OperationalSpaceModel, q0, p_d, R_d, iterations: int = 100):
    """Newton iterations on the contact pose (test helper, not a controller)."""
    from cosmos_control import orientation_error
    q = np.array(q0, dtype=float)
    for _ in range(iterations):
        p, R = kin.contact_pose(q)
        err = np.r_[p - p_d, orientation_error(R, R_d)]
        if np.linalg.norm(err) < 1e-12:
            break
        q = q - np.linalg.solve(kin.compute(q).J0, err)
    return q


def incline_start():
    """Configuration 4 cm above the inclined plane's top centre, finger along -normal."""
    params = config_params('puma_sim')
    roll, pitch, yaw = params['incline.rpy']
    import pinocchio as pin
    R_incline = pin.rpy.rpyToMatrix(roll, pitch, yaw)
    normal = R_incline[:, 2]
    top = np.asarray(params['incline.center']) + normal * params['incline.size'][2] / 2
    kin = OperationalSpaceModel(load_puma_model(URDF), frame='finger_contact')
    q_home = np.asarray(params['initial_q'])
    _, R_home = kin.contact_pose(q_home)
    p_start = top + 0.04 * normal
    R_start = R_incline @ R_home
    q = inverse_kinematics(kin, q_home, p_start, R_start)
    return q, p_start, R_start, normal
