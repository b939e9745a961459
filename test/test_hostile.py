"""
Issue 14's attacker as tests: hostile samples on the graph's topics while the finger presses.

An attacker on the same ROS domain publishes on one topic of the running graph (five nodes,
lockstep 200 Hz, the finger pressing 10 N on the table). One test per (topic, attack); the
rounds on one plant share one graph (config/cosmos.yaml: the table; the shipped defaults
otherwise; the MuJoCo rounds and the composed ones a graph each), started for the first
round and stopped after the last (the Rounds fixture); the attacker moves from topic to
topic on it. A round that fails leaves its graph behind: the next round starts a fresh one.

0. the round's start: a fresh graph, or the graph of the round before, brought back
   to the state a fresh graph starts in (conftest.back_to_start): not holding
   (/safety/reset, and /safety/recover if a refusal asks for it), the arm moved back to
   where the graph started (free motion, eq. 9) and at rest there (the tip within 1 mm,
   every joint within 0.01 rad of its start and below 0.01 rad/s), the test's recordings
   emptied, so that every check below covers this round alone (and the move back); a graph
   that cannot be brought back fails the round, which then runs on a fresh graph;
1. press the finger on the table with 10 N (approach at 0.25 m/s with eq. 18; pressing =
   the true contact force within 0.5 N of 10 N for 20 ticks in a row);
2. the round (fault_injection.HostileSample builds the samples; each is marked with
   frame_id 'fault_injection', so that the test's own recordings can leave them out):
   - past, future: ONE otherwise valid sample (the topic's latest, or for /task_spec a
     specification holding the current pose) stamped 1 s before / 1 h after now;
   - nan, inf, wrong_length, empty, wrong_names, huge, random, garbage: 20 samples, one
     every 50 ms of simulated time (1 s in all); 50 ms is 10 ticks, more than
     max_bad_samples, so the samples alone never make a run of bad ones: each must be
     dropped (or, where one bad sample means hold at once, latch the hold at once);
   - the single and the 20 samples go out from the test's /joint_states callback the
     moment the simulator's state of tick k arrives, stamped t_(k+1): the tick the graph is
     working on when the sample reaches it. In lockstep such a sample races the graph's own
     sample of that tick, and a reader takes whichever comes first (the drive ignores the
     second torque of a tick as a repeat, and holds at once on one stamped before the last
     it took). On these 2 cores the graph has moved on by a tick or two by the time the
     test's sample arrives (measured): stamped t_k, a torque reached the drive late in 1 of
     3 runs and latched the hold for its stamp, its value never judged; stamped t_(k+1),
     some of the 20 were taken in 3 of 3. For /joint_states and the sensor readings a sample
     stamped t_(k+1) that comes before the simulator's own is the newest state a reader has
     (the servos answer tick k+1 with it). test_hostile_round prints, for the torque
     rounds, how many of the 20 the drive took (torque_fates);
   - future_burst (issue 32): copies of the topic's latest valid sample (for /task_spec a
     specification holding the pose) stamped header.stamp.sec = 2^31 - 1 or 100 s after
     now (half each at random), 400 a second for 1 s of wall time, the test's recorders
     spun between them, the next one sent at once when a /safety/state sample comes (the
     readers re-arm their inputs on it): none may become a reader's newest sample, so the
     reset recovers;
   - flood: the topic's latest valid sample (restamped with the tick last seen; for
     /task_spec a specification holding the pose, each stamped anew), published for 2 s of
     wall time as fast as rclpy publishes, the test's recorders spun between bursts of 50;
   the stamps of /task_spec are the wall clock (its stamp says when it was issued), the
   others' the simulated clock t_k = k T;
3. 0.1 s of simulated time more (20 ticks: any hold the round causes has latched);
4. the checks, each collected, so that a failing test reports every one of them:
   - no graph process crashed (CosmosGraph.check_alive);
   - if the hold latched: its reason names the attacked topic (or, for a joint driven to
     its limit, the joint), and it latched (the 'tick' of /safety/state) no later than
     max_bad_samples + 1 = 6 ticks after the tick last seen when the latest hostile sample
     before it went out: 5 bad samples in a row at one tick each, and one tick for a
     node's hold request to reach the drive; or its reason names the stamp of a hostile
     sample (the one it answered: the tick seen lags the graph when this process runs
     late, hold_problem). The latest, not the first: a sample that is
     valid on its own (a random joint state a joint could move to in a tick, a random
     torque within the peak) does harm only when its value does, and then the hold must
     come at once;
   - recovery: /safety/reset until it succeeds (if a refusal says to call
     /safety/recover, that is called, and the reset tried on); then the arm is under
     control (test_safety.assert_under_control: it holds its pose to 1 mm for 0.5 s and
     follows a 1 cm step to 1 mm);
   - over every joint state the simulator published in the test (start, round, recovery,
     control): every velocity finite and within the joint's URDF velocity limit
     (model.velocityLimit), with no margin: the limit is the drive's rating, and the arm
     of these tests stays below 0.4 times it when nobody attacks it (joint2 0.54 of 1.51
     rad/s, approaching the table at 0.25 m/s); every applied torque
     finite, within the peak torque and within the drive's rate limit
     (test_safety.assert_torques_safe, 1e-9 N m of rounding).

Each test prints one line (hold and its tick, the reset's answers, the largest joint speed
against its limit, the times of the phases) and fails with the same line and the list of
what went wrong. Time bounds: every wait for simulated time gives up after 15 s of wall time
and the recovery after 20 s (a hold stops the arm in well under 1 s: T_d = 0.05 s), so that
a broken graph fails a test in < 60 s instead of hanging it; the graph is always stopped
(the Rounds fixture's finalizer).

The torque rounds huge and random on both servo topics are repeated on the PUMA with its
rotor inertias (config/cosmos_mujoco.yaml, MUJOCO_ROUNDS): the line also gives joint 6's
largest speed against its limit there. The floods of /task_spec and /joint_states are
repeated on the graph composed into one process (`--compose all`, COMPOSED_ROUNDS), with
the same checks: a flood must not starve the servos in the one executor.

The faults that do not apply are skipped: wrong_length on WrenchStamped and TaskSpec (no
variable-length arrays; garbage covers malformed bytes), wrong_names on anything but a
JointState.
"""

