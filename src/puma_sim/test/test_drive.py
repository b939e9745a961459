"""
The drive's safety rule (puma_sim.drive.Drive) without ROS: latch, guard, rules, reset.

Each test drives a Drive as puma_sim_node does (contributions as arrays and ticks, one
command and one step per tick) with the node's parameter defaults (README, 'Safety: the
safe hold') and the real safe hold (cosmos_control.safety.HoldController on the robot
description's URDF); the reasons are the texts the node publishes on /safety/state.

Most tests hold the arm's state still while the drive commands torques (a frozen plant);
those give the drive velocity limits it cannot reach (FROZEN), since a torque on a still
arm is, to the velocity watch, a torque that accelerates it. The velocity and recovery tests
move the arm: ``Plant`` integrates the Pinocchio model (forward dynamics, ABA) over each
tick, and the recorded ticks of data/recorded_ticks.npz replay the demo's own contact runs.
"""

import os

from conftest import ROBOT
from cosmos_control.safety import HoldController
import numpy as np
import pinocchio as pin
from puma_sim.drive import (ArmDynamics, ContributionDecision, Drive, OUTWARD_MIN_SPEED,
                            RECOVERY_HYSTERESIS_RAD, RECOVERY_SPEED_TOLERANCE,
                            RESET_MAX_SPEED)
from puma_sim.plant import urdf_effort_limits
import pytest

POS, ORI = '/position_servo/torque', '/orientation_servo/torque'
NAMES = list(ROBOT.arm_joints)
PERIOD = 0.005                                  # s, 200 Hz
T_D = 0.05                                      # s, hold_time_constant_s
PEAK = urdf_effort_limits(ROBOT.urdf_path, ROBOT.arm_joints)
RATE = PEAK / 0.01                              # the default torque_rate_limit
STEP = RATE * PERIOD                            # largest change of a torque per tick
DEFAULTS = {'contribution_timeout_ticks': 4, 'max_bad_samples': 5, 'saturation_hold_s': 0.2,
            'joint_limit_margin_rad': 0.1, 'lockstep_timeout_s': 2.0,
            'recovery_speed_rps': 0.2}
Q = np.array(ROBOT.home_q)
REST = np.zeros(6)
#: velocity limits a frozen plant never meets (the tests of the other rules)
FROZEN = {'velocity_limits': np.full(6, 1e9)}
RECORDED = os.path.join(os.path.dirname(__file__), 'data', 'recorded_ticks.npz')


@pytest.fixture
def holder(model):
    return HoldController(model.arm, T_D)


@pytest.fixture
def make_drive(model, holder):
    def factory(lockstep=True, **overrides):
        kwargs = {**DEFAULTS, 'velocity_limits': model.arm.velocityLimit,
                  'dynamics': ArmDynamics(model.arm), 'period_s': PERIOD,
                  'holder': holder, **overrides}
        return Drive([POS, ORI], NAMES, model.arm.lowerPositionLimit,
                     model.arm.upperPositionLimit, PEAK, RATE, lockstep=lockstep, **kwargs)
    return factory


def answer(drive, pos=REST, ori=REST, tick=None):
    """Send both contributions for `tick` (default: the drive's tick)."""
    tick = drive.tick if tick is None else tick
    return (drive.contribution(POS, tick, NAMES, np.asarray(pos, dtype=float)),
            drive.contribution(ORI, tick, NAMES, np.asarray(ori, dtype=float)))


def run(drive, ticks, pos=REST, ori=REST, q=Q, qd=REST):
    """Answer and step `ticks` ticks in lockstep; return the decisions."""
    out = []
    for _ in range(ticks):
        answer(drive, pos, ori)
        assert drive.holding or drive.complete()
        out.append(drive.command(q, qd))
        drive.stepped(q, qd)
    return out


# ---------------------------------------------------------------------- latch
def test_hold_request_latches_with_its_first_reason(make_drive, holder):
    drive = make_drive()
    run(drive, 3)
    assert drive.request_hold('position_servo: wrench lost') == 'position_servo: wrench lost'
    assert drive.request_hold('dynamics: late') is None          # later reasons not kept
    assert drive.hold('shutting down') is False
    assert drive.holding and drive.reason == 'position_servo: wrench lost'
    values = drive.safety_values()
    assert values == {'state': 'hold', 'tick': 3, 'holds': 1, 'saturated_ticks': 0,
                      'rate_limited_ticks': 0, 'recovery': 'none', f'bad_samples {POS}': 0,
                      f'bad_samples {ORI}': 0}
    # while holding, a complete tick's command is not applied: the hold is
    answer(drive, pos=np.full(6, 5.0))
    assert drive.complete()
    decision = drive.command(Q, REST)
    assert decision.hold is None and not decision.warnings
    assert np.allclose(decision.torque, np.clip(holder.torque(Q, REST), -STEP, STEP))


def test_reset_when_not_holding(make_drive):
    drive = make_drive()
    decision = drive.reset(Q, REST)
    assert (decision.success, decision.message, decision.left) == (True, 'not holding', False)


