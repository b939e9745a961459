"""
Parameter plumbing (cosmos_nodes.common) on real rclpy nodes in this process.

A bad value at start-up must stop the node with a ParameterError naming the parameter, the
value and the limit; a bad later change must be refused with that reason while the running
value stays; a good one is taken and reported to ``on_change``.
"""

import os
import shutil
import subprocess
import sys
import textwrap

from cosmos_nodes.common import (check_rates, coefficients_due, decimation,
                                 declare_parameters, in_range, one_of, ParameterError,
                                 ParamSpec, period_ns, positive, shared_rate_specs)
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter


@pytest.fixture
def make_node(ros):
    """Return a factory of plain nodes with parameter overrides; all destroyed after."""
    nodes = []

    def make(overrides=None, name='param_test'):
        node = Node(name, parameter_overrides=[
            Parameter(k, value=v) for k, v in (overrides or {}).items()])
        nodes.append(node)
        return node

    yield make
    for node in nodes:
        node.destroy_node()


SPECS = [
    ParamSpec('gain', 2.0, 'a positive gain', positive),
    ParamSpec('ratio', 0.5, 'a number in [0, 1]', in_range(0.0, 1.0)),
    ParamSpec('method', 'clip', 'one of two words', one_of('clip', 'scale')),
]


def test_defaults_are_declared_and_returned(make_node):
    node = make_node()
    values = declare_parameters(node, SPECS)
    assert values == {'gain': 2.0, 'ratio': 0.5, 'method': 'clip'}
    assert node.get_parameter('gain').value == 2.0


@pytest.mark.parametrize('name, value, limit', [
    ('gain', -1.5, '> 0'),
    ('gain', 0.0, '> 0'),
    ('ratio', 1.25, '[0.0, 1.0]'),
    ('method', 'wrap', "['clip', 'scale']"),
])
def test_bad_start_up_value_raises_naming_parameter_value_limit(make_node, name, value, limit):
    node = make_node({name: value})
    with pytest.raises(ParameterError) as err:
        declare_parameters(node, SPECS)
    text = str(err.value)
    assert f"'{name}'" in text and repr(value) in text and limit in text, text


def test_bad_later_change_is_refused_and_old_value_stays(make_node):
    node = make_node()
    changes = []
    values = declare_parameters(node, SPECS, on_change=changes.append)
    result, = node.set_parameters([Parameter('gain', value=-3.0)])
    assert not result.successful
    assert "'gain'" in result.reason and '-3.0' in result.reason and '> 0' in result.reason, \
        result.reason
    assert node.get_parameter('gain').value == 2.0
    assert values['gain'] == 2.0
    assert changes == []


def test_refused_change_of_several_takes_none_of_them(make_node):
    node = make_node()
    values = declare_parameters(node, SPECS)
    result = node.set_parameters_atomically([Parameter('gain', value=4.0),
                                             Parameter('ratio', value=2.0)])
    assert not result.successful and "'ratio'" in result.reason, result.reason
    assert values == {'gain': 2.0, 'ratio': 0.5, 'method': 'clip'}
    assert node.get_parameter('gain').value == 2.0


def test_good_later_change_is_taken_and_reported(make_node):
    node = make_node()
    changes = []
    values = declare_parameters(node, SPECS, on_change=changes.append)
    result, = node.set_parameters([Parameter('gain', value=5.0)])
    assert result.successful, result.reason
    assert node.get_parameter('gain').value == 5.0
    assert values['gain'] == 5.0
    assert changes == [{'gain': 5.0}]


# ------------------------------------------------------------------------------ rates

@pytest.mark.parametrize('servo, dynamics', [(200.0, 100.0), (200.0, 200.0), (200.0, 50.0),
                                             (1000.0, 100.0)])
def test_check_rates_accepts_whole_ratios(servo, dynamics):
    values = {'servo_rate_hz': servo, 'dynamics_rate_hz': dynamics}
    check_rates(values)
    assert decimation(values) == round(servo / dynamics)
    assert period_ns(values) == round(1e9 / servo)


@pytest.mark.parametrize('servo, dynamics', [(200.0, 30.0), (200.0, 80.0), (200.0, 400.0),
                                             (100.0, 66.0)])
def test_check_rates_rejects_other_ratios(servo, dynamics):
    with pytest.raises(ParameterError) as err:
        check_rates({'servo_rate_hz': servo, 'dynamics_rate_hz': dynamics})
    text = str(err.value)
    assert "'dynamics_rate_hz'" in text and repr(dynamics) in text and 'whole number' in text, \
        text


