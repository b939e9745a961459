"""
force_sensor: COSMOS sensor processing (low-level system, section 5).

Raw readings -> the wrench F_s the finger tip applies to the environment, in R0 at the
contact point: bias removal (the ~/tare service), the sensor's sign, frame transformation
with the current configuration, low-pass filtering (cut-off cutoff_hz) and a force-rate
estimate: cosmos_control.SensingChain, with the reading's checks and the sensor's pose from
the joint state in cosmos_control.force_processor.ForceSensorProcessor, the pure
processor this node feeds.

Sources (parameter 'source'):
  finger: /finger_sensor/raw, three load-cell forces r (N) in the `finger` frame, r = k_s *
          deflection, the force the environment exerts on the tip. Applied force = -r;
          the finger sensor measures no moments.
  wrist:  /wrist_sensor/raw, the six-axis force wrist in the `wrist_ft_sensor` frame, as the
          simulator documents it: the wrench the tool exerts on the wrist (the load cells'
          sense). Applied wrench = minus the reading; the moment is shifted to the contact
          point.

Subscribes: /finger_sensor/raw or /wrist_sensor/raw (geometry_msgs/WrenchStamped; only the
            selected source), /joint_states (sensor_msgs/JointState).
Publishes:  /force_sensor/wrench, /force_sensor/wrench_rate (geometry_msgs/WrenchStamped,
            frame base_link, N and N m; rate in N/s and N m/s; the rate only while it has a
            subscriber), /diagnostics.
Safety: a raw reading that is not finite or beyond the sensor's range (the robot
description's sensor_range), a bad joint state (JointStateCheck), and a sample stamped
before the input's newest or ahead of this node's clock (cosmos_nodes.inputs), are dropped on
arrival and counted (a re-sent tick once); a flood is cut to its budget. max_bad_samples in a
row or an exception in a callback request the safe hold (/safety/hold_request). The inputs
are re-armed when the safe hold starts and ends.
Services:   ~/tare (std_srvs/Trigger): average the next tare_samples readings as the bias.

Payload compensation (not in the paper; the standard static gravity compensation,
cosmos_control.payload): both raw readings hold the weight of what the sensor carries, so a
tare removes it at the tare pose only and a turned wrist shows its change. With a tool
(tool_mass_kg > 0 at tool_cog_m) and/or compensate_finger_weight, the chain subtracts that
weight at the current pose (sensor orientation from the joint state) before the tare, and
the tare averages the readings with it removed: a bias that holds at every pose.
  tool_cog_m is given in the contact frame (finger_contact: the finger axes, origin at the
  tip): the tool is one object whatever sensor is selected; the node moves it into the
  selected sensor's frame with the model's fixed sensor-to-contact transform. The finger
  source reads forces only, so there the COG does not matter.
  compensate_finger_weight adds what the selected sensor carries of the robot itself, from
  the URDF's inertials (cosmos_control.payload.carried_payload): the wrist the sensor plate,
  finger, load cells and tip (0.424 kg); the finger its sprung masses (24/22/20 g, x/y/z).
  Both at their defaults (no tool, false): no compensation, the chain as before. All three
  can change at run time; the bias is kept (tare again when the tare was taken without the
  payload now set).
  tool_mass_kg / tool_cog_m are the parameters every controller node declares
  (parameters.tool_specs; read-only in the dynamics and servo nodes, whose models carry the
  tool): a '/**' section of a params file sets them for the simulator (which mounts the
  tool), the controller's models and this compensation at once; a per-node override here
  changes only the compensation.
"""

from __future__ import annotations

from cosmos_control import OperationalSpaceModel
from cosmos_control.force_processor import (ForceSensorProcessor, PAYLOAD_PARAMS,
                                            sensor_geometry)
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import stamp_to_ns, tick_of, TickAnswers
from cosmos_nodes.node import CosmosNode
from cosmos_nodes.parameter_tables import own_specs
from cosmos_nodes.parameters import check_rates, ParameterError
from cosmos_nodes.runtime import run_node
from cosmos_nodes.timing import TickRecorder
from cosmos_nodes.topics import CONTROL_QOS
from cosmos_nodes.wire import read_joint_state, read_wrench, WrenchWriter
from geometry_msgs.msg import WrenchStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger


class ForceSensorNode(CosmosNode):
    """Raw sensor readings to the applied wrench in R0."""

    def __init__(self):
        # tool_mass_kg, tool_cog_m: the controller's, here changeable at run time
        super().__init__('force_sensor', own_specs('force_sensor'), on_change=self._on_params,
                         cross_check=self._cross_check)
        model = self.load_model(self.params['urdf_path'])
        kinematics = OperationalSpaceModel(model, frame=self.params['contact_frame'])
        # every sensor frame is in the model (frame_poses names one that is not)
        sensors = sensor_geometry(kinematics, self.params['urdf_path'],
                                  self.robot.sensor_frames, self.robot.sensor_range,
                                  self.robot.load_cell_joints)
        # checks, tare, payload, sign, frame change, filters, rate
        self.processor = ForceSensorProcessor(kinematics, sensors, self.params,
                                              self.period_ns * 1e-9)
        self._on_params({})

        self.raw = {'finger': None, 'wrist': None}
        self.readings = {'finger': None, 'wrist': None}    # checked raw[source] as arrays
        self.joint_msg = None
        self.monitor = self.monitor_of('force_sensor inputs')
        for topic, msg_type in (('/joint_states', JointState),
                                ('/finger_sensor/raw', WrenchStamped),
                                ('/wrist_sensor/raw', WrenchStamped)):
            self.declare_input(topic, msg_type)  # a raw reading comes with its joint state
        self.bad_tick = None
        self.ticks = TickAnswers()    # the wrench (and rate) of the tick answered
        # The wrench and its rate are written as bytes (cosmos_nodes.wire); the answer kept
        # for a re-sent tick is those bytes.
        self.writer = WrenchWriter('base_link')
        self.pub = self.create_publisher(WrenchStamped, '/force_sensor/wrench', CONTROL_QOS)
        self.pub_rate = self.create_publisher(WrenchStamped, '/force_sensor/wrench_rate',
                                              CONTROL_QOS)
        self.raw_callbacks = {'finger': self.guard(self.on_finger),
                              'wrist': self.guard(self.on_wrist)}
        self.raw_subscription = None
        self._subscribe_source()
        self.create_subscription(JointState, '/joint_states', self.guard(self.on_joint_state),
                                 CONTROL_QOS, raw=True)
        self.create_service(Trigger, '~/tare', self.on_tare)
        self.watch_safety()
        self.status.report(Status.OK, f'source {self.params["source"]}')

    def _cross_check(self, values) -> None:
        check_rates(values)
        nyquist = values['servo_rate_hz'] / 2.0
        for name in ('cutoff_hz', 'rate_cutoff_hz'):
            if values[name] >= nyquist:
                raise ParameterError(f"parameter '{name}' = {values[name]!r}: must be below "
                                     f'servo_rate_hz / 2 = {nyquist}')

    def _on_params(self, changed) -> None:
        p = self.params
        if changed:
            self.processor.configure(p, self.period_ns * 1e-9, changed)
        if 'source' in changed:
            self._subscribe_source()
        told = not changed or set(changed) & (PAYLOAD_PARAMS | {'source'})
        if self.processor.payload is not None and told:
            w = self.processor.payload.axis_mass
            self.get_logger().info(
                f'payload compensation ({p["source"]}): {w.round(4).tolist()} kg per axis'
                f', tool {p["tool_mass_kg"]:g} kg at {list(p["tool_cog_m"])} m (contact frame)')

    def _subscribe_source(self) -> None:
        """
        Subscribe to the selected sensor's raw topic only.

        The simulator publishes a reading only while it has a subscriber, so the sensor
        that is not selected costs nothing per tick.
        """
        if self.raw_subscription is not None:
            self.destroy_subscription(self.raw_subscription)
        source = self.params['source']
        self.raw_subscription = self.create_subscription(
            WrenchStamped, f'/{source}_sensor/raw', self.raw_callbacks[source], CONTROL_QOS,
            raw=True)

    def on_tare(self, request, response):
        self.processor.tare()
        response.success = True
        response.message = (f'averaging the next {self.params["tare_samples"]} '
                            f'{self.params["source"]} readings as the bias')
        self.get_logger().info(response.message)
        return response

    def on_finger(self, msg: WrenchStamped) -> None:
        self.on_raw('finger', msg)

    def on_wrist(self, msg: WrenchStamped) -> None:
        self.on_raw('wrist', msg)

    def on_raw(self, source: str, msg) -> None:
        """Take a raw reading: serialized bytes (the subscription) or a WrenchStamped."""
        topic = f'/{source}_sensor/raw'
        if self.flooded(topic):
            return
        problem = self.oversize(topic, msg)
        if problem is not None:
            return self.bad_sample(None, problem)
        try:
            msg = read_wrench(msg)
        except ValueError as err:
            return self.bad_sample(None, f'{topic}: {err}')
        reading = np.array(msg.values)
        tick = tick_of(msg.header.stamp, self.period_ns)
        problem = self.processor.reading_problem(source, reading, topic)
        if problem is not None:
            return self.bad_sample(tick, problem)
        problem = self.take_stamp(topic, msg.header.stamp)
        if problem is not None:
            return self.bad_sample(tick, problem)
        self.monitor.good()
        self.raw[source], self.readings[source] = msg, reading
        self.try_publish()

    def bad_sample(self, tick, problem: str) -> None:
        """Drop a bad input and count it once per tick; several in a row: hold."""
        if tick is not None and tick == self.bad_tick:
            return      # the same sample re-sent
        self.bad_tick = tick
        self.drop(self.monitor, problem)

    def on_joint_state(self, msg) -> None:
        """Take a joint state: serialized bytes (the subscription) or a JointState."""
        topic = '/joint_states'
        if self.flooded(topic):
            return
        problem = self.oversize(topic, msg)
        if problem is not None:
            return self.bad_sample(None, problem)
        try:
            msg = read_joint_state(msg)
        except ValueError as err:
            return self.bad_sample(None, f'{topic}: {err}')
        problem = self.joint_state_problem(msg)
        if problem is not None:
            return self.bad_sample(None, problem)
        self.joint_msg = msg
        self.ticks.see(tick_of(msg.header.stamp, self.period_ns))
        self.try_publish(trigger=True)

    def try_publish(self, trigger: bool = False) -> None:
        """Publish F_s for the pending tick; trigger: answer a re-sent joint state again."""
        source = self.params['source']
        raw = self.raw[source]
        if raw is None or self.joint_msg is None:
            return
        tick = tick_of(self.joint_msg.header.stamp, self.period_ns)
        if not self.ticks.due(tick):
            if trigger:
                # A re-sent tick (lockstep; in real time tick 0 while the graph starts): the
                # same answer again.
                for pub, out in zip((self.pub, self.pub_rate), self.ticks.answer):
                    pub.publish(out)
            return
        if self.params['lockstep'] and tick_of(raw.header.stamp, self.period_ns) != tick:
            return
        q = np.asarray(self.joint_msg.position, dtype=float)    # checked on arrival
        F_s, Fdot = self.processor.update(self.readings[source], q)
        outs = []
        stamp_ns = stamp_to_ns(self.joint_msg.header.stamp)
        for pub, values in ((self.pub, F_s), (self.pub_rate, Fdot)):
            if pub is self.pub_rate and pub.get_subscription_count() == 0:
                break   # the rate only while someone uses it (servo rate gains 0: no one)
            out = self.writer.write(stamp_ns, values)
            pub.publish(out)
            outs.append(out)
        self.ticks.record(tick, outs)
        if not self.ready.done:
            self.ready(f'first wrench published (tick {tick}; source {source}, low-pass '
                       f'{self.params["cutoff_hz"]:g} Hz)')
        if self.timing is not None:
            self.timing.mark(TickRecorder.PUBLISH, tick)


def main(args=None):
    run_node(ForceSensorNode, args)


if __name__ == '__main__':
    main()