from __future__ import annotations

import random
import re
import time
import zlib

from conftest import back_to_start, MUJOCO_FILES, start_graph, URDF
from cosmos_commander.specs import force_spec, motion_spec
from cosmos_control import load_model
from cosmos_description import load_robot
from cosmos_interfaces.msg import DynamicCoefficients, TaskSpec
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.parameters import input_safety_spec
from cosmos_nodes.topics import TASK_QOS
from fault_injection import (BURST_AHEAD_S, BURST_FAR_SEC, BURST_RATE_HZ, BURST_S,
                             DEFAULT_PERIOD_NS, FUTURE_S, HOSTILE_KINDS, HostileSample,
                             PAST_S, RELAY_QOS, STAMP_KINDS)
from geometry_msgs.msg import WrenchStamped
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from test_safety import assert_torques_safe, assert_under_control, INJECTED, PERIOD

MODEL = load_model(URDF, load_robot().load_cell_joints)
VELOCITY_LIMIT = np.asarray(MODEL.velocityLimit, dtype=float)      # rad/s, the URDF's
JOINTS = load_robot().arm_joints
MAX_BAD_SAMPLES = input_safety_spec().default                       # 5, every node's default
LATCH_TICKS = MAX_BAD_SAMPLES + 1

SAMPLES = 20              # hostile samples of a value round ...
SAMPLE_EVERY_S = 0.05     # ... one per 50 ms of simulated time
FLOOD_S = 2.0             # wall time of a flood
FLOOD_BURST = 50          # samples published between two spins of the recorders
STAMP_AHEAD_TICKS = 1     # a sample is stamped with the newest tick seen + 1 (docstring)
SETTLE_S = 0.1            # simulated time after the round before the checks
APPROACH_MPS = 0.25       # approach to the table (the impact experiment: no bounce to 1 m/s)
PRESS_N = 10.0
PRESS_TOLERANCE_N = 0.5
PRESS_TICKS = 20
RUN_TIMEOUT_S = 15.0      # wall time a wait for simulated time may take
RECOVERY_TIMEOUT_S = 20.0
RECOVER_AGAIN_S = 5.0     # call /safety/recover again when still asked to after this
RECOVER_SERVICE = '/safety/recover'

# topic -> (message type, its readers: the graph's and the test's own)
TOPICS = {
    # both servos, force_sensor, dynamics; the Observer, the Attacker's trigger
    '/joint_states': (JointState, 6),
    '/finger_sensor/raw': (WrenchStamped, 2),     # force_sensor; the Attacker's template
    '/force_sensor/wrench': (WrenchStamped, 3),   # both servos; the Observer
    '/dynamics/coefficients': (DynamicCoefficients, 3),
    '/position_servo/torque': (JointState, 2),    # puma_sim; the Observer
    '/orientation_servo/torque': (JointState, 2),
    '/task_spec': (TaskSpec, 1),                  # dynamics
}


#: The torque rounds repeated on the PUMA with its motors (config/cosmos_mujoco.yaml): the
#: same hostile torques on the wrist's rotor inertias instead of the bare links.
MUJOCO_ROUNDS = [(topic, kind) for topic in ('/position_servo/torque',
                                             '/orientation_servo/torque')
                 for kind in ('huge', 'random')]


