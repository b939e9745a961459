"""
The dynamically consistent null space and the posture servo (cosmos_control.nullspace).

On the Franka Panda of example-robot-data (7 joints, the fingers locked, operational point
panda_hand_tcp), against Pinocchio's own M (crba), J and plain inverses, and on the PUMA
(n = 6), where there is no null space.
"""

import math
import os
import sysconfig

from cosmos_control import (
    DEFAULT_POSTURE_GAINS,
    dynamically_consistent_inverse,
    joint_limit_acceleration,
    joint_position_limits,
    load_model,
    null_space_projector,
    null_space_torque,
    OperationalSpaceModel,
    posture_acceleration,
    posture_torque,
    PostureGains,
    projector_of,
)
import numpy as np
import pinocchio as pin
import pytest

PANDA_URDF = os.path.join(sysconfig.get_paths()['purelib'], 'cmeel.prefix', 'share',
                          'example-robot-data', 'robots', 'panda_description', 'urdf',
                          'panda.urdf')
if not os.path.isfile(PANDA_URDF):
    pytest.skip(f'example-robot-data not installed (no {PANDA_URDF}): no 7-dof arm; pip '
                'install -r scripts/requirements.txt', allow_module_level=True)

PANDA_FINGERS = ('panda_finger_joint1', 'panda_finger_joint2')
PANDA_FRAME = 'panda_hand_tcp'
#: Franka's 'ready' pose, rad.
PANDA_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
COUNT = 25                      # random configurations per test
EPS = np.finfo(float).eps
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope='module')
def panda():
    return load_model(PANDA_URDF, PANDA_FINGERS)


@pytest.fixture(scope='module')
def panda_osm(panda):
    return OperationalSpaceModel(panda, PANDA_FRAME)


@pytest.fixture(scope='module')
def panda_limits(panda):
    return joint_position_limits(panda)


def unclamped_configurations(osm, rng, count):
    """
    Return ``count`` (q, Coefficients) within the joint limits where Lambda0 is not clamped.

    About one uniform draw in twenty on the Panda comes within the default clamp
    (sigma_min 1e-3) of a singularity; there Lambda0 is not the exact inverse and the
    identities hold only approximately (tested separately).
    """
    lower, upper = osm.model.lowerPositionLimit, osm.model.upperPositionLimit
    out = []
    while len(out) < count:
        q = rng.uniform(lower, upper)
        coeffs = osm.compute(q)
        if not coeffs.clamped:
            out.append((q, coeffs))
    return out


def reference_terms(model, q):
    """Return (J, M, M^-1, Lambda) straight from Pinocchio and plain inverses (no clamp)."""
    data = model.createData()
    M = pin.crba(model, data, q).copy()
    M = np.triu(M) + np.triu(M, 1).T             # crba fills the upper triangle
    M_inv = np.linalg.inv(M)
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId(PANDA_FRAME), _LWA)
    return J, M, M_inv, np.linalg.inv(J @ M_inv @ J.T)


def norm(a):
    return float(np.linalg.norm(a, 2))


def test_panda_model_is_redundant(panda, panda_limits):
    assert panda.nv == 7
    lower, upper = panda_limits
    np.testing.assert_array_equal(lower, panda.lowerPositionLimit)
    np.testing.assert_array_equal(upper, panda.upperPositionLimit)
    assert (lower < upper).all() and np.isfinite(lower).all() and np.isfinite(upper).all()


def test_projector_equals_its_definition_from_pinocchio(panda, panda_osm, rng):
    worst = 0.0
    for q, coeffs in unclamped_configurations(panda_osm, rng, COUNT):
        J, _, M_inv, Lambda = reference_terms(panda, q)
        reference = np.eye(7) - J.T @ (M_inv @ J.T @ Lambda).T      # I - J0^T Jbar^T
        N_T = projector_of(coeffs)
        error = norm(N_T - reference) / norm(reference)
        worst = max(worst, error)
        np.testing.assert_array_equal(
            N_T, null_space_projector(coeffs.J0, coeffs.M_inv, coeffs.Lambda0))
        Jbar = dynamically_consistent_inverse(coeffs.J0, coeffs.M_inv, coeffs.Lambda0)
        assert norm(Jbar - M_inv @ J.T @ Lambda) <= 1e-9 * norm(Jbar)
    assert worst <= 1e-9


