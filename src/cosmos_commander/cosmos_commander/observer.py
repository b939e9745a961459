"""
Observe the running COSMOS graph from a process of one's own.

An Observer is an rclpy node with its own executor that records what the graph publishes,
indexed by simulated time, publishes task specifications and waits (in wall time) for
conditions on simulated time. Used by the experiments and the whole-graph tests.
"""

from __future__ import annotations

import time
from typing import Callable, Dict, List, Optional, Tuple

from cosmos_commander.specs import find_decision, Resender
from cosmos_control import load_model, OperationalSpaceModel
from cosmos_description import DEFAULT_ROBOT, load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
from cosmos_nodes.topics import (SAFETY_RECOVER_SERVICE, SAFETY_RESET_SERVICE, SAFETY_STATE_QOS,
                                 SAFETY_STATE_TOPIC, STATUS_QOS, TASK_QOS)
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
import rclpy.executors
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

# The control topics' QoS (best effort, volatile: compatible with their writers) but a deep
# queue: a control node wants only the newest sample, an observer wants every one, and a
# depth-1 reader in a busy test process (garbage collection, other work) loses ticks.
OBSERVER_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT,
                          history=HistoryPolicy.KEEP_LAST, depth=200,
                          durability=DurabilityPolicy.VOLATILE)


