"""
The force sensor node in this process: raw readings and joint states in, F_s out.

A test-side node publishes the raw reading of a tick, then that tick's joint state (the
node's trigger), and records /force_sensor/wrench and /force_sensor/wrench_rate. What the
node publishes is the library's processor (cosmos_control.force_processor) fed the same
readings at the same configurations; a bad reading is dropped and the tick not answered;
~/tare takes a new bias; the source can be switched to the wrist.
"""

from conftest import controller_model
from cosmos_control.force_processor import ForceSensorProcessor, sensor_geometry
from cosmos_description import load_robot
from cosmos_nodes.conversions import array_to_wrench, wrench_to_array
import cosmos_nodes.force_sensor_node as force_sensor_module
from cosmos_nodes.force_sensor_node import ForceSensorNode
from cosmos_nodes.lockstep import ns_to_stamp, stamp_to_ns
from cosmos_nodes.topics import CONTROL_QOS, STATUS_QOS
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

ROBOT = load_robot()
TICK_NS = 5_000_000              # servo_rate_hz 200 (default)
#: The node's defaults (force_sensor_node's ParamSpecs).
DEFAULTS = {'source': 'finger', 'cutoff_hz': 60.0, 'rate_cutoff_hz': 30.0, 'tare_samples': 20,
            'tool_mass_kg': 0.0, 'tool_cog_m': [0.0, 0.0, 0.0],
            'compensate_finger_weight': False}


class Sensor:
    """The test side: the simulator's raw readings and joint states, and the records."""

    def __init__(self, harness):
        self.harness = harness
        self.node = harness.add(ForceSensorNode())
        self.wrench = harness.record(WrenchStamped, '/force_sensor/wrench', CONTROL_QOS)
        self.rate = harness.record(WrenchStamped, '/force_sensor/wrench_rate', CONTROL_QOS)
        self.diagnostics = harness.record(DiagnosticArray, '/diagnostics', STATUS_QOS)
        pub = harness.node.create_publisher
        self.pubs = {'joints': pub(JointState, '/joint_states', CONTROL_QOS),
                     'finger': pub(WrenchStamped, '/finger_sensor/raw', CONTROL_QOS),
                     'wrist': pub(WrenchStamped, '/wrist_sensor/raw', CONTROL_QOS)}
        self.tare_client = harness.node.create_client(Trigger, '/force_sensor/tare')
        self.tick = 0
        self.q = np.asarray(ROBOT.home_q, dtype=float)
        self.wait_matched('finger')

    def wait_matched(self, source: str) -> None:
        self.harness.spin_until(
            lambda: self.pubs['joints'].get_subscription_count()
            and self.pubs[source].get_subscription_count()
            and self.node.pub.get_subscription_count()
            and self.node.pub_rate.get_subscription_count(),
            what=f'the force sensor subscribed to {source}')

    def answer(self, tick: int):
        """Return (F_s, Fdot_s) published for ``tick``, or None."""
        got = [(wrench_to_array(w.wrench), wrench_to_array(r.wrench))
               for w in self.wrench if stamp_to_ns(w.header.stamp) == tick * TICK_NS
               for r in self.rate if stamp_to_ns(r.header.stamp) == tick * TICK_NS]
        return got[0] if got else None

    def step(self, reading, source: str = 'finger', dq=None, answered: bool = True):
        """Send the next tick's reading and joint state; return the node's answer."""
        self.tick += 1
        if dq is not None:
            self.q = self.q + dq
        raw = WrenchStamped()
        ns_to_stamp(self.tick * TICK_NS, raw.header.stamp)
        array_to_wrench(np.asarray(reading, dtype=float), raw.wrench)
        joints = JointState()
        ns_to_stamp(self.tick * TICK_NS, joints.header.stamp)
        joints.name = list(ROBOT.arm_joints)
        joints.position = [float(v) for v in self.q]
        joints.velocity = [0.0] * len(self.q)
        tick = self.tick

        def publish():
            self.pubs[source].publish(raw)
            self.pubs['joints'].publish(joints)
        if not answered:
            publish()
            self.harness.spin_for(0.1)
            return self.answer(tick)
        self.harness.spin_until(lambda: self.answer(tick) is not None, action=publish,
                                what=f'the wrench of tick {tick}')
        return self.answer(tick)


@pytest.fixture
def sensor(harness):
    return Sensor(harness)


