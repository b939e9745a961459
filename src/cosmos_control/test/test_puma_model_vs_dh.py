"""
The URDF arm (link1..link6) against an independent standard-DH PUMA 560 model in numpy.

The DH table (a, alpha, d) and the link inertial parameters are typed in from
docs/robot.md, not read from the URDF: link i's inertial values are given in URDF link
frame i = DH frame i-1 turned by q_i about its z axis. Link 1 uses the table's own values
(no mass, inertia (0, 0.35, 0)), not the URDF's physical stand-in (10 kg, 0.35 on every
axis), which also checks the note that any mass on the axis gives the same M and g.
"""

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

# Standard DH rows (a, alpha, d), theta_i = q_i (docs/robot.md).
DH = [
    (0.0, math.pi / 2, 0.67183),
    (0.4318, 0.0, 0.0),
    (0.0203, -math.pi / 2, 0.15005),
    (0.0, math.pi / 2, 0.4318),
    (0.0, -math.pi / 2, 0.0),
    (0.0, 0.0, 0.0),
]
# (inertial xyz, inertial rpy, mass, (ixx, iyy, izz)) in URDF link frame i.
LINKS = [
    ((0.0, 0.0, 0.67183), (math.pi / 2, 0.0, 0.0), 0.0, (0.0, 0.35, 0.0)),
    ((0.068, 0.006, 0.2275), (0.0, 0.0, 0.0), 17.4, (0.13, 0.524, 0.539)),
    ((0.0, 0.07, 0.16415), (-math.pi / 2, 0.0, 0.0), 4.8, (0.066, 0.086, 0.0125)),
    ((0.0, 0.0, 0.4508), (math.pi / 2, 0.0, 0.0), 0.82, (0.0018, 0.0013, 0.0018)),
    ((0.0, 0.0, 0.0), (-math.pi / 2, 0.0, 0.0), 0.34, (0.0003, 0.0004, 0.0003)),
    ((0.0, 0.0, 0.032), (0.0, 0.0, 0.0), 0.09, (0.00015, 0.00015, 0.00004)),
]
ARM_LINKS = {'base_link'} | {f'link{i}' for i in range(1, 7)}


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cp, sp = math.cos(pitch), math.sin(pitch)
    rot_y = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rot_z(yaw) @ rot_y @ rot_x(roll)


