"""
Parameter plumbing (cosmos_nodes.parameters) on real rclpy nodes in this process.

A bad value at start-up must stop the node with a ParameterError naming the parameter, the
value and the limit; a bad later change must be refused with that reason while the running
value stays; a good one is taken and reported to ``on_change``.
"""

from cosmos_nodes.lockstep import decimation, period_ns
from cosmos_nodes.parameters import (check_rates, declare_parameters, in_range, one_of,
                                     ParameterError, ParamSpec, positive, shared_rate_specs)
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


@pytest.mark.parametrize('value', [-1, 99])
def test_realtime_priority_out_of_range_is_refused_naming_value_and_limit(make_node, value):
    with pytest.raises(ParameterError) as err:
        declare_parameters(make_node({'realtime_priority': value}, name='bad_priority'),
                           shared_rate_specs(), cross_check=check_rates)
    text = str(err.value)
    assert "'realtime_priority'" in text and repr(value) in text and '[0, 98]' in text, text
