"""The stamp and flood rules of cosmos_nodes.inputs, without ROS."""

from cosmos_nodes.inputs import FloodGuard, ReceiverClock, SafetyFollower, StampRule
import pytest

T = 0.005   # s, 200 Hz


def test_the_clock_is_the_newest_trigger_advanced_by_wall_time():
    clock = ReceiverClock(T)
    assert clock.now(10.0) is None
    clock.take(100, wall=10.0)
    assert clock.now(10.0) == 100
    assert clock.now(10.012) == pytest.approx(102.4)   # 12 ms of wall time at 5 ms a tick
    assert clock.now(9.0) == 100                       # never before the trigger
    clock.rearm()
    assert clock.now(10.0) is None
    with pytest.raises(ValueError, match='period_s'):
        ReceiverClock(0.0)


def test_one_far_future_sample_is_dropped_and_never_becomes_the_reference():
    clock, rule = ReceiverClock(T), StampRule('/force_sensor/wrench', lead=1, period_s=T)
    clock.take(100, wall=0.0)
    rule.accept(100)
    future = 429496726520
    text = rule.problem(future, clock.now(0.0))
    assert text is not None and 'ahead' in text and f'tick {future}' in text
    assert '/force_sensor/wrench' in text
    # the sample was not accepted: the valid stream goes on
    assert rule.reference == 100
    for tick in (101, 102, 103):
        clock.take(tick, wall=0.0)
        assert rule.problem(tick, clock.now(0.0)) is None
        rule.accept(tick)


def test_lead_and_wall_allowance_bound_what_is_ahead():
    clock, rule = ReceiverClock(T), StampRule('/dynamics/coefficients', lead=1, period_s=T)
    clock.take(10, wall=1.0)
    assert rule.problem(11, clock.now(1.0)) is None          # computed from tick 11 already
    assert 'ahead' in rule.problem(12, clock.now(1.0))
    # in real time (or the hold) the simulator goes on with the wall clock
    assert rule.problem(12, clock.now(1.0 + T)) is None
    assert 'ahead' in rule.problem(20, clock.now(1.0 + T))


def test_backwards_is_judged_against_the_newest_accepted_sample_only():
    rule = StampRule('/joint_states', lead=1, period_s=T)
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
    rule = StampRule('/joint_states', lead=1, period_s=T, confirm_jumps=True)

    def take(tick):
        problem = rule.problem(tick, clock.now(0.0))
        if problem is None:
            rule.accept(tick)
            clock.take(tick, 0.0)
        return problem

    assert take(100) is None
    assert 'ahead' in take(10**9)            # one far-future sample: refused ...
    assert take(101) is None                 # ... and the stream goes on where it was
    assert rule.reference == 101
    assert 'ahead' in take(150)              # a node that lagged: the stream is at 150 ...
    assert take(151) is None                 # ... the next one confirms it
    assert clock.tick == 151
    # without confirm_jumps (a wrench, coefficients) the clock alone decides
    other = StampRule('/force_sensor/wrench', lead=1, period_s=T)
    assert 'ahead' in other.problem(200, 151.0) and 'ahead' in other.problem(201, 151.0)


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