def test_null_space_torque_gives_no_operational_acceleration(panda_osm, rng):
    # J0 M^-1 N_T Gamma_0 is 0 in exact arithmetic. Computed, it is J0 M^-1 Gamma_0 minus
    # Lambda0_inv Lambda0 (J0 M^-1 Gamma_0): rounding leaves about eps cond(Lambda0_inv)
    # times the size of the terms, ||J0|| ||M^-1|| ||N_T|| ||Gamma_0||. Unclamped Panda
    # configurations have cond(Lambda0_inv) < 1e6 (asserted), so eps cond < 2.3e-10 and
    # 1e-9 of that scale is above the rounding, far below any real acceleration.
    worst = 0.0
    for _, coeffs in unclamped_configurations(panda_osm, rng, COUNT):
        assert np.linalg.cond(coeffs.Lambda0_inv) < 1e6
        N_T = projector_of(coeffs)
        for _ in range(3):
            Gamma_0 = rng.normal(scale=20.0, size=7)               # N m
            xddot = coeffs.J0 @ coeffs.M_inv @ null_space_torque(N_T, Gamma_0)
            scale = (norm(coeffs.J0) * norm(coeffs.M_inv) * norm(N_T)
                     * float(np.linalg.norm(Gamma_0)))
            worst = max(worst, float(np.linalg.norm(xddot)) / scale)
            # and the torque is not all projected away: the null space is 1-dimensional
            assert np.linalg.norm(N_T @ Gamma_0) > 1e-6 * np.linalg.norm(Gamma_0)
    assert worst <= 1e-9


def test_inverse_and_projector_identities(panda_osm, rng):
    for _, coeffs in unclamped_configurations(panda_osm, rng, COUNT):
        J0 = coeffs.J0
        Jbar = dynamically_consistent_inverse(J0, coeffs.M_inv, coeffs.Lambda0)
        N_T = projector_of(coeffs)
        assert Jbar.shape == (7, 6) and N_T.shape == (7, 7)
        np.testing.assert_allclose(J0 @ Jbar, np.eye(6), rtol=0.0, atol=1e-9)
        assert norm(N_T @ N_T - N_T) <= 1e-9 * norm(N_T)                 # idempotent
        assert norm(N_T @ J0.T) <= 1e-9 * norm(N_T) * norm(J0)            # N_T J0^T = 0
        assert np.linalg.matrix_rank(N_T, tol=1e-6 * norm(N_T)) == 1     # 7 - 6
        # the posture's M a reaches the joints as N a, N = I - Jbar J0 (module docstring)
        M_inv_N_T_M = coeffs.M_inv @ N_T @ coeffs.M
        assert norm(M_inv_N_T_M - (np.eye(7) - Jbar @ J0)) <= 1e-9 * norm(M_inv_N_T_M)


def test_clamped_lambda0_leaks_as_documented(panda):
    # a floor sigma_min above the smallest eigenvalue of Lambda0_inv at the ready pose
    # clamps it (module docstring): the null-space torque keeps the fraction
    # 1 - l / sigma_min of the operational acceleration along the clamped direction
    clamping = OperationalSpaceModel(panda, PANDA_FRAME, sigma_min=0.2)
    coeffs = clamping.compute(PANDA_Q)
    assert coeffs.clamped
    N_T = projector_of(coeffs)
    Gamma_0 = np.array([3.0, -2.0, 1.0, 4.0, -1.0, 2.0, 0.5])
    l, V = np.linalg.eigh(coeffs.Lambda0_inv)
    expected = V @ np.diag(1.0 - l / np.maximum(l, 0.2)) @ V.T @ (
        coeffs.J0 @ coeffs.M_inv @ Gamma_0)
    leak = coeffs.J0 @ coeffs.M_inv @ N_T @ Gamma_0
    np.testing.assert_allclose(leak, expected, rtol=0.0, atol=1e-9 * np.linalg.norm(expected))
    assert np.linalg.norm(leak) > 1e-3 * np.linalg.norm(coeffs.J0 @ coeffs.M_inv @ Gamma_0)
    assert norm(N_T @ N_T - N_T) > 1e-6                      # no longer a projector


