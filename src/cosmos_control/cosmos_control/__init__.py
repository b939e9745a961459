"""
COSMOS control library: Khatib & Burdick's unified motion and force control.

Pure numpy + Pinocchio (no ROS). Modules follow the paper:

- ``task_specification``: Sigma, Omega, Omega_tilde (eq. 1-4).
- ``operational_space``: J0, Lambda0, B_tilde, C_tilde, g, mu, p (eq. 5-14).
- ``control_laws``: F_m* (eq. 9), F_a*, F_s*, the torques of eq. 14, 17, 18 and the split
  into the COSMOS position and orientation servos.
- ``gain_design``: m_zf, k_zf and the force-loop gains (eq. 19-21), designed per task.
- ``gains``: the default gains, and the gains in force for one update (resolve_gains).
- ``sensing``: force-sensor filtering, force rate, tare and wrench frame changes.
- ``transition``: the phases of impact transition control (eq. 18), ImpactTransition.
- ``trajectory``: the desired pose moving with a specification's constant twist.
- ``task_validation``: whole-specification checks of a task (fields, limits, reachability
  and the eq. 9 servo's peak speed), DecodedTask.
- ``safety``: the safe hold, drive-side torque and torque-rate limits, input monitors.
"""

from .control_laws import (
    active_force_command,
    block_gains,
    block_torque,
    commanded_torque,
    damping_command,
    free_motion_torque,
    impact_transition_torque,
    Mode,
    motion_command,
    saturate,
    servo_contribution,
    unified_torque,
)
from .gain_design import (
    closed_loop_parameters,
    design_force_gains,
    design_omega_n,
    effective_mass,
    force_loop_gains,
    force_step_response,
    ForceDesign,
    k_zf,
    m_zf,
    omega_n_for_rise_time,
    rise_time_10_90,
)
from .gains import (
    commanded_force,
    DEFAULT_FORCE_DESIGN,
    DEFAULT_GAINS,
    fixed_gains,
    FORCE_GAIN_MODES,
    GainsInForce,
    resolve_gains,
)
from .operational_space import (
    b_tilde,
    b_tilde_from_coefficients,
    Coefficients,
    CONTACT_FRAME,
    DEFAULT_SIGMA_MIN,
    E_xr_quaternion,
    jacobian_for_representation,
    load_model,
    load_puma_model,
    mu_and_p,
    OperationalSpaceModel,
    orientation_error,
    PUMA_LOAD_CELL_JOINTS,
    qd_products,
)
from .safety import (hold_torque, HoldController, HoldLatch, PUMA_PEAK_TORQUE,
                     SampleMonitor, stamp_problem, TorqueGuard)
from .sensing import BiasEstimator, ForceRateEstimator, LowPassFilter, wrench_to_base
from .task_specification import (
    force_frame_from_normal,
    rotation_from_quaternion,
    sigma_from_flags,
    TaskSpecification,
    validate_rotation,
)
from .task_validation import (
    check_sampled_gains,
    DecodedTask,
    GAIN_FIELDS,
    IKResult,
    inverse_kinematics,
    MODES,
    OPTIONAL_FIELDS,
    peak_speed,
    POSITIVE_GAINS,
    sampled_servo_radius,
    TaskLimits,
    validate_task,
)
from .trajectory import moving_reference
from .transition import ImpactTransition

__all__ = [
    'active_force_command', 'b_tilde', 'b_tilde_from_coefficients', 'BiasEstimator',
    'block_gains', 'block_torque', 'closed_loop_parameters', 'ImpactTransition',
    'Coefficients', 'commanded_torque', 'CONTACT_FRAME', 'damping_command', 'DecodedTask',
    'commanded_force', 'DEFAULT_FORCE_DESIGN', 'DEFAULT_GAINS', 'DEFAULT_SIGMA_MIN',
    'design_force_gains', 'design_omega_n', 'fixed_gains', 'FORCE_GAIN_MODES', 'ForceDesign',
    'GainsInForce', 'OPTIONAL_FIELDS', 'resolve_gains',
    'E_xr_quaternion', 'effective_mass', 'force_frame_from_normal', 'force_loop_gains',
    'force_step_response', 'ForceRateEstimator', 'free_motion_torque', 'GAIN_FIELDS',
    'IKResult', 'impact_transition_torque', 'inverse_kinematics',
    'jacobian_for_representation', 'k_zf', 'load_model', 'load_puma_model', 'LowPassFilter',
    'm_zf', 'Mode', 'MODES', 'motion_command', 'moving_reference', 'mu_and_p',
    'omega_n_for_rise_time',
    'OperationalSpaceModel', 'orientation_error', 'peak_speed', 'POSITIVE_GAINS',
    'PUMA_LOAD_CELL_JOINTS', 'qd_products', 'rise_time_10_90',
    'rotation_from_quaternion', 'saturate', 'servo_contribution', 'sigma_from_flags',
    'TaskLimits',
    'TaskSpecification', 'unified_torque', 'HoldController', 'hold_torque', 'HoldLatch',
    'PUMA_PEAK_TORQUE',
    'SampleMonitor', 'sampled_servo_radius', 'check_sampled_gains', 'stamp_problem',
    'TorqueGuard', 'validate_rotation', 'validate_task',
    'wrench_to_base',
]
