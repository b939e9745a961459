"""
The experiments' pure parts without ROS: geometry and set-ups, recording format, report.

Reference signals are closed forms (cosmos_control.force_step_response), so the expected
numbers come from the formulas, not from a run.
"""

from __future__ import annotations

import math

from cosmos_experiments import design, recording, report
from cosmos_experiments.runner import Result
import numpy as np


def test_setups_are_shipped_params_files():
    """The experiments run the set-ups a user gets: config/cosmos.yaml, then these files."""
    import yaml
    assert design.PAPER_SETUP.paths() == ()
    path, = design.FAST_SETUP.paths()
    with open(path) as f:
        values = yaml.safe_load(f)['/**']['ros__parameters']
    assert values['servo_rate_hz'] == design.FAST_SETUP.servo_hz
    assert values['cutoff_hz'] < design.FAST_SETUP.servo_hz / 2.0      # below Nyquist


def test_cylinder_point_and_surface_frame():
    p, n = design.cylinder_point([0, 0, 0], [1, 0, 0], 0.05, 0.0)
    np.testing.assert_allclose(p, [0, 0, 0.05])
    np.testing.assert_allclose(n, [0, 0, 1])
    p, n = design.cylinder_point([0, 0, 0], [1, 0, 0], 0.05, math.pi / 2)
    np.testing.assert_allclose(n, [0, -1, 0], atol=1e-15)      # right hand about +x
    t1, t2 = design.surface_frame([0.0, -0.342, 0.94])
    n = np.array([0.0, -0.342, 0.94]) / np.linalg.norm([0.0, -0.342, 0.94])
    assert abs(t1 @ n) < 1e-12 and abs(t2 @ n) < 1e-12 and abs(t1 @ t2) < 1e-12


def test_message_definition_appends_every_dependency_once():
    texts = {
        'pkg/msg/Top': 'std_msgs/Header header\nInner[] inner\nuint8 A=1  # constant\n'
                       '# pkg/Ignored in a comment\nfloat64[3] v\n',
        'pkg/Inner': 'builtin_interfaces/Time t\nstring<=5 name\n',
        'std_msgs/Header': 'builtin_interfaces/Time stamp\nstring frame_id\n',
        'builtin_interfaces/Time': 'int32 sec\nuint32 nanosec\n',
    }
    text = recording.message_definition('pkg/msg/Top', read=lambda name: texts[
        name if name in texts else '/'.join(recording.split_type_name(name)[::2])])
    blocks = text.split('\n' + recording.DELIMITER)
    assert blocks[0] == texts['pkg/msg/Top']
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert sorted(names) == ['MSG: builtin_interfaces/Time', 'MSG: pkg/Inner',
                             'MSG: std_msgs/Header']
    assert recording.msg_dependencies(texts['pkg/msg/Top'], 'pkg') == {'std_msgs/Header',
                                                                       'pkg/Inner'}


def test_qos_yaml_uses_rosbag2_v9_strings():
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    import yaml
    parsed = yaml.safe_load(recording.qos_yaml([qos]))
    assert parsed[0]['history'] == 'keep_last'
    assert parsed[0]['reliability'] == 'best_effort'
    assert parsed[0]['durability'] == 'transient_local'
    assert set(parsed[0]['deadline']) == {'sec', 'nsec'}


def test_result_verdicts_come_from_the_targets_and_the_table_shows_them():
    r = Result('demo', 'Demo')
    r.add('rise_time_s', 0.012, paper=0.018, target=('<=', 0.018))
    r.add('steady_state_error_n', 0.3, target=('<=', 0.05))
    r.add('not_measured_s', None, target=('<=', 1.0))
    r.add('info_pct', np.float64(3.0))
    assert [c.passed for c in r.checks] == [True, False, False, None]
    r.status = 'ok'
    table = report.format_table(report.table_rows([r]))
    lines = table.splitlines()
    assert 'PASS' in lines[2] and '0.018' in lines[2]
    assert 'FAIL' in lines[3] and 'FAIL' in lines[4]
    assert lines[5].rstrip().endswith('-')
    content = report.summary([r], 'run', 1.0)
    assert content['targets_passed'] == 1 and content['targets_failed'] == 2
    assert content['experiments']['demo']['metrics']['info_pct'] == 3.0
