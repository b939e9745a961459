"""
Run an experiment on the real five-node graph, the way a user would, and collect results.

An experiment module (zero_force.py, impact.py, ...) defines NAME, TITLE and
``run(ctx)``. ``ctx`` (an ExperimentContext) starts graphs with ``ctx.session(label,
overrides)``: fresh processes with parameter overrides, an Observer node in this process
that publishes task specifications on /task_spec, and a TopicRecorder that records every
topic into the experiment's MCAP file. A session ALWAYS stops its graph when the ``with``
block ends, on error or Ctrl-C too. Metrics are added to ``ctx.result`` with their paper
value and target; the experiment's plots go to ctx.plot_path(...).

rclpy must be initialised by the caller (the demo, or the tests' fixture).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import json
import math
import os
import signal
import threading
import time
import traceback
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

from cosmos_bringup.graph import (default_params_file, share_dir, simulator_parameters,
                                  start_observed_graph)
from cosmos_commander.coefficients import gains_in_force
from cosmos_commander.metrics import unique_in_time
from cosmos_description import DEFAULT_ROBOT, load_robot
from cosmos_experiments.recording import McapBag, TopicRecorder
from cosmos_experiments.tasks import select_robot
from cosmos_nodes.conversions import wrench_to_array
from cosmos_nodes.lockstep import decimation, ns_to_stamp, period_ns, stamp_to_ns
from cosmos_nodes.topics import CONTROL_QOS
from geometry_msgs.msg import WrenchStamped
import numpy as np
from puma_sim.parameters import default_contributions
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

#: Wall time without any simulated progress after which a session is declared stuck.
STALL_TIMEOUT_S = 30.0
TARGET_OPS = {'<=': lambda v, b: v <= b, '>=': lambda v, b: v >= b,
              '<': lambda v, b: v < b, '>': lambda v, b: v > b,
              '==': lambda v, b: v == b}


@dataclass
class Check:
    """One row of the result table: a metric, the paper's value, a target, the verdict."""

    metric: str
    value: Any
    paper: Optional[Any] = None
    target: Optional[Tuple[str, Any]] = None
    passed: Optional[bool] = None
    note: str = ''

    def as_dict(self) -> Dict[str, Any]:
        d = dataclasses.asdict(self)
        d['target'] = None if self.target is None else f'{self.target[0]} {self.target[1]}'
        return d


@dataclass
class Result:
    """What one experiment produced."""

    name: str
    title: str
    status: str = 'not run'        # 'ok', 'error', 'interrupted'
    error: str = ''
    metrics: Dict[str, Any] = field(default_factory=dict)
    checks: List[Check] = field(default_factory=list)
    parameters: Dict[str, Any] = field(default_factory=dict)
    plots: List[str] = field(default_factory=list)
    bag: str = ''
    bag_counts: Dict[str, int] = field(default_factory=dict)
    series: Dict[str, Any] = field(default_factory=dict)   # arrays for plots and tests
    wall_time_s: float = 0.0
    sim_time_s: float = 0.0

    def add(self, metric: str, value: Any, paper: Any = None,
            target: Optional[Tuple[str, Any]] = None, note: str = '',
            table: bool = True) -> Any:
        """
        Record a metric (snake_case, unit in the name); with ``table`` also a table row.

        ``target`` = (op, bound), op one of <=, >=, <, >, ==; the verdict is computed here
        from the value, never set by hand. A value of None (not measured) fails a target.
        """
        value = _plain(value)
        self.metrics[metric] = value
        if table:
            passed = None
            if target is not None:
                op, bound = target
                if op not in TARGET_OPS:
                    raise ValueError(f'target op {op!r}: one of {sorted(TARGET_OPS)}')
                passed = (value is not None and not _is_nan(value)
                          and bool(TARGET_OPS[op](value, bound)))
            self.checks.append(Check(metric, value, paper, target, passed, note))
        return value

    def as_dict(self) -> Dict[str, Any]:
        return {
            'title': self.title, 'status': self.status, 'error': self.error,
            'wall_time_s': round(self.wall_time_s, 3), 'sim_time_s': round(self.sim_time_s, 3),
            'metrics': self.metrics, 'checks': [c.as_dict() for c in self.checks],
            'parameters': _plain(self.parameters), 'plots': self.plots, 'bag': self.bag,
            'bag_message_counts': dict(self.bag_counts),
        }


def _is_nan(value) -> bool:
    return isinstance(value, float) and math.isnan(value)