# ---------------------------------------------------------------------- guard
def test_command_is_the_sum_clipped_and_rate_limited(make_drive):
    drive = make_drive(**FROZEN)
    pos, ori = 0.3 * PEAK, 0.5 * PEAK
    decision = run(drive, 1, pos, ori)[0]
    assert np.array_equal(decision.torque, np.minimum(pos + ori, STEP))   # rate limited
    assert drive.counts['rate_limited_ticks'] == 1
    applied = [decision.torque] + [d.torque for d in run(drive, 3, pos, ori)]
    assert np.all(np.abs(np.diff(applied, axis=0)) <= STEP + 1e-12)
    assert np.allclose(applied[-1], pos + ori, rtol=0.0, atol=1e-12)      # reached
    # the sum beyond the peak torques (each contribution within): clipped there
    decision = run(drive, 1, PEAK, PEAK)[0]
    assert np.allclose(decision.torque, PEAK, rtol=0.0, atol=1e-12)
    assert np.all(np.abs(decision.torque) <= PEAK)
    assert decision.warnings == [f'commanded torque saturated at {NAMES}']
    assert not drive.holding


def test_a_guard_refusal_is_held(make_drive, holder):
    """A sum the guard refuses (not finite) latches the hold; the hold is applied instead."""
    drive = make_drive(**FROZEN)
    run(drive, 2, np.full(6, 1.0))
    answer(drive, np.full(6, 1.0), np.full(6, 1.0))
    drive.latest[POS] = (drive.tick, np.full(6, np.inf))     # past the contribution checks
    decision = drive.command(Q, REST)
    assert decision.hold == f'commanded torque rejected: torque = {[np.inf] * 6}: not finite'
    assert drive.holding and drive.reason == decision.hold
    # the torque moves from the last applied (1 N m) towards the hold, limited once
    expected = 1.0 + np.clip(holder.torque(Q, REST) - 1.0, -STEP, STEP)
    assert np.allclose(decision.torque, expected, rtol=0, atol=1e-12)


def test_into_and_out_of_the_hold_within_the_rate_limit(make_drive, holder):
    drive = make_drive(**FROZEN)
    command = np.array([60.0, -150.0, 80.0, -20.0, 15.0, -18.0])    # far from the hold
    run(drive, 10, command)
    hold = holder.torque(Q, REST)
    drive.request_hold('test: hold')
    applied = [command]
    for _ in range(10):
        decision = drive.command(Q, REST)
        drive.stepped(Q, REST)
        applied.append(decision.torque)
    assert np.all(np.abs(np.diff(applied, axis=0)) <= STEP + 1e-9)
    assert np.allclose(applied[1], command + np.clip(hold - command, -STEP, STEP))
    assert np.allclose(applied[-1], hold)
    # reset (5 ticks after the request): back to the command, within the rate again
    answer(drive, command)
    assert drive.reset(Q, REST).left
    after = [applied[-1]] + [d.torque for d in run(drive, 10, command)]
    assert np.all(np.abs(np.diff(after, axis=0)) <= STEP + 1e-9)
    assert np.abs(after[1] - after[0]).max() > 0.5 * STEP.min()      # it does move
    assert np.allclose(after[-1], command)


# ---------------------------------------------------------------------- saturation
def test_saturation_for_saturation_hold_s_means_hold(make_drive):
    drive = make_drive(**FROZEN)
    over = np.zeros(6)
    over[0] = PEAK[0]                           # each at the peak: the sum is twice it
    ticks = int(round(0.2 / PERIOD))            # 40 ticks of 5 ms
    decisions = run(drive, ticks - 1, over, over)
    assert decisions[0].warnings == ["commanded torque saturated at ['joint1']"]
    assert all(not d.warnings and d.hold is None for d in decisions[1:])
    assert not drive.holding and drive.counts['saturated_ticks'] == ticks - 1
    decision = run(drive, 1, over, over)[0]
    assert decision.hold == (f'commanded torque saturated for {ticks} ticks in a row '
                             "(joints ['joint1'] at their peak torques)")
    assert drive.reason == decision.hold


def test_an_unsaturated_tick_ends_the_run(make_drive):
    drive = make_drive(**FROZEN)
    over = np.zeros(6)
    over[0] = PEAK[0]
    run(drive, 30, over, over)
    run(drive, 1, np.zeros(6))      # rate limited on the way down: not clipped
    assert drive.saturated_run == 0
    decisions = run(drive, 39, over, over)
    assert decisions[0].warnings == ["commanded torque saturated at ['joint1']"]
    assert not drive.holding
    assert run(drive, 1, over, over)[0].hold is not None


