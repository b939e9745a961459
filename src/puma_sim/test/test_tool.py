"""
A tool mounted between the sensors and the tip: both sensors carry its weight.

Each reading is compared, held still at two wrist orientations (finger down; turned 90
degrees, finger horizontal), with the weight model of cosmos_control.payload: what the
sensor carries of the robot (the URDF) plus the tool. That checks the simulator's tool and
the library's sign convention at once. Tolerance 1e-3 N / N m: after 2 s of a joint PD
the arm's residual motion (test_sensors.py uses the same).
"""

import math

from conftest import ROBOT, TABLE_TOP, URDF
from cosmos_control import SensingChain
from cosmos_control.payload import carried_payload, Payload
import numpy as np
from puma_sim.backends import plant_class
from puma_sim.config import SimulationConfig
import pytest

G = np.array([0.0, 0.0, -9.81])
MASS, COG = 0.8, (0.01, -0.02, -0.03)   # kg; m, finger_contact frame (3 cm behind the tip)
TURN = np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0])     # joint 5: the finger horizontal


def tool_gravity(sim, model, q) -> np.ndarray:
    """Joint torques (N m) holding the tool's weight: J^T of the lift -m g at its COG."""
    if sim.config.tool_mass == 0.0:
        return np.zeros(6)
    lift = -sim.config.tool_mass * G
    lever = model.contact_pose(q).rotation @ np.asarray(sim.config.tool_cog)
    return model.jacobian(q).T @ np.r_[lift, np.cross(lever, lift)]


def held_still(sim, model, q0, steps=600):
    """Hold q0: g(q) with the tool's + M(q) (kp e - kv qd) (20 rad/s); return sim."""
    sim.reset(q0)
    for _ in range(steps):
        q, qd = sim.joint_state()
        sim.step(model.gravity(q) + tool_gravity(sim, model, q)
                 + model.mass(q) @ (400.0 * (q0 - q) - 40.0 * qd))
    assert np.abs(sim.joint_state()[1]).max() < 1e-5     # rad/s: accelerations ~1e-4 m/s^2
    return sim


def tool_in(sim, frame_idx) -> Payload:
    """Return the tool as a rigid payload in the frame of link ``frame_idx`` (the sim's)."""
    p_s, R_s = sim._link_frame(frame_idx)
    p_c, R_c = sim._link_frame(sim.contact_idx)
    return Payload.rigid(MASS, COG).moved(R_s.T @ R_c, R_s.T @ (p_c - p_s))


@pytest.mark.parametrize('turn', [0.0, 1.0])
def test_both_sensors_carry_the_tool(make_sim, model, turn):
    q0 = ROBOT.home_q + turn * TURN
    bare = held_still(make_sim(environment={}), model, q0)
    tooled = held_still(make_sim(environment={}, tool_mass=MASS, tool_cog=COG), model, q0)
    assert tooled.tool_mass == pytest.approx(bare.tool_mass + MASS, abs=1e-12)
    assert tooled.load_cell_mass == pytest.approx(bare.load_cell_mass + MASS, abs=1e-12)
    wrist_own = carried_payload(URDF, ROBOT.sensor_frames['wrist'])
    finger_own = carried_payload(URDF, ROBOT.sensor_frames['finger'], ROBOT.load_cell_joints)
    for sim, tool in ((bare, None), (tooled, True)):
        R_w = sim._link_frame(sim.wrist_idx)[1]
        R_f = sim.finger_rotation()
        wrist = wrist_own + tool_in(sim, sim.wrist_idx) if tool else wrist_own
        finger = finger_own + tool_in(sim, sim.finger_idx) if tool else finger_own
        assert sim.wrist_wrench() == pytest.approx(wrist.weight(R_w, G), abs=1e-3)
        assert sim.load_cell_readings() == pytest.approx(finger.weight(R_f, G)[:3], abs=1e-3)
    # the change is exactly the tool's weight, m g, on both sensors
    change = tooled.wrist_wrench()[:3] - bare.wrist_wrench()[:3]
    assert np.linalg.norm(change) == pytest.approx(MASS * 9.81, abs=2e-3)
    change = tooled.load_cell_readings() - bare.load_cell_readings()
    assert np.linalg.norm(change) == pytest.approx(MASS * 9.81, abs=2e-3)


