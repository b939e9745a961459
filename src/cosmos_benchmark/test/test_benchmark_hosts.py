"""
scripts/benchmark --hosts without running anything: its arguments, refusals and rows.

Nothing here makes a namespace or starts a process: unavailable_reason is replaced where
--hosts is accepted, and the table is fed made-up runs.
"""

from __future__ import annotations

from cosmos_benchmark import benchmark
from cosmos_benchmark.benchmark import paired_ratios, parse_args, table
from cosmos_bringup import hosts
import pytest


@pytest.fixture
def namespaces_possible(monkeypatch):
    monkeypatch.setattr(hosts, 'unavailable_reason', lambda: None)


def refused(capsys, argv) -> str:
    with pytest.raises(SystemExit) as exit_info:
        parse_args(argv)
    assert exit_info.value.code == 2
    return capsys.readouterr().err


def test_without_hosts_nothing_is_checked(monkeypatch):
    def must_not_run():
        raise AssertionError('unavailable_reason called without --hosts')
    monkeypatch.setattr(hosts, 'unavailable_reason', must_not_run)
    args = parse_args([])
    assert args.hosts is None and args.assignment is None


def test_bare_hosts_is_the_default_split_of_the_benchmarks_five_nodes(namespaces_possible):
    args = parse_args(['--hosts'])
    assert args.hosts == hosts.DEFAULT_HOSTS
    # the posture servo and the task commander are not in the benchmark's graph
    assert args.assignment == {'robot': ('puma_sim', 'force_sensor'),
                               'control': ('position_servo', 'orientation_servo'),
                               'planning': ('dynamics',)}


def test_an_unknown_host_is_refused_naming_it(capsys, namespaces_possible):
    err = refused(capsys, ['--hosts', 'robot,nowhere'])
    assert 'nowhere' in err and 'not a default host' in err


def test_a_node_on_no_host_is_refused(capsys, namespaces_possible):
    err = refused(capsys, ['--hosts', 'robot,control'])
    assert 'dynamics' in err and 'on no host' in err


def test_a_yaml_assignment_is_read_and_checked(capsys, tmp_path, namespaces_possible):
    good = tmp_path / 'two.yaml'
    good.write_text('arm: [puma_sim, force_sensor, position_servo, orientation_servo]\n'
                    'brain: [dynamics]\n')
    assert parse_args(['--hosts', str(good)]).assignment == {
        'arm': ('puma_sim', 'force_sensor', 'position_servo', 'orientation_servo'),
        'brain': ('dynamics',)}
    twice = tmp_path / 'twice.yaml'
    twice.write_text('a: [puma_sim, force_sensor, dynamics]\n'
                     'b: [position_servo, orientation_servo, dynamics]\n')
    assert 'on two hosts' in refused(capsys, ['--hosts', str(twice)])
    assert 'no such file' in refused(capsys, ['--hosts', str(tmp_path / 'none.yaml')])


def test_hosts_where_namespaces_cannot_be_made_exits_with_the_reason(capsys, monkeypatch):
    reason = 'network namespaces need root (this process is not root)'
    monkeypatch.setattr(hosts, 'unavailable_reason', lambda: reason)
    err = refused(capsys, ['--hosts'])
    assert '--hosts' in err and reason in err


def run(ticks_per_s: float, p99: float = 2.0) -> dict:
    return {'sim_ticks_per_s': ticks_per_s, 'cpu_total_pct': 150.0, 'machine_busy_pct': 160.0,
            'steal_pct': 0.0, 'nodes': {'sim': {'cpu_pct': 40.0}},
            'sensor_to_torque_both_ms': {'p50': 1.0, 'p99': p99}}


def hop(p50_ms: float, where: str) -> dict:
    return {'hop_ms': {'p50': p50_ms, 'p99': 2 * p50_ms}, 'where': where}


def hosts_results() -> dict:
    out = {'assignment': {'robot': ['puma_sim', 'force_sensor'],
                          'control': ['position_servo', 'orientation_servo'],
                          'planning': ['dynamics']},
           'hop_loopback_runs': [hop(0.100, 'loopback'), hop(0.200, 'loopback')],
           'hop_runs': [hop(0.150, 'robot -> control'), hop(0.200, 'robot -> control')],
           'limit_loopback_runs': [run(1000.0), run(800.0)],
           'limit_runs': [run(900.0), run(800.0)],
           'lockstep_loopback_runs': [run(600.0), run(500.0)],
           'lockstep_runs': [run(540.0), run(500.0)]}
    for key, first, second, value in (
            ('hop_paired', 'hop_loopback_runs', 'hop_runs', benchmark._hop_p50),
            ('limit_paired', 'limit_loopback_runs', 'limit_runs', benchmark._ticks_per_s),
            ('lockstep_paired', 'lockstep_loopback_runs', 'lockstep_runs',
             benchmark._ticks_per_s)):
        out[key] = paired_ratios(out[first], out[second], value)
    return out


def cells(text: str, what: str, quantity: str) -> list:
    line = next(line for line in text.splitlines()
                if line.startswith(f'| {what} |') and quantity in line)
    return [cell.strip() for cell in line.strip('|').split('|')]


def test_the_hosts_rows_pair_each_run_with_its_one_host_neighbour():
    text = table({'hosts': hosts_results()})
    label = 'split over hosts robot/control/planning'
    # hop: p50 ratios 1.5 and 1.0 -> median 1.25; best (lowest) of each shown in us
    assert cells(text, 'hop, robot -> control', 'one delivery')[2:5] == [
        '150 / 300', '100 / 200 (loopback)', '1.25']
    assert cells(text, f'limit, {label}', 'bare rclpy')[2:5] == [
        '900', '1000 (one host)', '0.95']
    assert cells(text, f'lockstep, {label}', 'ticks per wall second')[2:5] == [
        '540', '600 (one host)', '0.95']
    assert '0.90, 1.00' in text


def test_without_hosts_there_are_no_hosts_rows():
    assert 'over hosts' not in table({'layouts': {}})
