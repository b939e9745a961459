"""OscillationMonitor: sustained swings of the force error along Omega_tilde."""

import math

from cosmos_control import force_frame_from_normal, OscillationMonitor, TaskSpecification
from cosmos_control.gain_design import force_step_response
from cosmos_control.oscillation import MAX_LOWERINGS, response
import numpy as np
import pytest

T = 0.005
DOWN = TaskSpecification.from_flags(sigma_f=(1, 1, 0)).Omega_tilde
F_D = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])


def wrench(fz, fx=0.0):
    return np.array([fx, 0.0, fz, 0.0, 0.0, 0.0])


def first_detection(monitor, forces, Omega_tilde=DOWN, F_d=F_D):
    for k, F_s in enumerate(forces):
        if monitor.update(F_s, F_d, Omega_tilde, T):
            return k
    return None


def test_a_sustained_swing_is_caught_within_its_cycles():
    monitor = OscillationMonitor(window=0.2, cycles=3, band=1.0)
    f = 30.0                                           # Hz, amplitude 3 N about -10 N
    forces = [wrench(-10.0 + 3.0 * math.sin(2 * math.pi * f * k * T)) for k in range(200)]
    k = first_detection(monitor, forces)
    # 6 sign changes: the 6th half period after the first excursion beyond the band
    assert k is not None and k * T <= (6 + 1) / (2 * f) + 2 * T
    assert monitor.count >= 6


def test_a_designed_step_response_and_noise_within_the_band_are_not():
    monitor = OscillationMonitor(window=0.2, cycles=3, band=1.0)
    t = np.arange(0.0, 0.5, T)
    # the 200 Hz design: omega_n 142 rad/s, zeta 0.7 (4.6 % overshoot), a 10 N step
    step = force_step_response(t, 10.0, 142.0, 0.7)
    rng = np.random.default_rng(1)
    forces = [wrench(-5.0 - s + 0.5 * rng.uniform(-1.0, 1.0)) for s in step]
    F_d = wrench(-15.0)
    assert first_detection(monitor, forces, F_d=F_d) is None
    assert monitor.count <= 1


def test_swings_that_die_out_leave_the_window():
    monitor = OscillationMonitor(window=0.1, cycles=3, band=1.0)
    forces = [wrench(-10.0 + (2.0 if (k // 4) % 2 else -2.0)) for k in range(16)]   # 3 flips
    assert first_detection(monitor, forces) is None and monitor.count == 3
    quiet = [wrench(-10.0)] * 40                              # 0.2 s later: gone
    first_detection(monitor, quiet)
    assert monitor.count == 0


def test_a_tilted_force_axis_counts_each_swing_once():
    z_f = np.array([0.0, math.sin(0.4), -math.cos(0.4)])
    spec = TaskSpecification.from_flags(R_f=force_frame_from_normal(z_f), sigma_f=(1, 1, 0))
    monitor = OscillationMonitor(window=0.5, cycles=10, band=1.0)
    F_d = np.r_[10.0 * z_f, 0.0, 0.0, 0.0]
    forces = [np.r_[(10.0 + (3.0 if k % 2 else -3.0)) * z_f, 0.0, 0.0, 0.0] for k in range(5)]
    first_detection(monitor, forces, spec.Omega_tilde, F_d)
    assert monitor.count == 4                  # 5 samples alternating: 4 sign changes
    # a force along a motion direction is not the force loop's
    monitor.reset()
    sideways = [np.r_[10.0 * z_f + (3.0 if k % 2 else -3.0) * np.array([1.0, 0.0, 0.0]),
                      0.0, 0.0, 0.0] for k in range(20)]
    assert first_detection(monitor, sideways, spec.Omega_tilde, F_d) is None
    assert monitor.count == 0


@pytest.mark.parametrize('kwargs,field', [({'window': 0.0}, 'window'),
                                          ({'band': -1.0}, 'band'),
                                          ({'cycles': 0}, 'cycles'),
                                          ({'cycles': 1.5}, 'cycles')])
def test_monitor_parameters_are_checked(kwargs, field):
    with pytest.raises(ValueError, match=rf'{field} = '):
        OscillationMonitor(**{'window': 0.2, 'cycles': 3, 'band': 1.0, **kwargs})


def test_response_lowers_the_gains_max_lowerings_times_then_holds():
    assert [response('lower_gains', n) for n in range(MAX_LOWERINGS + 2)] == (
        ['lower'] * MAX_LOWERINGS + ['hold', 'hold'])
    assert response('hold', 0) == 'hold' and response('off', 10) == 'none'
    with pytest.raises(ValueError, match=r"action: expected one of .*, got 'loud'"):
        response('loud', 0)
