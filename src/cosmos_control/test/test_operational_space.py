"""Operational-space coefficients checked against independent Pinocchio algorithms."""

import math

from conftest import (
    finite_difference_jdot_qd,
    is_well_conditioned,
    shoulder_reach,
    SINGULAR_CONFIGURATIONS,
)
from cosmos_control import (
    b_tilde,
    b_tilde_from_coefficients,
    DEFAULT_SIGMA_MIN,
    E_xr_quaternion,
    free_motion_torque,
    jacobian_for_representation,
    load_model,
    mu_and_p,
    OperationalSpaceModel,
    orientation_error,
    qd_products,
)
import numpy as np
import pinocchio as pin
import pytest

LWA = pin.LOCAL_WORLD_ALIGNED


def relative_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


def classical_acceleration(model, q, qd, qdd, frame='finger_contact') -> np.ndarray:
    """Classical acceleration [a; alpha] of the frame origin in R0, straight from Pinocchio."""
    data = model.createData()
    pin.forwardKinematics(model, data, q, qd, qdd)
    return pin.getFrameClassicalAcceleration(model, data, model.getFrameId(frame), LWA).vector


def test_puma_controller_model_is_6_dof(puma_model, urdf_path, robot):
    assert (puma_model.nq, puma_model.nv) == (6, 6)
    assert list(puma_model.names)[1:] == [f'joint{i}' for i in range(1, 7)]
    assert puma_model.existFrame('finger_contact')
    full = load_model(urdf_path)
    assert full.nq == 9 and all(full.existJointName(n) for n in robot.load_cell_joints)
    with pytest.raises(ValueError, match="locked_joints.*'no_such_joint'"):
        load_model(urdf_path, ['no_such_joint'])


def test_rotor_inertia_is_the_armature_of_m_and_lambda0(puma_model, robot, osm):
    """M(q) gains diag(rotor_inertia), and Lambda0 = (J0 M^-1 J0^T)^-1 (eq. 7) with it."""
    assert not puma_model.armature.any()        # the bare linkage by default
    model = load_model(robot.urdf_path, robot.load_cell_joints, armature=robot.rotor_inertia)
    np.testing.assert_array_equal(model.armature, robot.rotor_inertia)
    q = robot.home_q
    M0 = pin.crba(puma_model, puma_model.createData(), q)
    M1 = pin.crba(model, model.createData(), q)
    np.testing.assert_allclose(np.diag(M1 - M0), robot.rotor_inertia, atol=1e-12)
    heavy = OperationalSpaceModel(model, robot.contact_frame).compute(q)
    c = osm.compute(q)
    M = np.triu(M1) + np.triu(M1, 1).T
    expected = np.linalg.inv(heavy.J0 @ np.linalg.solve(M, heavy.J0.T))
    np.testing.assert_allclose(heavy.Lambda0, expected, rtol=1e-8,
                               atol=1e-10 * np.abs(expected).max())
    # the wrist's rotors (>= 0.171 kg m^2) dominate the rotational part of Lambda0: its
    # lightest direction (the finger spinning, the bare links' 3e-4 kg m^2) gets hundreds
    # of times heavier
    lightest = [np.linalg.eigvalsh(x.Lambda0[3:, 3:])[0] for x in (c, heavy)]
    assert lightest[1] > 100.0 * lightest[0]
    for bad in ([0.1] * 5, [-0.1] + [0.1] * 5, [math.nan] * 6):
        with pytest.raises(ValueError, match='armature = .*expected 6 finite values >= 0'):
            load_model(robot.urdf_path, robot.load_cell_joints, armature=bad)


def test_model_refuses_bad_arguments(puma_model, osm):
    with pytest.raises(TypeError, match='frame'):
        OperationalSpaceModel(puma_model)     # no default: the robot description names it
    with pytest.raises(ValueError, match="frame.*'tool0'"):
        OperationalSpaceModel(puma_model, frame='tool0')
    with pytest.raises(ValueError, match='sigma_min.*0'):
        OperationalSpaceModel(puma_model, 'finger_contact', sigma_min=0.0)
    with pytest.raises(ValueError, match='q: expected 6'):
        osm.compute(np.zeros(5))
    with pytest.raises(ValueError, match='q: expected 6.*nan'):
        osm.compute(np.array([0.0, 0.0, np.nan, 0.0, 0.0, 0.0]))