# ---------------------------------------------------------------------- joint limits
@pytest.mark.parametrize('joint', [1, 4])
def test_joint_limit_braking_distance(make_drive, model, joint):
    """Hold when the stopping point under the hold, q + qd T_d, is inside the margin."""
    upper = model.arm.upperPositionLimit[joint]
    lower = model.arm.lowerPositionLimit[joint]

    def state(position, speed):
        q, qd = Q.copy(), np.zeros(6)
        q[joint], qd[joint] = position, speed
        return q, qd

    drive = make_drive()
    # 0.3 rad inside: at 1 rad/s it stops 0.25 rad inside (no hold), at 5 rad/s 0.05 inside
    assert drive.stepped(*state(upper - 0.3, 1.0)) is None
    assert drive.stepped(*state(upper - 0.3, -5.0)) is None        # inward: no hold
    # inside the margin but (nearly) at rest (0.05 rad/s and below) or moving inward: no hold
    assert OUTWARD_MIN_SPEED == 0.05
    assert drive.stepped(*state(upper - 0.05, 0.05)) is None
    assert drive.stepped(*state(upper - 0.05, 0.04)) is None
    assert drive.stepped(*state(lower + 0.05, 0.5)) is None
    assert not drive.holding
    q, qd = state(upper - 0.3, 5.0)
    reason = drive.stepped(q, qd)
    stop = q[joint] + qd[joint] * T_D
    assert reason == (f'{NAMES[joint]} = {q[joint]:.4f} rad moving outward at 5.000 rad/s '
                      f'(the hold stops it near {stop:.4f} rad): within 0.1 rad of its limit '
                      f'{upper:.4f} rad')
    assert drive.holding and drive.reason == reason and drive.tick == 6
    # just above the speed threshold inside the margin: hold
    drive = make_drive()
    assert drive.stepped(*state(upper - 0.05, 0.06)) is not None
    # towards the lower limit, past it
    drive = make_drive()
    q, qd = state(lower + 0.01, -0.5)
    reason = drive.stepped(q, qd)
    assert reason is not None and f'{NAMES[joint]} = {q[joint]:.4f} rad' in reason
    assert reason.endswith(f'within 0.1 rad of its limit {lower:.4f} rad')


# ---------------------------------------------------------------------- contributions
def test_non_finite_and_stale_contributions_mean_hold_at_once(make_drive):
    bad = np.array([np.nan, 0, 0, 0, 0, 0])
    drive = make_drive()
    decision = drive.contribution(POS, 0, NAMES, bad)
    assert decision == ContributionDecision(
        False, f'effort = {bad.tolist()}: not finite', 1,
        f'{POS}: effort = {bad.tolist()}: not finite')
    assert drive.holding and drive.latest[POS] is None
    assert drive.safety_values()[f'bad_samples {POS}'] == 1

    drive = make_drive()
    run(drive, 10)
    decision = drive.contribution(POS, 5, NAMES, REST)
    assert decision.dropped == 'stamp of tick 5 goes backwards (last accepted tick 9)'
    assert decision.hold == f'{POS}: {decision.dropped}'

    drive = make_drive()
    for _ in range(10):
        drive.stepped(Q, REST)
    decision = drive.contribution(POS, 5, NAMES, REST)
    assert decision.dropped == 'stamp of tick 5 is stale: more than 4 ticks before 10'
    assert decision.hold == f'{POS}: {decision.dropped}'
    assert drive.contribution(ORI, 6, NAMES, REST).taken      # 4 ticks old: fresh


def test_bad_contributions_are_dropped_counted_and_hold_after_five(make_drive):
    drive = make_drive()
    run(drive, 2)
    wrong = ['a', 'b', 'c', 'd', 'e', 'f']
    problems = [
        (drive.contribution(POS, 2, wrong, REST), f'name = {wrong}: expected {NAMES}'),
        (drive.contribution(POS, 2, NAMES, np.zeros(5)), 'effort has 5 values: expected 6'),
        (drive.contribution(POS, 3, NAMES, REST),
         'stamp of tick 3 is ahead of the simulator (tick 2): not the answer to a '
         '/joint_states of this simulator (a second publisher on /joint_states or on the '
         'contribution topic)'),
    ]
    for decision, text in problems:
        assert (decision.taken, decision.dropped, decision.hold) == (False, text, None)
    assert drive.monitors[POS].consecutive == 3 and not drive.holding
    assert drive.contribution(POS, 2, NAMES, REST).taken       # a good one ends the run
    assert drive.monitors[POS].consecutive == 0
    for i in range(4):
        decision = drive.contribution(POS, 2, wrong, REST)
        assert decision.hold is None and decision.dropped_total == 4 + i
    decision = drive.contribution(POS, 2, wrong, REST)
    assert decision.dropped_total == 8
    assert decision.hold == (f'{POS}: 5 bad or missing samples in a row (limit 5), last: '
                             f'name = {wrong}: expected {NAMES}')
    assert drive.safety_values()[f'bad_samples {POS}'] == 8


def test_repeats_lockstep_and_real_time(make_drive):
    drive = make_drive()
    assert drive.contribution(POS, 0, NAMES, np.ones(6)).taken
    repeat = drive.contribution(POS, 0, NAMES, np.full(6, 2.0))     # a re-sent tick
    assert repeat == ContributionDecision(False)
    assert np.array_equal(drive.latest[POS][1], np.ones(6))
    assert drive.missing() == [ORI] and drive.unheard() == [ORI] and not drive.complete()
    drive = make_drive(lockstep=False)
    drive.contribution(POS, 0, NAMES, np.ones(6))
    assert drive.contribution(POS, 0, NAMES, np.full(6, 2.0)).taken
    assert np.array_equal(drive.latest[POS][1], np.full(6, 2.0))


