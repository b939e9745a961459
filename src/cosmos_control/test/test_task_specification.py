"""Task specification matrices, eq. 1-4: identities, conventions and refused inputs."""

import dataclasses

from cosmos_control import (
    force_frame_from_normal,
    rotation_from_quaternion,
    sigma_from_flags,
    TaskSpecification,
    validate_rotation,
)
import numpy as np
import pinocchio as pin
import pytest

# Omega is built from an exactly re-orthonormalised R (validate_rotation); each entry is a
# sum of three products of O(1) numbers, so identities hold to a few ulp: 1e-12 is ~5000
# ulp of headroom and still catches any real error (which would be O(1)).
TIGHT = 1e-12


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """Uniform random rotation, via a normalised Gaussian quaternion and Pinocchio."""
    x, y, z, w = rng.normal(size=4)
    return pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()


def random_flags(rng: np.random.Generator) -> np.ndarray:
    return rng.integers(0, 2, size=3)


def test_sigma_from_flags_is_the_diagonal_of_eq_1():
    np.testing.assert_array_equal(sigma_from_flags([1, 0, 1]), np.diag([1.0, 0.0, 1.0]))
    np.testing.assert_array_equal(sigma_from_flags((True, False, False)),
                                  np.diag([1.0, 0.0, 0.0]))


@pytest.mark.parametrize('flags, value_text', [
    ([1, 0], '[1, 0]'),                      # wrong length
    ([1, 0, 1, 1], '[1, 0, 1, 1]'),
    ([1.0, float('nan'), 0.0], 'nan'),       # non-finite
    ([1.0, float('inf'), 0.0], 'inf'),
    ([1, 0.5, 0], '0.5'),                    # non-binary
    ([2, 0, 0], '2'),
    ([-1, 0, 0], '-1'),
    ([1, 1e-12, 0], '1e-12'),                # "nearly 0" is still not exactly 0
    ('abc', 'abc'),
])
def test_sigma_from_flags_refuses_with_field_and_value(flags, value_text):
    with pytest.raises(ValueError) as info:
        sigma_from_flags(flags, field='sigma_r')
    message = str(info.value)
    assert 'sigma_r' in message
    assert value_text in message


def test_omega_identities_for_random_frames_and_flags(rng):
    for _ in range(200):
        spec = TaskSpecification.from_flags(R_f=random_rotation(rng), sigma_f=random_flags(rng),
                                            R_r=random_rotation(rng), sigma_r=random_flags(rng))
        Omega, Omega_tilde = spec.Omega, spec.Omega_tilde
        np.testing.assert_allclose(Omega + Omega_tilde, np.eye(6), atol=TIGHT)
        np.testing.assert_array_equal(Omega, Omega.T)  # symmetrised exactly
        np.testing.assert_array_equal(Omega_tilde, Omega_tilde.T)
        np.testing.assert_allclose(Omega @ Omega, Omega, atol=TIGHT)
        np.testing.assert_allclose(Omega_tilde @ Omega_tilde, Omega_tilde, atol=TIGHT)
        np.testing.assert_allclose(Omega @ Omega_tilde, np.zeros((6, 6)), atol=TIGHT)
        # rank of the projector = number of free-motion flags
        assert np.trace(Omega) == pytest.approx(spec.sigma_f.sum() + spec.sigma_r.sum(),
                                                abs=TIGHT)
        # block diagonal (eq. 3, 4): translations and rotations are never mixed
        assert not np.any(Omega[:3, 3:]) and not np.any(Omega[3:, :3])
        # eq. 3 literally, with the paper's S_f = R_f^T
        S_f = spec.S_f
        np.testing.assert_allclose(Omega[:3, :3], S_f.T @ spec.Sigma_f @ S_f, atol=TIGHT)
        np.testing.assert_allclose(Omega_tilde[3:, 3:],
                                   spec.S_r.T @ (np.eye(3) - spec.Sigma_r) @ spec.S_r,
                                   atol=TIGHT)


