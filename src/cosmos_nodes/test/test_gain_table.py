"""
The gain table (cosmos_control.gains.GAINS) against the interfaces and its users, no ROS.

A gain's name is written once, in the table; the .msg files cannot be generated from it, so
they are checked against it: Gains.msg's fields are the gains a task may set, in order,
DynamicCoefficients.msg carries every gain (the force and moment gains as 3 x 3 arrays).
The dynamics node's gain parameters, the message conversions and GainsInForce are derived
from the table.
"""

from __future__ import annotations

import dataclasses
import os
import re

from builtin_interfaces.msg import Time
from cosmos_control.control_laws import BlockGains
from cosmos_control.gains import (DEFAULT_GAINS, fixed_gains, GAINS, GainsInForce,
                                  INTEGRAL_GAINS, MATRIX_GAINS, POSITIVE_GAINS, SCALAR_GAINS,
                                  TASK_GAINS)
from cosmos_control.servo_analysis import SAMPLED_PAIRS
from cosmos_control.task_validation import GAIN_FIELDS
from cosmos_description import load_robot
from cosmos_interfaces.msg import TaskSpec
from cosmos_nodes.conversions import (coefficients_from_msg, coefficients_to_msg, decode_task,
                                      hold_task_msg, SerializedCoefficients, task_fields)
from cosmos_nodes.parameter_tables import TABLES
import numpy as np
import pytest

MSG_DIR = os.path.join(os.path.dirname(os.path.realpath(__file__)), '..', '..',
                       'cosmos_interfaces', 'msg')
FIELD = re.compile(r'^([A-Za-z0-9_/]+(?:\[\])?)\s+([a-z_][a-z0-9_]*)\s*(?:#.*)?$')


def msg_fields(name: str) -> list:
    """Return [(type, field)] of a .msg file of cosmos_interfaces (constants left out)."""
    fields = []
    with open(os.path.join(MSG_DIR, name), encoding='utf-8') as f:
        for line in f:
            match = FIELD.match(line.strip())
            if match:
                fields.append(match.groups())
    return fields


def test_gains_msg_has_the_tables_task_gains_in_order():
    fields = msg_fields('Gains.msg')
    assert [field for _, field in fields] == list(TASK_GAINS)
    assert all(kind == 'float64' for kind, _ in fields), fields
    assert GAIN_FIELDS == TASK_GAINS


def test_dynamic_coefficients_carry_every_gain_of_the_table():
    fields = msg_fields('DynamicCoefficients.msg')
    names = [field for _, field in fields]
    start = names.index(GAINS[0].name)
    assert names[start:start + len(GAINS)] == [g.name for g in GAINS]
    kinds = {field: kind for kind, field in fields}
    for g in GAINS:
        assert kinds[g.name] == ('float64[]' if g.matrix else 'float64'), g.name
    assert set(SCALAR_GAINS) | set(MATRIX_GAINS) == {g.name for g in GAINS}
    assert set(MATRIX_GAINS) <= set(SerializedCoefficients.ARRAYS)
    assert set(SCALAR_GAINS) <= set(SerializedCoefficients.SCALARS)


def test_the_table_gives_each_block_its_servo_gains():
    assert [g.name for g in GAINS] == list(DEFAULT_GAINS)
    assert len({g.name for g in GAINS}) == len(GAINS) == 14
    for block in ('translation', 'rotation'):
        roles = [g.role for g in GAINS if g.block == block]
        assert sorted(roles) == sorted(BlockGains._fields), block
    assert POSITIVE_GAINS == ('kp_position', 'kv_position', 'kp_orientation', 'kv_orientation')
    assert INTEGRAL_GAINS == ('ki_position', 'ki_orientation', 'k_if', 'k_im')
    assert MATRIX_GAINS == {'k_f': 'K_f', 'k_vf': 'K_vf', 'k_m': 'K_m', 'k_vm': 'K_vm'}
    assert [f.name for f in dataclasses.fields(GainsInForce)] == [
        g.in_force for g in GAINS] + ['design']


def test_gains_in_force_take_each_value_to_its_block_and_role():
    values = {g.name: float(i + 1) for i, g in enumerate(GAINS)}
    gains = fixed_gains(values)
    for g in GAINS:
        got = getattr(gains.block(g.block), g.role)
        expected = values[g.name] * np.eye(3) if g.matrix else values[g.name]
        np.testing.assert_array_equal(got, expected, err_msg=g.name)
    # an integral rate left out is 0 (no integral action), the others are needed
    bare = fixed_gains({k: v for k, v in values.items() if k not in INTEGRAL_GAINS})
    assert all(getattr(bare, name) == 0.0 for name in INTEGRAL_GAINS)
    with pytest.raises(KeyError):
        fixed_gains({k: v for k, v in values.items() if k != 'kp_position'})
    with pytest.raises(dataclasses.FrozenInstanceError):
        gains.kp_position = 1.0


class _Coefficients:
    """The coefficients of a 6-joint arm at some configuration (conversions' fields)."""

    def __init__(self, n=6):
        rng = np.random.default_rng(3)
        self.q, self.g = rng.normal(size=n), rng.normal(size=n)
        self.J0, self.Lambda0 = rng.normal(size=(6, n)), np.eye(6)
        self.B_tilde = rng.normal(size=(n, n * (n - 1) // 2))
        self.C_tilde = rng.normal(size=(n, n))
        self.position, self.rotation, self.M = np.zeros(3), np.eye(3), np.eye(n)


def test_every_gain_goes_through_the_coefficients_message_and_back():
    task = decode_task(hold_task_msg(np.zeros(3), np.eye(3)))
    values = {g.name: 0.5 + i for i, g in enumerate(GAINS)}
    sent = fixed_gains(values)
    msg = coefficients_to_msg(_Coefficients(), task, np.eye(6), np.zeros((6, 6)), 1, Time(),
                              sent)
    back = coefficients_from_msg(msg, 6).gains
    for g in GAINS:
        np.testing.assert_array_equal(getattr(back, g.in_force), getattr(sent, g.in_force),
                                      err_msg=g.name)


def test_a_tasks_gains_are_read_by_the_tables_names():
    msg = TaskSpec()
    for i, name in enumerate(TASK_GAINS):
        setattr(msg.gains, name, float(i))
    assert task_fields(msg)['gains'] == {name: float(i) for i, name in enumerate(TASK_GAINS)}


def test_the_dynamics_node_declares_every_gain_with_its_default_unit_and_limit():
    specs = {s.name: s for s in TABLES['dynamics'].specs(load_robot('puma560'))}
    for g in GAINS:
        spec = specs[g.name]
        assert spec.default == g.default and (g.unit or 'dimensionless') in spec.description
        assert spec.check.limit == ('> 0' if g.positive else '>= 0'), g.name
        assert (spec.check(0.0) is None) != g.positive, g.name


def test_the_sampled_loops_checked_are_the_tables_blocks():
    """servo_analysis.SAMPLED_PAIRS (it cannot import the table) names each block's loops."""
    def name(block, role):
        return next(g.name for g in GAINS if g.block == block and g.role == role)
    expected = []
    for block in ('translation', 'rotation'):
        expected.append((name(block, 'k_p'), name(block, 'k_v'), name(block, 'k_i')))
    for block in ('translation', 'rotation'):
        expected.append((None, name(block, 'K_vf'), name(block, 'K_if')))
    assert SAMPLED_PAIRS == tuple(expected)