def test_missing_contributions_in_real_time(make_drive):
    drive = make_drive(lockstep=False, **FROZEN)
    drive.contribution(POS, 0, NAMES, np.ones(6))
    decision = drive.command(Q, REST)              # tick 0: the graph may still start
    assert decision.hold is None and np.array_equal(decision.torque, np.ones(6))
    drive.stepped(Q, REST)
    assert drive.command(Q, REST).hold == f'{ORI}: no contribution yet at tick 1'

    drive = make_drive(lockstep=False)
    answer(drive)
    for _ in range(4):
        drive.stepped(Q, REST)
        drive.contribution(POS, drive.tick, NAMES, REST)
        assert drive.command(Q, REST).hold is None          # ORI 1..4 ticks old
    drive.stepped(Q, REST)
    drive.contribution(POS, drive.tick, NAMES, REST)
    assert drive.command(Q, REST).hold == f'{ORI}: no contribution for 5 ticks (limit 4)'


def test_real_time_counts_the_ticks_stepped_with_an_older_torque(make_drive):
    drive = make_drive(lockstep=False, **FROZEN)
    answer(drive)
    drive.command(Q, REST)                          # tick 0: both on time
    drive.stepped(Q, REST)
    drive.contribution(POS, drive.tick, NAMES, REST)
    drive.command(Q, REST)                          # tick 1: ORI's is of tick 0
    drive.stepped(Q, REST)
    drive.command(Q, REST)                          # tick 2: both of tick 1 or older
    assert drive.realtime_ticks == 3
    assert drive.late_ticks == {POS: 1, ORI: 2}
    lock = make_drive()
    run(lock, 3)
    assert lock.realtime_ticks == 0 and lock.late_ticks == {POS: 0, ORI: 0}


def test_lockstep_stall_means_hold(make_drive):
    drive = make_drive()
    assert drive.lockstep_stalled(10.0) is None          # tick 0: start-up, not a stall
    run(drive, 1)
    drive.contribution(POS, 1, NAMES, REST)
    assert drive.lockstep_stalled(2.0) is None
    reason = drive.lockstep_stalled(2.5)
    assert reason == f"lockstep: no contribution from ['{ORI}'] for tick 1 within 2.5 s"
    assert drive.holding and drive.lockstep_stalled(3.0) is None


# ---------------------------------------------------------------------- reset
def held(make_drive, reason='dynamics: coefficients lost'):
    drive = make_drive()
    run(drive, 3)
    drive.request_hold(reason)
    return drive


def test_reset_refused_within_four_ticks_of_a_request(make_drive):
    drive = held(make_drive)
    for _ in range(4):
        run(drive, 1)
        decision = drive.reset(Q, REST)
        assert (decision.success, decision.left) == (False, False)
        assert decision.message == (
            'reset refused, still holding (dynamics: coefficients lost): hold requested at '
            'tick 3 (within 4 ticks): dynamics: coefficients lost')
    run(drive, 1)
    answer(drive)
    decision = drive.reset(Q, REST)
    assert decision.success and decision.left
    assert decision.message == 'hold left at tick 8 (it was: dynamics: coefficients lost)'
    assert not drive.holding and drive.safety_values()['state'] == 'running'


def test_reset_refused_while_a_joint_moves_outward_into_its_margin(make_drive, model):
    drive = held(make_drive)
    run(drive, 5)
    answer(drive)
    q, qd = Q.copy(), np.zeros(6)
    # just outside the margin, moving outward at 0.08 rad/s (below RESET_MAX_SPEED): the
    # hold stops it 0.004 rad further, inside the margin
    q[4], qd[4] = model.arm.upperPositionLimit[4] - 0.1 - 0.0001, 0.08
    decision = drive.reset(q, qd)
    assert not decision.success
    assert decision.message == ('reset refused, still holding (dynamics: coefficients lost): '
                                + drive.outward_at_limit(q, qd))
    assert 'joint5' in decision.message and 'moving outward' in decision.message


@pytest.mark.parametrize('joint, inside', [(4, 0.05), (1, -0.02)])
def test_reset_refused_while_a_joint_is_inside_its_margin(make_drive, model, joint, inside):
    """At rest inside the margin (or past the limit): refused, saying what to do."""
    drive = held(make_drive)
    run(drive, 5)
    answer(drive)
    q = Q.copy()
    upper = joint == 4
    limit = model.arm.upperPositionLimit[joint] if upper else model.arm.lowerPositionLimit[joint]
    q[joint] = limit - inside if upper else limit + inside
    decision = drive.reset(q, REST)
    assert (decision.success, decision.left) == (False, False) and drive.holding
    where = f'{inside:.4f} rad from' if inside >= 0 else f'{-inside:.4f} rad past'
    assert decision.message == (
        f'reset refused, still holding (dynamics: coefficients lost): {NAMES[joint]} = '
        f'{q[joint]:.4f} rad is {where} its limit {limit:.4f} rad, inside the 0.1 rad '
        'margin: call /safety/recover to move it inward at 0.2 rad/s, then /safety/reset')
    q[joint] = limit - 0.1001 if upper else limit + 0.1001      # just outside: accepted
    assert drive.reset(q, REST).left