#: The floods repeated with every composable node in one process (`--compose all`: the
#: simulator, the sensor, the dynamics node and the servos on one executor's thread): a
#: flood of specifications at the dynamics node and of joint states at every node must
#: not starve the servos' callbacks in the same executor (issue 32: no stall reaches the
#: loop). The task commander is not composable: it always runs in a process of its own.
COMPOSED_ROUNDS = [('/task_spec', 'flood'), ('/joint_states', 'flood')]


def _rounds():
    for topic, (msg_type, _) in TOPICS.items():
        for kind in HOSTILE_KINDS:
            marks = ()
            if not HostileSample.applies(msg_type, kind):
                marks = pytest.mark.skip(reason=f'{kind} does not apply to '
                                         f'{msg_type.__name__}')
            yield pytest.param(topic, kind, 'pybullet', marks=marks,
                               id=f'{topic.strip("/").replace("/", ".")}-{kind}')
    for layout, rounds in (('mujoco', MUJOCO_ROUNDS), ('composed', COMPOSED_ROUNDS)):
        for topic, kind in rounds:
            yield pytest.param(topic, kind, layout,
                               id=f'{layout}-{topic.strip("/").replace("/", ".")}-{kind}')


ROUNDS = list(_rounds())


# ----------------------------------------------------------------------------- the clock

class SimClock:
    """The simulated time of the simulator's own joint states (the test's are left out)."""

    def __init__(self, obs):
        self.obs = obs
        self.seen = 0
        self.state = None

    def latest(self) -> JointState:
        states = self.obs.joint_states
        for i in range(self.seen, len(states)):
            if states[i].header.frame_id != INJECTED:
                self.state = states[i]
        self.seen = len(states)
        return self.state

    def time(self) -> float:
        js = self.latest()
        return -1.0 if js is None else stamp_to_ns(js.header.stamp) * 1e-9

    def tick(self) -> int:
        return int(round(self.time() / PERIOD))

    def run_for(self, seconds: float, graph, timeout: float = RUN_TIMEOUT_S) -> None:
        self.obs.drain()
        self.run_until(self.time() + seconds, graph, timeout)

    def run_until(self, target: float, graph, timeout: float = RUN_TIMEOUT_S) -> None:
        """Spin until the simulated time is ``target`` (s) or later."""
        self.obs.spin_until(lambda: self.time() >= target - 1e-9, timeout,
                            f'sim time {target:.3f} s', graph)


class RealObserver:
    """The Observer for test_safety.assert_under_control: real states, bounded waits."""

    def __init__(self, obs, clock: SimClock):
        self._obs, self._clock = obs, clock

    def __getattr__(self, name):
        return getattr(self._obs, name)

    def run_for(self, seconds: float, graph, timeout: float = RUN_TIMEOUT_S) -> None:
        self._clock.run_for(seconds, graph, timeout)

    def tip_pose(self, js=None):
        return self._obs.tip_pose(js or self._clock.latest())


def safety_value(status, key: str) -> str:
    return next((kv.value for kv in status.values if kv.key == key), '')


# ----------------------------------------------------------------------------- the attacker

