"""The registry of the graph's executables and the views derived from it (no ROS graph)."""

import importlib

from cosmos_bringup import container, executables, graph, hosts
from cosmos_bringup.executables import (BY_NAME, DEFAULT_ASSIGNMENT, EXECUTABLES, FACTORIES,
                                        graph_executables, GROUPS, HOSTS, PROCESSORS)
import pytest


def test_every_row_is_consistent():
    assert len(BY_NAME) == len(EXECUTABLES), 'an executable named twice'
    for e in EXECUTABLES:
        assert e.processor in PROCESSORS, e
        assert e.host in HOSTS, e
        assert e.when in (executables.ALWAYS, executables.REDUNDANT,
                          executables.ON_REQUEST), e
        assert e.topic.startswith('/'), e


def test_the_graphs_nodes_are_the_registrys():
    assert graph.NODES == (
        ('puma_sim', 'puma_sim', '/joint_states'),
        ('cosmos_nodes', 'force_sensor', '/force_sensor/wrench'),
        ('cosmos_nodes', 'dynamics', '/dynamics/coefficients'),
        ('cosmos_nodes', 'position_servo', '/position_servo/torque'),
        ('cosmos_nodes', 'orientation_servo', '/orientation_servo/torque'))
    assert graph.POSTURE_NODE == ('cosmos_nodes', 'posture_servo', '/posture_servo/torque')
    assert graph.COMMANDER_NODE == ('cosmos_nodes', 'task_commander',
                                    '/task_commander/status')
    assert graph.graph_nodes('puma560') == graph.NODES
    assert graph.graph_nodes('puma560', commander=True) == graph.NODES + (
        graph.COMMANDER_NODE,)
    # the Panda has 7 joints: the posture servo is its third low-level processor
    assert graph.graph_nodes('panda', commander=True) == graph.NODES + (
        graph.POSTURE_NODE, graph.COMMANDER_NODE)
    assert [e.executable for e in graph_executables('ur5')] == [n[1] for n in graph.NODES]


def test_the_containers_factories_and_groups():
    assert container.FACTORIES is FACTORIES
    assert list(FACTORIES) == ['puma_sim', 'force_sensor', 'dynamics', 'position_servo',
                               'orientation_servo', 'posture_servo']
    assert 'task_commander' not in FACTORIES    # it runs in a process of its own
    assert GROUPS == {
        'chain': ('puma_sim', 'force_sensor', 'position_servo', 'orientation_servo',
                  'posture_servo'),
        'all': tuple(FACTORIES)}
    assert graph.compose_groups(['chain']) == (
        ('puma_sim', 'force_sensor', 'position_servo', 'orientation_servo'),)


@pytest.mark.parametrize('name', sorted(FACTORIES))
def test_each_factory_is_the_nodes_constructor(name):
    module, attribute = FACTORIES[name]
    assert callable(getattr(importlib.import_module(module), attribute))


def test_the_default_hosts():
    assert hosts.DEFAULT_ASSIGNMENT is DEFAULT_ASSIGNMENT
    assert DEFAULT_ASSIGNMENT == {
        'robot': ('puma_sim', 'force_sensor'),
        'control': ('position_servo', 'orientation_servo', 'posture_servo'),
        'planning': ('dynamics', 'task_commander')}
    assert hosts.DEFAULT_HOSTS == 'robot,control,planning'
    with pytest.raises(ValueError, match="'rviz' is not one of puma_sim, force_sensor"):
        hosts.parse_assignment({'robot': ['rviz']}, [n[1] for n in graph.NODES])