def test_reset_refused_while_the_arm_moves(make_drive):
    drive = held(make_drive)
    run(drive, 5)
    answer(drive)
    qd = np.zeros(6)
    qd[2] = -0.25
    decision = drive.reset(Q, qd)
    assert decision.message == ('reset refused, still holding (dynamics: coefficients lost): '
                                'joint speeds up to 0.250 rad/s (limit 0.1 rad/s): the hold '
                                'has not stopped the arm yet')
    qd[2] = 0.99 * RESET_MAX_SPEED
    assert drive.reset(Q, qd).success


def test_reset_refused_while_a_contribution_is_missing_or_stale(make_drive):
    drive = make_drive()
    drive.hold('shutting down')
    decision = drive.reset(Q, REST)
    assert decision.message == (f'reset refused, still holding (shutting down): {POS}: no '
                                'contribution within 4 ticks of tick 0 (last: none)')
    drive = held(make_drive)
    for _ in range(5):                          # the orientation servo stops answering
        drive.contribution(POS, drive.tick, NAMES, REST)
        drive.command(Q, REST)
        drive.stepped(Q, REST)
    drive.contribution(POS, drive.tick, NAMES, REST)
    decision = drive.reset(Q, REST)
    assert decision.message == ('reset refused, still holding (dynamics: coefficients lost): '
                                f'{ORI}: no contribution within 4 ticks of tick 8 (last: '
                                'tick 2)')


def test_reset_refused_while_a_contribution_is_bad(make_drive):
    drive = held(make_drive)
    run(drive, 5)
    drive.contribution(ORI, drive.tick, NAMES, np.zeros(7))
    drive.contribution(POS, drive.tick, NAMES, REST)
    decision = drive.reset(Q, REST)
    assert decision.message == ('reset refused, still holding (dynamics: coefficients lost): '
                                f'{ORI}: 1 bad or missing samples in a row (limit 5), last: '
                                'effort has 7 values: expected 6')
    assert drive.contribution(ORI, drive.tick, NAMES, REST).taken     # valid again
    assert drive.reset(Q, REST).left


def test_reset_clears_the_saturation_run(make_drive):
    drive = make_drive(**FROZEN)
    over = np.zeros(6)
    over[0] = PEAK[0]
    run(drive, 40, over, over)
    assert drive.holding and drive.saturated_run == 40
    run(drive, 5, over, over)
    answer(drive, over, over)
    assert drive.reset(Q, REST).left and drive.saturated_run == 0
    decisions = run(drive, 1, over, over)
    assert decisions[0].hold is None and drive.saturated_run == 1


# ---------------------------------------------------------------------- peak torque
def test_a_contribution_beyond_the_peak_torque_is_dropped_not_applied(make_drive):
    drive = make_drive(**FROZEN)
    good = np.array([2.0, -30.0, 10.0, 0.5, 0.2, 0.1])
    run(drive, 3, good)
    huge = good.copy()
    huge[5] = 1e6
    decision = drive.contribution(POS, drive.tick, NAMES, huge)
    text = f'effort beyond the peak torque: joint6 = 1e+06 N m (peak {PEAK[5]:.6g} N m)'
    assert decision == ContributionDecision(False, text, 1, None)
    assert drive.latest[POS][0] == 2 and np.array_equal(drive.latest[POS][1], good)
    drive.contribution(ORI, drive.tick, NAMES, REST)
    assert not drive.complete()             # lockstep waits for a valid contribution
    # the tick's torque is the valid one's, never the 1e6 N m clipped to the peak
    assert drive.contribution(POS, drive.tick, NAMES, good).taken
    decision = drive.command(Q, REST)
    assert np.allclose(decision.torque, good, rtol=0, atol=1e-12)
    drive.stepped(Q, REST)
    # every joint beyond its peak is named; rounding (1e-9 relative) is not beyond it
    both = -PEAK * (1 + 1e-8)
    decision = drive.contribution(POS, 4, NAMES, both)
    assert decision.dropped.startswith(f'effort beyond the peak torque: joint1 = '
                                       f'{both[0]:.6g} N m (peak {PEAK[0]:.6g} N m), joint2')
    assert decision.dropped.count(' N m (peak ') == 6
    assert drive.contribution(POS, 4, NAMES, PEAK * (1 + 5e-10)).taken


def test_contributions_beyond_the_peak_torque_hold_after_max_bad_samples(make_drive):
    """An attacker's huge torques: dropped and counted; the fifth in a row latches the hold."""
    drive = make_drive(**FROZEN)
    run(drive, 2)
    rng = np.random.default_rng(14)
    for i in range(5):
        attack = rng.uniform(-1e6, 1e6, 6)
        attack[1] = 3.0 * PEAK[1]
        decision = drive.contribution(ORI, drive.tick, NAMES, attack)
        assert not decision.taken and decision.dropped_total == i + 1
        assert (decision.hold is None) == (i < 4)
    assert decision.hold.startswith(f'{ORI}: 5 bad or missing samples in a row (limit 5), '
                                    'last: effort beyond the peak torque: joint1 = ')
    assert f'joint2 = {3.0 * PEAK[1]:.6g} N m (peak {PEAK[1]:.6g} N m)' in decision.hold
    assert drive.holding and drive.reason == decision.hold
    assert drive.latest[ORI][0] == 1            # nothing of the attack was taken


