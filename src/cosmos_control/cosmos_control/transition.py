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

Contact loss (not in the paper; Isaac Lab PR #913, cartesian_controllers #3, #178: runaway
when the force target stays and the surface is gone). In CONTACT, with a force target along
the force directions (|Omega_tilde F_d| > threshold), a sensed force along them below the
threshold for ``loss_time`` seconds is contact lost:

    CONTACT_LOST       motion control in every direction (eq. 14); along the force
                       directions the reference moves from where contact was lost towards
                       the lost surface (along Omega_tilde F_d) at ``loss_speed`` for
                       ``loss_travel`` at most, then holds (``lost_contact_reference``): no
                       acceleration towards the surface beyond a set speed. A sensed
                       contact then re-enters as at first impact: IMPACT_TRANSITION (eq. 18)
                       for `duration`, then CONTACT.

A task in MODE_CONTACT starts in CONTACT (``reset(Mode.CONTACT)``); loss_time = 0 turns
the detection off.

Pure Python; the servos call update() once per tick with the sensed wrench, so every servo
fed the same wrench stream changes phase on the same tick.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .control_laws import Mode

#: The phases, in order (CONTACT_LOST leads back to IMPACT_TRANSITION).
PHASES = (Mode.APPROACH, Mode.IMPACT_TRANSITION, Mode.CONTACT, Mode.CONTACT_LOST)
#: With an end speed, the transition ends at the latest after this many times `duration`.
MAX_DURATION_FACTOR = 10.0


class ImpactTransition:
    """Phase of the impact transition; see the module docstring."""

    def __init__(self, duration: float, threshold: float, enabled: bool = True,
                 end_speed: float = 0.0, loss_time: float = 0.0):
        """
        Set the phase timing.

        duration: s (>= 0); threshold: N, sensed force along Omega_tilde meaning contact;
        enabled: False skips the IMPACT_TRANSITION phase (eq. 17 from the first contact);
        end_speed: m/s (>= 0), 0 ends the transition after `duration` whatever the speed;
        loss_time: s (>= 0), how long the force may stay below the threshold in CONTACT
        before contact counts as lost (0: never).
        """
        for name, value, unit in (('end_speed', end_speed, 'm/s'), ('duration', duration, 's'),
                                  ('loss_time', loss_time, 's')):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f'{name} = {value}: must be a finite number >= 0 {unit}')
        if not np.isfinite(threshold) or threshold <= 0:
            raise ValueError(f'threshold = {threshold}: must be a finite number > 0 N')
        self.duration = float(duration)
        self.threshold = float(threshold)
        self.enabled = bool(enabled)
        self.end_speed = float(end_speed)
        self.loss_time = float(loss_time)
        self.reset()

    def reset(self, start: Mode = Mode.APPROACH) -> None:
        """Start again in APPROACH (a new impact-transition task) or CONTACT (a contact one)."""
        if start not in (Mode.APPROACH, Mode.CONTACT):
            raise ValueError(f'start: expected approach or contact, got {start}')
        self.phase = start
        self.elapsed = 0.0        # s in IMPACT_TRANSITION or CONTACT_LOST
        self.below = 0.0          # s in CONTACT with the force below the threshold
        self.losses = 0           # contact losses since the reset

    def update(self, F_s: np.ndarray, Omega_tilde: np.ndarray, dt: float,
               twist: Optional[np.ndarray] = None, F_d: Optional[np.ndarray] = None) -> Mode:
        """
        Advance by one tick of dt seconds; return the phase (``PHASES``).

        F_s: sensed wrench applied to the environment (R0; N, N m); Omega_tilde: (6, 6) of
        eq. 4; twist: [v; omega] of the operational point (R0), needed only with an end
        speed (None: treated as at rest); F_d: the desired wrench (R0), needed only for the
        contact-loss detection (None: no detection).
        """
        P = Omega_tilde[:3, :3]
        contact = np.linalg.norm(P @ np.asarray(F_s, dtype=float)[:3]) > self.threshold
        if self.phase in (Mode.APPROACH, Mode.CONTACT_LOST):
            if contact:
                self.phase = Mode.IMPACT_TRANSITION if self.enabled else Mode.CONTACT
                self.elapsed = 0.0
                self.below = 0.0
            else:
                self.elapsed += dt
        elif self.phase is Mode.IMPACT_TRANSITION:
            self.elapsed += dt
            if self.duration > 0 and self.elapsed >= self.duration - 1e-12:
                speed = 0.0
                if self.end_speed > 0.0 and twist is not None:
                    speed = float(np.linalg.norm(P @ np.asarray(twist, dtype=float)[:3]))
                late = self.elapsed >= MAX_DURATION_FACTOR * self.duration - 1e-12
                if speed < self.end_speed or self.end_speed == 0.0 or late:
                    self.phase = Mode.CONTACT
                    self.below = 0.0
        elif self.loss_time > 0.0 and F_d is not None:
            pressing = np.linalg.norm(P @ np.asarray(F_d, dtype=float)[:3]) > self.threshold
            self.below = self.below + dt if pressing and not contact else 0.0
            if self.below >= self.loss_time - 1e-12:
                self.phase = Mode.CONTACT_LOST
                self.elapsed = 0.0
                self.losses += 1
        return self.phase


def lost_contact_reference(position_d: np.ndarray, twist_d: np.ndarray,
                           Omega_tilde: np.ndarray, F_d: np.ndarray, p_lost: np.ndarray,
                           speed: float, travel: float, elapsed: float):
    """
    Return (position_d, twist_d) of the motion control while contact is lost (R0).

    Along the force directions (P = Omega_tilde[:3, :3]) the reference starts at p_lost,
    the contact point where contact was lost (m), and moves along u = P F_d / |P F_d|
    (towards the lost surface) at ``speed`` (m/s) for at most ``travel`` (m), then holds;
    along the motion directions it is the task's position_d, twist_d. The rotation rows of
    twist_d are kept.
    """
    P = np.asarray(Omega_tilde, dtype=float)[:3, :3]
    push = P @ np.asarray(F_d, dtype=float)[:3]
    norm = float(np.linalg.norm(push))
    u = push / norm if norm > 0.0 else np.zeros(3)
    moving = speed * elapsed < travel
    s = min(speed * elapsed, travel)
    free = np.eye(3) - P
    position = free @ np.asarray(position_d, dtype=float) + P @ np.asarray(p_lost) + s * u
    twist = np.array(twist_d, dtype=float)
    twist[:3] = free @ twist[:3] + (speed * u if moving else 0.0)
    return position, twist