def test_qd_products_order():
    qd = np.array([2.0, 3.0, 5.0, 7.0])
    # (q1q2, q1q3, q1q4, q2q3, q2q4, q3q4) as in eq. 11
    np.testing.assert_array_equal(qd_products(qd), [6.0, 10.0, 14.0, 15.0, 21.0, 35.0])
    assert qd_products(np.ones(6)).shape == (15,)


def test_g_M_J0_match_pinocchio_reference_algorithms(puma_model, osm, configurations):
    """Same quantities by other Pinocchio paths (its own test idiom); rounding-level error."""
    data = puma_model.createData()
    fid = puma_model.getFrameId('finger_contact')
    for q in configurations(10):
        c = osm.compute(q)
        zero = np.zeros(6)
        np.testing.assert_allclose(c.g, pin.rnea(puma_model, data, q, zero, zero), atol=1e-10)
        np.testing.assert_allclose(c.g, pin.computeGeneralizedGravity(puma_model, data, q),
                                   atol=1e-10)
        M = pin.crba(puma_model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(c.M, M, atol=1e-12)
        np.testing.assert_array_equal(c.M, c.M.T)
        Minv = pin.computeMinverse(puma_model, data, q)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        # inv(M) vs ABA-based Minv: cond(M) < 1e5 here, so 1e-9 relative is ample
        assert relative_error(c.M_inv, Minv) < 1e-9
        J = pin.computeFrameJacobian(puma_model, data, q, fid, LWA)
        np.testing.assert_allclose(c.J0, J, atol=1e-12)
        placement = pin.updateFramePlacement(puma_model, data, fid)
        np.testing.assert_allclose(c.position, placement.translation, atol=1e-12)
        np.testing.assert_allclose(c.rotation, placement.rotation, atol=1e-12)


def test_J0_matches_central_differences_of_the_contact_pose(puma_model, osm, configurations):
    """
    J0 columns against (x(q + h e_i) - x(q - h e_i)) / 2h, rotation via log3.

    h = 1e-5 rad: truncation error ~ h^2 |x'''| ~ 1e-10 m, round-off ~ eps |x| / h ~ 1e-11;
    the 1e-6 tolerance has four orders of margin and still catches a wrong frame.
    """
    data = puma_model.createData()
    fid = puma_model.getFrameId('finger_contact')
    h = 1e-5

    def pose(q):
        pin.framesForwardKinematics(puma_model, data, q)
        return data.oMf[fid].translation.copy(), data.oMf[fid].rotation.copy()

    for q in configurations(5):
        J0 = osm.compute(q).J0
        J_fd = np.empty((6, 6))
        for i in range(6):
            p_plus, R_plus = pose(q + h * np.eye(6)[i])
            p_minus, R_minus = pose(q - h * np.eye(6)[i])
            J_fd[:3, i] = (p_plus - p_minus) / (2 * h)
            J_fd[3:, i] = pin.log3(R_plus @ R_minus.T) / (2 * h)  # omega in R0
        np.testing.assert_allclose(J0, J_fd, atol=1e-6)


def test_Lambda0_is_spd_and_the_exact_inverse_away_from_singularities(puma_model, osm,
                                                                      configurations):
    """
    Lambda0 == inv(J0 M^-1 J0^T) with M^-1 from Pinocchio's ABA-based computeMinverse.

    Tolerance 1e-9 relative: cond(Lambda0_inv) <= 3500 / 7e-3 ~ 5e5 in this region, so
    inversion by two different routes agrees to ~cond * eps ~ 1e-10.
    """
    data = puma_model.createData()
    for q in configurations(30):
        c = osm.compute(q)
        assert not c.clamped and c.singularity_measure > osm.sigma_min
        np.testing.assert_array_equal(c.Lambda0, c.Lambda0.T)
        assert np.linalg.eigvalsh(c.Lambda0).min() > 0.0
        Minv = pin.computeMinverse(puma_model, data, q)
        Minv = np.triu(Minv) + np.triu(Minv, 1).T
        reference = np.linalg.inv(c.J0 @ Minv @ c.J0.T)
        assert relative_error(c.Lambda0, reference) < 1e-9


def test_default_sigma_min_does_not_clamp_the_well_conditioned_workspace(puma_model, osm,
                                                                         configurations):
    """The claim of the module docstring: smallest eigenvalue > 7e-3 > sigma_min there."""
    assert osm.sigma_min == DEFAULT_SIGMA_MIN
    measures = [osm.compute(q).singularity_measure for q in configurations(200)]
    assert min(measures) > 7e-3


@pytest.mark.parametrize('name', sorted(SINGULAR_CONFIGURATIONS))
def test_singular_configurations_stay_bounded(puma_model, osm, name, rng):
    q = SINGULAR_CONFIGURATIONS[name]
    assert not is_well_conditioned(puma_model, q)
    if name.startswith('shoulder'):
        assert abs(shoulder_reach(puma_model, q)) < 1e-12
    c = osm.compute(q)
    # J0 really loses rank there (6th singular value ~ 0): the test is about a singularity
    assert np.linalg.svd(c.J0, compute_uv=False)[-1] < 1e-9
    assert c.clamped and c.singularity_measure < 1e-9
    eigenvalues = np.linalg.eigvalsh(c.Lambda0)
    assert np.all(np.isfinite(c.Lambda0))
    assert eigenvalues.min() > 0.0
    # bound 1/sigma_min; 1e-9 relative headroom for the eigendecomposition's rounding
    assert eigenvalues.max() <= osm.Lambda0_bound * (1 + 1e-9)
    assert eigenvalues.max() >= 0.999 * osm.Lambda0_bound  # the clamp is what bounds it
    for _ in range(5):
        qd = rng.uniform(-1.5, 1.5, size=6)
        F_m_star = rng.uniform(-10.0, 10.0, size=6)
        tau = free_motion_torque(c, F_m_star, b_tilde(c, qd), c.g)
        assert np.all(np.isfinite(tau))
        # |J0| ~ 1 m, |Lambda0| <= 1000, |F*| <= 17: torques of order 1e4 N m at most
        assert np.abs(tau).max() < 5e4
    # continuity: a 1e-8 rad nudge changes Lambda0 by a comparably tiny relative amount
    nudged = osm.compute(q + 1e-8 * rng.normal(size=6))
    assert relative_error(nudged.Lambda0, c.Lambda0) < 1e-4


def test_Lambda0_stays_bounded_and_continuous_through_the_wrist_singularity(osm):
    """
    Sweep q5 through 0 across the clamp boundary (l_min = sigma_min near |q5| ~ 4 mrad).

    A continuous (Lipschitz) map has its largest step-to-step change halve when the step
    halves; a jump would not shrink. Ratio window 1.6-2.4 allows for the curvature.
    """
    q = SINGULAR_CONFIGURATIONS['wrist_q5_zero'].copy()

    def largest_jump(points):
        previous, jump = None, 0.0
        for q5 in np.linspace(-0.008, 0.008, points):
            q[4] = q5
            c = osm.compute(q)
            assert np.linalg.eigvalsh(c.Lambda0).max() <= osm.Lambda0_bound * (1 + 1e-9)
            if previous is not None:
                jump = max(jump, float(np.linalg.norm(c.Lambda0 - previous, 2)))
            previous = c.Lambda0
        return jump

    coarse, fine = largest_jump(201), largest_jump(401)
    assert fine < 0.05 * osm.Lambda0_bound
    assert 1.6 < coarse / fine < 2.4


def test_clamp_equals_inverse_on_unclamped_eigenvectors(puma_model):
    """With a large sigma_min only the small eigenvalues are replaced."""
    model = OperationalSpaceModel(puma_model, 'finger_contact', sigma_min=0.2)
    q = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])
    c = model.compute(q)
    eigenvalues, V = np.linalg.eigh(c.Lambda0_inv)
    assert eigenvalues[1] < 0.2 < eigenvalues[2]  # two clamped, four not
    for l_i, v in zip(eigenvalues, V.T):
        # eigenvectors of a 6x6 eigh are accurate to ~cond * eps ~ 1e-12 here
        np.testing.assert_allclose(c.Lambda0 @ v, v / max(l_i, 0.2), atol=1e-9)
    assert np.linalg.eigvalsh(c.Lambda0).max() <= 5.0 * (1 + 1e-9)