def _plain(value):
    """Convert numpy scalars/arrays to Python numbers/lists (for JSON); nan/inf -> None."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


# Lockstep pacing by the experiment process (Session(pace=True)).
PACE_TOPIC = '/experiment/pace'


class SafeHold(RuntimeError):
    """The simulator latched the safe hold during a session (docs/safety.md)."""


def update_period_ns(params_files: Sequence[str], overrides: Dict[str, Dict[str, Any]],
                     robot: str) -> int:
    """
    Return the dynamics node's update period (ns) in a graph of these files and overrides.

    The shared rates (servo_rate_hz, dynamics_rate_hz) as config/cosmos.yaml, then the
    files, then the overrides' '/**' section set them (cosmos_nodes.lockstep).
    """
    values = simulator_parameters([default_params_file(), *params_files], robot=robot)
    values.update(overrides.get('/**', {}))
    return period_ns(values) * decimation(values)


class Session:
    """One graph run: processes, Observer, TopicRecorder; always stopped on exit."""

    def __init__(self, ctx: 'ExperimentContext', label: str,
                 overrides: Optional[Dict[str, Dict[str, Any]]] = None, pace: bool = False,
                 params_files: Sequence[str] = (), commander: bool = False):
        """
        Prepare a session; the graph starts on entering the context.

        params_files: shipped params files after config/cosmos.yaml (design.Setup.paths());
        overrides: what varies between the runs of one experiment (a start pose, the
        plant's friction), in a last params file.

        pace: the experiment process becomes one more lockstep contribution (zero torque on
        PACE_TOPIC), answered only after its action has seen the tick, so a specification
        it streams (time-varying Omega) is in step with simulated time however slowly this
        process runs. Without it, lockstep does not wait for the experiment.
        commander: the graph has the task commander (CosmosGraph.commander).
        """
        self.ctx = ctx
        self.label = label
        self.params_files = tuple(params_files) + tuple(ctx.params_files)
        overrides = {k: dict(v) for k, v in (overrides or {}).items()}
        self.pace = pace
        self.commander = commander
        self._pace_pub = None
        self._paced_stamp = None
        self._pace_held: Optional[Callable[[], bool]] = None   # while true: no pace answer
        self._acted_t = None              # sim time of the last tick run_until acted on
        # the dynamics node's update period, from the rates this graph is started with: known
        # before the first message (learnt from the first updates, whether tick d counted as
        # complete would depend on whether its coefficients had arrived yet)
        self._update_period_ns = update_period_ns(self.params_files, overrides, ctx.robot)
        if pace:
            sim = overrides.setdefault('puma_sim', {})
            sim['contributions'] = list(sim.get(
                'contributions', default_contributions(load_robot(ctx.robot)))) + [PACE_TOPIC]
        self.overrides = _plain(overrides)    # numpy values -> YAML-safe numbers
        self.graph = None
        self.obs = None
        self.recorder: Optional[TopicRecorder] = None
        self._ext_pub = None
        self._resetting = False

    # ------------------------------------------------------------------ life cycle
    def __enter__(self) -> 'Session':
        safe = ''.join(c if c.isalnum() or c in '-_.' else '_' for c in self.label)
        log_dir = os.path.join(self.ctx.out_dir, 'logs', self.ctx.name, safe)
        self.ctx.progress(f'{self.label}: starting the graph')
        self.graph, self.obs = start_observed_graph(
            log_dir, self.overrides, name=f'experiment_{self.ctx.name}',
            params_files=self.params_files, compose=self.ctx.compose, robot=self.ctx.robot,
            commander=self.commander, hosts=self.ctx.hosts, network=self.ctx.network)
        try:
            self.recorder = TopicRecorder(self.obs.node, self.ctx.bag)
            self.recorder.discover()
            self.ctx.bag.metadata(f'session {self.label}', {
                'experiment': self.ctx.name, 'label': self.label,
                'overrides': json.dumps(_plain(self.overrides)),
                'params_files': json.dumps([os.path.basename(f) for f in self.params_files]),
                'started_wall_ns': time.time_ns()})
            # paced: from the dynamics node's second update on (a tick the run fixes)
            self.run_until(lambda: bool(self.obs.joint_states and self.obs.coefficients) and (
                not self.pace or self._second_update()),
                'first joint state and coefficients')
        except BaseException:
            self._stop()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self._stop()

    def _stop(self) -> None:
        # A second Ctrl-C must not cut the stopping of the processes short.
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            if self.recorder is not None:
                self.ctx.result.sim_time_s += max(0.0, self.sim_time)
                self.recorder.stop()
            if self.obs is not None:
                self.obs.destroy()
        finally:
            try:
                if self.graph is not None:
                    self.graph.stop()
            finally:
                if main:
                    signal.signal(signal.SIGINT, previous)

    # ------------------------------------------------------------------ time
    @property
    def sim_time(self) -> float:
        return self.obs.sim_time if self.obs is not None else -1.0

    def run_until(self, predicate: Callable[[], bool], what: str,
                  action: Optional[Callable[[float], None]] = None,
                  max_sim_s: Optional[float] = None) -> None:
        """
        Spin until predicate() holds; call action(sim_time) whenever simulated time moves.

        Raises TimeoutError when the simulation makes no progress for STALL_TIMEOUT_S of
        wall time, or when max_sim_s of simulated time pass first.

        Paced (pace=True), this process is a lockstep participant: predicate and action see
        every message of the newest tick k and none of a later one (_tick_complete), and
        tick k is answered only after them, so the run returns frozen at the first tick whose
        messages satisfy the predicate, whatever the processes' speeds.
        """
        obs, executor = self.obs, self.obs.executor
        start = self.sim_time
        last_t, last_progress = start, time.monotonic()
        while True:
            complete = not self.pace or self._tick_complete()
            if complete and predicate():
                return
            if obs.holding and not self._resetting:
                raise SafeHold(f'{self.label}: {what}: safe hold at sim time {obs.sim_time:.3f}'
                               f' s: {obs.hold_reason}')
            if self.pace and complete:
                t = obs.sim_time
                if action is not None and t != self._acted_t:
                    self._acted_t = t
                    action(t)
                self._answer_pace()
            executor.spin_once(timeout_sec=0.005)
            self._drain()
            now = time.monotonic()
            t = obs.sim_time
            if t != last_t:
                last_t, last_progress = t, now
                if action is not None and not self.pace:
                    action(t)
            elif now - last_progress > STALL_TIMEOUT_S:
                self.graph.check_alive()
                raise TimeoutError(f'{self.label}: {what}: no simulated progress for '
                                   f'{STALL_TIMEOUT_S} s (sim time {t:.3f} s)')
            if max_sim_s is not None and t - start > max_sim_s:
                raise TimeoutError(f'{self.label}: {what}: not reached within {max_sim_s} s '
                                   'of simulated time')
            self.recorder.discover(min_interval_s=1.0)
            self.ctx.tick()

    def _second_update(self) -> bool:
        """Return True once the newest tick is at or after the dynamics node's second update."""
        joint_states = self.obs.joint_states
        return bool(joint_states) and (stamp_to_ns(joint_states[-1].header.stamp)
                                       >= self._update_period_ns)

    def _tick_complete(self) -> bool:
        """
        Return True when every message of the newest tick k is in (paced, run_until).

        The joint state of k, and of each tick-stamped stream that has delivered before (the
        true contact wrench, the sensed wrench), the sample of k; at a dynamics update tick
        (a multiple of the update period, learnt from the first two updates) its
        coefficients. Nothing of tick k + 1 exists before this process has answered k.
        """
        obs = self.obs
        if not obs.joint_states:
            return False
        ns = stamp_to_ns(obs.joint_states[-1].header.stamp)
        for stream in (obs.contact, obs.wrench):
            if stream and stamp_to_ns(stream[-1].header.stamp) != ns:
                return False
        if ns % self._update_period_ns == 0:
            return bool(obs.coefficients) and stamp_to_ns(obs.coefficients[-1].header.stamp) == ns
        return True

    def _answer_pace(self) -> None:
        """Pacing: answer the newest joint state with a zero contribution (see __init__)."""
        if not self.pace or not self.obs.joint_states:
            return
        if self._pace_held is not None and self._pace_held():
            return
        if self._pace_pub is None:
            self._pace_pub = self.obs.node.create_publisher(JointState, PACE_TOPIC,
                                                            CONTROL_QOS)
        stamp = self.obs.joint_states[-1].header.stamp
        msg = JointState()
        msg.header.stamp = stamp
        msg.header.frame_id = 'experiment'
        joints = self.obs.robot.arm_joints
        msg.name = list(joints)
        msg.effort = [0.0] * len(joints)
        self._pace_pub.publish(msg)

    def _taken(self) -> int:
        obs = self.obs
        return (self.recorder.received + len(obs.joint_states) + len(obs.coefficients)
                + len(obs.wrench) + len(obs.contact)
                + sum(len(v) for v in obs.torques.values()))

    def _drain(self, limit: int = 500) -> None:
        """Take what is ready (one callback per spin_once); stop at the first idle call."""
        executor = self.obs.executor
        for _ in range(limit):
            before = self._taken()
            executor.spin_once(timeout_sec=0.0)
            if self._taken() == before:
                break

    def flush(self, timeout: float = 10.0) -> None:
        """Spin until the recorder holds every joint state the Observer has seen."""
        target = self.sim_time
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            data = self.recorder.data.get('/joint_states')
            if data:
                last = deserialize_message(data[-1][1], JointState)
                if stamp_to_ns(last.header.stamp) * 1e-9 >= target - 1e-9:
                    self._drain()
                    return
            self.obs.executor.spin_once(timeout_sec=0.005)
            self._drain()
        raise TimeoutError(f'{self.label}: the recorder did not catch up with sim time '
                           f'{target:.3f} s within {timeout} s')

    def reset_hold(self, timeout: float = 30.0) -> str:
        """Leave the safe hold through /safety/reset (Observer.reset_hold); return its message."""
        self._resetting = True
        try:
            return self.obs.reset_hold(lambda predicate, what: self.run_until(predicate, what),
                                       timeout=timeout)
        finally:
            self._resetting = False

    def run_for(self, sim_seconds: float, action: Optional[Callable[[float], None]] = None
                ) -> None:
        """Run the simulation for sim_seconds (calling action on each new simulated time)."""
        target = self.sim_time + sim_seconds
        self.run_until(lambda: self.sim_time >= target - 1e-9, f'sim time {target:.3f} s',
                       action)

    # ------------------------------------------------------------------ commands
    def send(self, spec) -> int:
        """
        Publish a TaskSpec; wait until accepted (ValueError: rejected); return its revision.

        Paced, lockstep holds at the tick run_until left it on (every message of it in,
        the dynamics node's update of it too) until the node has decided the
        specification, so it is in force from the node's next update on: a tick fixed by
        the run alone.
        """
        self.run_until(lambda: self.obs.task_pub.get_subscription_count() > 0,
                       'dynamics subscribed to /task_spec')
        stamp = self.obs.publish_task(spec)
        if self.pace:
            self._pace_held = lambda: self.obs.decision(stamp) is None
        try:
            return self.obs.await_decision(stamp, self.run_until, spec)
        except ValueError as err:
            raise ValueError(f'{self.label}: {err}') from None
        finally:
            self._pace_held = None

    def publish(self, spec) -> None:
        """Publish a TaskSpec without waiting (time-varying specifications)."""
        self.obs.task_pub.publish(spec)

    def set_parameters(self, node: str, values: Dict[str, float]) -> float:
        """
        Set double parameters of a running node (its set_parameters service).

        Returns the sim time (s) of the answer; ValueError with the node's reason when one
        is refused.
        """
        client = self.obs.node.create_client(SetParameters, f'/{node}/set_parameters')
        try:
            self.run_until(client.service_is_ready, f'{node} parameter service')
            future = client.call_async(SetParameters.Request(parameters=[
                Parameter(name=name, value=ParameterValue(
                    type=ParameterType.PARAMETER_DOUBLE, double_value=float(value)))
                for name, value in values.items()]))
            self.run_until(future.done, f'{node} parameters answered')
        finally:
            self.obs.node.destroy_client(client)
        refused = [r.reason for r in future.result().results if not r.successful]
        if refused:
            raise ValueError(f'{self.label}: {node}: {"; ".join(refused)}')
        return self.sim_time

    def push(self, force_R0: Sequence[float]) -> None:
        """Publish /puma_sim/external_force: push the finger tip (N, R0) until replaced."""
        if self._ext_pub is None:
            self._ext_pub = self.obs.node.create_publisher(
                WrenchStamped, '/puma_sim/external_force', 10)
        msg = WrenchStamped()
        ns_to_stamp(int(round(max(0.0, self.sim_time) * 1e9)), msg.header.stamp)
        msg.header.frame_id = 'base_link'
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in force_R0)
        self._ext_pub.publish(msg)

    def tip_pose(self):
        return self.obs.tip_pose()

    def q(self) -> np.ndarray:
        return np.asarray(self.obs.joint_states[-1].position, dtype=float)

    def gains(self, direction) -> Dict[str, float]:
        """Return the force-loop gains in force along ``direction`` (gains_in_force)."""
        return gains_in_force(self.obs.coefficients[-1], direction)

    # ------------------------------------------------------------------ recorded data
    def messages(self, topic: str) -> list:
        """Return the recorded messages of a topic (after catching up with the Observer)."""
        if self.graph is not None and self.recorder._subscriptions:
            self.flush()
        return self.recorder.messages(topic)

    def late_ticks_pct(self) -> Optional[float]:
        """
        Return the share of real-time ticks stepped with a servo's torque of an earlier tick.

        From the simulator's last count on /diagnostics (once a simulated second,
        puma_sim.pacing.realtime_counts), the later of the servos; None in lockstep or
        before the first count.
        """
        for status in reversed(self.obs.diagnostics):
            values = {kv.key: kv.value for kv in status.values}
            if status.name == 'puma_sim' and 'realtime_ticks' in values:
                ticks = int(values['realtime_ticks'])
                late = [int(v) for k, v in values.items() if k.startswith('late_ticks ')]
                return 100.0 * max(late) / ticks if ticks and late else None
        return None

    def revision_times(self) -> Dict[int, float]:
        """Revision -> simulated time (s) of the first coefficients carrying it."""
        times: Dict[int, float] = {}
        for msg in self.messages('/dynamics/coefficients'):
            rev = int(msg.task_revision)
            t = stamp_to_ns(msg.header.stamp) * 1e-9
            if rev not in times or t < times[rev]:
                times[rev] = t
        return times

    def wrench_series(self, topic: str) -> Tuple[np.ndarray, np.ndarray]:
        """(t, wrench (N, 6)) of a WrenchStamped topic, one sample per simulated time."""
        msgs = self.messages(topic)
        if not msgs:
            return np.zeros(0), np.zeros((0, 6))
        t = np.array([stamp_to_ns(m.header.stamp) * 1e-9 for m in msgs])
        w = np.array([wrench_to_array(m.wrench) for m in msgs])
        return unique_in_time(t, w)

    def joint_series(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, q (N, 6), qd (N, 6)) from /joint_states, one sample per simulated time."""
        msgs = self.messages('/joint_states')
        t = np.array([stamp_to_ns(m.header.stamp) * 1e-9 for m in msgs])
        q = np.array([list(m.position) for m in msgs])
        qd = np.array([list(m.velocity) for m in msgs])
        return unique_in_time(t, q, qd)

    def tip_series(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, position (N, 3), rotation (N, 3, 3)) of the contact frame from /joint_states."""
        t, q, _ = self.joint_series()
        kin = self.obs.kin
        poses = [kin.contact_pose(qi) for qi in q]
        return t, np.array([p for p, _ in poses]), np.array([R for _, R in poses])


class ExperimentContext:
    """Where an experiment runs: output directory, its MCAP file, progress, its Result."""

    def __init__(self, name: str, title: str, out_dir: str, quick: bool = False,
                 index: int = 1, total: int = 1, log: Callable[[str], None] = print,
                 params_files: Sequence[str] = (), compose: Sequence = (),
                 realtime: bool = False, robot: str = DEFAULT_ROBOT, hosts=None,
                 network=None):
        """
        Set up the context of one experiment.

        hosts, network: every session's nodes on these hosts (CosmosGraph.hosts, .network;
        this process already uses network.environment()).

        robot: the robot of every session's graph (cosmos_description), made the
        experiments' robot (tasks.select_robot: poses and scene).

        params_files: given to every session after its own (the plant: BACKEND_FILES).
        compose: the processes of every session's graph (CosmosGraph.compose; default one
        process per node). realtime: every session's graph runs in real time (lockstep
        false: the simulator steps on its period timer whether or not the torques came), and
        no session is paced (pacing is a lockstep contribution).
        """
        self.name = name
        self.robot = robot
        select_robot(robot)
        self.params_files = tuple(params_files)
        self.compose = tuple(compose)
        self.hosts, self.network = hosts, network
        self.realtime = bool(realtime)
        self.out_dir = out_dir
        self.quick = quick
        self.index, self.total = index, total
        self.log = log
        self.result = Result(name, title)
        self.started = time.monotonic()
        self._bag: Optional[McapBag] = None
        self._last_tick_print = time.monotonic()
        self._status = ''
        os.makedirs(os.path.join(out_dir, 'plots'), exist_ok=True)

    @property
    def bag(self) -> McapBag:
        if self._bag is None:
            path = os.path.join(self.out_dir, 'bags', f'{self.name}.mcap')
            self._bag = McapBag(path)
            self.result.bag = os.path.relpath(path, self.out_dir)
        return self._bag

    def session(self, label: str, overrides: Optional[Dict[str, Dict[str, Any]]] = None,
                pace: bool = False, params_files: Sequence[str] = (),
                commander: bool = False) -> Session:
        """Return a Session of this experiment (in real time: lockstep off, not paced)."""
        if self.realtime:
            overrides = {k: dict(v) for k, v in (overrides or {}).items()}
            overrides.setdefault('/**', {})['lockstep'] = False
            pace = False
        return Session(self, label, overrides, pace=pace, params_files=params_files,
                       commander=commander)

    def add_late_ticks(self, session: Session, prefix: str) -> None:
        """In real time, add the run's late ticks (Session.late_ticks_pct) as a metric."""
        if self.realtime:
            self.result.add(prefix + 'late_ticks_pct', session.late_ticks_pct(),
                            note='ticks the simulator stepped with a torque of an earlier '
                            'tick (the later of the servos): the loop lost a period there')

    def progress(self, text: str) -> None:
        """Say what is happening now (prefixed with experiment index and elapsed time)."""
        self._status = text
        elapsed = time.monotonic() - self.started
        self.log(f'[{self.index}/{self.total} {self.name} {elapsed:6.1f} s] {text}')
        self._last_tick_print = time.monotonic()

    def tick(self) -> None:
        """Repeat the status every 15 s while spinning, so that a long run shows life."""
        if time.monotonic() - self._last_tick_print > 15.0 and self._status:
            self.progress(f'{self._status} (still running)')

    def plot_path(self, stem: str) -> str:
        path = os.path.join(self.out_dir, 'plots', f'{self.name}_{stem}.png')
        self.result.plots.append(os.path.relpath(path, self.out_dir))
        return path

    def close(self) -> None:
        if self._bag is not None:
            self._bag.close()
            self.result.bag_counts = dict(self._bag.counts)


#: The params files that select each plant (after the experiments' own), in config/.
BACKEND_FILES = {'pybullet': (), 'mujoco': ('cosmos_mujoco.yaml',)}


def backend_paths(backend: str) -> Tuple[str, ...]:
    """Return the installed params files of ``backend`` (BACKEND_FILES)."""
    return tuple(os.path.join(share_dir(), 'config', f) for f in BACKEND_FILES[backend])


def run_experiment(module, out_dir: str, quick: bool = False, index: int = 1,
                   total: int = 1, log: Callable[[str], None] = print,
                   backend: str = 'pybullet', compose: Sequence = (),
                   realtime: bool = False, robot: str = DEFAULT_ROBOT, hosts=None,
                   network=None) -> Result:
    """
    Run one experiment module; return its Result (status 'error' with the traceback if it failed).

    ``backend``: the simulator's plant for every session (BACKEND_FILES); ``compose``: its
    processes (CosmosGraph.compose); ``realtime``: its graphs in real time
    (ExperimentContext; only modules with REALTIME = True have real-time runs); ``robot``:
    cosmos_description's robot of every session; ``hosts``, ``network``: its nodes on these
    hosts (ExperimentContext).

    Ctrl-C (KeyboardInterrupt) stops the experiment: its graph is stopped and its MCAP
    file closed, and the Result comes back with status 'interrupted' (the caller stops).
    """
    if realtime and not getattr(module, 'REALTIME', False):
        raise ValueError(f'experiment {module.NAME!r} has no real-time run')
    ctx = ExperimentContext(module.NAME, module.TITLE, out_dir, quick, index, total, log,
                            params_files=backend_paths(backend), compose=compose,
                            realtime=realtime, robot=robot, hosts=hosts, network=network)
    ctx.progress(f'{module.TITLE}{" (quick)" if quick else ""}')
    try:
        module.run(ctx)
        ctx.result.status = 'ok'
    except KeyboardInterrupt:
        ctx.result.status = 'interrupted'
        ctx.result.error = 'interrupted (Ctrl-C or SIGTERM)'
    except Exception as err:  # noqa: BLE001 - reported in the table and summary.json
        ctx.result.status = 'error'
        ctx.result.error = f'{err!r}\n{traceback.format_exc()}'
        log(f'[{module.NAME}] failed: {err!r}')
    finally:
        ctx.close()
        ctx.result.wall_time_s = time.monotonic() - ctx.started
    ctx.progress(f'done in {ctx.result.wall_time_s:.1f} s wall '
                 f'({ctx.result.sim_time_s:.1f} s simulated)')
    return ctx.result
