"""
Shared fixtures: the Pinocchio models of the same URDF and a small test controller.

The controller here exists only to put the simulated arm into known states (hold still,
press with a known force, slide); it is not the COSMOS controller (src/cosmos_control).
"""

import os

from cosmos_description import load_robot
import numpy as np
import pinocchio as pin
from puma_sim.backends import plant_class
from puma_sim.config import SimulationConfig
from puma_sim.simulation import PumaSimulation
import pytest

ROBOT = load_robot()        # the robot description: the one source of the PUMA's facts
URDF = ROBOT.urdf_path
R_DOWN = np.diag([1.0, -1.0, -1.0])     # finger pointing straight down (R0 <- finger)
TABLE_TOP = 0.25


class Model:
    """Pinocchio models: `full` (9 dof: arm + load cells) and `arm` (cells locked at 0)."""

    def __init__(self, urdf: str):
        self.full = pin.buildModelFromUrdf(urdf)
        self.full_data = self.full.createData()
        locked = [self.full.getJointId(n) for n in ROBOT.load_cell_joints]
        self.arm = pin.buildReducedModel(self.full, locked, pin.neutral(self.full))
        self.data = self.arm.createData()
        self.contact = self.arm.getFrameId(ROBOT.contact_frame)

    def gravity(self, q):
        return pin.computeGeneralizedGravity(self.arm, self.data, np.asarray(q)).copy()

    def mass(self, q):
        m = pin.crba(self.arm, self.data, np.asarray(q))
        return np.triu(m) + np.triu(m, 1).T

    def jacobian(self, q):
        """6x6 frame Jacobian of finger_contact, LOCAL_WORLD_ALIGNED (v in R0, w in R0)."""
        return pin.computeFrameJacobian(self.arm, self.data, np.asarray(q), self.contact,
                                        pin.LOCAL_WORLD_ALIGNED).copy()

    def contact_pose(self, q) -> pin.SE3:
        pin.framesForwardKinematics(self.arm, self.data, np.asarray(q))
        return self.data.oMf[self.contact].copy()

    def ik(self, position, rotation=R_DOWN, q0=ROBOT.home_q):
        """Joint angles putting finger_contact at (position, rotation); Newton on log6."""
        q = np.array(q0, dtype=float)
        target = pin.SE3(np.asarray(rotation, float), np.asarray(position, float))
        for _ in range(100):
            err = pin.log6(self.contact_pose(q).actInv(target)).vector
            if np.linalg.norm(err) < 1e-12:
                break
            jac = pin.computeFrameJacobian(self.arm, self.data, q, self.contact, pin.LOCAL)
            q = q + np.linalg.solve(jac, err)
        assert np.linalg.norm(err) < 1e-10, f'IK did not converge for {position}'
        return q

    def osc_torque(self, q, qd, p_des, force_R0=(0.0, 0.0, 0.0), kp=(400.0, 400.0, 0.0),
                   kv=40.0, kp_rot=400.0, kv_rot=40.0, r_des=R_DOWN):
        """
        Operational-space PD (Lambda-weighted, eq. 14 without b) plus a force feedforward.

        Position gains kp along x0, y0, z0 (0: that axis is force-driven), orientation held
        at r_des; force_R0 is the force the tip should apply to the environment.
        """
        jac = self.jacobian(q)
        mass = self.mass(q)
        lam = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
        pose = self.contact_pose(q)
        v = jac @ qd
        e_pos = np.asarray(p_des) - pose.translation
        e_rot = pin.log3(np.asarray(r_des) @ pose.rotation.T)
        f_star = np.r_[np.asarray(kp) * e_pos - kv * v[:3], kp_rot * e_rot - kv_rot * v[3:]]
        wrench = lam @ f_star + np.r_[np.asarray(force_R0, float), 0.0, 0.0, 0.0]
        return jac.T @ wrench + self.gravity(q)


@pytest.fixture(scope='session')
def model() -> Model:
    return Model(URDF)


def _plant_factory(plant_class):
    """Yield a factory of ``plant_class`` simulations, all closed after the test."""
    sims = []

    def factory(**kwargs):
        sim = plant_class(SimulationConfig(**kwargs))
        sims.append(sim)
        return sim

    yield factory
    for sim in sims:
        sim.close()


@pytest.fixture
def make_sim():
    """Return a factory of PyBullet simulations that are all closed after the test."""
    yield from _plant_factory(PumaSimulation)


@pytest.fixture
def make_mujoco():
    """Return a factory of MuJoCo simulations that are all closed after the test."""
    # plant_class imports mujoco here, when a test asks for the MuJoCo plant (backends)
    yield from _plant_factory(plant_class('mujoco'))


@pytest.fixture(params=['pybullet', 'mujoco'])
def make_plant(request):
    """Return the factory of each backend in turn (a test that holds for both plants)."""
    return request.getfixturevalue('make_sim' if request.param == 'pybullet' else 'make_mujoco')


def pytest_report_header(config):
    return f'puma_sim URDF: {URDF} (exists: {os.path.isfile(URDF)})'
