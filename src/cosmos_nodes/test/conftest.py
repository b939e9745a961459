"""
Fixtures of the cosmos_nodes tests: rclpy in this process only, the URDF, a test harness.

The nodes under test run in the pytest process, spun by one SingleThreadedExecutor together
with a test-side node. ROS_AUTOMATIC_DISCOVERY_RANGE=OFF keeps them from discovering any
other process (nodes of one process still see each other), so that these tests neither
hear nor disturb a graph that another package's tests (or a demo) run on the same domain.
"""

import os
import time
from typing import Callable, List, Optional

from cosmos_description import load_robot
import cosmos_nodes.node as node_module
from cosmos_nodes.runtime import lint_tests_first
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node


@pytest.fixture(scope='session')
def urdf_path() -> str:
    return load_robot().urdf_path


def controller_model(urdf_path: str = None):
    """Return the controller's model of the robot (cosmos_description), as the nodes load it."""
    from cosmos_control import load_model, OperationalSpaceModel
    robot = load_robot()
    return OperationalSpaceModel(load_model(urdf_path or robot.urdf_path,
                                            robot.load_cell_joints),
                                 frame=robot.contact_frame)


@pytest.fixture(scope='session')
def ros(urdf_path):
    """Initialise rclpy once, isolated from other processes; urdf_path given to every node."""
    old_range = os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'
    rclpy.init(args=['cosmos_nodes_tests', '--ros-args', '-p', f'urdf_path:={urdf_path}'])
    yield
    rclpy.try_shutdown()
    if old_range is None:
        os.environ.pop('ROS_AUTOMATIC_DISCOVERY_RANGE', None)
    else:
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = old_range


class Harness:
    """A test-side node and one executor spinning it together with the nodes under test."""

    def __init__(self) -> None:
        self.node = rclpy.create_node('cosmos_nodes_test_harness')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._nodes: List[Node] = [self.node]

    def add(self, node: Node) -> Node:
        """Spin `node` with the harness; it is destroyed at the end of the test."""
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def record(self, msg_type, topic: str, qos) -> list:
        """Subscribe the harness node to `topic`; return the list the messages go to."""
        received: list = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def spin_until(self, done: Callable[[], bool], timeout: float = 5.0,
                   action: Optional[Callable[[], None]] = None, what: str = 'condition'):
        """Spin until `done()` holds, calling `action()` before every spin; fail on timeout."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if action is not None:
                action()
            self.executor.spin_once(timeout_sec=0.01)
            if done():
                return
        pytest.fail(f'timed out after {timeout} s waiting for {what}')

    def spin_for(self, duration: float, action: Optional[Callable[[], None]] = None):
        """Spin for `duration` seconds (wall time), calling `action()` before every spin."""
        deadline = time.monotonic() + duration
        while time.monotonic() < deadline:
            if action is not None:
                action()
            self.executor.spin_once(timeout_sec=0.01)

    def close(self) -> None:
        self.executor.shutdown()
        for node in reversed(self._nodes):
            node.destroy_node()


@pytest.fixture
def harness(ros):
    h = Harness()
    yield h
    h.close()


@pytest.fixture
def deserialized(monkeypatch) -> list:
    """Return the list of the types CosmosNode.read_bounded deserializes from now on."""
    types: list = []
    deserialize = node_module.deserialize_message

    def recorded(data, msg_type):
        types.append(msg_type)
        return deserialize(data, msg_type)
    monkeypatch.setattr(node_module, 'deserialize_message', recorded)
    return types


def pytest_collection_modifyitems(config, items):
    """Run the lint tests first (cosmos_nodes.runtime.lint_tests_first says why)."""
    lint_tests_first(items)
