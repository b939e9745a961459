"""
Entry point of the `ros2` command.

If the real ros2cli is importable (a machine with /opt/ros/jazzy, say), it runs unchanged.
Otherwise the minimal stand-in of :mod:`cosmos_cli.standin` runs, which provides only
`ros2 run`.
"""

import sys

from cosmos_cli.standin import main as standin_main


def main(argv=None):
    """Run ros2cli if it is importable, else the stand-in; return the exit status."""
    try:
        # here: ros2cli is optional (not among the PyPI wheels); the stand-in only without it
        from ros2cli.cli import main as ros2cli_main
    except ImportError:
        return standin_main(argv)
    # ros2cli reads sys.argv itself.
    if argv is not None:
        sys.argv = [sys.argv[0]] + list(argv)
    return ros2cli_main()


if __name__ == '__main__':
    sys.exit(main())
