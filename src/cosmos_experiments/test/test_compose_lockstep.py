"""
Lockstep gives the same results whether the nodes share a process or not.

The force-step experiment (quick: the approach with eq. 18, then a square wave of force
steps, at 200 Hz and 1000 Hz) runs three times: one process per node (the default),
composed as `chain` (simulator, sensor and servos in one process, the dynamics node in its
own) and as `all` (`scripts/demo --compose ...`). Its sessions are paced (Session(pace=True):
the experiment is a lockstep participant that decides on complete ticks and holds lockstep
while a specification is decided), so what it does happens on the same tick in every run.
The recorded output of the simulator and the servos must then be the same to the last
digit (every joint state: stamp, position, velocity, effort; every true contact wrench;
every torque contribution), and so must every metric: where a node runs changes nothing it
computes.

It runs a fourth time with the nodes on three hosts (`scripts/demo --hosts`: network
namespaces on a bridge, Fast DDS over UDP between them, cosmos_bringup.hosts), in a process
of its own (Fast DDS reads its profile once per process): the same records, to the last
digit, and the same metrics. Skipped where network namespaces cannot be made (not root).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

from cosmos_experiments import load
from cosmos_experiments.runner import run_experiment
import pytest

TOPICS = ('/joint_states', '/puma_sim/contact', '/position_servo/torque',
          '/orientation_servo/torque')


def recorded(path: str) -> dict:
    """{topic: [(session, stamp ns, repr of the values)]} of the simulator's and servos'."""
    from cosmos_nodes.lockstep import stamp_to_ns
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = {t: [] for t in TOPICS}
    session, last = dict.fromkeys(TOPICS, 0), dict.fromkeys(TOPICS, -1)
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=list(TOPICS)):
            topic = channel.topic
            ns = stamp_to_ns(msg.header.stamp)
            if ns < last[topic] - 10**8:       # a new session's graph starts at 0 again
                session[topic] += 1
            last[topic] = ns
            if topic == '/puma_sim/contact':
                w = msg.wrench
                values = (w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z)
            else:
                values = (tuple(msg.position), tuple(msg.velocity), tuple(msg.effort))
            out[topic].append((session[topic], ns, repr(values)))
    # a sample may be recorded twice (a re-sent tick): one per (session, stamp)
    return {t: {(session, ns): values for session, ns, values in samples}
            for t, samples in out.items()}


def run_over_hosts(out: str):
    """Run `scripts/demo --hosts --quick step_response`; return (metrics, its bag's path)."""
    from cosmos_bringup.hosts import unavailable_reason
    reason = unavailable_reason()
    if reason:
        pytest.skip(f'the graph over hosts needs network namespaces: {reason}')
    proc = subprocess.Popen(
        [sys.executable, '-m', 'cosmos_experiments.demo', '--hosts', '--quick', '--out', out,
         '--run', 'hosts', 'step_response'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, start_new_session=True)
    try:
        output = proc.communicate(timeout=600)[0]
    finally:
        if proc.poll() is None:     # too long: its Ctrl-C stops the graph, removes the hosts
            os.killpg(proc.pid, signal.SIGINT)
            output = proc.communicate(timeout=60)[0]
    assert proc.returncode == 0, output[-6000:]
    for host in ('robot', 'control', 'planning'):     # each host had its own address
        assert f'demo: host {host} (10.' in output, output[:2000]
    with open(os.path.join(out, 'hosts', 'summary.json')) as f:
        experiment = json.load(f)['experiments']['step_response']
    assert experiment['status'] == 'ok', experiment['error']
    return experiment['metrics'], os.path.join(out, 'hosts', 'bags', 'step_response.mcap')


@pytest.fixture(scope='module')
def runs(ros, tmp_path_factory):
    results = {}
    for layout, compose in (('split', ()), ('chain', ('chain',)), ('all', ('all',))):
        out = str(tmp_path_factory.mktemp(layout))
        result = run_experiment(load('step_response'), out, quick=True, compose=compose)
        assert result.status == 'ok', result.error
        results[layout] = (result, recorded(f'{out}/{result.bag}'))
    return results


def only_at_session_starts(missing, common) -> bool:
    """Return whether each (session, stamp) missing is before its session's first common one."""
    first = {}
    for session, ns in common:
        first[session] = min(ns, first.get(session, ns))
    return all(session not in first or ns < first[session] for session, ns in missing)


def assert_same_records(split: dict, other: dict) -> None:
    """Every (session, stamp) both recorded is the same to the last digit; the rest at starts."""
    for topic in TOPICS:
        a, b = split[topic], other[topic]
        common = sorted(set(a) & set(b))
        assert len(common) > 100, (topic, len(common))
        # sample by sample, to name the first that differs
        for key in common:
            assert a[key] == b[key], (topic, key, a[key], b[key])
        # the recorder starts at its discovery of a topic, a little later in one run than
        # in the other; from there on every tick is recorded in both
        missing = set(a) ^ set(b)
        assert only_at_session_starts(missing, common), (topic, sorted(missing)[:5])


@pytest.mark.parametrize('layout', ['chain', 'all'])
def test_composed_lockstep_records_the_same_trajectories(runs, layout):
    split_result, split = runs['split']
    result, composed = runs[layout]
    assert_same_records(split, composed)
    assert result.metrics == split_result.metrics


def test_lockstep_over_hosts_records_the_same_trajectories(runs, tmp_path):
    split_result, split = runs['split']
    metrics, bag = run_over_hosts(str(tmp_path))
    assert_same_records(split, recorded(bag))
    # as summary.json writes them (a float's repr is exact in JSON)
    assert metrics == json.loads(json.dumps(split_result.metrics))
