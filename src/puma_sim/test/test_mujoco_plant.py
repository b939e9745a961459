"""
The MuJoCo plant (puma_sim.mujoco_plant.MujocoSimulation) against PyBullet and Pinocchio.

Free motion, contact at rest, rotor inertia, sensor signs and the rotor_inertia checks.
No ROS. Both plants integrate with semi-implicit Euler at physics_dt = 0.5 ms.
"""

import math

from conftest import R_DOWN, ROBOT, TABLE_TOP, URDF
import mujoco
import numpy as np
import pinocchio as pin
from puma_sim.config import default_environment, SimulationConfig
from puma_sim.mujoco_plant import FRICTION_IMPEDANCE, MujocoSimulation
from puma_sim.simulation import PumaSimulation
import pybullet as p
import pytest

G = 9.81
# Joint-side reflected rotor inertias G^2 J_m of the PUMA 560 (kg m^2, the robot
# description's): large against M(q) on joints 2 and 4-6.
ROTORS = tuple(ROBOT.rotor_inertia.tolist())


def settle(sim, model, steps, p_des, force_R0):
    for _ in range(steps):
        q, qd = sim.joint_state()
        sim.step(model.osc_torque(q, qd, p_des, force_R0))


# ---------------------------------------------------------------------- 1. free motion
class Reference:
    """The 9-dof Pinocchio model (arm + sprung load cells), integrated like the plants."""

    def __init__(self, sim, armature=None):
        self.model = pin.buildModelFromUrdf(URDF)
        if armature is not None:
            self.model.armature = np.r_[np.asarray(armature, float), 0.0, 0.0, 0.0]
        self.data = self.model.createData()
        self.k_s, self.c_s = sim.k_s, np.asarray(sim.c_s)

    def accel(self, q, v, tau_arm):
        tau = np.r_[tau_arm, -self.k_s * q[6:] - self.c_s * v[6:]]
        return pin.aba(self.model, self.data, q, v, tau)

    def run(self, q0, torque, h, steps, scheme):
        """Hold torque(q_arm, k) per 5 ms control step; `steps` control steps of h each."""
        sub = int(round(0.005 / h))
        q, v = np.r_[q0, 0.0, 0.0, 0.0], np.zeros(9)
        out = []
        for k in range(steps):
            tau = torque(q[:6], k)
            for _ in range(sub):
                if scheme == 'euler':                  # semi-implicit: v first, then q
                    v = v + h * self.accel(q, v, tau)
                    q = q + h * v
                else:                                  # classical RK4
                    k1q, k1v = v, self.accel(q, v, tau)
                    k2q, k2v = v + 0.5 * h * k1v, self.accel(
                        q + 0.5 * h * k1q, v + 0.5 * h * k1v, tau)
                    k3q, k3v = v + 0.5 * h * k2v, self.accel(
                        q + 0.5 * h * k2q, v + 0.5 * h * k2v, tau)
                    k4q, k4v = v + h * k3v, self.accel(q + h * k3q, v + h * k3v, tau)
                    q = q + h / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
                    v = v + h / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
            out.append(q[:6].copy())
        return np.array(out)


@pytest.mark.parametrize('q0', [ROBOT.home_q, (0.3, 0.2, -2.6, 0.4, -0.8, 2.0),
                                (-0.5, 0.9, -2.9, -0.6, 0.6, 3.6)])
