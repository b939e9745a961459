"""
The force loop of eq. 17 + 22 on the whole arm, in contact with a spring (finger + surface).

Pinocchio forward dynamics with the contact force as an external force at the contact
point. Along the force direction the closed loop is exactly second order with the
EFFECTIVE mass 1/(u^T Lambda0^-1 u), not eq. 20's u^T Lambda0 u (gain_design docstring):
this test shows the closed-form prediction with the effective mass matches the arm, and
that gains designed with eq. 20's m_zf give a different, under-damped loop.
"""

from cosmos_control import (
    active_force_command,
    b_tilde,
    BlockGains,
    closed_loop_parameters,
    damping_command,
    effective_mass,
    EndEffectorState,
    force_frame_from_normal,
    force_loop_gains,
    force_step_response,
    k_zf,
    m_zf,
    Mode,
    motion_command,
    TaskReference,
    TaskSpecification,
    unified_torque,
)
import numpy as np
import pinocchio as pin
import pytest

Q_START = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])
NORMAL = np.array([0.0, 0.0, -1.0])  # the finger presses down on a table
K = k_zf(2e4, 1e5)                   # sensor 20 kN/m in series with the surface, N/m
F_0, F_1 = 5.0, 15.0                 # N, force step
DT, DURATION = 2e-5, 0.03


def simulate_force_step(osm, k_f, k_vf):
    """Start at rest pressing F_0, command F_1; return (t, force applied to the surface)."""
    model = osm.model
    data = model.createData()
    frame = model.frames[osm.frame_id]
    q, qd = Q_START.copy(), np.zeros(6)
    c = osm.compute(q)
    surface = c.position - (F_0 / K) * NORMAL  # spring compressed by F_0 / K at t = 0
    p_d, R_d = c.position.copy(), c.rotation.copy()
    spec = TaskSpecification.from_flags(R_f=force_frame_from_normal(NORMAL), sigma_f=(1, 1, 0))
    F_d = np.r_[F_1 * NORMAL, 0.0, 0.0, 0.0]
    reference = TaskReference(Mode.CONTACT, spec.Omega, spec.Omega_tilde, p_d, R_d, F_d=F_d)
    # eq. 9 with 400 1/s^2, 40 1/s on all six rows; the force gains on all six
    gains = BlockGains(k_p=400.0, k_v=40.0, K_f=k_f, K_vf=k_vf, K_fdot=0.0)
    steps = int(round(DURATION / DT))
    forces = np.empty(steps)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for i in range(steps):
        c = osm.compute(q)
        f_applied = K * max((c.position - surface) @ NORMAL, 0.0) * NORMAL
        forces[i] = f_applied @ NORMAL
        twist = c.J0 @ qd
        state = EndEffectorState(c.position, c.rotation, twist, F_s=np.r_[f_applied, 0, 0, 0])
        F_m_star = motion_command(reference, state, gains)
        F_a_star = active_force_command(reference, state, gains)
        F_s_star = damping_command(state, gains)
        tau = unified_torque(c, spec.Omega, spec.Omega_tilde, F_m_star, F_a_star, F_s_star,
                             b_tilde(c, qd), c.g)
        # the surface pushes back on the finger: -f_applied at the contact point
        fext[frame.parentJoint] = frame.placement.act(
            pin.Force(c.rotation.T @ -f_applied, np.zeros(3)))
        qdd = pin.aba(model, data, q, qd, tau, fext)
        qd = qd + DT * qdd
        q = pin.integrate(model, q, DT * qd)
    return np.arange(steps) * DT, forces


@pytest.fixture(scope='module')
def masses(osm):
    c = osm.compute(Q_START)
    return m_zf(c.Lambda0, NORMAL), effective_mass(c.Lambda0_inv, NORMAL)


def test_force_loop_follows_the_effective_mass_model(osm, masses):
    """
    Gains designed with the effective mass: omega_n = 500 rad/s, zeta = 0.7.

    Tolerance 2 % of the 10 N step: semi-implicit Euler at omega_n dt = 0.01 contributes
    ~0.5 %, the configuration (hence the mass) drifts by a few micrometres.
    """
    _, m_eff = masses
    k_f, k_vf = force_loop_gains(m_eff, K, 500.0, 0.7)
    t, forces = simulate_force_step(osm, k_f, k_vf)
    prediction = force_step_response(t, F_1, 500.0, 0.7, f_0=F_0)
    assert np.abs(forces - prediction).max() < 0.02 * (F_1 - F_0)
    assert forces[-1] == pytest.approx(F_1, abs=0.01)


def test_eq_20_mass_mispredicts_the_loop(osm, masses):
    """
    Gains designed with eq. 20's m_zf (18 ms rise time, zeta = 1, as in the paper).

    The arm follows the effective-mass loop (fast, zeta ~ 0.25, ~45 % overshoot), not the
    designed critically damped one.
    """
    m_eq20, m_eff = masses
    assert m_eq20 > 10.0 * m_eff  # 3.35 kg vs 0.20 kg at this configuration
    omega_design = 186.55  # rad/s: 18 ms 10-90 % rise at zeta = 1
    k_f, k_vf = force_loop_gains(m_eq20, K, omega_design, 1.0)
    t, forces = simulate_force_step(osm, k_f, k_vf)
    designed = force_step_response(t, F_1, omega_design, 1.0, f_0=F_0)
    omega_real, zeta_real = closed_loop_parameters(m_eff, K, k_f, k_vf)
    actual = force_step_response(t, F_1, omega_real, zeta_real, f_0=F_0)
    assert zeta_real < 0.3
    assert np.abs(forces - actual).max() < 0.02 * (F_1 - F_0)
    assert np.abs(forces - designed).max() > 0.5 * (F_1 - F_0)
    assert forces.max() > F_1 + 0.3 * (F_1 - F_0)  # the designed loop would not overshoot
