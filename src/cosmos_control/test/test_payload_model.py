"""
Payload compensation (cosmos_control.payload; not in the paper, static gravity compensation).

The weight of a rigid tool in sensor axes, the robot's own carried parts from the URDF, the
SensingChain's compensation and pose-independent tare, each source's sign, the
refusal of bad values, and the tool in the controller's model
(operational_space.attach_payload) against a point mass's g and M computed apart. Exact
arithmetic up to rounding: tolerances 1e-12 (1e-9 relative through a matrix inverse).
"""

import math

from cosmos_control import SensingChain
from cosmos_control.payload import (carried_payload, GRAVITY, Payload, tool_problem,
                                    tool_weight)
from cosmos_description import load_robot
import numpy as np
import pytest

ROBOT = load_robot()
MASS, COG = 0.8, np.array([0.01, -0.02, 0.11])     # kg; m, sensor frame
MG = MASS * 9.81
R_DOWN = np.diag([1.0, -1.0, -1.0])                   # finger pointing down (z_s = -z0)


def rot_x(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


R_TURNED = R_DOWN @ rot_x(math.pi / 2)                # wrist turned 90 deg: z_s horizontal


def test_weight_of_a_rigid_tool_in_sensor_axes():
    # finger down: the weight pulls along +z_s; its moment about the origin is c x f
    w = tool_weight(R_DOWN, MASS, COG)
    assert w[:3] == pytest.approx([0.0, 0.0, MG], abs=1e-12)
    assert w[3:] == pytest.approx(np.cross(COG, [0.0, 0.0, MG]), abs=1e-12)
    # turned: gravity along -y_s... R^T g, exactly
    w = tool_weight(R_TURNED, MASS, COG)
    f = R_TURNED.T @ (MASS * GRAVITY)
    assert np.linalg.norm(f[:2]) == pytest.approx(MG) and abs(f[2]) < 1e-12
    assert w == pytest.approx(np.r_[f, np.cross(COG, f)], abs=1e-12)
    # massless: nothing
    assert not tool_weight(R_TURNED, 0.0, COG).any()


def test_payloads_add_and_move_between_frames():
    a, b = Payload.rigid(0.3, [0.0, 0.0, 0.015]), Payload.rigid(MASS, COG)
    both = (a + b).weight(R_TURNED)
    assert both == pytest.approx(a.weight(R_TURNED) + b.weight(R_TURNED), abs=1e-12)
    # a tool given in frame f (0.14 m along z_s, turned 90 deg about z) seen from s
    R_sf, p_sf = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), [0, 0, 0.14]
    moved = Payload.rigid(MASS, COG).moved(R_sf, p_sf)
    assert moved.weight(R_TURNED) == pytest.approx(
        tool_weight(R_TURNED, MASS, R_sf @ COG + p_sf), abs=1e-12)
    with pytest.raises(ValueError, match='only a rigid payload'):
        Payload([0.024, 0.022, 0.02], np.zeros(3)).moved(np.eye(3), np.zeros(3))


def test_what_the_sensors_carry_of_the_puma():
    """The URDF's finger assembly: wrist 0.424 kg; load cells 24/22/20 g (x carries y, z)."""
    wrist = carried_payload(ROBOT.urdf_path, ROBOT.sensor_frames['wrist'])
    assert wrist.axis_mass == pytest.approx([0.424] * 3, abs=1e-12)
    # 0.3 kg at 15 mm, 0.1 kg at 80 mm, 24 g at 130 mm along z of wrist_ft_sensor
    assert wrist.first_moment == pytest.approx([0, 0, 0.3 * 0.015 + 0.1 * 0.08 + 0.024 * 0.13])
    finger = carried_payload(ROBOT.urdf_path, ROBOT.sensor_frames['finger'],
                             ROBOT.load_cell_joints)
    assert finger.axis_mass == pytest.approx([0.024, 0.022, 0.020], abs=1e-12)
    with pytest.raises(ValueError, match="'finger_load_cell_y' has axis .* must be its axis x"):
        carried_payload(ROBOT.urdf_path, 'finger', ['finger_load_cell_y', 'finger_load_cell_x',
                                                    'finger_load_cell_z'])
    with pytest.raises(ValueError, match="link = 'nowhere': not in"):
        carried_payload(ROBOT.urdf_path, 'nowhere')


def chain(source, payload=None, tare_samples=4):
    # 1 kHz sampling, 400 Hz cut-off: the filter settles in a few samples
    return SensingChain(source, 400.0, 100.0, 1e-3, tare_samples, payload=payload)


def run(c, reading, R, samples=200):
    """Feed a constant reading at orientation R (sensor at the origin, contact 0.14 m on)."""
    p_contact = R @ [0.0, 0.0, 0.14]
    for _ in range(samples):
        F_s, _ = c.update(reading, R, np.zeros(3), p_contact)
    return F_s


