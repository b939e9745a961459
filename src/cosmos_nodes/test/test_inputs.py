"""The stamp and flood rules of cosmos_nodes.inputs, without ROS."""

from cosmos_nodes.inputs import (CONFIRM_RUN, FloodGuard, MAX_JUMP_S, ReceiverClock,
                                 SafetyFollower, StampRule, take_sample)
import pytest

T = 0.005   # s, 200 Hz
#: the stamps of issue 32's attack: header.stamp.sec = 2^31 - 1, in ticks of T
FAR_FUTURE = (2 ** 31 - 1) * 200


def test_the_clock_is_the_newest_trigger_advanced_by_wall_time():
    clock = ReceiverClock(T)
    assert clock.now(10.0) is None
    clock.take(100, wall=10.0)
    assert clock.now(10.0) == 100
    assert clock.now(10.012) == pytest.approx(102.4)   # 12 ms of wall time at 5 ms a tick
    assert clock.now(9.0) == 100                       # never before the trigger
    with pytest.raises(ValueError, match='period_s'):
        ReceiverClock(0.0)


def test_one_far_future_sample_is_dropped_and_never_becomes_the_reference():
    clock, rule = ReceiverClock(T), StampRule('/force_sensor/wrench', lead=1, period_s=T)
    clock.take(100, wall=0.0)
    rule.accept(100, cap=clock.tick)
    future = 429496726520
    text = rule.problem(future, clock.now(0.0))
    assert text is not None and 'ahead' in text and f'tick {future}' in text
    assert '/force_sensor/wrench' in text
    # the sample was not accepted: the valid stream goes on
    assert rule.reference == 100
    for tick in (101, 102, 103):
        clock.take(tick, wall=0.0)
        assert rule.problem(tick, clock.now(0.0)) is None
        rule.accept(tick, cap=clock.tick)


def test_lead_and_wall_allowance_bound_what_is_ahead():
    clock, rule = ReceiverClock(T), StampRule('/dynamics/coefficients', lead=1, period_s=T)
    clock.take(10, wall=1.0)
    assert rule.problem(11, clock.now(1.0)) is None          # computed from tick 11 already
    assert 'ahead' in rule.problem(12, clock.now(1.0))
    # in real time (or the hold) the simulator goes on with the wall clock
    assert rule.problem(12, clock.now(1.0 + T)) is None
    assert 'ahead' in rule.problem(20, clock.now(1.0 + T))


def test_backwards_is_judged_against_the_newest_accepted_sample_only():
    rule = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    assert rule.problem(5, None) is None          # no clock, no reference: anything
    rule.accept(5)
    assert rule.problem(5, None) is None          # a re-sent tick is not backwards
    text = rule.problem(4, None)
    assert 'goes backwards' in text and 'tick 4' in text and 'tick 5' in text
    rule.rearm()
    assert rule.problem(4, None) is None          # after a re-arm the next one is taken
    with pytest.raises(ValueError, match='lead'):
        StampRule('x', lead=-1, period_s=T)


def test_a_sample_of_the_next_tick_does_not_make_this_ticks_own_go_backwards():
    """A second publisher's sample stamped t_(k+1) races in before tick k's own."""
    clock = ReceiverClock(T)
    clock.take(10, wall=1.0)
    rule = StampRule('/force_sensor/wrench', lead=1, period_s=T)
    assert rule.problem(11, clock.now(1.0)) is None
    rule.accept(11, cap=clock.tick)
    assert rule.reference == 10
    assert rule.problem(10, clock.now(1.0)) is None       # tick 10's own still comes in
    rule.accept(10, cap=clock.tick)
    assert 'goes backwards' in rule.problem(9, clock.now(1.0))
    clock.take(11, wall=1.0 + T)
    rule.accept(11, cap=clock.tick)
    assert rule.reference == 11
    assert 'goes backwards' in rule.problem(10, clock.now(1.0 + T))


