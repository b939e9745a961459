"""
The servo gains of eq. 9, 16, 18 and 22 and the force-loop design of eq. 19-21.

The defaults are written here once (``DEFAULT_GAINS``, ``DEFAULT_FORCE_DESIGN``); the
dynamics node declares its parameters from them, and ``resolve_gains`` is its rule for the
gains in force at one update:

1. A task that brings its own gains (``DecodedTask.gains``, TaskSpec use_gains) has them,
   fixed, the force gains as K_f = k_f I and K_vf = k_vf I (Omega_tilde projects them).
2. Otherwise the node's parameters, with K_f and K_vf designed from eq. 19-21 along the
   task's force axes at the current configuration (``gain_design.design_force_gains``)
   when the node's ``force_gains`` is 'designed' or the task sets a design field
   (environment stiffness, rise time); with 'fixed', the parameters k_f, k_vf. The
   acceleration limit of the design is judged on the step from the force the task before
   commanded to this one's.
3. Free motion has no force direction: nothing is designed.

A servo takes its block's share, ``GainsInForce.block(block)``: a
``control_laws.BlockGains`` (k_p, k_v, K_f, K_vf, K_fdot) for ``servo_contribution``;
``default_block_gains`` is the same from ``DEFAULT_GAINS``.

The moment gains (rotation block) are always fixed: the finger sensor measures forces only,
and the paper's design (section 6) is for the force along z_f.

Units: kp 1/s^2, kv 1/s (the decoupled unit mass of eq. 9), k_f and k_m dimensionless,
k_vf and k_vm 1/s, k_fdot and k_mdot s, stiffnesses N/m, times s. Matrices in R0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np

from .control_laws import BlockGains, Mode
from .gain_design import design_force_gains, ForceDesign

#: The servo gains, with the defaults of the paper's 200 Hz set-up: eq. 9 critically damped
#: at 20 rad/s; the fixed force gains (used with force_gains 'fixed') are the design of
#: eq. 19-21 at the home pose over the table, rounded (k_f 3, k_vf = 1 / T at 200 Hz).
DEFAULT_GAINS = {
    'kp_position': 400.0, 'kv_position': 40.0,
    'kp_orientation': 400.0, 'kv_orientation': 40.0,
    'k_f': 3.0, 'k_vf': 200.0,
    'k_m': 1.0, 'k_vm': 40.0,
    'k_fdot': 0.0, 'k_mdot': 0.0,
}
#: The force-loop design (section 6): the finger load cells' stiffness k_s (the paper gives
#: none; 0.2 mm at 10 N), the environment's k_e (the simulated table), the wanted 10-90 %
#: rise time (margin under the paper's 18 ms), damping ratio (4.6 % overshoot in the model),
#: and the acceleration a force step may ask for (6 kg at 20 m/s^2 is about 60 N m on the
#: PUMA's joints 2 and 3).
DEFAULT_FORCE_DESIGN = {
    'finger_stiffness': 5.0e4,
    'environment_stiffness': 1.0e5,
    'force_rise_time_s': 0.015,
    'force_damping_ratio': 0.7,
    'force_accel_limit_mps2': 20.0,
}
FORCE_GAIN_MODES = ('designed', 'fixed')

_BLOCK_NAMES = {
    'translation': ('kp_position', 'kv_position', 'K_f', 'K_vf', 'k_fdot'),
    'rotation': ('kp_orientation', 'kv_orientation', 'K_m', 'K_vm', 'k_mdot'),
}


@dataclass(frozen=True)
class GainsInForce:
    """The gains one update gives the servos (module docstring); matrices (3, 3) in R0."""

    kp_position: float
    kv_position: float
    kp_orientation: float
    kv_orientation: float
    K_f: np.ndarray
    K_vf: np.ndarray
    K_m: np.ndarray
    K_vm: np.ndarray
    k_fdot: float
    k_mdot: float
    design: Optional[ForceDesign] = None     # how K_f, K_vf were designed (None: fixed)

    def block(self, block: str) -> BlockGains:
        """
        Return one servo's gains: BlockGains(k_p, k_v, K_f, K_vf, K_fdot) of its block.

        'translation': kp_position, kv_position, K_f, K_vf, k_fdot; 'rotation':
        kp_orientation, kv_orientation, K_m, K_vm, k_mdot.
        """
        names = _BLOCK_NAMES.get(block) if isinstance(block, str) else None
        if names is None:
            raise ValueError(f'block: expected one of {sorted(_BLOCK_NAMES)}, got {block!r}')
        return BlockGains(*(getattr(self, name) for name in names))


def fixed_gains(gains: Mapping[str, float], design: Optional[ForceDesign] = None
                ) -> GainsInForce:
    """Gains in force from the ten scalar gains (``DEFAULT_GAINS`` names); see module doc."""
    eye = np.eye(3)
    K_f = eye * float(gains['k_f']) if design is None else design.K_f
    K_vf = eye * float(gains['k_vf']) if design is None else design.K_vf
    return GainsInForce(float(gains['kp_position']), float(gains['kv_position']),
                        float(gains['kp_orientation']), float(gains['kv_orientation']),
                        K_f, K_vf, eye * float(gains['k_m']), eye * float(gains['k_vm']),
                        float(gains['k_fdot']), float(gains['k_mdot']), design)


def default_block_gains(block: str) -> BlockGains:
    """Return the gains of ``block`` ('translation', 'rotation') from ``DEFAULT_GAINS``."""
    return fixed_gains(DEFAULT_GAINS).block(block)


def commanded_force(task) -> np.ndarray:
    """Return the force (3,) N, R0, a task commands along its force directions (0: free)."""
    if task is None or Mode.parse(task.mode) is Mode.FREE_MOTION:
        return np.zeros(3)
    return task.spec.Omega_tilde[:3, :3] @ task.wrench_d[:3]


def resolve_gains(parameters: Mapping, task, Lambda0_inv: np.ndarray, servo_period_s: float,
                  max_mass: float = 1e3, force_before: Optional[np.ndarray] = None
                  ) -> GainsInForce:
    """
    Return the gains in force for ``task`` at the configuration of ``Lambda0_inv``.

    :param parameters: the dynamics node's parameters: every ``DEFAULT_GAINS`` and
        ``DEFAULT_FORCE_DESIGN`` name and 'force_gains' ('designed' or 'fixed').
    :param task: a ``task_validation.DecodedTask``.
    :param Lambda0_inv: (6, 6) J0 M^-1 J0^T at the operational point (R0).
    :param servo_period_s: T, s. ``max_mass``: kg, the singularity clamp's mass bound.
    :param force_before: (3,) N, R0: the force the task before commanded
        (``commanded_force``); the step to this task's force is what the acceleration
        limit is judged on (a steady force, e.g. sliding on, asks for no step).
    :raises ValueError: from the design (a rise time the servo rate cannot give).
    """
    if task.gains is not None:
        return fixed_gains({**parameters, **task.gains})
    spec = task.spec
    force_axes = [i for i in range(3) if not spec.sigma_f[i]]
    asked = task.environment_stiffness > 0.0 or task.force_rise_time_s > 0.0
    if (Mode.parse(task.mode) is Mode.FREE_MOTION or not force_axes
            or (parameters['force_gains'] == 'fixed' and not asked)):
        return fixed_gains(parameters)
    k_e = task.environment_stiffness or parameters['environment_stiffness']
    rise = task.force_rise_time_s or parameters['force_rise_time_s']
    before = np.zeros(3) if force_before is None else np.asarray(force_before, dtype=float)
    step = float(np.linalg.norm(commanded_force(task) - before))
    design = design_force_gains(
        Lambda0_inv, spec.R_f, spec.sigma_f, parameters['finger_stiffness'], k_e, rise,
        parameters['force_damping_ratio'], servo_period_s, force_step_n=step,
        accel_limit_mps2=parameters['force_accel_limit_mps2'], max_mass=max_mass)
    return fixed_gains(parameters, design)
