"""
dynamics: the COSMOS high-level processor (paper section 5, Fig. 3).

At dynamics_rate_hz (COSMOS: 100 Hz; every servo_rate_hz / dynamics_rate_hz control ticks)
it computes the configuration-dependent coefficients J0, Lambda0, B_tilde, C_tilde, g and the
contact-frame pose for the latest joint state (eq. 10, 11, 12, 14) and decodes the current
task specification into Omega and Omega_tilde (eq. 3, 4: 'run time program decoding').

Subscribes: /joint_states (sensor_msgs/JointState), /task_spec (cosmos_interfaces/TaskSpec).
Publishes:  /dynamics/coefficients (cosmos_interfaces/DynamicCoefficients), /diagnostics.
"""

from __future__ import annotations

from cosmos_control import load_model, OperationalSpaceModel
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.common import (check_rates, CONTROL_QOS, decimation, declare_parameters,
                                 guarded, JOINT_NAMES, model_specs, ParamSpec, period_ns,
                                 shared_rate_specs, Status, TASK_QOS, tick_of)
from cosmos_nodes.conversions import (coefficients_to_msg, decode_task, hold_task_msg,
                                      joint_vector)
from cosmos_nodes.timing import TickRecorder
import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import JointState

LOCKED_JOINTS = ('finger_load_cell_x', 'finger_load_cell_y', 'finger_load_cell_z')


class DynamicsNode(Node):
    """High-level processor: dynamic coefficients and task decoding."""

    def __init__(self):
        super().__init__('dynamics')
        self.status = Status(self)
        specs = shared_rate_specs() + model_specs() + [
            ParamSpec('locked_joints', list(LOCKED_JOINTS),
                      'URDF joints held at zero in the controller model (the finger load '
                      'cells: the controller treats the finger as rigid).', None, True),
        ]
        self.params = declare_parameters(self, specs, on_change=self._on_params,
                                         cross_check=check_rates)
        model = load_model(self.params['urdf_path'], locked_joints=self.params['locked_joints'])
        self.osm = OperationalSpaceModel(model, frame=self.params['contact_frame'])
        self._on_params({})

        self.task_msg = None          # TaskSpec in force (validated)
        self.task = None              # its DecodedTask
        self.revision = 0
        self.last_tick = None
        self.last_msg = None
        self.timing = TickRecorder.from_environment(self.get_name())   # benchmark only
        self.pub = self.create_publisher(DynamicCoefficients, '/dynamics/coefficients',
                                         CONTROL_QOS)
        self.create_subscription(JointState, '/joint_states',
                                 guarded(self, self.status, self.on_joint_state), CONTROL_QOS)
        self.create_subscription(TaskSpec, '/task_spec',
                                 guarded(self, self.status, self.on_task_spec), TASK_QOS)
        self.status.report(Status.OK, 'waiting for joint states')
        self.get_logger().info(
            f'dynamics: coefficients every {self.decimation} control ticks '
            f'({self.params["dynamics_rate_hz"]} Hz at {self.params["servo_rate_hz"]} Hz)')

    def _on_params(self, changed) -> None:
        self.decimation = decimation(self.params)
        self.period_ns = period_ns(self.params)

    def on_task_spec(self, msg: TaskSpec) -> None:
        try:
            task = decode_task(msg)
        except ValueError as err:
            reason = f'task specification rejected: {err}; the previous one stays in force'
            self.get_logger().error(reason)
            self.status.report(Status.WARN, reason, task_revision=self.revision)
            return
        self.task_msg, self.task = msg, task
        self.revision += 1
        self.get_logger().info(f'task specification {self.revision} accepted: {task.mode}')
        self.status.report(Status.OK, f'task specification {self.revision} accepted',
                           mode=task.mode)

    def on_joint_state(self, msg: JointState) -> None:
        tick = tick_of(msg.header.stamp, self.period_ns)
        due = tick % self.decimation == 0 if self.params['lockstep'] else (
            self.last_tick is None or tick - self.last_tick >= self.decimation)
        if tick == self.last_tick:
            # The simulator re-sent a tick nobody answered: a subscriber may have missed our
            # coefficients (e.g. it started late), so send them again.
            if self.last_msg is not None:
                self.pub.publish(self.last_msg)
            return
        if not due:
            return
        q = joint_vector(msg, 'position', JOINT_NAMES, msg.position)
        coeffs = self.osm.compute(q)
        if self.task_msg is None:
            # Before any user specification: free motion holding the pose we find.
            self.on_task_spec(hold_task_msg(coeffs.position, coeffs.rotation))
        self.last_tick = tick
        spec = self.task.spec
        if self.task.mode == 'free_motion':
            Omega, Omega_tilde = np.eye(6), np.zeros((6, 6))
        else:
            Omega, Omega_tilde = spec.Omega, spec.Omega_tilde
        self.last_msg = coefficients_to_msg(coeffs, self.task_msg, Omega, Omega_tilde,
                                            self.revision, msg.header.stamp)
        self.pub.publish(self.last_msg)
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, tick)


def main(args=None):
    from cosmos_nodes.common import run_node
    run_node(DynamicsNode, args)


if __name__ == '__main__':
    main()
