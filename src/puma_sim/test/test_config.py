"""SimulationConfig: defaults, dict input (ROS parameters), and errors that name the field."""

import math

from conftest import ROBOT
import numpy as np
from puma_sim.config import ObjectSpec, rpy_rotation, SimulationConfig
from puma_sim.simulation import PumaSimulation
import pybullet as p
import pytest


def test_defaults_validate():
    cfg = SimulationConfig()
    cfg.validate()
    assert cfg.control_period == 0.005 and cfg.physics_dt == 0.0005 and cfg.substeps == 10
    # the robot's facts are the robot description's (cosmos_description)
    assert cfg.gravity_z == -9.81 and cfg.k_s == ROBOT.finger_stiffness == 5.0e4
    assert not cfg.friction_enabled
    assert tuple(cfg.q_home) == tuple(ROBOT.home_q) and cfg.urdf_path == ''
    assert set(cfg.environment) == {'table', 'incline', 'cylinder'}


@pytest.mark.parametrize('field, value, words', [
    ('control_period', 0.0042, 'whole multiple'),
    ('control_period', 0.0, '> 0'),
    ('physics_dt', -1e-3, '> 0'),
    ('physics_dt', 0.01, '<= 0.002'),
    ('physics_dt', math.nan, 'finite'),
    ('k_s', 0.0, '> 0'),
    ('k_s', 'stiff', 'number'),
    ('load_cell_damping_ratio', -0.1, '>= 0'),
    ('load_cell_bias', (0.0, 1.0), '3 elements'),
    ('load_cell_noise_std', -1.0, '>= 0'),
    ('noise_seed', 1.5, 'integer'),
    ('q_home', (0.0,) * 5, '6 elements'),
    ('friction_enabled', 'yes', 'bool'),
    ('friction_scale', -1.0, '>= 0'),
    ('friction_stick_velocity', 0.0, '> 0'),
    ('solver_iterations', 0, '[1, 1000]'),
    ('gui', 1, 'bool'),
    ('urdf_path', '/nonexistent/puma.urdf', 'existing file'),
])
def test_validation_names_field_value_and_limit(field, value, words):
    cfg = SimulationConfig(**{field: value})
    with pytest.raises(ValueError) as err:
        cfg.validate()
    message = str(err.value)
    assert message.startswith(f'{field} = {value!r}'), message
    assert words in message, message


@pytest.mark.parametrize('spec, field, words', [
    ({'size': [0.4, 0.0, 0.25]}, 'environment.table.size', '> 0'),
    ({'center': [0.0, 0.0]}, 'environment.table.center', '3 elements'),
    ({'stiffness': -5.0}, 'environment.table.stiffness', '> 0'),
    ({'damping': -1.0}, 'environment.table.damping', '>= 0'),
    ({'friction': 20.0}, 'environment.table.friction', '<= 10'),
    ({'shape': 'cone'}, 'environment.table.shape', "'box' or 'cylinder'"),
    ({'shape': 'cylinder', 'axis': [0, 0, 0]}, 'environment.table.axis', 'non-zero'),
    ({'shape': 'cylinder', 'radius': 0.0}, 'environment.table.radius', '> 0'),
])
def test_environment_validation(spec, field, words):
    cfg = SimulationConfig(environment={'table': spec})
    with pytest.raises(ValueError) as err:
        cfg.validate()
    assert str(err.value).startswith(field) and words in str(err.value), str(err.value)


def test_unknown_keys_are_refused():
    with pytest.raises(ValueError, match=r'environment\.table\.colour'):
        SimulationConfig(environment={'table': {'colour': 'red'}})
    with pytest.raises(ValueError, match=r'SimulationConfig\.servo_rate'):
        SimulationConfig.from_dict({'servo_rate': 200})


