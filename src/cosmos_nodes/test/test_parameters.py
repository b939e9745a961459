"""
Parameter plumbing (cosmos_nodes.parameters) on real rclpy nodes in this process.

A bad value at start-up must stop the node with a ParameterError naming the parameter, the
value and the limit; a bad later change must be refused with that reason while the running
value stays; a good one is taken and reported to ``on_change``. The tool (tool_specs):
part of CosmosNode.load_model's model and read-only there, changeable in the force_sensor
node's variant. The checks are data: each states the limit the reference prints.
"""

from cosmos_description import load_robot
from cosmos_nodes.lockstep import decimation, period_ns
from cosmos_nodes.parameters import (Check, check_rates, check_value, declare_parameters,
                                     finite_list, FiniteList, in_range, input_size_specs,
                                     NodeTable, non_negative, one_of, ParameterError, ParamSpec,
                                     positive, Rule, shared_rate_specs)
import numpy as np
import pinocchio as pin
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


# ------------------------------------------------------------ the tool (parameters.tool_specs)
TOOL = {'tool_mass_kg': 0.8, 'tool_cog_m': [0.01, -0.02, -0.03]}


def make_cosmos_node(ros, name, overrides, tool_at_run_time=False):
    """Return a CosmosNode declaring parameters.model_specs, with parameter overrides."""
    from cosmos_nodes.node import CosmosNode
    from cosmos_nodes.parameters import model_specs
    return CosmosNode(name, lambda robot: model_specs(robot, tool_at_run_time),
                      parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


# ------------------------------------------------------------ the robot (parameters.robot_spec)
@pytest.mark.parametrize('robot, joints', [('puma560', 6), ('panda', 7), ('ur5', 6)])
def test_the_robot_parameter_gives_the_robots_facts(ros, robot, joints):
    """robot:=<name> gives every robot fact its default: the URDF, the joints, the model."""
    from cosmos_nodes.parameters import model_specs
    described = load_robot(robot)
    defaults = {spec.name: spec.default for spec in model_specs(described)}
    assert defaults['urdf_path'] == described.urdf_path
    assert defaults['contact_frame'] == described.contact_frame
    # (this session's rclpy has -p urdf_path:=<the PUMA's> for every node: conftest.ros)
    overrides = {'robot': robot, 'urdf_path': described.urdf_path}
    node = make_cosmos_node(ros, f'robot_{robot}', overrides)
    try:
        assert node.robot.name == robot and node.params['robot'] == robot
        model = node.load_model()
        assert tuple(node.joint_names) == described.arm_joints and model.nv == joints
        result, = node.set_parameters([Parameter('robot', value='puma560')])
        assert not result.successful and 'read-only' in result.reason, result.reason
    finally:
        node.destroy_node()


def test_an_unknown_robot_is_refused_naming_the_robots(ros):
    from cosmos_nodes.parameters import ParameterError
    with pytest.raises(ParameterError) as err:
        make_cosmos_node(ros, 'robot_unknown', {'robot': 'kuka'})
    text = str(err.value)
    assert "parameter 'robot' = 'kuka'" in text and "'panda'" in text and "'puma560'" in text


def test_the_tool_is_part_of_the_model_and_read_only(ros):
    """tool_mass_kg / tool_cog_m reach CosmosNode.load_model; later changes are refused."""
    node = make_cosmos_node(ros, 'tool_model', TOOL)
    bare = make_cosmos_node(ros, 'no_tool_model', {})
    try:
        tooled_mass = sum(i.mass for i in node.load_model().inertias)
        bare_mass = sum(i.mass for i in bare.load_model().inertias)
        assert tooled_mass - bare_mass == pytest.approx(0.8, abs=1e-12)
        q = np.zeros(6)
        g_tool = pin.computeGeneralizedGravity(node.model, node.model.createData(), q)
        g_bare = pin.computeGeneralizedGravity(bare.model, bare.model.createData(), q)
        assert np.abs(g_tool - g_bare).max() > 0.1       # N m: 0.8 kg at ~0.5 m and more
        for name, value in (('tool_mass_kg', 0.0), ('tool_cog_m', [0.0, 0.0, 0.0])):
            result, = node.set_parameters([Parameter(name, value=value)])
            assert not result.successful and 'read-only' in result.reason, result.reason
    finally:
        node.destroy_node()
        bare.destroy_node()


def test_the_tool_changes_at_run_time_where_asked(ros):
    """The force_sensor node's variant (tool_at_run_time): a change is checked and taken."""
    node = make_cosmos_node(ros, 'tool_run_time', TOOL, tool_at_run_time=True)
    try:
        result, = node.set_parameters([Parameter('tool_mass_kg', value=0.0)])
        assert result.successful, result.reason
        assert node.params['tool_mass_kg'] == 0.0
        result, = node.set_parameters([Parameter('tool_mass_kg', value=800.0)])
        assert not result.successful
        assert "'tool_mass_kg' = 800.0" in result.reason and '[0, 5.0] kg' in result.reason
        result, = node.set_parameters([Parameter('tool_cog_m', value=[0.0, 0.0, 3.0])])
        assert not result.successful
        assert "'tool_cog_m'" in result.reason and 'within 0.5 m' in result.reason
    finally:
        node.destroy_node()


@pytest.mark.parametrize('name, value, limit', [
    ('tool_mass_kg', -0.5, '[0, 5.0] kg'), ('tool_mass_kg', 7.0, '[0, 5.0] kg'),
    ('tool_cog_m', [0.0, 0.6, 0.0], 'within 0.5 m'),
    ('tool_cog_m', [0.0, 0.1], '3 finite numbers'),
])
def test_bad_tool_at_start_up_is_refused_naming_parameter_value_limit(ros, name, value, limit):
    with pytest.raises(ParameterError) as err:
        make_cosmos_node(ros, 'bad_tool', {**TOOL, name: value})
    text = str(err.value)
    assert f"'{name}'" in text and repr(value) in text and limit in text, text


# ------------------------------------------------------------ checks as data (the tables)
@pytest.mark.parametrize('check, limit, inside, outside, problem', [
    (positive, '> 0', 1e-12, 0.0, 'must be a finite number > 0'),
    (non_negative, '>= 0', 0.0, -1e-12, 'must be a finite number >= 0'),
    (in_range(0.0, 10.0), '[0.0, 10.0]', 10.0, 10.0 + 1e-9, 'must be in [0.0, 10.0]'),
    (in_range(1, 1000), '[1, 1000]', 1, 0, 'must be in [1, 1000]'),
    (one_of('designed', 'fixed'), 'designed, fixed', 'fixed', 'free',
     "must be one of ['designed', 'fixed']"),
    (one_of(True, False), 'true, false', False, 'no', 'must be one of [True, False]'),
    (finite_list(3), '3 finite numbers', [0.0, 1.0, 2.0], [0.0, float('inf'), 2.0],
     'must be a list of 3 finite numbers'),
    (FiniteList(2, positive=True), '2 finite numbers > 0', [1.0, 2.0], [1.0, 0.0],
     'must be a list of 2 finite numbers > 0'),
])
def test_a_check_states_its_limit_and_refuses_beyond_it(check, limit, inside, outside,
                                                        problem):
    """The limit the reference prints and the text an error gives are the check's."""
    assert isinstance(check, Check) and check.limit == limit
    assert check(inside) is None
    assert check(outside) == problem
    with pytest.raises(ParameterError) as err:
        check_value(ParamSpec('p', inside, 'a parameter', check), outside)
    assert str(err.value) == f"parameter 'p' = {outside!r}: {problem}"


def test_a_rule_of_its_own_states_its_limit():
    rule = Rule(lambda v: None if v == 'x' else "must be 'x'", "'x'")
    assert rule.limit == "'x'" and rule('x') is None and rule('y') == "must be 'x'"


def test_a_nodes_table_declares_the_robot_and_the_shared_rates_first():
    table = NodeTable('a_node', lambda robot: [ParamSpec('own', robot.name, 'its own', Rule(
        lambda v: None, 'any'))])
    names = [s.name for s in table.specs(load_robot('panda'))]
    assert names == (['robot'] + [s.name for s in shared_rate_specs() + input_size_specs()]
                     + ['own'])
    assert table.specs(load_robot('panda'))[-1].default == 'panda'
