"""The task commander's rules (cosmos_control.commands): frames, selection, reach, segments."""

import dataclasses

from conftest import contact_task
from cosmos_control import continues_task, load_model, OperationalSpaceModel
from cosmos_control.commands import (BASE_FRAME, check_reachable, check_wrench_limits,
                                     finite_vector, frame_names, frame_pose, path_rotations,
                                     project_out, safe_norm, streamed_reference, to_base,
                                     wrench_selection)
from cosmos_control.task_specification import rotation_from_quaternion
from cosmos_description import load_robot
import numpy as np
import pytest

ROBOT = load_robot('puma560')
KIN = OperationalSpaceModel(load_model(ROBOT.urdf_path, ROBOT.load_cell_joints),
                            frame=ROBOT.contact_frame)
Q = np.asarray(ROBOT.home_q, dtype=float)


def test_base_link_is_identity_and_model_frames_are_known():
    p, R = frame_pose(KIN, Q, BASE_FRAME, 'header.frame_id')
    assert np.array_equal(p, np.zeros(3)) and np.array_equal(R, np.eye(3))
    names = frame_names(KIN)
    assert names[0] == BASE_FRAME and ROBOT.contact_frame in names
    assert 'universe' not in names


def test_a_pose_in_the_contact_frame_is_converted_with_the_kinematics():
    # 2 cm along the contact frame's z, same orientation: in R0 that is the tip's pose
    # moved 2 cm along its own z axis (the finger points down at home: z_c = -z0)
    p_tip, R_tip = KIN.contact_pose(Q)
    frame = frame_pose(KIN, Q, ROBOT.contact_frame, 'header.frame_id')
    p, R = to_base(frame, np.array([0.0, 0.0, 0.02]), np.eye(3))
    assert np.allclose(p, p_tip + 0.02 * R_tip[:, 2], atol=1e-12)
    assert np.allclose(R, R_tip, atol=1e-12)
    # and back: the tip's own pose is the origin of its frame
    p0, R0 = to_base(frame, np.zeros(3), np.eye(3))
    assert np.allclose(p0, p_tip, atol=1e-12) and np.allclose(R0, R_tip, atol=1e-12)


@pytest.mark.parametrize('frame', ['', 'world_frame', 'tool9'])
def test_an_unknown_frame_is_refused_naming_field_and_value(frame):
    with pytest.raises(ValueError) as err:
        frame_pose(KIN, Q, frame, 'path.header.frame_id')
    text = str(err.value)
    assert 'path.header.frame_id' in text and f"'{frame}'" in text and BASE_FRAME in text


@pytest.mark.parametrize('values', [[0.0, float('nan'), 1.0], [0.0, float('inf'), 1.0],
                                    [1.0, 2.0]])
def test_finite_vector_refuses(values):
    with pytest.raises(ValueError) as err:
        finite_vector('pose.position', values, 3)
    assert 'pose.position' in str(err.value)


def test_wrench_selection_derives_the_force_direction():
    f = np.array([0.0, 0.0, -5.0])
    R_f, sigma_f, R_r, sigma_r = wrench_selection(f, np.zeros(3))
    assert np.allclose(R_f[:, 2], [0.0, 0.0, -1.0])
    assert list(sigma_f) == [1, 1, 0] and list(sigma_r) == [1, 1, 1]
    assert np.allclose(R_r, np.eye(3))
    # a tilted force and a moment: z_f along the force, z_r along the moment
    f = np.array([1.0, 0.0, -1.0])
    m = np.array([0.0, 0.2, 0.0])
    R_f, sigma_f, R_r, sigma_r = wrench_selection(f, m)
    assert np.allclose(R_f[:, 2], f / np.linalg.norm(f))
    assert np.allclose(R_r[:, 2], [0.0, 1.0, 0.0])
    assert list(sigma_r) == [1, 1, 0]
    assert np.allclose(R_f.T @ R_f, np.eye(3), atol=1e-12)


def test_a_zero_wrench_selects_free_motion():
    R_f, sigma_f, _, sigma_r = wrench_selection(np.zeros(3), np.zeros(3))
    assert list(sigma_f) == [1, 1, 1] and list(sigma_r) == [1, 1, 1]
    assert np.allclose(R_f, np.eye(3))


def test_reach_is_checked_along_the_poses():
    p_tip, R_tip = KIN.contact_pose(Q)
    near = [(p_tip + np.array([0.0, 0.01 * k, 0.0]), R_tip) for k in range(5)]
    q = check_reachable(KIN, Q, near, lambda i: f'path at pose {i}')
    assert np.allclose(KIN.contact_pose(q)[0], near[-1][0], atol=1e-3)
    far = near + [(np.array([3.0, 0.0, 0.5]), R_tip)]
    with pytest.raises(ValueError) as err:
        check_reachable(KIN, Q, far, lambda i: f'path at pose {i}')
    assert 'path at pose 5' in str(err.value) and 'out of reach' in str(err.value)


def test_project_out_keeps_only_the_motion_across_the_force():
    u = np.array([0.0, 0.0, -1.0])
    origin = np.array([0.5, 0.0, 0.25])
    points = np.array([[0.5, 0.0, 0.30], [0.6, 0.1, 0.20]])
    out = project_out(points, u, origin)
    assert np.allclose(out[:, 2], 0.25) and np.allclose(out[:, :2], points[:, :2])


