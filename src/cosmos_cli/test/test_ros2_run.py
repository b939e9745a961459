"""Tests of the `ros2` command of cosmos_cli: the stand-in's `run` verb and command line."""

import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
import types

from cosmos_cli import main as cosmos_main
from cosmos_cli import standin
import pytest

try:
    import ros2cli  # noqa: F401
    HAVE_ROS2CLI = True
except ImportError:
    HAVE_ROS2CLI = False

# A real executable installed by the ROS 2 wheels (and by every ROS 2 Jazzy installation).
REAL_PACKAGE = 'rosidl_adapter'
REAL_EXECUTABLE = 'msg2idl.py'


def standin_cmd():
    """Return the command that runs the stand-in itself (also where ros2cli exists)."""
    return [sys.executable, '-m', 'cosmos_cli.standin']


def run(cmd, env=None, timeout=60):
    return subprocess.run(
        cmd, capture_output=True, text=True, env=env, timeout=timeout, check=False)


@pytest.fixture
def fake_prefix(tmp_path):
    """Create an ament prefix with package fake_pkg and put it on AMENT_PREFIX_PATH."""
    prefix = tmp_path / 'prefix'
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages').mkdir(parents=True)
    (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'fake_pkg').touch()
    lib = prefix / 'lib' / 'fake_pkg'
    lib.mkdir(parents=True)
    script = lib / 'echo_args'
    # Prints its PID, an environment variable and each argument; exits with status 3.
    script.write_text(textwrap.dedent("""\
        #!/bin/sh
        echo "pid=$$"
        echo "var=${COSMOS_CLI_TEST_VAR:-unset}"
        for a in "$@"; do echo "arg=$a"; done
        exit 3
        """))
    script.chmod(0o755)
    (lib / 'not_executable').write_text('#!/bin/sh\necho no\n')
    for sub in ('a', 'b'):
        (lib / sub).mkdir()
        twin = lib / sub / 'twin'
        twin.write_text('#!/bin/sh\nexit 0\n')
        twin.chmod(0o755)
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(
        p for p in (str(prefix), env.get('AMENT_PREFIX_PATH', '')) if p)
    return env


def test_run_real_installed_executable():
    result = run(standin_cmd() + ['run', REAL_PACKAGE, REAL_EXECUTABLE, '--help'])
    assert result.returncode == 0, result.stderr
    assert 'Convert .msg files to .idl' in result.stdout


def test_unknown_package():
    result = run(standin_cmd() + ['run', 'no_such_package_cosmos', 'talker'])
    assert result.returncode == 1
    assert "Package 'no_such_package_cosmos' not found" in result.stderr


def test_unknown_executable():
    result = run(standin_cmd() + ['run', REAL_PACKAGE, 'no_such_executable'])
    assert result.returncode == 1
    assert 'No executable found' in result.stderr


def test_non_executable_file_is_not_found(fake_prefix):
    result = run(standin_cmd() + ['run', 'fake_pkg', 'not_executable'], env=fake_prefix)
    assert result.returncode == 1
    assert 'No executable found' in result.stderr


def test_multiple_executables(fake_prefix):
    result = run(standin_cmd() + ['run', 'fake_pkg', 'twin'], env=fake_prefix)
    assert result.returncode == 1
    assert 'Multiple executables found:' in result.stderr
    assert os.path.join('a', 'twin') in result.stderr
    assert os.path.join('b', 'twin') in result.stderr


def test_arguments_pass_through_and_process_is_replaced(fake_prefix):
    args = ['--ros-args', '-p', 'rate:=100.0', '--params-file', 'x.yaml', '--help', '-h']
    proc = subprocess.Popen(
        standin_cmd() + ['run', 'fake_pkg', 'echo_args'] + args,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=fake_prefix)
    out, err = proc.communicate(timeout=60)
    # The exit status is the executable's own, and so is the PID: the stand-in exec'd it.
    assert proc.returncode == 3, err
    lines = out.splitlines()
    assert lines[0] == f'pid={proc.pid}'
    assert [line[len('arg='):] for line in lines if line.startswith('arg=')] == args


def test_prefix_option(fake_prefix):
    result = run(
        standin_cmd() + ['run', '--prefix', 'env COSMOS_CLI_TEST_VAR=from_prefix',
                         'fake_pkg', 'echo_args', 'x'],
        env=fake_prefix)
    assert result.returncode == 3, result.stderr
    assert 'var=from_prefix' in result.stdout.splitlines()
    assert 'arg=x' in result.stdout.splitlines()


