"""
COSMOS control library: Khatib & Burdick's unified motion and force control.

Pure numpy + Pinocchio (no ROS). Modules follow the paper:

- ``task_specification``: Sigma, Omega, Omega_tilde (eq. 1-4).
- ``operational_space``: J0, Lambda0, B_tilde, C_tilde, g, mu, p (eq. 5-14); load_model.
- ``control_laws``: Mode; F_m* (eq. 9), F_s* (eq. 16), F_a* (eq. 22) per block of rows;
  the torques of eq. 14, 17, 18 and the split into the COSMOS position and orientation
  servos (block_torque, servo_contribution).
- ``gain_design``: m_zf, k_zf and the force-loop gains (eq. 19-21), designed per task.
- ``gains``: the default gains, the gains in force for one update (resolve_gains), and
  their ramp on a change (GainRamp).
- ``sensing``: force-sensor filtering, force rate, tare, wrench frame changes, and the
  whole sensing chain with the finger's sign convention (SensingChain).
- ``force_processor``: the force sensor processor at the robot's configuration: the
  reading checks, the chain with the sensor's pose, what a parameter change restarts.
- ``transition``: the phases of impact transition control (eq. 18) and of contact loss,
  ImpactTransition, lost_contact_reference.
- ``integral``: integral action on the motion and force errors in contact (IntegralAction).
- ``oscillation``: the sustained-oscillation monitor of the force error (OscillationMonitor).
- ``trajectory``: the desired pose moving with a specification's constant twist.
- ``path``: a reference motion through waypoints within speed and acceleration limits
  (corner blends, time scaling), sampled by the task commander.
- ``commander_motion``: the task commander's motion state machine (approach, contact,
  settle, finish, stop) and the planning of its commands (CommanderMotion, MotionPlanner).
- ``kinematics``: inverse kinematics of the operational frame within the joint limits.
- ``nullspace``: the dynamically consistent inverse and null-space projector of a redundant
  arm and the joint-space posture servo with joint-limit avoidance (Khatib 1987).
- ``servo_analysis``: the eq. 9 servo's peak speed on a step and its stability when sampled.
- ``servo_tick``: one COSMOS servo's tick (reference, gains, phase, integrals, oscillation
  response, the law of eq. 17/18/14): ServoTick, ServoSettings, ServoOutput.
- ``task_validation``: whole-specification checks of a task (fields, limits, reachability
  and the eq. 9 servo's peak speed), DecodedTask; continues_task (a streamed reference).
- ``safety``: the safe hold, drive-side torque and torque-rate limits, input monitors.
- ``high_level``: the dynamics node's per-update rules (the task in force and its
  revisions, when an update is due, a streamed reference's age, the singularity watch).

Robot facts (URDF, load-cell joints, contact frame, home pose) are not here: they come from
the robot description (cosmos_description.load_robot).
"""

from .control_laws import (
    active_force_command,
    block_gains,
    BLOCK_ROWS,
    block_torque,
    BlockGains,
    commanded_torque,
    damping_command,
    EndEffectorState,
    free_motion_torque,
    impact_transition_torque,
    Mode,
    motion_command,
    saturate,
    servo_contribution,
    TASK_MODES,
    TaskReference,
    unified_torque,
)
from .gain_design import (
    check_environment_stiffness,
    closed_loop_parameters,
    coupled_force_error,
    design_force_gains,
    design_omega_n,
    effective_mass,
    ENVIRONMENT_STIFFNESS_RANGE,
    force_loop_gains,
    force_step_response,
    ForceDesign,
    k_zf,
    m_zf,
    MAX_FORCE_RISE_TIME_S,
    omega_n_for_rise_time,
    rise_time_10_90,
)
from .gains import (
    commanded_force,
    default_block_gains,
    DEFAULT_FORCE_DESIGN,
    DEFAULT_GAINS,
    fixed_gains,
    FORCE_GAIN_MODES,
    GainRamp,
    GainsInForce,
    INTEGRAL_GAINS,
    resolve_gains,
)
from .integral import IntegralAction
from .kinematics import (
    IK_ORIENTATION_TOLERANCE,
    IK_POSITION_TOLERANCE,
    IKResult,
    inverse_kinematics,
    reach_bound,
)
from .nullspace import (
    DEFAULT_POSTURE_GAINS,
    dynamically_consistent_inverse,
    joint_limit_acceleration,
    joint_position_limits,
    null_space_projector,
    null_space_torque,
    posture_acceleration,
    posture_torque,
    PostureGains,
    projector_of,
)
from .operational_space import (
    b_tilde,
    b_tilde_from_coefficients,
    CoefficientBounds,
    Coefficients,
    DEFAULT_SIGMA_MIN,
    E_xr_quaternion,
    jacobian_for_representation,
    load_model,
    mu_and_p,
    OperationalSpaceModel,
    orientation_error,
    qd_products,
)
from .oscillation import OscillationMonitor
from .safety import hold_torque, HoldController, HoldLatch, SampleMonitor, TorqueGuard
from .sensing import (
    applied_wrench_bound,
    BiasEstimator,
    ForceRateEstimator,
    LOW_PASS_PEAK_GAIN,
    LowPassFilter,
    SensingChain,
    SENSOR_SOURCES,
    wrench_to_base,
)
from .servo_analysis import (
    check_sampled_gains,
    force_loop_radius,
    peak_speed,
    SAMPLED_PAIRS,
    sampled_servo_radius,
)
from .servo_tick import ServoOutput, ServoSettings, ServoTick
from .task_specification import (
    force_frame_from_normal,
    rotation_from_quaternion,
    sigma_from_flags,
    TaskSpecification,
    validate_rotation,
)
from .task_validation import (
    continues_task,
    DecodedTask,
    FIELD_PATHS,
    GAIN_FIELDS,
    OPTIONAL_FIELDS,
    POSITIVE_GAINS,
    TaskLimits,
    validate_task,
)
from .trajectory import moving_reference
from .transition import ImpactTransition, lost_contact_reference

