"""
The drive's safety rule (puma_sim.drive.Drive) without ROS: latch, guard, rules, reset.

Each test drives a Drive as puma_sim_node does (contributions as arrays and ticks, one
command and one step per tick) with the node's parameter defaults (README, 'Safety: the
safe hold') and the real safe hold (cosmos_control.safety.HoldController on the robot
description's URDF); the reasons are the texts the node publishes on /safety/state.
"""

from conftest import ROBOT
from cosmos_control.safety import HoldController
import numpy as np
from puma_sim.drive import ContributionDecision, Drive, OUTWARD_MIN_SPEED, RESET_MAX_SPEED
from puma_sim.simulation import urdf_effort_limits
import pytest

POS, ORI = '/position_servo/torque', '/orientation_servo/torque'
NAMES = list(ROBOT.arm_joints)
PERIOD = 0.005                                  # s, 200 Hz
T_D = 0.05                                      # s, hold_time_constant_s
PEAK = urdf_effort_limits(ROBOT.urdf_path, ROBOT.arm_joints)
RATE = PEAK / 0.01                              # the default torque_rate_limit
STEP = RATE * PERIOD                            # largest change of a torque per tick
DEFAULTS = {'contribution_timeout_ticks': 4, 'max_bad_samples': 5, 'saturation_hold_s': 0.2,
            'joint_limit_margin_rad': 0.1, 'lockstep_timeout_s': 2.0}
Q = np.array(ROBOT.home_q)
REST = np.zeros(6)


@pytest.fixture
def holder(model):
    return HoldController(model.arm, T_D)


@pytest.fixture
def make_drive(model, holder):
    def factory(lockstep=True, **overrides):
        kwargs = {**DEFAULTS, **overrides}
        return Drive([POS, ORI], NAMES, model.arm.lowerPositionLimit,
                     model.arm.upperPositionLimit, PEAK, RATE, PERIOD, holder,
                     lockstep=lockstep, **kwargs)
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
                      'rate_limited_ticks': 0, f'bad_samples {POS}': 0,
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
    drive = make_drive()
    pos, ori = 0.3 * PEAK, 0.5 * PEAK
    decision = run(drive, 1, pos, ori)[0]
    assert np.array_equal(decision.torque, np.minimum(pos + ori, STEP))   # rate limited
    assert drive.counts['rate_limited_ticks'] == 1
    applied = [decision.torque] + [d.torque for d in run(drive, 3, pos, ori)]
    assert np.all(np.abs(np.diff(applied, axis=0)) <= STEP + 1e-12)
    assert np.allclose(applied[-1], pos + ori, rtol=0.0, atol=1e-12)      # reached
    # beyond the peak torques: clipped there
    decision = run(drive, 1, 2 * PEAK, REST)[0]
    assert np.allclose(decision.torque, PEAK, rtol=0.0, atol=1e-12)
    assert np.all(np.abs(decision.torque) <= PEAK)
    assert decision.warnings == [f'commanded torque saturated at {NAMES}']
    assert not drive.holding


def test_a_non_finite_sum_is_rejected_and_held(make_drive, holder):
    """Finite contributions can sum to inf: the guard refuses it, the hold is applied."""
    drive = make_drive()
    run(drive, 2, np.full(6, 1.0))
    answer(drive, np.full(6, 1e308), np.full(6, 1e308))
    with np.errstate(over='ignore'):
        decision = drive.command(Q, REST)
    assert decision.hold == f'commanded torque rejected: torque = {[np.inf] * 6}: not finite'
    assert drive.holding and drive.reason == decision.hold
    # the torque moves from the last applied (1 N m) towards the hold, limited once
    expected = 1.0 + np.clip(holder.torque(Q, REST) - 1.0, -STEP, STEP)
    assert np.allclose(decision.torque, expected, rtol=0, atol=1e-12)


def test_into_and_out_of_the_hold_within_the_rate_limit(make_drive, holder):
    drive = make_drive()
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
    drive = make_drive()
    over = np.zeros(6)
    over[0] = 2 * PEAK[0]
    ticks = int(round(0.2 / PERIOD))            # 40 ticks of 5 ms
    decisions = run(drive, ticks - 1, over)
    assert decisions[0].warnings == ["commanded torque saturated at ['joint1']"]
    assert all(not d.warnings and d.hold is None for d in decisions[1:])
    assert not drive.holding and drive.counts['saturated_ticks'] == ticks - 1
    decision = run(drive, 1, over)[0]
    assert decision.hold == (f'commanded torque saturated for {ticks} ticks in a row '
                             "(joints ['joint1'] at their peak torques)")
    assert drive.reason == decision.hold


def test_an_unsaturated_tick_ends_the_run(make_drive):
    drive = make_drive()
    over = np.zeros(6)
    over[0] = 2 * PEAK[0]
    run(drive, 30, over)
    run(drive, 1, np.zeros(6))      # rate limited on the way down: not clipped
    assert drive.saturated_run == 0
    decisions = run(drive, 39, over)
    assert decisions[0].warnings == ["commanded torque saturated at ['joint1']"]
    assert not drive.holding
    assert run(drive, 1, over)[0].hold is not None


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
         'stamp of tick 3 is ahead of the simulator (tick 2)'),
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
    drive = make_drive(lockstep=False)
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


def test_reset_refused_while_a_joint_moves_outward_inside_its_margin(make_drive, model):
    drive = held(make_drive)
    run(drive, 5)
    answer(drive)
    q, qd = Q.copy(), np.zeros(6)
    q[4], qd[4] = model.arm.upperPositionLimit[4] - 0.05, 0.08     # below RESET_MAX_SPEED
    decision = drive.reset(q, qd)
    assert not decision.success
    assert decision.message == ('reset refused, still holding (dynamics: coefficients lost): '
                                + drive.outward_at_limit(q, qd))
    assert 'joint5' in decision.message and 'moving outward' in decision.message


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
    drive = make_drive()
    over = np.zeros(6)
    over[0] = 2 * PEAK[0]
    run(drive, 40, over)
    assert drive.holding and drive.saturated_run == 40
    run(drive, 5, over)
    answer(drive, over)
    assert drive.reset(Q, REST).left and drive.saturated_run == 0
    decisions = run(drive, 1, over)
    assert decisions[0].hold is None and drive.saturated_run == 1
