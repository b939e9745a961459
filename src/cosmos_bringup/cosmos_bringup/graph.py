"""
Start and stop the COSMOS graph, each node its own process (or composed).

Five nodes (NODES); a redundant arm (more than 6 joints) adds the posture servo
(POSTURE_NODE: the null-space torque of Khatib 1987, a third low-level processor).

launch is not available from the PyPI wheels, so this does what a launch file would: start
every node with `ros2 run`, wait until each is up and publishing, and stop them all (SIGINT,
then SIGTERM, then SIGKILL per process group) on exit, Ctrl-C or failure. Used by the
`bringup` executable, the experiments and the whole-graph tests.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from typing import Dict, List, Optional, Sequence, Tuple

from ament_index_python.packages import get_package_share_directory
from cosmos_bringup.executables import (ALWAYS, BY_NAME, check_names, EXECUTABLES,
                                        graph_executables, GROUPS)
from cosmos_bringup.hosts import (check_compose, DEFAULT_HOSTS, host_of, HostNetwork, HOSTS_HELP,
                                  load_assignment, parse_assignment)
from cosmos_commander.observer import Observer
from cosmos_description import DEFAULT_ROBOT, urdf_dir
from cosmos_nodes.topics import CONTROL_QOS, TOPIC_TYPES
# the simulator's parameter table (its module loads no physics engine: puma_sim.backends)
from puma_sim.parameters import parameter_specs
import rclpy
from rclpy.signals import SignalHandlerOptions
import yaml

#: (package, executable, topic that shows it is publishing) of every graph's nodes: the
#: rows of the registry (cosmos_bringup.executables) that every graph has.
NODES = tuple(e.node for e in EXECUTABLES if e.when == ALWAYS)
#: The redundant arm's third low-level processor (cosmos_nodes.posture_servo_node).
POSTURE_NODE = BY_NAME['posture_servo'].node
#: The user-level program: standard messages to task specifications (commander_node).
COMMANDER_NODE = BY_NAME['task_commander'].node


def graph_nodes(robot: str, commander: bool = False) -> Tuple[Tuple[str, str, str], ...]:
    """
    Return the nodes of ``robot``'s graph: NODES, POSTURE_NODE for n > 6.

    ``commander``: and the task commander (COMMANDER_NODE), which bringup starts.
    """
    return tuple(e.node for e in graph_executables(robot, commander))


#: --compose of scripts/bringup and scripts/demo.
COMPOSE_HELP = ("run these nodes in one process, one executor: 'chain' (puma_sim, force_sensor "
                "and both servos; dynamics in its own), 'all', or executables joined by "
                'commas; may be repeated (default: one process per node)')


def compose_groups(groups, nodes: Sequence[Tuple[str, str, str]] = NODES
                   ) -> Tuple[Tuple[str, ...], ...]:
    """
    Return checked composition groups: each a tuple of ``nodes``' executables, none in two.

    A group may be a name of cosmos_bringup.executables.GROUPS ('chain', 'all': of these,
    the members the graph has) or executables joined by commas ('puma_sim,force_sensor'),
    as --compose takes it. ValueError names the unknown or repeated executable.
    """
    present = [n[1] for n in nodes]
    out = []
    for group in groups or ():
        if isinstance(group, str) and ',' in group:
            group = [g for g in group.split(',') if g]
        if isinstance(group, str) and group not in GROUPS:
            raise ValueError(f'compose: {group!r} is not one of {", ".join(GROUPS)} '
                             '(or a list of executables)')
        out.append(tuple(m for m in GROUPS[group] if m in present) if isinstance(group, str)
                   else tuple(group))
    check_names([exe for members in out for exe in members], present,
                'compose: {name!r} is not one of {known}', 'compose: {name!r} is in two groups')
    return tuple(out)


def processes_of(names, groups) -> List[Tuple[str, ...]]:
    """Return the processes of a layout: each a tuple of ``names``, in the order given."""
    group_of = {n: tuple(g) for g in groups for n in g}
    out: List[Tuple[str, ...]] = []
    for name in names:
        members = group_of.get(name, (name,))
        if members not in out:
            out.append(members)
    return out


def share_dir() -> str:
    return get_package_share_directory('cosmos_bringup')


def default_params_file() -> str:
    return os.path.join(share_dir(), 'config', 'cosmos.yaml')


def simulator_parameters(params_files: Optional[Sequence[str]] = None,
                         robot: Optional[str] = None) -> Dict[str, object]:
    """
    Return the simulator's parameters as these params files set them (default: config's).

    The node's declared defaults (puma_sim_node.parameter_specs) for the robot (``robot``,
    else the files' ``robot``, else the default one), then each file's '/**' and
    'puma_sim' sections in order, as ROS 2 resolves them without `-p`: what a graph
    started with these files runs with (the scene's geometry, the home pose).
    """
    given: Dict[str, object] = {}
    for path in params_files or [default_params_file()]:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
        for key in ('/**', 'puma_sim'):
            given.update((data.get(key) or {}).get('ros__parameters', {}))
    name = str(robot or given.get('robot', DEFAULT_ROBOT))
    values = {spec.name: spec.default for spec in parameter_specs(name)}
    values.update(given)
    values['robot'] = name
    return values


def node_environment(base: Optional[Dict[str, str]] = None) -> Dict[str, str]:
    """
    Return the environment of a node process: `base` (default os.environ) with defaults.

    Unbuffered Python output (the logs); and, when the environment chooses neither a Fast
    DDS profile nor a discovery range, what scripts/env.sh chooses: UDP on the loopback
    interface only (config/fastdds_udp_localhost.xml), no shared-memory transport, which
    blocked the simulator for 1 s and more after a node process was killed (docs/safety.md,
    'Kill and restart').
    """
    env = dict(os.environ if base is None else base)
    env.setdefault('PYTHONUNBUFFERED', '1')
    if not env.get('FASTRTPS_DEFAULT_PROFILES_FILE') and not env.get(
            'ROS_AUTOMATIC_DISCOVERY_RANGE'):
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = os.path.join(
            share_dir(), 'config', 'fastdds_udp_localhost.xml')
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
    return env


@dataclass
class GraphProcess:
    name: str                   # the executable; a composed process: its nodes joined by '+'
    popen: subprocess.Popen
    log_path: str
    nodes: Tuple[str, ...] = ()  # the node executables it runs (default: (name,))

    def __post_init__(self):
        if not self.nodes:
            self.nodes = (self.name,)

    def log_tail(self, lines: int = 30) -> str:
        try:
            with open(self.log_path, errors='replace') as f:
                return ''.join(f.readlines()[-lines:])
        except OSError:
            return ''


@dataclass
class CosmosGraph:
    """
    The graph as separate processes. Use as a context manager; it always stops them.

    params_files: YAML files passed with --params-file, in order (later ones override).
    overrides: {node_name: {param: value}}, written to a last params file.
    order: node executables in start order (a test may shuffle it).
    remaps: {executable: {from_topic: to_topic}}, passed as `-r from:=to` (e.g. to put a
    fault-injection relay between a node and its readers).
    extra_arguments: {executable: [arguments]} after the params files (e.g. `-p name:=value`,
    as a user adds them).
    expect_dead: executables stopped on purpose (kill(), interrupt()); check_alive() ignores
    them until restart().
    compose: groups of executables, each run as ONE process (`ros2 run cosmos_bringup
    container <names>`: one executor, the nodes unchanged); the rest one process each. A
    composed process is named by its nodes joined by '+' (kill(), restart() take that name),
    and started where its first node would be.
    robot: the robot of every node, given as a user gives it (`-p robot:=<robot>` after the
    params files); None: the params files' (or the default robot), nothing added.
    ``nodes``: the graph's nodes (graph_nodes: the posture servo too for more than 6
    joints). commander: the task commander too (bringup's default).
    hosts: {host: executables} (cosmos_bringup.hosts.parse_assignment: every node on one
    host; a composed group within one host): each process runs on its host of ``network``
    (a HostNetwork, created by the caller, which removes it), with that host's Fast DDS
    profile. The caller (the operator) must use ``network.environment()`` before its rclpy
    starts. None: every process on this host, the default.
    """

    params_files: Sequence[str] = ()
    overrides: Dict[str, Dict[str, object]] = field(default_factory=dict)
    order: Optional[Sequence[str]] = None
    log_dir: Optional[str] = None
    env: Optional[Dict[str, str]] = None
    processes: List[GraphProcess] = field(default_factory=list)
    remaps: Dict[str, Dict[str, str]] = field(default_factory=dict)
    expect_dead: set[str] = field(default_factory=set)
    extra_arguments: Dict[str, List[str]] = field(default_factory=dict)
    compose: Sequence[Sequence[str]] = ()
    robot: Optional[str] = None
    commander: bool = False
    hosts: Optional[Dict[str, Sequence[str]]] = None
    network: Optional[object] = None

    def __post_init__(self):
        if not self.params_files:
            self.params_files = [default_params_file()]
        self._robot_argument = self.robot is not None
        if self.robot is None:
            self.robot = str((self.overrides.get('/**') or {}).get(
                'robot', simulator_parameters(self.params_files)['robot']))
        self.nodes = graph_nodes(self.robot, self.commander)
        self.compose = compose_groups(self.compose, self.nodes)
        if self.hosts is not None:
            self.hosts = parse_assignment(self.hosts, [n[1] for n in self.nodes])
            if self.network is None:
                raise ValueError('hosts: a HostNetwork (network=) runs them')
            missing = [h for h in self.hosts if h not in self.network.hosts]
            if missing:
                raise ValueError(f'hosts: {", ".join(missing)} not a host of the network '
                                 f'({", ".join(self.network.hosts)})')
            check_compose(self.hosts, self.compose)
        if self.log_dir is None:
            self.log_dir = tempfile.mkdtemp(prefix='cosmos_graph_')
        os.makedirs(self.log_dir, exist_ok=True)

    # ------------------------------------------------------------------ start
    def command(self, package: str, executable: str,
                nodes: Optional[Sequence[str]] = None) -> List[str]:
        """
        Return the `ros2 run` command of one process: a node, or (``nodes``) a container.

        In a container a remap is given for its node only (`-r node:from:=to`).
        """
        ros2 = shutil.which('ros2')
        if ros2 is None:
            raise RuntimeError("no 'ros2' on PATH: source install/setup.bash first")
        members = list(nodes) if nodes else [executable]
        if nodes:
            cmd = [ros2, 'run', 'cosmos_bringup', 'container', *members, '--ros-args']
        else:
            cmd = [ros2, 'run', package, executable, '--ros-args']
        for member in members:
            for source, target in (self.remaps or {}).get(member, {}).items():
                cmd += ['-r', f'{member}:{source}:={target}' if nodes else f'{source}:={target}']
        cmd += self.parameter_arguments()
        for member in members:
            cmd += list(self.extra_arguments.get(member, ()))
        return cmd

    def parameter_arguments(self) -> List[str]:
        """Return the ROS arguments that give every node its parameters: the params files."""
        args = []
        for path in self.params_files:
            args += ['--params-file', path]
        if self.overrides:
            # A YAML file after the others: node-specific entries of a params file win over
            # `-p name:=value` (seen with these wheels), so overrides go in a file too.
            args += ['--params-file', self._overrides_file()]
        if self._robot_argument:
            args += ['-p', f'robot:={self.robot}']
        return args

    def _overrides_file(self) -> str:
        path = os.path.join(self.log_dir, 'overrides.yaml')
        data = {node: {'ros__parameters': dict(values)}
                for node, values in self.overrides.items()}
        with open(path, 'w') as f:
            yaml.safe_dump(data, f)
        return path

    def start(self) -> 'CosmosGraph':
        order = list(self.order) if self.order else [n[1] for n in self.nodes]
        by_exe = {n[1]: n for n in self.nodes}
        composed = {tuple(g) for g in self.compose}
        for members in processes_of(order, self.compose):
            if members in composed:
                self.processes.append(self._spawn('cosmos_bringup', '+'.join(members),
                                                  nodes=members))
            else:
                self.processes.append(self._spawn(by_exe[members[0]][0], members[0]))
        return self

    def _spawn(self, package: str, executable: str, banner: Optional[str] = None,
               nodes: Optional[Sequence[str]] = None) -> GraphProcess:
        """
        Start one process in a session of its own; its log to <log_dir>/<executable>.log.

        nodes: the executables of a composed process (``executable``: their '+' name).
        banner: append to the log after this line (a restart), else start the log afresh.
        """
        log_path = os.path.join(self.log_dir, f'{executable}.log')
        log = open(log_path, 'w' if banner is None else 'a')
        try:
            if banner is not None:
                log.write(f'\n{banner}\n')
                log.flush()
            cmd, env = self.command(package, executable, nodes), node_environment(self.env)
            host = self.host_of(executable)
            if host is not None:
                cmd = self.network.exec_prefix(host) + cmd
                env = self.network.environment(host, env)
            popen = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, start_new_session=True,
                                     env=env)
        finally:
            log.close()
        return GraphProcess(executable, popen, log_path, tuple(nodes or ()))

    def host_of(self, name: str) -> Optional[str]:
        """Return the host of a process (an executable, or a composed '+' name); None: here."""
        if self.hosts is None:
            return None
        return host_of(self.hosts, name.split('+')[0])

    def processes_on(self, host: str) -> List[str]:
        """Return the names of the processes running on ``host``."""
        return [p.name for p in self.processes if self.host_of(p.name) == host]

    def check_alive(self) -> None:
        for proc in self.processes:
            if proc.name in self.expect_dead:
                continue
            code = proc.popen.poll()
            if code is not None:
                raise RuntimeError(f'{proc.name} exited with status {code}:\n{proc.log_tail()}')

    def wait_until_publishing(self, node, timeout: float = 60.0, executor=None) -> None:
        """
        Block until every node's topic has delivered a message to `node` (an rclpy Node).

        executor: the executor `node` is spun by, if it has one (else rclpy's global one).
        """
        seen = set()
        subs = []
        running = {exe for p in self.processes for exe in p.nodes}
        for _, exe, topic in self.nodes:
            if exe not in running:
                continue
            # raw: only the arrival matters, so nothing is deserialized (a sample the
            # message type cannot take, e.g. left by a killed process, cannot stop the wait)
            subs.append(node.create_subscription(
                TOPIC_TYPES[topic], topic, lambda _m, t=topic: seen.add(t), CONTROL_QOS,
                raw=True))
        wanted = {t for _, exe, t in self.nodes if exe in running}
        deadline = time.monotonic() + timeout
        try:
            while not wanted <= seen:
                self.check_alive()
                if time.monotonic() > deadline:
                    raise TimeoutError(f'not publishing after {timeout} s: '
                                       f'{sorted(wanted - seen)}')
                if executor is None:
                    rclpy.spin_once(node, timeout_sec=0.05)
                else:
                    executor.spin_once(timeout_sec=0.05)
        finally:
            for sub in subs:
                node.destroy_subscription(sub)

    # ------------------------------------------------------------------ stop
    def stop(self, grace: float = 5.0) -> None:
        """SIGINT every process group, then SIGTERM, then SIGKILL; wait for each."""
        for sig, wait in ((signal.SIGINT, grace), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            alive = [p for p in self.processes if p.popen.poll() is None]
            if not alive:
                break
            for proc in alive:
                try:
                    os.killpg(proc.popen.pid, sig)
                except ProcessLookupError:
                    pass
            deadline = time.monotonic() + wait
            for proc in alive:
                try:
                    proc.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        # Children of a process group that outlived their leader.
        for proc in self.processes:
            try:
                os.killpg(proc.popen.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def kill(self, executable: str) -> None:
        """SIGKILL the node's process group (it is then expected dead until restart())."""
        self.expect_dead.add(executable)
        for proc in self.processes:
            if proc.name == executable and proc.popen.poll() is None:
                os.killpg(proc.popen.pid, signal.SIGKILL)
                proc.popen.wait(timeout=5)

    def interrupt(self, executable: str, timeout: float = 10.0) -> Optional[int]:
        """
        Send SIGINT to the node's process group and wait for it to exit; return its status.

        The node is then expected dead until restart(). Raises TimeoutError if it is still
        running after `timeout` s (stop() or kill() ends it then).
        """
        self.expect_dead.add(executable)
        code = None
        for proc in self.processes:
            if proc.name != executable:
                continue
            if proc.popen.poll() is None:
                try:
                    os.killpg(proc.popen.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
                try:
                    proc.popen.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    raise TimeoutError(
                        f'{executable} still running {timeout} s after SIGINT') from None
            code = proc.popen.returncode
        return code

    def restart(self, executable: str) -> GraphProcess:
        """
        Start the node's process again: the same command, its log appended to the same file.

        A process of it still alive is killed first (SIGKILL to its group). The new process
        replaces the old one in `processes` (so stop() stops it) and check_alive() watches
        it again.
        """
        by_exe = {n[1]: n for n in self.nodes}
        nodes = next((p.nodes for p in self.processes if p.name == executable), (executable,))
        package = by_exe[executable][0] if len(nodes) == 1 else 'cosmos_bringup'
        index = None
        for i, proc in enumerate(self.processes):
            if proc.name != executable:
                continue
            index = i
            if proc.popen.poll() is None:
                self.expect_dead.add(executable)
                os.killpg(proc.popen.pid, signal.SIGKILL)
                proc.popen.wait(timeout=5)
            try:
                os.killpg(proc.popen.pid, signal.SIGKILL)   # children that outlived it
            except (ProcessLookupError, PermissionError):
                pass
        new = self._spawn(package, executable,
                          banner=f'--- CosmosGraph.restart({executable!r}) ---',
                          nodes=nodes if len(nodes) > 1 else None)
        if index is None:
            self.processes.append(new)
        else:
            self.processes[index] = new
        self.expect_dead.discard(executable)
        return new

    def __enter__(self) -> 'CosmosGraph':
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc) -> None:
        self.stop()


def start_observed_graph(log_dir: str, overrides=None, order=None, wait: bool = True,
                         name: str = 'cosmos_observer', urdf: Optional[str] = None,
                         remaps=None, params_files=(), compose=(),
                         robot: Optional[str] = None, commander: bool = False,
                         hosts=None, network=None):
    """
    Start the graph and an Observer; wait until every node publishes and coefficients flow.

    The caller stops both (observer.destroy(), graph.stop()); on failure here both are
    stopped before the exception propagates.
    remaps: CosmosGraph.remaps; a remapped publisher's topic then needs a relay before
    `wait` can see it publish (start with wait=False, add the relay, then wait).
    params_files: more params files after config/cosmos.yaml (e.g. config/cosmos_1khz.yaml).
    compose: CosmosGraph.compose (default: one process per node). robot: CosmosGraph.robot.
    commander: CosmosGraph.commander (the task commander too). hosts, network:
    CosmosGraph.hosts and .network (this process must already use network.environment()).
    The Observer's model has the rotor inertias when the simulator has them (its parameter
    rotor_inertia from these files and overrides; every node carries the same).
    """
    graph = CosmosGraph(params_files=[default_params_file(), *params_files],
                        overrides=overrides or {}, order=order, log_dir=log_dir,
                        remaps=remaps or {}, compose=compose, robot=robot,
                        commander=commander, hosts=hosts, network=network)
    observer = None
    try:
        graph.start()
        rotors = (overrides or {}).get('puma_sim', {}).get(
            'rotor_inertia', simulator_parameters(graph.params_files)['rotor_inertia'])
        observer = Observer(name, urdf=urdf, rotor_inertia=bool(rotors), robot=graph.robot)
        if wait:
            graph.wait_until_publishing(observer.node, timeout=90.0,
                                        executor=observer.executor)
            # Each topic is matched on its own: coefficients seen do not mean joint states
            # reach this observer yet.
            observer.spin_until(lambda: observer.coefficients and observer.joint_states, 30.0,
                                'first coefficients and joint states', graph)
    except BaseException:
        if observer is not None:
            observer.destroy()
        graph.stop()
        raise
    return graph, observer


def robots() -> List[str]:
    """Return the robots of cosmos_description (urdf/<robot>.yaml)."""
    return sorted(p.stem for p in urdf_dir().glob('*.yaml'))


def main(argv=None) -> int:
    """bringup: start the graph, wait until it publishes, run until Ctrl-C, stop everything."""
    parser = argparse.ArgumentParser(
        prog='bringup', description='Start the COSMOS nodes as separate processes, wait '
        'until each publishes, and stop them all on Ctrl-C or when one fails.')
    parser.add_argument('--robot', default=None, help='the robot of every node (parameter '
                        'robot): ' + ', '.join(robots()) + " (default: the params files' or "
                        'puma560)')
    parser.add_argument('--params-file', action='append', default=[],
                        help='YAML parameters (default: share/cosmos_bringup/config/cosmos.yaml)'
                        '; may be repeated, later files override earlier ones')
    parser.add_argument('--log-dir', default=None, help='where each node writes its log')
    parser.add_argument('--timeout', type=float, default=60.0,
                        help='seconds to wait for every node to publish (default 60)')
    parser.add_argument('--compose', action='append', default=[], metavar='GROUP',
                        help=COMPOSE_HELP)
    parser.add_argument('--hosts', nargs='?', const=DEFAULT_HOSTS, default=None,
                        metavar='HOSTS', help=HOSTS_HELP)
    parser.add_argument('--no-commander', action='store_true',
                        help='without the task commander (the user-level program that '
                        'scripts/task_spec pose, wrench and path drive)')
    args = parser.parse_args(argv)
    for path in args.params_file:
        if not os.path.isfile(path):
            parser.error(f'--params-file {path!r}: no such file')
    if args.timeout <= 0:
        parser.error(f'--timeout {args.timeout}: must be > 0')
    if args.robot is not None and args.robot not in robots():
        parser.error(f'--robot {args.robot!r}: not one of {", ".join(robots())}')

    # Ctrl-C (SIGINT) and SIGTERM both stop the graph; SIGINT is re-armed because a shell
    # starts background jobs with it ignored.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    network = None
    try:
        graph = CosmosGraph(params_files=args.params_file or (), log_dir=args.log_dir,
                            compose=args.compose, robot=args.robot,
                            commander=not args.no_commander)
        if args.hosts is not None:
            hosts = load_assignment(args.hosts, [n[1] for n in graph.nodes])
            network = HostNetwork(list(hosts), os.path.join(graph.log_dir, 'hosts'))
            graph = CosmosGraph(params_files=args.params_file or (), log_dir=graph.log_dir,
                                compose=args.compose, robot=args.robot,
                                commander=not args.no_commander, hosts=hosts,
                                network=network)
    except ValueError as err:
        parser.error(str(err))
    if network is not None:
        try:
            network.create()
        except RuntimeError as err:     # the namespaces could not be made (removed again)
            print(f'bringup: --hosts: {err}', file=sys.stderr, flush=True)
            return 1
    if network is not None:     # before rclpy starts: Fast DDS reads the profile once
        os.environ.update(network.environment())
    # Without rclpy's signal handlers: theirs chain to the Python one through pybind11,
    # which failed ('Unable to convert call argument') when Ctrl-C came during the wait.
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    status = 0
    try:
        node = rclpy.create_node('cosmos_bringup')
        graph.start()
        print(f'bringup: started {sum(len(p.nodes) for p in graph.processes)} nodes in '
              f'{len(graph.processes)} processes; logs in {graph.log_dir}', flush=True)
        if network is not None:
            for host, members in graph.hosts.items():
                print(f'bringup: host {host} ({network.namespace(host)}, '
                      f'{network.address(host)}): {", ".join(members)}', flush=True)
            print('bringup: to reach the graph from another shell of this machine: export '
                  f'FASTRTPS_DEFAULT_PROFILES_FILE={network.profile()} '
                  'ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET', flush=True)
        graph.wait_until_publishing(node, timeout=args.timeout)
        print('bringup: every node is up and publishing; Ctrl-C stops them all', flush=True)
        while True:
            graph.check_alive()
            time.sleep(0.2)
    except KeyboardInterrupt:
        print('bringup: stopping', flush=True)
    except (RuntimeError, TimeoutError) as err:
        print(f'bringup: {err}', file=sys.stderr, flush=True)
        status = 1
    finally:
        graph.stop()
        if network is not None:
            for error in network.remove():
                print(f'bringup: {error}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
