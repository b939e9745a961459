"""
The servo gains of eq. 9, 16, 18 and 22 and the force-loop design of eq. 19-21.

Every gain is written here once, in the table ``GAINS`` (name, default, unit, description,
block; ``GainField``): the defaults (``DEFAULT_GAINS``; ``DEFAULT_FORCE_DESIGN`` for the
design), the dynamics node's parameters, the fields of Gains.msg and DynamicCoefficients.msg
(cosmos_nodes.conversions; a test checks the .msg files), ``GainsInForce`` and the task
command line's --gains come from it; and ``resolve_gains`` is its rule for the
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

from dataclasses import dataclass, field, make_dataclass
from typing import Mapping, Optional

import numpy as np

from .control_laws import BlockGains, Mode
from .gain_design import design_force_gains, ForceDesign
from .servo_analysis import force_loop_radius


@dataclass(frozen=True)
class GainField:
    """
    One servo gain of the table ``GAINS``: where its name is written, the one place.

    ``name`` is the dynamics node's parameter, the field of DynamicCoefficients.msg and,
    when ``in_task``, of Gains.msg (a task's own gains; test_gain_table checks the .msg
    files against this table). ``role`` is its field of ``control_laws.BlockGains`` in its
    ``block``'s servo; the force and moment gains K_f, K_vf (roles 'K_f', 'K_vf') are 3 x 3
    matrices in R0, the others scalars.
    """

    name: str
    default: float
    unit: str               # '' for a dimensionless gain
    description: str        # what it is, with its equation
    block: str              # 'translation' or 'rotation'
    role: str               # its BlockGains field
    positive: bool = False  # must be > 0 (stiffness and damping of eq. 9); else >= 0
    in_task: bool = True    # a task may set it (Gains.msg)

    @property
    def matrix(self) -> bool:
        """Tell whether the gain is a 3 x 3 matrix in R0 (K_f, K_vf of eq. 22)."""
        return self.role in ('K_f', 'K_vf')

    @property
    def in_force(self) -> str:
        """Return its field of ``GainsInForce``: K_f for the parameter k_f of a matrix."""
        return 'K' + self.name[1:] if self.matrix else self.name

    @property
    def text(self) -> str:
        """Return the one-line description: what it is, its block and its unit."""
        return f'{self.description}, {self.block}, {self.unit or "dimensionless"}.'


#: The servo gains, with the defaults of the paper's 200 Hz set-up: eq. 9 critically damped
#: at 20 rad/s; the fixed force gains (used with force_gains 'fixed') are the design of
#: eq. 19-21 at the home pose over the table, rounded (k_f 3, k_vf = 1 / T at 200 Hz).
#: The integral gains (not in the paper; cosmos_control.integral), all in 1/s and in contact
#: only: ki_position / ki_orientation on the motion error along Omega (eq. 9 becomes a PID,
#: F_m* -= k_p ki int e dt), k_if / k_im on the force / moment error along Omega_tilde (eq.
#: 22 becomes a PI, F_a* += (I + K_f) k_if int (F_d - F_s) dt). Written as rates, they place
#: the poles the integral adds independently of the configuration and the designed K_f:
#: eq. 9's loop becomes s^3 + k_v s^2 + k_p s + k_p ki, eq. 21's s^3 + k_vf s^2 + omega_n^2
#: s + omega_n^2 k_if; continuous-time stability asks ki < k_v and k_if < k_vf (Routh).
#: Defaults: ki_position 10 puts eq. 9's poles (k_p 400, k_v 40) at -31.3 and -4.3 +- 10.4j
#: rad/s (ki 4 would decay faster, 6.2 1/s, but follows the friction's change along a slide
#: less well: 1.9 mm RMS in-plane error at 200 Hz against 0.5 mm, docs/beyond_paper.md);
#: k_if 10 adds a real pole near -11 rad/s to the designed force loop (omega_n 142 rad/s,
#: zeta 0.7 at 200 Hz: pair at -94 +- 96j). Gains.msg order: the task's gains in this order.
GAINS = (
    GainField('kp_position', 400.0, '1/s^2', 'k_p of eq. 9', 'translation', 'k_p', True),
    GainField('kv_position', 40.0, '1/s', 'k_v of eq. 9', 'translation', 'k_v', True),
    GainField('kp_orientation', 400.0, '1/s^2', 'k_p of eq. 9', 'rotation', 'k_p', True),
    GainField('kv_orientation', 40.0, '1/s', 'k_v of eq. 9', 'rotation', 'k_v', True),
    GainField('k_f', 3.0, '', 'Force error gain K_f of eq. 22 (as a parameter: used with '
              'force_gains fixed)', 'translation', 'K_f'),
    GainField('k_vf', 200.0, '1/s', 'Velocity damping K_vf along the force directions '
              '(eq. 16, 18, 22; as a parameter: used with force_gains fixed)', 'translation',
              'K_vf'),
    GainField('k_m', 1.0, '', 'Moment error gain (K_f of eq. 22 for moments)', 'rotation',
              'K_f'),
    GainField('k_vm', 40.0, '1/s', 'Angular velocity damping along the moment directions '
              '(K_vf of eq. 16, 18, 22 for rotations)', 'rotation', 'K_vf'),
    GainField('k_fdot', 0.0, 's', 'Force-rate feedback gain (after eq. 18)', 'translation',
              'K_fdot', in_task=False),
    GainField('k_mdot', 0.0, 's', 'Moment-rate feedback gain', 'rotation', 'K_fdot',
              in_task=False),
    GainField('ki_position', 10.0, '1/s', 'Integral rate of the motion error along Omega in '
              'contact (eq. 9 as a PID; not in the paper; below kv_position)', 'translation',
              'k_i'),
    GainField('ki_orientation', 0.0, '1/s', 'Integral rate of the orientation error along '
              'Omega in contact (below kv_orientation; 0: none)', 'rotation', 'k_i'),
    GainField('k_if', 10.0, '1/s', 'Integral rate of the force error along Omega_tilde in '
              'contact (eq. 22 as a PI; not in the paper; below the force damping k_vf)',
              'translation', 'K_if'),
    GainField('k_im', 0.0, '1/s', 'Integral rate of the moment error along Omega_tilde in '
              'contact (below k_vm; 0: none)', 'rotation', 'K_if'),
)
#: The gains' defaults by name (the dynamics node's parameters).
DEFAULT_GAINS = {g.name: g.default for g in GAINS}
#: The integral rates (``GAINS``: not in the paper, cosmos_control.integral).
INTEGRAL_GAINS = tuple(g.name for g in GAINS if g.role in ('k_i', 'K_if'))
#: The stiffness and damping of eq. 9: must be > 0 (the others >= 0).
POSITIVE_GAINS = tuple(g.name for g in GAINS if g.positive)
#: Gains.msg, in message order: the gains a task may set.
TASK_GAINS = tuple(g.name for g in GAINS if g.in_task)
#: DynamicCoefficients' scalar gain fields, and its 3 x 3 ones -> their GainsInForce name.
SCALAR_GAINS = tuple(g.name for g in GAINS if not g.matrix)
MATRIX_GAINS = {g.name: g.in_force for g in GAINS if g.matrix}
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

#: block -> its GainsInForce fields in BlockGains order (k_p, k_v, K_f, K_vf, K_fdot, k_i,
#: K_if).
_BLOCK_NAMES = {
    block: tuple(next(g.in_force for g in GAINS if g.block == block and g.role == role)
                 for role in BlockGains._fields)
    for block in ('translation', 'rotation')
}


def _block(self, block: str) -> BlockGains:
    """
    Return one servo's gains: BlockGains(k_p, k_v, K_f, K_vf, K_fdot, k_i, K_if).

    'translation': kp_position, kv_position, K_f, K_vf, k_fdot, ki_position, k_if;
    'rotation': kp_orientation, kv_orientation, K_m, K_vm, k_mdot, ki_orientation, k_im.
    """
    names = _BLOCK_NAMES.get(block) if isinstance(block, str) else None
    if names is None:
        raise ValueError(f'block: expected one of {sorted(_BLOCK_NAMES)}, got {block!r}')
    return BlockGains(*(getattr(self, name) for name in names))


_GAINS_IN_FORCE_DOC = """
The gains one update gives the servos (module docstring), made from the table ``GAINS``.

