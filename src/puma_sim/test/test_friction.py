"""
Joint friction: static breakaway holds, larger torques move the joint.

The arm is held by gravity compensation g(q) (Pinocchio) plus a test torque on one joint.
Joint 6 and joint 4 are tested because for them the table's Coulomb torque is below the
breakaway torque (0.30 vs 1.2 N m; 0.85 vs 1.3 N m), so a joint that breaks away keeps
moving. (For joints 1-3 the table lists Coulomb above breakaway: they stick-slip; see
test_stick_slip_of_joint1.)
"""

from conftest import ROBOT
import numpy as np
import pytest

# The robot description's friction (N m, N m s/rad), the values the plant uses.
BREAKAWAY_TORQUE = ROBOT.friction['breakaway']
COULOMB_POSITIVE = ROBOT.friction['coulomb_positive']
VISCOUS = ROBOT.friction['viscous']


def run(sim, model, joint, torque, steps=100):
    sim.reset()
    q0, _ = sim.joint_state()
    extra = np.zeros(6)
    extra[joint] = torque
    for _ in range(steps):
        q, _ = sim.joint_state()
        sim.step(model.gravity(q) + extra)
    q, qd = sim.joint_state()
    return q - q0, qd


@pytest.mark.parametrize('joint', [0, 3, 5])
def test_below_breakaway_does_not_move(make_sim, model, joint):
    """
    90 % of the breakaway torque for 0.5 s: the joint moves < 1e-6 rad.

    The friction motor is solved as a constraint (residual threshold 1e-14): the residual
    creep is 2e-7 rad in 0.5 s; with PyBullet's default threshold (1e-7) it was 3e-4.
    """
    sim = make_sim(environment={}, friction_enabled=True)
    dq, _ = run(sim, model, joint, 0.9 * BREAKAWAY_TORQUE[joint])
    assert abs(dq[joint]) < 1e-6
    assert np.abs(dq).max() < 1e-5
    # The friction motor holds the torque: it reports -0.9 breakaway on that joint.
    assert sim.friction_torque()[joint] == pytest.approx(-0.9 * BREAKAWAY_TORQUE[joint],
                                                         rel=1e-3)


@pytest.mark.parametrize('joint', [3, 5])
def test_above_breakaway_moves_against_coulomb_and_viscous(make_sim, model, joint):
    """1.1x breakaway: the joint moves; while moving the friction is Coulomb + viscous."""
    sim = make_sim(environment={}, friction_enabled=True)
    torque = 1.1 * BREAKAWAY_TORQUE[joint]
    dq, qd = run(sim, model, joint, torque, steps=20)
    assert dq[joint] > 0.05
    assert qd[joint] > 0.0
    expected = -(COULOMB_POSITIVE[joint] + VISCOUS[joint] * qd[joint])
    # Viscous part from the velocity at the start of the last physics step: 1e-3 relative.
    assert sim.friction_torque()[joint] == pytest.approx(expected, rel=1e-3)


def test_friction_off_moves_with_any_torque(make_sim, model):
    sim = make_sim(environment={})
    dq, _ = run(sim, model, 5, 0.5 * BREAKAWAY_TORQUE[5], steps=20)
    assert dq[5] > 0.05
    assert not np.any(sim.friction_torque())


def test_friction_scale(make_sim, model):
    """friction_scale 0.5 halves every value: 0.9 x the halved breakaway holds, 1.1 x moves."""
    sim = make_sim(environment={}, friction_enabled=True, friction_scale=0.5)
    dq, _ = run(sim, model, 5, 0.45 * BREAKAWAY_TORQUE[5])
    assert abs(dq[5]) < 1e-6
    dq, _ = run(sim, model, 5, 0.55 * BREAKAWAY_TORQUE[5], steps=20)
    assert dq[5] > 0.05


def test_stick_slip_of_joint1(make_sim, model):
    """
    Joint 1 at 1.5x breakaway stick-slips: it creeps by well under 1 mrad in 0.5 s.

    9.45 N m breaks it away, but its Coulomb torque is 24.7 N m, so it is stopped again
    at once; without friction it would turn by about 1 rad.
    """
    sim = make_sim(environment={}, friction_enabled=True)
    dq, _ = run(sim, model, 0, 1.5 * BREAKAWAY_TORQUE[0])
    assert 1e-5 < dq[0] < 1e-3