# ---------------------------------------------------------------------- velocity limits
class Plant:
    """The arm as the Pinocchio model moves it: forward dynamics (ABA), 10 steps per tick."""

    def __init__(self, model, q, qd=None, period=PERIOD):
        self.model, self.data = model.arm, model.arm.createData()
        self.q = np.array(q, dtype=float)
        self.qd = np.zeros(6) if qd is None else np.array(qd, dtype=float)
        self.period = period

    def step(self, tau):
        dt = self.period / 10
        for _ in range(10):
            qdd = pin.aba(self.model, self.data, self.q, self.qd, tau)
            self.qd = self.qd + dt * qdd
            self.q = self.q + dt * self.qd


def drive_plant(drive, plant, pos, ori, ticks):
    """Run drive and plant in lockstep; pos(k, q, qd), ori(k, q, qd) give contributions."""
    record = []
    for k in range(ticks):
        q, qd = plant.q.copy(), plant.qd.copy()
        answer(drive, pos(k, q, qd), ori(k, q, qd))
        decision = drive.command(q, qd)
        plant.step(decision.torque)
        drive.stepped(plant.q.copy(), plant.qd.copy())
        record.append((q, qd, decision))
    return record


@pytest.mark.parametrize('high', [0.05, PEAK[5]])
def test_random_torque_on_joint6_holds_before_its_velocity_limit(make_drive, model,
                                                                 holder, high):
    """
    Random torques within the peak on joint 6 hold in the tick before its limit.

    0.0003 kg m^2 there: 0.3 N m for one tick passes its 5.74 rad/s. The hold comes in the
    tick before, with that tick's torque the hold's, and the speed never passes the limit;
    without the watch it does.
    """
    limit = model.arm.velocityLimit[5]

    def legit(k, q, qd):
        return model.gravity(q)                 # a servo holding the arm against gravity

    def attack(seed):
        rng = np.random.default_rng(seed)

        def ori(k, q, qd):
            tau = np.zeros(6)
            tau[5] = rng.uniform(0.0 if high < 1 else -high, high)
            return tau
        return ori

    unwatched = drive_plant(make_drive(**FROZEN), Plant(model, Q), legit, attack(6), 60)
    assert max(abs(r[1][5]) for r in unwatched) > 2 * limit      # the attack works
    drive = make_drive()
    record = drive_plant(drive, Plant(model, Q), legit, attack(6), 60)
    holds = [k for k, r in enumerate(record) if r[2].hold is not None]
    assert len(holds) == 1 and drive.holding
    k = holds[0]
    q, qd, decision = record[k]
    assert decision.hold.startswith(f'joint6 at {qd[5]:.3f} rad/s would pass its velocity '
                                    f'limit {limit:.3f} rad/s: ')
    assert abs(qd[5]) < limit
    # this tick's torque is the hold's (from the last applied one, within the rate limit)
    last = record[k - 1][2].torque
    expected = last + np.clip(holder.torque(q, qd) - last, -STEP, STEP)
    assert np.allclose(decision.torque, expected, rtol=0, atol=1e-9)
    assert max(abs(r[1][5]) for r in record) < limit
    assert abs(drive_plant(drive, Plant(model, record[-1][0], record[-1][1]), legit,
                           attack(7), 1)[0][1][5]) < limit


def test_a_ramp_on_joint3_at_1khz_holds_while_the_hold_can_stop_it(make_drive, model):
    """
    Hold while the hold, entering within the rate limit, can still stop the arm.

    The watch counts the ramp into the hold: at 1 kHz the rate limit takes up to 10 ticks
    from the peak torque to the hold, and the joints gain speed on the way; the hold comes
    while the hold, entering within the rate limit, still keeps every joint within its
    limit (here joint 5, which joint 3's torque drives through M(q)^-1).
    """
    period = 0.001
    limits = model.arm.velocityLimit

    def pos(k, q, qd):
        tau = model.gravity(q)
        tau[2] = np.clip(tau[2] + PEAK[2] * min(1.0, k / 50), -PEAK[2], PEAK[2])
        return tau

    def ratio(record):
        return np.array([np.abs(r[1]) / limits for r in record]).max(axis=1)

    unwatched = drive_plant(make_drive(period_s=period, **FROZEN),
                            Plant(model, Q, period=period), pos, lambda *a: REST, 100)
    assert ratio(unwatched).max() > 1.2
    drive = make_drive(period_s=period)
    record = drive_plant(drive, Plant(model, Q, period=period), pos, lambda *a: REST, 100)
    holds = [k for k, r in enumerate(record) if r[2].hold is not None]
    assert len(holds) == 1
    assert 'would pass its velocity limit' in record[holds[0]][2].hold
    speeds = ratio(record)
    assert speeds[holds[0]] < 0.9       # still well below: the ramp would add the rest
    assert speeds.max() < 1.0


def test_a_joint_beyond_its_velocity_limit_holds_at_once(make_drive):
    drive = make_drive()
    run(drive, 2)
    qd = np.zeros(6)
    qd[1] = -1.6
    answer(drive)
    decision = drive.command(Q, qd)
    assert decision.hold == 'joint2 at -1.600 rad/s: beyond its velocity limit 1.510 rad/s'
    assert drive.holding and drive.reason == decision.hold


