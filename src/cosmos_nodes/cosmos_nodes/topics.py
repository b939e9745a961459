"""
The graph's contract: its topics, their message types and QoS, as every node uses them.

Topic names and QoS are written here once; the nodes, the client API, the bring-up and the
tests take them from here (docs/design.md, 'Lockstep and QoS').
"""

from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

# QoS (docs/design.md, 'Lockstep and QoS'):
# Control topics (joint states, raw sensor readings, wrench, coefficients, torque
# contributions): BEST_EFFORT, KEEP_LAST 1, VOLATILE. Depth 1 because only the newest sample
# is ever useful to a servo. Best effort because a RELIABLE writer blocks inside publish()
# when a reader stops taking samples (seen here with Fast DDS: a test-side subscriber that
# was not being spun froze the simulator and the dynamics node inside publish()), and a
# control loop must never wait on an observer. Lockstep
# stays exact without reliability: the simulator re-sends a tick nobody answered within
# resend_period_s and every node answers a re-sent tick again, so a lost sample delays a
# tick by that period and changes nothing in the result.
CONTROL_QOS = QoSProfile(
    reliability=ReliabilityPolicy.BEST_EFFORT,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.VOLATILE,
)
# The dynamics node's /joint_states reader keeps two: it is off the tick's critical path
# (coefficients_due), so the simulator may publish tick k+1 before the node has taken tick k;
# with one, an update tick's state would be replaced and its coefficients never computed.
DYNAMICS_JOINT_QOS = QoSProfile(
    reliability=ReliabilityPolicy.BEST_EFFORT,
    history=HistoryPolicy.KEEP_LAST,
    depth=2,
    durability=DurabilityPolicy.VOLATILE,
)
# Task specifications: RELIABLE, depth 1. Publishers are TRANSIENT_LOCAL (readers that
# want the last one, e.g. a recorder, get it). The dynamics node reads them VOLATILE
# (compatible; DDS then delivers nothing published before the reader matched), so a
# publisher waits for the match (get_subscription_count) before it publishes, as task_spec
# and the Observer do. A transient-local reader in the dynamics node would take, after a
# restart, the last specification of a publisher still up and resume that motion by itself
# (seen: a killed and restarted dynamics node accepted the replayed impact-transition task
# before it knew of the hold, and the arm pressed on after the reset).
TASK_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
TASK_READER_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.VOLATILE,
)
STATUS_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
)

# The safe hold (docs/safety.md): any node may request it, the
# simulator (the drive side) latches it and publishes its state; /safety/reset leaves it.
SAFETY_STATE_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
HOLD_REQUEST_TOPIC = '/safety/hold_request'
SAFETY_STATE_TOPIC = '/safety/state'
SAFETY_RESET_SERVICE = '/safety/reset'
SAFETY_RECOVER_SERVICE = '/safety/recover'

#: Every topic of the graph and its type.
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
    '/dynamics/task': TaskSpec,
    '/dynamics/task_status': DiagnosticStatus,
    '/position_servo/torque': JointState,
    '/posture_servo/torque': JointState,
    '/orientation_servo/torque': JointState,
    '/task_spec': TaskSpec,
    '/diagnostics': DiagnosticArray,
    HOLD_REQUEST_TOPIC: DiagnosticStatus,
    SAFETY_STATE_TOPIC: DiagnosticStatus,
    # the task commander (commander_node), its inputs and its answers
    '/task_commander/target_pose': PoseStamped,
    '/task_commander/target_wrench': WrenchStamped,
    '/task_commander/path': Path,
    '/task_commander/status': DiagnosticStatus,
    '/task_commander/command_status': DiagnosticStatus,
}
