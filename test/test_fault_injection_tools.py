"""
Tests of the fault-injection tools (fault_injection, CosmosGraph.restart).

The transforms and message helpers are tested without a graph; two graph tests show a
WrenchRelay in the test process keeping the graph in lockstep, and a killed node restarted.
"""

from __future__ import annotations

import math
import os
import random

from cosmos_control import load_model
from cosmos_description import load_robot
from cosmos_nodes.inputs import StampRule
from cosmos_nodes.lockstep import stamp_to_ns, tick_of
from cosmos_nodes.samples import JointStateCheck
from fault_injection import (BadSample, compose, drop_random, drop_ticks, joint_state, longest_run,
                             spike, torque, wrench, WrenchRelay)
import numpy as np
import pytest

JOINT_NAMES = load_robot().arm_joints

PERIOD_NS = 5_000_000       # 200 Hz
FAULT_TOPIC = '/fault/force_sensor/wrench'


class FakePublisher:

    def __init__(self):
        self.sent = []

    def publish(self, msg):
        self.sent.append(msg)


class FakeNode:
    """Just enough of an rclpy node for a WrenchRelay that is fed by hand."""

    def __init__(self):
        self.publishers = []
        self.callbacks = []

    def create_publisher(self, msg_type, topic, qos):
        self.publishers.append(FakePublisher())
        return self.publishers[-1]

    def create_subscription(self, msg_type, topic, callback, qos):
        self.callbacks.append(callback)
        return callback


def force_z(msg) -> float:
    return msg.wrench.force.z


def joint_state_is_valid(msg, field: str) -> bool:
    """Return whether a JointState passes the graph's checks (names, 6 finite values)."""
    values = np.asarray(getattr(msg, field), dtype=float)
    return (list(msg.name) == list(JOINT_NAMES) and values.shape == (6,)
            and bool(np.isfinite(values).all()))


# ----------------------------------------------------------------------------- transforms

def test_drop_random_is_a_function_of_seed_and_tick():
    msg = wrench(0)
    a, b, c = drop_random(0.3, seed=7), drop_random(0.3, seed=7), drop_random(0.3, seed=8)
    first = [a(k, msg) is None for k in range(500)]
    assert [a(k, msg) is None for k in range(500)] == first      # asked again
    assert [b(k, msg) is None for k in reversed(range(500))] == first[::-1]
    assert [c(k, msg) is None for k in range(500)] != first
    assert all(drop_random(0.0, 1)(k, msg) is msg for k in range(100))
    assert all(drop_random(1.0, 1)(k, msg) is None for k in range(100))
    with pytest.raises(ValueError):
        drop_random(1.5, 0)


def test_drop_random_fraction_within_binomial_bounds():
    n, p = 2000, 0.1
    sigma = math.sqrt(n * p * (1 - p))          # 13.4
    msg = wrench(0)
    for seed in range(5):
        dropped = [drop_random(p, seed)(k, msg) is None for k in range(n)]
        assert abs(sum(dropped) - n * p) < 4 * sigma, (seed, sum(dropped))
        # independent ticks: P(a run of 6 or more in 2000) ~ 2000 * 0.9 * 1e-6 = 0.2 %
        assert 1 <= longest_run(dropped) <= 6, (seed, longest_run(dropped))


def test_drop_ticks_spike_and_compose():
    msg = wrench(0, force=(1.0, 2.0, 3.0))
    gone = drop_ticks(range(10, 20))
    assert [k for k in range(40) if gone(k, msg) is None] == list(range(10, 20))
    assert [k for k in range(40) if drop_ticks({3, 5})(k, msg) is None] == [3, 5]
    assert [k for k in range(9) if drop_ticks([4, 4, 8])(k, msg) is None] == [4, 8]

    up = spike(25, 40.0)
    outs = [up(k, msg) for k in range(50)]
    assert [k for k, m in enumerate(outs) if force_z(m) != 3.0] == [25]
    assert force_z(outs[25]) == 43.0 and outs[25].wrench.force.x == 1.0
    assert force_z(msg) == 3.0 and outs[24] is msg          # the input is not altered
    assert spike(25, -5.0, axis=0)(25, msg).wrench.force.x == -4.0
    with pytest.raises(ValueError):
        spike(1, 1.0, axis=3)

    both = compose(drop_ticks({25, 30}), spike(25, 40.0), spike(26, 10.0), spike(26, 1.0))
    assert both(25, msg) is None and both(30, msg) is None
    assert force_z(both(26, msg)) == 14.0 and both(27, msg) is msg


