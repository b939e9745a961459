"""
posture_servo: the redundant arm's third low-level processor (Khatib 1987; Fig. 3 plus one box).

For an arm of n > 6 joints the torque of eq. 17 gets a posture term through the dynamically
consistent null space (O. Khatib, "A unified approach for motion and force control of robot
manipulators: the operational space formulation", IEEE J. Robotics and Automation, 1987):

    Gamma = J0^T F + N^T Gamma_0,   N^T = I - J0^T Jbar^T,   Jbar = M^-1 J0^T Lambda0

The dynamics node computes N^T and M(q) with the other configuration-dependent coefficients
(DynamicCoefficients.null_space_t, mass_matrix); this node computes, at servo rate from the
current q and qd, the joint-space posture servo

    Gamma_0 = M (-k_p (q - q_posture) - k_v qd + a_limit(q))

(cosmos_control.nullspace: an M-weighted PD, with the joint-limit term a_limit near the
URDF's position limits) and publishes N^T Gamma_0, which the simulator sums with the two
servos' contributions (its parameter contributions; the default has this topic for n > 6).
N^T Gamma_0 gives the end effector no acceleration (J0 M^-1 N^T = 0): the posture moves the
elbow and leaves the task alone. For n = 6 N^T is zero: the node refuses to start.

Parameters (their table: cosmos_nodes.parameter_tables; docs/nodes/posture_servo.md):
posture_q (rad, the robot's home pose by default; changeable at run time, within
the URDF's limits), kp_posture (1/s^2), kv_posture (1/s), k_limit (1/s^2),
limit_margin_rad (rad): defaults cosmos_control.nullspace.DEFAULT_POSTURE_GAINS, refused
when zero or negative (damping <= 0 pumps energy into the null-space motion).

Lockstep and safety as the servos (servo_node): tick k is answered with the coefficients due
for it (lockstep.choose_inputs, the joint state the only other input), a re-sent tick with
the same answer; bad samples are dropped and counted, max_bad_samples in a row or
coefficients older than coefficient_timeout_s request the safe hold; the contribution is
saturated at the peak torques.

Subscribes: /joint_states, /dynamics/coefficients.
Publishes:  /posture_servo/torque (sensor_msgs/JointState, effort N m, stamped with the tick
            it answers), /diagnostics.
"""

from __future__ import annotations

from cosmos_control.nullspace import joint_position_limits, posture_acceleration, PostureGains
from cosmos_interfaces.msg import DynamicCoefficients
from cosmos_nodes.conversions import null_space_from_msg
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import choose_inputs, decimation, stamp_to_ns, tick_of
from cosmos_nodes.parameter_tables import own_specs, POSTURE_GAINS
from cosmos_nodes.parameters import check_rates, ParameterError
from cosmos_nodes.runtime import run_node
from cosmos_nodes.tick_servo import TickServo
from cosmos_nodes.topics import CONTROL_QOS
import numpy as np
from sensor_msgs.msg import JointState

NAME = 'posture_servo'


def posture_gains(values) -> PostureGains:
    """Return the PostureGains of the parameters; ParameterError names the bad one."""
    try:
        return PostureGains(**{field: values[name] for name, field in POSTURE_GAINS.items()})
    except (TypeError, ValueError) as err:
        raise ParameterError(f'posture gains (parameters {", ".join(POSTURE_GAINS)}): '
                             f'{err}') from None