def test_rates_are_cross_checked_at_start_up_and_on_change(make_node):
    with pytest.raises(ParameterError, match='dynamics_rate_hz'):
        declare_parameters(make_node({'dynamics_rate_hz': 30.0}, name='bad_rates'),
                           shared_rate_specs(), cross_check=check_rates)
    node = make_node(name='good_rates')
    values = declare_parameters(node, shared_rate_specs(), cross_check=check_rates)
    result, = node.set_parameters([Parameter('dynamics_rate_hz', value=30.0)])
    assert not result.successful and 'whole number' in result.reason, result.reason
    assert values['dynamics_rate_hz'] == 100.0
    # a change of servo_rate_hz is checked against the running dynamics_rate_hz
    result, = node.set_parameters([Parameter('servo_rate_hz', value=250.0)])
    assert not result.successful and 'whole number' in result.reason, result.reason
    result, = node.set_parameters([Parameter('servo_rate_hz', value=400.0)])
    assert result.successful, result.reason
    assert decimation(values) == 4


@pytest.mark.parametrize('decimation_, expected', [
    (1, [0, 0, 1, 2, 3, 4, 5]),
    (2, [0, 0, 0, 2, 2, 4, 4]),
    (5, [0, 0, 0, 0, 0, 0, 5]),
])
def test_coefficients_due_is_the_last_update_tick_before(decimation_, expected):
    # Tick k is answered with the coefficients of the last update tick (a multiple of the
    # decimation) strictly before k; tick 0 with its own, the only ones there are.
    assert [coefficients_due(k, decimation_) for k in range(7)] == expected
    for k in range(1, 50):
        due = coefficients_due(k, decimation_)
        assert due % decimation_ == 0 and due < k <= due + decimation_


@pytest.mark.parametrize('value', [-1, 99])
def test_realtime_priority_out_of_range_is_refused_naming_value_and_limit(make_node, value):
    with pytest.raises(ParameterError) as err:
        declare_parameters(make_node({'realtime_priority': value}, name='bad_priority'),
                           shared_rate_specs(), cross_check=check_rates)
    text = str(err.value)
    assert "'realtime_priority'" in text and repr(value) in text and '[0, 98]' in text, text


_PRIORITY_CHILD = textwrap.dedent("""
    import os, resource, sys, threading
    from cosmos_nodes.common import set_realtime_priority
    if sys.argv[1] == 'no-rtprio':
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
    stop = threading.Event()
    worker = threading.Thread(target=stop.wait)
    worker.start()
    assert set_realtime_priority(0) is None
    assert os.sched_getscheduler(0) == os.SCHED_OTHER
    problem = set_realtime_priority(7)
    tids = [int(t) for t in os.listdir('/proc/self/task')]
    policies = sorted({os.sched_getscheduler(t) for t in tids})
    prios = sorted({os.sched_getparam(t).sched_priority for t in tids})
    stop.set()
    worker.join()
    print(len(tids), problem is None, policies, prios, problem)
""")


def _priority_child(prefix=(), mode='as-is'):
    """Run _PRIORITY_CHILD; return (threads, done, policies, priorities, problem)."""
    out = subprocess.run([*prefix, sys.executable, '-c', _PRIORITY_CHILD, mode],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    n, done, rest = out.stdout.strip().split(' ', 2)
    policies, rest = rest.split('] ', 1)
    prios, problem = rest.split('] ', 1)
    return int(n), done == 'True', policies + ']', prios + ']', problem


def _check_refused(result):
    # The threads stay on the normal scheduler; the reason names the parameter, the value
    # and what it needs.
    n, done, policies, prios, problem = result
    assert not done and policies == f'[{os.SCHED_OTHER}]', result
    assert "'realtime_priority' = 7" in problem and 'CAP_SYS_NICE' in problem, problem


def test_realtime_priority_puts_every_thread_under_sched_fifo_or_says_why():
    # In a child process (the test process itself must not turn real-time), with a second
    # thread started before the call, as the middleware's receive threads are.
    result = _priority_child()
    assert result[0] >= 2
    if result[1]:
        assert result[2] == f'[{os.SCHED_FIFO}]' and result[3] == '[7]', result
    else:
        _check_refused(result)


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which('setpriv') is None,
                    reason='needs root and setpriv to take CAP_SYS_NICE away')
def test_realtime_priority_without_the_capability_is_refused_and_named():
    _check_refused(_priority_child(
        ('setpriv', '--bounding-set=-sys_nice', '--inh-caps=-sys_nice'), 'no-rtprio'))