def test_longest_run():
    assert longest_run([]) == 0
    assert longest_run([False] * 5) == 0
    assert longest_run([True, False, True, True, False, True, True, True, False]) == 3
    assert longest_run(iter([True] * 4)) == 4


# ----------------------------------------------------------------------------- relay

def test_relay_answers_a_repeated_tick_as_the_first_time():
    rng = random.Random(3)
    # A transform that decides at random each call: the relay must not call it again.
    calls = []

    def coin(tick, msg):
        calls.append(tick)
        if rng.random() < 0.5:
            return None
        out = wrench(tick, force=(0.0, 0.0, rng.uniform(-10, 10)))
        return out

    node = FakeNode()
    relay = WrenchRelay(node, FAULT_TOPIC, '/force_sensor/wrench', coin)
    sent = node.publishers[0].sent
    answers = {}
    for tick in range(100):
        for repeat in range(1 + tick % 3):          # the simulator re-sends some ticks
            before = len(sent)
            relay.on_message(wrench(tick))
            out = sent[-1] if len(sent) > before else None
            if repeat == 0:
                answers[tick] = out
            elif answers[tick] is None:
                assert out is None
            else:
                assert force_z(out) == force_z(answers[tick])
    assert calls == list(range(100))
    assert relay.forwarded + relay.dropped == sum(1 + k % 3 for k in range(100))
    assert relay.repeats == sum(k % 3 for k in range(100))
    assert relay.forwarded == len(sent)
    assert relay.dropped_ticks() == [k for k in range(100) if answers[k] is None]
    assert set(relay.decisions) == set(range(100))


def test_relay_tick_from_stamp_and_pass_through():
    node = FakeNode()
    relay = WrenchRelay(node, FAULT_TOPIC, '/force_sensor/wrench', drop_ticks({2}))
    for tick in (1, 2, 2, 3):
        relay.on_message(wrench(tick, force=(0, 0, tick)))
    assert [force_z(m) for m in node.publishers[0].sent] == [1.0, 3.0]
    assert (relay.forwarded, relay.dropped) == (2, 2)
    plain = WrenchRelay(FakeNode(), FAULT_TOPIC, '/force_sensor/wrench')
    msg = wrench(9)
    plain.on_message(msg)
    assert plain.node.publishers[0].sent == [msg]


# ----------------------------------------------------------------------------- bad samples

def test_bad_joint_states_are_really_bad():
    template = joint_state(0, position=[0.1 * i for i in range(6)],
                           velocity=[0.01 * i for i in range(6)])
    assert joint_state_is_valid(template, 'position')
    for maker in (BadSample.nan, BadSample.inf, BadSample.wrong_length,
                  BadSample.wrong_names):
        bad = maker(template, 40)
        assert tick_of(bad.header.stamp, PERIOD_NS) == 40, maker.__name__
        assert not joint_state_is_valid(bad, 'position'), maker.__name__
        assert not joint_state_is_valid(bad, 'velocity'), maker.__name__
    assert math.isnan(BadSample.nan(template, 1).position[0])
    assert math.isinf(BadSample.inf(template, 1, field='velocity', index=5).velocity[5])
    assert list(BadSample.inf(template, 1, field='velocity').position) == list(
        template.position)
    assert len(BadSample.wrong_length(template, 1).position) == 5
    assert len(BadSample.wrong_length(template, 1, length=7).velocity) == 7
    assert 'joint6' not in BadSample.wrong_names(template, 1).name
    # the template is unchanged
    assert joint_state_is_valid(template, 'position') and stamp_to_ns(
        template.header.stamp) == 0
    assert tick_of(BadSample.stale(template, 100, 10).header.stamp, PERIOD_NS) == 90
    assert tick_of(BadSample.backwards(template, 100).header.stamp, PERIOD_NS) == 99