def test_puma_has_no_null_space_at_home(robot):
    model = load_model(robot.urdf_path, robot.load_cell_joints)
    coeffs = OperationalSpaceModel(model, robot.contact_frame).compute(robot.home_q)
    assert model.nv == 6 and not coeffs.clamped
    N_T = projector_of(coeffs)
    assert norm(N_T) <= 1e-9 * norm(np.eye(6))           # J0 square, invertible: N_T = 0
    Jbar = dynamically_consistent_inverse(coeffs.J0, coeffs.M_inv, coeffs.Lambda0)
    np.testing.assert_allclose(Jbar, np.linalg.inv(coeffs.J0), rtol=0.0,
                               atol=1e-9 * norm(np.linalg.inv(coeffs.J0)))


def test_forward_dynamics_null_space_torque_moves_the_elbow_not_the_hand(
        panda, panda_osm, panda_limits, rng):
    data = panda.createData()
    elbow = panda.getFrameId('panda_link4')
    zero = np.zeros(7)
    lower, upper = panda_limits
    worst = 0.0
    for q, coeffs in unclamped_configurations(panda_osm, rng, COUNT):
        q_posture = np.clip(q + rng.uniform(-0.5, 0.5, size=7), lower, upper)
        Gamma_0 = posture_torque(q, zero, q_posture, coeffs.M, DEFAULT_POSTURE_GAINS,
                                 lower, upper)
        Gamma = null_space_torque(projector_of(coeffs), Gamma_0)
        g = pin.computeGeneralizedGravity(panda, data, q)
        qdd = pin.aba(panda, data, q, zero, g + Gamma)              # qd = 0: b = 0
        J, _, M_inv, _ = reference_terms(panda, q)
        xddot = J @ qdd                                             # Jdot qd = 0 at qd = 0
        worst = max(worst, float(np.linalg.norm(xddot))
                    / (norm(J) * norm(M_inv) * float(np.linalg.norm(Gamma))))
        assert np.linalg.norm(qdd) > 1e-3                           # rad/s^2: the arm moves
        pin.forwardKinematics(panda, data, q, zero, qdd)
        elbow_acc = pin.getFrameClassicalAcceleration(panda, data, elbow, _LWA).linear
        assert np.linalg.norm(elbow_acc) > 1e-4                     # m/s^2: the elbow does
    assert worst <= 1e-9


# --- the posture servo ------------------------------------------------------------------

def far_from_limits(lower, upper, rng, margin):
    """Return a configuration more than ``margin`` from every limit."""
    return rng.uniform(lower + 1.01 * margin, upper - 1.01 * margin)


def test_default_posture_gains_are_critically_damped():
    g = DEFAULT_POSTURE_GAINS
    assert (g.k_p, g.k_v) == (25.0, 10.0)
    assert g.k_v == pytest.approx(2.0 * math.sqrt(g.k_p))
    assert g.k_limit >= 0.0 and g.limit_margin_rad > 0.0


