"""
The simulator's parameter table: every parameter of puma_sim, once (cosmos_nodes.parameters).

Name, default (the robot's facts from cosmos_description: its URDF, home pose, k_s, peak
torques), description with its unit, check (data: its limit printed in the reference
docs/nodes/puma_sim.md, cosmos_bringup.parameter_reference) and read-only flag. The node
(puma_sim_node) declares from ``TABLE``; the robot, the rates and the real-time priority
are the shared ones every node declares first, the input safety (max_bad_samples) and
rotor_inertia too.
"""

from __future__ import annotations

from typing import Optional

from cosmos_control.payload import TOOL_MASS_MAX_KG
from cosmos_description import DEFAULT_ROBOT, Robot
from cosmos_nodes.parameters import (BOOL, EXISTING_FILE, finite_list, in_range,
                                     input_safety_spec, NodeTable, non_negative, one_of,
                                     ParamSpec, positive, positive_list, rotor_spec, Rule,
                                     TOOL_COG, TOOL_MASS)
from puma_sim.config import default_environment, ENV_OBJECTS, robot_named
from puma_sim.plant import urdf_effort_limits

# Default torque-rate limit: the peak torque (the URDF's effort limit) reached in no less
# than two 200 Hz ticks (10 ms), N m/s. A 7 cm free-motion step asks up to 14000 N m/s of
# joint 1 on its first tick (measured): the limit spreads that over two ticks.
TORQUE_RATE_TIME_S = 0.01


def _topic_names(value) -> Optional[str]:
    ok = isinstance(value, (list, tuple)) and all(isinstance(t, str) and t for t in value)
    return None if ok else 'must be a list of topic names'


#: The check of ``contributions``.
TOPICS = Rule(_topic_names, 'topic names')


def environment_specs() -> list:
    """Parameters of the environment bodies (defaults: puma_sim.simulation)."""
    defaults = default_environment()
    specs = []
    for obj in ENV_OBJECTS:
        d = defaults[obj]
        specs.append(ParamSpec(f'{obj}.enabled', False, f'Create the {obj} (config/cosmos.yaml '
                               "does: the experiments' scene).", BOOL, True))
        if d.shape == 'box':
            specs += [
                ParamSpec(f'{obj}.center', list(d.center), f'{obj} box centre in R0, m.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.size', list(d.size), f'{obj} box full extents, m.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.rpy', list(d.rpy), f'{obj} box roll, pitch, yaw in R0, rad.',
                          finite_list(3), True),
            ]
        else:
            specs += [
                ParamSpec(f'{obj}.center', list(d.center), f'{obj} centre in R0, m.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.axis', list(d.axis), f'{obj} axis direction in R0.',
                          finite_list(3), True),
                ParamSpec(f'{obj}.radius', d.radius, f'{obj} radius, m.', positive, True),
                ParamSpec(f'{obj}.length', d.length, f'{obj} length, m.', positive, True),
            ]
        specs += [
            ParamSpec(f'{obj}.stiffness', d.stiffness, f'{obj} contact stiffness k_e, N/m.',
                      positive, True),
            ParamSpec(f'{obj}.damping', d.damping, f'{obj} contact damping, N s/m.',
                      positive, True),
            ParamSpec(f'{obj}.friction', d.friction, f'{obj} Coulomb friction coefficient.',
                      non_negative, True),
        ]
    return specs


def default_torque_rate_limit(robot: Robot) -> list:
    """Return the default torque_rate_limit: each peak torque in 10 ms, N m/s (the URDF's)."""
    peak = urdf_effort_limits(robot.urdf_path, robot.arm_joints)
    return [float(t) / TORQUE_RATE_TIME_S for t in peak]


