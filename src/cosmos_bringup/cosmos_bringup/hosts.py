"""
The graph over several hosts: which node runs where, and hosts made of network namespaces.

COSMOS ran its high-level processor (the dynamic coefficients) and its low-level processors
(the servos, the sensor processing) on separate boards. Here a *host* is a machine of a
deployment: on real machines it is a computer; on one machine, for tests and for trying a
split out, it is a Linux network namespace with an address of its own on a virtual bridge
(a veth pair each), so that every message between hosts crosses a network interface, as
between computers, and a host's link can be taken down (a partition).

Two parts:

- the assignment (pure: no ROS, no root): which host runs which node. DEFAULT_ASSIGNMENT
  (from the registry of executables, cosmos_bringup.executables) is the split of the issue
  and of COSMOS: robot = simulator + force sensor (the arm, its drive and its sensor),
  control = the servos (the low-level processors), planning = the dynamics node (the
  high-level processor) and the task commander. A YAML file gives any other
  (load_assignment).
- HostNetwork (root and `ip netns`): the namespaces, the bridge, the addresses, one Fast
  DDS profile per host, and their removal.

Discovery across hosts is by a peer list (each profile lists every host's address), not by
multicast: it works on networks that drop multicast (many Wi-Fi and cloud networks do),
it bounds the participants to the listed machines, and it needs no multicast route. Each
profile has UDPv4 on the host's own address only, no shared memory (which does not cross
machines, and blocked a publisher after its reader was killed: docs/safety.md). The
process that starts the graph (bringup, an experiment, a test) is the *operator* host: the
root namespace, with an address on the bridge and a profile of its own.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import ipaddress
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

from cosmos_bringup.executables import DEFAULT_ASSIGNMENT, NAMES
import yaml

#: --hosts without a file: these names, the default split.
DEFAULT_HOSTS = ','.join(DEFAULT_ASSIGNMENT)
#: A host's name: a short lower-case word (it is part of interface and namespace names).
HOST_NAME = re.compile(r'^[a-z][a-z0-9]{0,9}$')
MAX_HOSTS = 16
#: The operator (the process starting the graph) is host OPERATOR_INDEX of the subnet.
OPERATOR_INDEX = 254
#: Subnets 10.SUBNET_OCTET.<k>.0/24, k in NETWORK_INDICES: one per network on the machine.
SUBNET_OCTET = 213
NETWORK_INDICES = range(1, 250)
#: Participants per host an announcement is sent to (Fast DDS's maxInitialPeersRange).
PARTICIPANTS_PER_HOST = 8
#: Where each network notes the process that made it (a network whose maker is gone, e.g.
#: killed with SIGKILL, is removed by the next create() that meets it).
OWNERS_DIR = '/run/cosmos_hosts'

HOSTS_HELP = ('run the nodes on separate hosts (network namespaces on a bridge, Fast DDS '
              f'over UDP between them; needs root): {DEFAULT_HOSTS!r} (the default split: '
              f"{'; '.join(f'{h} = {chr(43).join(n)}' for h, n in DEFAULT_ASSIGNMENT.items())}) "
              'or a YAML file {host: [executables]}')


def parse_assignment(data: Mapping, nodes: Sequence[str]) -> Dict[str, Tuple[str, ...]]:
    """
    Return {host: executables} for the graph's ``nodes`` from ``data`` ({host: [exe]}).

    Every node of the graph must be on exactly one host; a name that is not a node of
    any graph is refused; a node another arm's graph has (the posture servo, the task
    commander) may be named and is left out when this graph has none. ValueError names the
    host or node, the value and the rule.
    """
    if not isinstance(data, Mapping) or not data:
        raise ValueError(f'hosts: {data!r} is not a mapping {{host: [executables]}}')
    if len(data) > MAX_HOSTS:
        raise ValueError(f'hosts: {len(data)} hosts, at most {MAX_HOSTS}')
    out: Dict[str, Tuple[str, ...]] = {}
    where: Dict[str, str] = {}
    for host, members in data.items():
        if not isinstance(host, str) or not HOST_NAME.match(host):
            raise ValueError(f'hosts: host name {host!r} must match {HOST_NAME.pattern} '
                             '(lower case, at most 10 characters)')
        if isinstance(members, str):
            members = [members]
        if not isinstance(members, (list, tuple)) or not all(
                isinstance(m, str) for m in members):
            raise ValueError(f'hosts: {host}: {members!r} is not a list of executables')
        for exe in members:
            if exe not in NAMES:
                raise ValueError(f'hosts: {host}: {exe!r} is not one of {", ".join(NAMES)}')
            if exe in where:
                raise ValueError(f'hosts: {exe!r} is on two hosts ({where[exe]}, {host})')
            where[exe] = host
        out[host] = tuple(m for m in members if m in nodes)
    missing = [n for n in nodes if n not in where]
    if missing:
        raise ValueError(f'hosts: {", ".join(missing)} on no host (each node of the graph '
                         'must be on one)')
    return {h: m for h, m in out.items() if m}


def load_assignment(spec: Optional[str], nodes: Sequence[str]) -> Dict[str, Tuple[str, ...]]:
    """
    Return the assignment --hosts ``spec`` names, for the graph's ``nodes``.

    ``spec``: None or DEFAULT_HOSTS (or a subset of its names in any order, each host keeping
    its default nodes; the graph's nodes must all be placed), or a YAML file {host:
    [executables]} (a top-level key ``hosts`` may hold it).
    """
    if spec is None or not spec.endswith(('.yaml', '.yml')):
        names = [n for n in (spec or DEFAULT_HOSTS).split(',') if n]
        unknown = [n for n in names if n not in DEFAULT_ASSIGNMENT]
        if unknown:
            raise ValueError(f'--hosts {spec!r}: {", ".join(unknown)} is not a default host '
                             f'({DEFAULT_HOSTS}); another split takes a YAML file')
        return parse_assignment({n: DEFAULT_ASSIGNMENT[n] for n in names}, nodes)
    if not os.path.isfile(spec):
        raise ValueError(f'--hosts {spec!r}: no such file')
    with open(spec) as f:
        data = yaml.safe_load(f)
    if isinstance(data, Mapping) and set(data) == {'hosts'}:
        data = data['hosts']
    return parse_assignment(data, nodes)


def host_of(assignment: Mapping[str, Sequence[str]], executable: str) -> str:
    """Return the host running ``executable`` (KeyError if none)."""
    for host, members in assignment.items():
        if executable in members:
            return host
    raise KeyError(executable)


def check_compose(assignment: Mapping[str, Sequence[str]], groups) -> None:
    """Raise ValueError for a composed group (executables) whose nodes are on several hosts."""
    for group in groups:
        on = {host_of(assignment, exe) for exe in group}
        if len(on) > 1:
            raise ValueError(f'compose: {"+".join(group)} is on {len(on)} hosts '
                             f'({", ".join(sorted(on))}); a process runs on one')


def profile_xml(address: str, peers: Sequence[str]) -> str:
    """
    Return a Fast DDS profile: UDPv4 on ``address`` only, discovery by the ``peers`` list.

    No shared-memory transport, no multicast peer: each announcement goes to the
    PARTICIPANTS_PER_HOST participant ports of every peer address.
    """
    locators = '\n'.join(
        f'          <locator><udpv4><address>{p}</address></udpv4></locator>' for p in peers)
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- A COSMOS host (cosmos_bringup.hosts): UDPv4 on {address} only, peers by list. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>cosmos_udpv4_host</transport_id>
      <type>UDPv4</type>
      <maxInitialPeersRange>{PARTICIPANTS_PER_HOST}</maxInitialPeersRange>
      <interfaceWhiteList>
        <address>{address}</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="cosmos_host" is_default_profile="true">
    <rtps>
      <builtin>
        <initialPeersList>
{locators}
        </initialPeersList>
      </builtin>
      <userTransports>
        <transport_id>cosmos_udpv4_host</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
"""


