"""
Composition: several nodes in one process (`ros2 run cosmos_bringup container ...`).

- the container and `scripts/bringup --compose` refuse an unknown, repeated or overlapping
  node with one line naming it (exit status 2), before anything starts;
- composed as `chain` (simulator, force sensor, both servos in one process; the dynamics
  node in its own) and as `all`, the graph has the same nodes, each with the same
  publishers and subscriptions, topic types and QoS as the graph of one process per node,
  and every node says `ready:` in its process's log (the graph of one process per node is
  started once for both); the lockstep results, composed or not, are compared in
  src/cosmos_experiments/test/test_compose_lockstep.py.
"""

from __future__ import annotations

import os
import subprocess
import time

from conftest import REPO, start_graph
from cosmos_nodes.topics import TOPIC_TYPES
import pytest

BRINGUP = os.path.join(REPO, 'scripts', 'bringup')


def run(cmd, timeout=60.0):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize('nodes, message', [
    (['nope'], "node 'nope': not one of puma_sim, force_sensor, dynamics"),
    (['dynamics', 'dynamics'], "node 'dynamics': given twice"),
    ([], 'the following arguments are required: NODE'),
])
def test_the_container_refuses_bad_node_names(nodes, message):
    out = run(['ros2', 'run', 'cosmos_bringup', 'container', *nodes, '--ros-args',
               '--params-file', os.path.join(REPO, 'config', 'cosmos.yaml')])
    assert out.returncode == 2, out
    assert message in out.stderr, out.stderr


@pytest.mark.parametrize('groups, message', [
    (['chainz'], "compose: 'chainz' is not one of chain, all"),
    (['chain', 'all'], "compose: 'puma_sim' is in two groups"),
    (['puma_sim,servo'], "compose: 'servo' is not one of puma_sim, force_sensor"),
])
def test_bringup_refuses_a_bad_composition(groups, message):
    args = [a for g in groups for a in ('--compose', g)]
    out = run([BRINGUP, *args, '--timeout', '5'])
    assert out.returncode == 2, out
    assert message in out.stderr, out.stderr
    assert 'started' not in out.stdout, out.stdout


def test_bringup_refuses_an_unknown_robot():
    out = run([BRINGUP, '--robot', 'kuka', '--timeout', '5'])
    assert out.returncode == 2, out
    assert "--robot 'kuka': not one of panda, puma560, ur5" in out.stderr, out.stderr
    assert 'started' not in out.stdout, out.stdout


def endpoints(obs, graph, settle_s: float = 2.0):
    """{(topic, 'pub'|'sub', node): (type, reliability, durability, depth)} of the graph."""
    def snapshot():
        found = {}
        for topic in TOPIC_TYPES:
            for kind, infos in (('pub', obs.node.get_publishers_info_by_topic(topic)),
                                ('sub', obs.node.get_subscriptions_info_by_topic(topic))):
                for info in infos:
                    if info.node_name == obs.node.get_name():
                        continue
                    qos = info.qos_profile
                    found[(topic, kind, info.node_name)] = (
                        info.topic_type, int(qos.reliability), int(qos.durability),
                        int(qos.depth))
        return found
    # discovery reaches the observer over a while: take it once two snapshots agree
    last, deadline = None, time.monotonic() + 30.0
    while time.monotonic() < deadline:
        obs.run_for(settle_s / 4, graph)
        now = snapshot()
        if now == last and now:
            return now
        last = now
    raise AssertionError(f'the endpoints did not settle: {last}')


@pytest.fixture(scope='module')
def split_endpoints(ros, tmp_path_factory):
    """Return the endpoints of the graph of one process per node (started, then stopped)."""
    graph, obs = start_graph(str(tmp_path_factory.mktemp('split')), name='split')
    try:
        return endpoints(obs, graph)
    finally:
        obs.destroy()
        graph.stop()


@pytest.mark.parametrize('group, processes', [('chain', 2), ('all', 1)])
def test_a_composed_graph_has_the_same_nodes_topics_and_qos(split_endpoints, make_graph,
                                                            group, processes):
    split = split_endpoints
    graph, obs = make_graph(compose=[group])
    assert len(graph.processes) == processes, [p.name for p in graph.processes]
    container = next(p for p in graph.processes if len(p.nodes) > 1)
    command = container.popen.args
    assert command[1:4] == ['run', 'cosmos_bringup', 'container'], command
    assert command[4:4 + len(container.nodes)] == list(container.nodes), command
    for proc in graph.processes:
        for node in proc.nodes:
            obs.spin_until(lambda p=proc, n=node: any(
                f'[{n}]' in line and 'ready: ' in line
                for line in p.log_tail(400).splitlines()), 30.0, f'{node} ready')
    composed = endpoints(obs, graph)
    assert composed == split
    nodes = {node for _, _, node in split}
    assert {'puma_sim', 'force_sensor', 'dynamics', 'position_servo',
            'orientation_servo'} <= nodes, nodes


@pytest.mark.parametrize('compose', [(), ('chain',)], ids=['split', 'chain'])
def test_real_time_starts_once_the_graph_is_complete_and_counts_late_ticks(
        make_graph, compose):
    # Real time steps on the wall clock. The servos start after the simulator (in a
    # composed process they are built after it), so a first step without waiting would find
    # no contribution and latch the hold at tick 1. The simulator waits at tick 0 instead,
    # and then reports each simulated second how many ticks it stepped with an older torque.
    # (Whether the graph then keeps up with the wall clock depends on the host: a servo
    # falling behind by contribution_timeout_ticks latches the hold, as it should.)
    graph, obs = make_graph({'/**': {'lockstep': False}}, compose=list(compose))
    sim = next(p for p in graph.processes if 'puma_sim' in (p.nodes or (p.name,)))
    obs.spin_until(lambda: 'graph complete: tick 0 had every contribution' in sim.log_tail(400),
                   30.0, 'the simulator ready at tick 0')

    def counts():
        for status in reversed(obs.diagnostics):
            values = {kv.key: kv.value for kv in status.values}
            if status.name == 'puma_sim' and 'realtime_ticks' in values:
                return values
        return None
    obs.spin_until(lambda: counts() is not None and int(counts()['realtime_ticks']) >= 400,
                   60.0, 'two real-time counts')
    values = counts()
    ticks = int(values['realtime_ticks'])
    assert ticks % 200 == 0, values     # once a simulated second (200 Hz)
    for topic in ('/position_servo/torque', '/orientation_servo/torque'):
        assert 0 <= int(values[f'late_ticks {topic}']) <= ticks, values
    assert 'no contribution yet' not in sim.log_tail(400)