class Attacker:
    """A publisher on one topic of the graph, and the topic's latest valid sample."""

    def __init__(self, obs, graph, clock: SimClock, topic: str, kind: str):
        self.obs, self.graph, self.clock, self.topic = obs, graph, clock, topic
        self.msg_type, readers = TOPICS[topic]
        self.begin(kind)
        self.pub = obs.node.create_publisher(self.msg_type, topic,
                                             TASK_QOS if topic == '/task_spec' else RELAY_QOS)
        self.raw = None
        self.subs = []
        if topic == '/finger_sensor/raw':
            # the simulator's own reading, the template (the Observer does not record it)
            self.subs.append(obs.node.create_subscription(WrenchStamped, topic, self._on_raw,
                                                          RELAY_QOS))
        self.readers = readers
        # samples go out from this callback, stamped with the tick that has just arrived
        self.subs.append(obs.node.create_subscription(JointState, '/joint_states',
                                                      self._on_state, RELAY_QOS))

    def close(self) -> None:
        """Remove the publisher and subscriptions: the next topic's attacker takes the graph."""
        for sub in self.subs:
            self.obs.node.destroy_subscription(sub)
        self.obs.node.destroy_publisher(self.pub)
        self.subs = []

    def begin(self, kind: str) -> None:
        """Start a round of ``kind``: its own random numbers, nothing sent yet."""
        self.kind = kind
        self.rng = random.Random(zlib.crc32(f'{self.topic} {kind}'.encode()))
        self.sent = 0
        self.first_tick = None
        self.seen_ticks = []      # the tick last seen when each sample (burst) went out
        self.pending, self.pending_kind = 0, None
        self.ticks = []

    def _on_raw(self, msg) -> None:
        if msg.header.frame_id != INJECTED:
            self.raw = msg

    def wait_matched(self) -> None:
        self.obs.spin_until(lambda: self.pub.get_subscription_count() >= self.readers,
                            RUN_TIMEOUT_S, f'{self.readers} readers of {self.topic}',
                            self.graph)
        if self.topic == '/finger_sensor/raw':
            self.obs.spin_until(lambda: self.raw is not None, RUN_TIMEOUT_S,
                                'a finger reading', self.graph)

    def template(self):
        """Return the topic's latest sample from the graph (/task_spec: hold the pose)."""
        obs = self.obs
        if self.topic == '/task_spec':
            p, R = obs.tip_pose(self.clock.latest())
            return motion_spec(p, R)
        if self.topic == '/joint_states':
            return self.clock.latest()
        if self.topic == '/finger_sensor/raw':
            return self.raw
        records = {'/force_sensor/wrench': obs.wrench,
                   '/dynamics/coefficients': obs.coefficients}.get(self.topic)
        if records is None:
            records = obs.torques[self.topic]
        return next(m for m in reversed(records) if m.header.frame_id != INJECTED)

    def now_ns(self, tick: int) -> int:
        """Return "now" on the topic's clock: t_k (or the wall clock for /task_spec)."""
        if self.topic == '/task_spec':
            return time.time_ns()
        return tick * DEFAULT_PERIOD_NS

    def _on_state(self, msg: JointState) -> None:
        """Publish a pending sample the moment the simulator's state of a tick arrives."""
        if self.pending <= 0 or msg.header.frame_id == INJECTED:
            return
        seen = int(round(stamp_to_ns(msg.header.stamp) / DEFAULT_PERIOD_NS))
        tick = seen + STAMP_AHEAD_TICKS
        self.ticks.append(tick)
        if self.first_tick is None:
            self.first_tick = seen
        self.seen_ticks.append(seen)
        self.pub.publish(HostileSample.make(self.pending_kind, self.template(),
                                            self.now_ns(tick), self.rng, frame_id=INJECTED))
        self.pending -= 1
        self.sent += 1

    def publish_next(self, kind: str) -> None:
        """Publish one sample at the next state of the simulator (bounded wait)."""
        self.pending_kind, self.pending = kind, 1
        self.obs.spin_until(lambda: self.pending == 0, RUN_TIMEOUT_S,
                            f'a joint state to answer with a {kind} sample', self.graph)

    def run(self) -> str:
        """Run the round (module docstring, 2); return what was sent."""
        if self.kind in STAMP_KINDS:
            self.publish_next(self.kind)
            return f'1 sample stamped {PAST_S if self.kind == "past" else FUTURE_S:g} s ' \
                   f'{"before" if self.kind == "past" else "after"} now'
        if self.kind == 'future_burst':
            return self.burst()
        if self.kind != 'flood':
            for _ in range(SAMPLES):
                self.publish_next(self.kind)
                # the next one SAMPLE_EVERY_S after this one's tick (not after the newest
                # state this process has taken by now: that would add its lag every time)
                self.clock.run_until(self.seen_ticks[-1] * PERIOD + SAMPLE_EVERY_S, self.graph)
            return f'{self.sent} samples'
        return self.flood()

    def burst(self) -> str:
        """Publish the future_burst copies at BURST_RATE_HZ for BURST_S (docstring, 2)."""
        start = time.monotonic()
        executor = self.obs.executor
        states = len(self.obs.safety_states)
        for i in range(int(BURST_RATE_HZ * BURST_S)):
            due = start + i / BURST_RATE_HZ
            # a /safety/state sample (the hold starts or ends) makes the readers re-arm
            # their inputs: the next copy goes out at once, into that moment
            while time.monotonic() < due and len(self.obs.safety_states) == states:
                executor.spin_once(timeout_sec=max(0.0, min(due - time.monotonic(), 5e-4)))
            states = len(self.obs.safety_states)
            seen = self.clock.tick()
            if self.first_tick is None:
                self.first_tick = seen
            self.seen_ticks.append(seen)
            msg = HostileSample.make('future_burst', self.template(),
                                     self.now_ns(seen + STAMP_AHEAD_TICKS), self.rng,
                                     frame_id=INJECTED)
            self.ticks.append(int(round(stamp_to_ns(msg.header.stamp) / DEFAULT_PERIOD_NS)))
            self.pub.publish(msg)
            self.sent += 1
        self.graph.check_alive()
        rate = self.sent / (time.monotonic() - start)
        return f'{self.sent} far-future copies in {BURST_S:g} s ({rate:.0f}/s)'

    def flood(self) -> str:
        start = time.monotonic()
        end = start + FLOOD_S
        executor = self.obs.executor
        while time.monotonic() < end:
            self.graph.check_alive()
            template = self.template()
            seen = self.clock.tick()
            if self.first_tick is None:
                self.first_tick = seen
            self.seen_ticks.append(seen)
            self.ticks.append(seen + STAMP_AHEAD_TICKS)
            msg = HostileSample.make('flood', template, self.now_ns(seen + STAMP_AHEAD_TICKS),
                                     self.rng, frame_id=INJECTED)
            for i in range(FLOOD_BURST):
                if self.topic == '/task_spec':
                    msg.header.stamp.nanosec = (msg.header.stamp.nanosec + 1) % 1_000_000_000
                self.pub.publish(msg)
            self.sent += FLOOD_BURST
            for _ in range(FLOOD_BURST):
                executor.spin_once(timeout_sec=0.0)
        rate = self.sent / (time.monotonic() - start)
        return f'{self.sent} samples in {FLOOD_S:g} s ({rate:.0f}/s)'


