"""GainRamp: gain changes taken up linearly over ramp_s (cosmos_control.gains)."""

import dataclasses
import math

from cosmos_control import DEFAULT_GAINS, fixed_gains, GainRamp
import numpy as np
import pytest

T = 0.005
BASE = fixed_gains(DEFAULT_GAINS)


def changed(**fields):
    return dataclasses.replace(BASE, **fields)


def run(ramp, targets, designed=None):
    """Feed one target per tick (a list, or (ticks, target) pairs); return the kp seen."""
    seen = []
    for target in targets:
        seen.append(ramp.update(target, T, designed).kp_position)
    return np.array(seen)


def test_first_gains_at_once_then_a_change_is_linear_over_ramp_s():
    ramp = GainRamp(0.1)
    assert ramp.update(BASE, T) is BASE          # a servo starting: no ramp from nothing
    high = changed(kp_position=1600.0)
    kp = run(ramp, [high] * 30)
    ticks = round(0.1 / T)                       # 20
    np.testing.assert_allclose(kp[:ticks], 400.0 + 1200.0 * np.arange(1, ticks + 1) / ticks)
    assert (kp[ticks - 1:] == 1600.0).all() and not ramp.ramping
    # the other gains did not move; the returned gains keep the target's design
    g = ramp.update(high, T)
    assert g.kv_position == BASE.kv_position and g.design is high.design


def test_a_change_during_a_ramp_adds_to_what_is_left_and_never_slows_it():
    ramp = GainRamp(0.1)
    ramp.update(BASE, T)
    kp = run(ramp, [changed(kp_position=1600.0)] * 10 + [changed(kp_position=2000.0)] * 30)
    # the second change starts when 600 of 1200 are taken; from there 1000 are left at a
    # rate of at least 1000 / 0.1 s: done within ramp_s of the second change
    assert kp[-1] == 2000.0
    assert np.flatnonzero(kp == 2000.0)[0] <= 10 + round(0.1 / T)
    assert (np.diff(kp) >= 0.0).all()            # monotonic: between the old and the new


def test_designed_force_gains_take_effect_at_once_the_others_ramp():
    ramp = GainRamp(0.1)
    ramp.update(BASE, T, designed=False)
    new = changed(K_f=np.diag([0.0, 0.0, 12.5]), K_vf=np.diag([0.0, 0.0, 361.5]),
                  kp_position=800.0)
    g = ramp.update(new, T, designed=True)
    np.testing.assert_array_equal(g.K_f, new.K_f)
    np.testing.assert_array_equal(g.K_vf, new.K_vf)
    assert 400.0 < g.kp_position < 800.0         # the motion gain still ramps
    # back to fixed force gains: at once too (the last ones were designed)
    g = ramp.update(changed(kp_position=800.0), T, designed=False)
    np.testing.assert_array_equal(g.K_f, BASE.K_f)


def test_fixed_force_gains_ramp_and_zero_takes_everything_at_once():
    ramp = GainRamp(0.1)
    ramp.update(BASE, T, designed=False)
    g = ramp.update(changed(K_f=BASE.K_f * 2.0), T, designed=False)
    assert BASE.K_f[0, 0] < g.K_f[0, 0] < 2.0 * BASE.K_f[0, 0]
    ramp.ramp_s = 0.0
    g = ramp.update(changed(K_f=BASE.K_f * 3.0), T, designed=False)
    np.testing.assert_array_equal(g.K_f, BASE.K_f * 3.0)


@pytest.mark.parametrize('value', [-0.1, math.inf, math.nan])
def test_ramp_time_is_checked(value):
    with pytest.raises(ValueError, match=r'ramp_s = .*: must be a finite number >= 0 s'):
        GainRamp(value)
