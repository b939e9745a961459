"""Control laws: eq. 9, 14, 17, 18, 22, the servo split and saturation."""

from cosmos_control import (
    active_force_command,
    b_tilde,
    block_gains,
    block_torque,
    commanded_torque,
    damping_command,
    free_motion_torque,
    impact_transition_torque,
    Mode,
    motion_command,
    orientation_error,
    saturate,
    servo_contribution,
    TaskSpecification,
    unified_torque,
)
import numpy as np
import pinocchio as pin
import pytest

Q = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])


def random_spec(rng) -> TaskSpecification:
    x, y, z, w = rng.normal(size=4)
    R_f = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    x, y, z, w = rng.normal(size=4)
    R_r = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
    return TaskSpecification.from_flags(R_f=R_f, sigma_f=rng.integers(0, 2, 3), R_r=R_r,
                                        sigma_r=rng.integers(0, 2, 3))


@pytest.fixture
def coeffs(osm):
    return osm.compute(Q)


def test_motion_command_eq_9(rng):
    R_d = pin.exp3(rng.normal(size=3))
    p_d = rng.normal(size=3)
    twist_d, accel_d = rng.normal(size=6), rng.normal(size=6)
    # zero error: F* is the feed-forward acceleration
    F = motion_command(p_d, R_d, twist_d, p_d, R_d, twist_d, accel_d, 100.0, 20.0, 50.0, 10.0)
    np.testing.assert_allclose(F, accel_d, atol=1e-12)
    # position, orientation and velocity errors, each with its own gain
    e_p, phi, e_v = rng.normal(size=3), 0.3 * rng.normal(size=3), rng.normal(size=6)
    F = motion_command(p_d + e_p, pin.exp3(phi) @ R_d, twist_d + e_v, p_d, R_d, twist_d, None,
                       100.0, 20.0, 50.0, 10.0)
    np.testing.assert_allclose(F[:3], -100.0 * e_p - 20.0 * e_v[:3], atol=1e-10)
    np.testing.assert_allclose(F[3:], -50.0 * phi - 10.0 * e_v[3:], atol=1e-9)
    # diagonal and full-matrix gains
    kp = np.array([1.0, 2.0, 3.0])
    F = motion_command(p_d + e_p, R_d, None, p_d, R_d, None, None, kp, 0.0, np.diag(kp), 0.0)
    np.testing.assert_allclose(F[:3], -kp * e_p, atol=1e-12)
    with pytest.raises(ValueError, match=r'kp_pos.*\(2,\)'):
        motion_command(p_d, R_d, None, p_d, R_d, None, None, [1.0, 2.0], 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match=r'twist: expected shape \(6,\)'):
        motion_command(p_d, R_d, np.zeros(3), p_d, R_d, None, None, 1.0, 1.0, 1.0, 1.0)


def test_active_force_and_damping_commands(rng):
    spec = random_spec(rng)
    F_s, F_d, Fdot = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    K_f = block_gains(2.0, 0.5)
    F_a = active_force_command(F_s, F_d, spec.Omega_tilde, K_f)
    np.testing.assert_allclose(F_a, spec.Omega_tilde @ (F_d + K_f * (F_d - F_s)), atol=1e-12)
    np.testing.assert_allclose(spec.Omega @ F_a, np.zeros(6), atol=1e-12)  # force dirs only
    F_a_rate = active_force_command(F_s, F_d, spec.Omega_tilde, K_f, Fdot_s=Fdot, K_fdot=0.01)
    np.testing.assert_allclose(F_a_rate, F_a - 0.01 * spec.Omega_tilde @ Fdot, atol=1e-12)
    twist = rng.normal(size=6)
    np.testing.assert_allclose(damping_command(twist, 30.0), -30.0 * twist)
    np.testing.assert_array_equal(block_gains(1.0, 2.0), [1.0, 1.0, 1.0, 2.0, 2.0, 2.0])


def test_unified_torque_is_eq_17_and_reduces_to_eq_14_and_18(coeffs, rng):
    spec = random_spec(rng)
    qd = rng.normal(size=6)
    bt = b_tilde(coeffs, qd)
    F_m, F_a, F_s = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    J0, L = coeffs.J0, coeffs.Lambda0
    Omega, Omega_t = spec.Omega, spec.Omega_tilde
    expected = J0.T @ (L @ Omega @ F_m + L @ Omega_t @ F_s + Omega_t @ F_a) + bt + coeffs.g
    np.testing.assert_allclose(
        unified_torque(coeffs, Omega, Omega_t, F_m, F_a, F_s, bt, coeffs.g), expected,
        rtol=1e-12, atol=1e-12)
    # eq. 14: Omega = I, Omega_tilde = 0
    np.testing.assert_allclose(
        unified_torque(coeffs, np.eye(6), np.zeros((6, 6)), F_m, F_a, F_s, bt, coeffs.g),
        free_motion_torque(coeffs, F_m, bt, coeffs.g), rtol=1e-12, atol=1e-12)
    # eq. 18 is eq. 17 without the force term
    np.testing.assert_allclose(
        impact_transition_torque(coeffs, Omega, Omega_t, F_m, F_s, bt, coeffs.g),
        unified_torque(coeffs, Omega, Omega_t, F_m, np.zeros(6), F_s, bt, coeffs.g),
        rtol=1e-12, atol=1e-12)