def test_posture_torque_far_from_limits_is_the_m_weighted_pd(panda_osm, panda_limits, rng):
    lower, upper = panda_limits
    gains = DEFAULT_POSTURE_GAINS
    for _ in range(COUNT):
        q = far_from_limits(lower, upper, rng, gains.limit_margin_rad)
        M = panda_osm.compute(q).M
        zero = np.zeros(7)
        np.testing.assert_array_equal(
            posture_torque(q, zero, q, M, gains, lower, upper), zero)
        np.testing.assert_array_equal(joint_limit_acceleration(q, lower, upper, gains), zero)
        q_posture = far_from_limits(lower, upper, rng, gains.limit_margin_rad)
        qd = rng.normal(size=7)
        expected = M @ (-gains.k_p * (q - q_posture) - gains.k_v * qd)
        np.testing.assert_allclose(posture_torque(q, qd, q_posture, M, gains, lower, upper),
                                   expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def test_the_nodes_product_form_is_the_projected_posture_torque(panda_osm, panda_limits, rng):
    # the posture servo node forms N^T M once per update and applies it to a each tick:
    # (N^T M) a = N^T (M a) = N^T Gamma_0, to the rounding of two 7 x 7 products
    lower, upper = panda_limits
    gains = DEFAULT_POSTURE_GAINS
    for _ in range(COUNT):
        q = rng.uniform(lower, upper)          # near limits too: a_limit acts
        q_posture = rng.uniform(lower, upper)
        qd = rng.normal(size=7)
        coeffs = panda_osm.compute(q)
        N_T = projector_of(coeffs)
        a = posture_acceleration(q, qd, q_posture, gains, lower, upper)
        Gamma_0 = posture_torque(q, qd, q_posture, coeffs.M, gains, lower, upper)
        np.testing.assert_allclose(coeffs.M @ a, Gamma_0, rtol=0,
                                   atol=1e-13 * np.abs(Gamma_0).max())
        expected = null_space_torque(N_T, Gamma_0)
        np.testing.assert_allclose((N_T @ coeffs.M) @ a, expected, rtol=0,
                                   atol=1e-12 * np.abs(Gamma_0).max())


@pytest.mark.parametrize('side', ['lower', 'upper'])
def test_limit_term_pushes_away_inside_the_margin_and_vanishes_outside(
        panda_osm, panda_limits, side):
    lower, upper = panda_limits
    gains = PostureGains(k_p=25.0, k_v=10.0, k_limit=100.0, limit_margin_rad=0.2)
    margin = gains.limit_margin_rad
    away = 1.0 if side == 'lower' else -1.0           # the direction away from the limit
    middle = 0.5 * (lower + upper)
    for joint in range(7):
        limit = lower[joint] if side == 'lower' else upper[joint]
        previous = None
        for distance in (0.3, 0.2 + 1e-12, 0.2, 0.15, 0.1, 0.05, 0.0, -0.05):
            q = middle.copy()
            q[joint] = limit + away * distance
            a = joint_limit_acceleration(q, lower, upper, gains)
            others = np.delete(a, joint)
            np.testing.assert_array_equal(others, np.zeros(6))
            expected = away * gains.k_limit * max(0.0, margin - distance)
            assert a[joint] == pytest.approx(expected, abs=1e-9)
            if distance < margin:
                assert away * a[joint] > 0.0                       # pushes away
                assert away * a[joint] > away * previous           # grows nearer the limit
            elif distance > margin:
                assert a[joint] == 0.0
            else:                               # limit + margin - limit: margin to rounding
                assert a[joint] == pytest.approx(0.0, abs=1e-12)
            previous = a[joint]
            # the torque is M times it: at q = q_posture, qd = 0, M^-1 Gamma_0 = a_limit
            M = panda_osm.compute(q).M
            Gamma_0 = posture_torque(q, np.zeros(7), q, M, gains, lower, upper)
            np.testing.assert_allclose(np.linalg.solve(M, Gamma_0), a, rtol=0.0, atol=1e-9)


def test_limit_term_is_continuous_at_the_margin(panda_limits):
    lower, upper = panda_limits
    gains = DEFAULT_POSTURE_GAINS
    margin, h = gains.limit_margin_rad, 1e-9
    middle = 0.5 * (lower + upper)
    for joint in range(7):
        for limit, away in ((lower[joint], 1.0), (upper[joint], -1.0)):
            values = []
            for distance in (margin - h, margin, margin + h):
                q = middle.copy()
                q[joint] = limit + away * distance
                values.append(joint_limit_acceleration(q, lower, upper, gains)[joint])
            assert values[1] == pytest.approx(0.0, abs=1e-12)
            assert abs(values[0] - values[2]) <= 2.0 * gains.k_limit * h
            assert values[2] == 0.0


def test_limit_term_with_infinite_limits_and_overlapping_margins():
    gains = DEFAULT_POSTURE_GAINS
    q = np.array([0.0, 0.05])
    a = joint_limit_acceleration(q, [-math.inf, -0.1], [math.inf, 0.1], gains)
    assert a[0] == 0.0
    # both limits within the margin: the two terms add, k_limit (0.05 - 0.15)
    assert a[1] == pytest.approx(gains.k_limit * ((0.2 - 0.15) - (0.2 - 0.05)))


@pytest.mark.parametrize('field,value,name', [
    ('k_p', 0.0, 'k_p_posture'), ('k_p', -1.0, 'k_p_posture'), ('k_p', math.nan, 'k_p_posture'),
    ('k_p', math.inf, 'k_p_posture'),
    ('k_v', 0.0, 'k_v_posture'), ('k_v', -1.0, 'k_v_posture'), ('k_v', math.nan, 'k_v_posture'),
    ('k_limit', -1.0, 'k_limit'), ('k_limit', math.nan, 'k_limit'),
    ('limit_margin_rad', 0.0, 'limit_margin_rad'), ('limit_margin_rad', -0.1, 'limit_margin_rad'),
    ('limit_margin_rad', math.nan, 'limit_margin_rad'),
    ('k_v', 'fast', 'k_v_posture'),
])
def test_posture_gains_refused_naming_the_field(field, value, name):
    fields = {'k_p': 25.0, 'k_v': 10.0, 'k_limit': 100.0, 'limit_margin_rad': 0.2}
    fields[field] = value
    with pytest.raises(ValueError, match=rf'^{name} = {value!r}: must be'):
        PostureGains(**fields)


def test_posture_gains_message_states_the_limit_and_why():
    with pytest.raises(ValueError) as info:
        PostureGains(k_p=25.0, k_v=-1.0, k_limit=100.0, limit_margin_rad=0.2)
    assert str(info.value) == ('k_v_posture = -1.0: must be a finite number > 0 1/s (zero or '
                               'negative damping pumps energy into the null-space motion)')
    assert PostureGains(1, 2, 0, 1).k_limit == 0.0               # no limit avoidance: allowed


def test_posture_torque_refuses_bad_inputs_naming_them(panda_limits):
    lower, upper = panda_limits
    q, zero, M, g = np.zeros(7), np.zeros(7), np.eye(7), DEFAULT_POSTURE_GAINS
    cases = [
        (lambda: posture_torque(np.full(7, math.nan), zero, q, M, g, lower, upper), '^q = '),
        (lambda: posture_torque(q, np.zeros(6), q, M, g, lower, upper),
         r'^qd = .*expected shape \(7,\).*got shape \(6,\)'),
        (lambda: posture_torque(q, zero, [0.0] * 6 + [math.inf], M, g, lower, upper),
         '^q_posture = '),
        (lambda: posture_torque(q, zero, q, np.eye(6), g, lower, upper),
         r'^M: expected a finite \(7, 7\) matrix'),
        (lambda: posture_torque(q, zero, q, M, {'k_p': 1.0}, lower, upper), '^gains = '),
        (lambda: posture_torque(q, zero, q, M, g, upper, lower),
         r'^lower\[0\] = 2.8973, upper\[0\] = -2.8973: expected lower <= upper'),
        (lambda: posture_torque(q, zero, q, M, g, np.full(7, math.nan), upper), '^lower = '),
        (lambda: null_space_torque(np.eye(6), zero), r'^N_T: expected a finite \(7, 7\)'),
        (lambda: null_space_projector(np.zeros((6, 7)), np.eye(6), np.eye(6)),
         r'^M_inv: expected a finite \(7, 7\)'),
        (lambda: dynamically_consistent_inverse(np.zeros(6), np.eye(6), np.eye(6)), '^J0: '),
    ]
    for call, pattern in cases:
        with pytest.raises(ValueError, match=pattern):
            call()


def test_joint_position_limits_refuses_a_joint_without_limits():
    model = pin.Model()
    model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), 'spinner')   # continuous
    with pytest.raises(ValueError, match="^joint 'spinner': nq = 2, nv = 1"):
        joint_position_limits(model)
