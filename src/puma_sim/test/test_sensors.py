"""Finger load cells, force wrist and true contact force: values, frames and signs."""

import math

from conftest import R_DOWN, TABLE_TOP
import numpy as np
import pytest

G = 9.81


def settle(sim, model, steps, p_des, force_R0, **gains):
    for _ in range(steps):
        q, qd = sim.joint_state()
        sim.step(model.osc_torque(q, qd, p_des, force_R0, **gains))


def test_free_space_readings_are_the_sprung_weights(make_sim, model):
    """Finger down, held still: r = m_i g along each cell axis (tip weight on z only)."""
    sim = make_sim(environment={})
    for _ in range(100):
        q, _ = sim.joint_state()
        sim.step(model.gravity(q))
    g_finger = sim.finger_rotation().T @ np.array([0.0, 0.0, -G])
    # 1e-4 N: the arm is static to 1e-7 rad; what is left is the 250 Hz cell ringing
    # excited at reset, damped (zeta 0.5) to nothing within 0.5 s.
    assert sim.load_cell_readings() == pytest.approx(sim.load_cell_mass * g_finger, abs=1e-4)
    assert sim.load_cell_readings()[2] == pytest.approx(0.02 * G, abs=1e-4)   # +z_f is down
    assert not sim.in_contact()
    assert not np.any(sim.contact_wrench_true())


@pytest.mark.parametrize('press', [5.0, 20.0])
def test_pressing_on_the_table(make_sim, model, press):
    """
    Press down with `press` N: r = k_s delta = -press (plus the tip weight) after settling.

    The arm presses with the feedforward J^T f, f = (0, 0, -press) in R0, its x, y and
    orientation held by a PD, z free. After 0.5 s (the arm-on-springs mode, about 15 Hz,
    is damped by kv) the tip is static: the z cell carries the contact force and the
    20 g tip's weight, so r_z = -press + 0.196 N (z_f points down, the environment pushes
    up). Tolerances: 1e-3 relative + 5 mN, from the remaining velocity and the model's
    use of the undeflected cell geometry (0.1 to 0.4 mm deflection).
    """
    sim = make_sim()
    target = np.array([0.55, -0.15, TABLE_TOP])
    sim.reset(model.ik(target + [0.0, 0.0, 0.002]))
    settle(sim, model, 100, target, [0.0, 0.0, -press])
    r = sim.load_cell_readings()
    tol = 1e-3 * press + 0.015
    assert sim.in_contact()
    assert r[2] == pytest.approx(-press + 0.02 * G, abs=tol)
    assert r[2] == pytest.approx(sim.k_s * sim.load_cell_deflection()[2], abs=1e-12)
    # The PD holding x and y leaves a small lateral force that static friction carries
    # (0.03 N at 5 N); the cells see exactly what the contact transmits. The force the
    # finger applies to the environment is -r (finger axes) once the sprung weights
    # m_i g are taken out; 2 mN covers the 2 mrad tilt of the finger.
    rot = sim.finger_rotation()
    truth = sim.contact_wrench_true()
    g_finger = rot.T @ np.array([0.0, 0.0, -G])
    applied_finger = -(r - sim.load_cell_mass * g_finger)
    assert applied_finger == pytest.approx(rot.T @ truth[:3], abs=2e-3)
    assert truth[:3] == pytest.approx([0.0, 0.0, -press], abs=tol + 0.1 * 0.3 * press)
    assert truth[2] == pytest.approx(-press, abs=tol)
    # Contact moment about the contact point: tiny (contact point 10 um below the frame).
    assert np.abs(truth[3:]).max() < 1e-3
    # Penetration = press / k_e (PyBullet's implicit spring-damper contact) plus PyBullet's
    # ~10 um resting slop; the tip is on the table within 50 um.
    penetration = TABLE_TOP - sim.tip_pose().position[2]
    assert press / 1e5 < penetration < press / 1e5 + 5e-5


def test_sliding_friction_sign(make_sim, model):
    """Sliding along +x0 with normal force N: the tip drags the table along +x0 by mu N."""
    sim = make_sim()
    start = np.array([0.50, -0.15, TABLE_TOP])
    sim.reset(model.ik(start + [0.0, 0.0, 0.001]))
    settle(sim, model, 60, start, [0.0, 0.0, -10.0])
    for k in range(80):                          # 0.4 s, target moving at 0.1 m/s along +x0
        q, qd = sim.joint_state()
        p_des = start + [0.1 * 0.005 * (k + 1), 0.0, 0.0]
        sim.step(model.osc_torque(q, qd, p_des, [0.0, 0.0, -10.0]))
    v, _ = sim.tip_velocity()
    assert v[0] > 0.05                           # sliding (after sticking for ~0.2 s)
    truth = sim.contact_wrench_true()
    normal = -truth[2]
    tangential = np.hypot(truth[0], truth[1])
    assert normal > 4.0
    # Kinetic Coulomb friction: |f_t| = mu N (PyBullet's friction cone, 1e-6 relative),
    # the tip drags the table along its own velocity (direction within 1e-3 rad).
    assert tangential == pytest.approx(0.3 * normal, rel=1e-6)
    assert truth[:2] / tangential == pytest.approx(v[:2] / np.hypot(v[0], v[1]), abs=1e-3)
    # The load cells see the table's force on the tip (finger axes; the friction moment
    # tilts the finger by a few degrees, so compare in the finger frame), less the sprung
    # weights; 0.02 N covers the sprung masses' acceleration (24 g).
    rot = sim.finger_rotation()
    seen = sim.load_cell_readings() - sim.load_cell_mass * (rot.T @ [0.0, 0.0, -G])
    assert seen == pytest.approx(-rot.T @ truth[:3], abs=0.02)
    assert seen[0] < -0.9 * 0.3 * normal         # friction on the tip opposes the motion


