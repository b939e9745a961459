"""
Several COSMOS nodes in one process (composition), each unchanged.

    ros2 run cosmos_bringup container NODE [NODE ...] [--ros-args ...]

NODE: the executables' names (FACTORIES, from the registry cosmos_bringup.executables:
puma_sim, force_sensor, dynamics, position_servo, orientation_servo; posture_servo for a
redundant arm). The nodes are built in the order given and spun by one executor in one
thread (cosmos_nodes.runtime.run_nodes); they talk over the same topics with the same QoS
and take the same parameters as when each runs in a process of its own. The ROS arguments
apply to every node of the process: a params file's '/**' and per-node sections as usual;
`-p name:=value` sets that parameter on every node that declares it
(`-p position_servo:transition_duration_s:=0.1` only on one).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Callable, List, Sequence

from cosmos_bringup.executables import check_names, FACTORIES
from cosmos_nodes.runtime import run_nodes


def factories(names: Sequence[str]) -> List[Callable]:
    """Return the node factories of ``names`` (ValueError naming an unknown or repeated one)."""
    check_names(names, list(FACTORIES), 'node {name!r}: not one of {known}',
                'node {name!r}: given twice (one instance per node name)')
    # by name: only the composed nodes' modules are loaded (the simulator's loads its physics
    # engine)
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
    argv = sys.argv if argv is None else argv
    names = parse(argv[1:])
    run_nodes(factories(names), args=list(argv))
