"""
The graph over hosts (cosmos_bringup.hosts): the assignment, the namespaces, bringup --hosts.

The assignment rules are pure and always run. What needs network namespaces (root and
`ip netns`) skips with the reason where they cannot be made: the namespaces pass UDP
between hosts and stop passing it when a host's link is down; remove() leaves no namespace,
link or process; `scripts/bringup --hosts` starts every node on its host, and Ctrl-C ends
it with nothing left behind.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

from cosmos_bringup.graph import CosmosGraph, graph_nodes
from cosmos_bringup.hosts import (DEFAULT_ASSIGNMENT, HostNetwork, load_assignment,
                                  parse_assignment, profile_xml, unavailable_reason)
import pytest

PUMA = [n[1] for n in graph_nodes('puma560', commander=True)]
PANDA = [n[1] for n in graph_nodes('panda')]


def test_default_split_places_every_node_of_the_graph():
    hosts = load_assignment(None, PUMA)
    assert hosts == {'robot': ('puma_sim', 'force_sensor'),
                     'control': ('position_servo', 'orientation_servo'),
                     'planning': ('dynamics', 'task_commander')}
    # the redundant arm's posture servo is a low-level processor: with the servos
    assert load_assignment('robot,control,planning', PANDA)['control'] == (
        'position_servo', 'orientation_servo', 'posture_servo')
    assert sorted(n for members in DEFAULT_ASSIGNMENT.values() for n in members) == sorted(
        set(PUMA) | set(PANDA))


def test_a_file_gives_any_split():
    from conftest import REPO
    path = os.path.join(REPO, 'config', 'hosts', 'two.yaml')
    assert load_assignment(path, PUMA) == {
        'arm': ('puma_sim', 'force_sensor', 'position_servo', 'orientation_servo'),
        'brain': ('dynamics', 'task_commander')}
    assert load_assignment(path, PANDA)['arm'][-1] == 'posture_servo'


@pytest.mark.parametrize('data, words', [
    ({'robot': ['puma_sim', 'force_sensor', 'sensor2']}, ["'sensor2' is not one of"]),
    ({'a': ['puma_sim', 'force_sensor', 'dynamics'], 'b': ['dynamics']},
     ["'dynamics' is on two hosts (a, b)"]),
    ({'a': ['puma_sim', 'force_sensor', 'dynamics']},
     ['position_servo, orientation_servo', 'task_commander on no host']),
    ({'Robot': ['puma_sim']}, ["host name 'Robot' must match"]),
    ({'averyveryverylongname': ['puma_sim']}, ['at most 10 characters']),
    ({'a': 3}, ['a: 3 is not a list']),
    ([], ['is not a mapping']),
    ({f'h{i}': [] for i in range(17)}, ['17 hosts, at most 16']),
])
def test_a_bad_assignment_is_refused_naming_what_and_why(data, words):
    with pytest.raises(ValueError) as err:
        parse_assignment(data, PUMA)
    for word in words:
        assert word in str(err.value)


def test_bad_hosts_arguments_are_refused(tmp_path):
    with pytest.raises(ValueError, match='robot,arm.*arm is not a default host'):
        load_assignment('robot,arm', PUMA)
    with pytest.raises(ValueError, match='no such file'):
        load_assignment(str(tmp_path / 'none.yaml'), PUMA)
    # only some default hosts: the nodes of the others are on none
    with pytest.raises(ValueError, match='dynamics, task_commander on no host'):
        load_assignment('robot,control', PUMA)
    # a composed process runs on one host
    network = HostNetwork(list(DEFAULT_ASSIGNMENT), str(tmp_path))
    with pytest.raises(ValueError, match=r'position_servo\+dynamics is on 2 hosts'):
        CosmosGraph(hosts=load_assignment(None, PUMA), network=network,
                    compose=[('position_servo', 'dynamics')], commander=True,
                    log_dir=str(tmp_path))


def test_profile_has_udp_on_the_host_address_only_and_the_peer_list():
    ns = {'p': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    root = ET.fromstring(profile_xml('10.0.0.2', ['10.0.0.1', '10.0.0.2', '10.0.0.254']))
    transports = root.findall('.//p:transport_descriptor', ns)
    assert [t.find('p:type', ns).text for t in transports] == ['UDPv4']
    assert [a.text for a in root.findall('.//p:interfaceWhiteList/p:address', ns)] == [
        '10.0.0.2']
    assert [a.text for a in root.findall('.//p:initialPeersList//p:address', ns)] == [
        '10.0.0.1', '10.0.0.2', '10.0.0.254']
    # no built-in transport (shared memory) besides it
    assert root.find('.//p:useBuiltinTransports', ns).text == 'false'


# ---------------------------------------------------------------------- namespaces
def needs_namespaces():
    reason = unavailable_reason()
    if reason:
        pytest.skip(f'network namespaces: {reason}')


def left_behind(index: int) -> list:
    """Namespaces and links of network ``index`` still present."""
    namespaces = subprocess.run(['ip', 'netns', 'list'], capture_output=True,
                                text=True).stdout
    links = subprocess.run(['ip', '-o', 'link'], capture_output=True, text=True).stdout
    return (re.findall(rf'^cosmos{index}-\S+', namespaces, re.M)
            + re.findall(rf'^\d+: (cosmos{index}(?:h\d+)?)[@:]', links, re.M))


UDP_ECHO = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.bind((sys.argv[1], 7777))
print('bound', flush=True)
while True:
    data, peer = s.recvfrom(100)
    s.sendto(data, peer)
"""
UDP_ASK = """
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
s.settimeout(1.0)
try:
    s.sendto(b'ping', (sys.argv[1], 7777))
    print(s.recvfrom(100)[0].decode())
except OSError as err:
    print(type(err).__name__)
"""


