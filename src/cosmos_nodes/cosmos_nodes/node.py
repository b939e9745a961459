"""
CosmosNode: the plumbing every COSMOS node shares, so that a node only defines its role.

Parameters (the shared rates and the real-time priority, the node's own specs, checked at
start-up and on every change), the status on /diagnostics, the readiness line, hold
requests, callbacks that log an exception and request the hold instead of raising, the
count of bad samples per input, the robot model from cosmos_description, and the
benchmark's tick recorder.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Iterable, Optional, Sequence

from cosmos_control import load_model, SampleMonitor
from cosmos_description import load_robot
from cosmos_nodes.diagnostics import guarded, HoldRequester, ReadyLine, Status
from cosmos_nodes.lockstep import period_ns
from cosmos_nodes.parameters import declare_parameters, ParamSpec, shared_rate_specs
from cosmos_nodes.timing import TickRecorder
from rclpy.node import Node


class CosmosNode(Node):
    """
    A COSMOS node (module docstring). Subclasses declare their parameters through it.

    Attributes: ``robot`` (cosmos_description), ``params`` (name -> value, kept current),
    ``status``, ``ready``
    (``ready(text)`` once), ``holds`` (HoldRequester), ``timing`` (None unless the
    benchmark asks), ``period_ns`` (the control period), and after ``load_model`` the robot
    ``model`` and its ``joint_names``.
    """

    def __init__(self, name: str, specs: Iterable[ParamSpec],
                 on_change: Optional[Callable[[Dict[str, Any]], None]] = None,
                 cross_check: Optional[Callable[[Dict[str, Any]], None]] = None,
                 **node_options) -> None:
        super().__init__(name, **node_options)
        self.robot = load_robot()
        self.status = Status(self, self.robot.name)
        self.ready = ReadyLine(self)
        self.holds = HoldRequester(self, self.status)
        self.timing = TickRecorder.from_environment(name)   # benchmark only
        self._on_change = on_change
        self.params = declare_parameters(self, list(shared_rate_specs()) + list(specs),
                                         on_change=self._changed, cross_check=cross_check)
        self.period_ns = period_ns(self.params)

    def _changed(self, changed: Dict[str, Any]) -> None:
        self.period_ns = period_ns(self.params)
        if self._on_change is not None:
            self._on_change(changed)

    def load_model(self, urdf_path: Optional[str] = None):
        """
        Return the controller's model of the robot: its URDF, the load cells locked.

        Sets ``joint_names``: the joints every JointState of the graph names, in order.
        """
        self.model = load_model(urdf_path or self.robot.urdf_path,
                                locked_joints=self.robot.load_cell_joints)
        self.joint_names: Sequence[str] = tuple(self.model.names[1:])
        return self.model

    def guard(self, callback: Callable) -> Callable:
        """Return ``callback`` wrapped: an exception is logged, reported and held on."""
        return guarded(self, self.status, callback)

    def monitor_of(self, label: str) -> SampleMonitor:
        """Return a counter of bad samples of one input (max_bad_samples in a row: hold)."""
        return SampleMonitor(label, self.params['max_bad_samples'])

    def drop(self, monitor: SampleMonitor, problem: str, label: str = '') -> None:
        """Drop a bad sample: log it, count it, report it; too many in a row: hold."""
        self.holds.drop(monitor, problem, label)

    def on_callback_error(self, err: Exception) -> None:
        """Request the hold after an exception in a callback (``guard``)."""
        self.holds.request(f'exception in a callback: {err!r}')
