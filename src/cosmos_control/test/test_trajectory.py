"""moving_reference: the desired pose moves on with the specification's constant twist."""

import math

from cosmos_control import moving_reference, orientation_error
import numpy as np
import pinocchio as pin
import pytest


def test_zero_twist_holds_the_pose(rng):
    p = rng.normal(size=3)
    R = pin.exp3(rng.normal(size=3))
    p_t, R_t, twist_t = moving_reference(p, R, np.zeros(6), 3.0)
    np.testing.assert_array_equal(p_t, p)
    np.testing.assert_array_equal(R_t, R)
    np.testing.assert_array_equal(twist_t, np.zeros(6))


def test_constant_twist_is_a_line_and_a_fixed_axis_rotation(rng):
    p = rng.normal(size=3)
    R = pin.exp3(rng.normal(size=3))
    twist = np.r_[0.05, -0.02, 0.01, 0.0, 0.0, 0.3]
    p_t, R_t, twist_t = moving_reference(p, R, twist, 2.0)
    np.testing.assert_array_equal(twist_t, twist)
    np.testing.assert_allclose(p_t, p + 2.0 * twist[:3], atol=1e-15)
    # turned by 0.6 rad about z0: the error vector of section 4 is that rotation
    np.testing.assert_allclose(orientation_error(R_t, R), [0.0, 0.0, 0.6], atol=1e-12)
    # and the finite rotation agrees with integrating omega in small steps
    R_steps = R.copy()
    for _ in range(2000):
        R_steps = pin.exp3(twist[3:] * 1e-3) @ R_steps
    np.testing.assert_allclose(R_t, R_steps, atol=1e-12)
    assert math.isclose(np.linalg.det(R_t), 1.0, abs_tol=1e-12)


@pytest.mark.parametrize('elapsed', [-1e-3, math.nan, math.inf])
def test_bad_elapsed_is_refused(elapsed):
    with pytest.raises(ValueError, match='elapsed'):
        moving_reference(np.zeros(3), np.eye(3), np.zeros(6), elapsed)


def test_bad_twist_shape_is_refused():
    with pytest.raises(ValueError, match='twist_d'):
        moving_reference(np.zeros(3), np.eye(3), np.zeros(3), 1.0)


def test_a_duration_stops_the_reference_where_the_motion_ends(rng):
    p = rng.normal(size=3)
    R = pin.exp3(rng.normal(size=3))
    twist = np.r_[0.05, 0.0, -0.01, 0.1, 0.0, 0.0]
    during = moving_reference(p, R, twist, 1.5, duration=4.0)
    np.testing.assert_allclose(during[0], p + 1.5 * twist[:3], atol=1e-15)
    np.testing.assert_array_equal(during[2], twist)
    for elapsed in (4.0, 9.0):
        p_t, R_t, twist_t = moving_reference(p, R, twist, elapsed, duration=4.0)
        np.testing.assert_allclose(p_t, p + 4.0 * twist[:3], atol=1e-15)
        np.testing.assert_allclose(orientation_error(R_t, R), [0.4, 0.0, 0.0], atol=1e-12)
        np.testing.assert_array_equal(twist_t, np.zeros(6))      # it holds still there
    with pytest.raises(ValueError, match='duration'):
        moving_reference(p, R, twist, 1.0, duration=-1.0)