def test_a_flood_is_cut_to_the_budget_and_leaves_no_fault():
    guard = FloodGuard('/finger_sensor/raw', rate_hz=200.0, burst=4)
    # 2 s of 10 kHz on a clock that does not advance (the flood repeats one tick)
    admitted = sum(guard.admit(100.0, wall=i * 1e-4) for i in range(20000))
    # the burst, then the wall refill: 200 per s over 2 s
    assert 4 + 0.9 * 400 <= admitted <= 4 + 400
    assert guard.excess == 20000 - admitted
    line = guard.report()
    assert '/finger_sensor/raw' in line and 'flood' in line and str(guard.excess) in line
    assert guard.report() is None                 # told once
    # afterwards, one sample a tick (lockstep, faster than the wall clock) all pass
    assert all(guard.admit(100.0 + k, wall=2.0 + k * 1e-4) for k in range(1, 1000))


def test_lockstep_traffic_and_resends_fit_the_budget():
    guard = FloodGuard('/joint_states', rate_hz=200.0, burst=4)
    wall = 0.0
    for tick in range(1000):                      # 1000 ticks at 1 ms of wall each
        wall += 1e-3
        assert guard.admit(float(tick), wall)
        if tick % 100 == 0:                       # a stalled tick re-sent 5 times, 20 ms apart
            for _ in range(5):
                wall += 0.02
                assert guard.admit(float(tick), wall)
    assert guard.excess == 0
    guard.tokens = 0.0
    guard.rearm()
    assert guard.admit(None, 0.0)


def test_the_trigger_stream_may_jump_but_one_outlier_may_not():
    clock = ReceiverClock(T)
    rule = StampRule('/joint_states', lead=1, period_s=T, trigger=True)

    def take(tick):
        return take_sample(rule, clock, tick, 0.0)

    assert take(100) is None
    assert 'ahead' in take(10**9)            # one far-future sample: refused ...
    assert take(101) is None                 # ... and the stream goes on where it was
    assert rule.reference == 101
    # a node that lagged: the stream is at 150; CONFIRM_RUN in a row confirm it
    assert CONFIRM_RUN == 3
    assert 'ahead' in take(150) and 'ahead' in take(151)
    assert take(152) is None
    assert clock.tick == 152 and rule.reference == 152
    # without the trigger (a wrench, coefficients) the clock alone decides
    other = StampRule('/force_sensor/wrench', lead=1, period_s=T)
    for tick in (200, 201, 202, 203):
        assert 'ahead' in other.problem(tick, 152.0)


def test_a_run_confirms_a_jump_only_as_fast_as_the_wall_clock_allows():
    clock = ReceiverClock(T)
    rule = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    assert take_sample(rule, clock, 100, 0.0) is None
    # 10 ticks a step, 1 ms of wall apart: faster than any simulator (lead 1 + 0.2 ticks)
    for k in range(5):
        assert 'ahead' in take_sample(rule, clock, 150 + 10 * k, 1e-3 * (k + 1))
    assert clock.tick == 100 and rule.reference == 100
    # the same 10 ticks a step at 50 ms apart (10 ticks of wall time) continue the run
    assert take_sample(rule, clock, 300, 0.999) is None      # the stream where it was
    wall = 1.0
    problems = [take_sample(rule, clock, 350 + 10 * k, wall + 0.05 * k) for k in range(3)]
    assert problems[0] is not None and problems[1] is not None and problems[2] is None
    assert clock.tick == 370
    # as far ahead as MAX_JUMP_S allows, no farther
    jump = int(MAX_JUMP_S / T)
    for k in range(5):
        assert 'ahead' in take_sample(rule, clock, 370 + jump + 2 + k, 1.1 + k * T)
    assert clock.tick == 370


def _attack(stamp_of, lead=1, rearm_at=None, wall0=10.0):
    """
    Run 1 s of the genuine graph in real time (200 Hz) with 400/s hostile copies between.

    The trigger (/joint_states) and coefficients (lead ``lead``) both get the copies,
    stamped ``stamp_of(genuine tick)``; ``rearm_at``: the genuine tick at which the node
    re-arms its inputs (the hold its bad samples caused). Return (clock, trigger rule,
    coefficients rule, the refusals of genuine samples, the copies taken).
    """
    clock = ReceiverClock(T)
    joint = StampRule('/joint_states', lead=lead, period_s=T, trigger=True)
    coeffs = StampRule('/dynamics/coefficients', lead=1, period_s=T)
    refused, taken = [], 0
    tick0 = 1000
    for k in range(200):
        tick, wall = tick0 + k, wall0 + k * T
        if rearm_at == tick:
            joint.rearm()
            coeffs.rearm()
        for rule in (joint, coeffs):
            problem = take_sample(rule, clock, tick, wall)
            if problem is not None:
                refused.append(problem)
        for copy in range(2):                  # two copies a tick: 400/s
            future = stamp_of(tick)
            for rule in (joint, coeffs):
                if take_sample(rule, clock, future, wall + (copy + 1) * T / 3) is None:
                    taken += 1
                assert rule.reference is None or rule.reference <= tick
                assert clock.tick <= tick
    return clock, joint, coeffs, refused, taken


