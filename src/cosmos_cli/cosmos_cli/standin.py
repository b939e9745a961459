"""
A stand-in for ros2cli: `ros2 run` and the verbs an operator types first.

The ROS 2 Jazzy wheels on PyPI do not include ros2cli, so there is no `ros2` command in a
workspace built on them. This module implements `ros2 run <package> <executable> [argv
...]` like ros2cli's run verb (ros2run): the package prefix comes from the ament index, the
executable is a file with that name under `<prefix>/lib/<package>/`, `--prefix` puts a
command in front of it, and every argument after the executable name (including
`--ros-args ...`) is passed through unchanged. Unlike ros2run, which waits for a child
process, the stand-in replaces itself with the executable (``os.execv``), so signals sent
to `ros2 run` reach the node directly.

The graph verbs, `ros2 topic list|echo|hz|info|pub`, `ros2 node list|info`,
`ros2 param list|get|set` and `ros2 service list|call`, are in cosmos_cli.verbs, with
ros2cli's spelling and output format.
"""

import argparse
import os
import shlex
import sys

from ament_index_python.packages import get_package_prefix
from ament_index_python.packages import PackageNotFoundError

STANDIN_NOTE = (
    'This `ros2` is a stand-in provided by the cosmos_cli package: it offers the verbs run, '
    'topic, node, param and service, because ros2cli (the real `ros2` command) is not '
    'available from the ROS 2 PyPI wheels this workspace is built on. On a machine with a '
    'full ROS 2 installation, where ros2cli is importable, the real ros2cli runs instead.'
)

SUPPORTED_VERBS = ('run', 'topic', 'node', 'param', 'service')


class MultipleExecutables(Exception):
    """More than one executable of the requested name was found in the package."""

    def __init__(self, paths):
        super().__init__(paths)
        self.paths = paths


def get_prefix_path(package_name):
    """Return the install prefix of a package from the ament index, or None."""
    try:
        return get_package_prefix(package_name)
    except (PackageNotFoundError, ValueError):
        return None


def get_executable_paths(prefix_path, package_name):
    """Return all executable files below `<prefix>/lib/<package>` (as ros2pkg does)."""
    base_path = os.path.join(prefix_path, 'lib', package_name)
    executable_paths = []
    for dirpath, dirnames, filenames in os.walk(base_path):
        # Ignore hidden folders, and visit in a stable order.
        dirnames[:] = sorted(d for d in dirnames if not d.startswith('.'))
        for filename in sorted(filenames):
            path = os.path.join(dirpath, filename)
            if os.path.isfile(path) and os.access(path, os.X_OK):
                executable_paths.append(path)
    return executable_paths


def get_executable_path(package_name, executable_name):
    """
    Return the path of the executable, or None if the package has no such executable.

    Raises LookupError if the package is not in the ament index and MultipleExecutables
    if more than one file of that name is found.
    """
    prefix_path = get_prefix_path(package_name)
    if prefix_path is None:
        raise LookupError(package_name)
    paths = [
        p for p in get_executable_paths(prefix_path, package_name)
        if os.path.basename(p) == executable_name
    ]
    if not paths:
        return None
    if len(paths) > 1:
        raise MultipleExecutables(paths)
    return paths[0]


class _Formatter(argparse.HelpFormatter):
    """Wrap each paragraph of a description on its own (plain argparse joins them)."""

    def _fill_text(self, text, width, indent):
        return '\n\n'.join(
            super(_Formatter, self)._fill_text(paragraph, width, indent)
            for paragraph in text.split('\n\n'))


def build_parser(graph_verbs: bool = True):
    """
    Build the argument parser of the stand-in (`ros2` and its `run` verb).

    graph_verbs: and the graph verbs of cosmos_cli.verbs (`ros2 run` is parsed without them).
    """
    parser = argparse.ArgumentParser(
        prog='ros2',
        description='ros2 is an extensible command-line tool for ROS 2.\n\n' + STANDIN_NOTE,
        epilog='Call `ros2 <command> -h` for more detailed usage.',
        formatter_class=_Formatter,
    )
    verbs = parser.add_subparsers(title='Commands', metavar='<command>', dest='verb')
    run = verbs.add_parser(
        'run',
        help='Run a package specific executable',
        description='Run a package specific executable.\n\n' + STANDIN_NOTE,
        formatter_class=_Formatter,
    )
    run.add_argument(
        '--prefix',
        help='Prefix command, which should go before the executable. '
             'Command must be wrapped in quotes if it contains spaces '
             "(e.g. --prefix 'gdb -ex run --args').")
    run.add_argument('package_name', help='Name of the ROS package')
    run.add_argument('executable_name', help='Name of the executable')
    run.add_argument(
        'argv', nargs=argparse.REMAINDER,
        help='Pass arbitrary arguments to the executable')
    if graph_verbs:
        # here, not at the top: the graph verbs load rclpy (importing cosmos_cli.verbs took
        # 0.4 to 0.7 s, the stand-in 0.06 s), which `ros2 run`, every node's start, does without
        from cosmos_cli.verbs import add_verbs
        add_verbs(verbs, _Formatter)
    return parser


def run(args):
    """Resolve and exec the executable; return an error message if that is impossible."""
    try:
        path = get_executable_path(args.package_name, args.executable_name)
    except LookupError:
        return f"Package '{args.package_name}' not found"
    except MultipleExecutables as e:
        return 'Multiple executables found:' + ''.join(f'\n- {p}' for p in e.paths)
    if path is None:
        return 'No executable found'
    cmd = [path] + list(args.argv)
    if args.prefix is not None:
        cmd = shlex.split(args.prefix) + cmd
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        # Replace this process, so the PID and the signals are the executable's own.
        os.execvp(cmd[0], cmd)
    except OSError as e:
        return f"Failed to execute '{cmd[0]}': {e}"


def main(argv=None):
    """Run the stand-in; return the exit status or an error message (for sys.exit)."""
    if argv is None:
        argv = sys.argv[1:]
    argv = list(argv)
    # The first argument that is not an option of `ros2` itself names the verb.
    verb = next((a for a in argv if not a.startswith('-')), None)
    parser = build_parser(graph_verbs=verb != 'run')
    if verb is not None and verb not in SUPPORTED_VERBS:
        return (
            f"ros2: the verb '{verb}' is not available. This `ros2` is a stand-in that "
            f'provides {", ".join(SUPPORTED_VERBS)}, because ros2cli is not available from '
            'the ROS 2 PyPI wheels. See `ros2 --help`.'
        )
    args = parser.parse_args(argv)
    if args.verb is None:
        parser.print_help()
        return 0
    if args.verb != 'run':
        from cosmos_cli.verbs import run_verb     # here: as add_verbs (build_parser)
        return run_verb(args)
    return run(args)


if __name__ == '__main__':
    sys.exit(main())
