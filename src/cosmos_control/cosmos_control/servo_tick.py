"""
One COSMOS low-level processor's tick, pure (section 5, Fig. 3): ``ServoTick``.

The position servo (block 'translation') and the orientation servo ('rotation') each
compute, every servo tick, their rows of the unified command (eq. 17; eq. 18 in the impact
transition, eq. 14 in the motion-only phases)

    Gamma = J0^T [Lambda0 (Omega F_m* + Omega_tilde F_s*) + Omega_tilde F_a*] + b_tilde + g

(``control_laws.servo_contribution``; exactly one of the two adds b_tilde + g, b_tilde from
B_tilde, C_tilde and the current qd, eq. 11). What a tick does, in order:

1. the reference: x_d(t) = x_d + xdot_d t, from the tick the specification took effect or
   its reference time (``trajectory.moving_reference``), for its duration when it has one;
2. the gains: the update's ``GainsInForce`` with the force gains lowered by the
   oscillation response (``force_scale``), through the ramp (``gains.GainRamp``; designed
   force gains at once), this block's share (``GainsInForce.block``);
3. the phase (``transition.ImpactTransition``: approach, impact transition, contact,
   contact lost) from the sensed wrench; while contact is lost the reference moves towards
   the lost surface from where contact was lost (``transition.lost_contact_reference``);
4. in contact the integrals (``integral.IntegralAction``) and the oscillation monitor
   (``oscillation.OscillationMonitor``), whose response (``oscillation.response``) lowers
   K_f (K_m) by ``oscillation_gain_factor`` or asks for the safe hold; both start again
   when contact is left;
5. the law, eq. 17 / 18 / 14 (``control_laws.servo_contribution``), plus b_tilde + g.

A new specification (``take_task``) starts the phase (approach, or contact for a task in
MODE_CONTACT), the integrals, the monitor and the force-gain scale afresh; one that
continues the task in force (the same phase_revision: ``task_validation.continues_task``,
decided by the dynamics node) changes the reference only.

Not in the paper: steps 2's ramp and scale, 3's contact loss and 4 (docs/beyond_paper.md).
Pure Python with numpy and Pinocchio (the contact pose); no ROS: the servo node decodes and
checks the inputs, calls ``step`` once a tick, and publishes what it returns.

Frames and units: R0 throughout; m, rad, s, N, N m; torques N m.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple, Optional, Tuple

import numpy as np

from . import control_laws as laws
from .control_laws import BlockGains, EndEffectorState, Mode, TaskReference
from .gains import GainRamp, GainsInForce
from .integral import IntegralAction
from .operational_space import b_tilde_from_coefficients, OperationalSpaceModel
from .oscillation import ACTIONS as OSCILLATION_ACTIONS, OscillationMonitor, response
from .trajectory import moving_reference
from .transition import ImpactTransition, lost_contact_reference

#: ServoSettings fields that must be finite and >= 0, and those > 0, with their units.
_NON_NEGATIVE = {'transition_duration_s': 's', 'transition_end_speed_mps': 'm/s',
                 'contact_loss_time_s': 's', 'contact_loss_speed_mps': 'm/s',
                 'contact_loss_travel_m': 'm', 'integral_delay_s': 's', 'gain_ramp_s': 's'}
_POSITIVE = {'contact_threshold_n': 'N', 'integral_limit_motion': 'm or rad',
             'integral_limit_force': 'N or N m', 'oscillation_window_s': 's',
             'oscillation_band_n': 'N'}


@dataclass(frozen=True)
class ServoSettings:
    """
    A servo's settings (the servo node's parameters of the same names; module docstring).

    - ``transition_duration_s`` (s), ``contact_threshold_n`` (N), ``impact_transition_control``,
      ``transition_end_speed_mps`` (m/s), ``contact_loss_time_s`` (s): the phases
      (``transition.ImpactTransition``: duration, threshold, enabled, end_speed, loss_time).
    - ``contact_loss_speed_mps`` (m/s), ``contact_loss_travel_m`` (m): the reference while
      contact is lost (``transition.lost_contact_reference``).
    - ``integral_limit_motion`` (m, or rad for the rotation block), ``integral_limit_force``
      (N, or N m), ``integral_delay_s`` (s): ``integral.IntegralAction``.
    - ``gain_ramp_s`` (s): ``gains.GainRamp``.
    - ``oscillation_action`` ('lower_gains', 'hold', 'off'), ``oscillation_window_s`` (s),
      ``oscillation_cycles``, ``oscillation_band_n`` (N), ``oscillation_gain_factor`` (in
      (0, 1)): ``oscillation.OscillationMonitor`` and its response.
    - ``add_dynamics_compensation``: add b_tilde + g (eq. 11, 14) to this contribution.

    ValueError names a field out of its range, its value and the limit.
    """

    transition_duration_s: float
    contact_threshold_n: float
    impact_transition_control: bool
    transition_end_speed_mps: float
    contact_loss_time_s: float
    contact_loss_speed_mps: float
    contact_loss_travel_m: float
    integral_limit_motion: float
    integral_limit_force: float
    integral_delay_s: float
    gain_ramp_s: float
    oscillation_action: str
    oscillation_window_s: float
    oscillation_cycles: int
    oscillation_band_n: float
    oscillation_gain_factor: float
    add_dynamics_compensation: bool

    def __post_init__(self) -> None:
        for fields, limit in ((_NON_NEGATIVE, '>= 0'), (_POSITIVE, '> 0')):
            for name, unit in fields.items():
                value = getattr(self, name)
                if not (np.isfinite(value) and (value >= 0.0 if limit == '>= 0'
                                                else value > 0.0)):
                    raise ValueError(f'{name} = {value!r}: must be a finite number {limit} '
                                     f'{unit}')
        if self.oscillation_action not in OSCILLATION_ACTIONS:
            raise ValueError(f'oscillation_action = {self.oscillation_action!r}: must be one '
                             f'of {list(OSCILLATION_ACTIONS)}')
        if int(self.oscillation_cycles) != self.oscillation_cycles or self.oscillation_cycles < 1:
            raise ValueError(f'oscillation_cycles = {self.oscillation_cycles!r}: must be an '
                             'integer >= 1')
        if not 0.0 < self.oscillation_gain_factor < 1.0:
            raise ValueError(f'oscillation_gain_factor = {self.oscillation_gain_factor!r}: '
                             'must be in (0, 1)')


class ServoOutput(NamedTuple):
    """
    What one tick gives the servo node.

    - ``torque`` (n,): the contribution, N m (not yet saturated at the peak torques).
    - ``phase``: the Mode applied this tick (free_motion, approach, impact_transition,
      contact, contact_lost).
    - ``gains``: this block's gains in force this tick (BlockGains; e.g. K_fdot != 0 asks
      for the force rate).
    - ``hold``: why the safe hold is to be requested (a sustained oscillation), or None.
    - ``warning``: what to report when the force gains were lowered this tick, or None.
    """

    torque: np.ndarray
    phase: Mode
    gains: BlockGains
    hold: Optional[str] = None
    warning: Optional[str] = None


class ServoTick:
    """
    The per-tick state and rule of one servo block (module docstring).

    :param block: 'translation' (the position servo) or 'rotation' (the orientation servo).
    :param kinematics: the controller's model at the contact frame (its ``contact_pose``).
    :param settings: a ``ServoSettings``; ``configure`` changes them later.

    ``take_task`` gives it the specification in force, ``step`` computes a tick.
    """

    def __init__(self, block: str, kinematics: OperationalSpaceModel,
                 settings: ServoSettings) -> None:
        if block not in laws.BLOCK_ROWS:
            raise ValueError(f'block: expected one of {sorted(laws.BLOCK_ROWS)}, got {block!r}')
        self.block = block
        self.rows = laws.BLOCK_ROWS[block]
        self.kinematics = kinematics
        s = settings
        self.transition = ImpactTransition(s.transition_duration_s, s.contact_threshold_n,
                                           s.impact_transition_control,
                                           s.transition_end_speed_mps, s.contact_loss_time_s)
        self.integral = IntegralAction(s.integral_limit_motion, s.integral_limit_force,
                                       s.integral_delay_s)
        self.ramp = GainRamp(s.gain_ramp_s)
        self.oscillation = OscillationMonitor(s.oscillation_window_s, s.oscillation_cycles,
                                              s.oscillation_band_n)
        self.settings = settings
        self.task = None              # the specification in force (take_task)
        self.task_start_ns = 0        # ns: x_d(t) counts from here
        self.force_scale = 1.0        # K_f (K_m) lowered by the oscillation response
        self.lowerings = 0            # how often, since the specification began
        self.phase: Optional[Mode] = None     # the phase of the last tick
        self.p_lost: Optional[np.ndarray] = None  # m, R0: where contact was lost
        self._scaled = None           # (gains, scale, the scaled gains) of the last update
        self._block_of = (None, None)     # (GainsInForce, its BlockGains) of the last tick
        self._rows_of = (None, None, None)    # (coefficients, Omega, Omega_tilde rows)

    def configure(self, settings: ServoSettings) -> None:
        """Take new settings; the state (phase, integrals, swings, ramp) goes on."""
        s = self.settings = settings
        self.transition.duration = s.transition_duration_s
        self.transition.threshold = s.contact_threshold_n
        self.transition.enabled = s.impact_transition_control
        self.transition.end_speed = s.transition_end_speed_mps
        self.transition.loss_time = s.contact_loss_time_s
        self.integral.motion_limit = s.integral_limit_motion
        self.integral.force_limit = s.integral_limit_force
        self.integral.delay = s.integral_delay_s
        self.ramp.ramp_s = s.gain_ramp_s
        self.oscillation.window = s.oscillation_window_s
        self.oscillation.cycles = s.oscillation_cycles
        self.oscillation.band = s.oscillation_band_n

    def needs_task(self, revision: int) -> bool:
        """Tell whether the coefficients' task_revision is not the specification in force."""
        return self.task is None or revision != self.task.revision

    def take_task(self, task, stamp_ns: int) -> None:
        """
        Take the specification carried by coefficients stamped ``stamp_ns`` (ns).

        ``task``: revision, phase_revision, mode (a TaskSpec Mode), position_d (3,) m,
        rotation_d (3, 3), twist_d (6,), twist_duration_s (s), accel_d (6,), wrench_d (6,)
        N and N m (R0), reference_ns (ns, 0: not streamed). Another phase_revision starts
        the phase afresh (module docstring); x_d(t) counts from reference_ns, else from
        stamp_ns.
        """
        if self.task is None or task.phase_revision != self.task.phase_revision:
            self.transition.reset(Mode.CONTACT if task.mode is Mode.CONTACT
                                  else Mode.APPROACH)
            self.integral.reset()
            self.oscillation.reset()
            self.force_scale = 1.0
            self.lowerings = 0
        self.task = task
        self.task_start_ns = task.reference_ns or stamp_ns

    def step(self, time_ns: int, dt: float, q: np.ndarray, qd: np.ndarray, coeffs,
             F_s: np.ndarray, Fdot_s: np.ndarray, designed: bool) -> ServoOutput:
        """
        Compute the tick at ``time_ns`` (ns, the joint state's), dt (s) after the last one.

        :param q: (n,) rad, ``qd`` (n,) rad/s: the joint state (checked).
        :param coeffs: the coefficients due for this tick (checked): J0 (6, n), Lambda0
            (6, 6), B_tilde, C_tilde, g (eq. 10, 11), Omega, Omega_tilde (6, 6, block
            diagonal) and ``gains`` (GainsInForce).
        :param F_s: (6,) sensed wrench applied to the environment, N and N m (R0);
            ``Fdot_s`` (6,) its rate, N/s and N m/s.
        :param designed: the coefficients' K_f, K_vf come from eq. 19-21 (not ramped).
        :raises RuntimeError: before the first ``take_task``.
        """
        t = self.task
        if t is None:
            raise RuntimeError('ServoTick.step: no specification yet (take_task first)')
        s = self.settings
        elapsed = max(0.0, (time_ns - self.task_start_ns) * 1e-9)
        position_d, rotation_d, twist_d = moving_reference(t.position_d, t.rotation_d,
                                                           t.twist_d, elapsed,
                                                           t.twist_duration_s)
        gains = self._block_gains(self.ramp.update(self._scaled_gains(coeffs.gains), dt,
                                                   designed))
        position, rotation = self.kinematics.contact_pose(q)
        twist = coeffs.J0 @ qd
        mode = t.mode
        if mode is not Mode.FREE_MOTION:
            losses = self.transition.losses
            mode = self.transition.update(F_s, coeffs.Omega_tilde, dt, twist, t.wrench_d)
            if self.transition.losses != losses:
                self.p_lost = position
            if mode is Mode.CONTACT_LOST:
                position_d, twist_d = lost_contact_reference(
                    position_d, twist_d, coeffs.Omega_tilde, t.wrench_d, self.p_lost,
                    s.contact_loss_speed_mps, s.contact_loss_travel_m,
                    self.transition.elapsed)
        reference = TaskReference(mode, coeffs.Omega, coeffs.Omega_tilde, position_d,
                                  rotation_d, twist_d, t.accel_d, t.wrench_d)
        state = EndEffectorState(position, rotation, twist, F_s, Fdot_s)
        integral = hold = warning = None
        if mode is Mode.CONTACT:
            integral = self._contact_integral(coeffs, reference, state, gains, dt)
            hold, warning = self._watch_oscillation(F_s, t.wrench_d, coeffs.Omega_tilde, dt)
        elif self.phase is Mode.CONTACT:
            self.integral.reset()       # contact lost or left: start again at re-contact
            self.oscillation.reset()
        self.phase = mode
        tau = laws.servo_contribution(self.block, coeffs, reference, state, gains, integral)
        if s.add_dynamics_compensation:
            tau = tau + b_tilde_from_coefficients(coeffs.B_tilde, coeffs.C_tilde, qd) + coeffs.g
        return ServoOutput(tau, mode, gains, hold, warning)

    def _scaled_gains(self, gains: GainsInForce) -> GainsInForce:
        """Return the update's gains with the force gains lowered by force_scale."""
        if self.force_scale == 1.0:
            return gains
        cached = self._scaled
        if cached is None or cached[0] is not gains or cached[1] != self.force_scale:
            k = self.force_scale
            # the integral rates stay: their pole does not depend on K_f (integral.py)
            lowered = replace(gains, K_f=gains.K_f * k, K_m=gains.K_m * k)
            self._scaled = (gains, k, lowered)
        return self._scaled[2]

    def _block_gains(self, gains: GainsInForce) -> BlockGains:
        """Return this block's share of ``gains``, once per GainsInForce (an update's)."""
        if self._block_of[0] is not gains:
            self._block_of = (gains, gains.block(self.block))
        return self._block_of[1]

    def _rows(self, coeffs) -> Tuple[np.ndarray, np.ndarray]:
        """Return this block's Omega and Omega_tilde (3, 3), once per coefficients."""
        if self._rows_of[0] is not coeffs:
            rows = self.rows
            self._rows_of = (coeffs, coeffs.Omega[rows, rows], coeffs.Omega_tilde[rows, rows])
        return self._rows_of[1], self._rows_of[2]

    def _contact_integral(self, coeffs, reference: TaskReference, state: EndEffectorState,
                          gains: BlockGains, dt: float):
        """Integrate this tick's motion and force errors of the block (in CONTACT)."""
        rows = self.rows
        Omega, Omega_tilde = self._rows(coeffs)
        motion_error = Omega @ laws.pose_error(reference, state, self.block)
        force_error = Omega_tilde @ (reference.F_d[rows] - state.F_s[rows])
        return self.integral.update(motion_error, force_error, gains, dt)

    def _watch_oscillation(self, F_s, F_d, Omega_tilde, dt: float
                           ) -> Tuple[Optional[str], Optional[str]]:
        """Run the oscillation monitor; return (hold reason, warning) of its response."""
        action = self.settings.oscillation_action
        if action == 'off' or not self.oscillation.update(F_s, F_d, Omega_tilde, dt):
            return None, None
        swings = self.oscillation.count
        self.oscillation.reset()
        what = (f'force error oscillates ({swings} sign changes beyond '
                f'{self.oscillation.band:g} N in {self.oscillation.window:g} s)')
        if response(action, self.lowerings) == 'hold':
            return what, None
        self.lowerings += 1
        self.force_scale *= self.settings.oscillation_gain_factor
        self.integral.reset()
        return None, f'{what}: force gains x{self.force_scale:g}'
