"""
The parameter tables of the controller's nodes: every parameter of each node, once.

One table per executable (``TABLES``; the simulator's: puma_sim.parameters): name, default,
description with its unit, check (data: its limit printed by the reference) and read-only
flag. The nodes declare from these tables (CosmosNode: the robot and the shared rates
first, cosmos_nodes.parameters), the reference docs/nodes/<executable>.md is rendered from
them (cosmos_bringup.parameter_reference), and the parameters several nodes share (the
rates, the real-time priority, the robot model and tool, the input safety) are written once
in cosmos_nodes.parameters. The servo gains come from cosmos_control.gains.GAINS, where
each gain's name, default and unit are written once.
"""

from __future__ import annotations

import dataclasses
from typing import List, Optional

from cosmos_control import load_model, SENSOR_SOURCES
from cosmos_control.commander_motion import MAX_TRACKING_ERROR_M
from cosmos_control.gain_design import ENVIRONMENT_STIFFNESS_RANGE, MAX_FORCE_RISE_TIME_S
from cosmos_control.gains import DEFAULT_FORCE_DESIGN, FORCE_GAIN_MODES, GAINS
from cosmos_control.nullspace import DEFAULT_POSTURE_GAINS, joint_position_limits, PostureGains
from cosmos_control.oscillation import ACTIONS as OSCILLATION_ACTIONS, MAX_LOWERINGS
from cosmos_control.path import PathLimits
from cosmos_control.task_validation import TaskLimits
from cosmos_description import Robot
from cosmos_nodes.parameters import (BOOL, finite_list, in_range, input_safety_spec,
                                     model_specs, NodeTable, non_negative, one_of, ParamSpec,
                                     positive, Range, Rule)
import numpy as np

# ------------------------------------------------------------------ servos (servo_node)

#: N: the sensed force along the force directions that counts as contact (default of the
#: parameter contact_threshold_n, which the task commander has too).
CONTACT_THRESHOLD_N = 1.0

#: block -> the units of its integral clamps (cosmos_control.integral): motion, force.
INTEGRAL_UNITS = {'translation': ('m', 'n'), 'rotation': ('rad', 'nm')}


def beyond_paper_specs(block: str) -> list:
    """Return the parameters of what the servo does beyond the paper (issue 18)."""
    motion_unit, force_unit = INTEGRAL_UNITS[block]
    motion_limit, force_limit = (0.05, 10.0) if block == 'translation' else (0.1, 1.0)
    return [
        ParamSpec(f'integral_limit_{motion_unit}', motion_limit,
                  f'Anti-windup: largest target shift the motion integral may make, '
                  f'{motion_unit} (cosmos_control.integral).', positive),
        ParamSpec(f'integral_limit_{force_unit}', force_limit,
                  f'Anti-windup: largest force error the force integral may make up, '
                  f'{"N" if force_unit == "n" else "N m"}.', positive),
        ParamSpec('integral_delay_s', 0.05,
                  'The integrals start this long after contact (or a new specification) '
                  'begins, when the proportional loop has answered its step, s.',
                  in_range(0.0, 10.0)),
        ParamSpec('contact_loss_time_s', 0.03,
                  'In contact with a force target, a sensed force below contact_threshold_n '
                  'this long is contact lost: motion control towards the lost surface at '
                  'contact_loss_speed_mps for contact_loss_travel_m, re-contact through '
                  'eq. 18 (0: no detection), s.', non_negative),
        ParamSpec('contact_loss_speed_mps', 0.02,
                  'Speed towards the lost surface while contact is lost, m/s.', non_negative),
        ParamSpec('contact_loss_travel_m', 0.01,
                  'Farthest the reference moves towards the lost surface, m.', non_negative),
        ParamSpec('gain_ramp_s', 0.1,
                  'Gain changes (a parameter, a new specification, a lowered force gain) are '
                  'ramped over this time, s (0: at once).', in_range(0.0, 10.0)),
        ParamSpec('oscillation_action', 'lower_gains',
                  'On a sustained oscillation of the force error in contact: lower_gains '
                  '(multiply K_f by oscillation_gain_factor), hold (request the '
                  'safe hold) or off.', one_of(*OSCILLATION_ACTIONS)),
        ParamSpec('oscillation_window_s', 0.2,
                  'The oscillation monitor counts the swings of the force error over this '
                  'window, s.', positive),
        ParamSpec('oscillation_cycles', 3,
                  'Full swings about the force target within the window that are an '
                  'oscillation.', in_range(1, 1000)),
        ParamSpec('oscillation_band_n', 1.0,
                  'A swing counts once the force error is beyond +-this, N.', positive),
        ParamSpec('oscillation_gain_factor', 0.5,
                  f'lower_gains multiplies K_f (K_m) by this, {MAX_LOWERINGS} times at most; '
                  'the next oscillation requests the safe hold.', in_range(0.05, 0.95)),
    ]