def test_free_motion_agrees_with_pybullet(make_sim, make_mujoco, model, q0):
    """
    1 s under gravity compensation plus a sinusoid: MuJoCo and PyBullet agree.

    The torque, held over each 5 ms control step, is g(q_k) (Pinocchio, cells locked) plus
    0.3 M_ii(q0) sin(2 pi t_k) per joint (up to 1 rad of motion, inside the joint limits:
    checked, so that no limit constraint acts and the two plants see the same ODE). Both
    plants step semi-implicit Euler at h = 0.5 ms (global error O(h)), so each differs
    from the exact trajectory by e_E, the error of that scheme at h. e_E is measured independently:
    Pinocchio's ABA on the 9-dof model (load cells sprung as in the plants), stepped by the
    same semi-implicit Euler at h, against a classical RK4 at h / 10 (its own error is
    O(h^4), 1e-4 of e_E and below). A plant whose model or integrator differed would leave
    that envelope; the bound on the difference of the two plants is then the sum of their
    errors, 2 e_E, with a factor 1.5 for the difference of the torque sequences (each
    plant's g(q_k) is evaluated at its own state) and 1e-9 rad for rounding.
    """
    q0 = np.asarray(q0, dtype=float)
    amp = 0.3 * np.diag(model.mass(q0))

    def torque(q, k):
        return model.gravity(q) + amp * math.sin(2.0 * math.pi * 0.005 * k)

    steps = 200
    runs = {}
    for name, sim in (('pybullet', make_sim(environment={})),
                      ('mujoco', make_mujoco(environment={}))):
        sim.reset(q0)
        traj = []
        for k in range(steps):
            sim.step(torque(sim.joint_state()[0], k))
            traj.append(sim.joint_state()[0])
        runs[name] = np.array(traj)
        margin = np.minimum(runs[name] - sim.joint_lower, sim.joint_upper - runs[name])
        assert margin.min() > 0.05, name
    ref = Reference(sim)
    exact = ref.run(q0, torque, 0.5e-4, steps, 'rk4')
    euler = ref.run(q0, torque, 0.5e-3, steps, 'euler')
    e_euler = np.abs(euler - exact).max()
    assert 1e-7 < e_euler < 0.05                    # the scheme's O(h) error is visible
    bound = 1.5 * e_euler + 1e-9
    for name in runs:
        assert np.abs(runs[name] - exact).max() < bound, name
    diff = np.abs(runs['mujoco'] - runs['pybullet']).max()
    assert diff < 2.0 * bound
    # Both are in fact the same scheme as Pinocchio's Euler above, to rounding and solver
    # residuals: 1e-7 rad over 1 s (the difference is reported by -s).
    assert np.abs(runs['mujoco'] - euler).max() < 1e-7
    print(f'q0 {q0}: e_euler {e_euler:.3g} rad, |mujoco - pybullet| {diff:.3g} rad, '
          f'|mujoco - euler| {np.abs(runs["mujoco"] - euler).max():.3g} rad')


# ---------------------------------------------------------------------- 2. contact at rest
@pytest.mark.parametrize('press', [5.0, 20.0])
def test_pressing_on_the_table_both_backends(make_sim, make_mujoco, model, press):
    """
    Press on the table with `press` N: both give the true force and the load-cell reading.

    As test_sensors.test_pressing_on_the_table: after 0.5 s the tip is static, the contact
    carries `press` (tolerance 1e-3 relative + 15 mN, from the residual motion) and the z
    cell reads -press + 0.196 N (the tip's weight). The contact models differ (PyBullet:
    implicit ERP/CFM spring-damper with a 10 um resting slop; MuJoCo: solref/solimp soft
    contact, exactly k_e times the penetration at rest, with a virtual normal mass m_v
    while moving), but at rest both are k_e springs, so they agree within the sum of their
    tolerances; MuJoCo's normal force is k_e times its penetration to within c_e |v_n|
    plus m_v |a_n| of the residual motion (bounded by 2 % here: 1 mm/s would be 0.5 N).
    """
    target = np.array([0.55, -0.15, TABLE_TOP])
    q0 = model.ik(target + [0.0, 0.0, 0.002])
    tol = 1e-3 * press + 0.015
    results = {}
    for name, sim in (('pybullet', make_sim()), ('mujoco', make_mujoco())):
        sim.reset(q0)
        settle(sim, model, 100, target, [0.0, 0.0, -press])
        assert sim.in_contact(), name
        r = sim.load_cell_readings()
        truth = sim.contact_wrench_true()
        assert r[2] == pytest.approx(-press + 0.02 * G, abs=tol), name
        assert truth[2] == pytest.approx(-press, abs=tol), name
        assert np.abs(truth[3:]).max() < 1e-3, name
        rot = sim.finger_rotation()
        applied_finger = -(r - sim.load_cell_mass * (rot.T @ [0.0, 0.0, -G]))
        assert applied_finger == pytest.approx(rot.T @ truth[:3], abs=2e-3), name
        results[name] = (r, truth)
    assert results['mujoco'][0] == pytest.approx(results['pybullet'][0], abs=2 * tol)
    assert results['mujoco'][1][:3] == pytest.approx(results['pybullet'][1][:3], abs=2 * tol)
    # MuJoCo: the normal force is k_e times the penetration (no slop).
    contact = sim.data.contact[0]
    assert -truth[2] == pytest.approx(1e5 * -contact.dist, rel=0.02)