def test_namespaces_pass_udp_partition_and_leave_nothing(tmp_path):
    needs_namespaces()
    network = HostNetwork(['robot', 'control'], str(tmp_path)).create()
    try:
        echo = subprocess.Popen(network.exec_prefix('robot') + [
            sys.executable, '-c', UDP_ECHO, network.address('robot')],
            stdout=subprocess.PIPE, text=True)
        assert echo.stdout.readline().strip() == 'bound'

        def ask(host):
            prefix = network.exec_prefix(host) if host else []
            return subprocess.run(prefix + [sys.executable, '-c', UDP_ASK,
                                            network.address('robot')],
                                  capture_output=True, text=True, timeout=30).stdout.strip()
        assert ask('control') == 'ping'       # host to host, over the bridge
        assert ask(None) == 'ping'            # the operator, from the root namespace
        network.set_link('robot', False)      # the robot host partitioned
        assert ask('control') == 'TimeoutError'
        network.set_link('robot', True)
        deadline = time.monotonic() + 10.0    # the bridge port forwards again
        while ask('control') != 'ping':
            assert time.monotonic() < deadline, 'no UDP after the link came up'
        assert network.pids('robot') == [echo.pid]
    finally:
        index = network.index
        assert network.remove() == []
    echo.wait(timeout=10)                     # remove() stopped it
    assert left_behind(index) == []


def test_bringup_hosts_starts_each_node_on_its_host_and_ctrl_c_leaves_nothing(tmp_path):
    needs_namespaces()
    proc = subprocess.Popen([sys.executable, '-m', 'cosmos_bringup.graph', '--hosts',
                             '--log-dir', str(tmp_path)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True, text=True)
    lines = []
    try:
        deadline = time.monotonic() + 120.0
        while not any('every node is up' in line for line in lines):
            assert proc.poll() is None and time.monotonic() < deadline, ''.join(lines)
            lines.append(proc.stdout.readline())
        text = ''.join(lines)
        index = int(re.search(r'\(cosmos(\d+)-robot, ', text).group(1))
        pids = {}
        for host in DEFAULT_ASSIGNMENT:
            ns = f'cosmos{index}-{host}'
            pids[host] = subprocess.run(['ip', 'netns', 'pids', ns], capture_output=True,
                                        text=True).stdout.split()
        commands = {host: [open(f'/proc/{p}/cmdline', 'rb').read().replace(b'\0', b' ')
                           for p in found] for host, found in pids.items()}
        for host, members in load_assignment(None, PUMA).items():
            for exe in members:   # `ros2 run`: <prefix>/lib/<package>/<exe> there, only
                assert sum(f'/{exe} '.encode() in c for c in commands[host]) == 1, (
                    host, exe, commands)
        os.killpg(proc.pid, signal.SIGINT)
        output = text + proc.communicate(timeout=60.0)[0]
    finally:
        if proc.poll() is None:     # a failure above: bringup's Ctrl-C removes what it made
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(timeout=30.0)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    assert proc.returncode == 0, output
    assert 'Traceback' not in output
    assert left_behind(index) == []
    alive = [p for found in pids.values() for p in found if os.path.exists(f'/proc/{p}')]
    assert alive == []


def test_bringup_hosts_refuses_a_bad_file_before_starting_anything(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('robot: [puma_sim, force_sensor, dynamics]\n')
    done = subprocess.run([sys.executable, '-m', 'cosmos_bringup.graph', '--hosts', str(path),
                           '--log-dir', str(tmp_path / 'logs')], capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 2
    assert 'position_servo, orientation_servo, task_commander on no host' in done.stderr
    assert not (tmp_path / 'logs' / 'hosts').exists()


def test_a_network_whose_maker_was_killed_is_removed_by_the_next(tmp_path):
    needs_namespaces()
    maker = subprocess.Popen([sys.executable, '-c', (
        'import sys, time\n'
        'from cosmos_bringup.hosts import HostNetwork\n'
        "print(HostNetwork(['lost'], sys.argv[1]).create().index, flush=True)\n"
        'time.sleep(120)\n'), str(tmp_path)], stdout=subprocess.PIPE, text=True)
    index = int(maker.stdout.readline())
    maker.kill()                              # SIGKILL: no clean-up of its own
    maker.wait()
    assert f'cosmos{index}-lost' in left_behind(index)
    network = HostNetwork(['next'], str(tmp_path), index=index).create()
    try:
        assert left_behind(index) == [f'cosmos{index}-next', f'cosmos{index}',
                                      f'cosmos{index}h1']
    finally:
        network.remove()
    assert left_behind(index) == []


def test_profile_command_writes_a_real_machines_profile_and_refuses_a_bad_address(tmp_path):
    from cosmos_bringup.hosts import main
    out = tmp_path / 'robot.xml'
    assert main(['profile', '--address', '192.168.1.10', '--peers', '192.168.1.10',
                 '192.168.1.11', '--output', str(out)]) == 0
    assert out.read_text() == profile_xml('192.168.1.10', ['192.168.1.10', '192.168.1.11'])
    done = subprocess.run([sys.executable, '-m', 'cosmos_bringup.hosts', 'profile',
                           '--address', '192.168.1.300', '--peers', '192.168.1.10'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "--address '192.168.1.300': not an IPv4 address" in done.stderr


def test_bringup_hosts_refuses_a_process_over_two_hosts_before_starting_anything(tmp_path):
    done = subprocess.run([sys.executable, '-m', 'cosmos_bringup.graph', '--hosts',
                           '--compose', 'position_servo,dynamics', '--log-dir',
                           str(tmp_path / 'logs')], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert 'compose: position_servo+dynamics is on 2 hosts (control, planning)' in done.stderr
    assert not (tmp_path / 'logs' / 'hosts').exists()
