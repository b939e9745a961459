"""Torque saturation at the PUMA 560 peak torques (PUMA560.md, URDF effort limits)."""

import math

import numpy as np
import pinocchio as pin
from puma_sim.simulation import PEAK_TORQUE
import pytest


def test_urdf_limits_are_the_peak_torques(make_sim):
    sim = make_sim(environment={})
    assert sim.torque_limits.tolist() == [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]
    assert sim.torque_limits.tolist() == list(PEAK_TORQUE)


@pytest.mark.parametrize('sign', [1.0, -1.0])
def test_huge_command_applies_exactly_the_peak_torque(make_sim, model, sign):
    """
    1e4 N m is clipped to the peak torque, and that torque is what acts on the arm.

    The returned and recorded torques are exact. The plant check: from rest, one physics
    step gives qd = dt * ABA(q, 0, tau_peak); had 1e4 N m acted, qd would be 50 to 500
    times larger. 1e-9 relative: rounding only.
    """
    sim = make_sim(environment={}, control_period=0.0005)
    q0, _ = sim.joint_state()
    applied = sim.step(sign * np.full(6, 1e4))
    peak = np.array(PEAK_TORQUE)
    assert np.array_equal(applied, sign * peak)
    assert np.array_equal(sim.applied_torque(), sign * peak)
    qdd = pin.aba(model.full, model.full_data, np.r_[q0, 0, 0, 0], np.zeros(9),
                  np.r_[sign * peak, 0, 0, 0])
    _, qd = sim.joint_state()
    expected = sim.physics_dt * qdd[:6]
    assert np.abs(qd - expected).max() <= 1e-9 * np.abs(expected).max()


def test_torques_inside_the_limits_pass_unchanged(make_sim):
    sim = make_sim(environment={})
    tau = 0.5 * np.array(PEAK_TORQUE) * np.array([1, -1, 1, -1, 1, -1])
    assert np.array_equal(sim.step(tau), tau)


@pytest.mark.parametrize('bad', [[math.nan] + [0.0] * 5, [math.inf] + [0.0] * 5, [0.0] * 5,
                                 [[0.0] * 6]])
def test_bad_commands_are_refused(make_sim, bad):
    sim = make_sim(environment={})
    with pytest.raises(ValueError, match='tau'):
        sim.step(bad)
    assert sim.steps == 0
