"""
cosmos_commander.graph_status without a graph: messages in, the status lines out.

The messages are built here with known values; the expected numbers follow by hand.
"""

from __future__ import annotations

from cosmos_commander.graph_status import describe, GraphStatus, Stream
from cosmos_interfaces.msg import DynamicCoefficients
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
import numpy as np


def coefficients(mode: int = 2) -> DynamicCoefficients:
    msg = DynamicCoefficients()
    msg.mode, msg.task_revision = mode, 7
    msg.tip_pose.position.x, msg.tip_pose.position.y, msg.tip_pose.position.z = 0.5, 0.1, 0.2
    # force along z0 (Omega_tilde), motion in x0, y0 (Omega)
    msg.omega = np.diag([1.0, 1.0, 0.0, 1.0, 1.0, 1.0]).ravel().tolist()
    msg.omega_tilde = np.diag([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]).ravel().tolist()
    msg.position_d = [0.503, 0.096, 0.0]          # 3 mm, -4 mm in the motion directions
    msg.wrench_d = [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]
    return msg


def wrench(fz: float) -> WrenchStamped:
    msg = WrenchStamped()
    msg.wrench.force.z = fz
    return msg


def safety(holding: bool, reason: str = '') -> DiagnosticStatus:
    return DiagnosticStatus(message=reason if holding else 'running', values=[
        KeyValue(key='state', value='hold' if holding else 'running')])


def test_the_force_along_each_force_direction_and_the_pose_error():
    status = GraphStatus.from_messages(safety(False), coefficients(), wrench(-9.2), [], 10.0)
    (u, sensed, desired), = status.force_along_directions()
    assert np.allclose(u, [0, 0, -1]) and sensed == -(-9.2) and desired == 10.0
    assert abs(status.position_error_m - 0.005) < 1e-12      # |(3, -4)| mm, z is force
    lines = describe(status)
    assert lines[0] == 'safety: running'
    assert lines[1].startswith('task: specification 7, contact') and '5.00 mm' in lines[1]
    assert lines[2] == 'force along [0.0, 0.0, -1.0]: sensed 9.200 N, desired 10.000 N ' \
        '(error -0.800 N)'


def test_the_hold_and_its_reason_and_the_silent_streams():
    streams = [Stream('/joint_states', 'puma_sim', [9.0, 9.5, 10.0]),
               Stream('/force_sensor/wrench', 'force_sensor')]
    status = GraphStatus.from_messages(safety(True, 'operator: test'), None, None, streams,
                                       10.25)
    lines = describe(status)
    assert lines[0] == 'safety: HOLD: operator: test  (leave it: task_spec reset)'
    assert lines[1].startswith('task: no /dynamics/coefficients')
    assert '2.0 Hz, last 250 ms ago' in lines[2] and lines[2].split()[0] == '/joint_states'
    assert lines[3].split()[-1] == 'SILENT'
    assert describe(GraphStatus())[0].startswith('safety: no /safety/state')