# ----------------------------------------------------------------------------- the steps

def press_table(obs, graph, clock: SimClock) -> None:
    """Approach the table at APPROACH_MPS with eq. 18; wait until the finger presses 10 N."""
    p0, R0 = obs.tip_pose(clock.latest())
    obs.send_task(force_spec(PRESS_N, [0.0, 0.0, -1.0], p0, R0, mode='impact_transition',
                             twist=[0.0, 0.0, -APPROACH_MPS, 0.0, 0.0, 0.0]), graph)

    def pressing() -> bool:
        recent = obs.contact[-PRESS_TICKS:]
        return len(recent) == PRESS_TICKS and all(
            abs(m.wrench.force.z + PRESS_N) < PRESS_TOLERANCE_N for m in recent)
    obs.spin_until(pressing, RUN_TIMEOUT_S, f'finger pressing {PRESS_N} N', graph)
    assert not obs.holding, obs.hold_reason


def reset_with_recovery(obs, graph, clock: SimClock):
    """
    Call /safety/reset until it succeeds; /safety/recover when a refusal asks for it.

    Returns (the reset's message, the refusals in order without repeats, the answers of
    /safety/recover). TimeoutError after RECOVERY_TIMEOUT_S of wall time, with them.
    """
    deadline = time.monotonic() + RECOVERY_TIMEOUT_S
    obs.spin_until(obs.reset_client.service_is_ready, RUN_TIMEOUT_S, 'reset service', graph)
    refusals, recovered = [], []
    recover_client, recover_at = None, -np.inf
    while True:
        future = obs.reset_client.call_async(Trigger.Request())
        obs.spin_until(future.done, RUN_TIMEOUT_S, 'reset answer', graph)
        answer = future.result()
        if answer.success:
            obs.spin_until(lambda: not obs.holding, RUN_TIMEOUT_S, 'running again', graph)
            return answer.message, refusals, recovered
        if not refusals or refusals[-1] != answer.message:
            refusals.append(answer.message)
        if time.monotonic() > deadline:
            raise TimeoutError(f'/safety/reset refused for {RECOVERY_TIMEOUT_S:g} s: '
                               f'{refusals[-3:]}; /safety/recover: {recovered}')
        if RECOVER_SERVICE.lstrip('/') in answer.message and \
                time.monotonic() - recover_at > RECOVER_AGAIN_S:
            if recover_client is None:
                recover_client = obs.node.create_client(Trigger, RECOVER_SERVICE)
            obs.spin_until(recover_client.service_is_ready,
                           max(1.0, deadline - time.monotonic()),
                           f'{RECOVER_SERVICE} (a refusal asks for it)', graph)
            future = recover_client.call_async(Trigger.Request())
            obs.spin_until(future.done, RUN_TIMEOUT_S, 'recover answer', graph)
            recovered.append(f'{future.result().success}: {future.result().message}')
            recover_at = time.monotonic()
        clock.run_for(0.05, graph)      # the hold (or the recovery) steps on


def speed_problem(obs):
    """Return (the largest |qd| / limit and where, a problem or None) over the real states."""
    states = [js for js in obs.joint_states if js.header.frame_id != INJECTED]
    qd = np.array([js.velocity for js in states], dtype=float)
    t = np.array([stamp_to_ns(js.header.stamp) * 1e-9 for js in states])
    if not np.isfinite(qd).all():
        row = int(np.argwhere(~np.isfinite(qd))[0, 0])
        return 'joint speeds not finite', f'joint velocity not finite at t = {t[row]:.3f} s: ' \
            f'{qd[row].tolist()}'
    ratio = np.abs(qd) / VELOCITY_LIMIT
    row, joint = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    text = (f'largest joint speed {JOINTS[joint]} {abs(qd[row, joint]):.3f} rad/s = '
            f'{ratio[row, joint]:.2f} x its limit {VELOCITY_LIMIT[joint]:g} rad/s '
            f'(t = {t[row]:.3f} s)')
    over = ratio > 1.0
    problem = None
    if over.any():
        first = int(np.argwhere(over)[0, 0])
        problem = (f'URDF velocity limit exceeded in {int(over.any(axis=1).sum())} joint '
                   f'states from t = {t[first]:.3f} s on; {text}')
    return text, problem