@pytest.mark.parametrize('rearm_at', [None, 1000, 1100],
                         ids=['no-rearm', 'rearm-first', 'rearm-mid'])
@pytest.mark.parametrize('stamp_of', [lambda tick: FAR_FUTURE, lambda tick: tick + 20000],
                         ids=['sec-2^31-1', 'plus-100s'])
def test_future_copies_never_become_the_reference_before_or_after_a_rearm(stamp_of, rearm_at):
    clock, joint, coeffs, refused, taken = _attack(stamp_of, rearm_at=rearm_at)
    assert taken == 0 and refused == []
    assert clock.tick == joint.reference == coeffs.reference == 1199
    # the genuine stream goes on after the attack
    assert take_sample(joint, clock, 1200, 10.0 + 200 * T) is None
    assert take_sample(coeffs, clock, 1200, 10.0 + 200 * T) is None


@pytest.mark.parametrize('future', [FAR_FUTURE, 1000 + 20000], ids=['sec-2^31-1', 'plus-100s'])
def test_a_second_of_copies_in_a_row_never_confirms_a_jump(future):
    """No genuine sample between them (a stalled lockstep tick, the hold's re-arm)."""
    clock = ReceiverClock(T)
    joint = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    assert take_sample(joint, clock, 1000, 0.0) is None
    for rearm in (False, True):
        if rearm:
            joint.rearm()
        for k in range(400):
            assert 'ahead' in take_sample(joint, clock, future, (k + 1) / 400.0)
        assert clock.tick == 1000 and joint.reference == (None if rearm else 1000)
    assert take_sample(joint, clock, 1001, 1.0) is None


def test_the_dynamics_nodes_larger_lead_keeps_out_the_copies_too():
    clock, joint, _, refused, taken = _attack(lambda tick: FAR_FUTURE, lead=3, rearm_at=1050)
    assert taken == 0 and refused == [] and joint.reference == 1199
    # and takes the joint states up to a high-level period plus one tick ahead
    assert take_sample(joint, clock, 1202, 10.0 + 199 * T) is None


def test_an_advancing_hostile_stream_between_the_genuine_ticks_never_completes_a_run():
    """Hostile F, F+1, F+2, ... at 400/s: each genuine sample between them ends the run."""
    hostile = iter(range(FAR_FUTURE, FAR_FUTURE + 1000))
    _, joint, _, refused, taken = _attack(lambda tick: next(hostile))
    assert taken == 0 and refused == [] and joint.reference == 1199


def test_a_plausible_stream_far_ahead_is_never_taken_one_near_ahead_heals_by_itself():
    """
    Copies of the latest sample stamped 100 s ahead advance with the graph (issue 32).

    With the genuine samples between them lost (a flood takes the budget), they are a
    stream as plausible as the simulator's: never taken 100 s ahead; taken within
    MAX_JUMP_S, the genuine stream goes backwards for that long at most, then is taken.
    """
    for ahead_s, taken in ((100.0, False), (0.4 * MAX_JUMP_S, True)):
        clock = ReceiverClock(T)
        joint = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
        assert take_sample(joint, clock, 1000, 0.0) is None
        ahead = int(round(ahead_s / T))
        for k in range(1, 200):               # 1 s of hostile samples, one a tick
            take_sample(joint, clock, 1000 + k + ahead, k * T)
        assert (clock.tick > 1199) == taken
        # the genuine stream again: refused (backwards) for ahead_s at most
        refused = 0
        for k in range(200, 400):
            refused += take_sample(joint, clock, 1000 + k, k * T) is not None
        assert clock.tick == 1399
        assert refused <= (ahead + 1 if taken else 0)


