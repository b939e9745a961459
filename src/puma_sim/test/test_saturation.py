"""
Torque saturation at the PUMA 560 peak torques: the URDF effort limits.

The robot description's URDF is the one source of the peak torques (the values of docs/robot.md;
cosmos_description's test checks the numbers); the plant reads them and refuses a URDF
without them.
"""

import math
from pathlib import Path
import re

from conftest import ROBOT, URDF
import numpy as np
import pinocchio as pin
from puma_sim.config import SimulationConfig
from puma_sim.plant import urdf_effort_limits
from puma_sim.simulation import PumaSimulation
import pytest

# The URDF's effort limits of the arm joints as Pinocchio reads them (a reader of its own).
PEAK_TORQUE = pin.buildModelFromUrdf(URDF).effortLimit[:6].copy()


def test_urdf_limits_are_the_peak_torques(make_sim, model):
    sim = make_sim(environment={})
    assert np.array_equal(sim.torque_limits, PEAK_TORQUE)
    assert np.array_equal(sim.torque_limits, model.arm.effortLimit)
    assert np.array_equal(urdf_effort_limits(URDF, ROBOT.arm_joints), PEAK_TORQUE)


@pytest.mark.parametrize('limit', ['<limit lower="{lower}" upper="{upper}" velocity="2.40"/>',
                                   '<limit lower="{lower}" upper="{upper}" effort="0" '
                                   'velocity="2.40"/>'])
def test_a_urdf_without_effort_limits_is_refused_naming_the_joint(tmp_path, limit):
    """No fallback: without <limit effort=...> on joint3 there is no peak torque to saturate at."""
    text = Path(URDF).read_text()
    joint3 = re.search(r'<joint name="joint3".*?</joint>', text, re.S).group(0)
    old = re.search(r'<limit [^>]*/>', joint3).group(0)
    bounds = dict(re.findall(r'(lower|upper)="([^"]*)"', old))
    broken = text.replace(joint3, joint3.replace(old, limit.format(**bounds)))
    path = tmp_path / 'puma560.urdf'
    path.write_text(broken)
    with pytest.raises(ValueError, match=r"joint 'joint3' has no effort limit"):
        urdf_effort_limits(str(path), ROBOT.arm_joints)
    with pytest.raises(ValueError, match=r"joint 'joint3' has no effort limit"):
        PumaSimulation(SimulationConfig(urdf_path=str(path), environment={}))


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