def replay(make_drive, label):
    """Feed a recorded run to a Drive: its states, and its applied torques as the command."""
    with np.load(RECORDED) as data:
        rows = data[label].astype(float)
        period = float(data[label + ' period_s'])
    q, qd, applied = rows[:, :6], rows[:, 6:12], rows[:, 12:]
    drive = make_drive(period_s=period)
    drive.guard.last = applied[0].copy()        # the run's torque before the first tick
    decisions = []
    for k in range(len(rows) - 1):
        answer(drive, applied[k + 1])           # row k + 1: the torque applied over tick k
        decisions.append(drive.command(q[k], qd[k]))
        drive.stepped(q[k + 1], qd[k + 1])
        if drive.holding:
            break
    return drive, decisions, qd


@pytest.mark.parametrize('label', ['force_steps_200hz', 'press_ke_1e6_200hz', 'sliding_200hz',
                                   'impact_0.5mps_transition_200hz', 'cylinder_1khz'])
def test_recorded_contact_runs_do_not_meet_the_velocity_watch(make_drive, label):
    """The demo's 10 N presses, force steps, sliding and a 0.5 m/s impact: no hold."""
    drive, decisions, _ = replay(make_drive, label)
    assert not drive.holding, drive.reason
    assert np.all(np.abs(np.diff([d.torque for d in decisions], axis=0)) <= STEP + 1e-3)


def test_the_recorded_1mps_approach_meets_the_velocity_watch(make_drive, model):
    """The 1.0 m/s approach drives joint 2 to 1.43 x its limit: the watch holds on the way."""
    drive, decisions, qd = replay(make_drive, 'approach_1.0mps_200hz')
    assert drive.holding and drive.reason.startswith('joint2 at ')
    k = len(decisions) - 1
    assert decisions[k].hold == drive.reason
    limit = model.arm.velocityLimit[1]
    assert 0.8 * limit < abs(qd[k, 1]) < limit < np.abs(qd[:, 1]).max()


# ---------------------------------------------------------------------- recovery
def at_margin(model, inside):
    """Q with joints moved to their limits: {joint: clearance} (negative: past the limit)."""
    q = Q.copy()
    for joint, clearance in inside.items():
        upper = model.arm.upperPositionLimit[joint]
        lower = model.arm.lowerPositionLimit[joint]
        q[joint] = upper - clearance if upper - q[joint] < q[joint] - lower else lower + clearance
    return q


def recover_on_plant(drive, plant, ticks=400):
    """Step drive and plant while a recovery runs (the servos answering); return the record."""
    record = []
    for _ in range(ticks):
        q, qd = plant.q.copy(), plant.qd.copy()
        answer(drive, pin.computeGeneralizedGravity(plant.model, plant.data, q))
        decision = drive.command(q, qd)
        plant.step(decision.torque)
        drive.stepped(plant.q.copy(), plant.qd.copy())
        record.append((q, qd, decision))
        if decision.recovery is not None:
            break
    return record


@pytest.mark.parametrize('inside', [{4: 0.05}, {1: -0.02, 4: 0.0, 5: 0.11}])
def test_recover_moves_joints_out_of_their_margins_then_reset(make_drive, model, inside):
    """
    Recover moves the joints out of their margins at 0.2 rad/s; then reset.

    Joints inside their margin (joint 2 past its limit in the second case, joint 6 just
    outside the margin but within the hysteresis): recover moves them inward at no more
    than 0.2 rad/s, the others held, until every joint is 0.12 rad inside; then it says
    'done' and still holds, and reset leaves the hold.
    """
    drive = held(make_drive)
    run(drive, 5)
    q0 = at_margin(model, inside)
    answer(drive)
    refused = drive.reset(q0, REST)
    assert not refused.success and 'call /safety/recover' in refused.message
    decision = drive.recover(q0, REST)
    assert decision.success and decision.started and drive.recovering
    moved = sorted(inside)
    assert decision.message.startswith(f'recovery started at tick {drive.tick}: moving '
                                       f'{NAMES[moved[0]]} ')
    assert drive.safety_values()['recovery'] == 'running'
    assert drive.reset(q0, REST).message.endswith('wait until it is done')
    plant = Plant(model, q0)
    record = recover_on_plant(drive, plant)
    end = record[-1][2].recovery
    assert end is not None and end.startswith(f'recovery done at tick {drive.tick - 1}: every '
                                              'joint at least 0.120 rad inside its limits')
    assert end.endswith('/safety/reset leaves the hold; still holding')
    assert drive.holding and not drive.recovering
    assert drive.safety_values()['recovery'] == 'done'
    assert drive.safety_values()['recovery detail'] == end
    qs = np.array([r[0] for r in record])
    qds = np.array([r[1] for r in record])
    torques = np.array([r[2].torque for r in record])
    # inward at no more than the recovery speed, the other joints held
    clearance, direction = drive.limit_clearance(qs[-1])
    assert np.all(clearance >= 0.1 + RECOVERY_HYSTERESIS_RAD)
    for j in range(6):
        if j in inside:
            assert np.all(qds[:, j] * direction[j] >= -1e-9)          # never outward
            # 0.2 rad/s; the sampled servo lets two moving joints push each other by < 2 %
            assert np.abs(qds[:, j]).max() <= 0.2 * (1 + (0.02 if len(inside) > 1 else 1e-3))
            if 0.12 - inside[j] > 0.05:                                # far enough to
                assert np.abs(qds[:, j]).max() > 0.19                 # reach 0.2 rad/s
        else:
            assert np.abs(qs[:, j] - q0[j]).max() < 1e-3
    # the torque: the first tick's accelerates the moving joints inward, no other; then
    # every torque within the rate limit
    accel = np.linalg.solve(model.mass(q0), torques[0] - model.gravity(q0))
    assert np.allclose(accel, direction * np.isin(np.arange(6), moved) * 0.2 / T_D)
    assert np.all(np.abs(np.diff(torques, axis=0)) <= STEP + 1e-9)
    assert len(record) * PERIOD < 0.9                                  # 0.14 rad at 0.2 rad/s
    answer(drive)
    decision = drive.reset(plant.q, plant.qd)
    assert decision.success and decision.left, decision.message