def unavailable_reason() -> Optional[str]:
    """Return why HostNetwork cannot run here (not root, no `ip`, no netns), else None."""
    if os.geteuid() != 0:
        return 'network namespaces need root (this process is not root)'
    if shutil.which('ip') is None:
        return "no 'ip' command (iproute2)"
    probe = f'cosmosprobe{os.getpid()}'
    made = subprocess.run(['ip', 'netns', 'add', probe], capture_output=True, text=True)
    if made.returncode != 0:
        return f'ip netns add failed: {made.stderr.strip()}'
    subprocess.run(['ip', 'netns', 'del', probe], capture_output=True)
    return None


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    done = subprocess.run(['ip', *args], capture_output=True, text=True)
    if check and done.returncode != 0:
        raise RuntimeError(f'ip {" ".join(args)}: {done.stderr.strip()}')
    return done


@dataclass
class HostNetwork:
    """
    Hosts as network namespaces on one bridge; create() makes them, remove() undoes it all.

    Host i (from 1, in the order given) is namespace ``cosmos<k>-<host>`` with interface
    eth0 at 10.213.<k>.<i>/24; its peer ``cosmos<k>h<i>`` is on bridge ``cosmos<k>``, which
    has the operator's address 10.213.<k>.254 in the root namespace. <k> is the first
    network index free on the machine. Profiles go to ``run_dir``.
    """

    hosts: Sequence[str]
    run_dir: str
    index: Optional[int] = None
    created: List[Tuple[str, str]] = field(default_factory=list)   # ('netns'|'link', name)

    def __post_init__(self):
        self.hosts = list(self.hosts)
        for host in self.hosts:
            if not HOST_NAME.match(host):
                raise ValueError(f'host name {host!r} must match {HOST_NAME.pattern}')
        if len(set(self.hosts)) != len(self.hosts) or len(self.hosts) > MAX_HOSTS:
            raise ValueError(f'hosts {self.hosts}: distinct names, at most {MAX_HOSTS}')

    # ------------------------------------------------------------------ names
    @property
    def bridge(self) -> str:
        return f'cosmos{self.index}'

    def namespace(self, host: str) -> str:
        return f'cosmos{self.index}-{host}'

    def link(self, host: str) -> str:
        """Return the host's veth end on the bridge (what a partition takes down)."""
        return f'cosmos{self.index}h{self.hosts.index(host) + 1}'

    def address(self, host: Optional[str] = None) -> str:
        """Return the IPv4 address of ``host`` (None: of the operator, on the bridge)."""
        last = OPERATOR_INDEX if host is None else self.hosts.index(host) + 1
        return f'10.{SUBNET_OCTET}.{self.index}.{last}'

    def profile(self, host: Optional[str] = None) -> str:
        """Return the host's Fast DDS profile file (None: the operator's)."""
        return os.path.join(self.run_dir, f'fastdds_{host or "operator"}.xml')

    def environment(self, host: Optional[str] = None,
                    base: Optional[Mapping[str, str]] = None) -> Dict[str, str]:
        """Return ``base`` (default os.environ) with the host's Fast DDS profile chosen."""
        env = dict(os.environ if base is None else base)
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = self.profile(host)
        # rmw_fastrtps keeps a profile's transports only with a range other than LOCALHOST
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SUBNET'
        env.pop('ROS_STATIC_PEERS', None)
        env.pop('ROS_LOCALHOST_ONLY', None)
        return env

    def exec_prefix(self, host: str) -> List[str]:
        """Return the command prefix that runs a command on ``host``."""
        return ['ip', 'netns', 'exec', self.namespace(host)]

    # ------------------------------------------------------------------ make
    def create(self) -> 'HostNetwork':
        """
        Make the bridge, the namespaces, the links, the addresses and the profiles.

        RuntimeError when they cannot be made here (unavailable_reason, an `ip` failure);
        what was made is removed again.
        """
        reason = unavailable_reason()
        if reason:
            raise RuntimeError(reason)
        os.makedirs(self.run_dir, exist_ok=True)
        try:
            self._claim_index()
            _ip('addr', 'add', f'{self.address()}/24', 'dev', self.bridge)
            _ip('link', 'set', self.bridge, 'up')
            for host in self.hosts:
                ns = self.namespace(host)
                _ip('netns', 'add', ns)
                self.created.append(('netns', ns))
                peer = f'{self.link(host)}p'
                _ip('link', 'add', self.link(host), 'type', 'veth', 'peer', 'name', peer)
                self.created.append(('link', self.link(host)))
                _ip('link', 'set', peer, 'netns', ns)
                _ip('-n', ns, 'link', 'set', peer, 'name', 'eth0')
                _ip('-n', ns, 'addr', 'add', f'{self.address(host)}/24', 'dev', 'eth0')
                _ip('-n', ns, 'link', 'set', 'eth0', 'up')
                _ip('-n', ns, 'link', 'set', 'lo', 'up')
                _ip('link', 'set', self.link(host), 'master', self.bridge)
                _ip('link', 'set', self.link(host), 'up')
            peers = [self.address(h) for h in self.hosts] + [self.address()]
            for host in [*self.hosts, None]:
                with open(self.profile(host), 'w') as f:
                    f.write(profile_xml(self.address(host), peers))
        except BaseException:
            self.remove()
            raise
        return self

    def _claim_index(self) -> None:
        """Create the bridge at the first free index (another network may take one meanwhile)."""
        candidates = [self.index] if self.index is not None else list(NETWORK_INDICES)
        for index in candidates:
            done = _ip('link', 'add', f'cosmos{index}', 'type', 'bridge', check=False)
            if done.returncode != 0 and remove_orphan(index):
                done = _ip('link', 'add', f'cosmos{index}', 'type', 'bridge', check=False)
            if done.returncode == 0:
                self.index = index
                self.created.append(('link', self.bridge))
                os.makedirs(OWNERS_DIR, exist_ok=True)
                with open(os.path.join(OWNERS_DIR, self.bridge), 'w') as f:
                    f.write(f'{os.getpid()}\n')
                return
        raise RuntimeError(f'no free network index in {candidates[0]}..{candidates[-1]} '
                           "(bridges 'cosmos<k>' all exist: `ip link` shows them)")

    # ------------------------------------------------------------------ faults
    def set_link(self, host: str, up: bool) -> None:
        """Take ``host``'s link to the bridge down (a partition) or up again (heal)."""
        _ip('link', 'set', self.link(host), 'up' if up else 'down')

    def pids(self, host: str) -> List[int]:
        """Return the processes running in ``host``'s namespace."""
        return _ns_pids(self.namespace(host))

    # ------------------------------------------------------------------ undo
    def remove(self, grace: float = 2.0) -> List[str]:
        """
        Stop every process in the namespaces (SIGTERM, then SIGKILL), delete what create() made.

        Idempotent. Returns the errors met (each 'ip ...: message'); the rest is removed
        regardless.
        """
        if not self.created:
            return []
        errors = _teardown([name for kind, name in self.created if kind == 'netns'],
                           [name for kind, name in reversed(self.created) if kind == 'link'],
                           grace)
        self.created.clear()
        if self.index is not None:
            try:
                os.remove(os.path.join(OWNERS_DIR, self.bridge))
            except FileNotFoundError:
                pass
        return errors

    def __enter__(self) -> 'HostNetwork':
        return self.create()

    def __exit__(self, *exc) -> None:
        self.remove()


