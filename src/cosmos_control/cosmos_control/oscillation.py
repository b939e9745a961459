"""
Oscillation monitor on the sensed force in contact (not in the paper).

Users set force gains "conservatively low for the worst case" (cartesian_controllers PRs
#84, #88: a stability observer never finished). The force loop of eq. 21 is designed for
the environment stiffness k_e it is told; on a stiffer surface k_zf = (1/k_s + 1/k_e)^-1
grows, omega_n^2 = k_zf (1 + k_f) / m with it, and the sampled loop can lose its damping:
the force error then swings about the target with a growing or steady amplitude.

``OscillationMonitor`` counts those swings: along each force-controlled axis (the
eigenvectors of Omega_tilde's translation block, R0) the force error e = F_s - F_d (N)
changes sign with hysteresis (a side
counts once |e| > ``band``); ``cycles`` full swings (2 cycles sign changes) within the last
``window`` seconds are a sustained oscillation. A force step's designed response (zeta 0.7,
under 5 % overshoot) makes at most one sign change, noise within the band none.

What to do is ``response``'s rule (the servo's ``oscillation_action``): lower the force
gains by a factor, up to MAX_LOWERINGS times, or request the safe hold. Pure Python; one
``update`` per servo tick.
"""

from __future__ import annotations

import collections

import numpy as np

#: 'lower_gains' lowers K_f this many times; the next oscillation requests the hold.
MAX_LOWERINGS = 3
ACTIONS = ('lower_gains', 'hold', 'off')


def response(action: str, lowerings: int) -> str:
    """
    Return what to do on a detected oscillation: 'lower', 'hold' or 'none'.

    action: 'lower_gains' (lower K_f, MAX_LOWERINGS times at most, then hold), 'hold' (at
    once) or 'off'; lowerings: how often K_f was lowered since the specification began.
    """
    if action not in ACTIONS:
        raise ValueError(f'action: expected one of {list(ACTIONS)}, got {action!r}')
    if action == 'off':
        return 'none'
    if action == 'hold' or lowerings >= MAX_LOWERINGS:
        return 'hold'
    return 'lower'


class OscillationMonitor:
    """Sustained oscillation of the force error along Omega_tilde (module docstring)."""

    def __init__(self, window: float, cycles: int, band: float) -> None:
        """
        Set the window, the swings and the band.

        window: s (> 0) the swings are counted over; cycles: full swings (>= 1) that are an
        oscillation; band: N (> 0), the hysteresis of a sign change.
        """
        for name, value in (('window', window), ('band', band)):
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} = {value!r}: must be a finite number > 0')
        if int(cycles) != cycles or cycles < 1:
            raise ValueError(f'cycles = {cycles!r}: must be an integer >= 1')
        self.window = float(window)
        self.cycles = int(cycles)
        self.band = float(band)
        self.reset()

    def reset(self) -> None:
        """Forget the swings (a new specification, gains changed, contact lost)."""
        self.time = 0.0
        self.side = np.zeros(0)                  # -1, 0 (not yet), +1 per force axis
        self.changes = collections.deque()       # times of the sign changes, s
        self._P = None                           # the Omega_tilde block the axes are of
        self._axes_of_P = np.zeros((3, 0))

    @property
    def count(self) -> int:
        """Sign changes within the window."""
        return len(self.changes)

    def update(self, F_s: np.ndarray, F_d: np.ndarray, Omega_tilde: np.ndarray,
               dt: float) -> bool:
        """
        Take one tick's wrenches; return True when the force error oscillates.

        F_s, F_d: (6,) sensed and desired wrench applied to the environment (R0; N, N m);
        the translation rows are watched. Omega_tilde (6, 6) of eq. 4; dt: s.
        """
        self.time += dt
        axes = self._axes(Omega_tilde)
        error = axes.T @ (np.asarray(F_s, dtype=float)[:3] - np.asarray(F_d, dtype=float)[:3])
        side = np.where(error > self.band, 1.0, np.where(error < -self.band, -1.0, 0.0))
        if side.shape != self.side.shape:
            self.side = np.zeros_like(side)
        flipped = (side != 0.0) & (self.side != 0.0) & (side != self.side)
        for _ in range(int(flipped.sum())):
            self.changes.append(self.time)
        self.side = np.where(side != 0.0, side, self.side)
        while self.changes and self.changes[0] < self.time - self.window - 1e-12:
            self.changes.popleft()
        return len(self.changes) >= 2 * self.cycles

    def _axes(self, Omega_tilde: np.ndarray) -> np.ndarray:
        """Return the force axes (3, k) in R0: the eigenvectors of Omega_tilde's forces."""
        P = np.asarray(Omega_tilde, dtype=float)[:3, :3]
        if self._P is None or not np.array_equal(P, self._P):
            values, vectors = np.linalg.eigh(0.5 * (P + P.T))
            self._P, self._axes_of_P = P.copy(), vectors[:, values > 0.5]
        return self._axes_of_P
