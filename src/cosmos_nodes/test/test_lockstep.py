"""
The lockstep rules (cosmos_nodes.lockstep), pure: no rclpy, no messages.

Ticks answered once and re-sent ticks answered again; the coefficients a servo answers a
tick with; when a missing input counts as lost.
"""

from cosmos_nodes.lockstep import (choose_inputs, coefficients_due, ns_to_stamp,
                                   pick_coefficients, stamp_to_ns, tick_of, TickAnswers)
import pytest


class Stamp:
    sec = 0
    nanosec = 0


def test_stamps_and_ticks():
    stamp = Stamp()
    ns_to_stamp(12_345_000_000_001, stamp)
    assert (stamp.sec, stamp.nanosec) == (12345, 1)
    assert stamp_to_ns(stamp) == 12_345_000_000_001
    ns_to_stamp(7 * 5_000_000, stamp)
    assert tick_of(stamp, 5_000_000) == 7


@pytest.mark.parametrize('decimation_, expected', [
    (1, [0, 0, 1, 2, 3, 4, 5]),
    (2, [0, 0, 0, 2, 2, 4, 4]),
    (5, [0, 0, 0, 0, 0, 0, 5]),
])
def test_coefficients_due_is_the_last_update_tick_before(decimation_, expected):
    # Tick k is answered with the coefficients of the last update tick (a multiple of the
    # decimation) strictly before k; tick 0 with its own, the only ones there are.
    assert [coefficients_due(k, decimation_) for k in range(7)] == expected
    for k in range(1, 50):
        due = coefficients_due(k, decimation_)
        assert due % decimation_ == 0 and due < k <= due + decimation_


def test_a_tick_is_answered_once_and_a_re_sent_tick_again():
    answers = TickAnswers()
    assert answers.due(0) and not answers.see(0)      # the first trigger of tick 0
    answers.record(0, 'torque 0')
    assert not answers.due(0) and answers.answer == 'torque 0'
    assert answers.see(0) and answers.resends == 1    # the simulator re-sent tick 0
    assert answers.see(0) and answers.resends == 2
    assert not answers.see(1) and answers.resends == 0 and answers.due(1)
    assert answers.answer == 'torque 0'               # until tick 1 is answered


def test_pick_coefficients_due_else_the_newest_before():
    assert pick_coefficients(4, [2, 4, 6]) == 4
    assert pick_coefficients(4, [0, 2, 6]) == 2
    assert pick_coefficients(4, [6, 8]) == 8          # none before: a dynamics node ahead


@pytest.mark.parametrize('wrench_tick, coefficients, resends, expected', [
    (5, [2, 4], 0, 4),        # exact inputs: answered with the due coefficients
    (4, [2, 4], 0, None),     # the wrench of tick 5 not yet here: wait
    (5, [2], 0, None),        # the due coefficients (tick 4) not yet here: wait
    (5, [2], 4, None),        # ... re-sent 4 times: still wait
    (5, [2], 5, 2),           # ... 5 times: lost, answered with the newest before
    (4, [2, 4], 5, 4),        # the wrench lost: answered with the older one
    (6, [2, 4], 9, None),     # a wrench stamped after the tick: the tick is stale
])
def test_lockstep_inputs(wrench_tick, coefficients, resends, expected):
    assert choose_inputs(5, wrench_tick, coefficients, 2, True, resends, 5) == expected


def test_real_time_inputs():
    # the wrench of the tick before: it is on its way, wait; older: answer at once
    assert choose_inputs(5, 4, [2, 4], 2, False, 0, 5) is None
    assert choose_inputs(5, 5, [2, 4], 2, False, 0, 5) == 4
    assert choose_inputs(5, 2, [0, 2], 2, False, 0, 5) == 2


def test_the_coefficient_history_keeps_the_last_ticks_and_drops_the_superseded():
    from cosmos_nodes.lockstep import CoefficientHistory, COEFFICIENT_HISTORY
    history = CoefficientHistory()
    for tick in (0, 2, 4, 6):
        history.add(tick, f'c{tick}')
    assert len(history) == COEFFICIENT_HISTORY == 3 and list(history) == [2, 4, 6]
    assert 0 not in history and history[4] == 'c4'
    history.add(4, 'again')         # a repeat of tick 4 supersedes it and what came after
    assert list(history) == [2, 4] and history[4] == 'again'
    history.add(0, 'restarted')     # a dynamics node started again from an earlier tick
    assert list(history) == [0] and history[0] == 'restarted'