def remove_orphan(index: int) -> bool:
    """
    Remove network ``index`` if the process that made it is gone; return whether it was.

    A network without an owner note (not made by HostNetwork) is left alone.
    """
    try:
        with open(os.path.join(OWNERS_DIR, f'cosmos{index}')) as f:
            owner = int(f.read().strip())
    except (OSError, ValueError):
        return False
    if os.path.exists(f'/proc/{owner}'):
        return False
    listed = _ip('netns', 'list', check=False).stdout.split('\n')
    links = _ip('-o', 'link', check=False).stdout
    _teardown([line.split()[0] for line in listed if line.startswith(f'cosmos{index}-')],
              sorted(set(re.findall(rf'\b(cosmos{index}h\d+)@', links)))
              + [f'cosmos{index}'], grace=0.0)
    os.remove(os.path.join(OWNERS_DIR, f'cosmos{index}'))
    return True


def _teardown(namespaces: Sequence[str], links: Sequence[str], grace: float) -> List[str]:
    """
    Stop the namespaces' processes (SIGTERM, ``grace`` s, then SIGKILL), delete all.

    Returns the errors met, each 'ip ... del <name>: message' (one already gone is none).
    """
    errors = []
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 2.0)):
        pids = [p for ns in namespaces for p in _ns_pids(ns)]
        for pid in pids:
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while pids and time.monotonic() < deadline:
            pids = [p for ns in namespaces for p in _ns_pids(ns)]
            time.sleep(0.05)
    for kind, names in (('netns', namespaces), ('link', links)):
        for name in names:
            done = _ip(kind, 'del', name, check=False)
            if done.returncode != 0 and 'Cannot find' not in done.stderr \
                    and 'No such' not in done.stderr:
                errors.append(f'ip {kind} del {name}: {done.stderr.strip()}')
    return errors