def test_frame_convention_columns_are_task_axes_in_r0(rng):
    """Check sigma = (1, 1, 0): Omega passes x_f, y_f and removes z_f (3rd column of R_f)."""
    R_f = random_rotation(rng)
    spec = TaskSpecification.from_flags(R_f=R_f, sigma_f=(1, 1, 0))
    x_f, y_f, z_f = R_f.T
    block = spec.Omega[:3, :3]
    np.testing.assert_allclose(block @ x_f, x_f, atol=TIGHT)
    np.testing.assert_allclose(block @ y_f, y_f, atol=TIGHT)
    np.testing.assert_allclose(block @ z_f, np.zeros(3), atol=TIGHT)
    np.testing.assert_allclose(spec.Omega_tilde[:3, :3], np.outer(z_f, z_f), atol=TIGHT)


def test_quaternion_is_ros_xyzw_order():
    """90 deg about x0: (x, y, z, w) = (sin 45, 0, 0, cos 45); z_f = Rx(90) z0 = -y0."""
    s = np.sqrt(0.5)
    spec = TaskSpecification.from_flags(R_f=[s, 0.0, 0.0, s], sigma_f=(1, 1, 0))
    np.testing.assert_allclose(spec.R_f[:, 2], [0.0, -1.0, 0.0], atol=TIGHT)
    np.testing.assert_allclose(spec.Omega_tilde[:3, :3], np.diag([0.0, 1.0, 0.0]), atol=TIGHT)


def test_quaternion_and_matrix_inputs_agree(rng):
    for _ in range(20):
        x, y, z, w = rng.normal(size=4)
        quat = pin.Quaternion(w, x, y, z).normalized()
        R = quat.toRotationMatrix()
        xyzw = quat.coeffs()  # Eigen stores (x, y, z, w)
        np.testing.assert_allclose(rotation_from_quaternion(xyzw), R, atol=TIGHT)
        flags = random_flags(rng)
        a = TaskSpecification.from_flags(R_f=xyzw, sigma_f=flags, R_r=xyzw, sigma_r=flags)
        b = TaskSpecification.from_flags(R_f=R, sigma_f=flags, R_r=R, sigma_r=flags)
        np.testing.assert_allclose(a.Omega, b.Omega, atol=TIGHT)


def test_paper_example_table_contact_and_free_motion_default():
    spec = TaskSpecification.from_flags(sigma_f=(1, 1, 0))  # push along z0, slide in x, y
    np.testing.assert_array_equal(spec.Omega, np.diag([1.0, 1, 0, 1, 1, 1]))
    np.testing.assert_array_equal(spec.Omega_tilde, np.diag([0.0, 0, 1, 0, 0, 0]))
    free = TaskSpecification.free_motion()
    np.testing.assert_array_equal(free.Omega, np.eye(6))
    np.testing.assert_array_equal(free.Omega_tilde, np.zeros((6, 6)))


def test_quaternion_slightly_off_is_normalised():
    # |q| - 1 = 5e-4 < 1e-3: accepted, result is an exact rotation
    R = rotation_from_quaternion([0.0, 0.0, 0.0, 1.0005])
    np.testing.assert_allclose(R, np.eye(3), atol=TIGHT)


@pytest.mark.parametrize('quat, texts', [
    ([0.0, 0.0, 0.0, 1.01], ['q_bad', '1.01', '0.001']),     # norm, value and limit
    ([0.0, 0.0, 0.0, 0.5], ['q_bad', '0.5', '0.001']),
    ([0.0, float('nan'), 0.0, 1.0], ['q_bad', 'nan']),
    ([0.0, 0.0, 1.0], ['q_bad', '(3,)']),
])
def test_quaternion_refused_with_field_norm_and_limit(quat, texts):
    with pytest.raises(ValueError) as info:
        rotation_from_quaternion(quat, field='q_bad')
    for text in texts:
        assert text in str(info.value)


def test_validate_rotation_refusals_name_field_value_and_limit():
    with pytest.raises(ValueError, match=r'R_test.*shape \(2, 2\)'):
        validate_rotation(np.eye(2), 'R_test')
    bad = np.eye(3)
    bad[0, 1] = float('nan')
    with pytest.raises(ValueError, match=r'R_test.*finite.*nan'):
        validate_rotation(bad, 'R_test')
    sheared = np.eye(3)
    sheared[0, 1] = 1e-3  # ||R^T R - I|| = 1.4e-3 > 1e-6
    with pytest.raises(ValueError) as info:
        validate_rotation(sheared, 'R_test')
    message = str(info.value)
    assert 'R_test' in message and '0.00141' in message and '1e-06' in message
    with pytest.raises(ValueError) as info:
        validate_rotation(np.diag([1.0, 1.0, -1.0]), 'R_test')  # a reflection
    message = str(info.value)
    assert 'R_test' in message and 'det(R) = -1' in message and 'limit 0' in message


