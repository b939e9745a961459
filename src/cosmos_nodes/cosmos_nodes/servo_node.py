"""
position_servo and orientation_servo: the COSMOS low-level processors (section 5, Fig. 3).

Each computes its part of the unified command of eq. 17 at servo_rate_hz (COSMOS: 200 Hz):

    Gamma = J0^T [Lambda0 (Omega F_m* + Omega_tilde F_s*) + Omega_tilde F_a*] + b_tilde + g

The translation rows (position servo: motion along Omega's position block, force along
Omega_tilde's) and the rotation rows (orientation servo: rotations and moments) superpose
because Omega and Omega_tilde are block diagonal; the simulator sums the two contributions.
The position servo also adds b_tilde + g: b_tilde is evaluated here, at servo rate, from the
latest B_tilde, C_tilde and the CURRENT qd (eq. 11), g from the latest coefficients. The
contact-frame pose is computed at servo rate from the current q (cheap forward kinematics);
the twist is J0 qd with the latest J0 and the current qd.

The gains come with the coefficients: the dynamics node's choice for this update (the
task's own, or its parameters with K_f and K_vf designed from eq. 19-21 at this
configuration; cosmos_control.resolve_gains), as 3 x 3 matrices in R0 for the force gains.

The tick itself is pure, cosmos_control.ServoTick (servo_tick.py, its tests
test_servo_tick.py): the desired pose moving with twist_d from the tick the specification
took effect (x_d(t) = pose_d + twist_d t, for twist_duration_s; a streamed one from its
reference_stamp), the gain ramp (gain_ramp_s), the phase: eq. 18 (pure dissipation along
the force directions) from the first sensed contact for transition_duration_s, then eq. 17 /
eq. 22 (both servos see the same wrench stream, so they change on the same tick; with
impact_transition_control false the first contact goes straight to eq. 17), and beyond the
paper (docs/beyond_paper.md) contact loss (contact_loss_*), integral action in contact
(integral_*; the rates come with the coefficients) and the oscillation monitor
(oscillation_*: lower the force gains, or request the hold). A specification that continues
the task in force (the coefficients' phase_revision unchanged) changes the reference only.
This node decodes and checks the inputs, calls ServoTick.step once a tick, and publishes.

Safety (docs/safety.md): every input is checked on arrival (its serialized size before it
is read, cosmos_nodes.bounds; names, sizes, finite values within what the arm, the sensor
and the model can give: JointStateCheck, applied_wrench_bound, CoefficientBounds; stamps
neither going backwards nor ahead of this node's clock, and floods cut to the budget:
cosmos_nodes.inputs); a bad sample is dropped and counted, and the inputs are re-armed when
the safe hold starts and ends. The contribution is saturated at the peak torques (the
URDF's effort limits): no torque message of the graph asks for more than the drive can
apply (the drive drops one that does). In lockstep the servo waits for
the exact inputs of a tick: the wrench of that tick, and the coefficients of the last update
tick before it (lockstep.coefficients_due: the dynamics node is off the tick's critical
path, as COSMOS's high-level processor was; lockstep.choose_inputs); when the simulator has
re-sent the tick missing_input_resends times and an input is still missing, the tick is
answered with the latest one (coefficients: the newest before the due ones) and the sample
counts as missing: with the wrench as long as it is at most max_input_age_ticks old, with the
coefficients for coefficient_timeout_s (the high-level processor may be lost).
max_bad_samples bad or missing samples in a row, an input older than its limit, or an
exception in a callback make the servo request the safe hold on /safety/hold_request (the
simulator latches it; only /safety/reset leaves it).

Subscribes: /joint_states, /dynamics/coefficients, /force_sensor/wrench,
            /force_sensor/wrench_rate (only while the rate gain k_fdot / k_mdot is not 0).
Publishes:  /<node>/torque (sensor_msgs/JointState, effort = joint torque contribution, N m,
            stamped with the tick it answers), /diagnostics.
"""

from __future__ import annotations

import dataclasses
from typing import Optional

