"""
Whole-specification validation of task specifications (cosmos_control.task_validation).

Every rejection must be a ValueError naming the field (``task_spec.<field>``), the
offending value and the limit. The property tests compare validate_task with an oracle
written here from the specification alone (TaskSpec.msg, Gains.msg, the brief's limits).
"""

import dataclasses
import math
import re

from conftest import random_configurations, sampled_growth
from cosmos_control import (
    DecodedTask,
    GAIN_FIELDS,
    Mode,
    OperationalSpaceModel,
    peak_speed,
    reach_bound,
    TASK_MODES,
    TaskLimits,
    validate_task,
)
from cosmos_description import load_robot
from hypothesis import event, given, HealthCheck, settings, strategies as st
import numpy as np
import pinocchio as pin
import pytest

NAN = float('nan')
INF = float('inf')
DEFAULTS = TaskLimits()
#: Loose speed limits: isolate the reachability check from the speed check.
NO_SPEED_LIMIT = TaskLimits(max_speed_mps=1e6, max_angular_speed_rps=1e6)
R_DOWN_XYZW = [1.0, 0.0, 0.0, 0.0]     # rot_x(pi): finger z axis pointing down


def contact_fields(**changes) -> dict:
    """Return a valid contact task (force along -z of R0), with ``changes`` applied."""
    fields = {
        'mode': 2,
        'force_frame': list(R_DOWN_XYZW),
        'sigma_f': [1, 1, 0],
        'moment_frame': [0.0, 0.0, 0.0, 1.0],
        'sigma_r': [1, 1, 1],
        'position_d': [0.5, -0.1, 0.3],
        'orientation_d': list(R_DOWN_XYZW),
        'twist_d': [0.02, 0.0, 0.0, 0.0, 0.0, 0.0],
        'accel_d': [0.0, 0.0, 0.0, 0.0, 0.0, 0.1],
        'wrench_d': [0.0, 0.0, -10.0, 0.0, 0.0, 0.0],
        'use_gains': False,
        'gains': dict.fromkeys(GAIN_FIELDS, 2.0),
    }
    fields.update(changes)
    return fields


def names(message: str, field: str, *values: str) -> bool:
    """Tell whether ``message`` names ``field`` and each value as a separate token."""
    return field in message and all(
        re.search(rf'(?<![\w.]){re.escape(value)}(?![\w])', message) for value in values)


def rejection(fields, *args, **kwargs) -> str:
    with pytest.raises(ValueError) as err:
        validate_task(fields, *args, **kwargs)
    return str(err.value)


def xyzw(R: np.ndarray) -> list:
    return [float(v) for v in pin.Quaternion(R).coeffs()]


# ----------------------------------------------------------------------- field checks