def _ns_pids(namespace: str) -> List[int]:
    done = _ip('netns', 'pids', namespace, check=False)
    return [int(p) for p in done.stdout.split()]


def main(argv=None) -> int:
    """
    `python -m cosmos_bringup.hosts profile`: the Fast DDS profile of a real machine.

    The profile each namespace host gets, for a computer of a deployment: UDPv4 on its own
    address, the peer list of every machine of the graph (docs/hosts.md).
    """
    parser = argparse.ArgumentParser(
        prog='python -m cosmos_bringup.hosts', description='Write the Fast DDS profile of '
        'one machine of a graph spread over machines (UDPv4 on its address, discovery by '
        'a peer list).')
    sub = parser.add_subparsers(dest='command', required=True)
    prof = sub.add_parser('profile', help='print the profile (to stdout, or --output)')
    prof.add_argument('--address', required=True, help="this machine's IPv4 address")
    prof.add_argument('--peers', nargs='+', required=True, metavar='ADDRESS',
                      help="every machine's IPv4 address (this one's too)")
    prof.add_argument('--output', default=None, help='write to this file')
    args = parser.parse_args(argv)
    for name, value in [('--address', args.address)] + [('--peers', p) for p in args.peers]:
        try:
            ipaddress.IPv4Address(value)
        except ValueError:
            parser.error(f'{name} {value!r}: not an IPv4 address')
    text = profile_xml(args.address, args.peers)
    if args.output:
        with open(args.output, 'w') as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
