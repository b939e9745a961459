"""The value checks of received joint states (cosmos_nodes.samples), without ROS."""

import math

from cosmos_control import load_model
from cosmos_description import load_robot
from cosmos_nodes.samples import JointStateCheck, POSITION_SLACK_RAD, VELOCITY_SLACK
import numpy as np
import pytest
from sensor_msgs.msg import JointState


@pytest.fixture(scope='module')
def check():
    robot = load_robot()
    return JointStateCheck.of(load_model(robot.urdf_path, robot.load_cell_joints))


def state(position, velocity=None, names=None):
    msg = JointState()
    msg.name = list(names or load_robot().arm_joints)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in (velocity if velocity is not None else [0.0] * 6)]
    return msg


def test_the_arms_states_pass_and_each_bad_field_is_named(check):
    robot = load_robot()
    model = load_model(robot.urdf_path, robot.load_cell_joints)
    lower, upper, speed = model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit
    assert check.problem(state(robot.home_q)) is None
    # at the limits, moving at the limit speed: a state the arm can be in
    assert check.problem(state(upper, speed)) is None
    assert check.problem(state(lower - 0.99 * POSITION_SLACK_RAD, -speed)) is None
    cases = {
        'name =': state(robot.home_q, names=['a'] * 6),
        'position has 5 values': state(robot.home_q[:5]),
        'velocity = [nan': state(robot.home_q, [math.nan] + [0.0] * 5),
        'position = [inf': state([math.inf] + [0.0] * 5),
        'position[2] = 1e+30 rad: beyond joint3': state(np.r_[robot.home_q[:2], 1e30,
                                                              robot.home_q[3:]]),
        f'velocity[5] = {-VELOCITY_SLACK * speed[5] - 1:.6g} rad/s: more than': state(
            robot.home_q, np.r_[np.zeros(5), -VELOCITY_SLACK * speed[5] - 1.0]),
    }
    for expected, msg in cases.items():
        problem = check.problem(msg)
        assert problem is not None and problem.startswith(expected), (expected, problem)
    just_out = upper.copy()
    just_out[0] += POSITION_SLACK_RAD * 1.01
    assert 'joint1' in check.problem(state(just_out))


def test_a_joint_state_cannot_jump_further_than_a_joint_can_move(check):
    robot = load_robot()
    model = load_model(robot.urdf_path, robot.load_cell_joints)
    T = 0.005
    reach = VELOCITY_SLACK * np.asarray(model.velocityLimit) * T    # rad per tick
    q0 = np.asarray(robot.home_q, dtype=float)
    assert check.jump_problem(q0 + 1.0, 1, None, T) is None         # nothing to follow
    assert check.jump_problem(q0 + 0.99 * reach, 1, q0, T) is None
    assert check.jump_problem(q0 - 2.9 * reach, 3, q0, T) is None   # three ticks later
    for i in range(6):
        q = q0.copy()
        q[i] += 1.01 * reach[i]
        problem = check.jump_problem(q, 1, q0, T)
        assert problem is not None and problem.startswith(f'position[{i}] =')
        assert robot.arm_joints[i] in problem and '1 tick(s) before' in problem
    # a repeat or a sample stamped before the last one counts as one tick
    q = q0.copy()
    q[5] += 1.01 * reach[5]
    assert check.jump_problem(q, 0, q0, T) is not None
    assert check.jump_problem(q, -4, q0, T) is not None