def test_help_says_standin_and_its_verbs():
    for argv in (['--help'], ['run', '--help']):
        result = run(standin_cmd() + argv)
        assert result.returncode == 0, result.stderr
        text = ' '.join(result.stdout.split())
        assert 'a stand-in provided by the cosmos_cli package' in text
        assert 'the verbs run, topic, node, param and service' in text
        assert 'ros2cli (the real `ros2` command) is not available from the ROS 2 PyPI ' \
            'wheels' in text
    result = run(standin_cmd() + ['--help'])
    for verb in ('run', 'topic', 'node', 'param', 'service'):
        assert f'    {verb} ' in result.stdout, result.stdout


def test_other_verb_is_a_clear_error():
    result = run(standin_cmd() + ['bag', 'info', 'x.mcap'])
    assert result.returncode != 0
    assert "the verb 'bag' is not available" in result.stderr
    assert 'provides run, topic, node, param, service' in result.stderr


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_a_waiting_verb_ends_cleanly_on_ctrl_c(sig):
    # echo waits for a publisher of a topic nobody publishes (up to 60 s); the signal ends
    # it at once with status 0, also when SIGINT was ignored by the shell that started it.
    proc = subprocess.Popen(standin_cmd() + ['topic', 'echo', '/cosmos_cli_test_nothing',
                                             '--timeout', '60'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    time.sleep(3.0)
    start = time.monotonic()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, (out, err)
    assert time.monotonic() - start < 5.0
    assert 'Traceback' not in err, err


@pytest.mark.parametrize('argv, message', [
    (['topic', 'echo', '/x', '--timeout', '0'], '--timeout = 0.0: must be > 0'),
    (['topic', 'frobnicate'], "invalid choice: 'frobnicate'"),
    (['param', 'get', '/node'], 'the following arguments are required: name'),
])
def test_a_bad_verb_argument_is_refused_with_its_reason(argv, message):
    result = run(standin_cmd() + argv)
    assert result.returncode == 2, result
    assert message in result.stderr, result.stderr


def test_no_arguments_prints_help():
    result = run(standin_cmd())
    assert result.returncode == 0
    assert 'usage: ros2' in result.stdout


def test_run_without_executable_is_a_usage_error():
    result = run(standin_cmd() + ['run', REAL_PACKAGE])
    assert result.returncode == 2
    assert 'executable_name' in result.stderr


def test_get_executable_path_in_process(fake_prefix, monkeypatch):
    monkeypatch.setenv('AMENT_PREFIX_PATH', fake_prefix['AMENT_PREFIX_PATH'])
    path = standin.get_executable_path('fake_pkg', 'echo_args')
    assert path.endswith(os.path.join('lib', 'fake_pkg', 'echo_args'))
    assert standin.get_executable_path('fake_pkg', 'missing') is None
    with pytest.raises(LookupError):
        standin.get_executable_path('no_such_package_cosmos', 'x')


def test_main_delegates_to_ros2cli_when_importable(monkeypatch):
    fake_cli = types.ModuleType('ros2cli.cli')
    fake_cli.main = lambda: ('delegated', tuple(sys.argv[1:]))
    fake_pkg = types.ModuleType('ros2cli')
    fake_pkg.cli = fake_cli
    monkeypatch.setitem(sys.modules, 'ros2cli', fake_pkg)
    monkeypatch.setitem(sys.modules, 'ros2cli.cli', fake_cli)
    monkeypatch.setattr(sys, 'argv', ['ros2'])
    assert cosmos_main.main(['topic', 'list']) == ('delegated', ('topic', 'list'))


@pytest.mark.skipif(HAVE_ROS2CLI, reason='the real ros2cli is installed: ros2 is not ours')
def test_ros2_console_script_on_path():
    """`ros2` as installed (install/cosmos_cli/bin/ros2) runs the stand-in."""
    ros2 = shutil.which('ros2')
    if ros2 is None:
        pytest.skip('ros2 is not on PATH (source install/setup.bash)')
    result = run([ros2, 'run', REAL_PACKAGE, REAL_EXECUTABLE, '--help'])
    assert result.returncode == 0, result.stderr
    assert 'Convert .msg files to .idl' in result.stdout
    result = run([ros2, '--help'])
    assert 'a stand-in provided by the cosmos_cli package' in ' '.join(result.stdout.split())
