"""
Impact transition control as a sequence of phases (paper, section 4, eq. 18).

The paper's strategy for the change from free to constrained motion is "a pure dissipation
of the energy at the impact": for a duration "in the order of tens of milliseconds" the
active force command is only F_a = Lambda0 Omega_tilde F_s* (eq. 18, F_s* = -K_vf xdot), and
then the full command of eq. 17 with eq. 22 takes over.

ImpactTransition tracks which of these applies to a task in MODE_IMPACT_TRANSITION:

    'approach'   before contact: motion control in every direction; along the force
                 directions only the desired velocity is tracked (no position error), so
                 the finger moves towards the surface at the commanded approach speed;
    'transition' from the first sensed contact (|Omega_tilde F_s| > threshold) for
                 `duration` seconds: eq. 18;
    'contact'    afterwards: eq. 17 / eq. 22. duration = 0 keeps 'transition' forever.

With enabled = False (no impact transition control, the comparison of the impact
experiment) the first sensed contact goes straight from 'approach' to 'contact'.

Pure Python; the servos call update() once per tick with the sensed wrench, so every servo
fed the same wrench stream changes phase on the same tick.
"""

from __future__ import annotations

import numpy as np

PHASES = ('approach', 'transition', 'contact')


class ImpactTransition:
    """Phase of the impact transition; see the module docstring."""

    def __init__(self, duration: float, threshold: float, enabled: bool = True):
        """
        Set the phase timing.

        duration: s (>= 0); threshold: N, sensed force along Omega_tilde meaning contact;
        enabled: False skips the 'transition' phase (eq. 17 from the first contact).
        """
        if not np.isfinite(duration) or duration < 0:
            raise ValueError(f'duration = {duration}: must be a finite number >= 0 s')
        if not np.isfinite(threshold) or threshold <= 0:
            raise ValueError(f'threshold = {threshold}: must be a finite number > 0 N')
        self.duration = float(duration)
        self.threshold = float(threshold)
        self.enabled = bool(enabled)
        self.reset()

    def reset(self) -> None:
        self.phase = 'approach'
        self.elapsed = 0.0

    def update(self, F_s: np.ndarray, Omega_tilde: np.ndarray, dt: float) -> str:
        """Advance by one tick of dt seconds with the sensed wrench F_s (R0); return the phase."""
        if self.phase == 'approach':
            force_along = Omega_tilde[:3, :3] @ np.asarray(F_s, dtype=float)[:3]
            if np.linalg.norm(force_along) > self.threshold:
                self.phase = 'transition' if self.enabled else 'contact'
                self.elapsed = 0.0
        elif self.phase == 'transition':
            self.elapsed += dt
            if self.duration > 0 and self.elapsed >= self.duration - 1e-12:
                self.phase = 'contact'
        return self.phase
