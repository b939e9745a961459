"""
Parameters as the README gives them: defaults in the nodes, `-p` after the params file.

Each node is started with `ros2 run ... --ros-args --params-file config/cosmos.yaml -p ...`
and its values are read back through its parameter service, as `ros2 param get` would.
"""

from __future__ import annotations

import os
import time

from conftest import REPO
from cosmos_bringup.graph import CosmosGraph

CONFIG = os.path.join(REPO, 'config', 'cosmos.yaml')


def parameter_values(node, name: str, names, timeout: float = 30.0) -> dict:
    """Read parameters of a running node through its parameter service."""
    import rclpy
    from rclpy.parameter import parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(node, name)
    assert client.wait_for_services(timeout_sec=timeout), f'no parameter service of {name}'
    future = client.get_parameters(list(names))
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    return {n: parameter_value_to_python(v) for n, v in zip(names, future.result().values)}


def test_p_after_the_params_file_takes_effect(ros, tmp_path):
    """
    The README's `-p` after config/cosmos.yaml wins, for any parameter.

    ROS 2 keeps a node's overrides per key ('/**', the node's name) and applies the keys in
    the order they first appear; `-p` lands in '/**'. config/cosmos.yaml has only '/**': the
    later `-p` wins. A file with '/**' and then a section named after the node gives that
    section the last word over any later `-p` (README, 'Parameters').
    """
    import rclpy
    node_file = tmp_path / 'node_section.yaml'
    node_file.write_text('/**:\n  ros__parameters:\n    k_vf: 150.0\n'
                         'dynamics:\n  ros__parameters:\n    k_f: 7.0\n')
    extra = {'dynamics': ['-p', 'k_f:=2.5', '-p', 'force_gains:=fixed'],
             'puma_sim': ['-p', 'table.enabled:=false']}
    graph = CosmosGraph(params_files=[CONFIG], log_dir=str(tmp_path / 'logs'),
                        order=['dynamics', 'puma_sim'], extra_arguments=extra)
    node = rclpy.create_node('parameter_reader')
    try:
        graph.start()
        got = parameter_values(node, 'dynamics', ['k_f', 'force_gains', 'kp_position'])
        assert got == {'k_f': 2.5, 'force_gains': 'fixed', 'kp_position': 400.0}, got
        sim = parameter_values(node, 'puma_sim', ['table.enabled', 'incline.enabled'])
        assert sim == {'table.enabled': False, 'incline.enabled': True}, sim
        # alone, the simulator says what it waits for
        proc = next(p for p in graph.processes if p.name == 'puma_sim')
        deadline = time.monotonic() + 30.0
        while 'waiting for the first contributions' not in proc.log_tail(50):
            assert time.monotonic() < deadline, proc.log_tail(50)
            time.sleep(0.2)
        graph.stop()
        # the order the keys first appear decides: '/**' first, then the node's section,
        # which wins over the later -p; the node's section alone, then '/**' (-p), which wins
        only_node = tmp_path / 'only_node.yaml'
        only_node.write_text('dynamics:\n  ros__parameters:\n    k_f: 7.0\n')
        for path, expected in ((node_file, {'k_f': 7.0, 'k_vf': 120.0}),
                               (only_node, {'k_f': 2.5, 'k_vf': 120.0})):
            graph = CosmosGraph(params_files=[str(path)], order=['dynamics'],
                                log_dir=str(tmp_path / path.stem),
                                extra_arguments={'dynamics': ['-p', 'k_f:=2.5', '-p',
                                                              'k_vf:=120.0']})
            graph.start()
            got = parameter_values(node, 'dynamics', ['k_f', 'k_vf'])
            assert got == expected, (path.name, got)
            graph.stop()
    finally:
        graph.stop()
        node.destroy_node()