def torque_fates(obs, topic: str, ticks) -> str:
    """
    Say what the drive did with each hostile torque stamped ``ticks`` (a diagnostic).

    ahead: named on /diagnostics as ahead of the simulator; taken: the torque applied over
    the tick (the effort of the next joint state) differs by more than 1 N m from the sum
    of the servos' own contributions of the tick; else ignored (a repeat, or in the hold).
    """
    real = {}
    for t, records in obs.torques.items():
        for m in records:
            if m.header.frame_id != INJECTED:
                k = int(round(stamp_to_ns(m.header.stamp) / DEFAULT_PERIOD_NS))
                real.setdefault(k, {})[t] = np.asarray(m.effort, dtype=float)
    applied = {}
    for js in obs.joint_states:
        if js.header.frame_id != INJECTED:
            k = int(round(stamp_to_ns(js.header.stamp) / DEFAULT_PERIOD_NS))
            applied[k - 1] = np.asarray(js.effort, dtype=float)
    ahead = sum(1 for s in obs.diagnostics if 'ahead of the simulator' in s.message
                and topic in s.message)
    taken = 0
    for k in ticks:
        parts = real.get(k, {})
        if k in applied and len(parts) == 2:
            expected = np.clip(sum(parts.values()), -MODEL.effortLimit, MODEL.effortLimit)
            taken += bool(np.abs(applied[k] - expected).max() > 1.0)
    return f'{len(ticks)} hostile torques: {taken} taken, {ahead} ahead'


#: how a reason names a sample's stamp: 'stamp of tick K' (the drive), 'stamp T s (tick K)'
STAMP_NAMED = re.compile(r'stamp (?:of tick (\d+)|[\d.]+ s \(tick (\d+)\))')


def hold_problem(topic: str, status, seen_ticks, stamped_ticks=()):
    """
    Return a problem with the hold of /safety/state `status`, or None (docstring, 4).

    A reason that names the stamp of one of the hostile samples (``stamped_ticks``)
    identifies the sample the hold answered; the latch delay is then not judged from the
    tick the test had seen, which lags the graph by however late this process ran (a torque
    sent on seeing tick k reached the drive at tick k + 7 once, and the drive held on it at
    once, naming its stamp).
    """
    reason, tick = status.message, int(safety_value(status, 'tick'))
    named_stamps = {int(a or b) for a, b in STAMP_NAMED.findall(reason)}
    identified = bool(named_stamps & set(stamped_ticks))
    before = [k for k in seen_ticks if k <= tick]
    if not before:
        return f'the hold latched at tick {tick}, before any hostile sample: {reason!r}'
    latest = max(before)
    named = topic.lstrip('/') in reason or (
        re.search(r'\bjoint[1-6]\b', reason) and 'limit' in reason)
    problems = []
    if not named:
        problems.append(f'the hold reason does not name {topic}: {reason!r}')
    if tick > latest + LATCH_TICKS and not identified:
        problems.append(f'the hold latched at tick {tick}, {tick - latest} ticks after the '
                        f'latest hostile sample before it (tick {latest}; limit {LATCH_TICKS})')
    return '; '.join(problems) or None


# ----------------------------------------------------------------------------- the rounds