def test_selection_hides_commands_in_the_wrong_directions(coeffs, rng):
    """F_m* along force directions and F_a*, F_s* along motion directions have no effect."""
    spec = random_spec(rng)
    F_m, F_a, F_s = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    z = np.zeros(6)
    base = unified_torque(coeffs, spec.Omega, spec.Omega_tilde, F_m, F_a, F_s, z, z)
    junk = rng.normal(size=6)
    moved = unified_torque(coeffs, spec.Omega, spec.Omega_tilde,
                           F_m + spec.Omega_tilde @ junk, F_a + spec.Omega @ junk,
                           F_s + spec.Omega @ junk, z, z)
    np.testing.assert_allclose(moved, base, atol=1e-10 * np.linalg.norm(base))


def test_static_contact_applies_the_desired_wrench(coeffs, rng):
    """
    At rest with F_s = F_d, F_m* = 0: F = J0^-T (Gamma - g) = Omega_tilde F_d.

    Gamma = J0^T F (eq. 6) with F the wrench applied to the environment: this fixes the
    sign convention of F_d and F_s.
    """
    spec = TaskSpecification.from_flags(sigma_f=(1, 1, 0), sigma_r=(1, 1, 1))
    F_d = np.array([3.0, -2.0, -10.0, 0.5, 0.2, 0.1])  # press down 10 N
    F_a = active_force_command(F_d, F_d, spec.Omega_tilde, 4.0)
    F_s_star = damping_command(np.zeros(6), 50.0)
    tau = unified_torque(coeffs, spec.Omega, spec.Omega_tilde, np.zeros(6), F_a, F_s_star,
                         np.zeros(6), coeffs.g)
    F = np.linalg.solve(coeffs.J0.T, tau - coeffs.g)
    np.testing.assert_allclose(F, [0.0, 0.0, -10.0, 0.0, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize('mode', list(Mode))
def test_servo_contributions_sum_to_the_full_torque(coeffs, rng, mode):
    """
    Check translation + rotation + b_tilde + g == commanded_torque, in every mode.

    The split only regroups the sum J0^T (sum_j Lambda0[:, j] y_j + ...): the difference is
    floating-point summation order, ~1e-15 relative; 1e-12 leaves margin.
    """
    for _ in range(20):
        spec = random_spec(rng)
        qd = rng.normal(size=6)
        bt = b_tilde(coeffs, qd)
        F_m, F_a, F_s = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        args = (coeffs, spec.Omega, spec.Omega_tilde, F_m, F_a, F_s)
        parts = (block_torque('translation', *args, mode=mode)
                 + block_torque('rotation', *args, mode=mode))
        total = commanded_torque(mode, *args, bt, coeffs.g)
        np.testing.assert_allclose(parts + bt + coeffs.g, total, rtol=1e-12,
                                   atol=1e-12 * np.linalg.norm(total))


def test_servo_blocks_use_only_their_own_entries(coeffs, rng):
    spec = random_spec(rng)
    F = [rng.normal(size=6) for _ in range(3)]
    args = (coeffs, spec.Omega, spec.Omega_tilde)
    translation = block_torque('translation', *args, *F)
    changed = [f.copy() for f in F]
    for f in changed:
        f[3:] = rng.normal(size=3)  # rotation entries are the other processor's business
    np.testing.assert_array_equal(block_torque('translation', *args, *changed),
                                  translation)


def test_free_motion_mode_ignores_the_specification(coeffs, rng):
    spec = random_spec(rng)
    F_m = rng.normal(size=6)
    z = np.zeros(6)
    tau = commanded_torque('free_motion', coeffs, spec.Omega, spec.Omega_tilde, F_m,
                           rng.normal(size=6), rng.normal(size=6), z, z)
    np.testing.assert_allclose(tau, coeffs.J0.T @ coeffs.Lambda0 @ F_m, atol=1e-12)


def test_mode_parsing_and_servo_refusals(coeffs):
    assert Mode.parse('contact') is Mode.CONTACT
    assert Mode.parse(1) is Mode.IMPACT_TRANSITION
    assert Mode.parse(Mode.FREE_MOTION) is Mode.FREE_MOTION
    assert Mode.parse('transition') is Mode.IMPACT_TRANSITION  # ImpactTransition phases
    assert Mode.parse('approach') is Mode.APPROACH
    assert int(Mode.CONTACT) == 2  # cosmos_interfaces/TaskSpec MODE_CONTACT
    with pytest.raises(ValueError, match="mode:.*'sliding'"):
        Mode.parse('sliding')
    with pytest.raises(ValueError, match='mode:.*7'):
        Mode.parse(7)
    z = np.zeros(6)
    with pytest.raises(ValueError, match="block:.*'wrist'"):
        block_torque('wrist', coeffs, np.eye(6), np.zeros((6, 6)), z, z, z)
    mixed = np.eye(6)
    mixed[0, 4] = 0.1
    with pytest.raises(ValueError, match='Omega: must be block diagonal'):
        block_torque('rotation', coeffs, mixed, np.zeros((6, 6)), z, z, z)


@pytest.mark.parametrize('mode', list(Mode))
def test_servo_contribution_high_level_matches_the_full_law(coeffs, rng, mode):
    """
    Two servos from poses, wrenches and per-block gains, plus b_tilde + g, equal eq. 17/18/14.

    The reference builds full F* vectors with motion_command, active_force_command and
    damping_command and per-block diagonal gains; APPROACH keeps the position error only
    along Omega. Summation order differs: 1e-12 relative.
    """
    gains = {'translation': (400.0, 40.0, 2.0, 60.0, 0.01),
             'rotation': (300.0, 30.0, 1.5, 40.0, 0.02)}
    for _ in range(10):
        spec = random_spec(rng)
        qd = rng.normal(size=6)
        bt = b_tilde(coeffs, qd)
        twist = coeffs.J0 @ qd
        position_d = coeffs.position + 0.01 * rng.normal(size=3)
        rotation_d = pin.exp3(0.05 * rng.normal(size=3)) @ coeffs.rotation
        twist_d, accel_d = rng.normal(size=6), rng.normal(size=6)
        F_d, F_s, Fdot_s = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        kwargs = {'mode': mode, 'J0': coeffs.J0, 'Lambda0': coeffs.Lambda0,
                  'Omega': spec.Omega, 'Omega_tilde': spec.Omega_tilde,
                  'position': coeffs.position, 'rotation': coeffs.rotation, 'twist': twist,
                  'position_d': position_d, 'rotation_d': rotation_d, 'twist_d': twist_d,
                  'accel_d': accel_d, 'F_d': F_d, 'F_s': F_s, 'Fdot_s': Fdot_s}
        parts = sum(servo_contribution(block, **kwargs, kp=g[0], kv=g[1], k_force=g[2],
                                       k_damping=g[3], k_rate=g[4])
                    for block, g in gains.items())
        kp, kv, k_f, k_vf, k_rate = (block_gains(gains['translation'][i], gains['rotation'][i])
                                     for i in range(5))
        position_ref = coeffs.position
        if mode is Mode.APPROACH:  # no position error along the force directions
            position_ref = position_d + spec.Omega[:3, :3] @ (coeffs.position - position_d)
        F_m_star = motion_command(position_ref, coeffs.rotation, twist, position_d, rotation_d,
                                  twist_d, accel_d, kp[:3], kv[:3], kp[3:], kv[3:])
        if mode is Mode.APPROACH:
            # rotation block: drop the orientation error along the moment directions too
            delta_phi = orientation_error(coeffs.rotation, rotation_d)
            F_m_star[3:] += kp[3:] * (spec.Omega_tilde[3:, 3:] @ delta_phi)
        F_a_star = active_force_command(F_s, F_d, spec.Omega_tilde, k_f, Fdot_s, k_rate)
        F_s_star = damping_command(twist, k_vf)
        total = commanded_torque(mode, coeffs, spec.Omega, spec.Omega_tilde, F_m_star,
                                 F_a_star, F_s_star, bt, coeffs.g)
        np.testing.assert_allclose(parts + bt + coeffs.g, total, rtol=1e-12,
                                   atol=1e-12 * np.linalg.norm(total))


def test_saturate():
    limits = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    tau = np.array([200.0, -10.0, 0.0, -50.0, 5.0, 21.3])
    np.testing.assert_array_equal(saturate(tau, limits),
                                  [97.6, -10.0, 0.0, -24.2, 5.0, 21.3])
    scaled = saturate(tau, limits, method='scale')
    assert np.all(np.abs(scaled) <= limits * (1 + 1e-12))
    np.testing.assert_allclose(scaled / np.linalg.norm(scaled), tau / np.linalg.norm(tau))
    np.testing.assert_array_equal(saturate(tau / 10.0, limits, method='scale'), tau / 10.0)
    with pytest.raises(ValueError, match='limits'):
        saturate(tau, -limits)
    with pytest.raises(ValueError, match="method.*'wrap'"):
        saturate(tau, limits, method='wrap')
