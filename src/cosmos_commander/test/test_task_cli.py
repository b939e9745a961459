"""
scripts/task_spec's specification builder and option checks, without a graph.

Every field of what it sends is set on purpose: `move` and `mode` never inherit the
velocity of the specification in force (after an impact-transition approach the target
would go on down into the table), and a bad option is refused with the option, the value
and the limit before anything is published. test_user_path.py runs the command against the
graph.
"""

from __future__ import annotations

import math

from cosmos_commander.specs import force_spec
from cosmos_commander.task_cli import (build_parser, check_options, main, make_spec, OptionError,
                                       TASK_GAINS)
from cosmos_control import DEFAULT_GAINS, Mode
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.conversions import decode_task, rotation_to_quaternion_msg
import numpy as np
import pytest

TIP = np.array([0.55, -0.15, 0.27])
R_DOWN = np.diag([1.0, -1.0, -1.0])      # the finger pointing down


def coefficients() -> DynamicCoefficients:
    """Return coefficients as the dynamics node sends them (the tip pose is what counts)."""
    msg = DynamicCoefficients()
    msg.tip_pose.position.x, msg.tip_pose.position.y, msg.tip_pose.position.z = TIP
    rotation_to_quaternion_msg(R_DOWN, msg.tip_pose.orientation)
    return msg


def approach() -> TaskSpec:
    """Return an impact-transition approach at 0.1 m/s along -z0 (the spec in force)."""
    return force_spec(10.0, [0, 0, -1], TIP, R_DOWN, mode='impact_transition',
                      twist=[0, 0, -0.1, 0, 0, 0])


def build(*argv: str, spec: TaskSpec = None, node_gains=None) -> TaskSpec:
    args = build_parser().parse_args(list(argv))
    check_options(args)
    return make_spec(args, coefficients(), spec or approach(), node_gains)


def test_move_after_an_impact_keeps_no_velocity():
    spec = build('move', '--position', '0.55', '-0.15', '0.32')
    task = decode_task(spec)
    assert task.mode is Mode.FREE_MOTION
    np.testing.assert_array_equal(task.twist_d, np.zeros(6))
    np.testing.assert_array_equal(task.accel_d, np.zeros(6))
    np.testing.assert_array_equal(task.wrench_d, np.zeros(6))
    np.testing.assert_allclose(task.position_d, [0.55, -0.15, 0.32])
    np.testing.assert_allclose(task.rotation_d, R_DOWN, atol=1e-12)   # the tip's
    assert not spec.use_gains
    moving = decode_task(build('move', '--position', '0.5', '0', '0.3', '--velocity', '0.01',
                               '0', '0', '--angular-velocity', '0', '0', '0.2',
                               '--acceleration', '0', '0.1', '0'))
    np.testing.assert_allclose(moving.twist_d, [0.01, 0, 0, 0, 0, 0.2])
    np.testing.assert_allclose(moving.accel_d, [0, 0.1, 0, 0, 0, 0])


def test_mode_keeps_the_force_frame_and_not_the_velocity():
    free = decode_task(build('mode', 'free_motion'))
    np.testing.assert_array_equal(free.twist_d, np.zeros(6))
    np.testing.assert_allclose(free.position_d, TIP)          # holds where the tip is
    contact = decode_task(build('mode', 'contact'))
    assert contact.mode is Mode.CONTACT
    np.testing.assert_array_equal(contact.twist_d, np.zeros(6))
    np.testing.assert_allclose(contact.wrench_d[:3], [0, 0, -10.0], atol=1e-12)
    np.testing.assert_array_equal(contact.spec.Omega_tilde, decode_task(approach()).spec
                                  .Omega_tilde)
    again = decode_task(build('mode', 'impact_transition', '--approach-speed', '0.2'))
    np.testing.assert_allclose(again.twist_d, [0, 0, -0.2, 0, 0, 0], atol=1e-12)