def test_wrist_wrench_frame_and_sign(make_plant, model):
    """
    Hold the arm still, push the tip with a known F (R0); compare with statics (both plants).

    Expected (tool on wrist, wrist_ft_sensor axes, moments about its origin): the push
    F plus the tool's weight, and the moment of F about the sensor origin. The arm is held
    by tau = g(q) - J^T F, so it stays still; 1e-3 tolerance covers its residual motion.
    """
    sim = make_plant(environment={})
    push = np.array([3.0, -2.0, 5.0])
    sim.set_external_force(push)
    for _ in range(100):
        q, _ = sim.joint_state()
        sim.step(model.gravity(q) - model.jacobian(q)[:3].T @ push)
    assert np.allclose(sim.external_force(), push)
    pos, rot = sim._link_frame(sim.wrist_idx)
    tip = sim.tip_pose().position
    weight = np.array([0.0, 0.0, -sim.tool_mass * G])
    # The tool's centre of mass lies on the finger axis, under the sensor origin when the
    # finger is vertical, so the weight adds no moment there.
    expected = np.r_[rot.T @ (push + weight), rot.T @ np.cross(tip - pos, push)]
    assert sim.wrist_wrench() == pytest.approx(expected, abs=1e-3)
    # The finger sensor sees the push too (R^T F, plus the tip weight on z).
    r = sim.load_cell_readings()
    expected_r = sim.finger_rotation().T @ push + sim.load_cell_mass * (
        sim.finger_rotation().T @ [0.0, 0.0, -G])
    assert r == pytest.approx(expected_r, abs=1e-3)


def test_external_force_duration(make_sim, model):
    sim = make_sim(environment={})
    sim.apply_external_force([0.0, 0.0, 50.0], duration=0.0125)     # 25 physics steps
    assert np.allclose(sim.external_force(), [0.0, 0.0, 50.0])
    sim.step(model.gravity(sim.joint_state()[0]))
    sim.step(model.gravity(sim.joint_state()[0]))
    assert np.any(sim.external_force())
    sim.step(model.gravity(sim.joint_state()[0]))                      # 30 steps done
    assert not np.any(sim.external_force())
    sim.set_external_force([1.0, 0.0, 0.0])
    sim.set_external_force([0.0, 0.0, 0.0])                            # zero ends the push
    assert not np.any(sim.external_force())
    with pytest.raises(ValueError, match='force_R0'):
        sim.apply_external_force([math.nan, 0.0, 0.0])


def test_bias_and_noise(make_sim):
    base = make_sim(environment={})
    biased = make_sim(environment={}, load_cell_bias=(0.1, -0.2, 0.3))
    noisy = make_sim(environment={}, load_cell_noise_std=0.05, noise_seed=7)
    same_seed = make_sim(environment={}, load_cell_noise_std=0.05, noise_seed=7)
    readings = []
    for _ in range(400):
        for sim in (base, biased, noisy, same_seed):
            sim.step(np.zeros(6))
        assert biased.load_cell_readings() - base.load_cell_readings() == pytest.approx(
            [0.1, -0.2, 0.3], abs=1e-12)
        assert np.array_equal(noisy.load_cell_readings(), same_seed.load_cell_readings())
        readings.append(noisy.load_cell_readings() - base.load_cell_readings())
    noise = np.array(readings)
    # 1200 samples: the sample std is within 10 % of 0.05 with probability > 0.999.
    assert noise.std() == pytest.approx(0.05, rel=0.1)
    assert abs(noise.mean()) < 0.05 * 4 / math.sqrt(noise.size)


def test_readings_have_the_documented_shapes(make_sim):
    sim = make_sim()
    sim.step(np.zeros(6))
    assert sim.load_cell_readings().shape == (3,)
    assert sim.wrist_wrench().shape == (6,)
    assert sim.contact_wrench_true().shape == (6,)
    pose = sim.tip_pose()
    assert pose.position.shape == (3,) and pose.rotation.shape == (3, 3)
    assert np.linalg.norm(pose.quaternion_xyzw) == pytest.approx(1.0)
    assert np.allclose(pose.rotation, R_DOWN, atol=0.05)
