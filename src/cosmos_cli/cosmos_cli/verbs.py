"""
The `ros2` stand-in's graph verbs: topic, node, param, service (ros2cli's spelling and output).

Each verb starts a short-lived node of its own (``_ros2cli_standin_<pid>``), lets discovery
run (``--spin-time``, as ros2cli without its daemon), answers, and destroys the node; a verb
that waits (echo, hz, pub, a service call) stops at ``--timeout`` or on Ctrl-C, cleanly.
Messages are printed and parsed by cosmos_cli.messages. Exit status: 0 done, 1 nothing
came (no such topic, node or service within the time, no message), 2 a bad argument or a
refusal (a parameter the node refused: its reason is printed).
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import time
from typing import Callable, List, Optional

from cosmos_cli.messages import check_field, field, from_yaml, message_class, to_yaml
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
import yaml

#: How long a verb lets discovery run before it answers from the graph it has seen, s
#: (the node names came after 2.6 s in a measured start, and in two full test runs a node
#: was still missing after 3 s: a participant not reached by the first announcements is
#: found at Fast DDS's next one, 3 s apart; ros2cli's daemon would know them).
SPIN_TIME_S = 5.0


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f'signal {signum}')


class _Session:
    """rclpy, one node and an executor for one verb; closed on exit."""

    def __init__(self) -> None:
        # Ctrl-C (SIGINT) and SIGTERM end the verb through KeyboardInterrupt, even when the
        # shell started it with SIGINT ignored (a background job): exit 0, node destroyed.
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, _interrupt)
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'_ros2cli_standin_{os.getpid()}',
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, deadline - time.monotonic())))

    def spin_until(self, done: Callable[[], bool], seconds: Optional[float]) -> bool:
        """Spin until done() or ``seconds`` (None: for ever); return done()."""
        deadline = None if seconds is None else time.monotonic() + seconds
        while not done():
            if deadline is not None and time.monotonic() >= deadline:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    def discover(self, spin_time: float) -> None:
        """
        Let discovery run for ``spin_time`` s.

        A new participant learns the topics within a fraction of a second but the node
        names (each participant's discovery information) only after 2-3 s here, and a
        graph seen twice alike can still be missing them: so the whole time is spun.
        """
        self.spin_for(spin_time)

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()


def _run(verb: Callable[[_Session, argparse.Namespace], int], args) -> int:
    session = _Session()
    try:
        return verb(session, args)
    except KeyboardInterrupt:
        return 0
    except ValueError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    finally:
        session.close()


def _own(session: _Session, node_name: str) -> bool:
    return node_name == session.node.get_name()


# ----------------------------------------------------------------------------- topic
def topic_list(s: _Session, args) -> int:
    s.discover(args.spin_time)
    for name, types in sorted(s.node.get_topic_names_and_types()):
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def _topic_type(s: _Session, topic: str, seconds: float) -> Optional[str]:
    """Return the type of ``topic`` once a publisher of it is known (None: none came)."""
    found: List[str] = []

    def known() -> bool:
        publishers = [i for i in s.node.get_publishers_info_by_topic(topic)
                      if not _own(s, i.node_name)]
        if publishers:
            found[:] = [publishers[0].topic_type]
        return bool(publishers)
    s.spin_until(known, seconds)
    return found[0] if found else None


def _publisher_qos(s: _Session, topic: str):
    """Return a QoS that receives from every publisher of ``topic`` (as ros2cli's echo)."""
    infos = [i for i in s.node.get_publishers_info_by_topic(topic) if not _own(s, i.node_name)]
    qos = QoSProfile(depth=10)
    if any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    if infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                     for i in infos):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


def topic_echo(s: _Session, args) -> int:
    name = _topic_type(s, args.topic, args.timeout if args.timeout else args.spin_time * 5)
    if name is None:
        print(f'WARNING: topic [{args.topic}] does not appear to be published yet',
              file=sys.stderr)
        return 1
    cls = message_class(name)
    got: List = []

    def on_message(msg) -> None:
        got.append(msg)
        if args.field:
            print(yaml.safe_dump(field(msg, args.field), default_flow_style=False,
                                 sort_keys=False).rstrip('\n').removesuffix('\n...'))
        else:
            print(to_yaml(msg), end='')
        print('---', flush=True)
    if args.field:
        check_field(cls, args.field)        # an unknown field: refused before waiting
    s.node.create_subscription(cls, args.topic, on_message, _publisher_qos(s, args.topic))
    s.spin_until(lambda: bool(got) and args.once, args.timeout)
    return 0 if got else 1


def topic_hz(s: _Session, args) -> int:
    name = _topic_type(s, args.topic, args.spin_time * 5)
    if name is None:
        print(f'WARNING: topic [{args.topic}] does not appear to be published yet',
              file=sys.stderr)
        return 1
    times: List[float] = []
    s.node.create_subscription(message_class(name), args.topic,
                               lambda _: times.append(time.monotonic()),
                               _publisher_qos(s, args.topic), raw=True)
    start = last_print = time.monotonic()
    printed = False
    while args.timeout is None or time.monotonic() - start < args.timeout:
        s.spin_for(0.05)
        if time.monotonic() - last_print >= 1.0:
            last_print = time.monotonic()
            window = times[-(args.window + 1):]
            if len(window) >= 2:
                periods = [b - a for a, b in zip(window, window[1:])]
                mean = sum(periods) / len(periods)
                std = math.sqrt(sum((p - mean) ** 2 for p in periods) / len(periods))
                print(f'average rate: {1.0 / mean:.3f}\n\tmin: {min(periods):.3f}s max: '
                      f'{max(periods):.3f}s std dev: {std:.5f}s window: {len(window)}',
                      flush=True)
                printed = True
            else:
                print('no new messages', flush=True)
    return 0 if printed else 1


def _qos_lines(qos) -> List[str]:
    return [f'  Reliability: {qos.reliability.name}',
            f'  History (Depth): {qos.history.name} ({qos.depth})',
            f'  Durability: {qos.durability.name}']


def topic_info(s: _Session, args) -> int:
    s.discover(args.spin_time)
    types = dict(s.node.get_topic_names_and_types()).get(args.topic)
    if not types:
        print(f"Unknown topic '{args.topic}'", file=sys.stderr)
        return 1
    pubs = [i for i in s.node.get_publishers_info_by_topic(args.topic)
            if not _own(s, i.node_name)]
    subs = [i for i in s.node.get_subscriptions_info_by_topic(args.topic)
            if not _own(s, i.node_name)]
    print(f'Type: {", ".join(types)}')
    for label, infos in (('Publisher', pubs), ('Subscription', subs)):
        print(f'{label} count: {len(infos)}')
        if args.verbose:
            print()
            for info in infos:
                print(f'Node name: {info.node_name}')
                print(f'Node namespace: {info.node_namespace}')
                print(f'Topic type: {info.topic_type}')
                print(f'Endpoint type: {info.endpoint_type.name}')
                print('QoS profile:')
                print('\n'.join(_qos_lines(info.qos_profile)))
                print()
    return 0


def topic_pub(s: _Session, args) -> int:
    cls = message_class(args.message_type)
    msg = from_yaml(cls, args.values)
    pub = s.node.create_publisher(cls, args.topic, QoSProfile(depth=10))
    count = 0
    start = time.monotonic()
    # A subscriber discovered within the wait gets the message (ros2cli waits likewise).
    wait = min(args.spin_time * 2, args.timeout or 1e9)
    s.spin_until(lambda: pub.get_subscription_count() > 0, wait)
    while True:
        print(f'publishing #{count + 1}: {to_yaml(msg)}', end='', flush=True)
        pub.publish(msg)
        count += 1
        if args.once or (args.times and count >= args.times):
            s.spin_for(0.3)             # let the message leave before the node goes
            return 0
        s.spin_for(1.0 / args.rate)
        if args.timeout is not None and time.monotonic() - start >= args.timeout:
            return 0


# ----------------------------------------------------------------------------- node
def _full_name(name: str, namespace: str) -> str:
    return f'{namespace.rstrip("/")}/{name}'


def node_list(s: _Session, args) -> int:
    s.discover(args.spin_time)
    for name, namespace in sorted(s.node.get_node_names_and_namespaces()):
        if not _own(s, name):
            print(_full_name(name, namespace))
    return 0


def _split_node(full: str):
    full = full if full.startswith('/') else '/' + full
    namespace, _, name = full.rpartition('/')
    return name, namespace or '/'


def node_info(s: _Session, args) -> int:
    s.discover(args.spin_time)
    name, namespace = _split_node(args.node)
    if (name, namespace) not in set(s.node.get_node_names_and_namespaces()):
        print(f"Unable to find node '{args.node}'", file=sys.stderr)
        return 1
    print(_full_name(name, namespace))
    for label, query in (
            ('Subscribers', s.node.get_subscriber_names_and_types_by_node),
            ('Publishers', s.node.get_publisher_names_and_types_by_node),
            ('Service Servers', s.node.get_service_names_and_types_by_node)):
        print(f'  {label}:')
        for topic, types in sorted(query(name, namespace)):
            print(f'    {topic}: {", ".join(types)}')
    return 0


# ----------------------------------------------------------------------------- param
def _call(s: _Session, srv_type, name: str, request, timeout: float):
    client = s.node.create_client(srv_type, name)
    try:
        if not s.spin_until(client.service_is_ready, timeout):
            return None
        future = client.call_async(request)
        if not s.spin_until(future.done, timeout):
            return None
        return future.result()
    finally:
        s.node.destroy_client(client)


def _parameter_value_text(value) -> str:
    T = ParameterType   # short, for the table
    labels = {T.PARAMETER_BOOL: ('Boolean value is', 'bool_value'),
              T.PARAMETER_INTEGER: ('Integer value is', 'integer_value'),
              T.PARAMETER_DOUBLE: ('Double value is', 'double_value'),
              T.PARAMETER_STRING: ('String value is', 'string_value'),
              T.PARAMETER_BYTE_ARRAY: ('Byte values are', 'byte_array_value'),
              T.PARAMETER_BOOL_ARRAY: ('Boolean values are', 'bool_array_value'),
              T.PARAMETER_INTEGER_ARRAY: ('Integer values are', 'integer_array_value'),
              T.PARAMETER_DOUBLE_ARRAY: ('Double values are', 'double_array_value'),
              T.PARAMETER_STRING_ARRAY: ('String values are', 'string_array_value')}
    if value.type not in labels:
        return 'Parameter not set.'
    label, attr = labels[value.type]
    shown = getattr(value, attr)
    if value.type >= T.PARAMETER_BYTE_ARRAY:
        shown = list(shown)
    return f'{label}: {shown}'


def _get_value(s: _Session, node: str, name: str, timeout: float):
    response = _call(s, GetParameters, f'{node}/get_parameters', GetParameters.Request(
        names=[name]), timeout)
    if response is None:
        return None
    return response.values[0] if response.values else ParameterValue()   # not set


def _no_node(node: str) -> int:
    print(f'Node not found: {node} (no parameter service answered)', file=sys.stderr)
    return 1


def param_list(s: _Session, args) -> int:
    node = '/' + args.node.lstrip('/')
    response = _call(s, ListParameters, f'{node}/list_parameters', ListParameters.Request(),
                     args.timeout)
    if response is None:
        return _no_node(node)
    print(f'{node}:')
    for name in sorted(response.result.names):
        print(f'  {name}')
    return 0


def param_get(s: _Session, args) -> int:
    node = '/' + args.node.lstrip('/')
    value = _get_value(s, node, args.name, args.timeout)
    if value is None:
        return _no_node(node)
    print(_parameter_value_text(value))
    return 0 if value.type != ParameterType.PARAMETER_NOT_SET else 1


def parameter_value(text: str, current=None):
    """Return the rcl_interfaces/ParameterValue of a command-line VALUE (YAML, as ros2cli)."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    out = ParameterValue()
    T = ParameterType   # short, for the cases below
    # An integer for a parameter that is a double now: the double (ros2cli would send an
    # integer, and the node refuse it for its type).
    double_now = current is not None and current.type == T.PARAMETER_DOUBLE
    double_array_now = current is not None and current.type == T.PARAMETER_DOUBLE_ARRAY
    if isinstance(value, bool):
        out.type, out.bool_value = T.PARAMETER_BOOL, value
    elif isinstance(value, int) and not double_now:
        out.type, out.integer_value = T.PARAMETER_INTEGER, value
    elif isinstance(value, (int, float)):
        out.type, out.double_value = T.PARAMETER_DOUBLE, float(value)
    elif isinstance(value, list) and value and all(isinstance(v, bool) for v in value):
        out.type, out.bool_array_value = T.PARAMETER_BOOL_ARRAY, value
    elif isinstance(value, list) and value and all(
            isinstance(v, int) and not isinstance(v, bool) for v in value) \
            and not double_array_now:
        out.type, out.integer_array_value = T.PARAMETER_INTEGER_ARRAY, value
    elif isinstance(value, list) and value and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        out.type, out.double_array_value = T.PARAMETER_DOUBLE_ARRAY, [float(v) for v in value]
    elif isinstance(value, list) and all(isinstance(v, str) for v in value) and value:
        out.type, out.string_array_value = T.PARAMETER_STRING_ARRAY, value
    else:
        out.type, out.string_value = T.PARAMETER_STRING, text if not isinstance(
            value, str) else value
    return out


def param_set(s: _Session, args) -> int:
    node = '/' + args.node.lstrip('/')
    current = _get_value(s, node, args.name, args.timeout)
    if current is None:
        return _no_node(node)
    if current.type == ParameterType.PARAMETER_NOT_SET:
        print(f'Setting parameter failed: {node} has no parameter {args.name!r}',
              file=sys.stderr)
        return 2
    request = SetParameters.Request(parameters=[Parameter(
        name=args.name, value=parameter_value(args.value, current))])
    response = _call(s, SetParameters, f'{node}/set_parameters', request, args.timeout)
    if response is None:
        return _no_node(node)
    result = response.results[0]
    if result.successful:
        print('Set parameter successful')
        return 0
    print(f'Setting parameter failed: {result.reason}', file=sys.stderr)
    return 2


# ----------------------------------------------------------------------------- service
def service_list(s: _Session, args) -> int:
    s.discover(args.spin_time)
    for name, types in sorted(s.node.get_service_names_and_types()):
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def service_call(s: _Session, args) -> int:
    srv = message_class(args.service_type)
    if not hasattr(srv, 'Request'):
        raise ValueError(f'type {args.service_type!r}: not a service type')
    request = from_yaml(srv.Request, args.values)
    client = s.node.create_client(srv, args.service_name)
    if not s.spin_until(client.service_is_ready, args.timeout):
        print(f'waiting for service {args.service_name}: not available within '
              f'{args.timeout} s', file=sys.stderr)
        return 1
    print(f'requester: making request: {request!r}\n', flush=True)
    future = client.call_async(request)
    if not s.spin_until(future.done, args.timeout):
        print(f'no response from {args.service_name} within {args.timeout} s',
              file=sys.stderr)
        return 1
    print(f'response:\n{future.result()!r}\n', flush=True)
    return 0


# ----------------------------------------------------------------------------- parser
def _common(parser: argparse.ArgumentParser, timeout: Optional[float]) -> None:
    parser.add_argument('--spin-time', type=float, default=SPIN_TIME_S,
                        help=f'how long to let discovery run, s (default {SPIN_TIME_S:g})')
    parser.add_argument('--timeout', type=float, default=timeout,
                        help='give up after this long, s' + (
                            f' (default {timeout:g})' if timeout else ' (default: never)'))


def add_verbs(verbs, formatter) -> None:
    """Add the topic, node, param and service verbs to the stand-in's subparsers."""
    def verb(name: str, help_text: str):
        p = verbs.add_parser(name, help=help_text, description=help_text,
                             formatter_class=formatter)
        return p.add_subparsers(title='Commands', metavar='<command>', dest='command',
                                required=True)

    def listing(commands, what: str, run) -> None:
        p = commands.add_parser('list', help=f'Output a list of available {what}')
        p.add_argument('-t', '--show-types', action='store_true', help='also show the types')
        _common(p, None)
        p.set_defaults(run=run)

    topic = verb('topic', 'Various topic related sub-commands')
    listing(topic, 'topics', topic_list)
    p = topic.add_parser('echo', help='Output messages from a topic')
    p.add_argument('topic')
    p.add_argument('--once', action='store_true', help='print the first message and exit')
    p.add_argument('--field', help='print only this field (dotted path, e.g. header.stamp)')
    _common(p, None)
    p.set_defaults(run=topic_echo)
    p = topic.add_parser('hz', help='Print the average receiving rate, once a second')
    p.add_argument('topic')
    p.add_argument('-w', '--window', type=int, default=10000,
                   help='messages in the rolling window (default 10000)')
    _common(p, None)
    p.set_defaults(run=topic_hz)
    p = topic.add_parser('info', help='Print the type, publishers and subscribers')
    p.add_argument('topic')
    p.add_argument('-v', '--verbose', action='store_true',
                   help='each endpoint with its node and QoS')
    _common(p, None)
    p.set_defaults(run=topic_info)
    p = topic.add_parser('pub', help='Publish a message to a topic')
    p.add_argument('topic')
    p.add_argument('message_type', help="e.g. 'geometry_msgs/msg/WrenchStamped'")
    p.add_argument('values', nargs='?', default='',
                   help="the message's fields in YAML, e.g. '{wrench: {force: {x: 1.0}}}'")
    p.add_argument('-1', '--once', action='store_true', help='publish once and exit')
    p.add_argument('-t', '--times', type=int, default=0, help='publish this many times')
    p.add_argument('-r', '--rate', type=float, default=1.0, help='Hz (default 1)')
    _common(p, None)
    p.set_defaults(run=topic_pub)

    node = verb('node', 'Various node related sub-commands')
    p = node.add_parser('list', help='Output a list of available nodes')
    _common(p, None)
    p.set_defaults(run=node_list)
    p = node.add_parser('info', help="Print a node's subscribers, publishers and services")
    p.add_argument('node', help="e.g. '/puma_sim'")
    _common(p, None)
    p.set_defaults(run=node_info)

    param = verb('param', 'Various param related sub-commands')
    for name, helptext, run, extra in (
            ('list', "Output a list of a node's parameters", param_list, ()),
            ('get', 'Get a parameter', param_get, ('name',)),
            ('set', 'Set a parameter (the node checks it)', param_set, ('name', 'value'))):
        p = param.add_parser(name, help=helptext)
        p.add_argument('node', help="e.g. '/position_servo'")
        for arg in extra:
            p.add_argument(arg)
        _common(p, 5.0)
        p.set_defaults(run=run)

    service = verb('service', 'Various service related sub-commands')
    listing(service, 'services', service_list)
    p = service.add_parser('call', help='Call a service')
    p.add_argument('service_name')
    p.add_argument('service_type', help="e.g. 'std_srvs/srv/Trigger'")
    p.add_argument('values', nargs='?', default='', help='the request in YAML')
    _common(p, 10.0)
    p.set_defaults(run=service_call)


def run_verb(args) -> int:
    """Run a parsed graph verb (its ``run`` default) and return the exit status."""
    for name in ('timeout', 'spin_time'):
        value = getattr(args, name, None)
        if value is not None and not value > 0:
            print(f'error: --{name.replace("_", "-")} = {value}: must be > 0', file=sys.stderr)
            return 2
    return _run(args.run, args)