def test_b_tilde_expansion_equals_direct_computation(puma_model, osm, configurations, rng):
    """
    Eq. 11 (B_tilde [qd qd] + C_tilde [qd^2]) against b - J0^T Lambda0 Jdot0 qd.

    b = nonLinearEffects - computeGeneralizedGravity; Jdot0 qd by central differences of
    J0 along q + t qd (h = 1e-6: truncation ~1e-12, round-off ~eps/h ~ 2e-10, amplified by
    |J0^T Lambda0| ~ 1e2): 1e-6 relative to |b| is the resulting safe tolerance. Against
    ``b_tilde_direct`` (same Pinocchio calls, no polarisation) the match is ~1e-12.
    """
    data = puma_model.createData()
    for q in configurations(8):
        c = osm.compute(q)
        for _ in range(3):
            qd = rng.uniform(-2.0, 2.0, size=6)
            expansion = b_tilde(c, qd)
            b = (pin.nonLinearEffects(puma_model, data, q, qd)
                 - pin.computeGeneralizedGravity(puma_model, data, q))
            jdot_qd = finite_difference_jdot_qd(osm, q, qd)
            direct = b - c.J0.T @ c.Lambda0 @ jdot_qd
            scale = np.linalg.norm(b) + np.linalg.norm(c.J0.T @ c.Lambda0 @ jdot_qd)
            assert np.linalg.norm(expansion - direct) < 1e-6 * scale
            np.testing.assert_allclose(expansion, osm.b_tilde_direct(q, qd, c),
                                       atol=1e-10 * scale)
            np.testing.assert_allclose(osm.coriolis_centrifugal(q, qd), b, atol=1e-10 * scale)