@pytest.mark.parametrize('source', ['finger', 'wrist'])
def test_tare_at_one_pose_holds_after_a_90_degree_turn(source):
    """
    The reported failure, and its fix: tare finger down, turn the wrist 90 degrees.

    Without compensation the tared force changes by the weight's change, |R_t^T - R_d^T| m g
    = sqrt(2) m g; with it, by nothing. The sensor's own offset (a bias) is removed either
    way.
    """
    offset = np.array([0.3, -0.2, 0.5, 0.01, -0.02, 0.03])
    tool = Payload.rigid(MASS, COG)

    def raw(R):
        return offset + tool.weight(R)      # free motion: only the tool's weight and the offset

    for payload, residual in ((tool, 0.0), (None, math.sqrt(2.0) * MG)):
        c = chain(source, payload)
        assert np.linalg.norm(run(c, raw(R_DOWN), R_DOWN)[:3]) < 1e-12   # tared here
        F_s = run(c, raw(R_TURNED), R_TURNED)
        assert np.linalg.norm(F_s[:3]) == pytest.approx(residual, abs=1e-9), payload
        if source == 'wrist' and payload is not None:
            assert np.linalg.norm(F_s[3:]) < 1e-9          # moments compensated too
    # the bias is pose-independent: the sensor's offset (its force part, for the finger)
    c = chain(source, tool)
    run(c, raw(R_TURNED), R_TURNED)
    n = 3 if source == 'finger' else 6
    assert c.bias.bias[:n] == pytest.approx(offset[:n], abs=1e-12)


def test_sign_per_source():
    """
    A 10 N push down on the table, finger down, with the tool: F_s = (0, 0, -10) N for both.

    The readings as the simulator gives them: the finger's r is the force the environment
    exerts on the tip plus the tool's weight (r_z = -10 + m g, z_s down); the wrist reads
    the wrench the tool exerts on it, environment's push plus weight, moment about its
    origin 0.14 m above the tip. Tared in the air at another pose first.
    """
    tool = Payload.rigid(MASS, COG)
    f_env = R_DOWN.T @ [0.0, 0.0, 10.0]          # the table pushes the tip up, sensor axes
    tip = np.array([0.0, 0.0, 0.14])             # sensor frame
    for source in ('finger', 'wrist'):
        c = chain(source, tool)
        run(c, tool.weight(R_TURNED), R_TURNED)                      # tare in the air
        env = np.r_[f_env, np.cross(tip, f_env)] if source == 'wrist' else np.r_[f_env, 0, 0, 0]
        F_s = run(c, env + tool.weight(R_DOWN), R_DOWN)
        assert F_s[:3] == pytest.approx([0.0, 0.0, -10.0], abs=1e-9), source
        assert F_s[3:] == pytest.approx(np.zeros(3), abs=1e-9), source   # about the contact


def test_no_payload_is_the_chain_as_before():
    """An empty payload (or None) is skipped: the same numbers, bit for bit."""
    rng = np.random.default_rng(3)
    a, b = chain('wrist'), chain('wrist', Payload.rigid(0.0, [0.0, 0.0, 0.0]))
    assert b.payload is None
    for _ in range(50):
        reading, R = rng.normal(size=6), rot_x(rng.normal())
        out_a = a.update(reading, R, np.zeros(3), np.ones(3))
        out_b = b.update(reading, R, np.zeros(3), np.ones(3))
        assert all(np.array_equal(x, y) for x, y in zip(out_a, out_b))


def test_changing_the_payload_keeps_the_bias():
    c = chain('wrist', Payload.rigid(MASS, COG))
    run(c, np.ones(6) + Payload.rigid(MASS, COG).weight(R_DOWN), R_DOWN)
    bias = c.bias.bias
    c.set_payload(Payload.rigid(0.5, COG))
    assert np.array_equal(c.bias.bias, bias) and not c.bias.collecting
    c.set_payload(None)
    assert c.payload is None and np.array_equal(c.bias.bias, bias)
    with pytest.raises(ValueError, match='payload = 0.8: must be a cosmos_control.Payload'):
        c.set_payload(0.8)


@pytest.mark.parametrize('mass, cog, message', [
    (-0.1, [0, 0, 0], r'tool_mass_kg = -0.1: must be a finite number in \[0, 5.0\] kg'),
    (800.0, [0, 0, 0], r'tool_mass_kg = 800.0: must be a finite number in \[0, 5.0\] kg'),
    (math.nan, [0, 0, 0], r'tool_mass_kg = nan: must be a finite number in \[0, 5.0\]'),
    (True, [0, 0, 0], r'tool_mass_kg = True: must be a finite number'),
    (0.8, [0, 0, 3.0], r'tool_cog_m = \[0, 0, 3.0\]: must lie within 0.5 m of the frame origin'),
    (0.8, [0, 0], r'tool_cog_m = \[0, 0\]: must be 3 finite numbers'),
    (0.8, [0, math.inf, 0], r'tool_cog_m = \[0, inf, 0\]: must be 3 finite numbers'),
    (0.8, 'abc', r"tool_cog_m = 'abc': must be 3 numbers"),
])
def test_bad_tool_is_refused_naming_field_value_limit(mass, cog, message):
    assert tool_problem(mass, cog) is not None
    with pytest.raises(ValueError, match=message):
        tool_weight(np.eye(3), mass, cog)
    with pytest.raises(ValueError, match=message):
        Payload.rigid(mass, cog)


