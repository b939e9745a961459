"""The graph's topics and their types (README, 'Topics and QoS')."""

from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

TOPIC_TYPES = {
    '/joint_states': JointState,
    '/finger_sensor/raw': WrenchStamped,
    '/wrist_sensor/raw': WrenchStamped,
    '/puma_sim/contact': WrenchStamped,
    '/puma_sim/external_force': WrenchStamped,
    '/clock': Clock,
    '/force_sensor/wrench': WrenchStamped,
    '/force_sensor/wrench_rate': WrenchStamped,
    '/dynamics/coefficients': DynamicCoefficients,
    '/position_servo/torque': JointState,
    '/orientation_servo/torque': JointState,
    '/task_spec': TaskSpec,
    '/diagnostics': DiagnosticArray,
}


def control_qos():
    from cosmos_nodes.common import CONTROL_QOS
    return CONTROL_QOS