def test_contact_pose_and_b_tilde_from_coefficients(osm, configurations, rng):
    """The servo-rate helpers agree with compute() (same Pinocchio kinematics: exact)."""
    for q in configurations(3):
        c = osm.compute(q)
        position, rotation = osm.contact_pose(q)
        np.testing.assert_allclose(position, c.position, atol=1e-15)
        np.testing.assert_allclose(rotation, c.rotation, atol=1e-15)
        qd = rng.normal(size=6)
        np.testing.assert_array_equal(b_tilde_from_coefficients(c.B_tilde, c.C_tilde, qd),
                                      b_tilde(c, qd))


def test_frame_poses_equal_one_model_per_frame(puma_model, osm, configurations):
    """One forward kinematics for several frames gives each frame's own contact_pose."""
    frames = ('finger', 'wrist_ft_sensor', 'finger_contact')
    per_frame = [OperationalSpaceModel(puma_model, frame=f) for f in frames]
    for q in configurations(3):
        poses = osm.frame_poses(q, frames)
        assert len(poses) == len(frames)
        for (position, rotation), model in zip(poses, per_frame):
            expected_position, expected_rotation = model.contact_pose(q)
            np.testing.assert_array_equal(position, expected_position)
            np.testing.assert_array_equal(rotation, expected_rotation)
    # the frames are not all at one place (the comparison above is not trivially true)
    assert np.linalg.norm(poses[0][0] - poses[1][0]) > 0.01
    with pytest.raises(ValueError, match="frames: no frame named 'elbow_camera'"):
        osm.frame_poses(configurations(1)[0], ('finger', 'elbow_camera'))


def test_bilinear_and_probe_extraction_agree(puma_model, osm, configurations):
    """
    Check the two extractions of B_tilde, C_tilde agree to rounding.

    Coriolis matrix and Jacobian time variation at e_i, versus RNEA and the classical
    acceleration at e_i and e_i + e_j: different algorithms summing O(10) terms of
    O(|B_tilde|), so 1e-12 relative.
    """
    assert osm.method == 'bilinear'
    probe = OperationalSpaceModel(puma_model, 'finger_contact', method='probe')
    for q in configurations(10):
        a, b = osm.compute(q), probe.compute(q)
        scale = np.abs(b.B_tilde).max() + np.abs(b.C_tilde).max()
        np.testing.assert_allclose(a.B_tilde, b.B_tilde, atol=1e-12 * scale)
        np.testing.assert_allclose(a.C_tilde, b.C_tilde, atol=1e-12 * scale)
    with pytest.raises(ValueError, match="method.*'fast'"):
        OperationalSpaceModel(puma_model, 'finger_contact', method='fast')