def test_good_tool_limits_are_accepted():
    assert tool_problem(0.0, [0, 0, 0]) is None
    assert tool_problem(5.0, [0.0, 0.3, 0.4]) is None          # |c| = 0.5 m exactly


# ------------------------------------------------------ the tool in the controller's model
TOOL_COG = np.array([0.01, -0.02, -0.03])            # m, finger_contact frame
Q_TEST = ROBOT.home_q + np.array([0.1, 0.2, -0.3, 0.4, 0.5, 0.6])     # rad, any pose


def _model_pair():
    from cosmos_control import load_model, OperationalSpaceModel
    from cosmos_control.operational_space import attach_payload
    bare = load_model(ROBOT.urdf_path, ROBOT.load_cell_joints)
    tooled = attach_payload(bare, ROBOT.contact_frame, MASS, TOOL_COG)
    return (bare, tooled, OperationalSpaceModel(bare, frame=ROBOT.contact_frame),
            OperationalSpaceModel(tooled, frame=ROBOT.contact_frame))


def test_the_tool_in_the_model_adds_its_weight_and_mass():
    """
    g(q) and M(q) grow by exactly those of a point mass at the tool's COG.

    Independent of Pinocchio's body composition: the weight's torques are J_c^T (-m g0)
    and the mass matrix term is m J_c^T J_c, J_c the linear Jacobian of the COG
    (v_c = v + omega x (R c)), from the bare model's J0 and contact orientation.
    """
    bare, tooled, osm_bare, osm_tool = _model_pair()
    a, b = osm_bare.compute(Q_TEST), osm_tool.compute(Q_TEST)
    lever = a.rotation @ TOOL_COG
    skew = np.array([[0.0, -lever[2], lever[1]], [lever[2], 0.0, -lever[0]],
                     [-lever[1], lever[0], 0.0]])
    J_c = a.J0[:3] - skew @ a.J0[3:]
    assert b.g - a.g == pytest.approx(J_c.T @ (-MASS * GRAVITY), abs=1e-12)
    assert b.M - a.M == pytest.approx(MASS * J_c.T @ J_c, abs=1e-12)
    # kinematics unchanged, Lambda0 = (J0 M^-1 J0^T)^-1 of the new M
    assert b.J0 == pytest.approx(a.J0, abs=0.0) and b.position == pytest.approx(a.position)
    assert b.Lambda0 == pytest.approx(np.linalg.inv(a.J0 @ np.linalg.inv(b.M) @ a.J0.T),
                                      rel=1e-9, abs=1e-9)
    # the bare model is left as it was
    assert float(bare.inertias[6].mass) == pytest.approx(float(tooled.inertias[6].mass) - MASS)


def test_coefficient_bounds_follow_the_tool():
    """The servos' bounds come from their own model: g's grows with the tool's mass."""
    _, _, osm_bare, osm_tool = _model_pair()
    bare, tool = osm_bare.coefficient_bounds(), osm_tool.coefficient_bounds()
    assert tool.g - bare.g == pytest.approx(9.81 * MASS * max(tool.reach, 1.0), rel=1e-12)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, 6)
        assert tool.problem(g=osm_tool.compute(q).g) is None


def test_no_tool_leaves_the_model_itself():
    from cosmos_control import load_model
    from cosmos_control.operational_space import attach_payload
    bare = load_model(ROBOT.urdf_path, ROBOT.load_cell_joints)
    assert attach_payload(bare, ROBOT.contact_frame, 0.0, [0.0, 0.0, 0.0]) is bare


@pytest.mark.parametrize('frame, mass, cog, inertia, message', [
    ('finger_contact', 6.0, [0, 0, 0], None, r'tool_mass_kg = 6.0: must be .*\[0, 5.0\] kg'),
    ('finger_contact', 0.8, [0, 0, 0.6], None, r'tool_cog_m = \[0, 0, 0.6\]: must lie within'),
    ('no_such_frame', 0.8, [0, 0, 0], None, r"frame = 'no_such_frame': not a frame"),
    ('base_link', 0.8, [0, 0, 0], None, r"frame = 'base_link': fixed to the world"),
    ('finger_contact', 0.8, [0, 0, 0], -np.eye(3), r'inertia = .*positive semi-definite'),
])
def test_bad_model_tool_is_refused(frame, mass, cog, inertia, message):
    from cosmos_control import load_model
    from cosmos_control.operational_space import attach_payload
    bare = load_model(ROBOT.urdf_path, ROBOT.load_cell_joints)
    with pytest.raises(ValueError, match=message):
        attach_payload(bare, frame, mass, cog, inertia)
