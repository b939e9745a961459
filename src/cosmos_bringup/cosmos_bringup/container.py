"""
Several COSMOS nodes in one process (composition), each unchanged.

    ros2 run cosmos_bringup container NODE [NODE ...] [--ros-args ...]

NODE: the executables' names (NODES of cosmos_bringup.graph: puma_sim, force_sensor,
dynamics, position_servo, orientation_servo; posture_servo for a redundant arm). The nodes
are built in the order given and
spun by one executor in one thread (cosmos_nodes.runtime.run_nodes); they talk over the
same topics with the same QoS and take the same parameters as when each runs in a process
of its own. The ROS arguments apply to every node of the process: a params file's '/**'
and per-node sections as usual; `-p name:=value` sets that parameter on every node that
declares it (`-p position_servo:transition_duration_s:=0.1` only on one).
"""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Dict, List, Sequence

#: The factory of each node, by executable name (what `ros2 run <package> <executable>`
#: builds).
FACTORIES = {
    'puma_sim': ('puma_sim.puma_sim_node', 'PumaSimNode'),
    'force_sensor': ('cosmos_nodes.force_sensor_node', 'ForceSensorNode'),
    'dynamics': ('cosmos_nodes.dynamics_node', 'DynamicsNode'),
    'position_servo': ('cosmos_nodes.servo_node', 'position_servo'),
    'orientation_servo': ('cosmos_nodes.servo_node', 'orientation_servo'),
    'posture_servo': ('cosmos_nodes.posture_servo_node', 'PostureServoNode'),
}


def check_names(names: Sequence[str], known: Sequence[str], unknown: str,
                repeated: str) -> None:
    """
    Raise ValueError at the first of ``names`` not in ``known`` or given before.

    unknown, repeated: the messages, formatted with {name!r} and {known} (comma-separated).
    """
    seen = set()
    for name in names:
        if name not in known:
            raise ValueError(unknown.format(name=name, known=', '.join(known)))
        if name in seen:
            raise ValueError(repeated.format(name=name))
        seen.add(name)


def factories(names: Sequence[str]) -> List[Callable]:
    """Return the node factories of ``names`` (ValueError naming an unknown or repeated one)."""
    import importlib
    check_names(names, list(FACTORIES), 'node {name!r}: not one of {known}',
                'node {name!r}: given twice (one instance per node name)')
    return [getattr(importlib.import_module(FACTORIES[n][0]), FACTORIES[n][1]) for n in names]


def parse(argv: Sequence[str]) -> List[str]:
    """Return the node names of a command line (before --ros-args); exit 2 on bad ones."""
    own = list(argv)
    if '--ros-args' in own:
        own = own[:own.index('--ros-args')]
    parser = argparse.ArgumentParser(
        prog='container', description='Run several COSMOS nodes in one process, one executor.')
    parser.add_argument('nodes', nargs='+', metavar='NODE',
                        help=f'executables to compose: {", ".join(FACTORIES)}')
    names = parser.parse_args(own).nodes
    try:
        factories(names)
    except ValueError as err:
        parser.error(str(err))
    return names


def main(argv=None) -> None:
    from cosmos_nodes.runtime import run_nodes
    argv = sys.argv if argv is None else argv
    names = parse(argv[1:])
    run_nodes(factories(names), args=list(argv))


GROUPS: Dict[str, Sequence[str]] = {
    # the low-level processors and the arm in one process, the high-level one in its own
    'chain': ('puma_sim', 'force_sensor', 'position_servo', 'orientation_servo',
              'posture_servo'),
    'all': tuple(FACTORIES),
}
