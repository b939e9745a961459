"""
scripts/benchmark's pure parts without ROS: pairing runs, judging targets, compute limits.

The run dictionaries hold only the fields the table reads; their rates are made up, the
expected fractions follow from them by hand.
"""

from __future__ import annotations

from cosmos_benchmark.bench_compute import compute_limit_us
from cosmos_benchmark.bench_graph import layout_groups
from cosmos_benchmark.benchmark import paired_fractions, paired_ratios, table
from cosmos_bringup.graph import processes_of
import pytest


def run(ticks_per_s: float) -> dict:
    """Return a lockstep or limit run as bench_graph.analyse does (the fields table reads)."""
    return {'sim_ticks_per_s': ticks_per_s, 'cpu_total_pct': 150.0, 'machine_busy_pct': 160.0,
            'steal_pct': 0.0, 'nodes': {'sim': {'cpu_pct': 40.0}},
            'sensor_to_torque_both_ms': {'p50': 1.0, 'p99': 2.0}}


def layout(limit_rates, graph_rates) -> dict:
    limits, graphs = [run(r) for r in limit_rates], [run(r) for r in graph_rates]
    out = {'limit_runs': limits, 'lockstep_runs': graphs,
           'limit': max(limits, key=lambda r: r['sim_ticks_per_s']),
           'lockstep': max(graphs, key=lambda r: r['sim_ticks_per_s'])}
    paired = paired_fractions(limits, graphs)
    if paired:
        out['lockstep_fraction_paired'] = paired
    return out


def results(limit_rates, graph_rates) -> dict:
    return {'layouts': {'split': layout(limit_rates, graph_rates)}}


def row(text: str, what: str, quantity: str) -> list:
    line = next(line for line in text.splitlines()
                if line.startswith(f'| {what} |') and quantity in line)
    return [cell.strip() for cell in line.strip('|').split('|')]


def lockstep_row(text: str) -> list:
    return row(text, 'lockstep, split', 'ticks per wall second')


def test_each_limit_run_is_paired_with_the_graph_run_after_it():
    # The machine was fast for the first pair, slow for the second: best over best would
    # be 600 / 1000 = 0.6, the pairs give 0.6 and 0.8.
    paired = paired_fractions([run(1000.0), run(500.0)], [run(600.0), run(400.0)])
    assert paired['each'] == [0.6, 0.8]
    assert paired['median'] == pytest.approx(0.7)
    assert (paired['min'], paired['max']) == (0.6, 0.8)


def test_no_pair_without_runs_of_both():
    assert paired_fractions([], [run(500.0)]) is None
    assert paired_fractions([run(900.0)], []) is None


def test_the_table_judges_the_fraction_by_the_pairs_median():
    text = table(results([1000.0, 500.0, 800.0], [600.0, 400.0, 600.0]))
    cells = lockstep_row(text)
    # best rates, the pairs' median (0.6, 0.8, 0.75 -> 0.75), and 600 < 1000: not met
    assert cells[2:5] == ['600', '1000 (limit)', '0.75']
    assert cells[-1] == 'NO'
    assert '0.60, 0.80, 0.75' in text


def test_the_target_is_met_only_when_both_rate_and_fraction_are():
    assert lockstep_row(table(results([1200.0], [1000.0])))[-1] == 'yes'
    assert lockstep_row(table(results([1500.0], [1000.0])))[-1] == 'NO'    # 0.67 of it
    assert lockstep_row(table(results([1200.0], [990.0])))[-1] == 'NO'     # below 1000


#: Work per tick of each node, us (made up; the limits below follow by hand).
WORK = {'puma_sim': 300.0, 'force_sensor': 100.0, 'dynamics': 250.0, 'position_servo': 200.0,
        'orientation_servo': 150.0}


def test_the_compute_limit_is_the_work_on_the_ticks_path_in_each_layout():
    # split: sim, sensor, then the servos side by side in their own processes
    assert compute_limit_us(WORK, layout_groups('split')) == 300 + 100 + 200
    # chain: the four in one thread, one after the other; dynamics apart, off the path
    assert compute_limit_us(WORK, layout_groups('chain')) == 300 + 100 + 200 + 150
    # all: the dynamics node's work shares the thread too
    assert compute_limit_us(WORK, layout_groups('all')) == 1000
    # the servos composed together but apart from the chain: one after the other
    assert compute_limit_us(WORK, [('position_servo', 'orientation_servo')]) == 750


def test_a_layouts_processes_follow_its_groups():
    names = ['puma_sim', 'force_sensor', 'dynamics', 'position_servo', 'orientation_servo']
    assert processes_of(names, layout_groups('split')) == [(n,) for n in names]
    chain = processes_of(names, layout_groups('chain'))
    assert len(chain) == 2 and ('dynamics',) in chain
    assert processes_of(names, layout_groups('all')) == [tuple(layout_groups('all')[0])]


def test_the_chain_is_judged_against_split_and_its_compute_limit():
    out = {'layouts': {'split': layout([1000.0, 900.0], [400.0, 300.0]),
                       'chain': layout([1200.0, 1100.0], [900.0, 700.0])},
           'compute': {'work_us': WORK, 'transport_us': 50.0,
                       'limit_us': {'split': 600.0, 'chain': 1000.0}}}
    out['chain_over_split'] = paired_ratios(out['layouts']['split']['lockstep_runs'],
                                            out['layouts']['chain']['lockstep_runs'])
    text = table(out)
    # pairs 900/400 = 2.25 and 700/300 = 2.33: median 2.29 >= 2
    cells = row(text, 'lockstep, chain composed / split', 'each pair')
    assert cells[2] == '2.25, 2.33' and cells[4] == '2.29 (median)' and cells[-1] == 'yes'
    # best chain run 900 ticks/s: 1111 us a tick against the limit's 1000 us, 1.11 <= 1.3
    cells = row(text, 'lockstep, chain composed', 'compute limit')
    assert cells[2:5] == ['1111', '1000 (compute limit)', '1.11'] and cells[-1] == 'yes'
    # split has no such target
    assert row(text, 'lockstep, split', 'compute limit')[-1] == ''
    out['layouts']['chain'] = layout([1200.0], [700.0])     # 1429 us: 1.43 > 1.3
    assert row(table(out), 'lockstep, chain composed', 'compute limit')[-1] == 'NO'


def test_real_time_says_when_the_compute_limit_leaves_no_room():
    rt = {'servo_rate_hz': 1000.0, 'layout': 'chain', 'nodes': {},
          'sensor_to_torque_both_ms': {'p50': None, 'p99': None, 'max': None},
          'cpu_total_pct': 100.0, 'machine_busy_pct': 100.0}
    out = {'realtime': [rt], 'compute': {'work_us': WORK, 'transport_us': 0.0,
                                         'limit_us': {'chain': 1100.0}}}
    assert 'NO ROOM' in row(table(out), 'real time 1000 Hz, chain composed', 'period')[-1]
    out['compute']['limit_us']['chain'] = 700.0
    assert row(table(out), 'real time 1000 Hz, chain composed', 'period')[-1] == 'room'