class PostureServoNode(TickServo):
    """The null-space posture servo of a redundant arm (module docstring)."""

    def __init__(self, **node_options):
        super().__init__(NAME, own_specs(NAME), on_change=self._on_params,
                         cross_check=self._cross_check, **node_options)
        model = self.load_model(self.params['urdf_path'])
        self.n = model.nv
        if self.n <= 6:
            raise ParameterError(
                f"parameter 'robot' = {self.robot.name!r}: {self.n} joints, no null space "
                '(N^T = 0): the posture servo is for arms of more than 6 joints')
        self.lower, self.upper = joint_position_limits(model)
        self.start_servo(model, f'/{NAME}/torque')     # coeff_history: tick -> (N^T M,)
        self._on_params({})
        self.joint_msg = None
        self.monitors = {k: self.monitor_of(k) for k in ('/joint_states',
                                                         '/dynamics/coefficients')}
        for topic, msg_type in (('/joint_states', JointState),
                                ('/dynamics/coefficients', DynamicCoefficients)):
            self.declare_input(topic, msg_type)
        self.create_subscription(JointState, '/joint_states', self.guard(self.on_joint_state),
                                 CONTROL_QOS, raw=True)
        self.create_subscription(DynamicCoefficients, '/dynamics/coefficients',
                                 self.guard(self.on_coefficients), CONTROL_QOS, raw=True)
        self.watch_safety()
        self.status.report(Status.OK, 'waiting for coefficients')

    def _cross_check(self, values) -> None:
        check_rates(values)
        posture_gains(values)

    def _on_params(self, changed) -> None:
        self.decimation = decimation(self.params)
        self.gains = posture_gains(self.params)
        self.q_posture = np.asarray(self.params['posture_q'], dtype=float)

    def on_shutdown(self) -> None:
        self.holds.request('shutting down')

    # ------------------------------------------------------------------ inputs
    def on_coefficients(self, msg) -> None:
        """Take N^T and M of a DynamicCoefficients (serialized bytes or a message)."""
        if self.take_coefficients(msg, self.decode_coefficients) is not None:
            self.try_answer()

    def decode_coefficients(self, msg):
        """
        Return (N^T M,) of the message, (n, n); ValueError names the field.

        Both change only per update: their product is formed once, here, and each tick's
        torque is N^T M a (``compute``).
        """
        if int(msg.n) != self.n:
            raise ValueError(f'coefficients.n = {int(msg.n)}: expected {self.n} (the joints '
                             'of this robot)')
        N_T, M = null_space_from_msg(msg, self.n)
        return (N_T @ M,)

    # ------------------------------------------------------------------ servo
    def try_answer(self, trigger: bool = False) -> None:
        """Answer the pending joint state once its coefficients are there (choose_inputs)."""
        if self.joint_msg is None or not self.coeff_history:
            return
        tick = tick_of(self.joint_msg.header.stamp, self.period_ns)
        if self.answered(tick, trigger):
            return
        resends = self.ticks.resends if self.ticks.seen == tick else 0
        # the joint state is the tick's only other input: it is there (wrench_tick = tick)
        coeff_tick = choose_inputs(tick, tick, self.coeff_history, self.decimation,
                                   self.params['lockstep'], resends,
                                   self.params['missing_input_resends'])
        if coeff_tick is None or not self.coefficients_fresh(tick, coeff_tick):
            return
        self.answer(tick, self.compute(tick, *self.coeff_history[coeff_tick]))

    def compute(self, tick: int, N_T_M: np.ndarray) -> bytes:
        """
        Return N^T Gamma_0 = (N^T M) a for ``tick`` (serialized JointState, effort N m).

        a is the posture acceleration of cosmos_control.nullspace (Gamma_0 = M a). Its inputs
        were checked once: q and qd on arrival, q_posture and the gains when set, the limits
        from the URDF, N^T and M with their coefficients.
        """
        js = self.joint_msg
        q = np.asarray(js.position, dtype=float)
        qd = np.asarray(js.velocity, dtype=float)
        a = posture_acceleration(q, qd, self.q_posture, self.gains, self.lower, self.upper)
        tau = self.saturate(tick, N_T_M @ a)
        if not self.saturated and self.status.message != 'posture':
            self.status.report(Status.OK, 'posture', tick=tick)
        return self.writer.write(stamp_to_ns(js.header.stamp), effort=tau.tolist())


def main(args=None):
    run_node(PostureServoNode, args)


if __name__ == '__main__':
    main()