__all__ = [
    'active_force_command', 'applied_wrench_bound', 'b_tilde', 'b_tilde_from_coefficients',
    'BiasEstimator', 'block_gains', 'BLOCK_ROWS', 'block_torque', 'BlockGains',
    'check_sampled_gains', 'closed_loop_parameters', 'CoefficientBounds', 'Coefficients',
    'commanded_force', 'commanded_torque', 'continues_task', 'coupled_force_error',
    'damping_command',
    'DecodedTask', 'default_block_gains', 'DEFAULT_FORCE_DESIGN', 'DEFAULT_GAINS',
    'DEFAULT_SIGMA_MIN', 'design_force_gains', 'design_omega_n', 'E_xr_quaternion',
    'effective_mass', 'EndEffectorState', 'FIELD_PATHS', 'fixed_gains',
    'force_frame_from_normal', 'FORCE_GAIN_MODES', 'force_loop_gains', 'force_loop_radius',
    'force_step_response', 'GainRamp', 'IntegralAction', 'INTEGRAL_GAINS',
    'lost_contact_reference', 'OscillationMonitor',
    'ForceDesign', 'ForceRateEstimator', 'free_motion_torque', 'GAIN_FIELDS', 'GainsInForce',
    'hold_torque', 'HoldController', 'HoldLatch', 'IK_ORIENTATION_TOLERANCE',
    'IK_POSITION_TOLERANCE', 'IKResult', 'impact_transition_torque', 'ImpactTransition',
    'inverse_kinematics', 'jacobian_for_representation', 'k_zf', 'load_model',
    'LOW_PASS_PEAK_GAIN', 'LowPassFilter', 'm_zf', 'Mode', 'motion_command',
    'moving_reference', 'mu_and_p', 'omega_n_for_rise_time', 'OperationalSpaceModel',
    'OPTIONAL_FIELDS', 'orientation_error', 'peak_speed', 'POSITIVE_GAINS', 'qd_products',
    'reach_bound', 'resolve_gains', 'rise_time_10_90', 'rotation_from_quaternion',
    'SAMPLED_PAIRS', 'sampled_servo_radius', 'SampleMonitor', 'saturate', 'SensingChain',
    'SENSOR_SOURCES', 'servo_contribution', 'ServoOutput', 'ServoSettings', 'ServoTick',
    'sigma_from_flags', 'TASK_MODES', 'TaskLimits',
    'TaskReference', 'TaskSpecification', 'TorqueGuard', 'unified_torque', 'validate_rotation',
    'validate_task', 'wrench_to_base',
    'DEFAULT_POSTURE_GAINS', 'dynamically_consistent_inverse', 'joint_limit_acceleration',
    'joint_position_limits', 'null_space_projector', 'null_space_torque', 'posture_acceleration',
    'posture_torque',
    'PostureGains', 'projector_of',
    'check_environment_stiffness', 'ENVIRONMENT_STIFFNESS_RANGE', 'MAX_FORCE_RISE_TIME_S',
]