def test_a_streamed_segment_moves_along_the_force_only_by_the_approach():
    u = np.array([0.0, 0.0, -1.0])
    twist = np.array([0.05, 0.0, 0.01, 0.0, 0.0, 0.1])
    accel = np.array([0.0, 0.02, 0.3, 0.0, 0.0, 0.0])
    p, t, a = streamed_reference(np.array([0.5, 0.0, 0.3]), twist, accel, u, 0.004, 0.02)
    assert np.allclose(p, [0.5, 0.0, 0.296])
    assert np.allclose(t, [0.05, 0.0, -0.02, 0.0, 0.0, 0.1])   # 0.02 m/s along u = -z
    assert np.allclose(a, [0.0, 0.02, 0.0, 0.0, 0.0, 0.0])
    # without a force the sample goes through unchanged
    p, t, a = streamed_reference(np.array([0.5, 0.0, 0.3]), twist, accel)
    assert np.array_equal(t, twist) and np.array_equal(a, accel)


def test_a_segment_that_moves_only_the_reference_continues_the_task():
    first = contact_task()
    assert continues_task(first, contact_task(position_d=[0.56, -0.14, 0.25],
                                              twist_d=[0.0, 0.05, 0.0, 0.0, 0.0, 0.0],
                                              accel_d=[0.1, 0.0, 0.0, 0.0, 0.0, 0.0],
                                              twist_duration_s=0.0))
    assert not continues_task(None, first)


@pytest.mark.parametrize('changes', [
    {'mode': 1}, {'sigma_f': [1, 0, 0]}, {'force_frame': [0.0, 1.0, 0.0, 0.0]},
    {'wrench_d': [0.0, 0.0, -6.0, 0.0, 0.0, 0.0]}, {'sigma_r': [1, 1, 0]},
    {'force_rise_time_s': 0.02}, {'environment_stiffness': 1e4}])
def test_a_new_mode_selection_wrench_or_design_is_a_new_task(changes):
    assert not continues_task(contact_task(), contact_task(**changes))


def test_own_gains_must_match_too():
    first = contact_task()
    with_gains = dataclasses.replace(first, gains={'kp_position': 100.0})
    assert not continues_task(first, with_gains)
    assert continues_task(with_gains, dataclasses.replace(with_gains,
                                                          position_d=np.zeros(3)))


def test_a_wrench_beyond_the_limits_is_refused_naming_the_component():
    with pytest.raises(ValueError, match=r'^wrench.force.z = 1e\+308 N exceeds max_force_n '
                       r'50 N$'):
        check_wrench_limits([0.0, 0.0, 1e308], np.zeros(3), 50.0, 5.0)
    with pytest.raises(ValueError, match=r'^wrench.torque.x = -6 N m exceeds max_moment_nm '
                       r'5 N m$'):
        check_wrench_limits(np.zeros(3), [-6.0, 0.0, 0.0], 50.0, 5.0)
    # each component within, the magnitude beyond: 40 sqrt(2) N
    with pytest.raises(ValueError, match=r'^wrench.force: magnitude 56.5685 N exceeds '
                       r'max_force_n 50 N$'):
        check_wrench_limits([40.0, 40.0, 0.0], np.zeros(3), 50.0, 5.0)
    check_wrench_limits([0.0, 0.0, -50.0], [0.0, 5.0, 0.0], 50.0, 5.0)    # at the limits


def test_norms_and_frames_near_the_float_range_do_not_overflow():
    assert safe_norm([1e308, 1e308, 0.0]) == pytest.approx(np.sqrt(2.0) * 1e308, rel=1e-15)
    with np.errstate(over='ignore'):
        assert np.linalg.norm([1e308, 1e308, 0.0]) == np.inf   # what it guards against
    assert safe_norm(np.zeros(3)) == 0.0
    R_f, sigma_f, _, _ = wrench_selection(np.array([1e308, 1e308, 0.0]), np.zeros(3))
    np.testing.assert_allclose(R_f[:, 2], np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0), atol=1e-15)
    np.testing.assert_allclose(R_f.T @ R_f, np.eye(3), atol=1e-15)


def test_a_path_is_checked_all_at_once():
    rng = np.random.default_rng(3)
    quaternions = rng.normal(size=(50, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1)[:, None]
    rotations = path_rotations(rng.normal(size=(50, 3)), quaternions)
    for q, R in zip(quaternions, rotations):
        np.testing.assert_allclose(R, rotation_from_quaternion(q), rtol=0, atol=1e-15)
    positions = np.zeros((5, 3))
    positions[3, 1] = np.nan
    with pytest.raises(ValueError, match=r'^path.poses\[3\].pose.position = \[0.0, nan, 0.0\]'):
        path_rotations(positions, quaternions[:5])
    bad = quaternions[:5].copy()
    bad[2] = [0.0, 0.0, 0.0, 0.5]
    with pytest.raises(ValueError, match=r'^path.poses\[2\].pose.orientation: quaternion norm '
                       r'0.5 differs from 1 by more than the limit 0.001'):
        path_rotations(np.zeros((5, 3)), bad)
    bad[2] = [0.0, 0.0, 1e308, 1e308]               # finite, its norm's square is not
    with pytest.raises(ValueError, match=r'poses\[2\].pose.orientation: quaternion norm '
                       r'1.41421e\+308'):
        path_rotations(np.zeros((5, 3)), bad)
