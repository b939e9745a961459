"""
Metrics of the experiments: pure numpy functions on sampled signals (no ROS).

Signals are arrays sampled at increasing times t (s). Forces are in N, positions in m.
Where a metric needs a threshold, the caller passes it and the docstring says how it acts;
none of them is tuned to a particular run.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Sequence, Tuple

import numpy as np


def unique_in_time(t: Sequence[float], *signals: Sequence) -> Tuple[np.ndarray, ...]:
    """
    Return (t, *signals) sorted by t with repeated times removed (the first sample kept).

    The simulator re-sends a tick nobody answered, so a recording can hold the same
    simulated time twice with the same content.
    """
    t = np.asarray(t, dtype=float)
    order = np.argsort(t, kind='stable')
    t_sorted = t[order]
    keep = np.ones(t_sorted.shape, dtype=bool)
    keep[1:] = np.diff(t_sorted) > 0.0
    out = [t_sorted[keep]]
    for signal in signals:
        out.append(np.asarray(signal)[order][keep])
    return tuple(out)


def window(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """Return the boolean mask of t0 <= t < t1."""
    t = np.asarray(t, dtype=float)
    return (t >= t0) & (t < t1)


def crossing_time(t: np.ndarray, y: np.ndarray, level: float) -> Optional[float]:
    """
    Return the first time y reaches ``level`` from below, linearly interpolated.

    None if it never does. If y[0] >= level the answer is t[0].
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    above = np.flatnonzero(y >= level)
    if above.size == 0:
        return None
    i = int(above[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    return float(t[i - 1] + (level - y0) / (y1 - y0) * (t[i] - t[i - 1]))


@dataclass(frozen=True)
class StepMetrics:
    """Response to one step of the command from ``initial`` to ``command`` (N)."""

    initial: float               # measured level before the step
    command: float               # commanded level after it
    rise_time_s: Optional[float]   # 10 % -> 90 % of (command - initial); None: not reached
    overshoot_pct: float         # peak beyond the command, % of |command - initial| (>= 0)
    steady_state_error: float    # |mean over the settling window - command|, N
    settled_mean: float          # mean over the settling window


def step_metrics(t: np.ndarray, y: np.ndarray, t_step: float, t_end: float, command: float,
                 initial: float, settle_fraction: float = 0.3) -> StepMetrics:
    """
    Return rise time, overshoot and steady-state error of one step at t_step.

    The response is y on [t_step, t_end). ``initial`` is the level before the step (e.g.
    the mean just before it); rise time is from 10 % to 90 % of the way from ``initial``
    to ``command``; the steady state is the mean over the last ``settle_fraction`` of the
    window.
    """
    if not 0.0 < settle_fraction <= 1.0:
        raise ValueError(f'settle_fraction = {settle_fraction}: must be in (0, 1]')
    span = command - initial
    if span == 0.0:
        raise ValueError('command equals initial: a step needs a change')
    mask = window(t, t_step, t_end)
    tt, yy = np.asarray(t, dtype=float)[mask], np.asarray(y, dtype=float)[mask]
    if tt.size < 2:
        raise ValueError(f'fewer than 2 samples in [{t_step}, {t_end})')
    normalised = (yy - initial) / span          # 0 before, 1 at the command
    t10 = crossing_time(tt, normalised, 0.1)
    t90 = crossing_time(tt, normalised, 0.9)
    rise = None if t10 is None or t90 is None else t90 - t10
    overshoot = max(0.0, float(normalised.max()) - 1.0) * 100.0
    settle_start = t_end - settle_fraction * (t_end - t_step)
    settled = yy[tt >= settle_start]
    mean = float(settled.mean()) if settled.size else float('nan')
    return StepMetrics(initial, command, rise, overshoot, abs(mean - command), mean)


def contact_intervals(t: np.ndarray, force: np.ndarray,
                      threshold: float) -> Sequence[Tuple[float, float]]:
    """
    Return the (start, end) times of the intervals with force > threshold.

    ``force`` is the normal contact force (N, >= 0 pushing); an interval still open at the
    end ends at t[-1].
    """
    t = np.asarray(t, dtype=float)
    on = np.asarray(force, dtype=float) > threshold
    intervals = []
    start = None
    for ti, is_on in zip(t, on):
        if is_on and start is None:
            start = ti
        elif not is_on and start is not None:
            intervals.append((float(start), float(ti)))
            start = None
    if start is not None:
        intervals.append((float(start), float(t[-1])))
    return intervals


def bounces(t: np.ndarray, force: np.ndarray, threshold: float) -> int:
    """
    Return the number of losses of contact after the first touch.

    Contact is normal force > threshold (N); a loss is a sample in contact followed by one
    out of it (leaving for good counts too). Samples are what the recording has (the
    simulator's tick), in time order; a loss shorter than a tick between two samples is
    not seen.
    """
    del t  # the samples are in time order; the count does not need their times
    on = np.asarray(force, dtype=float) > threshold
    return int(np.count_nonzero(on[:-1] & ~on[1:]))


def max_bounce_free_speed(speeds: Sequence[float], bounce_counts: Sequence[int]) -> float:
    """
    Return the largest speed up to which no tested speed bounced (0.0 if the slowest did).

    Speeds are sorted first; the answer is the last speed before the first one with a
    bounce (all speeds: the fastest tested, i.e. a lower bound of the real limit).
    """
    pairs = sorted(zip(speeds, bounce_counts))
    best = 0.0
    for speed, count in pairs:
        if count > 0:
            break
        best = float(speed)
    return best


def rms(x: np.ndarray) -> float:
    """Root mean square of x (along every axis); nan for an empty array."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x ** 2))) if x.size else float('nan')


def norm_rows(x: np.ndarray) -> np.ndarray:
    """Euclidean norm of each row of an (N, k) array."""
    return np.linalg.norm(np.asarray(x, dtype=float), axis=1)


def motion_onset(t: np.ndarray, displacement: np.ndarray,
                 threshold: float) -> Optional[float]:
    """
    Return the first time |displacement| exceeds threshold (m), interpolated; None if never.

    ``displacement`` is along the direction of interest, from the pose at rest.
    """
    return crossing_time(t, np.abs(np.asarray(displacement, dtype=float)), threshold)


def value_at(t_query: float, t: np.ndarray, values: np.ndarray) -> float:
    """Return the zero-order-hold value at t_query (the last sample at or before it)."""
    t = np.asarray(t, dtype=float)
    i = int(np.searchsorted(t, t_query, side='right')) - 1
    if i < 0:
        raise ValueError(f't = {t_query}: before the first sample at {t[0]}')
    return float(np.asarray(values, dtype=float)[i])


def relative_growth(values: Sequence[float], reference: float) -> Sequence[float]:
    """Return values / reference (inf when the reference is 0 and the value is not)."""
    out = []
    for v in values:
        if reference == 0.0:
            out.append(0.0 if v == 0.0 else math.inf)
        else:
            out.append(float(v) / reference)
    return out