def test_the_tool_turns_with_the_wrist(make_sim, model):
    """The tool's weight moves between the sensor axes as the finger turns (z to x/y)."""
    down = held_still(make_sim(environment={}, tool_mass=MASS, tool_cog=COG), model,
                      ROBOT.home_q).load_cell_readings()
    turned = held_still(make_sim(environment={}, tool_mass=MASS, tool_cog=COG), model,
                        ROBOT.home_q + TURN).load_cell_readings()
    # finger down: (0.82 kg) g along +z_f; horizontal: about nothing along z_f
    assert down[2] == pytest.approx(0.82 * 9.81, abs=2e-2)
    assert abs(turned[2]) < 0.05 and np.linalg.norm(turned[:2]) > 0.8 * 9.81


def test_bad_tool_is_refused(make_sim):
    with pytest.raises(ValueError, match=r'tool_mass = -0.1: must be >= 0.0'):
        make_sim(tool_mass=-0.1)
    with pytest.raises(ValueError, match=r'tool_mass = 800.0: must be <= 5.0'):
        make_sim(tool_mass=800.0)
    with pytest.raises(ValueError, match=r'tool_cog = \(0.0, 0.0, 3.0\): must lie within 0.5 m'):
        make_sim(tool_mass=0.8, tool_cog=(0.0, 0.0, 3.0))
    with pytest.raises(ValueError, match='tool_cog = .*must have 3 elements'):
        make_sim(tool_mass=0.8, tool_cog=(0.0, 0.0))


def test_mujoco_refuses_a_tool():
    with pytest.raises(ValueError, match='tool_mass = 0.8: MujocoSimulation cannot mount'):
        plant_class('mujoco')(SimulationConfig(environment={}, tool_mass=0.8))


@pytest.mark.parametrize('tool_mass', [0.0, MASS])
def test_both_sources_give_the_applied_wrench(make_sim, model, tool_mass):
    """
    Press 10 N down on the table; each source's F_s is the true contact wrench.

    The SensingChain (tared in the air at the same pose, the carried weight compensated)
    on the raw readings against contact_wrench_true (R0, about the contact point): the sign
    of each source as the simulator gives it. 0.05 N / 0.005 N m: the PD's lateral force
    held by friction moves between the cells and the contact within a few mN; the rest is
    the finger's 2 mrad tilt (test_sensors.py).
    """
    sim = make_sim(tool_mass=tool_mass, tool_cog=COG)
    target = np.array([0.55, -0.15, TABLE_TOP])
    frames = {'finger': sim.finger_idx, 'wrist': sim.wrist_idx}
    own = {'finger': carried_payload(URDF, ROBOT.sensor_frames['finger'],
                                     ROBOT.load_cell_joints),
           'wrist': carried_payload(URDF, ROBOT.sensor_frames['wrist'])}
    chains = {}
    for source, idx in frames.items():
        payload = own[source] + tool_in(sim, idx) if tool_mass else own[source]
        chains[source] = SensingChain(source, 60.0, 30.0, 0.005, 1, payload=payload)

    def feed():
        out = {}
        pc = sim.tip_pose().position
        for source, idx in frames.items():
            p_s, R_s = sim._link_frame(idx)
            raw = (np.r_[sim.load_cell_readings(), 0.0, 0.0, 0.0] if source == 'finger'
                   else sim.wrist_wrench())
            out[source] = chains[source].update(raw, R_s, p_s, pc)[0]
        return out

    sim.reset(model.ik(target + [0.0, 0.0, 0.03]))
    for _ in range(40):
        q, qd = sim.joint_state()
        sim.step(model.osc_torque(q, qd, target + [0.0, 0.0, 0.03]) + tool_gravity(sim, model, q))
    feed()          # the tare, in the air (one sample)
    for _ in range(300):
        q, qd = sim.joint_state()
        sim.step(model.osc_torque(q, qd, target, [0.0, 0.0, -10.0]) + tool_gravity(sim, model, q))
        got = feed()
    truth = sim.contact_wrench_true()
    assert truth[2] == pytest.approx(-10.0, abs=0.1)
    for source in frames:
        n = 3 if source == 'finger' else 6
        assert got[source][:3] == pytest.approx(truth[:3], abs=0.05), source
        assert got[source][3:n] == pytest.approx(truth[3:n], abs=0.005), source