def test_contact_parameters_follow_the_derivation(make_mujoco):
    """Each body's solref / solimp: k = k_e (1 - d) A^, b = c_e (1 - d) A^, m_v > 0."""
    sim = make_mujoco()
    inv = sim.contact_inv_weight
    for name, g in sim.environment_ids.items():
        spec = sim.config.environment[name]
        d = sim.model.geom_solimp[g][0]
        assert 0.0 < d < 1.0
        assert sim.model.geom_solref[g] == pytest.approx(
            [-spec.stiffness * (1 - d) * inv, -spec.damping * (1 - d) * inv], rel=1e-12)
        m_v = sim.contact_virtual_mass[name]
        assert d == pytest.approx(m_v * inv / (1 + m_v * inv), rel=1e-12)


# ---------------------------------------------------------------------- 3. rotor inertia
@pytest.mark.parametrize('q0', [ROBOT.home_q, (0.3, 0.2, -2.6, 0.4, -0.8, 2.0)])
def test_rotor_inertia_is_armature(make_mujoco, q0):
    """
    From rest, one physics step: qd / h = (M(q) + diag(rotor_inertia))^-1 (tau - g(q)).

    One control step of one physics step (control_period = physics_dt): semi-implicit
    Euler gives qd_1 = h a(q0, 0) exactly, so the comparison is to rounding (1e-9
    relative); the cells start undeflected and add nothing. The expected value is
    Pinocchio's ABA on the 9-dof model with model.armature set, and it differs from the
    rotor-free one by far more than the tolerance.
    """
    q0 = np.asarray(q0, dtype=float)
    tau = np.array([20.0, -30.0, 10.0, 2.0, -1.5, 1.0])
    h = 0.0005
    sim = make_mujoco(environment={}, physics_dt=h, control_period=h, rotor_inertia=ROTORS)
    sim.reset(q0)
    sim.step(tau)
    measured = sim.joint_state()[1] / h
    ref = Reference(sim, armature=ROTORS)
    q9 = np.r_[q0, 0.0, 0.0, 0.0]
    expected = ref.accel(q9, np.zeros(9), tau)[:6]
    assert measured == pytest.approx(expected, rel=1e-9, abs=1e-9)
    without = Reference(sim).accel(q9, np.zeros(9), tau)[:6]
    assert np.abs(without - expected).max() > 1e3 * 1e-9 * np.abs(expected).max()
    assert np.array_equal(sim.model.dof_armature[sim.arm_dof], ROTORS)


# ---------------------------------------------------------------------- 4. signs
def test_free_space_readings_are_the_sprung_weights(make_mujoco, model):
    """Finger down, held still: r = m_i g along each cell axis (as test_sensors)."""
    sim = make_mujoco(environment={})
    for _ in range(100):
        q, _ = sim.joint_state()
        sim.step(model.gravity(q))
    g_finger = sim.finger_rotation().T @ np.array([0.0, 0.0, -G])
    assert sim.load_cell_readings() == pytest.approx(sim.load_cell_mass * g_finger, abs=1e-4)
    assert sim.load_cell_readings()[2] == pytest.approx(0.02 * G, abs=1e-4)
    assert sim.finger_rotation() == pytest.approx(R_DOWN, abs=0.05)
    assert not sim.in_contact()
    assert not np.any(sim.contact_wrench_true())


