"""The simulated arm obeys the rigid-body model: one step, energy, gravity compensation."""

import numpy as np
import pinocchio as pin
import pytest

# Start at the upright equilibrium (g(q) = 0 for joints 2, 3, 5) with these velocities: the
# arm falls over and swings (kinetic energy up to 11 J) but stays 0.08 rad inside every
# joint limit for one second (a limit stop is an inelastic impact and would dissipate).
Q_UPRIGHT = np.array([0.0, 1.54456244, -1.51294437, 0.0, -0.03161807, 0.0])
QD_SPIN = np.array([0.3, 0.03, 0.0, 0.3, 0.0, 1.0])


def total_energy(sim, model):
    """Kinetic + gravity potential (9-dof Pinocchio model) + load-cell springs, J."""
    q, qd = sim.joint_state()
    delta = sim.load_cell_deflection()
    x = np.r_[q, delta]
    v = np.r_[qd, sim.load_cell_velocity()]
    kinetic = pin.computeKineticEnergy(model.full, model.full_data, x, v)
    potential = pin.computePotentialEnergy(model.full, model.full_data, x)
    return kinetic + potential + 0.5 * sim.k_s * float(delta @ delta), kinetic


def test_one_physics_step_is_forward_dynamics(make_sim, model):
    """
    From rest, one physics step gives qd = dt * ABA(q, 0, tau) (semi-implicit Euler).

    Checks the torque path (no hidden motors or damping): 1e-9 relative, i.e. solver and
    rounding only.
    """
    sim = make_sim(environment={}, control_period=0.0005)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(sim.joint_lower + 0.3, sim.joint_upper - 0.3)
        tau = rng.uniform(-0.5, 0.5, 6) * sim.torque_limits
        sim.reset(q)
        sim.step(tau)
        qdd = pin.aba(model.full, model.full_data, np.r_[q, 0, 0, 0], np.zeros(9),
                      np.r_[tau, 0, 0, 0])
        _, qd = sim.joint_state()
        assert np.abs(qd - sim.physics_dt * qdd[:6]).max() <= 1e-9 * np.abs(
            sim.physics_dt * qdd).max()


def free_motion_energy_drift(make_sim, model, physics_dt):
    sim = make_sim(environment={}, physics_dt=physics_dt, load_cell_damping_ratio=0.0)
    sim.reset(Q_UPRIGHT, QD_SPIN)
    e0, _ = total_energy(sim, model)
    drift, kinetic_max = 0.0, 0.0
    for _ in range(200):                                  # 1 s
        sim.step(np.zeros(6))
        e, kinetic = total_energy(sim, model)
        drift = max(drift, abs(e - e0))
        kinetic_max = max(kinetic_max, kinetic)
        q, _ = sim.joint_state()
        assert np.all(q > sim.joint_lower + 0.02) and np.all(q < sim.joint_upper - 0.02)
    return drift, kinetic_max


def test_energy_drift_is_first_order_in_dt(make_sim, model):
    """
    Zero torque, no friction, undamped load cells: energy is conserved up to O(dt).

    PyBullet integrates with semi-implicit Euler, whose energy error is first order in dt.
    Measured at dt = 0.5 ms: 1.0e-2 J while the kinetic energy rises from 0.1 to 11 J
    (9e-4 of it). Bound: 2e-3 of the peak kinetic energy; and halving dt must halve the
    drift (ratio 0.4 to 0.6, measured 0.50): a modelling leak (damping, motors, limit
    stops) would not shrink with dt.
    """
    drift, kinetic_max = free_motion_energy_drift(make_sim, model, 0.0005)
    assert kinetic_max > 5.0          # the arm really moved (it falls from upright)
    assert drift < 2e-3 * kinetic_max
    drift_half, _ = free_motion_energy_drift(make_sim, model, 0.00025)
    assert 0.4 < drift_half / drift < 0.6


def test_gravity_compensation_holds_the_arm(make_sim, model):
    """
    Gravity compensation g(q) (Pinocchio, cells locked) keeps the tip within 1 mm for 1 s.

    The controller's model lumps the cells' mass on link6 at zero deflection; the cells
    sag by m g / k_s = 4 um, so the model error is tiny and the drift is far below 1 mm.
    """
    sim = make_sim(environment={})
    p0 = sim.tip_pose().position
    for _ in range(200):
        q, _ = sim.joint_state()
        sim.step(model.gravity(q))
    assert np.linalg.norm(sim.tip_pose().position - p0) < 1e-3
    assert sim.time == pytest.approx(1.0)


def test_zero_order_hold_and_time(make_sim):
    sim = make_sim(environment={})
    assert sim.substeps == 10 and sim.control_period == 0.005 and sim.physics_dt == 0.0005
    for _ in range(3):
        sim.step(np.zeros(6))
    assert sim.steps == 3 and sim.time == pytest.approx(0.015)
    sim.reset()
    assert sim.time == 0.0


def test_simulations_are_independent(make_sim, model):
    """Two simulations in one process have separate physics clients and states."""
    a = make_sim(environment={})
    b = make_sim(environment={})
    assert a.client_id != b.client_id
    qa0, _ = a.joint_state()
    for _ in range(20):
        a.step(np.zeros(6))                  # a falls under gravity
        q, _ = b.joint_state()
        b.step(model.gravity(q))             # b is held
    qa, _ = a.joint_state()
    qb, _ = b.joint_state()
    assert np.abs(qa - qa0).max() > 1e-2
    assert np.abs(qb - qa0).max() < 1e-5