def input_safety_specs() -> list:
    """Return the parameters of a servo's input checks (servo_node's docstring)."""
    return [
        input_safety_spec(),
        ParamSpec('max_input_age_ticks', 4, 'Oldest wrench a tick may be answered with, '
                  'control ticks.', in_range(0, 1000)),
        ParamSpec('coefficient_timeout_s', 0.1, 'How long the last dynamic coefficients may '
                  'be used after the high-level processor stops, s (sim time).', positive),
        ParamSpec('missing_input_resends', 5, 'Lockstep: re-sends of a tick (resend_period_s '
                  'apart, wall time) after which a missing input is taken as lost.',
                  in_range(1, 1000)),
        ParamSpec('fault_injection_exception_tick', -1, 'Fault-injection tests only: raise '
                  'one exception in the joint-state callback at the first tick at or after '
                  'this one (-1: never).',
                  in_range(-1, 2**62)),
    ]


def servo_specs(block: str, robot: Robot) -> list:
    """Return the own parameters of the servo of ``block`` ('translation', 'rotation')."""
    return model_specs(robot) + [
        ParamSpec('transition_duration_s', 0.05,
                  'Impact transition (eq. 18) lasts this long after contact is sensed, s, '
                  'then eq. 17 takes over; 0 keeps eq. 18 until the task changes.',
                  non_negative),
        ParamSpec('contact_threshold_n', CONTACT_THRESHOLD_N,
                  'Sensed force along the force directions that counts as contact, N.',
                  positive),
        ParamSpec('impact_transition_control', True,
                  'true: eq. 18 between first contact and eq. 17 (paper, section 4); '
                  'false: eq. 17 from the first sensed contact (no transition control).',
                  BOOL),
        ParamSpec('transition_end_speed_mps', 0.0,
                  'When > 0, the transition lasts transition_duration_s and then until the '
                  'speed along the force directions is below this, m/s (at most 10 times '
                  'the duration); 0: exactly transition_duration_s.', non_negative),
        ParamSpec('add_dynamics_compensation', block == 'translation',
                  'Add b_tilde + g (eq. 11, 14) to this contribution (exactly one servo).',
                  BOOL, True),
    ] + beyond_paper_specs(block) + input_safety_specs()


def position_servo_specs(robot: Robot) -> list:
    """Return the position servo's own parameters (the translation rows of eq. 17)."""
    return servo_specs('translation', robot)


def orientation_servo_specs(robot: Robot) -> list:
    """Return the orientation servo's own parameters (the rotation rows of eq. 17)."""
    return servo_specs('rotation', robot)


# ------------------------------------------------------------------ dynamics (dynamics_node)

DESIGN_DESCRIPTIONS = {
    'finger_stiffness': 'k_s of the finger load cells that the force design assumes (eq. 20), '
                        "N/m; the simulator's load cells take the same parameter.",
    'environment_stiffness': 'k_e of the surface along the force directions (eq. 20), N/m; '
                             'a task may give its own.',
    'force_rise_time_s': 'Designed 10-90 % rise time of the force loop (eq. 19 + 21), s; a task '
                         'may give its own.',
    'force_damping_ratio': 'Designed damping ratio zeta of the force loop.',
    'force_accel_limit_mps2': 'Largest acceleration the designed loop may ask for a force step '
                              "of the task's size, m/s^2 (0: no limit).",
}


