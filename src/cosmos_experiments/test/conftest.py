"""
Fixtures of the experiments' tests: they run quick experiments on real graphs.

A ROS domain of their own (the one scripts/test picked, moved by 50), so that they never
hear the whole-graph tests of cosmos_bringup if colcon runs both packages at once.
"""

import os

from cosmos_nodes.runtime import lint_tests_first
import pytest
import rclpy

os.environ['ROS_DOMAIN_ID'] = str((int(os.environ.get('ROS_DOMAIN_ID', '0')) + 50) % 100 + 1)


@pytest.fixture(scope='session')
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def pytest_collection_modifyitems(config, items):
    """Run the lint tests first (cosmos_nodes.runtime.lint_tests_first says why)."""
    lint_tests_first(items)