def test_sliding_friction_sign(make_mujoco, model):
    """Sliding along +x0: the tip drags the table along +x0 by mu N (as test_sensors)."""
    sim = make_mujoco()
    start = np.array([0.50, -0.15, TABLE_TOP])
    sim.reset(model.ik(start + [0.0, 0.0, 0.001]))
    settle(sim, model, 60, start, [0.0, 0.0, -10.0])
    for k in range(80):
        q, qd = sim.joint_state()
        sim.step(model.osc_torque(q, qd, start + [0.1 * 0.005 * (k + 1), 0.0, 0.0],
                                  [0.0, 0.0, -10.0]))
    v, _ = sim.tip_velocity()
    assert v[0] > 0.05
    truth = sim.contact_wrench_true()
    normal, tangential = -truth[2], np.hypot(truth[0], truth[1])
    assert normal > 4.0
    # Elliptic cone, sliding: |f_t| = mu N to the solver's tolerance.
    assert tangential == pytest.approx(0.3 * normal, rel=1e-3)
    assert truth[:2] / tangential == pytest.approx(v[:2] / np.hypot(v[0], v[1]), abs=1e-2)
    rot = sim.finger_rotation()
    seen = sim.load_cell_readings() - sim.load_cell_mass * (rot.T @ [0.0, 0.0, -G])
    assert seen[0] < -0.9 * 0.3 * normal


@pytest.mark.parametrize('joint', [0, 3, 5])
def test_joint_friction_holds_below_breakaway(make_mujoco, model, joint):
    """
    90 % of the breakaway torque for 0.5 s: the frictionloss constraint holds it.

    The soft constraint lets the joint creep at v = tau (1 - d) A^ tc / 2 (module
    docstring; A^ = dof_invweight0, d = 0.9999, tc = 2 physics_dt): the test allows twice
    that over 0.5 s, and the creep stays below friction_stick_velocity, so the friction
    is the breakaway torque's, reported as -0.9 breakaway.
    """
    sim = make_mujoco(environment={}, friction_enabled=True)
    torque = 0.9 * ROBOT.friction['breakaway'][joint]
    extra = np.zeros(6)
    extra[joint] = torque
    q0, _ = sim.joint_state()
    for _ in range(100):
        sim.step(model.gravity(sim.joint_state()[0]) + extra)
    q, qd = sim.joint_state()
    creep = (torque * (1.0 - FRICTION_IMPEDANCE)
             * sim.model.dof_invweight0[joint] * 2.0 * sim.physics_dt / 2.0)
    assert creep < sim.config.friction_stick_velocity
    assert abs(qd[joint]) < 2.0 * creep
    assert abs(q[joint] - q0[joint]) < 2.0 * creep * 0.5
    assert sim.friction_torque()[joint] == pytest.approx(-torque, rel=1e-6)


@pytest.mark.parametrize('joint', [3, 5])
def test_joint_friction_moving_is_coulomb_plus_viscous(make_mujoco, model, joint):
    """1.1x breakaway for 0.1 s: the joint moves against Coulomb + viscous (as PyBullet)."""
    sim = make_mujoco(environment={}, friction_enabled=True)
    extra = np.zeros(6)
    extra[joint] = 1.1 * ROBOT.friction['breakaway'][joint]
    q0, _ = sim.joint_state()
    for _ in range(20):
        sim.step(model.gravity(sim.joint_state()[0]) + extra)
    q, qd = sim.joint_state()
    assert q[joint] - q0[joint] > 0.05 and qd[joint] > 0.0
    expected = -(ROBOT.friction['coulomb_positive'][joint]
                 + ROBOT.friction['viscous'][joint] * qd[joint])
    assert sim.friction_torque()[joint] == pytest.approx(expected, rel=1e-3)