def test_from_dict_nested_and_dotted():
    cfg = SimulationConfig.from_dict({
        'control_period': 0.01, 'friction_enabled': True,
        'environment': {'table': {'center': [0.5, 0.0, 0.1], 'size': [0.2, 0.2, 0.2]}},
        'environment.table.stiffness': 2e5,
    })
    cfg.validate()
    table = cfg.environment['table']
    assert cfg.control_period == 0.01 and cfg.friction_enabled
    assert table.stiffness == 2e5 and tuple(table.center) == (0.5, 0.0, 0.1)
    assert set(cfg.environment) == {'table'}          # the dict names exactly the bodies


def test_table_top_height_and_cylinder_inference():
    table = ObjectSpec.from_dict({'center': [0.55, -0.15, 0.0], 'size': [0.4, 0.4, 0.1],
                                  'top_height': 0.3})
    assert table.center[2] == pytest.approx(0.25)
    assert table.top_point() == pytest.approx([0.55, -0.15, 0.3])
    cyl = ObjectSpec.from_dict({'center': [0.5, 0.0, 0.2], 'radius': 0.04, 'axis': [0, 1, 0]})
    assert cyl.shape == 'cylinder'
    assert cyl.top_point() == pytest.approx([0.5, 0.0, 0.24])


def test_node_style_environment_is_accepted():
    """The dict puma_sim_node builds from its parameters (table / incline boxes)."""
    env = {'table': {'center': [0.55, -0.15, 0.125], 'size': [0.4, 0.4, 0.25],
                     'rpy': [0.0, 0.0, 0.0], 'stiffness': 1e5, 'damping': 500.0,
                     'friction': 0.3}}
    cfg = SimulationConfig(urdf_path='', gui=False, control_period=0.005, physics_dt=0.0005,
                           friction_enabled=False, k_s=5e4, environment=env)
    cfg.validate()


def test_too_stiff_load_cell_is_refused():
    """The explicit load-cell spring needs (w dt)^2 + 4 zeta w dt < 3 (stable below 4)."""
    with pytest.raises(ValueError, match=r'^k_s = 200000\.0: too stiff for physics_dt'):
        PumaSimulation(SimulationConfig(k_s=2e5, environment={}))
    # Four times the stiffness needs half the time step.
    sim = PumaSimulation(SimulationConfig(k_s=2e5, physics_dt=0.00025, environment={}))
    sim.close()


def test_reset_outside_joint_limits_is_refused(make_sim):
    sim = make_sim(environment={})
    q = np.array(ROBOT.home_q)
    q[1] = -1.0                                      # joint2 limit is -45 deg
    with pytest.raises(ValueError, match=r'^q\[1\] = -1\.0: outside the joint limits'):
        sim.reset(q)
    with pytest.raises(ValueError, match='qd'):
        sim.reset(ROBOT.home_q, [0.0, math.nan, 0.0, 0.0, 0.0, 0.0])


def test_rpy_rotation_is_pybullets_to_the_last_bit():
    """config.rpy_rotation replaces PyBullet's two calls: the same matrix, bit for bit."""
    rng = np.random.default_rng(7)
    angles = [(0.0, 0.0, 0.0), (math.radians(20.0), 0.0, 0.0), (0.1, -0.3, math.pi / 2)]
    angles += [tuple(a) for a in rng.uniform(-7.0, 7.0, (2000, 3))]
    for rpy in angles:
        expected = np.array(p.getMatrixFromQuaternion(p.getQuaternionFromEuler(rpy)))
        assert np.array_equal(rpy_rotation(rpy), expected.reshape(3, 3)), rpy
    # and it is the URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)
    r, pitch, y = 0.3, -0.2, 1.1
    rz = np.array([[math.cos(y), -math.sin(y), 0.0], [math.sin(y), math.cos(y), 0.0],
                   [0.0, 0.0, 1.0]])
    ry = np.array([[math.cos(pitch), 0.0, math.sin(pitch)], [0.0, 1.0, 0.0],
                   [-math.sin(pitch), 0.0, math.cos(pitch)]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(r), -math.sin(r)],
                   [0.0, math.sin(r), math.cos(r)]])
    assert np.allclose(rpy_rotation((r, pitch, y)), rz @ ry @ rx, rtol=0.0, atol=1e-15)
