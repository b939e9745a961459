"""Inverse kinematics (cosmos_control.kinematics): validation's tolerances and 1e-10."""

from conftest import random_configurations
from cosmos_control import inverse_kinematics, orientation_error
from cosmos_control.kinematics import IK_ORIENTATION_TOLERANCE, IK_POSITION_TOLERANCE
import numpy as np
import pinocchio as pin
import pytest


def plain_newton(osm, q0, position, rotation, iterations: int = 200,
                 tolerance: float = 1e-10) -> np.ndarray:
    """
    Newton steps on the contact pose from q0: the experiments' solver before this library's.

    dq = lstsq(J0, e) with e = [p - p_t; log3(R R_t^T)], each step scaled to at most 0.2 rad,
    until |e| < tolerance; no joint limits.
    """
    q = np.array(q0, dtype=float)
    for _ in range(iterations):
        p, R = osm.contact_pose(q)
        err = np.r_[p - position, orientation_error(R, rotation)]
        if np.linalg.norm(err) < tolerance:
            return q
        step = np.linalg.lstsq(osm.compute(q).J0, err, rcond=None)[0]
        q = q - min(1.0, 0.2 / max(1e-12, float(np.abs(step).max()))) * step
    raise AssertionError(f'plain Newton: no convergence from {q0.tolist()}')


def test_ik_reaches_random_in_limit_poses_from_nearby(osm, limits_of, rng):
    lower, upper = limits_of
    for _ in range(60):
        q_target = rng.uniform(lower, upper)
        position, rotation = osm.contact_pose(q_target)
        q = np.clip(q_target + rng.uniform(-0.3, 0.3, 6), lower, upper)
        result = inverse_kinematics(osm, q, position, rotation)
        assert result.converged, (q_target, result)
        assert np.all(result.q >= lower) and np.all(result.q <= upper)
        p, R = osm.contact_pose(result.q)
        assert np.linalg.norm(p - position) < IK_POSITION_TOLERANCE
        assert np.linalg.norm(pin.log3(R @ rotation.T)) < IK_ORIENTATION_TOLERANCE


def test_ik_mostly_reaches_random_poses_from_unrelated_configurations(osm, limits_of, rng):
    """Far from the start several IK branches compete; the extra seeds find most."""
    lower, upper = limits_of
    found = 0
    for _ in range(60):
        position, rotation = osm.contact_pose(rng.uniform(lower, upper))
        found += inverse_kinematics(osm, rng.uniform(lower, upper), position,
                                    rotation).converged
    assert found >= 51, found        # measured 90 % on 300 such targets


def test_tight_tolerances_reach_1e_10_and_plain_newtons_solution(osm, limits_of, rng):
    """
    With 1e-10 m and 1e-10 rad the IK refines to them, and finds what Newton finds.

    Targets: forward-kinematics poses of in-limit configurations away from singularities;
    seeds within 0.2 rad (the experiments' start configurations are computed so, from the
    home pose). Newton converges quadratically there, so the two 1e-10 solutions of the
    same root differ by about 1e-10 / sigma_min(J0) at most: 1e-9 rad leaves margin.
    """
    lower, upper = limits_of
    for q_target in random_configurations(osm.model, rng, 40):
        position, rotation = osm.contact_pose(q_target)
        q0 = np.clip(q_target + rng.uniform(-0.2, 0.2, 6), lower, upper)
        result = inverse_kinematics(osm, q0, position, rotation, position_tolerance=1e-10,
                                    orientation_tolerance=1e-10)
        assert result.converged, (q0.tolist(), result)
        assert result.position_error < 1e-10 and result.orientation_error < 1e-10, result
        p, R = osm.contact_pose(result.q)
        assert np.linalg.norm(p - position) < 1e-10
        assert np.linalg.norm(orientation_error(R, rotation)) < 1e-10
        np.testing.assert_allclose(result.q, plain_newton(osm, q0, position, rotation),
                                   rtol=0.0, atol=1e-9)


def test_default_tolerances_stop_at_the_validations(osm):
    """Without tolerances the result is the validation's (1 mm, 0.01 rad), not refined."""
    q_target = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])
    position, rotation = osm.contact_pose(q_target)
    q0 = q_target + 0.2
    coarse = inverse_kinematics(osm, q0, position, rotation)
    assert coarse.converged
    assert coarse.position_error < IK_POSITION_TOLERANCE
    assert coarse.orientation_error < IK_ORIENTATION_TOLERANCE
    fine = inverse_kinematics(osm, q0, position, rotation, 1e-12, 1e-12)
    assert fine.converged and fine.position_error < 1e-12 and fine.orientation_error < 1e-12
    assert fine.position_error < coarse.position_error


@pytest.mark.parametrize('kwargs, field', [({'position_tolerance': 0.0}, 'position_tolerance'),
                                           ({'orientation_tolerance': -1e-3},
                                            'orientation_tolerance'),
                                           ({'position_tolerance': float('nan')},
                                            'position_tolerance'),
                                           ({'orientation_tolerance': 'tight'},
                                            'orientation_tolerance')])
def test_bad_tolerances_are_refused(osm, kwargs, field):
    with pytest.raises(ValueError, match=f'{field} = .*must be a finite number > 0'):
        inverse_kinematics(osm, np.zeros(6), np.zeros(3), np.eye(3), **kwargs)


def test_unreachable_target_with_tight_tolerances_is_not_converged(osm):
    q = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])
    position, rotation = osm.contact_pose(q)
    far = inverse_kinematics(osm, q, position + [2.0, 0.0, 0.0], rotation, 1e-10, 1e-10)
    assert not far.converged and far.position_error > 1.0
