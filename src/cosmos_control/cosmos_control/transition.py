"""
Impact transition control as a sequence of phases (paper, section 4, eq. 18).

The paper's strategy for the change from free to constrained motion is "a pure dissipation
of the energy at the impact": for a duration "in the order of tens of milliseconds" the
active force command is only F_a = Lambda0 Omega_tilde F_s* (eq. 18, F_s* = -K_vf xdot), and
then the full command of eq. 17 with eq. 22 takes over.

ImpactTransition tracks which of these applies to a task in MODE_IMPACT_TRANSITION; each
phase is the ``Mode`` the servos then apply:

    APPROACH           before contact: motion control in every direction; along the force
                       directions only the desired velocity is tracked (no position
                       error), so the finger moves towards the surface at the commanded
                       approach speed;
    IMPACT_TRANSITION  from the first sensed contact (|Omega_tilde F_s| > threshold, N) for
                       `duration` seconds: eq. 18;
    CONTACT            afterwards: eq. 17 / eq. 22. duration = 0 keeps IMPACT_TRANSITION
                       forever.

With enabled = False (no impact transition control, the comparison of the impact
experiment) the first sensed contact goes straight from APPROACH to CONTACT.

"The duration of the impact transition control is a function of the impact velocity": with
end_speed > 0, IMPACT_TRANSITION lasts at least `duration` and then until the speed along
the force directions has fallen below end_speed (m/s), at most MAX_DURATION_FACTOR times
`duration`; a fast impact is then dissipated before eq. 22 pushes again.

Pure Python; the servos call update() once per tick with the sensed wrench, so every servo
fed the same wrench stream changes phase on the same tick.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .control_laws import Mode

#: The phases, in order.
PHASES = (Mode.APPROACH, Mode.IMPACT_TRANSITION, Mode.CONTACT)
#: With an end speed, the transition ends at the latest after this many times `duration`.
MAX_DURATION_FACTOR = 10.0


class ImpactTransition:
    """Phase of the impact transition; see the module docstring."""

    def __init__(self, duration: float, threshold: float, enabled: bool = True,
                 end_speed: float = 0.0):
        """
        Set the phase timing.

        duration: s (>= 0); threshold: N, sensed force along Omega_tilde meaning contact;
        enabled: False skips the IMPACT_TRANSITION phase (eq. 17 from the first contact);
        end_speed: m/s (>= 0), 0 ends the transition after `duration` whatever the speed.
        """
        if not np.isfinite(end_speed) or end_speed < 0:
            raise ValueError(f'end_speed = {end_speed}: must be a finite number >= 0 m/s')
        if not np.isfinite(duration) or duration < 0:
            raise ValueError(f'duration = {duration}: must be a finite number >= 0 s')
        if not np.isfinite(threshold) or threshold <= 0:
            raise ValueError(f'threshold = {threshold}: must be a finite number > 0 N')
        self.duration = float(duration)
        self.threshold = float(threshold)
        self.enabled = bool(enabled)
        self.end_speed = float(end_speed)
        self.reset()

    def reset(self) -> None:
        """Start again in APPROACH (a new task)."""
        self.phase = Mode.APPROACH
        self.elapsed = 0.0

    def update(self, F_s: np.ndarray, Omega_tilde: np.ndarray, dt: float,
               twist: Optional[np.ndarray] = None) -> Mode:
        """
        Advance by one tick of dt seconds; return the phase (APPROACH, IMPACT_TRANSITION, CONTACT).

        F_s: sensed wrench applied to the environment (R0; N, N m); Omega_tilde: (6, 6) of
        eq. 4; twist: [v; omega] of the operational point (R0), needed only with an end
        speed (None: treated as at rest).
        """
        if self.phase is Mode.APPROACH:
            force_along = Omega_tilde[:3, :3] @ np.asarray(F_s, dtype=float)[:3]
            if np.linalg.norm(force_along) > self.threshold:
                self.phase = Mode.IMPACT_TRANSITION if self.enabled else Mode.CONTACT
                self.elapsed = 0.0
        elif self.phase is Mode.IMPACT_TRANSITION:
            self.elapsed += dt
            if self.duration > 0 and self.elapsed >= self.duration - 1e-12:
                speed = 0.0
                if self.end_speed > 0.0 and twist is not None:
                    speed = float(np.linalg.norm(
                        Omega_tilde[:3, :3] @ np.asarray(twist, dtype=float)[:3]))
                late = self.elapsed >= MAX_DURATION_FACTOR * self.duration - 1e-12
                if speed < self.end_speed or self.end_speed == 0.0 or late:
                    self.phase = Mode.CONTACT
        return self.phase
