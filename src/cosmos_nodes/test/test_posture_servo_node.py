"""The posture servo node alone: its parameters and the robots it refuses (n <= 6)."""

from cosmos_control.nullspace import DEFAULT_POSTURE_GAINS
from cosmos_description import load_robot
from cosmos_nodes.parameters import ParameterError
from cosmos_nodes.posture_servo_node import PostureServoNode
import pytest
from rclpy.parameter import Parameter


def make(overrides):
    """Return a posture servo of ``overrides`` (its robot's URDF; conftest.ros: the PUMA's)."""
    values = {'urdf_path': load_robot(overrides['robot']).urdf_path, **overrides}
    return PostureServoNode(parameter_overrides=[Parameter(k, value=v)
                                                 for k, v in values.items()])


def test_a_six_joint_robot_has_no_null_space_to_serve(ros):
    with pytest.raises(ParameterError) as err:
        make({'robot': 'puma560'})
    assert "'robot' = 'puma560'" in str(err.value) and '6 joints' in str(err.value)


@pytest.mark.parametrize('name, value, field', [
    ('kv_posture', 0.0, 'k_v_posture'), ('kv_posture', -2.0, 'k_v_posture'),
    ('kp_posture', -25.0, 'k_p_posture'), ('limit_margin_rad', 0.0, 'limit_margin_rad'),
    ('k_limit', -1.0, 'k_limit')])
def test_bad_gains_at_start_up_are_refused_naming_them(ros, name, value, field):
    with pytest.raises(ParameterError) as err:
        make({'robot': 'panda', name: value})
    assert field in str(err.value) and repr(value) in str(err.value), str(err.value)


def test_the_posture_defaults_are_the_home_pose_and_the_library_gains(ros):
    node = make({'robot': 'panda'})
    try:
        assert node.params['posture_q'] == pytest.approx(load_robot('panda').home_q.tolist())
        assert node.gains == DEFAULT_POSTURE_GAINS
        result, = node.set_parameters([Parameter('posture_q', value=[0.0] * 6)])
        assert not result.successful and '7 finite numbers' in result.reason, result.reason
    finally:
        node.destroy_node()