from cosmos_control import applied_wrench_bound, control_laws as laws
from cosmos_control import OperationalSpaceModel, ServoSettings, ServoTick
from cosmos_interfaces.msg import DynamicCoefficients
from cosmos_nodes.conversions import coefficients_from_msg, task_from_msg
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import choose_inputs, decimation, stamp_to_ns, tick_of
# beyond_paper_specs, CONTACT_THRESHOLD_N, input_safety_specs: re-exported for their users
from cosmos_nodes.parameter_tables import (  # noqa: F401
    beyond_paper_specs, CONTACT_THRESHOLD_N, input_safety_specs, INTEGRAL_UNITS, own_specs)
from cosmos_nodes.parameters import check_rates
from cosmos_nodes.runtime import run_node
from cosmos_nodes.tick_servo import TickServo
from cosmos_nodes.timing import TickRecorder
from cosmos_nodes.topics import CONTROL_QOS
from cosmos_nodes.wire import read_wrench
from geometry_msgs.msg import WrenchStamped
import numpy as np
from sensor_msgs.msg import JointState

#: block -> node name. The gains come with the coefficients (the dynamics node's parameters,
#: the task's own, or designed from eq. 19-21: cosmos_control.resolve_gains).
BLOCKS = {'translation': 'position_servo', 'rotation': 'orientation_servo'}
#: The inputs and their types (their size limits: cosmos_nodes.bounds).
INPUTS = {'/joint_states': JointState, '/dynamics/coefficients': DynamicCoefficients,
          '/force_sensor/wrench': WrenchStamped, '/force_sensor/wrench_rate': WrenchStamped}


def servo_settings(values, block: str) -> ServoSettings:
    """Return the ServoSettings of the parameters ``values`` (the integral clamps by unit)."""
    motion_unit, force_unit = INTEGRAL_UNITS[block]
    return ServoSettings(**{f.name: values[f.name] for f in dataclasses.fields(ServoSettings)
                            if f.name in values},
                         integral_limit_motion=values[f'integral_limit_{motion_unit}'],
                         integral_limit_force=values[f'integral_limit_{force_unit}'])