class Observer:
    """Records the graph's topics; spins until conditions on simulated time hold."""

    def __init__(self, name: str = 'cosmos_observer', urdf: Optional[str] = None,
                 rotor_inertia: bool = False, robot: str = DEFAULT_ROBOT):
        """
        Create the node; ``kin`` is ``robot``'s model (its URDF's, or ``urdf``).

        rotor_inertia: the model carries the robot description's rotor inertias, as the
        graph's nodes do with their parameter ``rotor_inertia`` (Lambda0 of the robot
        being observed; the kinematics are the same either way).
        """
        self.node = rclpy.create_node(name)
        self.executor = rclpy.executors.SingleThreadedExecutor()
        self.executor.add_node(self.node)
        robot = load_robot(robot)
        self.robot = robot
        self.kin = OperationalSpaceModel(
            load_model(urdf or robot.urdf_path, robot.load_cell_joints,
                       armature=robot.rotor_inertia if rotor_inertia else None),
            frame=robot.contact_frame)
        self.joint_states: List[JointState] = []
        self.coefficients: List[DynamicCoefficients] = []
        self.wrench: List[WrenchStamped] = []
        self.contact: List[WrenchStamped] = []
        self.torques: Dict[str, List[JointState]] = {'/position_servo/torque': [],
                                                     '/orientation_servo/torque': []}
        if len(robot.arm_joints) > 6:        # the redundant arm's posture servo
            self.torques['/posture_servo/torque'] = []
        self.diagnostics: List = []
        n = self.node
        qos = OBSERVER_QOS
        n.create_subscription(JointState, '/joint_states', self.joint_states.append, qos)
        n.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                              self.coefficients.append, qos)
        n.create_subscription(WrenchStamped, '/force_sensor/wrench', self.wrench.append, qos)
        n.create_subscription(WrenchStamped, '/puma_sim/contact', self.contact.append, qos)
        for topic, store in self.torques.items():
            n.create_subscription(JointState, topic, store.append, qos)
        n.create_subscription(DiagnosticArray, '/diagnostics',
                              lambda m: self.diagnostics.extend(m.status), STATUS_QOS)
        self.task_pub = n.create_publisher(TaskSpec, '/task_spec', TASK_QOS)
        self._last_task_stamp = 0
        self._coefficients_at: Dict[int, int] = {}   # stamp -> coefficients seen before
        # The safe hold (docs/safety.md, 'The safe hold', 'Reset'): the simulator's state and
        # its reset service.
        self.safety_states: List[DiagnosticStatus] = []
        n.create_subscription(DiagnosticStatus, SAFETY_STATE_TOPIC, self.safety_states.append,
                              SAFETY_STATE_QOS)
        self.reset_client = n.create_client(Trigger, SAFETY_RESET_SERVICE)
        self.recover_client = n.create_client(Trigger, SAFETY_RECOVER_SERVICE)
        # The dynamics node's decision on every specification (accepted / rejected, why).
        self.task_status: List[DiagnosticStatus] = []
        n.create_subscription(DiagnosticStatus, '/dynamics/task_status', self.task_status.append,
                              STATUS_QOS)

    # ------------------------------------------------------------------ time
    @property
    def sim_time(self) -> float:
        if not self.joint_states:
            return -1.0
        return stamp_to_ns(self.joint_states[-1].header.stamp) * 1e-9

    def spin_until(self, predicate: Callable[[], bool], timeout: float, what: str,
                   graph=None) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if graph is not None:
                graph.check_alive()
            if time.monotonic() > deadline:
                raise TimeoutError(f'{what}: not reached within {timeout} s wall time '
                                   f'(sim time {self.sim_time:.3f} s)')
            self.executor.spin_once(timeout_sec=0.01)
            for _ in range(50):         # drain what is ready: one callback per spin_once
                self.executor.spin_once(timeout_sec=0.0)

    def drain(self, limit: int = 100) -> None:
        """Take what has queued up while this observer was not spinning (no waiting)."""
        for _ in range(limit):
            before = len(self.joint_states)
            for _ in range(50):
                self.executor.spin_once(timeout_sec=0.0)
            # A backlog gives a state on nearly every callback; a running graph, a few.
            if len(self.joint_states) - before < 10:
                return

    def run_for(self, sim_seconds: float, graph, timeout: float = 120.0) -> None:
        """Spin until sim_seconds of simulated time have passed from the newest state."""
        self.drain()    # else "now" is the last state taken, maybe seconds old
        target = self.sim_time + sim_seconds
        self.spin_until(lambda: self.sim_time >= target, timeout,
                        f'sim time {target:.3f} s', graph)

    # ------------------------------------------------------------------ tasks
    def revision(self) -> int:
        return self.coefficients[-1].task_revision if self.coefficients else -1

    def publish_task(self, spec: TaskSpec) -> int:
        """
        Publish a specification stamped uniquely (wall clock, ns); return the stamp.

        The dynamics node's decision on /dynamics/task_status carries the stamp of the
        specification it decided, so the decision is found by stamp: a restarted dynamics
        node counts its revisions from 1 again, so a revision is no mark to wait past.
        """
        stamp = max(time.time_ns(), self._last_task_stamp + 1)
        self._last_task_stamp = stamp
        self._coefficients_at[stamp] = len(self.coefficients)
        ns_to_stamp(stamp, spec.header.stamp)
        self.task_pub.publish(spec)
        return stamp

    def decision(self, stamp_ns: int) -> Optional[Tuple[bool, str, int]]:
        """
        Return the dynamics node's decision on the specification stamped stamp_ns.

        (accepted, message, revision) once /dynamics/task_status reports it, else None.
        """
        status = find_decision(self.task_status, stamp_ns)
        if status is None:
            return None
        revision = next((kv.value for kv in status.values if kv.key == 'revision'), -1)
        return status.level == DiagnosticStatus.OK, status.message, int(revision)

    def send_task(self, spec: TaskSpec, graph, expect_accept: bool = True,
                  timeout: float = 30.0) -> int:
        """
        Publish a specification; with expect_accept wait for it, ValueError if rejected.

        Waiting means: the decision, then the first coefficients that carry the accepted
        revision. Returns the revision (-1 without expect_accept).
        """
        self.spin_until(lambda: self.task_pub.get_subscription_count() > 0, timeout,
                        'dynamics subscribed to /task_spec', graph)
        stamp = self.publish_task(spec)
        if not expect_accept:
            return -1

        def wait(predicate, what):
            self.spin_until(predicate, timeout, what, graph)
        return self.await_decision(stamp, wait, spec)

    def await_decision(self, stamp_ns: int, wait: Callable[[Callable[[], bool], str], None],
                       spec: Optional[TaskSpec] = None, republish_s: float = 1.0) -> int:
        """
        Wait for the decision on a published specification (send_task); its revision.

        With `spec` (the published one), it is published again every republish_s of wall
        time until a decision comes (specs.Resender).
        """
        resend = None if spec is None else Resender(self.task_pub, spec, republish_s,
                                                    sent=True)

        def decided() -> bool:
            if self.decision(stamp_ns) is not None:
                return True
            if resend is not None:
                resend.poll()
            return False
        wait(decided, 'task specification decided')
        accepted, message, revision = self.decision(stamp_ns)
        if not accepted:
            raise ValueError(message)
        # Only coefficients received after the publication count: those of a killed
        # dynamics node, with their larger revisions, were all received before it.
        first = self._coefficients_at.pop(stamp_ns, 0)
        wait(lambda: any(c.task_revision >= revision for c in self.coefficients[first:]),
             f'coefficients carrying task specification {revision}')
        return revision

    # ------------------------------------------------------------------ safe hold
    @property
    def holding(self) -> bool:
        """Return True while the simulator's latest /safety/state says hold."""
        if not self.safety_states:
            return False
        values = {kv.key: kv.value for kv in self.safety_states[-1].values}
        return values.get('state') == 'hold'

    @property
    def hold_reason(self) -> str:
        return self.safety_states[-1].message if self.holding else ''

    def safety_value(self, key: str, default: str = '') -> str:
        """Return one value of the latest /safety/state (e.g. 'recovery'), or ``default``."""
        if not self.safety_states:
            return default
        return {kv.key: kv.value for kv in self.safety_states[-1].values}.get(key, default)

    def _waiter(self, wait, timeout: float, graph):
        if wait is not None:
            return wait

        def spin(predicate, what):
            self.spin_until(predicate, timeout, what, graph)
        return spin

    def recover(self, wait: Optional[Callable[[Callable[[], bool], str], None]] = None,
                timeout: float = 30.0, graph=None) -> str:
        """
        Call /safety/recover and wait until the recovery move is done; return how it ended.

        The simulator moves every joint inside its limit margin inward (still holding);
        /safety/reset may follow. Raises RuntimeError when the service refuses or the move
        is aborted or stalls (the reason is named), TimeoutError after ``timeout`` s.
        """
        wait = self._waiter(wait, timeout, graph)
        wait(self.recover_client.service_is_ready, 'recover service')
        future = self.recover_client.call_async(Trigger.Request())
        wait(future.done, 'recover answer')
        answer = future.result()
        if not answer.success:
            raise RuntimeError(f'/safety/recover refused: {answer.message}')
        wait(lambda: self.safety_value('recovery') in ('done', 'stalled', 'aborted'),
             'the recovery move')
        ended, detail = self.safety_value('recovery'), self.safety_value('recovery detail')
        if ended != 'done':
            raise RuntimeError(f'/safety/recover {ended}: {detail}')
        return detail

    def reset_hold(self, wait: Optional[Callable[[Callable[[], bool], str], None]] = None,
                   timeout: float = 30.0, graph=None) -> str:
        """
        Call /safety/reset until it succeeds (the fault must be gone); return its message.

        wait(predicate, what) spins until predicate holds (default: spin_until with
        ``timeout``); an experiment passes its Session's run_until. A refusal that asks for
        /safety/recover (a joint inside its limit margin) gets it (``recover``), then the
        reset is asked again. Raises TimeoutError with the last refusals when no reset
        succeeds within ``timeout`` s of wall time.
        """
        wait = self._waiter(wait, timeout, graph)
        wait(self.reset_client.service_is_ready, 'reset service')
        deadline = time.monotonic() + timeout
        refusals = []
        while time.monotonic() < deadline:
            future = self.reset_client.call_async(Trigger.Request())
            wait(future.done, 'reset answer')
            answer = future.result()
            if answer.success:
                wait(lambda: not self.holding, 'running again')
                return answer.message
            refusals.append(answer.message)
            if SAFETY_RECOVER_SERVICE in answer.message:
                self.recover(wait, timeout, graph)
                continue
            target = self.sim_time + 0.05     # the hold steps on: let it stop the arm
            wait(lambda: self.sim_time >= target, 'the hold stopping the arm')
        raise TimeoutError(f'/safety/reset refused for {timeout} s: {refusals[-3:]}')

    # ------------------------------------------------------------------ readings
    def tip_pose(self, js: Optional[JointState] = None):
        js = js or self.joint_states[-1]
        return self.kin.contact_pose(np.asarray(js.position, dtype=float))

    def since(self, records: list, t0: float) -> list:
        return [m for m in records if stamp_to_ns(m.header.stamp) * 1e-9 >= t0 - 1e-12]

    def destroy(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
