"""Control laws: eq. 9, 14, 17, 18, 22, the servo split and saturation."""

import dataclasses

from cosmos_control import (
    active_force_command,
    b_tilde,
    block_gains,
    block_torque,
    BlockGains,
    commanded_torque,
    damping_command,
    default_block_gains,
    DEFAULT_GAINS,
    EndEffectorState,
    fixed_gains,
    free_motion_torque,
    impact_transition_torque,
    Mode,
    motion_command,
    orientation_error,
    saturate,
    servo_contribution,
    TaskReference,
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


def block_diagonal(translation, rotation) -> np.ndarray:
    """Return the (6, 6) gain blockdiag(K_t, K_r) of two block gains (scalar k: k I)."""
    K = np.zeros((6, 6))
    for rows, gain in ((slice(0, 3), translation), (slice(3, 6), rotation)):
        K[rows, rows] = np.eye(3) * gain if np.ndim(gain) == 0 else gain
    return K


@pytest.fixture
def coeffs(osm):
    return osm.compute(Q)


def gains_of(k_p: float = 0.0, k_v: float = 0.0, K_f: float = 0.0, K_vf: float = 0.0,
             K_fdot: float = 0.0) -> BlockGains:
    """Return BlockGains with the named gains, the others 0."""
    return BlockGains(k_p, k_v, K_f, K_vf, K_fdot)


def free_reference(position_d, rotation_d, twist_d=None, accel_d=None) -> TaskReference:
    """Return a free-motion TaskReference (Omega = I, Omega_tilde = 0)."""
    return TaskReference(Mode.FREE_MOTION, np.eye(6), np.zeros((6, 6)), position_d, rotation_d,
                         twist_d, accel_d)


def test_motion_command_eq_9(rng):
    R_d = pin.exp3(rng.normal(size=3))
    p_d = rng.normal(size=3)
    twist_d, accel_d = rng.normal(size=6), rng.normal(size=6)
    six = gains_of(k_p=block_gains(100.0, 50.0), k_v=block_gains(20.0, 10.0))
    # zero error: F* is the feed-forward acceleration
    F = motion_command(free_reference(p_d, R_d, twist_d, accel_d),
                       EndEffectorState(p_d, R_d, twist_d), six)
    np.testing.assert_allclose(F, accel_d, atol=1e-12)
    # position, orientation and velocity errors, each with its own gain
    e_p, phi, e_v = rng.normal(size=3), 0.3 * rng.normal(size=3), rng.normal(size=6)
    F = motion_command(free_reference(p_d, R_d, twist_d),
                       EndEffectorState(p_d + e_p, pin.exp3(phi) @ R_d, twist_d + e_v), six)
    np.testing.assert_allclose(F[:3], -100.0 * e_p - 20.0 * e_v[:3], atol=1e-10)
    np.testing.assert_allclose(F[3:], -50.0 * phi - 10.0 * e_v[3:], atol=1e-9)
    # diagonal and full-matrix gains, per block and on all six rows
    kp = np.array([1.0, 2.0, 3.0])
    at_rest = EndEffectorState(p_d + e_p, R_d, np.zeros(6))
    for k_p in (kp, np.diag(kp)):
        F = motion_command(free_reference(p_d, R_d), at_rest, gains_of(k_p=k_p), 'translation')
        np.testing.assert_allclose(F, -kp * e_p, atol=1e-12)
    for k_p in (np.r_[kp, kp], np.diag(np.r_[kp, kp])):
        F = motion_command(free_reference(p_d, R_d), at_rest, gains_of(k_p=k_p))
        np.testing.assert_allclose(F[:3], -kp * e_p, atol=1e-12)
    with pytest.raises(ValueError, match=r'gains\.k_p.*\(2,\)'):
        motion_command(free_reference(p_d, R_d), EndEffectorState(p_d, R_d, np.zeros(6)),
                       gains_of(k_p=[1.0, 2.0]), 'translation')
    with pytest.raises(ValueError, match=r'state\.twist: expected shape \(6,\)'):
        motion_command(free_reference(p_d, R_d), EndEffectorState(p_d, R_d, np.zeros(3)),
                       gains_of(1.0, 1.0))


def test_each_block_is_its_rows_of_the_six_row_command(rng):
    """motion_command, damping_command, active_force_command: a block gives its rows."""
    spec = random_spec(rng)
    for mode in Mode:
        reference = TaskReference(mode, spec.Omega, spec.Omega_tilde, rng.normal(size=3),
                                  pin.exp3(rng.normal(size=3)), rng.normal(size=6),
                                  rng.normal(size=6), rng.normal(size=6))
        state = EndEffectorState(rng.normal(size=3), pin.exp3(rng.normal(size=3)),
                                 rng.normal(size=6), rng.normal(size=6), rng.normal(size=6))
        blocks = {'translation': BlockGains(*(rng.normal(size=(3, 3)) for _ in range(5))),
                  'rotation': BlockGains(*(rng.normal(size=(3, 3)) for _ in range(5)))}
        six = BlockGains(*(block_diagonal(t, r)
                           for t, r in zip(blocks['translation'], blocks['rotation'])))
        for command, args in ((motion_command, (reference, state)),
                              (damping_command, (state,)),
                              (active_force_command, (reference, state))):
            whole = command(*args, six)
            for block, rows in (('translation', slice(0, 3)), ('rotation', slice(3, 6))):
                np.testing.assert_allclose(command(*args, blocks[block], block), whole[rows],
                                           rtol=1e-12, atol=1e-12)


def test_approach_keeps_the_pose_error_only_along_omega(rng):
    """APPROACH: F_m* = xddot_d - k_p Omega e - k_v (xdot - xdot_d) (eq. 9, e projected)."""
    spec = random_spec(rng)
    reference = TaskReference(Mode.APPROACH, spec.Omega, spec.Omega_tilde, rng.normal(size=3),
                              pin.exp3(0.3 * rng.normal(size=3)), rng.normal(size=6),
                              rng.normal(size=6))
    state = EndEffectorState(rng.normal(size=3), pin.exp3(0.3 * rng.normal(size=3)),
                             rng.normal(size=6))
    gains = gains_of(k_p=block_gains(400.0, 300.0), k_v=block_gains(40.0, 30.0))
    error = np.r_[state.position - reference.position_d,
                  orientation_error(state.rotation, reference.rotation_d)]
    expected = (reference.accel_d - gains.k_p * (spec.Omega @ error)
                - gains.k_v * (state.twist - reference.twist_d))
    np.testing.assert_allclose(motion_command(reference, state, gains), expected, rtol=1e-12,
                               atol=1e-12)
    free = motion_command(reference._replace(mode=Mode.FREE_MOTION), state, gains)
    np.testing.assert_allclose(free, expected - gains.k_p * (spec.Omega_tilde @ error),
                               rtol=1e-12, atol=1e-12)


def test_active_force_and_damping_commands(rng):
    spec = random_spec(rng)
    F_s, F_d, Fdot = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    K_f = block_gains(2.0, 0.5)
    reference = TaskReference(Mode.CONTACT, spec.Omega, spec.Omega_tilde, np.zeros(3),
                              np.eye(3), F_d=F_d)
    state = EndEffectorState(np.zeros(3), np.eye(3), np.zeros(6), F_s)
    F_a = active_force_command(reference, state, gains_of(K_f=K_f))
    np.testing.assert_allclose(F_a, spec.Omega_tilde @ (F_d + K_f * (F_d - F_s)), atol=1e-12)
    np.testing.assert_allclose(spec.Omega @ F_a, np.zeros(6), atol=1e-12)  # force dirs only
    F_a_rate = active_force_command(reference, state._replace(Fdot_s=Fdot),
                                    gains_of(K_f=K_f, K_fdot=0.01))
    np.testing.assert_allclose(F_a_rate, F_a - 0.01 * spec.Omega_tilde @ Fdot, atol=1e-12)
    twist = rng.normal(size=6)
    np.testing.assert_allclose(
        damping_command(EndEffectorState(np.zeros(3), np.eye(3), twist), gains_of(K_vf=30.0)),
        -30.0 * twist)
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
    reference = TaskReference(Mode.CONTACT, spec.Omega, spec.Omega_tilde, coeffs.position,
                              coeffs.rotation, F_d=F_d)
    at_rest = EndEffectorState(coeffs.position, coeffs.rotation, np.zeros(6), F_s=F_d)
    gains = gains_of(K_f=4.0, K_vf=50.0)
    F_a = active_force_command(reference, at_rest, gains)
    F_s_star = damping_command(at_rest, gains)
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
    reference = TaskReference(Mode.CONTACT, mixed, np.zeros((6, 6)), coeffs.position,
                              coeffs.rotation)
    state = EndEffectorState(coeffs.position, coeffs.rotation, z)
    with pytest.raises(ValueError, match='Omega: must be block diagonal'):
        servo_contribution('translation', coeffs, reference, state, gains_of(1.0, 1.0))
    with pytest.raises(ValueError, match="block:.*'wrist'"):
        servo_contribution('wrist', coeffs, reference, state, gains_of(1.0, 1.0))
    # the rule the servos apply to every coefficients message on arrival
    from cosmos_control.control_laws import check_block_diagonal
    check_block_diagonal(np.eye(6), np.zeros((6, 6)))
    with pytest.raises(ValueError, match='Omega_tilde: .*entry 0.25'):
        coupled = np.zeros((6, 6))
        coupled[5, 1] = -0.25
        check_block_diagonal(np.eye(6), coupled)


def test_mode_reads_as_its_label():
    """str() and f-strings give the label (logs, errors); int() and ':d' the TaskSpec code."""
    assert [mode.label for mode in Mode] == ['free_motion', 'impact_transition', 'contact',
                                             'approach', 'contact_lost']
    assert [str(mode) for mode in Mode] == [mode.label for mode in Mode]
    assert f'task specification 3 accepted: {Mode.CONTACT}' == \
        'task specification 3 accepted: contact'
    assert f'{Mode.APPROACH:>10}|{Mode.CONTACT:d}|{Mode.IMPACT_TRANSITION!r}' == \
        '  approach|2|<Mode.IMPACT_TRANSITION: 1>'
    assert '%s' % Mode.FREE_MOTION == 'free_motion' and int(Mode.APPROACH) == 3
    assert all(Mode.parse(mode.label) is mode for mode in Mode)


@pytest.mark.parametrize('mode', list(Mode))
def test_servo_contribution_high_level_matches_the_full_law(coeffs, rng, mode):
    """
    Two servos from poses, wrenches and per-block gains, plus b_tilde + g, equal eq. 17/18/14.

    The reference builds full F* vectors with the six-row motion_command,
    active_force_command and damping_command and per-block diagonal gains; APPROACH keeps
    the position error only along Omega (built here, not by motion_command's own APPROACH
    projection). Summation order differs: 1e-12 relative.
    """
    gains = {'translation': BlockGains(400.0, 40.0, 2.0, 60.0, 0.01),
             'rotation': BlockGains(300.0, 30.0, 1.5, 40.0, 0.02)}
    for _ in range(10):
        spec = random_spec(rng)
        qd = rng.normal(size=6)
        bt = b_tilde(coeffs, qd)
        twist = coeffs.J0 @ qd
        position_d = coeffs.position + 0.01 * rng.normal(size=3)
        rotation_d = pin.exp3(0.05 * rng.normal(size=3)) @ coeffs.rotation
        twist_d, accel_d = rng.normal(size=6), rng.normal(size=6)
        F_d, F_s, Fdot_s = rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        reference = TaskReference(mode, spec.Omega, spec.Omega_tilde, position_d, rotation_d,
                                  twist_d, accel_d, F_d)
        state = EndEffectorState(coeffs.position, coeffs.rotation, twist, F_s, Fdot_s)
        parts = sum(servo_contribution(block, coeffs, reference, state, g)
                    for block, g in gains.items())
        six = BlockGains(*(block_gains(gains['translation'][i], gains['rotation'][i])
                           for i in range(5)))
        kp = six.k_p
        position_ref = coeffs.position
        if mode is Mode.APPROACH:  # no position error along the force directions
            position_ref = position_d + spec.Omega[:3, :3] @ (coeffs.position - position_d)
        F_m_star = motion_command(reference._replace(mode=Mode.FREE_MOTION),
                                  state._replace(position=position_ref), six)
        if mode is Mode.APPROACH:
            # rotation block: drop the orientation error along the moment directions too
            delta_phi = orientation_error(coeffs.rotation, rotation_d)
            F_m_star[3:] += kp[3:] * (spec.Omega_tilde[3:, 3:] @ delta_phi)
        F_a_star = active_force_command(reference, state, six)
        F_s_star = damping_command(state, six)
        total = commanded_torque(mode, coeffs, spec.Omega, spec.Omega_tilde, F_m_star,
                                 F_a_star, F_s_star, bt, coeffs.g)
        np.testing.assert_allclose(parts + bt + coeffs.g, total, rtol=1e-12,
                                   atol=1e-12 * np.linalg.norm(total))


@pytest.mark.parametrize('mode', list(Mode))
def test_servo_contribution_with_the_gains_in_force(coeffs, rng, mode):
    """
    GainsInForce.block gives the servo its 3 x 3 force gains in R0: same as the full law.

    The force gains of a design are R_f diag(k) R_f^T in R0 (not diagonal in R0); the
    reference uses them on all six rows as block diagonal matrices. 1e-12 relative.
    """
    R_f = pin.exp3(rng.normal(size=3))
    gains = fixed_gains(dict(DEFAULT_GAINS, k_fdot=0.01, k_mdot=0.02))
    gains = dataclasses.replace(gains, K_f=R_f @ np.diag([0.0, 0.0, 3.0]) @ R_f.T,
                                K_vf=R_f @ np.diag([0.0, 0.0, 200.0]) @ R_f.T)
    blocks = {block: gains.block(block) for block in ('translation', 'rotation')}
    assert blocks['translation'].K_f.shape == (3, 3)
    six = BlockGains(*(block_diagonal(t, r)
                       for t, r in zip(blocks['translation'], blocks['rotation'])))
    spec = random_spec(rng)
    qd = rng.normal(size=6)
    reference = TaskReference(mode, spec.Omega, spec.Omega_tilde,
                              coeffs.position + 0.01 * rng.normal(size=3),
                              pin.exp3(0.05 * rng.normal(size=3)) @ coeffs.rotation,
                              rng.normal(size=6), rng.normal(size=6), rng.normal(size=6))
    state = EndEffectorState(coeffs.position, coeffs.rotation, coeffs.J0 @ qd,
                             rng.normal(size=6), rng.normal(size=6))
    parts = sum(servo_contribution(block, coeffs, reference, state, g)
                for block, g in blocks.items())
    z = np.zeros(6)
    total = commanded_torque(mode, coeffs, spec.Omega, spec.Omega_tilde,
                             motion_command(reference, state, six),
                             active_force_command(reference, state, six),
                             damping_command(state, six), z, z)
    np.testing.assert_allclose(parts, total, rtol=1e-12, atol=1e-12 * np.linalg.norm(total))


def test_default_block_gains_are_the_default_gains():
    translation = default_block_gains('translation')
    assert (translation.k_p, translation.k_v, translation.K_fdot) == (
        DEFAULT_GAINS['kp_position'], DEFAULT_GAINS['kv_position'], DEFAULT_GAINS['k_fdot'])
    np.testing.assert_array_equal(translation.K_f, DEFAULT_GAINS['k_f'] * np.eye(3))
    np.testing.assert_array_equal(translation.K_vf, DEFAULT_GAINS['k_vf'] * np.eye(3))
    rotation = default_block_gains('rotation')
    assert (rotation.k_p, rotation.k_v, rotation.K_fdot) == (
        DEFAULT_GAINS['kp_orientation'], DEFAULT_GAINS['kv_orientation'],
        DEFAULT_GAINS['k_mdot'])
    np.testing.assert_array_equal(rotation.K_f, DEFAULT_GAINS['k_m'] * np.eye(3))
    np.testing.assert_array_equal(rotation.K_vf, DEFAULT_GAINS['k_vm'] * np.eye(3))
    assert (translation.k_i, translation.K_if, rotation.k_i, rotation.K_if) == (
        DEFAULT_GAINS['ki_position'], DEFAULT_GAINS['k_if'], DEFAULT_GAINS['ki_orientation'],
        DEFAULT_GAINS['k_im'])
    kp, kv, K_f, K_vf, K_fdot, k_i, K_if = fixed_gains(DEFAULT_GAINS).block('translation')
    assert (kp, kv, K_fdot) == (translation.k_p, translation.k_v, translation.K_fdot)
    with pytest.raises(ValueError, match="block:.*'wrist'"):
        default_block_gains('wrist')


def test_saturate(puma_model):
    limits = np.array(puma_model.effortLimit)  # the URDF's peak torques
    # over, inside, zero, under, inside, at the limit
    tau = limits * np.array([2.0, -0.05, 0.0, -2.0, 0.25, 1.0])
    np.testing.assert_array_equal(saturate(tau, limits),
                                  limits * np.array([1.0, -0.05, 0.0, -1.0, 0.25, 1.0]))
    scaled = saturate(tau, limits, method='scale')
    assert np.all(np.abs(scaled) <= limits * (1 + 1e-12))
    np.testing.assert_allclose(scaled / np.linalg.norm(scaled), tau / np.linalg.norm(tau))
    np.testing.assert_array_equal(saturate(tau / 10.0, limits, method='scale'), tau / 10.0)
    with pytest.raises(ValueError, match='limits'):
        saturate(tau, -limits)
    with pytest.raises(ValueError, match="method.*'wrap'"):
        saturate(tau, limits, method='wrap')