def gain_specs(robot: Robot) -> list:
    """
    Return the servo gains and the force design (cosmos_control.gains: defaults, rule).

    One parameter per gain of cosmos_control.gains.GAINS (its name, default and unit);
    finger_stiffness defaults to ``robot``'s k_s (cosmos_description).
    """
    specs = [ParamSpec(g.name, g.default, g.text, positive if g.positive else non_negative)
             for g in GAINS]
    specs.append(ParamSpec('finger_stiffness', robot.finger_stiffness,
                           DESIGN_DESCRIPTIONS['finger_stiffness'], positive,
                           shown_default="the robot's k_s"))
    specs.append(ParamSpec('force_gains', 'designed', 'designed: K_f and K_vf from eq. 19-21 '
                           'along each force axis at the current configuration; fixed: k_f '
                           'and k_vf.', one_of(*FORCE_GAIN_MODES)))
    # the ranges of a design (cosmos_control.gain_design): the rise time's shortest is the
    # servo rate's (dynamics_node.check_gains)
    checks = {'environment_stiffness': in_range(*ENVIRONMENT_STIFFNESS_RANGE),
              'force_rise_time_s': Range(0.0, MAX_FORCE_RISE_TIME_S, open_lo=True),
              'force_accel_limit_mps2': non_negative}
    specs += [ParamSpec(name, DEFAULT_FORCE_DESIGN[name], DESIGN_DESCRIPTIONS[name],
                        checks.get(name, positive))
              for name in DEFAULT_FORCE_DESIGN if name != 'finger_stiffness']
    return specs


#: The defaults of the wrench limits (the dynamics node's and the commander's).
_TASK_LIMITS = TaskLimits()


def dynamics_specs(robot: Robot) -> list:
    """Return the dynamics node's own parameters: model, task limits, gains, design."""
    return model_specs(robot) + [
        input_safety_spec(),
        ParamSpec('max_force_n', _TASK_LIMITS.max_force_n,
                  'Largest |force| of a task wrench_d, N.', positive),
        ParamSpec('max_moment_nm', _TASK_LIMITS.max_moment_nm,
                  'Largest |moment| of a task wrench_d, N m.', positive),
        ParamSpec('max_speed_mps', 1.0, 'Largest |twist_d| linear and predicted peak speed '
                  'of the servo (eq. 9) towards the first target, m/s.', positive),
        ParamSpec('max_angular_speed_rps', 3.0, 'The same for rotation, rad/s.', positive),
        ParamSpec('max_reference_age_s', 0.5, 'A streamed specification '
                  '(TaskSpec.reference_stamp) is refused when its reference time is '
                  'further than this from the latest joint state, s (sim time).',
                  positive),
        ParamSpec('singularity_warning', 0.02, 'The status warns of a singularity while '
                  'the smallest singular value of J0 is below this.', positive),
    ] + gain_specs(robot)


# ------------------------------------------------------------------ force_sensor

def force_sensor_specs(robot: Robot) -> list:
    """Return the force sensor's own parameters (tool_mass_kg, tool_cog_m changeable)."""
    return model_specs(robot, True) + [
        ParamSpec('source', 'finger', "Which sensor feeds the controller: 'finger' (three "
                  "load cells, forces only) or 'wrist' (six-axis force wrist).",
                  one_of(*SENSOR_SOURCES)),
        ParamSpec('cutoff_hz', 60.0, 'Low-pass cut-off of the wrench, Hz (below Nyquist of '
                  'servo_rate_hz).', positive),
        ParamSpec('rate_cutoff_hz', 30.0, 'Cut-off of the force-rate estimate, Hz.',
                  positive),
        ParamSpec('tare_samples', 20, 'Readings averaged by the ~/tare service.',
                  in_range(1, 100000)),
        ParamSpec('compensate_finger_weight', False, 'true: also subtract the weight of '
                  "what the selected sensor carries of the robot itself (the URDF's "
                  'inertials: wrist 0.424 kg, finger cells 24/22/20 g) at the current '
                  'pose; false: the tare removes it at the tare pose only.', BOOL),
        input_safety_spec(),
    ]