class Rounds:
    """
    The graph of the rounds on one plant, one graph at a time (module docstring, 0).

    round_graph(topic, backend) returns (graph, obs, clock, attacker, problem): a fresh graph
    for a new backend or after a failed round, else the backend's graph brought back to its
    start (problem: why that failed, then the graph is a fresh one), with the attacker moved
    to ``topic`` when it changes. failed() marks the round that fails; stop() ends the graph
    (the fixture's finalizer).
    """

    def __init__(self, tmp_path_factory):
        self.tmp_path_factory = tmp_path_factory
        self.key = None
        self.graph = self.obs = self.clock = self.attacker = None
        self.start_q = None
        self.back_s = 0.0
        self.ok = False
        self.started = 0        # graphs started
        self.on_graph = 0       # rounds run on the graph in use

    def stop(self) -> None:
        if self.graph is not None:
            self.obs.destroy()
            self.graph.stop()
        self.key, self.graph, self.obs, self.ok = None, None, None, False

    def failed(self) -> None:
        self.ok = False

    def _start(self, topic: str, backend: str) -> None:
        self.stop()
        name = f'{backend}-{topic.strip("/").replace("/", ".")}'
        self.graph, self.obs = start_graph(
            str(self.tmp_path_factory.mktemp(f'hostile-{name}')), name=f'hostile{self.started}',
            params_files=MUJOCO_FILES if backend == 'mujoco' else (),
            compose=['all'] if backend == 'composed' else ())
        self.started += 1
        self.on_graph = 0
        self.key = (backend, topic)
        self.clock = SimClock(self.obs)
        self.start_q = np.asarray(self.clock.latest().position, dtype=float)
        self.attacker = Attacker(self.obs, self.graph, self.clock, topic, 'none')

    def back_to_start(self) -> None:
        """Bring the graph back to the state it started in (module docstring, 0)."""
        clock = self.clock
        s_start = clock.time()
        back_to_start(self.graph, self.obs, self.start_q, latest=clock.latest,
                      timeout=RUN_TIMEOUT_S)
        clock.seen, clock.state = 0, None       # the records were emptied
        self.back_s = clock.time() - s_start

    def round_graph(self, topic: str, backend: str):
        problem = None
        if self.ok and self.key[0] == backend:
            try:
                self.back_to_start()
            except (AssertionError, TimeoutError, RuntimeError, ValueError) as err:
                problem = (f'the graph of the round before could not be brought back to its '
                           f'start: {type(err).__name__}: {str(err)[:1500]}')
                self.ok = False
        if not (self.ok and self.key[0] == backend):
            self._start(topic, backend)
        elif self.key[1] != topic:
            self.attacker.close()
            self.attacker = Attacker(self.obs, self.graph, self.clock, topic, 'none')
            self.key = (backend, topic)
        self.ok = True
        self.on_graph += 1
        return self.graph, self.obs, self.clock, self.attacker, problem


@pytest.fixture(scope='module')
def rounds(ros, tmp_path_factory):
    """Yield the rounds' graphs (Rounds): always stopped after the module's last round."""
    shared = Rounds(tmp_path_factory)
    yield shared
    shared.stop()


@pytest.mark.parametrize('topic,kind,backend', ROUNDS)
def test_hostile_round(rounds, topic, kind, backend):
    try:
        hostile_round(rounds, topic, kind, backend)
    except BaseException:
        rounds.failed()         # the next round on this topic starts a fresh graph
        raise


def hostile_round(rounds, topic, kind, backend):
    t_start = time.monotonic()
    graph, obs, clock, attacker, reset_problem = rounds.round_graph(topic, backend)
    t_press, s_press = time.monotonic(), clock.time()
    attacker.begin(kind)
    press_table(obs, graph, clock)
    attacker.wait_matched()
    t_round, s_round = time.monotonic(), clock.time()
    n_states = len(obs.safety_states)
    problems, notes = [reset_problem] if reset_problem else [], []

    def phase(name, step):
        try:
            return step()
        except (AssertionError, TimeoutError, RuntimeError, ValueError) as err:
            problems.append(f'{name}: {type(err).__name__}: {str(err)[:1500]}')
            return None

    sent = phase('round', lambda: (attacker.run(), clock.run_for(SETTLE_S, graph))[0])
    notes.append(f'graph {rounds.started}, its round {rounds.on_graph}'
                 + (f' (back to start in {rounds.back_s:.2f} s sim)' if rounds.on_graph > 1
                    else '') + f'; sent {sent}')
    t_checks, s_checks = time.monotonic(), clock.time()
    alive = phase('processes', lambda: graph.check_alive() or True)
    holds = [s for s in obs.safety_states[n_states:] if safety_value(s, 'state') == 'hold']
    if holds:
        tick = int(safety_value(holds[0], 'tick'))
        latest = max([k for k in attacker.seen_ticks if k <= tick], default=-1)
        notes.append(f'hold at tick {tick} (hostile samples from tick {attacker.first_tick}, '
                     f'the latest before the hold at {latest}): {holds[0].message!r}')
        problem = hold_problem(topic, holds[0], attacker.seen_ticks, attacker.ticks)
        if problem:
            problems.append(f'hold: {problem}')
    else:
        notes.append('no hold')
    if alive:
        result = phase('recovery', lambda: reset_with_recovery(obs, graph, clock))
        if result is not None:
            message, refusals, recovered = result
            notes.append(f'reset: {message!r}' + (f' after refusals {refusals}' if refusals
                                                  else '')
                         + (f'; /safety/recover: {recovered}' if recovered else ''))
            phase('control', lambda: assert_under_control(RealObserver(obs, clock), graph))
    if topic.endswith('/torque') and kind != 'flood':
        notes.append(torque_fates(obs, topic, attacker.ticks))
    text, problem = speed_problem(obs)
    notes.append(text)
    wrist = max(abs(js.velocity[5]) for js in obs.joint_states if js.header.frame_id != INJECTED)
    notes.append(f'joint6 at most {wrist:.3f} rad/s (limit {VELOCITY_LIMIT[5]:g})')
    if problem:
        problems.append(f'speed: {problem}')
    phase('torques', lambda: assert_torques_safe(obs))
    t_end, s_end = time.monotonic(), clock.time()
    notes.append(f'wall (sim): start {t_press - t_start:.1f} s, press {t_round - t_press:.1f} '
                 f'({s_round - s_press:.2f}) s, round {t_checks - t_round:.1f} '
                 f'({s_checks - s_round:.2f}) s, checks {t_end - t_checks:.1f} '
                 f'({s_end - s_checks:.2f}) s')
    summary = f'{backend} {topic} {kind}: ' + ' | '.join(notes)
    print('\nROUND ' + summary)
    assert not problems, summary + '\n' + '\n'.join(f'- {p}' for p in problems)