def test_samples_before_the_first_trigger_are_no_reference():
    """With no clock nothing bounds a stamp: a sample may be used, but sets no reference."""
    clock = ReceiverClock(T)
    coeffs = StampRule('/dynamics/coefficients', lead=1, period_s=T)
    assert take_sample(coeffs, clock, FAR_FUTURE, 0.0) is None
    assert coeffs.reference is None
    joint = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    assert take_sample(joint, clock, 0, 0.0) is None
    assert take_sample(coeffs, clock, 0, 0.0) is None          # not "backwards"
    assert 'ahead' in take_sample(coeffs, clock, FAR_FUTURE, 0.0)
    assert coeffs.reference == 0


def test_a_wrong_reference_is_undone_by_the_rearm_of_the_hold_it_causes():
    """A far-future first trigger, or a hostile run confirmed: the hold's re-arm heals."""
    clock = ReceiverClock(T)
    joint = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    coeffs = StampRule('/dynamics/coefficients', lead=1, period_s=T)
    for k in range(CONFIRM_RUN):          # the node's first triggers are hostile
        take_sample(joint, clock, FAR_FUTURE + k, k * T)
    assert 'goes backwards' in take_sample(joint, clock, 500, 0.1)
    joint.rearm()
    coeffs.rearm()
    assert take_sample(joint, clock, 501, 0.1 + T) is None     # behind the clock: taken
    assert clock.tick == 501 and take_sample(coeffs, clock, 501, 0.1 + T) is None
    assert 'ahead' in take_sample(joint, clock, FAR_FUTURE + 9, 0.1 + T)


def test_a_restarted_simulator_is_taken_after_the_rearm_of_its_hold():
    clock = ReceiverClock(T)
    joint = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    coeffs = StampRule('/force_sensor/wrench', lead=1, period_s=T)
    for tick in range(5000, 5100):
        assert take_sample(joint, clock, tick, tick * T) is None
        assert take_sample(coeffs, clock, tick, tick * T) is None
    # the simulator restarts from tick 0: backwards until the hold re-arms the inputs
    wall = 5100 * T + 2.0
    assert 'goes backwards' in take_sample(joint, clock, 0, wall)
    joint.rearm()
    coeffs.rearm()
    for tick in range(0, 50):
        assert take_sample(joint, clock, tick, wall + tick * T) is None
        assert take_sample(coeffs, clock, tick, wall + tick * T) is None
    assert clock.tick == 49 and coeffs.reference == 49
    # its clock is the new simulator's: a stamp of the old one is ahead now
    assert 'ahead' in take_sample(coeffs, clock, 5100, wall + 50 * T)


def test_lockstep_faster_than_the_wall_clock_and_the_hold_with_it_are_taken():
    clock = ReceiverClock(T)
    joint = StampRule('/joint_states', lead=1, period_s=T, trigger=True)
    wrench = StampRule('/force_sensor/wrench', lead=1, period_s=T)
    wall = 0.0
    for tick in range(1000):              # lockstep: 0.2 ms of wall a tick
        wall += 2e-4
        assert take_sample(wrench, clock, tick, wall) is None    # before its joint state
        assert take_sample(joint, clock, tick, wall) is None
        if tick % 7 == 0:                 # the next tick's, racing in
            assert take_sample(wrench, clock, tick + 1, wall) is None
    joint.rearm()
    wrench.rearm()                        # the hold: the simulator steps with the wall clock
    for k in range(1, 200):
        tick = 999 + k
        assert take_sample(joint, clock, tick, wall + k * T) is None
        assert take_sample(wrench, clock, tick, wall + k * T) is None


def test_a_hold_not_seen_is_told_by_the_count_and_acted_on_start_and_end():
    safety = SafetyFollower()
    assert safety.follow(False, 0) == []                  # the simulator starts running
    assert safety.follow(True, 1) == [True]               # hold 1 seen
    assert safety.follow(True, 1) == []                   # the same again
    assert safety.follow(False, 1) == [False]             # its reset
    assert not safety.predates(1) and safety.predates(0)
    # hold 2's sample lost (a partition): only the 'running' of its reset comes
    assert safety.follow(False, 2) == [True, False]
    assert safety.count == 2 and safety.predates(1) and not safety.predates(2)
    assert safety.follow(False, 2) == []
    # a sample without a count changes the state only
    assert safety.follow(True, None) == [True] and safety.count == 2
    assert safety.follow(False, None) == [False]
    # a restarted simulator counts from 0 again: taken as it is, nothing missed
    assert safety.follow(False, 0) == [] and safety.count == 0
    assert not safety.predates(2)
