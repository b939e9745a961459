"""
The graph's executables: one table that the graph, the container and the hosts all read.

Each row (Executable) states one node executable once: its package and name (what `ros2
run <package> <executable>` starts), the topic that shows it is publishing, the
constructor a container builds it with, which of COSMOS's processors it is, the host of
the default split, and when a graph has it (every graph; a redundant arm's only; on
request). The views the rest of cosmos_bringup uses are derived here: the graph's nodes
(graph_executables; cosmos_bringup.graph.NODES and companions), the container's
factories and groups (FACTORIES, GROUPS), the default hosts (DEFAULT_ASSIGNMENT).

Pure: no ROS, nothing imported but cosmos_description (for an arm's joint count).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional, Sequence, Tuple

from cosmos_description import load_robot

#: COSMOS's processors (Khatib & Burdick) and the arm: the arm (the simulator: the plant,
#: its drives, the raw sensor readings), the low-level processors (the servos, the force
#: sensor's processing), the high-level processor (the dynamic coefficients), the
#: user-level program (task specifications).
PROCESSORS = ('arm', 'low-level', 'high-level', 'user-level')
#: When a graph has an executable: every graph; a redundant arm's (more than 6 joints);
#: on request (CosmosGraph(commander=True), bringup's default).
ALWAYS, REDUNDANT, ON_REQUEST = 'always', 'redundant', 'on request'
#: The hosts of the default split (cosmos_bringup.hosts), in the order --hosts names them:
#: where COSMOS's arm, low-level and high-level processors were.
HOSTS = ('robot', 'control', 'planning')


@dataclass(frozen=True)
class Executable:
    """
    One node executable of the graph.

    - ``package``, ``executable``: `ros2 run <package> <executable>`; the node's name is
      the executable's.
    - ``topic``: the topic whose first message shows the node is up and publishing.
    - ``factory``: (module, attribute) of the constructor a container builds it with (the
      one `ros2 run` uses); None: not composable (it runs in a process of its own).
    - ``processor``: one of PROCESSORS.
    - ``host``: its host in the default split (one of HOSTS).
    - ``when``: ALWAYS, REDUNDANT or ON_REQUEST.
    """

    package: str
    executable: str
    topic: str
    factory: Optional[Tuple[str, str]]
    processor: str
    host: str
    when: str = ALWAYS

    @property
    def node(self) -> Tuple[str, str, str]:
        """Return (package, executable, topic): a row of cosmos_bringup.graph.NODES."""
        return (self.package, self.executable, self.topic)


#: Every executable a graph may have, in start order.
EXECUTABLES: Tuple[Executable, ...] = (
    Executable('puma_sim', 'puma_sim', '/joint_states',
               ('puma_sim.puma_sim_node', 'PumaSimNode'), 'arm', 'robot'),
    Executable('cosmos_nodes', 'force_sensor', '/force_sensor/wrench',
               ('cosmos_nodes.force_sensor_node', 'ForceSensorNode'), 'low-level', 'robot'),
    Executable('cosmos_nodes', 'dynamics', '/dynamics/coefficients',
               ('cosmos_nodes.dynamics_node', 'DynamicsNode'), 'high-level', 'planning'),
    Executable('cosmos_nodes', 'position_servo', '/position_servo/torque',
               ('cosmos_nodes.servo_node', 'position_servo'), 'low-level', 'control'),
    Executable('cosmos_nodes', 'orientation_servo', '/orientation_servo/torque',
               ('cosmos_nodes.servo_node', 'orientation_servo'), 'low-level', 'control'),
    # the null-space torque of Khatib 1987 (cosmos_nodes.posture_servo_node)
    Executable('cosmos_nodes', 'posture_servo', '/posture_servo/torque',
               ('cosmos_nodes.posture_servo_node', 'PostureServoNode'), 'low-level', 'control',
               REDUNDANT),
    # standard messages to task specifications (cosmos_nodes.commander_node)
    Executable('cosmos_nodes', 'task_commander', '/task_commander/status', None,
               'user-level', 'planning', ON_REQUEST),
)
#: By executable name.
BY_NAME: Dict[str, Executable] = {e.executable: e for e in EXECUTABLES}
#: Every executable name a graph may have.
NAMES: Tuple[str, ...] = tuple(BY_NAME)


def graph_executables(robot: str, commander: bool = False) -> Tuple[Executable, ...]:
    """
    Return the executables of ``robot``'s graph, in start order.

    Every graph's; the redundant arm's (more than 6 joints) when ``robot`` has one;
    ``commander``: the task commander too.
    """
    has = {ALWAYS: True, REDUNDANT: len(load_robot(robot).arm_joints) > 6,
           ON_REQUEST: commander}
    return tuple(e for e in EXECUTABLES if has[e.when])


#: The constructor of each composable node, by executable name (container.FACTORIES).
FACTORIES: Dict[str, Tuple[str, str]] = {
    e.executable: e.factory for e in EXECUTABLES if e.factory is not None}
#: The container's named groups (--compose chain | all): 'chain' the arm and the low-level
#: processors in one process, the high-level one in its own; 'all' every composable node.
GROUPS: Dict[str, Tuple[str, ...]] = {
    'chain': tuple(n for n in FACTORIES if BY_NAME[n].processor in ('arm', 'low-level')),
    'all': tuple(FACTORIES),
}
#: {host: executables}: the default split (robot, control, planning).
DEFAULT_ASSIGNMENT: Dict[str, Tuple[str, ...]] = {
    h: tuple(e.executable for e in EXECUTABLES if e.host == h) for h in HOSTS}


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
