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

Mode impact_transition applies eq. 18 (pure dissipation along the force directions); when
transition_duration_s > 0 the servo changes to eq. 17 / eq. 22 itself once contact has been
sensed for that long (both servos see the same wrench stream, so they change on the same tick).
With impact_transition_control false the first sensed contact goes straight to eq. 17.

Beyond the paper (docs/beyond_paper.md; each rule a pure module of cosmos_control):
- integral action in contact (cosmos_control.integral): the motion error along Omega and the
  force error along Omega_tilde are integrated at the rates the coefficients carry
  (ki_position / ki_orientation, k_if / k_im), from integral_delay_s after contact or a new
  specification, clamped (integral_limit_*), reset outside contact;
- contact loss (cosmos_control.transition): in contact with a force target, the force below
  contact_threshold_n for contact_loss_time_s is contact lost: motion control towards the
  lost surface at contact_loss_speed_mps for contact_loss_travel_m at most, re-contact
  through eq. 18;
- gain changes ramped over gain_ramp_s (cosmos_control.GainRamp; designed force gains at
  once);
- the oscillation monitor (cosmos_control.OscillationMonitor): on a sustained oscillation of
  the force error, lower the force gains or request the hold (oscillation_action).

The desired pose moves with the specification's twist_d from the tick it took effect (the
stamp of the first coefficients that carry it): x_d(t) = pose_d + twist_d t
(cosmos_control.moving_reference), for twist_duration_s when it is given, so one
specification describes a constant-velocity motion (and where it stops). A streamed
specification (a commander's moving reference) gives the time t counts from
(reference_stamp); one that continues the task in force (the coefficients' phase_revision
unchanged: cosmos_control.continues_task) changes the reference only, the contact phase,
integrals, oscillation monitor and force-gain scale go on.

Safety (docs/safety.md): every input is checked on arrival (names, sizes, finite values
within what the arm, the sensor and the model can give: JointStateCheck,
applied_wrench_bound, CoefficientBounds; stamps neither going backwards nor ahead of this
node's clock, and floods cut to the budget: cosmos_nodes.inputs); a bad sample is dropped and
counted, and the inputs are re-armed when the safe hold starts and ends. The contribution is
saturated at the peak torques (the URDF's effort limits): no torque message of the graph asks
for more than the drive can apply (the drive drops one that does). In lockstep the servo waits for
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
from cosmos_control import (GainRamp, ImpactTransition, IntegralAction, lost_contact_reference,
                            Mode, moving_reference, OperationalSpaceModel, OscillationMonitor)
from cosmos_control.oscillation import response as oscillation_response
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
        self.transition = ImpactTransition(self.params['transition_duration_s'],
                                           self.params['contact_threshold_n'],
                                           self.params['impact_transition_control'],
                                           self.params['transition_end_speed_mps'],
                                           self.params['contact_loss_time_s'])
        motion_unit, force_unit = INTEGRAL_UNITS[block]
        self.integral = IntegralAction(self.params[f'integral_limit_{motion_unit}'],
                                       self.params[f'integral_limit_{force_unit}'],
                                       self.params['integral_delay_s'])
        self.ramp = GainRamp(self.params['gain_ramp_s'])
        self.oscillation = OscillationMonitor(self.params['oscillation_window_s'],
                                              self.params['oscillation_cycles'],
                                              self.params['oscillation_band_n'])
        self.force_scale = 1.0        # lowered by the oscillation monitor (lower_gains)
        self.lowerings = 0            # how often, since the specification began
        self.scaled = None            # (gains, scale, the scaled gains) of the last update
        self.phase = None             # the phase of the last tick
        self.p_lost = None            # m, R0: the contact point where contact was lost
        self._on_params({})

        self.joint_msg = None
        self.wrench_msg = None
        self.wrench_values = None     # wrench_msg as a (6,) array
        self.monitors = {k: self.monitor_of(k) for k in (
            '/joint_states', '/dynamics/coefficients', '/force_sensor/wrench',
            '/force_sensor/wrench_rate')}
        for topic in self.monitors:
            self.declare_input(topic)     # all computed from the joint state of the same tick
        self.injected = -1            # fault_injection_exception_tick already raised for
        self.wrench_rate = np.zeros(6)
        self.task = None              # conversions.ServoTask in force
        self.task_start_ns = 0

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
        self.transition.duration = self.params['transition_duration_s']
        self.transition.threshold = self.params['contact_threshold_n']
        self.transition.enabled = self.params['impact_transition_control']
        self.transition.end_speed = self.params['transition_end_speed_mps']
        self.transition.loss_time = self.params['contact_loss_time_s']
        if hasattr(self, 'integral'):
            motion_unit, force_unit = INTEGRAL_UNITS[self.block]
            self.integral.motion_limit = self.params[f'integral_limit_{motion_unit}']
            self.integral.force_limit = self.params[f'integral_limit_{force_unit}']
            self.integral.delay = self.params['integral_delay_s']
            self.ramp.ramp_s = self.params['gain_ramp_s']
            self.oscillation.window = self.params['oscillation_window_s']
            self.oscillation.cycles = self.params['oscillation_cycles']
            self.oscillation.band = self.params['oscillation_band_n']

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
        Eq. 17 (or 18) for ``tick`` with the coefficients ``c`` of the message coeff_msg.

        Returns the contribution, a serialized sensor_msgs/JointState (effort, N m).
        """
        js = self.joint_msg
        # Names, sizes and finiteness were checked on arrival (joint_state_problem).
        q = np.asarray(js.position, dtype=float)
        qd = np.asarray(js.velocity, dtype=float)
        dt = self.period_ns * 1e-9
        if self.task is None or coeff_msg.task_revision != self.task.revision:
            # Decoded first: a task that fails to decode changes nothing.
            task = task_from_msg(coeff_msg)
            if self.task is None or task.phase_revision != self.task.phase_revision:
                self.transition.reset(Mode.CONTACT if task.mode is Mode.CONTACT
                                      else Mode.APPROACH)
                self.integral.reset()
                self.oscillation.reset()
                self.force_scale = 1.0
                self.lowerings = 0
            # else the next segment of a streamed reference (continues_task): the phase goes on
            self.task = task
            # x_d moves on with twist_d from the tick the specification took effect, or from
            # its reference time when it is streamed
            self.task_start_ns = task.reference_ns or stamp_to_ns(coeff_msg.header.stamp)
        t = self.task
        elapsed = max(0.0, (tick * self.period_ns - self.task_start_ns) * 1e-9)
        position_d, rotation_d, twist_d = moving_reference(t.position_d, t.rotation_d,
                                                           t.twist_d, elapsed,
                                                           t.twist_duration_s)
        designed = coeff_msg.force_gains == DynamicCoefficients.FORCE_GAINS_DESIGNED
        gains_in_force = self.ramp.update(self.scaled_gains(c.gains), dt, designed)
        gains = gains_in_force.block(self.block)
        if gains.K_fdot != 0.0 and self.rate_subscription is None:
            self._subscribe_rate()      # the rate gain was changed from 0
        position, rotation = self.kinematics.contact_pose(q)
        twist = c.J0 @ qd
        F_s = self.wrench_values      # checked on arrival (on_wrench)
        mode = t.mode
        if mode is not Mode.FREE_MOTION:
            losses = self.transition.losses
            mode = self.transition.update(F_s, c.Omega_tilde, dt, twist, t.wrench_d)
            if self.transition.losses != losses:
                self.p_lost = position
            if mode is Mode.CONTACT_LOST:
                position_d, twist_d = lost_contact_reference(
                    position_d, twist_d, c.Omega_tilde, t.wrench_d, self.p_lost,
                    self.params['contact_loss_speed_mps'], self.params['contact_loss_travel_m'],
                    self.transition.elapsed)
        reference = laws.TaskReference(mode, c.Omega, c.Omega_tilde, position_d, rotation_d,
                                       twist_d, t.accel_d, t.wrench_d)
        state = laws.EndEffectorState(position, rotation, twist, F_s, self.wrench_rate)
        integral = None
        if mode is Mode.CONTACT:
            integral = self.contact_integral(reference, state, gains, dt)
            self.watch_oscillation(tick, F_s, t.wrench_d, c.Omega_tilde, dt)
        elif self.phase is Mode.CONTACT:
            self.integral.reset()       # contact lost or left: start again at re-contact
            self.oscillation.reset()
        self.phase = mode
        tau = laws.servo_contribution(self.block, c, reference, state, gains, integral)
        if self.params['add_dynamics_compensation']:
            tau = tau + laws.b_tilde_from_coefficients(c.B_tilde, c.C_tilde, qd) + c.g
        tau = self.saturate(tick, tau)
        out = self.writer.write(stamp_to_ns(js.header.stamp), effort=tau.tolist())
        if self.status.message != mode.label:
            self.status.report(Status.OK, mode.label, tick=tick, task_revision=t.revision)
        return out

    def scaled_gains(self, gains):
        """Return the update's gains with the force gains lowered by force_scale."""
        if self.force_scale == 1.0:
            return gains
        cached = self.scaled
        if cached is None or cached[0] is not gains or cached[1] != self.force_scale:
            k = self.force_scale
            # the integral rates stay: their pole does not depend on K_f (integral.py)
            lowered = dataclasses.replace(gains, K_f=gains.K_f * k, K_m=gains.K_m * k)
            self.scaled = (gains, k, lowered)
        return self.scaled[2]

    def contact_integral(self, reference, state, gains, dt: float):
        """Integrate this tick's motion and force errors of the block (in CONTACT)."""
        rows = laws.BLOCK_ROWS[self.block]
        Omega = reference.Omega[rows, rows]
        Omega_tilde = reference.Omega_tilde[rows, rows]
        motion_error = Omega @ laws.pose_error(reference, state, self.block)
        force_error = Omega_tilde @ (reference.F_d[rows] - state.F_s[rows])
        return self.integral.update(motion_error, force_error, gains, dt)

    def watch_oscillation(self, tick: int, F_s, F_d, Omega_tilde, dt: float) -> None:
        """Run the oscillation monitor; on an oscillation, act (oscillation_action)."""
        action = self.params['oscillation_action']
        if action == 'off' or not self.oscillation.update(F_s, F_d, Omega_tilde, dt):
            return
        swings = self.oscillation.count
        self.oscillation.reset()
        what = (f'force error oscillates ({swings} sign changes beyond '
                f'{self.oscillation.band:g} N in {self.oscillation.window:g} s)')
        if oscillation_response(action, self.lowerings) == 'hold':
            self.holds.request(what)
            return
        self.lowerings += 1
        self.force_scale *= self.params['oscillation_gain_factor']
        self.integral.reset()
        self.status.report(Status.WARN, f'{what}: force gains x{self.force_scale:g}',
                           tick=tick, force_gain_scale=self.force_scale)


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