@pytest.fixture(scope='module')
def library():
    """Return a function: the library's processor with the node's settings."""
    osm = controller_model()
    sensors = sensor_geometry(osm, ROBOT.urdf_path, ROBOT.sensor_frames, ROBOT.sensor_range,
                              ROBOT.load_cell_joints)
    return lambda **settings: ForceSensorProcessor(osm, sensors, {**DEFAULTS, **settings},
                                                   TICK_NS * 1e-9)


def test_the_wrench_is_the_library_processor(sensor, library):
    expected = library()
    rng = np.random.default_rng(7)
    for k in range(30):             # the tare (20 readings), then pressing, the arm moving
        reading = np.r_[rng.normal(0.0, 0.2, 3) + ([0.0, 0.0, 4.0] if k >= 20 else 0.0),
                        np.zeros(3)]
        dq = rng.normal(0.0, 1e-3, 6)
        F_s, Fdot = sensor.step(reading, dq=dq)
        want_F, want_rate = expected.update(reading, sensor.q)
        np.testing.assert_allclose(F_s, want_F, rtol=0, atol=1e-12)
        np.testing.assert_allclose(Fdot, want_rate, rtol=0, atol=1e-9)
    # the finger's 4 N towards its z pushes the tip along -z of the finger frame
    assert np.linalg.norm(F_s[:3]) > 3.0
    # a bad reading is dropped and counted: that tick is not answered
    assert sensor.step([0.0, 0.0, float('nan'), 0, 0, 0], answered=False) is None
    sensor.harness.spin_until(
        lambda: any('not finite' in s.message for a in sensor.diagnostics for s in a.status),
        what='the bad reading reported')
    beyond = ROBOT.sensor_range['finger'][0] * 1.5
    assert sensor.step([0.0, 0.0, beyond, 0, 0, 0], answered=False) is None


def test_tare_and_the_wrist(sensor, library):
    offset = np.array([0.3, -0.2, 1.5, 0.0, 0.0, 0.0])
    for _ in range(60):             # 20 readings to the bias, then the filter settles
        F_s, _ = sensor.step(offset)
    np.testing.assert_allclose(F_s, np.zeros(6), atol=1e-9)      # the offset is the bias
    sensor.harness.spin_until(lambda: sensor.tare_client.service_is_ready(),
                              what='the tare service')
    future = sensor.tare_client.call_async(Trigger.Request())
    sensor.harness.spin_until(future.done, what='the tare answered')
    assert future.result().success
    assert future.result().message == 'averaging the next 20 finger readings as the bias'
    # loaded while the new bias is taken: 20 readings later the load is the bias
    for _ in range(60):
        F_s, _ = sensor.step(offset + [0.0, 0.0, 2.0, 0, 0, 0])
    np.testing.assert_allclose(F_s, np.zeros(6), atol=1e-9)
    # the wrist: a new subscription, a new chain (its bias taken afresh)
    sensor.node.set_parameters([Parameter('source', value='wrist')])
    sensor.wait_matched('wrist')
    expected = library(source='wrist')
    reading = np.array([1.0, -2.0, 5.0, 0.1, 0.2, -0.3])
    for k in range(25):
        F_s, _ = sensor.step(reading * (1.0 if k < 20 else 2.0), source='wrist')
        want, _ = expected.update(reading * (1.0 if k < 20 else 2.0), sensor.q)
        np.testing.assert_allclose(F_s, want, rtol=0, atol=1e-12)
    assert np.linalg.norm(F_s[3:]) > 0.1            # the wrist measures moments


def test_inputs_too_large_are_bad_samples_refused_unread(sensor, monkeypatch):
    node = sensor.node
    read = []       # what was read from here on
    for name in ('read_wrench', 'read_joint_state'):
        monkeypatch.setattr(force_sensor_module, name, lambda *args, name=name: read.append(name))
    raw = WrenchStamped()
    raw.header.frame_id = 'x' * (node.params['max_string_bytes'] + 8)
    joints = JointState(name=list(ROBOT.arm_joints), position=[0.0] * 1000)
    for topic, callback, msg in (('/finger_sensor/raw', node.on_finger, raw),
                                 ('/joint_states', node.on_joint_state, joints)):
        data = serialize_message(msg)
        total = node.monitor.total
        callback(data)
        assert node.monitor.total == total + 1, topic
        assert node.monitor.last_reason == node.size_limits[topic].problem(len(data))
        assert node.monitor.last_reason.startswith(f'{topic}: {len(data)} bytes, beyond')
    assert read == [] and node.raw['finger'] is None and node.joint_msg is None