def test_b_tilde_is_not_the_joint_coriolis_vector(puma_model, osm, configurations, rng):
    """
    b_tilde != nonLinearEffects - g in general; they differ by J0^T Lambda0 Jdot0 qd.

    A task statement we received claims b_tilde equals the joint Coriolis/centrifugal
    vector b = nle - g. The paper defines b_tilde (eq. 10) as the joint-space image of the
    END-EFFECTOR Coriolis/centrifugal vector mu(x, xdot): b_tilde = J0^T mu
    = b - J0^T Lambda0 Jdot0 qd. Only b_tilde gives xddot = F* in eq. 14.
    """
    data = puma_model.createData()
    for q in configurations(5):
        c = osm.compute(q)
        qd = rng.uniform(-2.0, 2.0, size=6)
        b = (pin.nonLinearEffects(puma_model, data, q, qd)
             - pin.computeGeneralizedGravity(puma_model, data, q))
        difference = b - b_tilde(c, qd)
        assert np.linalg.norm(difference) > 0.05 * np.linalg.norm(b)  # not a rounding effect
        expected = c.J0.T @ c.Lambda0 @ finite_difference_jdot_qd(osm, q, qd)
        assert np.linalg.norm(difference - expected) < 1e-6 * np.linalg.norm(b)


def test_eq_14_decouples_xddot_equals_F_star(puma_model, osm, configurations, rng):
    """
    Gamma of eq. 14 through forward dynamics (ABA) gives xddot = F* exactly.

    xddot is the classical acceleration of the contact point from Pinocchio's second-order
    kinematics with the ABA joint accelerations. Errors: cond(M) * cond(Lambda0_inv) * eps
    ~ 1e-9 relative at worst; tolerance 1e-8 relative to |F*|.
    """
    data = puma_model.createData()
    for q in configurations(10):
        c = osm.compute(q)
        qd = rng.uniform(-2.0, 2.0, size=6)
        F_m_star = rng.uniform(-5.0, 5.0, size=6)
        tau = free_motion_torque(c, F_m_star, b_tilde(c, qd), c.g)
        qdd = pin.aba(puma_model, data, q, qd, tau)
        xddot = classical_acceleration(puma_model, q, qd, qdd)
        assert relative_error(xddot, F_m_star) < 1e-8


def test_eq_5_operational_equation_with_mu_and_p(puma_model, osm, configurations, rng):
    """Lambda0 xddot + mu + p = F = J0^-T Gamma for any motion (eq. 5, 6); p = J0^-T g."""
    data = puma_model.createData()
    for q in configurations(10):
        c = osm.compute(q)
        qd = rng.uniform(-2.0, 2.0, size=6)
        qdd = rng.uniform(-3.0, 3.0, size=6)
        tau = pin.rnea(puma_model, data, q, qd, qdd)
        F = np.linalg.solve(c.J0.T, tau)
        mu, p = mu_and_p(c, qd)
        xddot = classical_acceleration(puma_model, q, qd, qdd)
        assert relative_error(c.Lambda0 @ xddot + mu + p, F) < 1e-8
        assert relative_error(p, np.linalg.solve(c.J0.T, c.g)) < 1e-9
        np.testing.assert_allclose(c.J0.T @ mu, b_tilde(c, qd),
                                   atol=1e-8 * np.linalg.norm(b_tilde(c, qd)))


def test_redundant_7_dof_model_also_decouples(urdf_path, rng):
    """load_model is generic: leave the z load cell free -> a 7-dof (redundant) arm."""
    model = load_model(urdf_path, ['finger_load_cell_x', 'finger_load_cell_y'])
    assert model.nv == 7
    osm7 = OperationalSpaceModel(model, 'finger_contact')
    data = model.createData()
    q = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2, 0.001])
    c = osm7.compute(q)
    assert c.B_tilde.shape == (7, 21) and c.C_tilde.shape == (7, 7) and c.J0.shape == (6, 7)
    qd = rng.uniform(-1.0, 1.0, size=7)
    F_m_star = rng.uniform(-5.0, 5.0, size=6)
    tau = free_motion_torque(c, F_m_star, b_tilde(c, qd), c.g)
    qdd = pin.aba(model, data, q, qd, tau)
    assert relative_error(classical_acceleration(model, q, qd, qdd), F_m_star) < 1e-8


