"""
The process plumbing (cosmos_nodes.runtime): every thread under SCHED_FIFO, or why not.

In child processes: the test process itself must not turn real-time.
"""

import os
import shutil
import subprocess
import sys
import textwrap

import pytest


_PRIORITY_CHILD = textwrap.dedent("""
    import os, resource, sys, threading
    from cosmos_nodes.runtime import set_realtime_priority
    if sys.argv[1] == 'no-rtprio':
        resource.setrlimit(resource.RLIMIT_RTPRIO, (0, 0))
    stop = threading.Event()
    worker = threading.Thread(target=stop.wait)
    worker.start()
    assert set_realtime_priority(0) is None
    assert os.sched_getscheduler(0) == os.SCHED_OTHER
    problem = set_realtime_priority(7)
    tids = [int(t) for t in os.listdir('/proc/self/task')]
    policies = sorted({os.sched_getscheduler(t) for t in tids})
    prios = sorted({os.sched_getparam(t).sched_priority for t in tids})
    stop.set()
    worker.join()
    print(len(tids), problem is None, policies, prios, problem)
""")


def _priority_child(prefix=(), mode='as-is'):
    """Run _PRIORITY_CHILD; return (threads, done, policies, priorities, problem)."""
    out = subprocess.run([*prefix, sys.executable, '-c', _PRIORITY_CHILD, mode],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    n, done, rest = out.stdout.strip().split(' ', 2)
    policies, rest = rest.split('] ', 1)
    prios, problem = rest.split('] ', 1)
    return int(n), done == 'True', policies + ']', prios + ']', problem


def _check_refused(result):
    # The threads stay on the normal scheduler; the reason names the parameter, the value
    # and what it needs.
    n, done, policies, prios, problem = result
    assert not done and policies == f'[{os.SCHED_OTHER}]', result
    assert "'realtime_priority' = 7" in problem and 'CAP_SYS_NICE' in problem, problem


def test_realtime_priority_puts_every_thread_under_sched_fifo_or_says_why():
    # In a child process (the test process itself must not turn real-time), with a second
    # thread started before the call, as the middleware's receive threads are.
    result = _priority_child()
    assert result[0] >= 2
    if result[1]:
        assert result[2] == f'[{os.SCHED_FIFO}]' and result[3] == '[7]', result
    else:
        _check_refused(result)


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which('setpriv') is None,
                    reason='needs root and setpriv to take CAP_SYS_NICE away')
def test_realtime_priority_without_the_capability_is_refused_and_named():
    _check_refused(_priority_child(
        ('setpriv', '--bounding-set=-sys_nice', '--inh-caps=-sys_nice'), 'no-rtprio'))