A frozen dataclass with one field per gain, in the table's order (``GainField.in_force``:
kp_position ... k_im, floats; K_f, K_vf, K_m, K_vm (3, 3) in R0; an integral rate
defaults to 0, no integral action), then ``design``: how K_f, K_vf were designed (a
ForceDesign; None: fixed). ``block(block)`` gives one servo's BlockGains.
"""
GainsInForce = make_dataclass(
    'GainsInForce',
    [(g.in_force, np.ndarray if g.matrix else float)
     + ((field(default=0.0),) if g.name in INTEGRAL_GAINS else ()) for g in GAINS]
    + [('design', Optional[ForceDesign], field(default=None))],
    frozen=True, namespace={'block': _block, '__doc__': _GAINS_IN_FORCE_DOC})
GainsInForce.__module__ = __name__      # (make_dataclass's module argument: Python 3.12)


def fixed_gains(gains: Mapping[str, float], design: Optional[ForceDesign] = None
                ) -> GainsInForce:
    """
    Gains in force from the scalar gains (``DEFAULT_GAINS`` names); see module doc.

    An integral gain (``INTEGRAL_GAINS``) missing from ``gains`` is 0: no integral action.
    """
    eye = np.eye(3)
    fields = {g.in_force: (eye * float(gains[g.name]) if g.matrix else
                           float(gains.get(g.name, 0.0) if g.name in INTEGRAL_GAINS
                                 else gains[g.name])) for g in GAINS}
    if design is not None:
        fields.update(K_f=design.K_f, K_vf=design.K_vf)
    return GainsInForce(**fields, design=design)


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
    k_if = float(parameters.get('k_if', 0.0))
    if k_if > 0.0:
        check_force_integral(design, k_if, servo_period_s)
    return fixed_gains(parameters, design)


def check_force_integral(design: ForceDesign, k_if: float, servo_period_s: float) -> None:
    """
    Refuse an integral rate k_if (1/s) the designed force loops cannot hold when sampled.

    Along each designed axis, the loop of eq. 21 with the integral
    (``servo_analysis.force_loop_radius`` with that axis's omega_n and k_vf) at the servo
    period; ValueError names k_if, its value and the axis's radius.
    """
    for axis in np.flatnonzero(design.omega_n > 0.0):
        radius = force_loop_radius(design.omega_n[axis], design.k_vf[axis], k_if,
                                   servo_period_s)
        if radius >= 1.0:
            raise ValueError(
                f'k_if = {k_if:g}: the designed force loop along axis {"xyz"[axis]}_f '
                f'(omega_n {design.omega_n[axis]:.4g} rad/s, k_vf {design.k_vf[axis]:.4g} '
                f'1/s) with this integral rate is unstable sampled every {servo_period_s:g} '
                f's (spectral radius {radius:.3g}, limit < 1)')


#: GainsInForce fields a ramp moves (all but the design), in order.
_RAMPED = tuple(g.in_force for g in GAINS)


class GainRamp:
    """
    Gain changes without a bump (not in the paper; ros2_controllers #1169, #1178).

    The servo passes the gains each update gives (``GainsInForce``) through ``update`` once
    a tick. The gains it returns are continuous: a change of the target (a new
    specification's gains, a changed parameter) is taken up linearly, every entry at a rate
    that completes that change in ``ramp_s`` seconds; a change during a ramp adds to what is
    left and never slows it. The gains in force are then always between the old and the
    new ones, where both give a stable sampled loop (eq. 9 is second order: its stability
    region in (k_p, k_v) is convex).

    Designed force gains (K_f, K_vf from eq. 19-21, ``GainsInForce.design``) are not
    ramped: the design answers the force step its specification asks for within the
    acceleration limit, and a ramp would apply, during that step, the gains designed for
    another one (measured: the 1 kHz step from 5 to 15 N right after the touch bounced off
    the table with the touch's gains ramped out over 0.1 s, docs/design.md). They take
    effect at once, as the oscillation monitor's lowered ones do.
    ``ramp_s`` = 0 takes every change at once (the paper's servos).
    """

    def __init__(self, ramp_s: float) -> None:
        """ramp_s: s, finite and >= 0."""
        self.ramp_s = ramp_s
        self.reset()

    @property
    def ramp_s(self) -> float:
        return self._ramp_s

    @ramp_s.setter
    def ramp_s(self, value: float) -> None:
        value = float(value)
        if not (np.isfinite(value) and value >= 0.0):
            raise ValueError(f'ramp_s = {value!r}: must be a finite number >= 0 s')
        self._ramp_s = value

    def reset(self) -> None:
        """Forget the gains: the next target is taken at once (a servo starting)."""
        self._target = None       # the last target, flattened
        self._offset = None       # gains in force - target
        self._rate = None         # per entry, 1/s of each entry's unit
        self._last = None         # the last target object (gains arrive once an update)
        self._designed = False    # the last target's force gains were designed

    @property
    def ramping(self) -> bool:
        """Tell whether the gains in force are not yet the target (a ramp is running)."""
        return self._offset is not None and bool(self._offset.any())

    @staticmethod
    def _force_entries(gains: GainsInForce) -> slice:
        """Return the entries of K_f and K_vf in the flattened gains."""
        start = 4                                   # after the four scalar motion gains
        return slice(start, start + gains.K_f.size + gains.K_vf.size)

    @staticmethod
    def _flatten(gains: GainsInForce) -> np.ndarray:
        return np.concatenate([np.ravel(getattr(gains, name)) for name in _RAMPED])

    @staticmethod
    def _unflatten(values: np.ndarray, like: GainsInForce) -> GainsInForce:
        fields, i = {}, 0
        for name in _RAMPED:
            template = getattr(like, name)
            if isinstance(template, np.ndarray):
                fields[name] = values[i:i + template.size].reshape(template.shape)
                i += template.size
            else:
                fields[name] = float(values[i])
                i += 1
        return GainsInForce(**fields, design=like.design)

    def update(self, target: GainsInForce, dt: float,
               designed: Optional[bool] = None) -> GainsInForce:
        """
        Return the gains in force this tick (dt s after the last) for ``target``.

        ``designed``: whether target's K_f, K_vf come from the design of eq. 19-21 (None:
        ``target.design`` says; a servo that has them from a message passes its flag).
        """
        designed = target.design is not None if designed is None else bool(designed)
        if target is self._last and not self.ramping:
            return target       # the same update's gains as last tick: nothing to do
        self._last = target
        flat = self._flatten(target)
        if self._target is None or self._ramp_s == 0.0:
            self._target, self._offset, self._rate = flat, np.zeros_like(flat), np.zeros_like(flat)
            self._designed = designed
            return target
        changed = flat != self._target
        if changed.any():
            self._offset = self._offset + (self._target - flat)
            if designed or self._designed:
                self._offset[self._force_entries(target)] = 0.0     # at once (docstring)
            self._rate = np.maximum(self._rate, np.abs(self._offset) / self._ramp_s)
            self._target = flat
        self._designed = designed
        if not self._offset.any():
            return target
        size = np.maximum(np.abs(self._offset) - self._rate * dt, 0.0)
        self._offset = np.copysign(size, self._offset)
        self._rate[size == 0.0] = 0.0
        return self._unflatten(flat + self._offset, target)