def test_force_with_a_sliding_velocity_and_an_approach():
    task = decode_task(build('force', '--newtons', '10', '--direction', '0', '0', '-1',
                             '--velocity', '0.05', '0', '0'))
    assert task.mode is Mode.CONTACT
    np.testing.assert_allclose(task.twist_d, [0.05, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(task.position_d, TIP)
    task = decode_task(build('force', '--newtons', '10', '--direction', '0', '0', '-2',
                             '--mode', 'impact_transition', '--approach-speed', '0.3',
                             '--velocity', '0', '0.01', '0'))
    np.testing.assert_allclose(task.twist_d, [0, 0.01, -0.3, 0, 0, 0], atol=1e-12)


def test_gains_and_the_design_of_the_task():
    node = dict(DEFAULT_GAINS, kv_orientation=33.0)
    spec = build('force', '--newtons', '5', '--direction', '1', '0', '0', '--gains',
                 'k_f=2.5', 'k_vf=100', node_gains=node)
    assert spec.use_gains
    gains = {name: getattr(spec.gains, name) for name in TASK_GAINS}
    assert gains == {**{n: node[n] for n in TASK_GAINS}, 'k_f': 2.5, 'k_vf': 100.0}
    assert decode_task(spec).gains['kv_orientation'] == 33.0
    spec = build('force', '--newtons', '5', '--direction', '1', '0', '0', '--rise-time',
                 '0.03', '--environment-stiffness', '1000')
    assert not spec.use_gains
    assert (spec.force_rise_time_s, spec.environment_stiffness) == (0.03, 1000.0)


@pytest.mark.parametrize('argv, names', [
    (['force', '--newtons', '10', '--direction', '0', '0', '-1', '--velocity', '0', '0', '0.1'],
     ['--velocity', '0.1', 'limit 0']),
    (['force', '--newtons', '10', '--direction', '0', '0', '0'], ['--direction', 'non-zero']),
    (['force', '--newtons', '-1', '--direction', '0', '0', '-1'], ['--newtons', '-1.0', '>= 0']),
    (['force', '--newtons', '10', '--direction', '0', '0', '-1', '--free', '1', '2', '0'],
     ['--free', '0 or 1']),
    (['force', '--newtons', '10', '--direction', '0', '0', '-1', '--mode', 'impact_transition',
      '--approach-speed', '0.9'], ['--approach-speed', '0.9', '(0, 0.5]']),
    (['move', '--position', '0.5', 'nan', '0.3'], ['--position', 'nan', 'finite']),
    (['move', '--position', '0.5', '0', '0.3', '--gains', 'kp=4'],
     ['--gains', "'kp=4'", 'kp_position']),
    (['move', '--position', '0.5', '0', '0.3', '--duration', '2'], ['--duration', 'velocity']),
    (['move', '--position', '0.5', '0', '0.3', '--gains', 'kv_position=0'],
     ['--gains kv_position=0.0', '> 0']),
    (['move', '--position', '0.5', '0', '0.3', '--gains', 'k_f=fast'], ["'fast'", 'number']),
    (['mode', 'contact', '--gains', 'k_f=2', '--rise-time', '0.02'], ['--rise-time',
                                                                      '--gains']),
    (['mode', 'contact', '--rise-time', '-0.02'], ['--rise-time', '-0.02', '> 0']),
    (['show', '--timeout', '0'], ['--timeout', '0.0', '> 0']),
    # the task commander's commands
    (['pose', '--position', '0.5', 'inf', '0.3'], ['--position', 'inf', 'finite']),
    (['pose', '--position', '0.5', '0', '0.3', '--frame', 'link6'], ['--frame link6',
                                                                     '--rpy']),
    (['wrench', '--newtons', '-5'], ['--newtons', '-5.0', '>= 0']),
    (['wrench', '--newtons', '5', '--direction', '0', '0', '0'], ['--direction', 'zero']),
    (['wrench', '--newtons', '5', '--torque', '0', 'nan', '0'], ['--torque', 'nan']),
    (['path', '--file', '/nonexistent/path.yaml'], ['--file', 'no such file']),
    (['path', '--file', __file__, '--newtons', 'nan'], ['--newtons', 'nan']),
])
def test_bad_options_are_refused_naming_option_value_and_limit(argv, names, capsys):
    with pytest.raises(OptionError) as err:
        check_options(build_parser().parse_args(argv))
    assert all(n in str(err.value) for n in names), str(err.value)
    # the command exits with status 2 and that line, before it looks for a graph
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    assert exit_.value.code == 2
    assert str(err.value) in capsys.readouterr().err


def test_mode_impact_transition_needs_a_force_direction():
    free = force_spec(0.0, [0, 0, -1], TIP, R_DOWN, sigma_f=(1, 1, 1))
    with pytest.raises(OptionError, match='no force direction'):
        build('mode', 'impact_transition', spec=free)
    assert math.isclose(decode_task(build('mode', 'contact', spec=free)).twist_d[2], 0.0)


def test_show_prints_the_task_and_the_designed_gains():
    from cosmos_commander.task_cli import describe
    msg = coefficients()
    msg.task_revision = 4
    R_f = np.diag([1.0, -1.0, -1.0])          # z_f = -z0
    msg.k_f = (R_f @ np.diag([0.0, 0.0, 2.7]) @ R_f.T).ravel().tolist()
    msg.k_vf = (R_f @ np.diag([0.0, 0.0, 198.0]) @ R_f.T).ravel().tolist()
    msg.force_gains = msg.FORCE_GAINS_DESIGNED
    msg.m_effective, msg.k_zf, msg.omega_n, msg.zeta = [0.0, 0.0, 6.2], 33333.0, 141.7, 0.7
    text = describe(msg, approach())
    assert 'task specification 4: impact_transition' in text, text
    assert 'force gains designed along z_f' in text and 'k_f 2.7,' in text, text
    assert 'k_vf 198 1/s' in text and 'm_eff 6.2 kg' in text, text
    msg.force_gains = msg.FORCE_GAINS_FIXED
    assert 'force gains fixed' in describe(msg, approach())


@pytest.mark.parametrize('text, names', [
    ('poses: []\n', ['non-empty list', 'poses']),
    ('poses:\n  - [0.5, 0.1]\n', ['poses[0].position', '3 finite numbers']),
    ('poses:\n  - {position: [0.5, 0.1, 0.2], speed: 3}\n', ['poses[0]', 'speed']),
    ('poses:\n  - {position: [0.5, 0.1, 0.2], rpy: [0, .inf, 0]}\n', ['poses[0].rpy']),
    ('poses:\n  - {position: [0.5, 0.1, 0.2], t: 0}\n  - [0.6, 0.1, 0.2]\n',
     ['t is given on 1 of 2']),
])
def test_bad_path_files_are_refused_naming_the_entry(tmp_path, text, names):
    from cosmos_commander.commander_client import load_path_file
    path = tmp_path / 'path.yaml'
    path.write_text(text)
    with pytest.raises(ValueError) as err:
        load_path_file(str(path), R_DOWN)
    assert str(path) in str(err.value)
    assert all(n in str(err.value) for n in names), str(err.value)


def test_a_path_file_and_its_message():
    import tempfile
    from cosmos_commander.commander_client import load_path_file, path_msg
    from cosmos_nodes.lockstep import stamp_to_ns
    with tempfile.NamedTemporaryFile('w', suffix='.yaml') as f:
        f.write('frame_id: link1\nposes:\n  - {position: [0.5, 0.1, 0.2], t: 0.5}\n'
                '  - {position: [0.6, 0.1, 0.2], rpy: [3.14159265, 0, 0], t: 2.0}\n')
        f.flush()
        positions, rotations, times, frame = load_path_file(f.name, R_DOWN)
    assert frame == 'link1' and times == [0.5, 2.0]
    assert np.allclose(rotations[0], R_DOWN) and np.allclose(rotations[1], R_DOWN, atol=1e-8)
    msg = path_msg(positions, rotations, times, frame)
    assert [p.header.frame_id for p in msg.poses] == ['link1', 'link1']
    stamps = [stamp_to_ns(p.header.stamp) * 1e-9 for p in msg.poses]
    # no stamp is 0 (0 means untimed); the spacing is the file's
    assert stamps[0] > 0.0 and math.isclose(stamps[1] - stamps[0], 1.5, abs_tol=1e-9)
    untimed = path_msg(positions, rotations)
    assert all(stamp_to_ns(p.header.stamp) == 0 for p in untimed.poses)