class ServoNode(TickServo):
    """One low-level processor: the translation or the rotation rows of eq. 17."""

    def __init__(self, block: str):
        name = BLOCKS[block]
        self.block = block
        super().__init__(name, own_specs(name), on_change=self._on_params,
                         cross_check=check_rates)
        model = self.load_model(self.params['urdf_path'])
        self.start_servo(model, f'/{name}/torque')
        self.kinematics = OperationalSpaceModel(model, frame=self.params['contact_frame'])
        self.n = model.nv
        self.coefficient_bounds = self.kinematics.coefficient_bounds()
        self.wrench_bound = self.applied_wrench_bounds()
        # the tick's state and rule (phase, reference, ramp, integrals, oscillation, law)
        self.core = ServoTick(block, self.kinematics, servo_settings(self.params, block))
        self._on_params({})

        self.joint_msg = None
        self.wrench_msg = None
        self.wrench_values = None     # wrench_msg as a (6,) array
        self.monitors = {k: self.monitor_of(k) for k in INPUTS}
        for topic, msg_type in INPUTS.items():
            self.declare_input(topic, msg_type)   # all from the joint state of the same tick
        self.injected = -1            # fault_injection_exception_tick already raised for
        self.wrench_rate = np.zeros(6)

        self.create_subscription(JointState, '/joint_states', self.guard(self.on_joint_state),
                                 CONTROL_QOS, raw=True)
        # Raw: read the arrays from the bytes (SerializedCoefficients) instead of letting
        # rclpy build every array of the message each time (docs/performance.md).
        self.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                 self.guard(self.on_coefficients), CONTROL_QOS, raw=True)
        self.create_subscription(WrenchStamped, '/force_sensor/wrench',
                                 self.guard(self.on_wrench), CONTROL_QOS, raw=True)
        # The force rate only while this servo's rate gain (k_fdot / k_mdot, in the
        # coefficients) is not 0: a message less per tick, and the sensor publishes the
        # rate only while someone subscribes.
        self.rate_subscription = None
        self.watch_safety()
        self.status.report(Status.OK, 'waiting for coefficients')

    def applied_wrench_bounds(self) -> np.ndarray:
        """Return the (6,) bound of |F_s| over the robot's sensors (applied_wrench_bound)."""
        frames = self.robot.sensor_frames
        names = [self.kinematics.frame, *frames.values()]
        poses = self.kinematics.frame_poses(self.robot.home_q, names)
        contact = poses[0][0]
        bound = np.zeros(2)
        for (position, _), source in zip(poses[1:], frames):
            lever = float(np.linalg.norm(position - contact))   # rigid: the same at any q
            bound = np.maximum(bound, applied_wrench_bound(*self.robot.sensor_range[source],
                                                           lever))
        return np.repeat(bound, 3)

    def _subscribe_rate(self) -> None:
        self.rate_subscription = self.create_subscription(
            WrenchStamped, '/force_sensor/wrench_rate', self.guard(self.on_wrench_rate),
            CONTROL_QOS, raw=True)

    def _on_params(self, changed) -> None:
        self.decimation = decimation(self.params)
        self.core.configure(servo_settings(self.params, self.block))

    # ------------------------------------------------------------------ inputs
    def on_shutdown(self) -> None:
        self.holds.request('shutting down')

    def before_tick(self, tick: int) -> None:
        """Fault-injection tests: raise once at fault_injection_exception_tick."""
        inject = self.params['fault_injection_exception_tick']
        if 0 <= inject <= tick and inject != self.injected:
            self.injected = inject      # once per value set
            raise RuntimeError(f'fault injection: exception at tick {tick}')

    def on_coefficients(self, msg) -> None:
        """Take coefficients: serialized bytes (the subscription) or a DynamicCoefficients."""
        msg = self.take_coefficients(msg, self.decode_coefficients)
        if msg is not None:
            self.try_answer()

    def decode_coefficients(self, msg):
        """Return (msg, its checked arrays); ValueError names the field (coefficients_from_msg)."""
        coeffs = coefficients_from_msg(msg, self.n, self.coefficient_bounds)
        laws.check_block_diagonal(coeffs.Omega, coeffs.Omega_tilde)
        return msg, coeffs

    def on_wrench(self, msg) -> None:
        """Take F_s: serialized bytes (the subscription) or a WrenchStamped."""
        topic = '/force_sensor/wrench'
        if self.flooded(topic):
            return
        problem = self.oversize(topic, msg)
        if problem is not None:
            return self.bad_sample(topic, problem)
        try:
            msg = read_wrench(msg)
        except ValueError as err:
            return self.bad_sample(topic, str(err))
        values = np.array(msg.values)
        problem = (self.wrench_problem('wrench', values)
                   or self.take_stamp(topic, msg.header.stamp))
        if problem is not None:
            return self.bad_sample(topic, problem)
        self.wrench_msg, self.wrench_values = msg, values
        self.try_answer()

    def on_wrench_rate(self, msg) -> None:
        """Take the force rate: serialized bytes (the subscription) or a WrenchStamped."""
        topic = '/force_sensor/wrench_rate'
        if self.flooded(topic):
            return
        problem = self.oversize(topic, msg)
        if problem is not None:
            return self.bad_sample(topic, problem)
        try:
            msg = read_wrench(msg)
        except ValueError as err:
            return self.bad_sample(topic, str(err))
        values = np.array(msg.values)
        if not np.isfinite(values).all():
            return self.bad_sample(topic, f'wrench rate = {values.tolist()}: not finite')
        problem = self.take_stamp(topic, msg.header.stamp)
        if problem is not None:
            return self.bad_sample(topic, problem)
        self.monitors[topic].good()
        self.wrench_rate = values

    def wrench_problem(self, field: str, values: np.ndarray) -> Optional[str]:
        """Return why a wrench (6,) is not the sensor's: not finite, or beyond its bound."""
        if not np.isfinite(values).all():
            return f'{field} = {values.tolist()}: not finite'
        beyond = np.abs(values) > self.wrench_bound
        if beyond.any():
            i = int(np.argmax(beyond))
            return (f'{field}[{i}] = {values[i]:.6g} {"N" if i < 3 else "N m"}: beyond what the '
                    f'force sensor can give, {self.wrench_bound[i]:.4g} (sensor range)')
        return None

    # ------------------------------------------------------------------ servo
    def try_answer(self, trigger: bool = False) -> None:
        """
        Answer the pending joint state when its inputs are there (lockstep.choose_inputs).

        trigger: the call comes from a joint state; one that repeats the tick already
        answered is a re-send by the simulator, answered with the same torque.
        """
        if self.joint_msg is None or not self.coeff_history or self.wrench_msg is None:
            return
        tick = tick_of(self.joint_msg.header.stamp, self.period_ns)
        if self.answered(tick, trigger):
            return
        wrench_tick = tick_of(self.wrench_msg.header.stamp, self.period_ns)
        resends = self.ticks.resends if self.ticks.seen == tick else 0
        coeff_tick = choose_inputs(tick, wrench_tick, self.coeff_history, self.decimation,
                                   self.params['lockstep'], resends,
                                   self.params['missing_input_resends'])
        if coeff_tick is None:
            return
        if not self.inputs_usable(tick, wrench_tick, coeff_tick):
            return
        self.answer(tick, self.compute(tick, *self.coeff_history[coeff_tick]))
        if self.timing is not None:
            self.timing.mark(TickRecorder.ANSWER, tick, wrench_tick)

    def inputs_usable(self, tick: int, wrench_tick: int, coeff_tick: int) -> bool:
        """Count missing inputs of this tick; False (and the hold requested) when too old."""
        # A missing wrench counts (max_bad_samples in a row mean hold); old coefficients
        # are used for coefficient_timeout_s (the high-level processor runs at a lower rate).
        topic = '/force_sensor/wrench'
        if wrench_tick >= tick:
            self.monitors[topic].good()
        elif self.monitors[topic].bad(f'tick {tick} answered with the sample of tick '
                                      f'{wrench_tick}'):
            self.holds.request(self.monitors[topic].describe())
        age_ticks = tick - wrench_tick
        if age_ticks > self.params['max_input_age_ticks']:
            self.holds.request(f'/force_sensor/wrench: newest sample is {age_ticks} ticks old '
                               f'(limit {self.params["max_input_age_ticks"]})')
            return False
        return self.coefficients_fresh(tick, coeff_tick)

    def compute(self, tick: int, coeff_msg, c) -> bytes:
        """
        Eq. 17 (or 18, 14) for ``tick`` with the coefficients ``c`` of the message coeff_msg.

        Returns the contribution, a serialized sensor_msgs/JointState (effort, N m).
        """
        js, core = self.joint_msg, self.core
        if core.needs_task(coeff_msg.task_revision):
            # Decoded first: a task that fails to decode changes nothing.
            core.take_task(task_from_msg(coeff_msg), stamp_to_ns(coeff_msg.header.stamp))
        # Names, sizes and finiteness of q, qd were checked on arrival (joint_state_problem),
        # the wrench in on_wrench, the coefficients in decode_coefficients.
        out = core.step(tick * self.period_ns, self.period_ns * 1e-9,
                        np.asarray(js.position, dtype=float),
                        np.asarray(js.velocity, dtype=float), c, self.wrench_values,
                        self.wrench_rate,
                        coeff_msg.force_gains == DynamicCoefficients.FORCE_GAINS_DESIGNED)
        if out.gains.K_fdot != 0.0 and self.rate_subscription is None:
            self._subscribe_rate()      # the rate gain was changed from 0
        if out.hold is not None:
            self.holds.request(out.hold)
        if out.warning is not None:
            self.status.report(Status.WARN, out.warning, tick=tick,
                               force_gain_scale=core.force_scale)
        tau = self.saturate(tick, out.torque)
        msg = self.writer.write(stamp_to_ns(js.header.stamp), effort=tau.tolist())
        if self.status.message != out.phase.label:
            self.status.report(Status.OK, out.phase.label, tick=tick,
                               task_revision=core.task.revision)
        return msg


def position_servo() -> ServoNode:
    """Return the position servo (the translation rows of eq. 17)."""
    return ServoNode('translation')


def orientation_servo() -> ServoNode:
    """Return the orientation servo (the rotation rows of eq. 17)."""
    return ServoNode('rotation')


def main_position(args=None):
    run_node(position_servo, args)


def main_orientation(args=None):
    run_node(orientation_servo, args)