def safety_specs(robot: Robot) -> list:
    """Parameters of the drive-side safety (module docstring); ``robot``'s defaults."""
    return [
        ParamSpec('torque_rate_limit', default_torque_rate_limit(robot), 'Largest change of '
                  'each applied joint torque, N m/s (default: the peak torque in 10 ms).',
                  positive_list(len(robot.arm_joints)),
                  shown_default="the robot's peak torques / 0.01 s"),
        ParamSpec('hold_time_constant_s', 0.05, 'T_d of the safe hold g(q) - M(q) qd / T_d, s '
                  '(at least two control periods).', positive),
        ParamSpec('contribution_timeout_ticks', 4, 'A contribution older than this many ticks '
                  'is stale; in real time, none newer means hold.', in_range(1, 1000)),
        input_safety_spec(),
        ParamSpec('saturation_hold_s', 0.2, 'Time in a row with the commanded torque '
                  'saturated that means hold, s (simulated; the experiments saturate for up '
                  'to 50 ms when a fast motion starts).', positive),
        ParamSpec('joint_limit_margin_rad', 0.1, 'Hold when a joint moving outward would stop '
                  'this close to its limit (or past it) under the hold, rad.', non_negative),
        ParamSpec('recovery_speed_rps', 0.2, 'Speed at which /safety/recover moves a joint out '
                  'of its limit margin, rad/s (at most half the smallest URDF velocity limit; '
                  '0.2 rad/s covers the 0.12 rad in 0.6 s).', positive),
    ]


def parameter_specs(robot: str = DEFAULT_ROBOT) -> list:
    """Return every parameter of the simulator of ``robot``, with its default (the one place)."""
    return TABLE.specs(robot_named(robot))


def default_contributions(robot: Robot) -> list:
    """
    Return the default contributions: the position and orientation servos (eq. 17).

    A redundant arm (n > 6) adds the posture servo's null-space torque (Khatib 1987:
    Gamma = J0^T F + N^T Gamma_0; cosmos_nodes.posture_servo_node).
    """
    topics = ['/position_servo/torque', '/orientation_servo/torque']
    return topics + (['/posture_servo/torque'] if len(robot.arm_joints) > 6 else [])


def node_specs(robot: Robot) -> list:
    """Return the simulator's own parameters for ``robot`` (the shared ones aside)."""
    n = len(robot.arm_joints)
    return [
        ParamSpec('urdf_path', robot.urdf_path, 'Robot description (URDF).',
                  EXISTING_FILE, True, shown_default="the robot's URDF"),
        ParamSpec('backend', 'pybullet', 'Physics engine of the plant: pybullet (the bare '
                  'linkage: PyBullet has no joint armature) or mujoco (puma_sim.mujoco_plant; '
                  'needed for rotor_inertia).', one_of('pybullet', 'mujoco'), True),
        rotor_spec(),
        ParamSpec('gui', False, 'Open the PyBullet GUI instead of running headless '
                  '(backend pybullet only).', BOOL, True),
        ParamSpec('physics_dt', 0.0005, 'Physics step, s (<= 1 ms; the servo period must '
                  'be a whole number of steps).', positive, True),
        ParamSpec('initial_q', robot.home_q.tolist(), 'Initial joint positions, rad (default: '
                  "the robot's home pose: the finger tip 5 cm over the table).",
                  finite_list(n), True, shown_default="the robot's home pose"),
        ParamSpec('contributions', default_contributions(robot),
                  'Topics whose joint torques are summed into the applied torque (default: '
                  'the two servos, and the posture servo for more than 6 joints).',
                  TOPICS, True, shown_default="the servos' torque topics"),
        ParamSpec('lockstep_timeout_s', 2.0, 'Wall time without a complete tick before a '
                  'lockstep fault is reported, s.', positive),
        ParamSpec('resend_period_s', 0.02, 'Wall time after which an unanswered tick is '
                  'published again, s.', positive),
        ParamSpec('joint_friction', False, 'Coulomb, viscous and static breakaway joint '
                  "friction (the robot's configuration, urdf/<robot>.yaml).", BOOL, True),
        ParamSpec('finger_stiffness', robot.finger_stiffness,
                  'k_s of each finger load cell, N/m.', positive, True,
                  shown_default="the robot's k_s"),
        ParamSpec('tool_mass_kg', 0.0, 'Mass of a tool mounted between the sensors and the '
                  'tip (carried by the load cells, beyond the force wrist; the hold model of '
                  'the drive carries it too), kg; 0: none (at most '
                  f'{TOOL_MASS_MAX_KG} kg; backend pybullet only). The parameters of the same '
                  'name of the controller nodes are their model of it: a params file section '
                  "'/**' sets both.", TOOL_MASS, True),
        ParamSpec('tool_cog_m', [0.0, 0.0, 0.0], "The tool's centre of gravity in the "
                  'contact frame (finger_contact: finger axes, origin at the tip), m.',
                  TOOL_COG, True),
    ] + safety_specs(robot) + environment_specs()


#: The simulator's table (cosmos_nodes.parameters.NodeTable): ros2 run puma_sim puma_sim.
TABLE = NodeTable('puma_sim', node_specs)
