"""
The simulator's plant and drive from its parameters (puma_sim.assembly), without ROS.

The parameters are a plain mapping as puma_sim_node reads them; the values here are the
node's defaults where a test does not change them.
"""

from conftest import ROBOT, URDF
import numpy as np
from puma_sim.assembly import (assemble, AssemblyError, backend_problem, drive_model,
                               drive_problem, simulation_config)
from puma_sim.config import default_environment, ENV_OBJECTS
from puma_sim.plant import urdf_effort_limits
import pytest

PERIOD = 0.005      # s, the 200 Hz servo
PEAK = urdf_effort_limits(URDF, ROBOT.arm_joints)


def parameters(**changes) -> dict:
    """Return the simulator's parameters: the defaults, scene bodies off, then ``changes``."""
    params = {
        'backend': 'pybullet', 'urdf_path': URDF, 'gui': False, 'physics_dt': 0.0005,
        'joint_friction': False, 'finger_stiffness': ROBOT.finger_stiffness,
        'tool_mass_kg': 0.0, 'tool_cog_m': [0.0, 0.0, 0.0], 'rotor_inertia': False,
        'initial_q': ROBOT.home_q.tolist(), 'lockstep': True,
        'contributions': ['/position_servo/torque', '/orientation_servo/torque'],
        'torque_rate_limit': (PEAK / 0.01).tolist(), 'hold_time_constant_s': 0.05,
        'contribution_timeout_ticks': 4, 'max_bad_samples': 5, 'saturation_hold_s': 0.2,
        'joint_limit_margin_rad': 0.1, 'lockstep_timeout_s': 2.0, 'recovery_speed_rps': 0.2,
    }
    for name, body in default_environment().items():
        params[f'{name}.enabled'] = False
        fields = ('center', 'size', 'rpy') if body.shape == 'box' else (
            'center', 'axis', 'radius', 'length')
        for f in fields + ('stiffness', 'damping', 'friction'):
            value = getattr(body, f)
            params[f'{name}.{f}'] = list(value) if isinstance(value, tuple) else value
    params.update(changes)
    return params


def test_backend_problem_names_what_the_backend_cannot_model():
    assert backend_problem(parameters()) is None
    assert backend_problem(parameters(backend='mujoco', rotor_inertia=True)) is None
    assert backend_problem(parameters(tool_mass_kg=0.8, tool_cog_m=[0.0, 0.0, 0.05])) is None
    assert backend_problem(parameters(backend='mujoco', tool_mass_kg=0.8)) == (
        "parameter 'tool_mass_kg' = 0.8: backend 'mujoco' cannot mount a tool; use "
        'backend:=pybullet')
    assert backend_problem(parameters(rotor_inertia=True)) == (
        "parameter 'rotor_inertia' = True: backend 'pybullet' has no joint armature; use "
        'backend:=mujoco')


def test_simulation_config_takes_the_enabled_bodies_and_the_robot():
    cfg = simulation_config(parameters(**{'table.enabled': True, 'incline.enabled': True,
                                          'incline.friction': 0.6}), ROBOT, PERIOD)
    assert ENV_OBJECTS == tuple(default_environment())
    assert sorted(cfg.environment) == ['incline', 'table']
    table = default_environment()['table']
    assert tuple(cfg.environment['table'].center) == table.center
    assert cfg.environment['incline'].friction == 0.6
    assert cfg.control_period == PERIOD and cfg.substeps == 10
    assert cfg.robot == ROBOT.name and cfg.rotor_inertia is None
    rotors = simulation_config(parameters(rotor_inertia=True), ROBOT, PERIOD).rotor_inertia
    assert rotors == ROBOT.rotor_inertia.tolist()
    cfg = simulation_config(parameters(tool_mass_kg=0.5, tool_cog_m=[0, 0, 0.02]), ROBOT,
                            PERIOD)
    assert cfg.tool_mass == 0.5 and cfg.tool_cog == (0.0, 0.0, 0.02)


def test_drive_problem_checks_the_hold_and_the_recovery_speed():
    limits = drive_model(URDF, ROBOT, simulation_config(parameters(), ROBOT, PERIOD)
                         ).velocityLimit
    assert drive_problem(parameters(), PERIOD, limits) is None
    assert drive_problem(parameters(hold_time_constant_s=0.009), PERIOD, limits) == (
        "parameter 'hold_time_constant_s' = 0.009: must be at least two control periods "
        '(0.01 s)')
    problem = drive_problem(parameters(recovery_speed_rps=50.0), PERIOD, limits)
    assert problem.startswith("parameter 'recovery_speed_rps' = 50.0: must be in (0, ")


def test_the_drive_model_carries_the_plants_tool_and_rotors():
    bare = drive_model(URDF, ROBOT, simulation_config(parameters(), ROBOT, PERIOD))
    tool = drive_model(URDF, ROBOT, simulation_config(
        parameters(tool_mass_kg=0.8), ROBOT, PERIOD))
    rotors = drive_model(URDF, ROBOT, simulation_config(
        parameters(backend='mujoco', rotor_inertia=True), ROBOT, PERIOD))
    assert bare.nv == 6 and np.all(bare.armature == 0.0)
    masses = [sum(i.mass for i in m.inertias) for m in (bare, tool)]
    assert masses[1] - masses[0] == pytest.approx(0.8, abs=1e-12)
    assert np.array_equal(rotors.armature, ROBOT.rotor_inertia)


def test_assemble_builds_the_plant_at_initial_q_and_its_drive():
    q0 = ROBOT.home_q + 0.01
    plant, drive = assemble(parameters(initial_q=q0.tolist(), lockstep=False), ROBOT,
                            PERIOD)
    try:
        assert type(plant).__name__ == 'PumaSimulation'
        assert np.array_equal(plant.joint_state()[0], q0) and plant.time == 0.0
        assert drive.sources == ['/position_servo/torque', '/orientation_servo/torque']
        assert drive.tick == 0 and not drive.lockstep and not drive.holding
        assert np.array_equal(drive.guard.tau_max, plant.torque_limits)
        assert drive.holder.time_constant == 0.05
    finally:
        plant.close()
    with pytest.raises(AssemblyError, match="'rotor_inertia' = True: backend 'pybullet'"):
        assemble(parameters(rotor_inertia=True), ROBOT, PERIOD)
    with pytest.raises(AssemblyError, match="'hold_time_constant_s' = 0.001"):
        assemble(parameters(hold_time_constant_s=0.001), ROBOT, PERIOD)