def test_bad_joint_states_are_refused_by_the_nodes_check():
    """The values by JointStateCheck, the stamps by StampRule, as every node judges them."""
    template = joint_state(0, position=[0.1 * i for i in range(6)])
    robot = load_robot()
    check = JointStateCheck.of(load_model(robot.urdf_path, robot.load_cell_joints))
    rule = StampRule('/joint_states', lead=1, period_s=PERIOD_NS * 1e-9, trigger=True)
    rule.accept(100)
    good = BadSample.stale(template, 101, 1)
    assert check.problem(good) is None
    assert rule.problem(tick_of(good.header.stamp, PERIOD_NS), 100.0) is None
    for bad in (BadSample.nan(template, 101), BadSample.inf(template, 101, field='velocity'),
                BadSample.wrong_length(template, 101), BadSample.wrong_names(template, 101)):
        assert check.problem(bad) is not None
    for bad in (BadSample.stale(template, 101, 10), BadSample.backwards(template, 100)):
        assert rule.problem(tick_of(bad.header.stamp, PERIOD_NS), 100.0) is not None


def test_bad_torque_contributions_are_really_bad():
    template = torque(0, effort=[1.0] * 6, frame_id='translation')
    assert joint_state_is_valid(template, 'effort')
    for maker in (BadSample.nan, BadSample.inf, BadSample.wrong_length,
                  BadSample.wrong_names):
        bad = maker(template, 7)
        assert not joint_state_is_valid(bad, 'effort'), maker.__name__
        assert bad.header.frame_id == 'translation'
    assert len(BadSample.nan(template, 7).position) == 0     # only non-empty arrays spoilt


def test_bad_wrenches_are_really_bad():
    template = wrench(0, force=(1.0, 2.0, 3.0), moment=(0.1, 0.2, 0.3))
    bad = BadSample.nan(template, 12)
    assert math.isnan(bad.wrench.force.x) and tick_of(bad.header.stamp, PERIOD_NS) == 12
    assert math.isinf(BadSample.inf(template, 3, field='torque', index=2).wrench.torque.z)
    assert BadSample.inf(template, 3, index=1).wrench.force.y == math.inf
    assert tick_of(BadSample.stale(template, 50, ticks_old=5).header.stamp, PERIOD_NS) == 45
    assert template.wrench.force.x == 1.0 and stamp_to_ns(template.header.stamp) == 0
    with pytest.raises(ValueError):
        BadSample.nan(template, 3, field='velocity')
    with pytest.raises(TypeError):
        BadSample.nan(object(), 3)


# ----------------------------------------------------------------------------- graphs

def test_graph_runs_in_lockstep_through_a_relay(make_graph):
    graph, obs = make_graph(remaps={'force_sensor': {'/force_sensor/wrench': FAULT_TOPIC}},
                            wait=False)
    assert ['-r', f'/force_sensor/wrench:={FAULT_TOPIC}'] == graph.command(
        'cosmos_nodes', 'force_sensor')[5:7]
    relay = WrenchRelay(obs.node, FAULT_TOPIC, '/force_sensor/wrench')
    graph.wait_until_publishing(obs.node, timeout=90.0, executor=obs.executor)
    obs.spin_until(lambda: obs.coefficients and obs.joint_states, 30.0,
                   'first coefficients and joint states', graph)

    t0 = int(round(obs.sim_time * 200)) + 2                 # first tick of the window
    t1 = t0 + 200                                           # 1 s of simulated time
    obs.spin_until(lambda: obs.sim_time * 200 >= t1 + 2, 60.0, 'sim time +1 s', graph)
    assert relay.dropped == 0 and relay.forwarded >= 200
    assert set(range(t0, t1)) <= set(relay.decisions)       # the relay saw every tick
    # every wrench the servos used came through the relay, and the graph advanced
    wrench_ticks = {tick_of(m.header.stamp, PERIOD_NS) for m in obs.wrench}
    assert set(range(t0, t1)) <= wrench_ticks
    for topic, records in obs.torques.items():
        ticks = {tick_of(m.header.stamp, PERIOD_NS) for m in records}
        missing = set(range(t0, t1)) - ticks
        # lockstep: the simulator advanced only with both torques of every tick; the
        # observer's own best-effort reader may miss a few.
        assert len(missing) <= 10, (topic, sorted(missing))