def test_recover_refusals(make_drive, model):
    drive = make_drive()
    q0 = at_margin(model, {4: 0.05})
    decision = drive.recover(q0, REST)
    assert (decision.success, decision.started) == (False, False)
    assert decision.message == ('recovery refused: not holding (a recovery moves the arm '
                                'only in the hold)')
    drive = held(make_drive)
    qd = np.zeros(6)
    qd[4] = 0.15
    assert drive.recover(q0, qd).message == (
        'recovery refused: joint speeds up to 0.150 rad/s (limit 0.1 rad/s): the hold has not '
        'stopped the arm yet')
    decision = drive.recover(Q, REST)
    assert (decision.success, decision.started, drive.recovering) == (True, False, False)
    assert decision.message == ('nothing to recover: every joint is at least 0.120 rad inside '
                                'its limits; /safety/reset leaves the hold')
    assert drive.recover(q0, REST).started
    again = drive.recover(q0, REST)
    assert not again.success and again.message.startswith('recovery refused: one is running '
                                                          'already (recovery started at tick')


def test_recovery_speed_is_checked_against_the_velocity_limits(make_drive):
    with pytest.raises(ValueError, match=r'^recovery_speed_rps = 1\.0: must be in \(0, 0\.755\] '
                       r'rad/s \(0\.5 x the smallest velocity limit, 1\.51 rad/s\)$'):
        make_drive(recovery_speed_rps=1.0)
    with pytest.raises(ValueError, match='recovery_speed_rps = 0.0: must be in'):
        make_drive(recovery_speed_rps=0.0)


def test_a_hold_request_aborts_the_recovery(make_drive, model):
    drive = held(make_drive)
    run(drive, 5)
    q0 = at_margin(model, {4: 0.05})
    drive.recover(q0, REST)
    plant = Plant(model, q0)
    recover_on_plant(drive, plant, ticks=20)
    assert drive.recovering
    assert drive.request_hold('force_sensor: 250 N') is None         # already holding
    assert not drive.recovering and drive.recovery_state == 'aborted'
    assert drive.recovery_message == (f'recovery aborted at tick {drive.tick}: hold asked for: '
                                      'force_sensor: 250 N; still holding')
    # the plain hold again: the joint stops where it is
    record = recover_on_plant(drive, plant, ticks=100)
    assert abs(record[-1][1][4]) < 1e-3 and record[-1][2].recovery is None


def test_a_fast_joint_aborts_the_recovery(make_drive, model):
    drive = held(make_drive)
    run(drive, 5)
    q0 = at_margin(model, {4: 0.05})
    drive.recover(q0, REST)
    qd = np.zeros(6)
    qd[2] = RECOVERY_SPEED_TOLERANCE * 0.2 + 0.01                 # pushed: 0.31 rad/s
    decision = drive.command(q0, qd)
    assert decision.recovery == (f'recovery aborted at tick {drive.tick}: joint3 at 0.310 '
                                 'rad/s, faster than 1.5 x recovery_speed_rps (0.2 rad/s); '
                                 'still holding')
    assert not drive.recovering and drive.holding


def test_a_recovery_that_makes_no_progress_stalls(make_drive, model, holder):
    """A joint that does not move (here a frozen plant; in the simulator joint friction)."""
    drive = held(make_drive)
    run(drive, 5)
    q0 = at_margin(model, {4: 0.05})
    drive.recover(q0, REST)
    # expected 0.07 rad / 0.2 rad/s + 3 T_d = 0.5 s; stalled after 2 x 0.5 + 1 = 2.0 s
    for k in range(400):
        decision = drive.command(q0, REST)
        drive.stepped(q0, REST)
        assert decision.recovery is None
    decision = drive.command(q0, REST)
    assert decision.recovery == (f'recovery stalled at tick {drive.tick}: joint5 still 0.0500 '
                                 'rad from its limit after 2.00 s (to reach 0.120 rad); still '
                                 'holding')
    assert drive.recovery_state == 'stalled' and drive.holding
    # the plain hold again
    assert np.allclose(drive.recovery_torque(q0, REST), holder.torque(q0, REST))
