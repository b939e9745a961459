"""A graph that went into the safe hold while measured is named, not reported (bench_graph)."""

from cosmos_benchmark.bench_graph import holds_in_window, safe_holds, Window
from cosmos_benchmark.benchmark import table
from cosmos_nodes.timing import TickRecorder
import numpy as np

HOLD = '[ERROR] [1798201493.039231575] [puma_sim]: safe hold at tick {}: {}\n'


def records_until(last_tick: int, t1_ns: int) -> dict:
    """Return the simulator's PUBLISH rows of ticks 0..last_tick, 1 ms apart, the last at t1_ns."""
    ticks = np.arange(last_tick + 1)
    times = t1_ns - (last_tick - ticks) * 1_000_000
    rows = np.stack([np.full_like(ticks, TickRecorder.PUBLISH), ticks, 0 * ticks, times], 1)
    return {'puma_sim': rows.astype(np.int64)}


def test_a_hold_in_the_window_is_found_and_the_stop_is_not(tmp_path):
    window = Window(t0_ns=0, t1_ns=10_000_000_000, cpu={}, machine_busy=0.0)
    (tmp_path / 'puma_sim.log').write_text(
        'up: publishing tick 0\n' + HOLD.format(1200, 'lockstep: no contribution from x')
        + HOLD.format(4000, 'shutting down'))
    (tmp_path / 'dynamics.log').write_text('hold requested: shutting down\n')
    (tmp_path / 'notes.txt').write_text(HOLD.format(5, 'not a log of the graph'))
    assert safe_holds(str(tmp_path)) == [(1200, 'lockstep: no contribution from x'),
                                         (4000, 'shutting down')]
    # the window's last published tick is 3000: the stop's hold at 4000 came after it
    records = records_until(3000, window.t1_ns)
    assert holds_in_window(str(tmp_path), records, window) == [
        'tick 1200: lockstep: no contribution from x']
    # a later row (after the window) does not move the window's last tick
    late = np.array([[TickRecorder.PUBLISH, 3999, 0, window.t1_ns + 1]], dtype=np.int64)
    records['puma_sim'] = np.vstack([records['puma_sim'], late])
    assert holds_in_window(str(tmp_path), records, window) == [
        'tick 1200: lockstep: no contribution from x']


def test_only_the_stop_hold_means_a_running_graph(tmp_path):
    window = Window(t0_ns=0, t1_ns=5_000_000_000, cpu={}, machine_busy=0.0)
    (tmp_path / 'puma_sim.log').write_text(HOLD.format(2600, 'shutting down'))
    assert holds_in_window(str(tmp_path), records_until(2500, window.t1_ns), window) == []
    # stopped right after the window: latched at its last published tick (seen at 1 kHz)
    assert holds_in_window(str(tmp_path), records_until(2600, window.t1_ns), window) == []
    assert holds_in_window(str(tmp_path), records_until(2601, window.t1_ns), window) == [
        'tick 2600: shutting down']
    # without the simulator's record no tick can be placed: every hold counts
    assert holds_in_window(str(tmp_path), {}, window) == ['tick 2600: shutting down']
    assert safe_holds(str(tmp_path / 'missing')) == []


def test_a_held_real_time_run_is_a_row_that_says_so_without_figures():
    held = {'mode': 'real time', 'servo_rate_hz': 200.0, 'layout': 'split',
            'held': 'tick 5: /position_servo/torque: no contribution for 5 ticks (limit 4)'}
    text = table({'realtime': [held]})
    row = next(line for line in text.splitlines() if 'safe hold while measured' in line)
    assert 'real time 200 Hz, split' in row and 'tick 5: /position_servo/torque' in row
    assert 'HELD: no figures' in row
    assert 'sensor-to-torque' not in text and 'jitter' not in text