def idle(obs, graph, seconds: float) -> None:
    """Spin the observer for `seconds` of wall time (check_alive() all along)."""
    try:
        obs.spin_until(lambda: False, seconds, 'idle', graph)
    except TimeoutError:
        pass


def subscription_gids(obs, topic: str, node_name: str) -> set:
    return {bytes(info.endpoint_gid) for info in obs.node.get_subscriptions_info_by_topic(topic)
            if info.node_name == node_name}


def test_restart_brings_a_killed_node_back(make_graph):
    # The simulator waits in lockstep for the restarted servo (after lockstep_timeout_s it
    # would latch its safe hold and step on its own, until /safety/reset).
    graph, obs = make_graph(overrides={'puma_sim': {'lockstep_timeout_s': 60.0}})
    obs.run_for(0.2, graph)
    old = next(p for p in graph.processes if p.name == 'orientation_servo')
    old_gids = subscription_gids(obs, '/dynamics/coefficients', 'orientation_servo')
    assert old_gids
    graph.kill('orientation_servo')
    assert old.popen.poll() is not None
    # The graph stalls (lockstep) but check_alive() accepts the node killed on purpose.
    # (Samples of the last tick may arrive late: after a SIGKILL, shared-memory delivery
    # between the other processes was seen to pause for about a second.)
    torques = obs.torques['/orientation_servo/torque']
    readings = [(obs.sim_time, len(torques))]
    while len(readings) < 2 or readings[-1] != readings[-2]:
        assert len(readings) < 10, f'the graph did not stall: {readings}'
        idle(obs, graph, 0.5)
        readings.append((obs.sim_time, len(torques)))
    frozen, n_before = readings[-1]
    frozen_tick = int(round(frozen * 200))
    # The dynamics node (100 Hz, every second tick) sends its latest coefficients again for
    # every re-sent tick: those of the frozen tick when it is even, of the one before when odd.
    last = obs.coefficients[-1]
    assert tick_of(last.header.stamp, PERIOD_NS) == frozen_tick - frozen_tick % 2

    new = graph.restart('orientation_servo')
    assert new.popen.pid != old.popen.pid and new in graph.processes
    assert [p.name for p in graph.processes].count('orientation_servo') == 1
    obs.spin_until(
        lambda: subscription_gids(obs, '/dynamics/coefficients', 'orientation_servo') - old_gids,
        30.0, 'the new orientation_servo subscribed', graph)
    # The new servo resumes the graph by itself. It answers tick k with the coefficients of
    # the update before k (coefficients_due): on an odd frozen tick those are the ones sent
    # again; on an even one they were sent before it started, and after
    # missing_input_resends re-sends it answers with the newest it has (counted missing).

    def answered() -> bool:
        return len(torques) > n_before

    obs.spin_until(answered, 30.0, '/orientation_servo/torque after restart', graph)
    # (the observer may match the new publisher after the simulator: it misses a few)
    assert tick_of(torques[n_before].header.stamp, PERIOD_NS) >= frozen_tick
    obs.run_for(0.5, graph, timeout=30.0)                   # lockstep resumed
    assert obs.sim_time > frozen + 0.5
    assert not any('hold' in d.message for d in obs.diagnostics if d.name == 'puma_sim')
    with open(os.path.join(graph.log_dir, 'orientation_servo.log')) as f:
        assert "CosmosGraph.restart('orientation_servo')" in f.read()