def test_coefficient_bounds_hold_everywhere_and_name_what_is_beyond(urdf_path, osm, rng):
    """The derived bounds hold anywhere in the joint limits, at singularities, on a 7-dof arm."""
    model = osm.model
    bounds = osm.coefficient_bounds()
    # R: at least the tip's distance from joint 1's origin anywhere
    configurations = [rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
                      for _ in range(300)] + list(SINGULAR_CONFIGURATIONS.values())
    models = [(osm, configurations)]
    model7 = load_model(urdf_path, ['finger_load_cell_x', 'finger_load_cell_y'])
    osm7 = OperationalSpaceModel(model7, 'finger_contact')
    models.append((osm7, [rng.uniform(model7.lowerPositionLimit, model7.upperPositionLimit)
                          for _ in range(100)]))
    for m, qs in models:
        b = m.coefficient_bounds()
        for q in qs:
            c = m.compute(q)
            assert b.problem(J0=c.J0, Lambda0=c.Lambda0, B_tilde=c.B_tilde, C_tilde=c.C_tilde,
                             g=c.g) is None
            assert np.linalg.norm(c.position) <= b.reach
    # beyond: the field, the entry, the value and the limit are named
    c = osm.compute(configurations[0])
    g = c.g.copy()
    g[2] = 1e30
    text = bounds.problem(J0=c.J0, g=g)
    assert text.startswith('g[2] = 1e+30') and f'{bounds.g:.6g}' in text, text
    assert 'J0[0, 0]' in bounds.problem(J0=np.full((6, 6), 1e6))
    assert 'nan' in bounds.problem(Lambda0=np.full((6, 6), np.nan))
    assert bounds.problem(Omega=np.eye(6), Omega_tilde=np.zeros((6, 6))) is None


def test_orientation_error_is_the_rotation_vector_in_r0(rng):
    for _ in range(50):
        R_d = pin.exp3(rng.normal(size=3))
        axis = rng.normal(size=3)
        phi = axis / np.linalg.norm(axis) * rng.uniform(0.0, 3.0)
        R = pin.exp3(phi) @ R_d  # rotation phi applied in R0
        np.testing.assert_allclose(orientation_error(R, R_d), phi, atol=1e-9)


def test_E_xr_quaternion_maps_omega_to_the_quaternion_rate(rng):
    """Central differences of the (x, y, z, w) quaternion of exp(omega t) R0, h = 1e-6."""
    for _ in range(20):
        R0 = pin.exp3(rng.normal(size=3))
        omega = rng.normal(size=3)
        h = 1e-6

        def quat(t):
            coeffs = pin.Quaternion(pin.exp3(omega * t) @ R0).coeffs()
            return coeffs if coeffs @ pin.Quaternion(R0).coeffs() >= 0 else -coeffs

        rate = (quat(h) - quat(-h)) / (2 * h)
        E = E_xr_quaternion(quat(0.0))
        np.testing.assert_allclose(E @ omega, rate, atol=1e-8)


def test_jacobian_for_representation_block_form(osm):
    q = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])
    c = osm.compute(q)
    quat = pin.Quaternion(c.rotation).coeffs()
    E = E_xr_quaternion(quat)
    J = jacobian_for_representation(c.J0, E)
    assert J.shape == (7, 6)
    np.testing.assert_array_equal(J[:3], c.J0[:3])
    full = np.zeros((7, 6))
    full[:3, :3] = np.eye(3)
    full[3:, 3:] = E
    np.testing.assert_allclose(J, full @ c.J0, atol=1e-15)
    np.testing.assert_allclose(jacobian_for_representation(c.J0, np.eye(6)), c.J0)
    with pytest.raises(ValueError, match='E: expected'):
        jacobian_for_representation(c.J0, np.eye(4))
