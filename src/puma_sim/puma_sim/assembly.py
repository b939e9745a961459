"""
The simulator's plant and drive from its parameters (puma_sim_node), without ROS.

puma_sim_node reads and range-checks its parameters (a mapping of parameter name to value:
'backend', 'urdf_path', 'physics_dt', '<body>.enabled', '<body>.center', ..., 'tool_mass_kg',
'hold_time_constant_s', ...); the rules that combine them live here, each a plain function:

- ``backend_problem``: what a backend cannot model (a tool in MuJoCo, rotor inertia in
  PyBullet);
- ``simulation_config``: the plant's SimulationConfig (the enabled environment bodies);
- ``drive_model``: the drive's own model of the arm (load cells locked, the plant's rotor
  inertia and tool);
- ``drive_problem`` and ``make_drive``: the drive-side safety (puma_sim.drive.Drive) of a
  plant;
- ``assemble``: all of it, the plant (puma_sim.backends) at its initial_q and its drive.

A problem is the text of a parameter error (naming the parameter, its value and the limit);
``assemble`` raises it as an AssemblyError, which the node raises as its ParameterError.
Units SI (s, m, N, rad, kg).
"""

from __future__ import annotations

from typing import Mapping, Optional, Sequence, Tuple

from cosmos_control import HoldController, load_model
from cosmos_control.operational_space import attach_payload
from cosmos_description import Robot
import numpy as np
import pinocchio as pin
from puma_sim.backends import make_plant
from puma_sim.config import ENV_OBJECTS, SimulationConfig
from puma_sim.drive import ArmDynamics, Drive, recovery_speed_problem


class AssemblyError(ValueError):
    """A parameter the plant or its drive cannot take; the message names it and its limit."""


def backend_problem(params: Mapping) -> Optional[str]:
    """Return why 'backend' cannot model the plant the parameters ask for, or None."""
    if params['tool_mass_kg'] != 0.0 and params['backend'] != 'pybullet':
        return (f"parameter 'tool_mass_kg' = {params['tool_mass_kg']!r}: backend "
                f"{params['backend']!r} cannot mount a tool; use backend:=pybullet")
    if params['rotor_inertia'] and params['backend'] != 'mujoco':
        return (f"parameter 'rotor_inertia' = True: backend {params['backend']!r} has no "
                'joint armature; use backend:=mujoco')
    return None


def simulation_config(params: Mapping, robot: Robot, control_period: float) -> SimulationConfig:
    """
    Return the plant's settings: the parameters' and ``robot``'s (rotor inertia, name).

    ``control_period``: the servo period, s. An environment body is created when its
    '<body>.enabled' is True, with its other '<body>.*' parameters as its ObjectSpec fields.
    """
    env = {}
    for obj in ENV_OBJECTS:
        if params[f'{obj}.enabled']:
            prefix = f'{obj}.'
            env[obj] = {k[len(prefix):]: v for k, v in params.items()
                        if k.startswith(prefix) and k != f'{obj}.enabled'}
    return SimulationConfig(
        robot=robot.name, urdf_path=params['urdf_path'], gui=params['gui'],
        control_period=control_period,
        physics_dt=params['physics_dt'], friction_enabled=params['joint_friction'],
        k_s=params['finger_stiffness'], environment=env, tool_mass=params['tool_mass_kg'],
        tool_cog=tuple(float(c) for c in params['tool_cog_m']),
        rotor_inertia=robot.rotor_inertia.tolist() if params['rotor_inertia'] else None)


def drive_model(urdf_path: str, robot: Robot, config: SimulationConfig) -> pin.Model:
    """
    Return the drive's model of the arm: the URDF with the load cells locked.

    It carries the plant's rotor inertia and the tool the plant mounts (the robot's
    controller configured with its load): the safe hold's g(q) holds it where it is.
    """
    model = load_model(urdf_path, locked_joints=robot.load_cell_joints,
                       armature=config.rotor_inertia)
    return attach_payload(model, robot.contact_frame, config.tool_mass, config.tool_cog)


def drive_problem(params: Mapping, period_s: float, velocity_limits) -> Optional[str]:
    """
    Return why the drive's parameters cannot hold the arm, or None.

    hold_time_constant_s must be at least two control periods (``period_s``, s), and
    recovery_speed_rps within puma_sim.drive.recovery_speed_problem's bound of the joints'
    ``velocity_limits`` (rad/s).
    """
    if params['hold_time_constant_s'] < 2.0 * period_s:
        return (f"parameter 'hold_time_constant_s' = {params['hold_time_constant_s']!r}: "
                f'must be at least two control periods ({2.0 * period_s} s)')
    problem = recovery_speed_problem(params['recovery_speed_rps'], velocity_limits)
    if problem is not None:
        return f"parameter 'recovery_speed_rps' = {params['recovery_speed_rps']!r}: {problem}"
    return None


def make_drive(plant, model: pin.Model, sources: Sequence[str], joint_names: Sequence[str],
               period_s: float, params: Mapping) -> Drive:
    """
    Return the drive-side safety of ``plant`` (its limits), with ``model``'s dynamics.

    ``sources``: the contribution topics, summed in this order; ``period_s``: the tick, s;
    ``params``: the node's 'lockstep', 'torque_rate_limit', 'hold_time_constant_s' and the
    other settings of puma_sim.drive.Drive.
    """
    holder = HoldController(model, params['hold_time_constant_s'])
    return Drive(
        sources, joint_names, plant.joint_lower, plant.joint_upper,
        plant.torque_limits, params['torque_rate_limit'], period_s, holder,
        lockstep=params['lockstep'],
        contribution_timeout_ticks=params['contribution_timeout_ticks'],
        max_bad_samples=params['max_bad_samples'],
        saturation_hold_s=params['saturation_hold_s'],
        joint_limit_margin_rad=params['joint_limit_margin_rad'],
        lockstep_timeout_s=params['lockstep_timeout_s'], dynamics=ArmDynamics(model),
        velocity_limits=model.velocityLimit,
        recovery_speed_rps=params['recovery_speed_rps'])


def assemble(params: Mapping, robot: Robot, period_s: float) -> Tuple[object, Drive]:
    """
    Return (plant, drive) of the simulator's parameters, the plant at 'initial_q' (rad).

    The plant is the 'backend''s (simulation_config), the drive's sources are the
    'contributions' topics; ``period_s``: the servo period, s. AssemblyError with the
    problem of backend_problem or drive_problem.
    """
    problem = backend_problem(params)
    if problem is not None:
        raise AssemblyError(problem)
    plant = make_plant(params['backend'], simulation_config(params, robot, period_s))
    plant.reset(np.asarray(params['initial_q'], dtype=float))
    model = drive_model(params['urdf_path'], robot, plant.config)
    problem = drive_problem(params, period_s, model.velocityLimit)
    if problem is not None:
        raise AssemblyError(problem)
    drive = make_drive(plant, model, list(params['contributions']), robot.arm_joints,
                       period_s, params)
    return plant, drive
