"""
scripts/benchmark's pure parts without ROS: pairing the limit's runs with the graph's.

The run dictionaries hold only the fields the table reads; their rates are made up, the
expected fractions follow from them by hand.
"""

from __future__ import annotations

from cosmos_benchmark.benchmark import paired_fractions, table
import pytest


def run(ticks_per_s: float) -> dict:
    """Return a lockstep or limit run as bench_graph.analyse does (the fields table reads)."""
    return {'sim_ticks_per_s': ticks_per_s, 'cpu_total_pct': 150.0, 'machine_busy_pct': 160.0,
            'steal_pct': 0.0, 'nodes': {'sim': {'cpu_pct': 40.0}},
            'sensor_to_torque_both_ms': {'p50': 1.0, 'p99': 2.0}}


def results(limit_rates, graph_rates) -> dict:
    limits, graphs = [run(r) for r in limit_rates], [run(r) for r in graph_rates]
    out = {'limit_runs': limits, 'lockstep_runs': graphs,
           'limit': max(limits, key=lambda r: r['sim_ticks_per_s']),
           'lockstep': max(graphs, key=lambda r: r['sim_ticks_per_s'])}
    paired = paired_fractions(limits, graphs)
    if paired:
        out['lockstep_fraction_paired'] = paired
    return out


def lockstep_row(text: str) -> list:
    row = next(line for line in text.splitlines() if 'ticks per wall second' in line)
    return [cell.strip() for cell in row.strip('|').split('|')]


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