def test_interface_matches_pybullet(make_mujoco):
    """Every public name of PumaSimulation (but the PyBullet ids) exists on the MuJoCo plant."""
    sim = make_mujoco()
    names = {n for n in dir(PumaSimulation) if not n.startswith('_')}
    assert not names - set(dir(sim))
    for attr in ('torque_limits', 'joint_lower', 'joint_upper', 'load_cell_mass', 'k_s',
                 'c_s', 'tool_mass', 'urdf_fixes', 'environment_ids', 'physics_dt',
                 'substeps', 'control_period', 'config'):
        assert hasattr(sim, attr), attr
    assert sim.torque_limits == pytest.approx([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    assert sim.step(np.full(6, 1e3)) == pytest.approx(sim.torque_limits)
    assert any(f.startswith('link3') for f in sim.urdf_fixes)


# ---------------------------------------------------------------------- 5. validation
@pytest.mark.parametrize('value, message', [
    ((0.1, 0.2, 0.3), 'must have 6 elements'),
    ((0.1, 0.2, math.nan, 0.0, 0.0, 0.0), 'must be finite'),
    ((0.1, -0.2, 0.0, 0.0, 0.0, 0.0), 'must be >= 0'),
    ('heavy', 'must be 6 numbers'),
])
def test_rotor_inertia_validation(value, message):
    with pytest.raises(ValueError, match=f'rotor_inertia = .*{message}'):
        SimulationConfig(rotor_inertia=value).validate()


def test_rotor_inertia_default_and_zero_are_accepted():
    SimulationConfig().validate()
    assert SimulationConfig().rotor_inertia is None
    SimulationConfig(rotor_inertia=(0.0,) * 6).validate()


def test_pybullet_refuses_rotors():
    with pytest.raises(ValueError, match=r'rotor_inertia = .*0\.784.*no joint armature'):
        PumaSimulation(SimulationConfig(environment={}, rotor_inertia=ROTORS))
    PumaSimulation(SimulationConfig(environment={}, rotor_inertia=(0.0,) * 6)).close()


def test_mujoco_refuses_gui():
    with pytest.raises(ValueError, match='gui = True'):
        MujocoSimulation(SimulationConfig(gui=True))


#: Ray offsets (m) from each body's top point, in x0 and y0: inside every body's top face
#: (the boxes are 0.3-0.4 m across, the cylinder 0.1 m wide and 0.3 m long) and clear of the
#: home tip, 5 cm above the table's top point.
RAY_OFFSETS = [(dx, dy) for dx in (-0.12, -0.05, 0.05, 0.12) for dy in (-0.03, 0.0, 0.03)]


def _ray_pybullet(sim, x, y):
    hit = p.rayTest([x, y, 2.0], [x, y, -1.0], physicsClientId=sim.client_id)[0]
    return hit[0], np.array(hit[3]), np.array(hit[4])


def _ray_mujoco(sim, x, y):
    geom, normal = np.full(1, -1, dtype=np.int32), np.zeros(3)
    start = np.array([x, y, 2.0])
    mujoco.mj_kinematics(sim.model, sim.data)     # the geoms' poses (derived, no state)
    distance = mujoco.mj_ray(sim.model, sim.data, start, np.array([0.0, 0.0, -1.0]), None,
                             True, -1, geom, normal)
    return int(geom[0]), start - np.array([0.0, 0.0, distance]), normal


@pytest.mark.parametrize('name', ['table', 'incline', 'cylinder'])
def test_environment_bodies_are_the_same_in_both_plants(make_sim, make_mujoco, name):
    """
    Rays down over each body hit the same surface, at the same point, with one normal.

    Both plants build the bodies from the same ObjectSpec (puma_sim.config) with their
    engine's primitives. Boxes agree to rounding; PyBullet's ray test on a cylinder is a
    convex cast with its collision margin, good to 2e-3 m (test_environment.py).
    """
    sim, mj = make_sim(), make_mujoco()
    top = default_environment()[name].top_point()
    tol = 2e-3 if name == 'cylinder' else 1e-9
    for dx, dy in RAY_OFFSETS:
        x, y = top[0] + dx, top[1] + dy
        body, point_pb, normal_pb = _ray_pybullet(sim, x, y)
        geom, point_mj, normal_mj = _ray_mujoco(mj, x, y)
        assert body == sim.environment_ids[name], (name, dx, dy)
        assert geom == mj.environment_ids[name], (name, dx, dy)
        assert point_mj == pytest.approx(point_pb, abs=tol), (name, dx, dy)
        assert normal_mj == pytest.approx(normal_pb, abs=max(tol, 1e-9) / 0.05), (name, dx, dy)
