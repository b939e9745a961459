"""
PyBullet (the plant) and Pinocchio (the controller's model) agree on the same URDF.

Both evaluate M(q) (CRBA), g(q) (RNEA with q_dot = q_ddot = 0) and forward kinematics
exactly, in double precision, from the same numbers. The only legitimate difference is
rounding (about 1e-15 relative). The tolerance 1e-9 relative to the largest entry is
six orders above that, and far below what any parameter difference produces: the two
URDF problems this file guards against (PyBullet's 1 kg for the massless finger_contact,
and its zeroed link3 inertia) each change M or g by more than 1e-2 relative.
"""

from conftest import ROBOT
import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

RTOL = 1e-9


def random_configurations(sim, n=10, seed=1):
    """Return n seeded configurations: arm within its limits, load cells within +/- 1 mm."""
    rng = np.random.default_rng(seed)
    arm = rng.uniform(sim.joint_lower, sim.joint_upper, size=(n, 6))
    cells = rng.uniform(-1e-3, 1e-3, size=(n, 3))
    return np.hstack([arm, cells])


@pytest.fixture
def sim(make_sim):
    return make_sim(environment={})


def test_gravity_is_pinocchios(sim, model):
    gravity = p.getPhysicsEngineParameters(physicsClientId=sim.client_id)
    pin_g = model.full.gravity.linear
    assert np.allclose(pin_g, [0.0, 0.0, -9.81])
    assert (gravity['gravityAccelerationX'], gravity['gravityAccelerationY'],
            gravity['gravityAccelerationZ']) == tuple(pin_g)


def test_urdf_fixes_are_reported(sim):
    """The two PyBullet import problems of this URDF are found and repaired."""
    fixes = '\n'.join(sim.urdf_fixes)
    assert 'finger_contact' in fixes and 'link3' in fixes, fixes
    info = p.getDynamicsInfo(sim.robot_id, sim.contact_idx, physicsClientId=sim.client_id)
    assert info[0] == 0.0
    info = p.getDynamicsInfo(sim.robot_id, sim.joint_index['joint3'],
                             physicsClientId=sim.client_id)
    assert info[2] == pytest.approx((0.066, 0.086, 0.0125), abs=1e-15)


def test_mass_matrix(sim, model):
    for q in random_configurations(sim):
        m_bullet = np.array(p.calculateMassMatrix(sim.robot_id, q.tolist(),
                                                  physicsClientId=sim.client_id))
        m_full = pin.crba(model.full, model.full_data, q)
        m_full = np.triu(m_full) + np.triu(m_full, 1).T
        scale = np.abs(m_full).max()
        assert np.abs(m_bullet - m_full).max() <= RTOL * scale
        # With the cells at zero the arm block is the locked-cell (controller) model.
        q0 = q.copy()
        q0[6:] = 0.0
        m0 = np.array(p.calculateMassMatrix(sim.robot_id, q0.tolist(),
                                            physicsClientId=sim.client_id))
        assert np.abs(m0[:6, :6] - model.mass(q0[:6])).max() <= RTOL * scale


def test_gravity_torques(sim, model):
    zeros = [0.0] * 9
    for q in random_configurations(sim):
        g_bullet = np.array(p.calculateInverseDynamics(sim.robot_id, q.tolist(), zeros, zeros,
                                                       physicsClientId=sim.client_id))
        g_full = pin.computeGeneralizedGravity(model.full, model.full_data, q)
        assert np.abs(g_bullet - g_full).max() <= RTOL * np.abs(g_full).max()
        q0 = q.copy()
        q0[6:] = 0.0
        g0 = np.array(p.calculateInverseDynamics(sim.robot_id, q0.tolist(), zeros, zeros,
                                                 physicsClientId=sim.client_id))
        assert np.abs(g0[:6] - model.gravity(q0[:6])).max() <= RTOL * np.abs(g0).max()


def test_contact_frame_pose(sim, model):
    """finger_contact from PyBullet's link state = Pinocchio's frame placement (1e-12 m)."""
    fid = model.full.getFrameId('finger_contact')
    for q in random_configurations(sim):
        for j, qj in zip(sim.movable_idx, q):
            p.resetJointState(sim.robot_id, j, float(qj), 0.0, physicsClientId=sim.client_id)
        pose = sim.tip_pose()
        pin.framesForwardKinematics(model.full, model.full_data, q)
        expected = model.full_data.oMf[fid]
        assert np.abs(pose.position - expected.translation).max() < 1e-12
        assert np.abs(pose.rotation - expected.rotation).max() < 1e-12
        # The finger frame (load-cell axes) has the contact frame's orientation.
        assert np.abs(sim.finger_rotation() - expected.rotation).max() < 1e-12


def test_home_configuration(sim, model):
    """q_home puts finger_contact at (0.55, -0.15, 0.30) pointing straight down."""
    pose = sim.tip_pose()
    # 0.1 mm: q_home is given to 4 decimals (1e-4 rad at up to 1 m lever arms).
    assert pose.position == pytest.approx([0.55, -0.15, 0.30], abs=1e-4)
    assert np.abs(pose.rotation - np.diag([1.0, -1.0, -1.0])).max() < 1e-4
    assert np.allclose(model.contact_pose(sim.joint_state()[0]).translation, pose.position,
                       atol=1e-12)


def test_load_cell_joints(sim):
    assert [sim.joint_index[n] for n in ROBOT.load_cell_joints] == sim.cell_idx
    # Sprung masses from the URDF: x carries cell_x + cell_y + tip, y: cell_y + tip, z: tip.
    assert sim.load_cell_mass == pytest.approx([0.024, 0.022, 0.020], abs=1e-12)
    assert sim.tool_mass == pytest.approx(0.424, abs=1e-12)