def test_validate_rotation_accepts_rounding_and_returns_exact_rotation(rng):
    R = random_rotation(rng) + 1e-8 * rng.normal(size=(3, 3))  # ~1e-8 < 1e-6: accepted
    R_exact = validate_rotation(R)
    np.testing.assert_allclose(R_exact.T @ R_exact, np.eye(3), atol=TIGHT)
    np.testing.assert_allclose(R_exact, R, atol=1e-7)


def test_task_specification_refuses_invalid_fields():
    with pytest.raises(ValueError, match=r'sigma_f.*0\.5'):
        TaskSpecification.from_flags(sigma_f=(1, 0.5, 0))
    with pytest.raises(ValueError, match=r'sigma_r.*\(2,\)'):
        TaskSpecification.from_flags(sigma_r=(1, 0))
    with pytest.raises(ValueError, match=r'R_f.*norm 2'):
        TaskSpecification.from_flags(R_f=[0.0, 0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match=r'R_r.*det'):
        TaskSpecification(R_r=-np.eye(3))


def test_task_specification_is_frozen_and_read_only():
    spec = TaskSpecification.from_flags(sigma_f=(1, 1, 0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.sigma_f = np.ones(3)
    with pytest.raises(ValueError):
        spec.Omega[0, 0] = 5.0  # numpy refuses writes to a read-only array
    with pytest.raises(ValueError):
        spec.R_f[0, 0] = 5.0


def test_force_frame_from_normal_projects_the_normal_out(rng):
    """A configuration-varying task: force along the local normal of a sphere."""
    x_hint = None
    previous = None
    for angle in np.linspace(0.0, 2.5, 60):
        n = np.array([np.sin(angle), 0.3 * np.sin(2 * angle), np.cos(angle)])
        R_f = force_frame_from_normal(n, x_hint=x_hint)
        n_unit = n / np.linalg.norm(n)
        np.testing.assert_allclose(R_f[:, 2], n_unit, atol=TIGHT)
        np.testing.assert_allclose(R_f.T @ R_f, np.eye(3), atol=TIGHT)
        assert np.linalg.det(R_f) == pytest.approx(1.0, abs=TIGHT)
        spec = TaskSpecification.from_flags(R_f=R_f, sigma_f=(1, 1, 0))
        np.testing.assert_allclose(spec.Omega[:3, :3] @ n, np.zeros(3), atol=TIGHT)
        np.testing.assert_allclose(spec.Omega_tilde[:3, :3] @ n, n, atol=TIGHT)
        tangent = np.cross(n_unit, rng.normal(size=3))
        np.testing.assert_allclose(spec.Omega[:3, :3] @ tangent, tangent, atol=TIGHT)
        if previous is not None:  # hint = previous x_f: the frame turns continuously
            assert np.linalg.norm(R_f - previous) < 0.2
        previous, x_hint = R_f, R_f[:, 0]


def test_force_frame_from_normal_parallel_hint_falls_back():
    R_f = force_frame_from_normal([1.0, 0.0, 0.0])  # default hint x0 is parallel to n
    np.testing.assert_allclose(R_f[:, 2], [1.0, 0.0, 0.0], atol=TIGHT)
    np.testing.assert_allclose(R_f.T @ R_f, np.eye(3), atol=TIGHT)


@pytest.mark.parametrize('n, text', [
    ([0.0, 0.0, 0.0], 'below the limit'),
    ([0.0, float('nan'), 1.0], 'nan'),
    ([0.0, 1.0], '[0.0, 1.0]'),
])
def test_force_frame_from_normal_refusals(n, text):
    with pytest.raises(ValueError) as info:
        force_frame_from_normal(n, field='surface_normal')
    assert 'surface_normal' in str(info.value) and text in str(info.value)
