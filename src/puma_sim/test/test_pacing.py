"""
The simulator's wall-clock rules (puma_sim.pacing) on a real Drive, with made-up wall times.

A frozen arm (q, qd fixed) as in test_drive; the wall time is a number the test advances.
"""

from conftest import ROBOT
from cosmos_control.safety import HoldController
from cosmos_nodes.wire import JointStateWriter
import numpy as np
from puma_sim.drive import ArmDynamics, Drive
from puma_sim.pacing import latch_hold, missing_mask, Pacer, read_contribution, \
    realtime_counts, WAITING_REPORT_S
from puma_sim.plant import urdf_effort_limits
import pytest

POS, ORI = '/position_servo/torque', '/orientation_servo/torque'
NAMES = list(ROBOT.arm_joints)
PEAK = urdf_effort_limits(ROBOT.urdf_path, ROBOT.arm_joints)
Q, REST = np.array(ROBOT.home_q), np.zeros(6)
RESEND = 0.02       # s, resend_period_s


@pytest.fixture
def make_drive(model):
    def factory(lockstep=True):
        return Drive([POS, ORI], NAMES, model.arm.lowerPositionLimit,
                     model.arm.upperPositionLimit, PEAK, PEAK / 0.01, 0.005,
                     HoldController(model.arm, 0.05), lockstep=lockstep,
                     contribution_timeout_ticks=4, max_bad_samples=5, saturation_hold_s=0.2,
                     joint_limit_margin_rad=0.1, lockstep_timeout_s=2.0,
                     dynamics=ArmDynamics(model.arm), velocity_limits=np.full(6, 1e9),
                     recovery_speed_rps=0.2)
    return factory


def answer(drive, *topics):
    for topic in topics:
        drive.contribution(topic, drive.tick, NAMES, np.zeros(6))


def step(drive, pacer, now):
    """One lockstep tick as the node steps it: command, step, progress."""
    drive.command(Q, REST)
    drive.stepped(Q, REST)
    pacer.progressed(now)


def test_tick_0_waits_and_says_so_once_a_second(make_drive):
    drive = make_drive()
    pacer = Pacer(drive, RESEND, 200.0, now=100.0)
    watch = pacer.watchdog(100.5)
    assert watch.waiting is None and watch.stalled is None
    assert watch.resend         # never sent yet: the tick is (re)published
    pacer.sent(100.5)
    watch = pacer.watchdog(100.0 + WAITING_REPORT_S + 0.01)
    assert watch.waiting == [POS, ORI] and watch.resend
    # the report moves the next one a second on
    assert pacer.watchdog(101.5).waiting is None
    answer(drive, POS)
    assert pacer.watchdog(102.1).waiting == [ORI]
    assert not drive.holding    # tick 0 never stalls: the nodes may still be loading


def test_a_stalled_lockstep_latches_the_hold_and_stops_the_resends(make_drive):
    drive = make_drive()
    pacer = Pacer(drive, RESEND, 200.0, now=0.0)
    answer(drive, POS, ORI)
    step(drive, pacer, now=1.0)
    pacer.sent(1.0)
    watch = pacer.watchdog(1.01)
    assert watch.stalled is None and not watch.resend      # sent 10 ms ago
    assert pacer.watchdog(1.03).resend                     # unanswered for 30 ms
    answer(drive, POS)
    assert pacer.watchdog(2.9).stalled is None             # 1.9 s < lockstep_timeout_s
    watch = pacer.watchdog(3.1)
    assert watch.stalled.startswith(f"lockstep: no contribution from ['{ORI}'] for tick 1")
    assert drive.holding and not watch.resend              # the hold steps on its own
    assert pacer.watchdog(9.0).stalled is None             # latched once


def test_real_time_waits_for_every_contribution_at_tick_0(make_drive):
    drive = make_drive(lockstep=False)
    pacer = Pacer(drive, RESEND, 200.0, now=0.0)
    assert pacer.realtime_waits()
    answer(drive, POS)
    assert pacer.realtime_waits()
    answer(drive, ORI)
    assert not pacer.realtime_waits()
    held = make_drive(lockstep=False)
    held.request_hold('task_commander: test')
    assert not Pacer(held, RESEND, 200.0, now=0.0).realtime_waits()   # the hold steps


def test_the_counts_come_once_a_simulated_second(make_drive):
    drive = make_drive(lockstep=False)
    pacer = Pacer(drive, RESEND, 200.0, now=0.0)
    answer(drive, POS, ORI)
    due = []
    for k in range(1, 401):
        if k % 3 == 0:
            answer(drive, POS)      # ORI's stays at tick 0... until it is stale: hold
        step(drive, pacer, now=k * 0.005)
        if pacer.counts_due():
            due.append(drive.tick)
    assert due == [200, 400]
    counts = realtime_counts(drive)
    assert counts['realtime_ticks'] == 400
    assert set(counts) == {'realtime_ticks', f'late_ticks {POS}', f'late_ticks {ORI}'}
    assert counts[f'late_ticks {ORI}'] > counts[f'late_ticks {POS}'] > 0


def test_latch_hold_reports_the_start_or_the_recovery_it_ends(make_drive, model):
    drive = make_drive()
    assert latch_hold(drive, 'exception in a callback: boom') == (
        'exception in a callback: boom', None)
    assert latch_hold(drive, 'shutting down') == (None, None)      # already holding
    assert drive.reason == 'exception in a callback: boom'
    requested = make_drive()
    assert latch_hold(requested, 'dynamics: lost', request=True) == ('dynamics: lost', None)
    assert requested.last_request == (0, 'dynamics: lost')
    # holding with a recovery running: a new hold request ends it (aborted)
    q = Q.copy()
    q[4] = model.arm.upperPositionLimit[4] - 0.05     # joint 5 inside its 0.1 rad margin
    assert requested.recover(q, REST).started
    started, ended = latch_hold(requested, 'task_commander: again', request=True)
    assert started is None and ended.startswith('recovery aborted')
    assert requested.recovery_state == 'aborted'


def test_missing_mask_has_a_bit_per_missing_source(make_drive):
    drive = make_drive()
    assert missing_mask(drive) == 0b11
    answer(drive, ORI)
    assert missing_mask(drive) == 0b01
    answer(drive, POS)
    assert missing_mask(drive) == 0
    drive.command(Q, REST)
    drive.stepped(Q, REST)
    assert missing_mask(drive) == 0b11        # the next tick lacks both again


def test_a_contribution_unreadable_or_refused_by_its_size_is_a_bad_sample(make_drive):
    period_ns = 5_000_000
    data = JointStateWriter(NAMES).write(7 * period_ns, effort=[1.0] * 6)
    names, effort, tick = read_contribution(data, period_ns, 3)
    assert (names, effort.tolist(), tick) == (tuple(NAMES), [1.0] * 6, 7)
    problem = f'{POS}: {len(data)} bytes, beyond the limit of 100 bytes'
    names, effort, tick = read_contribution(data, period_ns, 3, problem)
    assert (names, effort.size, tick) == ((f'(unreadable: {problem})',), 0, 3)
    assert read_contribution(b'\x00\x01\x00\x00\x07', period_ns, 3)[0][0].startswith(
        '(unreadable: 5 bytes that are not a sensor_msgs/JointState')
    # the drive drops it as a bad contribution, naming why
    drive = make_drive()
    decision = drive.contribution(POS, 0, *read_contribution(data, period_ns, 0, problem)[:2])
    assert decision.dropped is not None and problem in decision.dropped
