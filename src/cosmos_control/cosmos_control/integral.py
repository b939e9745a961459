"""
Integral action in contact (not in the paper): eq. 9 as a PID, eq. 22 as a PI.

Why: while sliding, table friction is a steady force at the finger tip. Along the motion
directions it lags the tip behind x_d by f_t / (k_p m) (the light effective mass of the
PUMA's wrist: 25 mm at 200 Hz); through the off-diagonal terms of Lambda0^-1 it also
pushes the decoupled end effector along the force direction, which eq. 22's proportional
loop divides only by (1 + k_f) (``gain_design.coupled_force_error``). Both are steady
disturbances, which an integral removes. (Friction compensation from the sensed
tangential force was the alternative: it closes a loop of gain one on the sensor while the
tip sticks, so it is not used; docs/design.md.)

For one servo block (rows 0:3 'translation' or 3:6 'rotation' of every 6-vector, R0), in
CONTACT only, with the block's ``BlockGains``:

    F_m* = (eq. 9) - k_p k_i z_m,           z_m = int Omega (x - x_d) dt       (m s, rad s)
    F_a* = (eq. 22) + Omega_tilde (I + K_f) k_if z_f,
                                            z_f = int Omega_tilde (F_d - F_s) dt  (N s)

k_i and k_if are rates (1/s): on the decoupled unit mass the loop s^3 + k_v s^2 + k_p s +
k_p k_i has a slow pole near k_i, and the force loop of eq. 21 (omega_n^2 = k_zf (1 + k_f)
/ m) s^3 + k_vf s^2 + omega_n^2 s + omega_n^2 k_if one near k_if, whatever the
configuration and the designed K_f. Continuous-time stability (Routh): k_i < k_v, k_if <
k_vf (``servo_analysis``: the sampled check).

Anti-windup: what each integral adds is clamped in the units of its error: |k_i z_m| <=
``motion_limit`` (m or rad: the integral may move the servo's target that far at most) and
|k_if z_f| <= ``force_limit`` (N or N m of force error); the state is scaled back to the
clamp, so it never holds more than it applies. The servo resets the state on every new
specification, outside CONTACT (before and during the impact transition), and at contact
loss (``transition.ImpactTransition``).

Conditional integration: the integrals start ``delay`` seconds after the reset (the start
of CONTACT or of a new specification), once the proportional loop has answered the step
it was given: integrating the large error of a force step's rise would add (1 + K_f) k_if
times its area to the response, an overshoot that then decays only at the slow rate k_if.

Discrete form at the servo period dt: z_k = z_(k-1) + dt e_k, then the contributions from
z_k (the error of the tick included).
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

from .control_laws import _apply_gain, BlockGains


def _clamp(state: np.ndarray, gain, limit: float, field: str) -> np.ndarray:
    """Return the state scaled so that |gain state| <= limit."""
    scaled = _apply_gain(gain, state, field)
    size = float(np.linalg.norm(scaled))
    return state * (limit / size) if size > limit else state


class IntegralAction:
    """The integral state of one servo block (module docstring)."""

    def __init__(self, motion_limit: float, force_limit: float, delay: float = 0.0) -> None:
        """
        Set the anti-windup clamps and the delay (module docstring).

        motion_limit: largest |k_i z_m|, m (rad for the rotation block); force_limit:
        largest |k_if z_f|, N (N m). Both finite and > 0. delay: s (finite, >= 0) from a
        reset to the first tick integrated.
        """
        self.motion_limit = self._limit(motion_limit, 'motion_limit')
        self.force_limit = self._limit(force_limit, 'force_limit')
        self.delay = float(delay)
        if not (np.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f'delay = {delay!r}: must be a finite number >= 0 s')
        self.reset()

    @staticmethod
    def _limit(value: float, field: str) -> float:
        value = float(value)
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f'{field} = {value!r}: must be a finite number > 0')
        return value

    def reset(self) -> None:
        """Empty both integrals (a new specification, contact lost, not in contact)."""
        self.z_m = np.zeros(3)
        self.z_f = np.zeros(3)
        self.motion = np.zeros(3)     # the last contributions (diagnostics)
        self.force = np.zeros(3)
        self.elapsed = 0.0            # s since the reset

    def update(self, motion_error: np.ndarray, force_error: np.ndarray, gains: BlockGains,
               dt: float) -> Tuple[np.ndarray, np.ndarray]:
        """
        Integrate one tick; return (a_I, f_I), the block's (3,) contributions.

        :param motion_error: Omega (x - x_d) of the block's rows (m or rad, R0): the
            error of eq. 9 along the motion directions.
        :param force_error: Omega_tilde (F_d - F_s) of the block's rows (N or N m, R0).
        :param gains: the block's gains: k_p, K_f and the rates k_i, K_if (1/s).
        :param dt: s, the servo period.
        :returns: a_I = k_p k_i z_m (m/s^2, subtract from F_m*), f_I = (I + K_f) k_if z_f
            (N, add inside F_a* before Omega_tilde).
        """
        self.elapsed += dt
        if self.elapsed < self.delay - 1e-12:
            motion_error, force_error = np.zeros(3), np.zeros(3)
        if np.any(gains.k_i):
            self.z_m = _clamp(self.z_m + dt * np.asarray(motion_error, dtype=float),
                              gains.k_i, self.motion_limit, 'gains.k_i')
            a_I = _apply_gain(gains.k_p, _apply_gain(gains.k_i, self.z_m, 'gains.k_i'),
                              'gains.k_p')
        else:
            self.z_m = np.zeros(3)
            a_I = self.z_m
        if np.any(gains.K_if):
            self.z_f = _clamp(self.z_f + dt * np.asarray(force_error, dtype=float),
                              gains.K_if, self.force_limit, 'gains.K_if')
            scaled = _apply_gain(gains.K_if, self.z_f, 'gains.K_if')
            f_I = scaled + _apply_gain(gains.K_f, scaled, 'gains.K_f')
        else:
            self.z_f = np.zeros(3)
            f_I = self.z_f
        self.motion, self.force = a_I, f_I
        return a_I, f_I