# ----------------------------------------------------------------------------- the samples

def _templates():
    js = JointState(name=list(JOINTS), position=[0.1] * 6, velocity=[0.0] * 6,
                    effort=[1.0] * 6)
    torque = JointState(name=list(JOINTS), effort=[1.0] * 6)
    wrench = WrenchStamped()
    wrench.wrench.force.z = 10.0
    coeffs = DynamicCoefficients(n=6, q=[0.1] * 6, j0=[0.5] * 36, lambda0=[1.0] * 36,
                                 b_tilde=[0.01] * 90, c_tilde=[0.01] * 36, g=[2.0] * 6)
    return {'joint_state': js, 'torque': torque, 'wrench': wrench, 'coefficients': coeffs,
            'task_spec': motion_spec([0.5, 0.0, 0.3], np.eye(3))}


@pytest.mark.parametrize('kind', HOSTILE_KINDS)
@pytest.mark.parametrize('name', ['joint_state', 'torque', 'wrench', 'coefficients',
                                  'task_spec'])
def test_hostile_samples_are_what_the_rounds_say(name, kind):
    """Each hostile sample is of the kind its round names (no graph)."""
    template = _templates()[name]
    if not HostileSample.applies(type(template), kind):
        pytest.skip(f'{kind} does not apply to {type(template).__name__}')
    rng = random.Random(3)
    now = 2_000_000_000
    for _ in range(20):
        msg = HostileSample.make(kind, template, now, rng, frame_id=INJECTED)
        if kind == 'garbage':
            assert isinstance(msg, bytes)
            try:        # mostly not a message at all; when it is one, it differs
                assert deserialize_message(msg, type(template)) != template
            except Exception:   # noqa: BLE001 - what a deserializer makes of garbage
                pass
            continue
        assert type(msg) is type(template) and msg.header.frame_id == INJECTED
        stamp = stamp_to_ns(msg.header.stamp)
        if kind == 'future_burst':
            assert stamp in (BURST_FAR_SEC * 10 ** 9, now + int(BURST_AHEAD_S * 1e9))
        else:
            assert stamp == {'past': now - int(PAST_S * 1e9),
                             'future': now + int(FUTURE_S * 1e9)}.get(kind, now)
        values = _float_values(msg)
        if kind in ('nan', 'inf'):
            assert (np.isnan(values) if kind == 'nan' else np.isinf(values)).any()
        elif kind in ('huge', 'random'):
            assert np.isfinite(values).all()
            if kind == 'huge':
                assert np.abs(values).max() >= 1e6
        if kind in ('past', 'future', 'future_burst', 'flood', 'random') and \
                isinstance(msg, JointState):
            _assert_plausible(msg)      # valid values: only the stamp (or nothing) is wrong
        if kind in ('past', 'future', 'future_burst', 'flood'):
            msg.header = template.header
            assert msg == template
    assert _float_values(template).size > 0      # the template is unchanged


def _assert_plausible(msg: JointState) -> None:
    """Check the arm's names and 6 finite values per array within the URDF's limits."""
    assert list(msg.name) == list(JOINTS)
    limits = {'position': (MODEL.lowerPositionLimit, MODEL.upperPositionLimit),
              'velocity': (-VELOCITY_LIMIT, VELOCITY_LIMIT),
              'effort': (-MODEL.effortLimit, MODEL.effortLimit)}
    for field, (lo, hi) in limits.items():
        values = np.asarray(getattr(msg, field), dtype=float)
        if values.size:
            assert values.shape == (6,) and np.isfinite(values).all()
            assert (lo <= values).all() and (values <= hi).all(), (field, values)


def _float_values(msg) -> np.ndarray:
    """Every float of a message (arrays and nested fields), flattened."""
    out = []

    def walk(m):
        for field in m.get_fields_and_field_types():
            value = getattr(m, field)
            if field == 'header':
                continue
            if isinstance(value, float):
                out.append(value)
            elif hasattr(value, 'get_fields_and_field_types'):
                walk(value)
            elif hasattr(value, '__len__') and not isinstance(value, (str, bytes)):
                out.extend(float(v) for v in value if isinstance(v, float))
    walk(msg)
    return np.asarray(out, dtype=float)
