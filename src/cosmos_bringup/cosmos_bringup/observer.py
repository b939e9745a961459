"""
Observe the running COSMOS graph from a process of one's own.

An Observer is an rclpy node with its own executor that records what the graph publishes,
indexed by simulated time, publishes task specifications and waits (in wall time) for
conditions on simulated time. Used by the experiments and the whole-graph tests.
"""

from __future__ import annotations

import time
from typing import Callable, Dict, List, Optional

from cosmos_bringup.graph import CosmosGraph, share_dir
from cosmos_control import load_puma_model, OperationalSpaceModel
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.common import stamp_to_ns, STATUS_QOS, TASK_QOS
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
import numpy as np
import rclpy
import rclpy.executors
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

# The control topics' QoS (best effort, volatile: compatible with their writers) but a deep
# queue: a control node wants only the newest sample, an observer wants every one, and a
# depth-1 reader in a busy test process (garbage collection, other work) loses ticks.
OBSERVER_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT,
                          history=HistoryPolicy.KEEP_LAST, depth=200,
                          durability=DurabilityPolicy.VOLATILE)


def default_urdf() -> str:
    return share_dir() + '/urdf/puma560.urdf'


class Observer:
    """Records the graph's topics; spins until conditions on simulated time hold."""

    def __init__(self, name: str = 'cosmos_observer', urdf: Optional[str] = None):
        self.node = rclpy.create_node(name)
        self.executor = rclpy.executors.SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.kin = OperationalSpaceModel(load_puma_model(urdf or default_urdf()),
                                         frame='finger_contact')
        self.joint_states: List[JointState] = []
        self.coefficients: List[DynamicCoefficients] = []
        self.wrench: List[WrenchStamped] = []
        self.contact: List[WrenchStamped] = []
        self.torques: Dict[str, List[JointState]] = {'/position_servo/torque': [],
                                                     '/orientation_servo/torque': []}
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

    # ------------------------------------------------------------------ time
    @property
    def sim_time(self) -> float:
        if not self.joint_states:
            return -1.0
        return stamp_to_ns(self.joint_states[-1].header.stamp) * 1e-9

    def spin_until(self, predicate: Callable[[], bool], timeout: float, what: str,
                   graph: Optional[CosmosGraph] = None) -> None:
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

    def run_for(self, sim_seconds: float, graph: CosmosGraph, timeout: float = 120.0) -> None:
        target = self.sim_time + sim_seconds
        self.spin_until(lambda: self.sim_time >= target, timeout,
                        f'sim time {target:.3f} s', graph)

    # ------------------------------------------------------------------ tasks
    def revision(self) -> int:
        return self.coefficients[-1].task_revision if self.coefficients else -1

    def send_task(self, spec: TaskSpec, graph: CosmosGraph, expect_accept: bool = True,
                  timeout: float = 30.0) -> None:
        before = self.revision()
        self.spin_until(lambda: self.task_pub.get_subscription_count() > 0, timeout,
                        'dynamics subscribed to /task_spec', graph)
        self.task_pub.publish(spec)
        if expect_accept:
            self.spin_until(lambda: self.revision() > before, timeout,
                            'task specification accepted', graph)

    # ------------------------------------------------------------------ readings
    def tip_pose(self, js: Optional[JointState] = None):
        js = js or self.joint_states[-1]
        return self.kin.contact_pose(np.asarray(js.position, dtype=float))

    def since(self, records: list, t0: float) -> list:
        return [m for m in records if stamp_to_ns(m.header.stamp) * 1e-9 >= t0 - 1e-12]

    def destroy(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


def start_observed_graph(log_dir: str, overrides=None, order=None, wait: bool = True,
                         name: str = 'cosmos_observer', urdf: Optional[str] = None,
                         remaps=None):
    """
    Start the graph and an Observer; wait until every node publishes and coefficients flow.

    The caller stops both (observer.destroy(), graph.stop()); on failure here both are
    stopped before the exception propagates.
    remaps: CosmosGraph.remaps; a remapped publisher's topic then needs a relay before
    `wait` can see it publish (start with wait=False, add the relay, then wait).
    """
    graph = CosmosGraph(overrides=overrides or {}, order=order, log_dir=log_dir,
                        remaps=remaps or {})
    observer = None
    try:
        graph.start()
        observer = Observer(name, urdf=urdf)
        if wait:
            graph.wait_until_publishing(observer.node, timeout=90.0,
                                        executor=observer.executor)
            observer.spin_until(lambda: len(observer.coefficients) > 0, 30.0,
                                'first coefficients', graph)
    except BaseException:
        if observer is not None:
            observer.destroy()
        graph.stop()
        raise
    return graph, observer
