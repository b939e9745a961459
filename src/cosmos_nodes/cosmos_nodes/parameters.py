"""
Node parameters: declared with a description and a check, validated when set.

They are checked at start-up and on every change; a bad value is refused naming the
parameter, the value and the limit.

Each node's parameters are a table (a list of ParamSpec: name, default, description with
unit, check, read-only), the one place of each default: cosmos_nodes.parameter_tables for
the controller's nodes, puma_sim.parameters for the simulator. The checks are data
(``Range``, ``OneOf``, ``FiniteList``, ``Rule``: each states its limit), so the parameter
reference (docs/nodes/, cosmos_bringup.parameter_reference) prints them. This module holds
the machinery (declare, check on every change) and the parameters several nodes share,
written once: the rates and the real-time priority (every node), the robot, the robot
model and the tool, the input safety. config/cosmos.yaml sets only what differs.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import os
from typing import Any, Callable, Dict, Iterable, List, Optional

from cosmos_control.payload import (tool_cog_check, TOOL_COG_MAX_M, tool_mass_check,
                                    TOOL_MASS_MAX_KG)
from cosmos_description import DEFAULT_ROBOT, load_robot, Robot
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node


class ParameterError(ValueError):
    """A parameter value outside its limits; the message names parameter, value and limit."""


class Check:
    """
    A parameter's rule as data: ``check(value)`` is None or the limit broken ('must be ...').

    ``limit`` is the limit as the parameter reference prints it (docs/nodes/:
    cosmos_bringup.parameter_reference), e.g. '> 0', '[0.0, 10.0]', 'designed, fixed'.
    """

    limit = ''

    def __call__(self, value) -> Optional[str]:
        raise NotImplementedError


@dataclass(frozen=True)
class Range(Check):
    """A finite number in [lo, hi] (``open_lo``: above lo, not at it); hi may be infinite."""

    lo: float
    hi: float = math.inf
    open_lo: bool = False

    @property
    def limit(self) -> str:
        if self.hi == math.inf:
            return f'{">" if self.open_lo else ">="} {self.lo}'
        return f'{"(" if self.open_lo else "["}{self.lo}, {self.hi}]'

    def __call__(self, value) -> Optional[str]:
        ok = (isinstance(value, (int, float)) and math.isfinite(value)
              and (value > self.lo if self.open_lo else value >= self.lo) and value <= self.hi)
        if ok:
            return None
        if self.hi == math.inf:
            return f'must be a finite number {self.limit}'
        return f'must be in {self.limit}'


@dataclass(frozen=True)
class OneOf(Check):
    """One of ``choices`` (true or false for a switch)."""

    choices: tuple

    @property
    def limit(self) -> str:
        if self.choices == (True, False):
            return 'true, false'
        return ', '.join(str(c) for c in self.choices)

    def __call__(self, value) -> Optional[str]:
        return None if value in self.choices else f'must be one of {list(self.choices)}'


@dataclass(frozen=True)
class FiniteList(Check):
    """A list of ``length`` finite numbers (``positive``: each > 0)."""

    length: int
    positive: bool = False

    @property
    def limit(self) -> str:
        return f'{self.length} finite numbers{" > 0" if self.positive else ""}'

    def __call__(self, value) -> Optional[str]:
        try:
            values = [float(v) for v in value]
        except (TypeError, ValueError):
            return f'must be a list of {self.length} numbers'
        if len(values) != self.length or not all(math.isfinite(v) for v in values):
            return f'must be a list of {self.length} finite numbers'
        if self.positive and not all(v > 0.0 for v in values):
            return f'must be a list of {self.length} finite numbers > 0'
        return None


@dataclass(frozen=True)
class Rule(Check):
    """A rule of its own (``rule(value)``: None or 'must be ...'), its ``limit`` stated."""

    rule: Callable[[Any], Optional[str]]
    limit: str

    def __call__(self, value) -> Optional[str]:
        return self.rule(value)


@dataclass(frozen=True)
class ParamSpec:
    """
    A declared parameter: name, default, description and a check.

    ``check(value)`` returns None when the value is acceptable, otherwise a text stating the
    limit (e.g. 'must be > 0'), which becomes part of the error message; a ``Check`` states
    its limit for the reference too. ``shown_default``: how the reference names a default
    that is the robot's (or this machine's, a path), e.g. "the robot's home pose".
    """

    name: str
    default: Any
    description: str
    check: Optional[Callable[[Any], Optional[str]]] = None
    read_only: bool = False
    shown_default: Optional[str] = None


#: The checks by their old names (a function of the value each).
positive = Range(0, open_lo=True)
non_negative = Range(0)


def in_range(lo: float, hi: float) -> Range:
    return Range(lo, hi)


def one_of(*choices) -> OneOf:
    return OneOf(tuple(choices))


def finite_list(length: int) -> FiniteList:
    return FiniteList(length)


def positive_list(length: int) -> FiniteList:
    return FiniteList(length, positive=True)


def existing_file(value) -> Optional[str]:
    """Check that ``value`` names an existing file."""
    if isinstance(value, str) and os.path.isfile(value):
        return None
    return 'must name an existing file'


#: The checks of a file, a tool's mass (kg) and its centre of gravity (m).
EXISTING_FILE = Rule(existing_file, 'an existing file')
TOOL_MASS = Rule(tool_mass_check, f'[0, {TOOL_MASS_MAX_KG}]')
TOOL_COG = Rule(tool_cog_check, f'3 numbers, within {TOOL_COG_MAX_M} m of the tip')


def _non_empty(value) -> Optional[str]:
    return None if isinstance(value, str) and value else 'must be a non-empty string'


#: A switch: true or false.
BOOL = OneOf((True, False))


@dataclass(frozen=True)
class NodeTable:
    """
    One node's parameter table: what its executable declares, in order.

    ``own(robot)`` returns the node's own parameters for a cosmos_description Robot (the
    defaults that are the robot's facts from it); ``specs(robot)`` every parameter: the
    robot, the shared rates and input sizes (which CosmosNode declares first), then the
    node's own.
    ``robot``: the robot the reference's defaults are given for.
    """

    executable: str
    own: Callable[[Robot], List[ParamSpec]]
    robot: str = DEFAULT_ROBOT

    def specs(self, robot: Robot) -> List[ParamSpec]:
        """Return every parameter of the node for ``robot``, in declaration order."""
        return [robot_spec()] + shared_rate_specs() + input_size_specs() + list(self.own(robot))


def check_value(spec: ParamSpec, value) -> None:
    """Raise ParameterError naming the parameter, the value and the limit."""
    if spec.check is None:
        return
    problem = spec.check(value)
    if problem is not None:
        raise ParameterError(f"parameter '{spec.name}' = {value!r}: {problem}")


def declare_parameters(node: Node, specs: Iterable[ParamSpec],
                       on_change: Optional[Callable[[Dict[str, Any]], None]] = None,
                       cross_check: Optional[Callable[[Dict[str, Any]], None]] = None
                       ) -> Dict[str, Any]:
    """
    Declare, read and validate parameters; validate every later change too.

    Returns the current values. Raises ParameterError at start-up for a bad value.
    A later change that fails its check (or ``cross_check`` on the merged values) is refused
    with the reason, and the running values stay as they were. An accepted change is passed
    to ``on_change`` (a dict of the changed names).
    """
    specs = list(specs)
    by_name = {s.name: s for s in specs}
    values: Dict[str, Any] = {}
    for spec in specs:
        descriptor = ParameterDescriptor(description=spec.description, read_only=spec.read_only)
        values[spec.name] = node.declare_parameter(spec.name, spec.default, descriptor).value
    for spec in specs:
        check_value(spec, values[spec.name])
    if cross_check is not None:
        cross_check(values)

    def _on_set(params) -> SetParametersResult:
        changed = {}
        try:
            for param in params:
                spec = by_name.get(param.name)
                if spec is None:
                    continue
                check_value(spec, param.value)
                changed[param.name] = param.value
            if cross_check is not None:
                cross_check({**values, **changed})
        except ParameterError as err:
            node.get_logger().error(str(err))
            return SetParametersResult(successful=False, reason=str(err))
        values.update(changed)
        if changed and on_change is not None:
            on_change(changed)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(_on_set)
    return values


def shared_rate_specs() -> list:
    """Return the rates every node must agree on (config/cosmos.yaml, section '/**')."""
    return [
        ParamSpec('servo_rate_hz', 200.0,
                  'Control tick rate: servo rate and simulator control period (COSMOS: 200 Hz).',
                  in_range(1.0, 10000.0)),
        ParamSpec('dynamics_rate_hz', 100.0,
                  'Rate of the high-level dynamic coefficients (COSMOS: 100 Hz); '
                  'servo_rate_hz / dynamics_rate_hz must be a whole number.',
                  in_range(0.1, 10000.0)),
        ParamSpec('lockstep', True,
                  'true: the simulator advances a tick only when every contribution for it '
                  'has arrived; false: real time, wall-clock paced.',
                  one_of(True, False)),
        ParamSpec('realtime_priority', 0,
                  'SCHED_FIFO priority of every thread of the process, those of rclpy and '
                  'the middleware included (0: the normal scheduler). Needs CAP_SYS_NICE or '
                  'an RLIMIT_RTPRIO at least this high; without them the node says so and '
                  'runs on the normal scheduler.', in_range(0, 98), read_only=True),
    ]


def input_size_specs() -> list:
    """
    Return the bounds on the strings and status messages every node's inputs may carry.

    With the message types and the robot's joint count they give the largest message of
    each input (cosmos_nodes.bounds); a larger one is refused from its serialized size,
    before it is read. Read at start-up.
    """
    return [
        ParamSpec('max_string_bytes', 256, 'Longest string of an input where a name goes (a '
                  'frame_id, a joint name, a key, a node name), bytes of UTF-8; with the '
                  "message type and the robot's joint count it gives the largest message of "
                  'each input, and a larger one is refused from its serialized size before '
                  'it is read (docs/safety.md).', in_range(1, 65536), read_only=True),
        ParamSpec('max_text_bytes', 4096, 'Longest text of a status input (the message and '
                  'the values of a diagnostic_msgs/DiagnosticStatus: /safety/state, '
                  '/safety/hold_request, /dynamics/task_status), bytes of UTF-8.',
                  in_range(64, 1 << 20), read_only=True),
        ParamSpec('max_status_values', 32, 'Most key-value pairs of a status input '
                  '(DiagnosticStatus.values).', in_range(0, 4096), read_only=True),
    ]


def check_rates(values: Dict[str, Any]) -> None:
    """Check that servo_rate_hz is a whole multiple of dynamics_rate_hz."""
    ratio = values['servo_rate_hz'] / values['dynamics_rate_hz']
    if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
        raise ParameterError(
            f"parameter 'dynamics_rate_hz' = {values['dynamics_rate_hz']!r}: servo_rate_hz "
            f"({values['servo_rate_hz']}) / dynamics_rate_hz must be a whole number >= 1")


def rotor_spec() -> ParamSpec:
    """
    Return rotor_inertia: whether the robot has its motors' reflected inertias.

    One parameter for every node (config '/**'): the simulator's plant and the controller's
    model carry the robot description's rotor_inertia as joint armature both, or neither.
    """
    return ParamSpec('rotor_inertia', False,
                     "true: the robot description's reflected rotor inertias (Jm G^2) are "
                     'joint armature of the plant and of every controller model (the '
                     'simulator needs backend mujoco for them); false: the bare linkage.',
                     one_of(True, False), read_only=True)


def robot_spec() -> ParamSpec:
    """
    Return ``robot``: the robot of cosmos_description (urdf/<robot>.yaml) a node is for.

    One parameter for every node (config '/**' or ``-p robot:=panda``), read first: the
    defaults of the others that are the robot's facts (urdf_path, the home pose, the
    load cells' k_s, the torque limits) come from it (CosmosNode).
    """
    return ParamSpec('robot', DEFAULT_ROBOT, 'The robot (cosmos_description: '
                     'urdf/<robot>.yaml and the URDF it names), e.g. puma560, panda, ur5; '
                     'every node of a graph must have the same.',
                     Rule(_known_robot, 'a robot of cosmos_description'), read_only=True)


def _known_robot(value) -> Optional[str]:
    if not isinstance(value, str) or not value:
        return 'must be the name of a robot of cosmos_description'
    try:
        load_robot(value)
    except ValueError as err:
        return str(err)
    return None


def declare_robot(node: Node) -> Robot:
    """Declare and check ``robot`` (robot_spec) on ``node``; return the robot it names."""
    spec = robot_spec()
    descriptor = ParameterDescriptor(description=spec.description, read_only=True)
    value = node.declare_parameter(spec.name, spec.default, descriptor).value
    check_value(spec, value)
    return load_robot(value)


def model_specs(robot: Robot, tool_at_run_time: bool = False) -> list:
    """
    Return the parameters naming the robot model, the operational point and the tool.

    tool_mass_kg / tool_cog_m (tool_specs) are the tool mounted between the sensors and
    the tip, part of every controller model (CosmosNode.load_model): read-only, unless
    ``tool_at_run_time`` (the force_sensor node, whose weight compensation is all that uses
    them, can follow a change). Defaults: ``robot``'s (cosmos_description).
    """
    return [
        ParamSpec('urdf_path', robot.urdf_path,
                  f'Robot description (URDF file); default: the {robot.name} of '
                  'cosmos_description.', EXISTING_FILE, read_only=True,
                  shown_default="the robot's URDF"),
        ParamSpec('contact_frame', robot.contact_frame,
                  'Operational point: URDF frame at the finger-tip contact point.',
                  Rule(_non_empty, 'a frame of the URDF'), read_only=True,
                  shown_default="the robot's"),
        rotor_spec(),
    ] + tool_specs(tool_at_run_time)


def tool_specs(at_run_time: bool = False) -> list:
    """
    Return tool_mass_kg and tool_cog_m: the tool between the sensors and the tip.

    One fact for every node (config '/**', as rotor_inertia): the simulator mounts that
    tool (puma_sim's own parameters of the same names), the dynamics and servo nodes add it
    to their model at start-up (read-only: a model change at run time is not supported),
    the force_sensor node subtracts its weight (``at_run_time``: changeable).
    """
    if at_run_time:
        use = ('its weight at the current pose is subtracted from the sensor reading '
               '(can be changed at run time; tare again after a change)')
        point = ''
    else:
        use = ("part of this node's robot model, on the body that carries contact_frame: "
               'g(q), Lambda0 and the coefficient bounds include it (read-only)')
        point = ' A point mass in the model: no rotational inertia of its own.'
    return [
        ParamSpec('tool_mass_kg', 0.0, 'Mass of the tool mounted between the sensors and the '
                  f'tip, kg; {use}. 0: no tool; at most {TOOL_MASS_MAX_KG} kg (twice the '
                  'PUMA 560 rated payload).', TOOL_MASS, read_only=not at_run_time),
        ParamSpec('tool_cog_m', [0.0, 0.0, 0.0], "The tool's centre of gravity in the "
                  'contact frame (finger_contact: finger axes, origin at the tip), m; within '
                  f'{TOOL_COG_MAX_M} m of the tip.{point}', TOOL_COG,
                  read_only=not at_run_time),
    ]


def input_safety_spec() -> ParamSpec:
    """Return max_bad_samples, which every node that checks its inputs declares."""
    return ParamSpec('max_bad_samples', 5, 'Bad or missing samples of one input in a row that '
                     'mean the safe hold (docs/safety.md).', in_range(1, 1000))