def test_valid_contact_task_is_accepted_and_decoded():
    task = validate_task(contact_fields(), DEFAULTS)
    assert isinstance(task, DecodedTask)
    assert task.mode is Mode.CONTACT and task.mode.label == 'contact'
    np.testing.assert_allclose(task.spec.Omega_tilde[:3, :3], np.diag([0.0, 0.0, 1.0]),
                               atol=1e-12)
    np.testing.assert_allclose(task.spec.Omega + task.spec.Omega_tilde, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(task.rotation_d, np.diag([1.0, -1.0, -1.0]), atol=1e-12)
    np.testing.assert_array_equal(task.position_d, [0.5, -0.1, 0.3])
    np.testing.assert_array_equal(task.wrench_d, [0, 0, -10.0, 0, 0, 0])
    assert task.gains is None
    assert validate_task(contact_fields(use_gains=True)).gains == dict.fromkeys(GAIN_FIELDS,
                                                                                2.0)


def test_modes_are_the_message_constants():
    assert [(int(mode), mode.label) for mode in TASK_MODES] == [
        (0, 'free_motion'), (1, 'impact_transition'), (2, 'contact')]
    for mode in TASK_MODES:
        assert validate_task(contact_fields(mode=int(mode))).mode is mode


def test_mode_error_and_decoded_task_mode_read_as_before():
    """The mode error text is the one MODES gave; a DecodedTask keeps its mode a Mode."""
    assert rejection(contact_fields(mode=7)) == (
        'task_spec.mode = 7: must be one of [0, 1, 2] (free_motion, impact_transition, '
        'contact)')
    task = validate_task(contact_fields())
    assert f'task specification 3 accepted: {task.mode}' == \
        'task specification 3 accepted: contact'
    by_label = dataclasses.replace(task, mode='free_motion')
    assert by_label.mode is Mode.FREE_MOTION
    with pytest.raises(ValueError, match='approach'):
        dataclasses.replace(task, mode=Mode.APPROACH)


def test_gains_are_ignored_unless_used():
    assert validate_task(contact_fields(gains={'kp_position': -1.0})).gains is None
    fields = contact_fields()
    del fields['gains']
    assert validate_task(fields).gains is None


BAD_FIELDS = [
    # (changes, field named, values named)
    ({'mode': 7}, 'task_spec.mode', ['7', '0', '1', '2']),
    ({'mode': 1.0}, 'task_spec.mode', ['1.0']),
    ({'mode': True}, 'task_spec.mode', ['True']),
    ({'force_frame': [0.0, 0.0, 0.0, 0.5]}, 'task_spec.force_frame', ['0.5', '0.001']),
    ({'moment_frame': [0.0, 2.0, 0.0, 0.0]}, 'task_spec.moment_frame', ['2', '0.001']),
    ({'orientation_d': [0.0, 0.0, 0.0, 0.0]}, 'task_spec.pose_d.orientation', ['0', '0.001']),
    ({'orientation_d': [0.0, 0.0, 1.0]}, 'task_spec.pose_d.orientation', ['(3,)']),
    ({'force_frame': [NAN, 0.0, 0.0, 1.0]}, 'task_spec.force_frame', ['nan']),
    ({'sigma_f': [1, 1, 2]}, 'task_spec.sigma_f', ['2']),
    ({'sigma_r': [0, 255, 1]}, 'task_spec.sigma_r', ['255']),
    ({'sigma_r': [0, 1]}, 'task_spec.sigma_r', ['[0, 1]']),
    ({'sigma_f': ['1', '1', '0']}, 'task_spec.sigma_f', ["'1'"]),
    ({'position_d': [0.5, NAN, 0.3]}, 'task_spec.pose_d.position', ['nan']),
    ({'position_d': [0.5, 0.3]}, 'task_spec.pose_d.position', ['3', '(2,)']),
    ({'twist_d': [0.0] * 5 + [INF]}, 'task_spec.twist_d', ['inf']),
    ({'accel_d': [NAN] + [0.0] * 5}, 'task_spec.accel_d', ['nan']),
    ({'wrench_d': [0.0] * 3 + [-INF, 0.0, 0.0]}, 'task_spec.wrench_d', ['-inf']),
    ({'wrench_d': [0.0] * 7}, 'task_spec.wrench_d', ['6', '(7,)']),
    ({'wrench_d': None}, 'task_spec.wrench_d', ['None']),
    ({'use_gains': 'yes'}, 'task_spec.use_gains', ["'yes'"]),
    ({'use_gains': True, 'gains': None}, 'task_spec.gains', ['None']),
    ({'use_gains': True, 'gains': {'kp_position': 1.0}}, 'task_spec.gains.kv_position',
     ['missing']),
    ({'use_gains': True, 'gains': dict(dict.fromkeys(GAIN_FIELDS, 1.0), k_fdot=1.0)},
     'task_spec.gains', ['k_fdot']),
    ({'wrench': [0.0] * 6}, 'task_spec.wrench', ['wrench']),
]


@pytest.mark.parametrize('changes, field, values', BAD_FIELDS,
                         ids=[f'{field}:{values[0]}' for _, field, values in BAD_FIELDS])
def test_bad_field_is_rejected_naming_field_value_and_limit(changes, field, values):
    text = rejection(contact_fields(**changes), DEFAULTS)
    assert names(text, field, *values), text


def test_missing_field_is_named():
    fields = contact_fields()
    del fields['accel_d']
    assert names(rejection(fields), 'task_spec.accel_d', 'missing')


@pytest.mark.parametrize('name, value, bound', [
    ('kp_position', 0.0, '> 0'), ('kv_position', -2.0, '> 0'), ('kp_orientation', NAN, '> 0'),
    ('kv_orientation', INF, '> 0'), ('k_f', -1.0, '>= 0'), ('k_vf', NAN, '>= 0'),
    ('k_m', -INF, '>= 0'), ('k_vm', -1e-9, '>= 0')])
def test_bad_gain_is_rejected_with_its_bound(name, value, bound):
    gains = dict.fromkeys(GAIN_FIELDS, 2.0)
    gains[name] = value
    text = rejection(contact_fields(use_gains=True, gains=gains))
    assert f'task_spec.gains.{name} = {value}: must be a finite number {bound}' in text, text


@pytest.mark.parametrize('name', ['k_f', 'k_vf', 'k_m', 'k_vm'])
def test_zero_force_gain_is_accepted(name):
    gains = dict.fromkeys(GAIN_FIELDS, 2.0)
    gains[name] = 0.0
    assert validate_task(contact_fields(use_gains=True, gains=gains)).gains[name] == 0.0


def test_slightly_denormalised_quaternion_is_accepted_and_normalised():
    task = validate_task(contact_fields(orientation_d=[1.0 + 5e-4, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(task.rotation_d, np.diag([1.0, -1.0, -1.0]), atol=1e-12)


# ----------------------------------------------------------------------------- limits

def test_default_limits():
    assert DEFAULTS == TaskLimits(max_force_n=50.0, max_moment_nm=5.0, max_speed_mps=1.0,
                                  max_angular_speed_rps=3.0, kp_position=400.0,
                                  kv_position=40.0, kp_orientation=400.0, kv_orientation=40.0)


@pytest.mark.parametrize('field, value', [('max_force_n', 0.0), ('max_moment_nm', -1.0),
                                          ('max_speed_mps', NAN), ('kp_position', INF),
                                          ('kv_orientation', 'fast'), ('kv_position', None)])
def test_limits_check_their_own_values(field, value):
    with pytest.raises(ValueError) as err:
        TaskLimits(**{field: value})
    assert names(str(err.value), f'TaskLimits.{field}', repr(value), '0'), str(err.value)


LIMIT_CASES = [
    # (changes, field, values named: the magnitude and the limit)
    ({'wrench_d': [0.0, 0.0, -60.0, 0.0, 0.0, 0.0]}, 'task_spec.wrench_d.force',
     ['60', 'max_force_n', '50']),
    # along a motion direction (x, y are free motion here): whole vector, still refused
    ({'wrench_d': [30.0, 40.0, -10.0, 0.0, 0.0, 0.0]}, 'task_spec.wrench_d.force',
     ['50.9902', 'max_force_n', '50']),
    ({'wrench_d': [0.0, 0.0, -10.0, 0.0, 6.0, 0.0]}, 'task_spec.wrench_d.torque',
     ['6', 'max_moment_nm', '5']),
    ({'twist_d': [1.2, 0.9, 0.0, 0.0, 0.0, 0.0]}, 'task_spec.twist_d.linear',
     ['1.5', 'max_speed_mps', '1']),
    ({'twist_d': [0.0, 0.0, 0.0, 0.0, 0.0, -4.0]}, 'task_spec.twist_d.angular',
     ['4', 'max_angular_speed_rps', '3']),
]


@pytest.mark.parametrize('changes, field, values', LIMIT_CASES,
                         ids=[f'{field}:{values[0]}' for _, field, values in LIMIT_CASES])
def test_limit_exceeded_is_rejected_naming_field_value_and_limit(changes, field, values):
    fields = contact_fields(**changes)
    validate_task(fields)                    # valid without limits
    text = rejection(fields, DEFAULTS)
    assert names(text, field, *values), text


def test_values_within_the_limits_are_accepted():
    validate_task(contact_fields(wrench_d=[0.0, 0.0, -49.9, 0.0, 0.0, 4.9],
                                 twist_d=[0.0, 0.99, 0.0, 2.9, 0.0, 0.0]), DEFAULTS)


def test_model_checks_need_model_q_and_limits(osm):
    with pytest.raises(ValueError, match='model, q'):
        validate_task(contact_fields(), DEFAULTS, osm)
    with pytest.raises(ValueError, match='limits'):
        validate_task(contact_fields(), None, osm, np.zeros(6))
    with pytest.raises(ValueError, match='q = '):
        validate_task(contact_fields(), DEFAULTS, osm, np.zeros(5))


# ---------------------------------------------------------- reachability and speed

def hold_fields(osm, q, **changes) -> dict:
    """Return a free-motion task holding the pose at q, with ``changes`` applied."""
    position, rotation = osm.contact_pose(q)
    fields = contact_fields(mode=0, sigma_f=[1, 1, 1], force_frame=[0.0, 0.0, 0.0, 1.0],
                            position_d=position, orientation_d=xyzw(rotation),
                            twist_d=[0.0] * 6, accel_d=[0.0] * 6, wrench_d=[0.0] * 6)
    fields.update(changes)
    return fields


Q0 = load_robot().home_q  # the description's home pose


def test_targets_the_ik_reaches_from_nearby_are_accepted(osm, limits_of, rng):
    """The targets of test_kinematics' nearby-seed test, through validate_task."""
    lower, upper = limits_of
    for _ in range(60):
        q_target = rng.uniform(lower, upper)
        q = np.clip(q_target + rng.uniform(-0.3, 0.3, 6), lower, upper)
        # the same target through validate_task (speed check out of the way)
        validate_task(hold_fields(osm, q_target), NO_SPEED_LIMIT, osm, q)


def test_point_2_m_away_is_refused(osm):
    position, _ = osm.contact_pose(Q0)
    target = position + [2.0, 0.0, 0.0]
    text = rejection(hold_fields(osm, Q0, position_d=target), NO_SPEED_LIMIT, osm, Q0)
    assert names(text, 'task_spec.pose_d.position', str(target.tolist()), '2', '0.001'), text


def test_point_just_out_of_reach_is_refused_by_the_ik(osm):
    shoulder = osm.model.jointPlacements[1].translation
    target = shoulder + [1.3, 0.0, 0.0]          # past the stretched arm
    assert np.linalg.norm(target - shoulder) < reach_bound(osm)   # not the quick bound
    text = rejection(hold_fields(osm, Q0, position_d=target), NO_SPEED_LIMIT, osm, Q0)
    assert names(text, 'task_spec.pose_d.position', str(target.tolist()), '0.001'), text
    assert 'joint limits' in text, text


def test_pose_needing_a_joint_past_its_limit_is_refused(puma_model):
    narrow = puma_model.copy()
    lower, upper = narrow.lowerPositionLimit.copy(), narrow.upperPositionLimit.copy()
    lower[0], upper[0] = -0.5, 0.5
    narrow.lowerPositionLimit, narrow.upperPositionLimit = lower, upper
    osm_narrow = OperationalSpaceModel(narrow, frame='finger_contact')
    osm_full = OperationalSpaceModel(puma_model, frame='finger_contact')
    q_target = Q0.copy()
    q_target[0] = 1.4                               # the base turned 1.4 rad
    q = Q0.copy()
    q[0] = 0.5                                      # at the narrowed limit
    fields = hold_fields(osm_full, q_target)
    validate_task(fields, NO_SPEED_LIMIT, osm_full, q)      # fine within the URDF limits
    text = rejection(fields, NO_SPEED_LIMIT, osm_narrow, q)
    assert names(text, 'task_spec.pose_d.position', '0.001', '-0.5', '0.5'), text


def test_only_motion_directions_count(osm):
    """Contact with force along z0: a p_d below the surface is no motion step."""
    position, rotation = osm.contact_pose(Q0)
    down = position - [0.0, 0.0, 0.3]
    contact = {'mode': 2, 'sigma_f': [1, 1, 0], 'force_frame': R_DOWN_XYZW, 'position_d': down}
    validate_task(hold_fields(osm, Q0, **contact), DEFAULTS, osm, Q0)
    # the same p_d in free motion (Omega = I whatever the flags) is a 0.3 m step
    text = rejection(hold_fields(osm, Q0, **dict(contact, mode=0)), DEFAULTS, osm, Q0)
    v_peak = peak_speed(0.3, 400.0, 40.0)
    assert names(text, 'task_spec.pose_d.position', '0.3', f'{v_peak:.6g}', 'max_speed_mps',
                 '1'), text
    # 0.3 m along y (a motion direction) in contact is refused too
    text = rejection(hold_fields(osm, Q0, **dict(contact, position_d=position + [0, 0.3, 0])),
                     DEFAULTS, osm, Q0)
    assert names(text, 'task_spec.pose_d.position', '0.3', f'{v_peak:.6g}'), text


def test_rotation_step_is_limited_unless_moment_controlled(osm):
    position, rotation = osm.contact_pose(Q0)
    turned = xyzw(pin.exp3(np.array([0.0, 0.0, 0.5])) @ rotation)    # 0.5 rad about z0
    text = rejection(hold_fields(osm, Q0, orientation_d=turned), DEFAULTS, osm, Q0)
    assert names(text, 'task_spec.pose_d.orientation', '0.5', f'{0.5 * 20 / math.e:.6g}',
                 'max_angular_speed_rps', '3'), text
    # moment control about every axis: the orientation is the environment's, not a step
    validate_task(hold_fields(osm, Q0, mode=2, sigma_r=[0, 0, 0], orientation_d=turned),
                  DEFAULTS, osm, Q0)
    # moment control about z0 only: the step is about z0, so it does not count either
    validate_task(hold_fields(osm, Q0, mode=2, sigma_r=[1, 1, 0], orientation_d=turned),
                  DEFAULTS, osm, Q0)


def test_speed_check_uses_the_task_gains_when_given(osm):
    position, _ = osm.contact_pose(Q0)
    fields = hold_fields(osm, Q0, position_d=position + [0.0, 0.3, 0.0])
    rejection(fields, DEFAULTS, osm, Q0)
    soft = dict(dict.fromkeys(GAIN_FIELDS, 0.0), kp_position=4.0, kv_position=4.0,
                kp_orientation=4.0, kv_orientation=4.0)
    validate_task(dict(fields, use_gains=True, gains=soft), DEFAULTS, osm, Q0)
    # and the limits' configured gains otherwise
    validate_task(fields, TaskLimits(kp_position=4.0, kv_position=4.0), osm, Q0)


# ------------------------------------------------------------- property: field checks

# Hypothesis chooses, per field, what kind of value it gets (valid or which malformation)
# and a seed; the numbers of most fields then come from numpy with that seed (drawing
# every float through Hypothesis costs ~17 ms an example). The limit-relevant vectors
# (wrench_d, twist_d) also come as Hypothesis floats, for its boundary values.
NASTY = [NAN, INF, -INF, 0.0, -0.0, 1e308, -1e308, 5e-324, 1e-300, 1e9]
MALFORMED = [None, 'abc', ['a', 'b', 'c'], {'x': 1.0}, [None, 1.0], 3.0, b'\x00']
VECTOR_KINDS = ['finite', 'finite', 'tuple', 'array', 'nasty', 'nonfinite', 'length',
                'malformed']
QUATERNION_KINDS = ['unit', 'unit', 'array', 'near', 'scaled', 'nonfinite', 'length',
                    'malformed']
FLAG_KINDS = ['binary', 'binary', 'bool', 'bad', 'length', 'malformed']
GAIN_KINDS = ['positive', 'positive', 'zero', 'negative', NAN, INF, -INF, None, 'x', True]


def vector_of(rng: np.random.Generator, kind: str, size: int):
    if kind == 'small':          # within every limit
        return rng.uniform(-0.3, 0.3, size).tolist()
    values = rng.uniform(-1e3, 1e3, size).tolist()
    if kind == 'tuple':
        return tuple(values)
    if kind == 'array':
        return np.array(values)
    if kind == 'nasty':          # finite or not, from the awkward values
        return [NASTY[i] for i in rng.integers(0, len(NASTY), size)]
    if kind == 'nonfinite':
        values[rng.integers(size)] = [NAN, INF, -INF][rng.integers(3)]
    elif kind == 'length':
        length = int(rng.integers(0, size + 3))
        return rng.uniform(-1.0, 1.0, length + (length >= size)).tolist()
    elif kind == 'malformed':
        return MALFORMED[rng.integers(len(MALFORMED))]
    return values


def quaternion_of(rng: np.random.Generator, kind: str):
    unit = rng.normal(size=4)
    unit = (unit / np.linalg.norm(unit)).tolist()
    if kind == 'array':
        return np.array(unit)
    if kind == 'near':           # within the tolerance 1e-3 of unit norm
        return [v * (1.0 + rng.uniform(-5e-4, 5e-4)) for v in unit]
    if kind == 'scaled':         # clearly off unit norm
        factor = rng.uniform(0.0, 0.99) if rng.integers(2) else rng.uniform(1.01, 1e3)
        return [v * factor for v in unit]
    if kind in ('nonfinite', 'length', 'malformed'):
        return vector_of(rng, kind, 4)
    return unit


def flags_of(rng: np.random.Generator, kind: str):
    if kind == 'binary':
        return rng.integers(0, 2, 3).tolist()
    if kind == 'bool':
        return [bool(v) for v in rng.integers(0, 2, 3)]
    if kind == 'bad':
        choices = [0, 1, 2, 255, 0.5, -1, True, False, NAN, 1.0]
        return [choices[i] for i in rng.integers(0, len(choices), 3)]
    if kind == 'length':
        return rng.integers(0, 2, [0, 1, 2, 4, 5][rng.integers(5)]).tolist()
    return MALFORMED[rng.integers(len(MALFORMED))]


def gain_of(rng: np.random.Generator, kind):
    if kind == 'positive':
        return float(10.0 ** rng.uniform(-3.0, 4.0))
    if kind == 'zero':
        return 0.0
    if kind == 'negative':
        return -float(10.0 ** rng.uniform(-6.0, 3.0))
    return kind


# Strategies are built once: building them inside the composite costs ~0.4 ms a draw.
# Each example is a plan: all fields valid, one or two malformed, or every field drawn
# from all kinds ('chaos'); malformed fields may also be a missing or an unknown key.
SEEDS = st.integers(0, 2 ** 32 - 1)
PLAN = st.sampled_from(['valid', 'valid', 'one', 'one', 'one', 'two', 'chaos'])
CORRUPTIBLE = st.sampled_from(['accel_d', 'force_frame', 'gains', 'mode', 'moment_frame',
                               'orientation_d', 'position_d', 'sigma_f', 'sigma_r', 'twist_d',
                               'use_gains', 'wrench_d', 'missing_key', 'extra_key'])
FIELD_KEYS = st.sampled_from(['accel_d', 'force_frame', 'gains', 'mode', 'moment_frame',
                              'orientation_d', 'position_d', 'sigma_f', 'sigma_r', 'twist_d',
                              'use_gains', 'wrench_d'])
EXTRA_KEYS = st.sampled_from(['wrench', 'pose_d', 'header'])
KINDS = {  # field kind -> (valid kinds, all kinds)
    'mode': (st.sampled_from([0, 1, 2, np.uint8(2)]),
             st.one_of(st.integers(-3, 300),
                       st.sampled_from([0, 1.0, True, None, '1', np.uint8(1)]))),
    'vector': (st.sampled_from(['small', 'finite', 'tuple', 'array']),
               st.sampled_from(VECTOR_KINDS + ['small'])),
    'quaternion': (st.sampled_from(['unit', 'array', 'near']),
                   st.sampled_from(QUATERNION_KINDS)),
    'flags': (st.sampled_from(['binary', 'bool']), st.sampled_from(FLAG_KINDS)),
    'use_gains': (st.sampled_from([False, True]),
                  st.sampled_from([False, True, 0, 1, 'yes', None])),
    'gains': (st.sampled_from(['all', 'absent']),
              st.sampled_from(['all', 'missing', 'extra', 'absent', 'malformed'])),
    'positive_gain': (st.just('positive'), st.sampled_from(GAIN_KINDS)),
    'force_gain': (st.sampled_from(['positive', 'zero']), st.sampled_from(GAIN_KINDS)),
    'source': (st.sampled_from(['numpy', 'numpy', 'hypothesis']),
               st.sampled_from(['numpy', 'numpy', 'hypothesis'])),
}
LIMITED = {'twist_d': st.tuples(*[st.floats(-2.0, 2.0)] * 6),
           'wrench_d': st.tuples(*[st.floats(-80.0, 80.0)] * 6)}


@st.composite
def task_fields(draw):
    rng = np.random.default_rng(draw(SEEDS))
    plan = draw(PLAN)
    corrupt = {'one': {draw(CORRUPTIBLE)}, 'two': {draw(CORRUPTIBLE), draw(CORRUPTIBLE)},
               }.get(plan, set())

    def kind(field: str, kind_of: str):
        valid, every = KINDS[kind_of]
        return draw(every if plan == 'chaos' or field in corrupt else valid)

    fields = {'mode': kind('mode', 'mode'), 'use_gains': kind('use_gains', 'use_gains')}
    for key in ('force_frame', 'moment_frame', 'orientation_d'):
        fields[key] = quaternion_of(rng, kind(key, 'quaternion'))
    for key in ('sigma_f', 'sigma_r'):
        fields[key] = flags_of(rng, kind(key, 'flags'))
    for key, size in (('position_d', 3), ('accel_d', 6), ('twist_d', 6), ('wrench_d', 6)):
        if key in LIMITED and draw(KINDS['source'][0]) == 'hypothesis':
            floats = list(draw(LIMITED[key]))     # within or beyond the limits
            fields[key] = floats if plan == 'chaos' or key in corrupt else [
                0.01 * v for v in floats]
        else:
            fields[key] = vector_of(rng, kind(key, 'vector'), size)
    gains_kind = kind('gains', 'gains')
    if gains_kind == 'malformed':
        fields['gains'] = MALFORMED[rng.integers(len(MALFORMED))]
    elif gains_kind != 'absent':
        gains = {name: gain_of(rng, kind('gains', 'positive_gain' if name.startswith(
            ('kp_', 'kv_')) else 'force_gain')) for name in GAIN_FIELDS}
        if gains_kind == 'missing':
            del gains[GAIN_FIELDS[rng.integers(len(GAIN_FIELDS))]]
        elif gains_kind == 'extra':
            gains['k_fdot'] = 1.0
        fields['gains'] = gains
    if 'missing_key' in corrupt or (plan == 'chaos' and rng.integers(5) == 0):
        fields.pop(draw(FIELD_KEYS), None)
    if 'extra_key' in corrupt or (plan == 'chaos' and rng.integers(5) == 0):
        fields[draw(EXTRA_KEYS)] = 0.0
    return fields


PATHS = {'mode': 'task_spec.mode', 'force_frame': 'task_spec.force_frame',
         'sigma_f': 'task_spec.sigma_f', 'moment_frame': 'task_spec.moment_frame',
         'sigma_r': 'task_spec.sigma_r', 'position_d': 'task_spec.pose_d.position',
         'orientation_d': 'task_spec.pose_d.orientation', 'twist_d': 'task_spec.twist_d',
         'accel_d': 'task_spec.accel_d', 'wrench_d': 'task_spec.wrench_d',
         'use_gains': 'task_spec.use_gains', 'gains': 'task_spec.gains'}
SIZES = {'force_frame': 4, 'moment_frame': 4, 'orientation_d': 4, 'sigma_f': 3, 'sigma_r': 3,
         'position_d': 3, 'twist_d': 6, 'accel_d': 6, 'wrench_d': 6}


def numbers_of(value, size):
    """Return the list of ``size`` numbers in ``value``, or None if it is not one."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != size:
        return None
    if not all(isinstance(v, (int, float)) for v in value):
        return None
    return [float(v) for v in value]


def over(values, limit):
    """Tell whether |values| > limit; None when too close to the limit to call."""
    magnitude = math.hypot(*values)
    if abs(magnitude - limit) <= 1e-9 * limit:
        return None
    return magnitude > limit


def oracle(fields, limits):
    """
    Return (invalid paths, borderline) for a fields dict, from the specification alone.

    The paths are every ``task_spec.`` field that is wrong; the implementation must name
    at least one of them. ``borderline``: a magnitude within rounding of its limit.
    """
    bad, borderline = set(), False
    for key in fields:
        if key not in PATHS:
            bad.add(f'task_spec.{key}')
    for key, path in PATHS.items():
        if key not in fields and key != 'gains':
            bad.add(path)
    mode = fields.get('mode')
    integral = isinstance(mode, (int, np.integer)) and not isinstance(mode, bool)
    if 'mode' in fields and not (integral and mode in (0, 1, 2)):
        bad.add(PATHS['mode'])
    values = {}
    for key in SIZES:
        if key not in fields:
            continue
        numbers = numbers_of(fields[key], SIZES[key])
        if numbers is None or not all(math.isfinite(v) for v in numbers):
            bad.add(PATHS[key])
            continue
        if key in ('force_frame', 'moment_frame', 'orientation_d'):
            if abs(math.sqrt(sum(v * v for v in numbers)) - 1.0) > 1e-3:
                bad.add(PATHS[key])
                continue
        if key in ('sigma_f', 'sigma_r') and not all(v in (0.0, 1.0) for v in numbers):
            bad.add(PATHS[key])
            continue
        values[key] = numbers
    use_gains = fields.get('use_gains')
    if 'use_gains' in fields and type(use_gains) is not bool:
        bad.add(PATHS['use_gains'])
    if use_gains is True:
        gains = fields.get('gains')
        if not isinstance(gains, dict) or set(gains) - set(GAIN_FIELDS):
            bad.add('task_spec.gains')
        else:
            for name in GAIN_FIELDS:
                gain = gains.get(name)
                positive = name.startswith(('kp_', 'kv_'))
                if (type(gain) is not float or not math.isfinite(gain) or gain < 0.0
                        or (positive and gain == 0.0)):
                    bad.add(f'task_spec.gains.{name}')
            if limits is not None and not any(p.startswith('task_spec.gains') for p in bad):
                for kp, kv in (('kp_position', 'kv_position'),
                               ('kp_orientation', 'kv_orientation'), (None, 'k_vf'),
                               (None, 'k_vm')):
                    growth = sampled_growth(None if kp is None else gains[kp], gains[kv],
                                            limits.servo_period_s)
                    borderline |= 0.05 < growth < 20.0
                    if growth >= 20.0 and not (kp is None and gains[kv] == 0.0):
                        bad.add(f'task_spec.gains.{kp or kv}')
    if limits is not None:
        for key, part, path, limit in (
                ('wrench_d', slice(0, 3), 'task_spec.wrench_d.force', limits.max_force_n),
                ('wrench_d', slice(3, 6), 'task_spec.wrench_d.torque', limits.max_moment_nm),
                ('twist_d', slice(0, 3), 'task_spec.twist_d.linear', limits.max_speed_mps),
                ('twist_d', slice(3, 6), 'task_spec.twist_d.angular',
                 limits.max_angular_speed_rps)):
            if key in values:
                verdict = over(values[key][part], limit)
                borderline |= verdict is None
                if verdict:
                    bad.add(path)
    return bad, borderline


@settings(max_examples=2000, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.filter_too_much])
@given(fields=task_fields(), limits=st.sampled_from([None, DEFAULTS]))
def test_property_field_checks_agree_with_the_oracle(fields, limits):
    bad, borderline = oracle(fields, limits)
    event('oracle: invalid' if bad else 'oracle: valid')
    try:
        task = validate_task(fields, limits)
    except ValueError as err:
        text = str(err)
        assert bad or borderline, f'valid specification refused: {text}'
        assert 'task_spec.' in text, text
        assert any(path in text for path in bad) or borderline, (text, bad)
        return
    assert not bad or borderline, f'accepted although {sorted(bad)} are invalid'
    assert isinstance(task, DecodedTask)
    assert task.mode is Mode(int(fields['mode']))
    np.testing.assert_array_equal(task.position_d, np.asarray(fields['position_d'], float))
    np.testing.assert_allclose(task.spec.Omega + task.spec.Omega_tilde, np.eye(6),
                               atol=1e-12)


# --------------------------------------------------- property: reachability and speed

def motion_projector(quaternion, flags) -> np.ndarray:
    """R diag(flags) R^T of eq. 3, built here with Pinocchio from the (x, y, z, w) input."""
    x, y, z, w = quaternion
    R = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return R @ np.diag(np.asarray(flags, dtype=float)) @ R.T


def normalised(v: list) -> list:
    norm = math.sqrt(sum(c * c for c in v))
    return [c / norm for c in v] if norm > 0.1 else [0.0, 0.0, 0.0, 1.0]


UNIT_QUATERNIONS = st.tuples(*[st.floats(-1.0, 1.0)] * 4).map(normalised)
BINARY = st.lists(st.sampled_from([0, 1]), min_size=3, max_size=3)


@settings(max_examples=200, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(seed=st.integers(0, 2 ** 32 - 1),
       dq=st.tuples(*[st.floats(-0.3, 0.3)] * 6),
       mode=st.sampled_from([0, 1, 2]), force_frame=UNIT_QUATERNIONS, sigma_f=BINARY,
       moment_frame=UNIT_QUATERNIONS, sigma_r=BINARY,
       far=st.sampled_from([False, False, False, True]))
def test_property_first_target_reachability_and_speed(osm, seed, dq, mode, force_frame,
                                                      sigma_f, moment_frame, sigma_r, far):
    model = osm.model
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    q = random_configurations(model, np.random.default_rng(seed), 1)[0]
    q_target = np.clip(q + np.asarray(dq), lower, upper)
    position_d, rotation_d = osm.contact_pose(q_target)
    if far:
        position_d = position_d + [0.0, 0.0, 3.0]      # out of reach, above the arm
    fields = contact_fields(mode=mode, force_frame=force_frame, sigma_f=sigma_f,
                            moment_frame=moment_frame, sigma_r=sigma_r,
                            position_d=position_d, orientation_d=xyzw(rotation_d),
                            twist_d=[0.0] * 6, wrench_d=[0.0] * 6)
    # oracle: eq. 9 critically damped with the default gains, v_peak = d sqrt(kp) / e
    position, rotation = osm.contact_pose(q)
    free = mode == 0
    Omega_pos = np.eye(3) if free else motion_projector(force_frame, sigma_f)
    Omega_rot = np.eye(3) if free else motion_projector(moment_frame, sigma_r)
    distance = np.linalg.norm(Omega_pos @ (position_d - position))
    angle = np.linalg.norm(Omega_rot @ pin.log3(rotation_d @ rotation.T))
    speed = distance * math.sqrt(DEFAULTS.kp_position) / math.e
    angular_speed = angle * math.sqrt(DEFAULTS.kp_orientation) / math.e
    too_fast = (speed > DEFAULTS.max_speed_mps * (1 + 1e-6)
                or angular_speed > DEFAULTS.max_angular_speed_rps * (1 + 1e-6))
    slow = (speed < DEFAULTS.max_speed_mps * (1 - 1e-6)
            and angular_speed < DEFAULTS.max_angular_speed_rps * (1 - 1e-6))
    full_motion = free or (min(sigma_f) == 1 and min(sigma_r) == 1)
    try:
        validate_task(fields, DEFAULTS, osm, q)
    except ValueError as err:
        text = str(err)
        event('refused: speed' if 'peak speed' in text else 'refused: reach')
        assert 'task_spec.pose_d.' in text, text
        if far and distance > 2.0:
            assert 'task_spec.pose_d.position' in text, text
            return
        if slow:
            # The speed check must pass; only reachability may refuse, and not for a
            # target that is a forward-kinematics pose (Omega = I) next to q.
            assert 'peak speed' not in text, (q.tolist(), text)
            assert not (full_motion and not far), (
                f'reachable slow target refused from q = {q.tolist()}: {text}')
        return
    event('accepted')
    assert not too_fast, f'accepted with v {speed:.3g} m/s, w {angular_speed:.3g} rad/s'
    assert not (far and distance > 2.0), 'accepted a target 3 m above the workspace'


def test_gains_the_sampled_servo_cannot_stabilise_are_refused():
    gains = dict.fromkeys(GAIN_FIELDS, 2.0)
    gains.update(kp_position=40000.0, kv_position=4000.0)   # 100 x the servo's defaults
    text = rejection(contact_fields(use_gains=True, gains=gains), DEFAULTS)
    assert 'task_spec.gains.kp_position = 40000, kv_position = 4000' in text, text
    assert 'unstable' in text and 'limit < 1' in text
    gains.update(kp_position=400.0, kv_position=40.0, k_vf=500.0)     # k_vf T = 2.5
    text = rejection(contact_fields(use_gains=True, gains=gains), DEFAULTS)
    assert 'task_spec.gains.k_vf = 500' in text, text


@pytest.mark.parametrize('field', ['environment_stiffness', 'force_rise_time_s'])
def test_force_design_fields(field):
    """
    Take 0 or absent (the node's parameter) and > 0; refuse the rest.

    Negative, not finite or not a number is refused; a value together with the task's own
    gains too (it would be ignored).
    """
    value = {'environment_stiffness': 2e4, 'force_rise_time_s': 0.03}[field]
    assert getattr(validate_task(contact_fields()), field) == 0.0
    assert getattr(validate_task(contact_fields(**{field: value})), field) == value
    for bad in (-1.0, math.inf, math.nan, 'fast', True):
        text = rejection(contact_fields(**{field: bad}))
        assert f'task_spec.{field} = ' in text and '>= 0' in text, text
    text = rejection(contact_fields(use_gains=True, **{field: value}))
    assert f'task_spec.{field} = {value:g}' in text and 'use_gains' in text, text


@pytest.mark.parametrize('field,value,limit', [
    ('force_rise_time_s', 1e308, 'above the limit 1 s'),                # issue 32
    ('force_rise_time_s', 1.001, 'above the limit 1 s'),
    ('environment_stiffness', 1e308, '[100, 1e+09] N/m'),               # issue 32
    ('environment_stiffness', 1.001e9, '[100, 1e+09] N/m'),
    ('environment_stiffness', 99.9, '[100, 1e+09] N/m'),
    ('twist_duration_s', 1e308, 'above the limit 3600 s'),
    ('twist_duration_s', 3600.5, 'above the limit 3600 s')])
def test_design_inputs_outside_their_physical_ranges_are_refused(field, value, limit):
    """Finite but absurd: refused naming the field, the value and the limit (no limits)."""
    text = rejection(contact_fields(**{field: value}))
    assert f'task_spec.{field} = {value:g}' in text and limit in text, text


def test_design_inputs_at_the_ends_of_their_ranges_are_taken():
    for field, value in (('force_rise_time_s', 1.0), ('environment_stiffness', 100.0),
                         ('environment_stiffness', 1e9), ('twist_duration_s', 3600.0)):
        assert getattr(validate_task(contact_fields(**{field: value})), field) == value
    # and with the limits: a 1 s rise time is no damping beyond 1 / T
    validate_task(contact_fields(force_rise_time_s=1.0), TaskLimits(servo_period_s=0.005))


def test_a_force_rise_time_the_servo_cannot_give_is_refused_with_limits():
    limits = TaskLimits(servo_period_s=0.005)
    validate_task(contact_fields(force_rise_time_s=0.015), limits)
    text = rejection(contact_fields(force_rise_time_s=0.01), limits)
    assert 'task_spec.force_rise_time_s = 0.01' in text and 'shortest rise time' in text, text
    validate_task(contact_fields(force_rise_time_s=0.01), TaskLimits(servo_period_s=0.001))


def test_a_duration_bounds_the_motion_and_its_end_must_be_reachable(osm):
    assert validate_task(contact_fields()).twist_duration_s == 0.0
    assert validate_task(contact_fields(twist_duration_s=4.0)).twist_duration_s == 4.0
    for bad in (-1.0, math.nan, 'long'):
        text = rejection(contact_fields(twist_duration_s=bad))
        assert 'task_spec.twist_duration_s' in text and '>= 0 (0: for ever)' in text, text
    # with the gains of a task it stays allowed (it is no force design)
    validate_task(contact_fields(use_gains=True, twist_duration_s=2.0))
    q = Q0
    p, R = osm.contact_pose(q)
    free = {'mode': 0, 'force_frame': [0, 0, 0, 1.0], 'sigma_f': [1, 1, 1],
            'moment_frame': [0, 0, 0, 1.0], 'sigma_r': [1, 1, 1], 'position_d': p,
            'orientation_d': pin.Quaternion(R).coeffs(), 'twist_d': [0.1, 0, 0, 0, 0, 0],
            'accel_d': np.zeros(6), 'wrench_d': np.zeros(6), 'use_gains': False}
    validate_task(dict(free, twist_duration_s=1.0), TaskLimits(), osm, q)      # 10 cm on
    text = rejection(dict(free, twist_duration_s=30.0), TaskLimits(), osm, q)   # 3 m on
    assert 'task_spec.twist_duration_s = 30' in text and 'out of the workspace' in text, text
