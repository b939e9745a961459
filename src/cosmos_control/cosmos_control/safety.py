"""
Safe hold and drive-side torque limits (not in the paper: what a torque-controlled arm needs).

The paper's controller (eq. 17) assumes every input arrives and is sane. This module holds
the pieces that keep the arm safe when that fails, modelled on libfranka (torque-rate
limiting, finiteness check, explicit recovery) and ros2_control (joint limits clamp effort):

- ``hold_torque``: the safe hold, joint damping plus gravity compensation,
      Gamma_hold = g(q) - M(q) qd / T_d,
  which removes the joint velocity with time constant T_d (M(q) makes the damping the same
  for every joint whatever its inertia) and leaves the arm where it stops.
- ``TorqueGuard``: at the drive, every applied torque finite, |Gamma_i| <= Gamma_max_i
  and |Gamma_i(k) - Gamma_i(k-1)| <= rate_i T, so a change of command (into or out of the
  hold) never jumps.
- ``HoldLatch``: running / hold, latched with its reason until an explicit reset.
- ``SampleMonitor``: counts bad or missing input samples; several in a row mean hold.

Units: N m, rad, rad/s, s. Joint order: the model's (URDF order).
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import pinocchio as pin


def hold_torque(g: np.ndarray, M: np.ndarray, qd: np.ndarray, time_constant: float
                ) -> np.ndarray:
    """
    Return the safe-hold torque g(q) - M(q) qd / T_d, N m.

    :param g: gravity torques g(q) (eq. 10's g), N m.
    :param M: joint-space mass matrix A(q), kg m^2.
    :param qd: joint velocities, rad/s.
    :param time_constant: T_d, s (> 0): the joint velocity decays as exp(-t / T_d).
    """
    if not np.isfinite(time_constant) or time_constant <= 0.0:
        raise ValueError(f'time_constant = {time_constant}: must be a finite number > 0')
    return np.asarray(g, dtype=float) - np.asarray(M, dtype=float) @ np.asarray(
        qd, dtype=float) / time_constant


class HoldController:
    """The safe hold on a Pinocchio model: ``torque(q, qd)`` = g(q) - M(q) qd / T_d, N m."""

    def __init__(self, model: pin.Model, time_constant: float) -> None:
        self.model = model
        self.data = model.createData()
        self.time_constant = float(time_constant)
        hold_torque(np.zeros(model.nv), np.eye(model.nv), np.zeros(model.nv),
                    self.time_constant)     # checks the time constant

    def torque(self, q, qd) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        M = pin.crba(self.model, self.data, q).copy()
        M = np.triu(M) + np.triu(M, 1).T          # CRBA fills the upper triangle
        g = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        return hold_torque(g, M, qd, self.time_constant)


class TorqueGuard:
    """
    Drive-side torque limits: magnitude and rate, applied to every torque sent to the arm.

    ``limit(tau)`` returns the torque actually applied: tau clipped to +-tau_max, then moved
    from the last applied torque by at most rate_max * period per joint. A non-finite
    request raises ValueError (the caller holds); the last applied torque is kept.
    """

    def __init__(self, tau_max, rate_max, period: float, initial=None) -> None:
        self.tau_max = np.asarray(tau_max, dtype=float)
        self.rate_max = np.asarray(rate_max, dtype=float)
        for name, values in (('tau_max', self.tau_max), ('rate_max', self.rate_max)):
            if not np.all(np.isfinite(values)) or np.any(values <= 0.0):
                raise ValueError(f'{name} = {values.tolist()}: every value must be finite '
                                 'and > 0')
        if not np.isfinite(period) or period <= 0.0:
            raise ValueError(f'period = {period}: must be a finite number > 0')
        self.max_step = self.rate_max * period
        self.last = np.zeros_like(self.tau_max) if initial is None else np.asarray(
            initial, dtype=float).copy()
        self.clipped = np.zeros(self.tau_max.shape, dtype=bool)
        self.rate_limited = np.zeros(self.tau_max.shape, dtype=bool)

    def limit(self, tau) -> np.ndarray:
        """Return the applied torque for a requested one (N m); see the class docstring."""
        tau = np.asarray(tau, dtype=float)
        if tau.shape != self.tau_max.shape:
            raise ValueError(f'torque has {tau.size} values: expected {self.tau_max.size}')
        if not np.isfinite(tau).all():
            raise ValueError(f'torque = {tau.tolist()}: not finite')
        # ndarray.clip, not np.clip: the wrapper costs several us per call (every tick)
        clipped = tau.clip(-self.tau_max, self.tau_max)
        step = clipped - self.last
        limited = step.clip(-self.max_step, self.max_step)
        self.clipped = clipped != tau
        self.rate_limited = limited != step
        self.last = self.last + limited
        return self.last.copy()


class HoldLatch:
    """Running or holding; a hold is latched with its first reason until ``reset``."""

    def __init__(self) -> None:
        self.holding = False
        self.reason = ''
        self.count = 0

    def trip(self, reason: str) -> bool:
        """Enter the hold; True when this call started it (later reasons are not kept)."""
        if self.holding:
            return False
        self.holding, self.reason = True, reason
        self.count += 1
        return True

    def reset(self) -> None:
        self.holding, self.reason = False, ''


class SampleMonitor:
    """
    Count the bad (dropped) and missing samples of one input.

    ``bad(reason)`` returns True when the consecutive count reaches ``max_consecutive``
    (several in a row mean hold); ``good()`` ends a run.
    """

    def __init__(self, name: str, max_consecutive: int) -> None:
        if int(max_consecutive) < 1:
            raise ValueError(f'max_consecutive = {max_consecutive}: must be >= 1')
        self.name = name
        self.max_consecutive = int(max_consecutive)
        self.consecutive = 0
        self.total = 0
        self.last_reason: Optional[str] = None

    def good(self) -> None:
        self.consecutive = 0

    def bad(self, reason: str) -> bool:
        self.consecutive += 1
        self.total += 1
        self.last_reason = reason
        return self.consecutive >= self.max_consecutive

    def describe(self) -> str:
        return (f'{self.name}: {self.consecutive} bad or missing samples in a row '
                f'(limit {self.max_consecutive}), last: {self.last_reason}')
