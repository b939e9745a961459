"""
Where the time goes: py-spy on every node of the lockstep graph (scripts/benchmark --profile).

A separate lockstep run (the sampling slows the nodes, so its rate is not reported): each
process is sampled by ``py-spy record --nonblocking`` for the measuring window, and the
samples are summarised per node as the share of samples in which a function is on the stack
(inclusive) and on top of it (self). Samples whose top is the executor's wait
(cosmos_nodes.runtime.spin) are time spent waiting for the next message, or in rclpy's and
the middleware's C++ below it.

py-spy is not part of the pinned requirements (``pip install py-spy`` adds it).
"""

from __future__ import annotations

import collections
import os
import shutil
import subprocess
import tempfile
import time
from typing import Dict, List, Tuple

from cosmos_benchmark.bench_graph import graph_overrides
from cosmos_bringup.graph import CosmosGraph
import rclpy


def _frame_name(frame: str) -> str:
    """'func (path/file.py:12)' -> 'func (file.py)'."""
    if ' (' not in frame:
        return frame
    func, where = frame.split(' (', 1)
    return f'{func} ({where.split(":")[0].rsplit("/", 1)[-1]})'


def summarise(path: str, top: int = 12) -> Dict[str, List[Tuple[float, str]]]:
    """Return the top inclusive and self shares (%, function) of a py-spy raw file."""
    inclusive: collections.Counter = collections.Counter()
    leaf: collections.Counter = collections.Counter()
    total = 0
    with open(path) as f:
        for line in f:
            stack, _, count = line.rstrip().rpartition(' ')
            if not stack or not count.isdigit():
                continue
            n = int(count)
            names = [_frame_name(frame) for frame in stack.split(';')]
            total += n
            for name in set(names):
                inclusive[name] += n
            leaf[names[-1]] += n
    if total == 0:
        return {'inclusive': [], 'self': [], 'samples': 0}
    share = (lambda counter: [(round(100.0 * c / total, 1), k)
                              for k, c in counter.most_common(top)])
    return {'inclusive': share(inclusive), 'self': share(leaf), 'samples': total}


def profile_graph(rate_hz: float, dynamics_hz: float, warmup: float, seconds: float,
                  executor: str, log_dir: str, priority: Tuple[int, int] = (0, 0)
                  ) -> Dict[str, dict]:
    """Run the lockstep graph under py-spy; return {node: summary}."""
    spy = shutil.which('py-spy')
    if spy is None:
        raise RuntimeError('--profile needs py-spy on PATH (pip install py-spy)')
    out_dir = tempfile.mkdtemp(prefix='profile_', dir=log_dir)
    env = dict(os.environ, COSMOS_EXECUTOR=executor)
    graph = CosmosGraph(overrides=graph_overrides(rate_hz, dynamics_hz, True, priority),
                        log_dir=os.path.join(out_dir, 'logs'), env=env)
    node = rclpy.create_node('cosmos_benchmark_profile')
    spies = []
    try:
        graph.start()
        graph.wait_until_publishing(node, timeout=90.0)
        node.destroy_node()
        node = None
        time.sleep(warmup)
        for proc in graph.processes:
            spies.append((proc.name, subprocess.Popen(
                [spy, 'record', '--pid', str(proc.popen.pid), '--duration',
                 str(max(1, int(round(seconds)))), '--rate', '250', '--format', 'raw',
                 '--nonblocking', '-o', os.path.join(out_dir, f'{proc.name}.txt')],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)))
        for _, spy_proc in spies:
            spy_proc.wait(timeout=seconds + 30.0)
    finally:
        for _, spy_proc in spies:
            if spy_proc.poll() is None:
                spy_proc.kill()
        if node is not None:
            node.destroy_node()
        graph.stop()
    result = {}
    for name, _ in spies:
        path = os.path.join(out_dir, f'{name}.txt')
        result[name] = summarise(path) if os.path.isfile(path) else {'samples': 0}
    return result


def format_profile(profile: Dict[str, dict], top: int = 8) -> str:
    """Return a readable text of the per-node summaries."""
    lines = []
    for name, summary in profile.items():
        lines.append(f'{name} ({summary.get("samples", 0)} samples): self time')
        for pct, func in summary.get('self', [])[:top]:
            lines.append(f'  {pct:5.1f} %  {func}')
    return '\n'.join(lines)
