"""
TickServo: what every low-level processor shares (servo_node, posture_servo_node).

A low-level processor answers the joint state of every tick with a joint-torque
contribution, computed with the coefficients due for that tick (lockstep.choose_inputs),
which it keeps by tick (lockstep.CoefficientHistory); a re-sent tick gets the same answer
again (lockstep.TickAnswers); coefficients older than coefficient_timeout_s mean the safe
hold. None computed before the latest hold is used after it: those kept are forgotten when
the hold starts, and those computed by a dynamics node that has not heard of it
(inputs.SafetyFollower.predates) are not taken, and out of the hold mean the hold again;
the contribution is saturated at the peak torques (the URDF's effort limits), so no
torque message of the graph asks for more than the drive can apply.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

from cosmos_nodes.conversions import SerializedCoefficients
from cosmos_nodes.diagnostics import Status
from cosmos_nodes.lockstep import CoefficientHistory, tick_of, TickAnswers
from cosmos_nodes.node import CosmosNode
from cosmos_nodes.topics import CONTROL_QOS
from cosmos_nodes.wire import JointStateWriter
import numpy as np
from sensor_msgs.msg import JointState

COEFFICIENTS = '/dynamics/coefficients'


class TickServo(CosmosNode):
    """
    A low-level processor (module docstring); subclasses compute the contribution.

    After ``start_servo``: ``peak_torque`` (N m), ``coeff_history``, ``ticks``, ``writer``
    (the contribution as serialized JointState bytes) and ``pub``. ``monitors`` (topic ->
    SampleMonitor) is the subclass's, with the coefficients' among them.
    """

    def start_servo(self, model, topic: str) -> None:
        """Set up the answering of ticks on ``topic`` for the robot ``model`` (load_model)."""
        self.peak_torque = np.array(model.effortLimit, dtype=float)   # N m, the URDF's
        # The last few coefficients by tick: tick k is answered with those of
        # coefficients_due(k), while those of tick k itself may be here already.
        self.coeff_history = CoefficientHistory()
        self.ticks = TickAnswers()    # the answer of the tick answered, for its re-sends
        self.saturated = False
        # The torque is written as bytes (cosmos_nodes.wire); the answer kept for a re-sent
        # tick is those bytes.
        self.writer = JointStateWriter(self.joint_names, frame_id=self.get_name())
        self.pub = self.create_publisher(JointState, topic, CONTROL_QOS)

    def on_joint_state(self, msg) -> None:
        """Take a joint state, the tick's trigger: serialized bytes or a JointState."""
        topic = '/joint_states'
        if self.flooded(topic):
            return
        msg = self.take_joint_state(msg, self.monitors[topic])
        if msg is None:
            return
        tick = tick_of(msg.header.stamp, self.period_ns)
        self.before_tick(tick)
        self.ticks.see(tick)
        self.joint_msg = msg
        self.try_answer(trigger=True)

    def before_tick(self, tick: int) -> None:
        """Run before the joint state of ``tick`` is taken (fault-injection tests)."""

    def try_answer(self, trigger: bool = False) -> None:
        """Answer the pending joint state when its inputs are there (the subclass's)."""
        raise NotImplementedError

    def bad_sample(self, topic: str, problem: str) -> None:
        """Drop a bad sample and count it; several in a row: request the hold."""
        self.drop(self.monitors[topic], problem, topic)

    def take_coefficients(self, msg, decode: Callable[[Any], Any]) -> Optional[Any]:
        """
        Take a DynamicCoefficients (serialized bytes or a message); return it, or None.

        ``decode(msg)`` returns what to keep for the message's tick, or raises ValueError
        naming the field; then, or for a stamp the input's rule refuses, the sample is
        dropped as bad and None is returned.
        """
        if self.flooded(COEFFICIENTS):
            return None
        problem = self.oversize(COEFFICIENTS, msg)
        if problem is not None:
            self.bad_sample(COEFFICIENTS, problem)
            return None
        try:
            if isinstance(msg, (bytes, bytearray, memoryview)):
                msg = SerializedCoefficients(msg)
            kept = decode(msg)
        except ValueError as err:
            self.bad_sample(COEFFICIENTS, str(err))
            return None
        problem = self.take_stamp(COEFFICIENTS, msg.header.stamp)
        if problem is not None:
            self.bad_sample(COEFFICIENTS, problem)
            return None
        if self.safety.predates(msg.holds):
            # not bad, not used: they may carry the task the hold stopped
            if not self.holding:
                self.holds.request(
                    f'{COEFFICIENTS}: computed before hold {self.safety.count} (holds = '
                    f'{msg.holds}): the dynamics node has not heard of it; reset again once '
                    'it has')
            return None
        self.monitors[COEFFICIENTS].good()
        self.coeff_history.add(tick_of(msg.header.stamp, self.period_ns), kept)
        return msg

    def on_safety_change(self, holding: bool, reason: str) -> None:
        """Forget the coefficients kept when the hold starts (the task it stopped is in them)."""
        if holding:
            self.coeff_history.clear()

    def answered(self, tick: int, trigger: bool) -> bool:
        """
        Return True when ``tick`` has been answered already.

        ``trigger``: the call comes from a joint state; one that repeats the tick answered
        is a re-send by the simulator (lockstep; in real time tick 0 while the graph
        starts), answered with the same answer again.
        """
        if self.ticks.due(tick):
            return False
        if trigger:
            self.pub.publish(self.ticks.answer)
        return True

    def coefficients_fresh(self, tick: int, coeff_tick: int) -> bool:
        """Return False (and request the hold) when the coefficients are too old for tick."""
        age_s = (tick - coeff_tick) * self.period_ns * 1e-9
        if age_s > self.params['coefficient_timeout_s'] + 1e-12:
            self.holds.request(f'{COEFFICIENTS}: newest are {age_s:.3f} s old (limit '
                               f'{self.params["coefficient_timeout_s"]} s)')
            return False
        return True

    def answer(self, tick: int, out: bytes) -> None:
        """Publish the answer of ``tick`` and keep it for a re-send."""
        self.ticks.record(tick, out)
        self.pub.publish(out)
        if not self.ready.done:
            self.ready(f'first torque published (tick {tick})')

    def saturate(self, tick: int, tau: np.ndarray) -> np.ndarray:
        """Clip the contribution at the peak torques; say so at the first tick of a run."""
        # ndarray.clip: np.clip's wrapper costs several us (servo rate)
        clipped = tau.clip(-self.peak_torque, self.peak_torque)
        saturated = bool((clipped != tau).any())
        if saturated and not self.saturated:
            joints = [self.joint_names[i] for i in np.flatnonzero(clipped != tau)]
            self.status.report(Status.WARN, f'contribution saturated at the peak torque of '
                               f'{joints}', tick=tick)
        self.saturated = saturated
        return clipped