def homogeneous(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def dh_model(q: np.ndarray, gravity: float):
    """
    Return (M, g, T_06, J_wrist) of the standard-DH model.

    M = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i (COM Jacobians), g = dV/dq with
    V = sum_i m_i gravity z_ci (gravity along -z0), J_wrist = geometric Jacobian of the
    frame-6 origin, [v; omega] in R0.
    """
    frames = [np.eye(4)]  # DH frames 0..6 in R0
    for (a, alpha, d), theta in zip(DH, q):
        step = homogeneous(rot_z(theta), np.zeros(3)) @ homogeneous(np.eye(3), [0.0, 0.0, d])
        step = step @ homogeneous(rot_x(alpha), [a, 0.0, 0.0])
        frames.append(frames[-1] @ step)
    z_axes = [T[:3, 2] for T in frames[:6]]
    origins = [T[:3, 3] for T in frames[:6]]

    def point_jacobian(point: np.ndarray, last_joint: int):
        Jv, Jw = np.zeros((3, 6)), np.zeros((3, 6))
        for j in range(last_joint + 1):
            Jv[:, j] = np.cross(z_axes[j], point - origins[j])
            Jw[:, j] = z_axes[j]
        return Jv, Jw

    M = np.zeros((6, 6))
    g = np.zeros(6)
    for i, (xyz, rpy, mass, diag) in enumerate(LINKS):
        link_frame = frames[i] @ homogeneous(rot_z(q[i]), np.zeros(3))  # URDF link i+1
        com = link_frame[:3, :3] @ np.array(xyz) + link_frame[:3, 3]
        R_inertial = link_frame[:3, :3] @ rpy_matrix(*rpy)
        inertia = R_inertial @ np.diag(diag) @ R_inertial.T
        Jv, Jw = point_jacobian(com, i)
        M += mass * Jv.T @ Jv + Jw.T @ inertia @ Jw
        g += mass * gravity * Jv[2]  # d(m gravity z_com)/dq
    J_wrist = np.vstack(point_jacobian(frames[6][:3, 3], 5))
    return M, g, frames[6], J_wrist


@pytest.fixture(scope='module')
def arm_model(urdf_path, tmp_path_factory) -> pin.Model:
    """Pinocchio model of the URDF stripped of everything beyond link6."""
    tree = ET.parse(urdf_path)
    root = tree.getroot()
    for element in list(root):
        if element.tag == 'link' and element.get('name') not in ARM_LINKS:
            root.remove(element)
        elif element.tag == 'joint' and (element.find('parent').get('link') not in ARM_LINKS
                                         or element.find('child').get('link') not in ARM_LINKS):
            root.remove(element)
    path = tmp_path_factory.mktemp('urdf') / 'puma560_arm.urdf'
    tree.write(path)
    model = pin.buildModelFromUrdf(str(path))
    assert model.nq == 6 and not model.existFrame('finger_contact')
    return model


def test_gravity_constant_is_pinocchio_default(arm_model):
    np.testing.assert_array_equal(arm_model.gravity.linear, [0.0, 0.0, -9.81])


def test_wrist_centre_at_qz(arm_model):
    data = arm_model.createData()
    pin.framesForwardKinematics(arm_model, data, np.zeros(6))
    expected = [0.4521, -0.15005, 1.10363]  # docs/robot.md
    np.testing.assert_allclose(data.oMf[arm_model.getFrameId('link6')].translation, expected,
                               atol=1e-12)
    _, _, T_06, _ = dh_model(np.zeros(6), 9.81)
    np.testing.assert_allclose(T_06[:3, 3], expected, atol=1e-12)


def test_urdf_arm_matches_dh_model(arm_model, rng):
    """
    M(q), g(q), wrist-centre pose and Jacobian at 20 random configurations, to 1e-6.

    Both sides are exact closed forms evaluated in double precision (observed ~1e-14), so
    1e-6 only has to absorb rounding; a wrong parameter or frame shows as >= 1e-4.
    """
    gravity = -float(arm_model.gravity.linear[2])
    data = arm_model.createData()
    fid = arm_model.getFrameId('link6')
    for _ in range(20):
        q = rng.uniform(arm_model.lowerPositionLimit, arm_model.upperPositionLimit)
        M_dh, g_dh, T_06, J_dh = dh_model(q, gravity)
        M = pin.crba(arm_model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(M, M_dh, atol=1e-6)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(arm_model, data, q), g_dh,
                                   atol=1e-6)
        pin.framesForwardKinematics(arm_model, data, q)
        placement = data.oMf[fid]
        np.testing.assert_allclose(placement.translation, T_06[:3, 3], atol=1e-6)
        np.testing.assert_allclose(placement.rotation, T_06[:3, :3], atol=1e-6)
        J = pin.computeFrameJacobian(arm_model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J, J_dh, atol=1e-6)


def test_urdf_inertials_match_the_table(urdf_path):
    """The URDF's link1..link6 inertial blocks carry exactly the values of docs/robot.md."""
    root = ET.parse(urdf_path).getroot()
    for i, (xyz, rpy, mass, diag) in enumerate(LINKS, start=1):
        inertial = root.find(f"link[@name='link{i}']/inertial")
        origin = inertial.find('origin')
        np.testing.assert_allclose([float(v) for v in origin.get('xyz').split()], xyz)
        np.testing.assert_allclose([float(v) for v in origin.get('rpy').split()], rpy)
        inertia = inertial.find('inertia')
        values = [float(inertia.get(k)) for k in ('ixx', 'iyy', 'izz')]
        assert all(float(inertia.get(k)) == 0.0 for k in ('ixy', 'ixz', 'iyz'))
        if i == 1:
            # physical stand-in: 0.35 about every axis, so the joint-axis value is 0.35
            assert values == [0.35, 0.35, 0.35]
            continue
        assert float(inertial.find('mass').get('value')) == mass
        np.testing.assert_allclose(values, diag)