# ------------------------------------------------------------------ posture_servo

#: parameter -> PostureGains field (cosmos_control.nullspace: the defaults, the rule).
POSTURE_GAINS = {'kp_posture': 'k_p', 'kv_posture': 'k_v', 'k_limit': 'k_limit',
                 'limit_margin_rad': 'limit_margin_rad'}
POSTURE_GAIN_DESCRIPTIONS = {
    'kp_posture': ('k_p of the posture servo, 1/s^2 (> 0).', '> 0'),
    'kv_posture': ('k_v of the posture servo, 1/s (> 0; critically damped at 2 sqrt(k_p)).',
                   '> 0'),
    'k_limit': ('Joint-limit avoidance gain, 1/s^2 (>= 0; 0: none).', '>= 0'),
    'limit_margin_rad': ('The joint-limit term acts this close to a limit, rad (> 0).', '> 0'),
}
#: The servos' input checks that concern the posture servo's inputs (no wrench there).
POSTURE_INPUT_PARAMETERS = ('max_bad_samples', 'coefficient_timeout_s',
                            'missing_input_resends')


def posture_problem(value, lower: np.ndarray, upper: np.ndarray) -> Optional[str]:
    """Return why ``value`` is not a posture within the joint limits (None: it is)."""
    problem = finite_list(lower.shape[0])(value)
    if problem is not None:
        return problem
    q = np.asarray(value, dtype=float)
    outside = np.flatnonzero((q < lower) | (q > upper))
    if outside.size:
        i = int(outside[0])
        return (f'joint {i} at {q[i]:.6g} rad is outside its limits [{lower[i]:.6g}, '
                f"{upper[i]:.6g}] rad (the URDF's)")
    return None


def posture_gain_problem(field: str):
    """Return the check of one PostureGains field: the library's rule (its error text)."""
    def problem(value) -> Optional[str]:
        try:
            PostureGains(**{**dataclasses.asdict(DEFAULT_POSTURE_GAINS), field: value})
        except (TypeError, ValueError) as err:
            return str(err)
        return None
    return problem


def posture_servo_specs(robot: Robot) -> list:
    """Return the posture servo's own parameters for ``robot`` (defaults: its home pose)."""
    lower, upper = joint_position_limits(load_model(robot.urdf_path, robot.load_cell_joints))
    n = lower.shape[0]
    gains = [ParamSpec(name, float(getattr(DEFAULT_POSTURE_GAINS, field)),
                       POSTURE_GAIN_DESCRIPTIONS[name][0],
                       Rule(posture_gain_problem(field), POSTURE_GAIN_DESCRIPTIONS[name][1]))
             for name, field in POSTURE_GAINS.items()]
    return model_specs(robot) + [
        ParamSpec('posture_q', robot.home_q.tolist(), 'The posture Gamma_0 servos to, rad, '
                  "one per arm joint, within the URDF's limits (default: the home pose).",
                  Rule(lambda value: posture_problem(value, lower, upper),
                       f"{n} finite numbers within the URDF's joint limits"),
                  shown_default="the robot's home pose"),
    ] + gains + [s for s in input_safety_specs() if s.name in POSTURE_INPUT_PARAMETERS]


# ------------------------------------------------------------------ task_commander

_LIMITS = PathLimits()
#: The defaults of speed_mps (m/s) and blend_radius_m (m).
SPEED_MPS = 0.05
BLEND_RADIUS_M = 0.005
#: The most poses of a Path the commander reads (its parameter max_path_poses' default).
MAX_PATH_POSES = 10000


