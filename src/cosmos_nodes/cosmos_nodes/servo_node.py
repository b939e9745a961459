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

The desired pose moves with the specification's twist_d from the tick it took effect (the
stamp of the first coefficients that carry it): x_d(t) = pose_d + twist_d t
(cosmos_control.moving_reference), for twist_duration_s when it is given, so one
specification describes a constant-velocity motion (and where it stops).

Safety (README 'Safety'): every input is checked on arrival (names, sizes, finite values,
stamps going backwards); a bad sample is dropped and counted. In lockstep the servo waits for
the exact inputs of a tick: the wrench of that tick, and the coefficients of the last update
tick before it (common.coefficients_due: the dynamics node is off the tick's critical
path, as COSMOS's high-level processor was); when the simulator has re-sent the tick
missing_input_resends times and an input is still missing, the tick is answered with the
latest one (coefficients: the newest before the due ones) and the sample counts as
missing: with the wrench as long as it is at most max_input_age_ticks old, with the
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

import collections

from cosmos_control import control_laws as laws
from cosmos_control import (ImpactTransition, load_model, moving_reference,
                            OperationalSpaceModel, SampleMonitor)
from cosmos_interfaces.msg import DynamicCoefficients
from cosmos_nodes.common import (check_rates, COEFFICIENT_HISTORY, coefficients_due, CONTROL_QOS,
                                 decimation, declare_parameters, guarded, HoldRequester, in_range,
                                 JOINT_NAMES, joint_state_problem, model_specs, non_negative,
                                 one_of, ParamSpec, period_ns, positive, ReadyLine, run_node,
                                 shared_rate_specs, stamp_to_ns, Status, tick_of)
from cosmos_nodes.conversions import (coefficients_from_msg, decode_task,
                                      SerializedCoefficients, wrench_to_array)
from cosmos_nodes.timing import TickRecorder
from geometry_msgs.msg import WrenchStamped
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

#: block -> node name. The gains come with the coefficients (the dynamics node's parameters,
#: the task's own, or designed from eq. 19-21: cosmos_control.resolve_gains).
BLOCKS = {'translation': 'position_servo', 'rotation': 'orientation_servo'}
LOCKED_JOINTS = ('finger_load_cell_x', 'finger_load_cell_y', 'finger_load_cell_z')


def input_safety_specs() -> list:
    """Parameters of the input checks (module docstring)."""
    return [
        ParamSpec('max_bad_samples', 5, 'Bad or missing samples of one input in a row that '
                  'mean hold.', in_range(1, 1000)),
        ParamSpec('max_input_age_ticks', 4, 'Oldest wrench a tick may be answered with, '
                  'control ticks.', in_range(0, 1000)),
        ParamSpec('coefficient_timeout_s', 0.1, 'How long the last dynamic coefficients may '
                  'be used after the high-level processor stops, s (sim time).', positive),
        ParamSpec('missing_input_resends', 5, 'Lockstep: re-sends of a tick (resend_period_s '
                  'apart, wall time) after which a missing input is taken as lost.',
                  in_range(1, 1000)),
        ParamSpec('fault_injection_exception_tick', -1, 'Fault-injection tests only: raise '
                  'one exception in the joint-state callback at the first tick at or after '
                  'this one (-1: never).',
                  in_range(-1, 2**62)),
    ]


class ServoNode(Node):
    """One low-level processor: the translation or the rotation rows of eq. 17."""

    def __init__(self, block: str):
        name = BLOCKS[block]
        super().__init__(name)
        self.block = block
        self.status = Status(self)
        self.ready = ReadyLine(self)
        specs = shared_rate_specs() + model_specs() + [
            ParamSpec('transition_duration_s', 0.05,
                      'Impact transition (eq. 18) lasts this long after contact is sensed, '
                      'then eq. 17 takes over; 0 keeps eq. 18 until the task changes.',
                      non_negative),
            ParamSpec('contact_threshold_n', 1.0,
                      'Sensed force along the force directions that counts as contact, N.',
                      positive),
            ParamSpec('impact_transition_control', True,
                      'true: eq. 18 between first contact and eq. 17 (paper, section 4); '
                      'false: eq. 17 from the first sensed contact (no transition control).',
                      one_of(True, False)),
            ParamSpec('transition_end_speed_mps', 0.0,
                      'When > 0, the transition lasts transition_duration_s and then until the '
                      'speed along the force directions is below this, m/s (at most 10 times '
                      'the duration); 0: exactly transition_duration_s.', non_negative),
            ParamSpec('add_dynamics_compensation', block == 'translation',
                      'Add b_tilde + g (eq. 11, 14) to this contribution (exactly one servo).',
                      None, True),
        ] + input_safety_specs()
        self.params = declare_parameters(self, specs, on_change=self._on_params,
                                         cross_check=check_rates)
        model = load_model(self.params['urdf_path'], locked_joints=LOCKED_JOINTS)
        self.kinematics = OperationalSpaceModel(model, frame=self.params['contact_frame'])
        self.n = model.nv
        self._on_params({})
        self.transition = ImpactTransition(self.params['transition_duration_s'],
                                           self.params['contact_threshold_n'],
                                           self.params['impact_transition_control'],
                                           self.params['transition_end_speed_mps'])

        self.joint_msg = None
        self.coeff_msg = None         # the latest coefficients
        # The last few coefficients by tick: a servo answers tick k with those of
        # coefficients_due(k), while those of tick k itself may already be here.
        self.coeff_history = collections.OrderedDict()
        self.wrench_msg = None
        self.wrench_values = None     # wrench_msg as a (6,) array
        self.holds = HoldRequester(self, self.status)
        self.monitors = {k: SampleMonitor(k, self.params['max_bad_samples']) for k in (
            '/joint_states', '/dynamics/coefficients', '/force_sensor/wrench',
            '/force_sensor/wrench_rate')}
        self.resends = (None, 0)      # (tick, re-sends of it seen)
        self.injected = -1            # fault_injection_exception_tick already raised for
        self.wrench_rate = np.zeros(6)
        self.last_answered = None     # (tick, torque msg)
        self.timing = TickRecorder.from_environment(name)   # benchmark only
        # The torque message is refilled every tick (publish() serializes at once; building
        # a nested message costs three times more); last_answered refers to it.
        self.out_msg = JointState()
        self.out_msg.header.frame_id = name
        self.out_msg.name = list(JOINT_NAMES)
        self.task_revision = None
        self.task_start_ns = 0

        self.pub = self.create_publisher(JointState, f'/{name}/torque', CONTROL_QOS)
        g = lambda cb: guarded(self, self.status, cb)  # noqa: E731
        self.create_subscription(JointState, '/joint_states', g(self.on_joint_state),
                                 CONTROL_QOS)
        # Raw: read the arrays from the bytes (SerializedCoefficients) instead of letting
        # rclpy build the whole message with its nested TaskSpec every time.
        self.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                 g(self.on_coefficients), CONTROL_QOS, raw=True)
        self.create_subscription(WrenchStamped, '/force_sensor/wrench', g(self.on_wrench),
                                 CONTROL_QOS)
        # The force rate only while this servo's rate gain (k_fdot / k_mdot, in the
        # coefficients) is not 0: a message less per tick, and the sensor publishes the
        # rate only while someone subscribes.
        self.rate_subscription = None
        self.status.report(Status.OK, 'waiting for coefficients')

    def _subscribe_rate(self) -> None:
        self.rate_subscription = self.create_subscription(
            WrenchStamped, '/force_sensor/wrench_rate',
            guarded(self, self.status, self.on_wrench_rate), CONTROL_QOS)

    def _on_params(self, changed) -> None:
        self.decimation = decimation(self.params)
        self.period_ns = period_ns(self.params)
        if hasattr(self, 'transition'):
            self.transition.duration = self.params['transition_duration_s']
            self.transition.threshold = self.params['contact_threshold_n']
            self.transition.enabled = self.params['impact_transition_control']
            self.transition.end_speed = self.params['transition_end_speed_mps']

    # ------------------------------------------------------------------ inputs
    def bad_sample(self, topic: str, problem: str) -> None:
        """Drop a bad sample and count it; several in a row: request the hold."""
        self.holds.drop(self.monitors[topic], problem, topic)

    def on_callback_error(self, err: Exception) -> None:
        """Request the hold after an exception in a callback (guarded): the graph holds."""
        self.holds.request(f'exception in a callback: {err!r}')

    def on_shutdown(self) -> None:
        self.holds.request('shutting down')

    def on_joint_state(self, msg: JointState) -> None:
        problem = joint_state_problem(msg, self.joint_msg)
        if problem is not None:
            return self.bad_sample('/joint_states', problem)
        self.monitors['/joint_states'].good()
        tick = tick_of(msg.header.stamp, self.period_ns)
        inject = self.params['fault_injection_exception_tick']
        if 0 <= inject <= tick and inject != self.injected:
            self.injected = inject      # once per value set
            raise RuntimeError(f'fault injection: exception at tick {tick}')
        self.resends = (tick, self.resends[1] + 1 if self.resends[0] == tick else 0)
        self.joint_msg = msg
        self.try_answer(resend=True)

    def on_coefficients(self, msg) -> None:
        """Take coefficients: serialized bytes (the subscription) or a DynamicCoefficients."""
        if isinstance(msg, (bytes, bytearray, memoryview)):
            msg = SerializedCoefficients(msg)
        try:
            coeffs = coefficients_from_msg(msg, self.n)
        except ValueError as err:
            return self.bad_sample('/dynamics/coefficients', str(err))
        if self.coeff_msg is not None and stamp_to_ns(msg.header.stamp) < stamp_to_ns(
                self.coeff_msg.header.stamp) and msg.task_revision <= self.coeff_msg.task_revision:
            return self.bad_sample('/dynamics/coefficients', 'stamp goes backwards')
        self.monitors['/dynamics/coefficients'].good()
        self.coeff_msg = msg
        tick = tick_of(msg.header.stamp, self.period_ns)
        history = self.coeff_history
        for old in [k for k in history if k >= tick]:
            del history[old]          # superseded (a repeat, or a restarted dynamics node)
        history[tick] = (msg, coeffs)
        while len(history) > COEFFICIENT_HISTORY:
            history.popitem(last=False)
        self.try_answer()

    def on_wrench(self, msg: WrenchStamped) -> None:
        values = wrench_to_array(msg.wrench)
        if not np.isfinite(values).all():
            return self.bad_sample('/force_sensor/wrench', f'wrench = {values.tolist()}: not '
                                   'finite')
        if self.wrench_msg is not None and stamp_to_ns(msg.header.stamp) < stamp_to_ns(
                self.wrench_msg.header.stamp):
            return self.bad_sample('/force_sensor/wrench', 'stamp goes backwards')
        self.wrench_msg, self.wrench_values = msg, values
        self.try_answer()

    def on_wrench_rate(self, msg: WrenchStamped) -> None:
        values = wrench_to_array(msg.wrench)
        if not np.isfinite(values).all():
            return self.bad_sample('/force_sensor/wrench_rate', f'wrench rate = '
                                   f'{values.tolist()}: not finite')
        self.monitors['/force_sensor/wrench_rate'].good()
        self.wrench_rate = values

    # ------------------------------------------------------------------ servo
    def try_answer(self, resend: bool = False) -> None:
        """
        Answer the pending joint state when its inputs are there (lockstep: exact ticks).

        resend: the call comes from a joint state; one that repeats the tick already answered
        is a re-send by the simulator, answered with the same torque.

        Real time: the wrench of the same tick is awaited while it is on its way (the
        latest one is of the tick before), so the torque uses the newest reading; an older
        wrench means the sensor is late or gone, and the tick is answered with it at once.
        """
        if self.joint_msg is None or self.coeff_msg is None or self.wrench_msg is None:
            return
        tick = tick_of(self.joint_msg.header.stamp, self.period_ns)
        if self.last_answered is not None and self.last_answered[0] == tick:
            if resend and self.params['lockstep']:
                self.pub.publish(self.last_answered[1])  # a re-sent tick: same answer
            return
        wrench_tick = tick_of(self.wrench_msg.header.stamp, self.period_ns)
        coeff_due = coefficients_due(tick, self.decimation)
        if self.params['lockstep']:
            coeff_tick = self.pick_coefficients(coeff_due)
            if coeff_tick != coeff_due or wrench_tick != tick:
                # Wait for the exact inputs, unless the simulator has re-sent the tick often
                # enough that they count as lost (module docstring).
                if (self.resends[0] != tick or wrench_tick > tick
                        or self.resends[1] < self.params['missing_input_resends']):
                    return
        elif wrench_tick == tick - 1:
            return
        else:
            coeff_tick = next(reversed(self.coeff_history))     # real time: the latest
        if not self.inputs_usable(tick, wrench_tick, coeff_tick, coeff_due):
            return
        out = self.compute(tick, *self.coeff_history[coeff_tick])
        self.last_answered = (tick, out)
        self.pub.publish(out)
        if not self.ready.done:
            self.ready(f'first torque published (tick {tick})')
        if self.timing is not None:
            self.timing.mark(TickRecorder.ANSWER, tick, wrench_tick)

    def pick_coefficients(self, due: int) -> int:
        """Return the tick of the coefficients to use: ``due``, else the newest before it."""
        if due in self.coeff_history:
            return due
        older = [k for k in self.coeff_history if k < due]
        return older[-1] if older else next(reversed(self.coeff_history))

    def inputs_usable(self, tick: int, wrench_tick: int, coeff_tick: int, coeff_due: int
                      ) -> bool:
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
        age_s = (tick - coeff_tick) * self.period_ns * 1e-9
        if age_s > self.params['coefficient_timeout_s'] + 1e-12:
            self.holds.request(f'/dynamics/coefficients: newest are {age_s:.3f} s old (limit '
                               f'{self.params["coefficient_timeout_s"]} s)')
            return False
        return True

    def compute(self, tick: int, coeff_msg, c) -> JointState:
        """Eq. 17 (or 18) for ``tick`` with the coefficients ``c`` of the message coeff_msg."""
        js = self.joint_msg
        # Names, sizes and finiteness were checked on arrival (joint_state_problem).
        q = np.asarray(js.position, dtype=float)
        qd = np.asarray(js.velocity, dtype=float)
        if coeff_msg.task_revision != self.task_revision:
            # .task deserializes the TaskSpec (SerializedCoefficients): on a new revision only.
            # Decoded first: a task that fails to decode changes nothing.
            self.task = decode_task(coeff_msg.task)
            self.task_revision = coeff_msg.task_revision
            self.transition.reset()
            # the tick the specification took effect: x_d moves on with twist_d from there
            self.task_start_ns = stamp_to_ns(coeff_msg.header.stamp)
        t = self.task
        elapsed = max(0.0, (tick * self.period_ns - self.task_start_ns) * 1e-9)
        position_d, rotation_d, twist_d = moving_reference(t.position_d, t.rotation_d,
                                                           t.twist_d, elapsed,
                                                           t.twist_duration_s)
        kp, kv, k_force, k_damp, k_rate = c.gains.block(self.block)
        if k_rate != 0.0 and self.rate_subscription is None:
            self._subscribe_rate()      # the rate gain was changed from 0
        position, rotation = self.kinematics.contact_pose(q)
        twist = c.J0 @ qd
        F_s = self.wrench_values      # checked on arrival (on_wrench)
        mode = t.mode
        if mode == 'impact_transition':
            mode = self.transition.update(F_s, c.Omega_tilde, self.period_ns * 1e-9, twist)
        tau = laws.servo_contribution(
            block=self.block, mode=mode, J0=c.J0, Lambda0=c.Lambda0, Omega=c.Omega,
            Omega_tilde=c.Omega_tilde, position=position, rotation=rotation, twist=twist,
            position_d=position_d, rotation_d=rotation_d, twist_d=twist_d,
            accel_d=t.accel_d, F_d=t.wrench_d, F_s=F_s, Fdot_s=self.wrench_rate,
            kp=kp, kv=kv, k_force=k_force, k_damping=k_damp, k_rate=k_rate)
        if self.params['add_dynamics_compensation']:
            tau = tau + laws.b_tilde_from_coefficients(c.B_tilde, c.C_tilde, qd) + c.g
        out = self.out_msg
        out.header.stamp = js.header.stamp
        out.effort = tau.tolist()
        if self.status.message != mode:
            self.status.report(Status.OK, mode, tick=tick, task_revision=self.task_revision)
        return out


def main_position(args=None):
    run_node(lambda: ServoNode('translation'), args)


def main_orientation(args=None):
    run_node(lambda: ServoNode('rotation'), args)