def commander_specs(robot: Robot) -> list:
    """Return the commander's own parameters (limits: cosmos_control.path.PathLimits)."""
    return model_specs(robot) + [
        ParamSpec('max_speed_mps', _LIMITS.max_speed_mps, 'Fastest speed of a motion, m/s.',
                  positive),
        ParamSpec('max_accel_mps2', _LIMITS.max_accel_mps2, 'Largest acceleration of a '
                  'motion, m/s^2 (tangential and normal parts each at most 1/sqrt(2) of it).',
                  positive),
        ParamSpec('max_angular_speed_rps', _LIMITS.max_angular_speed_rps,
                  'Fastest rotation of a motion, rad/s.', positive),
        ParamSpec('max_force_n', _TASK_LIMITS.max_force_n, 'Largest |force| of a '
                  'target_wrench, and of each of its components, N (refused before any '
                  'frame is computed from it).', positive),
        ParamSpec('max_moment_nm', _TASK_LIMITS.max_moment_nm, 'Largest |moment| of a '
                  'target_wrench, and of each of its components, N m.', positive),
        ParamSpec('speed_mps', SPEED_MPS, 'Speed of a target pose and of a path without '
                  'stamps, m/s (at most max_speed_mps).', positive),
        ParamSpec('blend_radius_m', BLEND_RADIUS_M, "Largest radius of a path's corner "
                  'blends, m (0: stop at every corner).', in_range(0.0, 1.0)),
        ParamSpec('approach_speed_mps', 0.02, 'Speed towards the surface before contact '
                  '(eq. 18), m/s.', in_range(1e-4, 0.5)),
        ParamSpec('approach_travel_m', 0.1, 'Farthest approach along the force before the '
                  'commander gives up and holds, m.', positive),
        ParamSpec('contact_threshold_n', CONTACT_THRESHOLD_N, 'Sensed force along the force '
                  'direction that counts as contact, N (the servos have a parameter of that '
                  'name).', positive),
        ParamSpec('max_tracking_error_m', MAX_TRACKING_ERROR_M, 'Largest distance of the '
                  'tip from the reference in the motion directions, m; beyond it the motion '
                  'could not be followed and ends "stopped" where the tip is.', positive),
        ParamSpec('max_path_poses', MAX_PATH_POSES, 'Most poses of a ~/path; a larger Path is '
                  'refused from its serialized size (with max_string_bytes for its frame_ids) '
                  'before it is read.', in_range(1, 1000000), read_only=True),
        ParamSpec('extrapolate_s', 0.05, 'A segment moves the reference on at most this long '
                  'after its update, s (a late next segment then finds it still).',
                  in_range(1e-3, 1.0)),
    ]


#: executable (ros2 run cosmos_nodes <executable>; its page docs/nodes/<executable>.md) ->
#: its table. The posture servo is for a redundant arm: its reference is the Panda's.
TABLES = {table.executable: table for table in (
    NodeTable('dynamics', dynamics_specs),
    NodeTable('position_servo', position_servo_specs),
    NodeTable('orientation_servo', orientation_servo_specs),
    NodeTable('posture_servo', posture_servo_specs, robot='panda'),
    NodeTable('force_sensor', force_sensor_specs),
    NodeTable('task_commander', commander_specs),
)}


def own_specs(executable: str):
    """Return the function of the robot giving ``executable``'s own parameters (CosmosNode)."""
    return TABLES[executable].own


__all__: List[str] = [
    'beyond_paper_specs', 'BLEND_RADIUS_M', 'commander_specs', 'CONTACT_THRESHOLD_N',
    'dynamics_specs', 'force_sensor_specs', 'gain_specs', 'input_safety_specs',
    'INTEGRAL_UNITS', 'MAX_PATH_POSES', 'own_specs', 'posture_problem', 'POSTURE_GAINS',
    'posture_servo_specs', 'servo_specs', 'SPEED_MPS', 'TABLES',
]
