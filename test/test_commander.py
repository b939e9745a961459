"""
The task commander on the graph, driven as the README says.

`scripts/task_spec` pose, wrench and path (a process of its own per command), the graph
started as scripts/bringup starts it (the five nodes and the task commander) with the
README's files for surface scanning: config/cosmos.yaml and config/cosmos_1khz.yaml (the
paper's 200 Hz servo lags the path by millimetres: the table's friction against
k_p = 400 1/s^2 on the light effective mass across the table, docs/commander.md).

- `task_spec path --file config/paths/zigzag.yaml --newtons 5 --wait` from the home pose
  (5 cm above the table): the commander approaches at its approach_speed_mps, presses 5 N
  and follows the 10 cm zig-zag at 5 cm/s (the demo's, from 5 cm away); the tip stays
  within the issue's 1 mm RMS of the path in the plane and the TRUE normal force within its
  0.3 N RMS of 5 N (the README's surface-scan targets); the commander's own force figure
  agrees with the true force.
- While a path is followed, every malformed message kind is refused on
  ~/command_status naming its field, the value and the limit (a pose out of reach, and
  every Path, as busy: planning comes after the busy check, and a Path is not read while
  busy; idle after the path, for what is wrong with them), and the path goes on to its
  end and keeps the same 1 mm RMS, 3 mm at most, the force within 5 +- 0.5 N, the tip
  within max_speed_mps, no safe hold (issue 32's targets); a Path of 200000 poses (14 MB)
  and a pose with a 300-byte frame_id are refused by their size, naming it and the limit.
- `task_spec pose` lifts the tip off in free motion to its target.
- A Path of 10000 poses sent while a path is followed is refused at once as busy (never
  read), then a flood of ten more back to back, and the path goes on to its end, 'done',
  within the 1 mm RMS and 3 mm at most (issue 32), the tip never faster than
  max_speed_mps, without a safe hold.
- The zig-zag's tip is also checked against the planned time law (x_d(t) of the nominal
  profile, not only the polyline): a reference that skipped ahead or stood still fails it.
- The command line refuses a path file with a bad value and an unknown frame, naming them.
"""

from __future__ import annotations

import math
import os
import struct
import time

from conftest import REPO, run_task_spec, start_graph
from cosmos_commander.commander_client import (CommanderClient, load_path_file, path_msg,
                                               pose_msg, wrench_msg)
from cosmos_commander.metrics import rms
from cosmos_commander.specs import find_decision
from cosmos_control.path import PathLimits, plan_path
from cosmos_nodes.commander_node import BLEND_RADIUS_M, SPEED_MPS    # its defaults
from cosmos_nodes.conversions import wrench_to_array
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.topics import STATUS_QOS
import numpy as np
import pytest
from rclpy.serialization import serialize_message

FAST = os.path.join(REPO, 'config', 'cosmos_1khz.yaml')
ZIGZAG = os.path.join(REPO, 'config', 'paths', 'zigzag.yaml')    # the README's
DOWN = np.array([0.0, 0.0, -1.0])
TABLE_TOP = 0.25                 # m, config/cosmos.yaml's table
FORCE_N = 5.0


def task_spec(graph, obs, *args: str, expect: int = 0) -> str:
    """Run scripts/task_spec while the Observer records (conftest.run_task_spec)."""
    return run_task_spec(graph, obs, *args, expect=expect, wall_s=300.0)


@pytest.fixture(scope='module')
def commander_graph(ros, tmp_path_factory):
    graph, obs = start_graph(str(tmp_path_factory.mktemp('commander_graph')),
                             name='commander', commander=True, params_files=(FAST,))
    yield graph, obs
    obs.destroy()
    graph.stop()


def tip_series(obs, t0: float, t1: float):
    """Return the tip positions (N, 3) of the joint states between t0 and t1 (sim s)."""
    out = []
    for js in obs.joint_states:
        t = stamp_to_ns(js.header.stamp) * 1e-9
        if t0 <= t <= t1:
            out.append(obs.tip_pose(js)[0])
    return np.array(out)


def contact_force(obs, t0: float, t1: float) -> np.ndarray:
    """Return the true normal force (N) of /puma_sim/contact between t0 and t1 (sim s)."""
    return np.array([float(wrench_to_array(m.wrench)[:3] @ DOWN) for m in obs.contact
                     if t0 <= stamp_to_ns(m.header.stamp) * 1e-9 <= t1])


def ended_figures(out: str) -> dict:
    """Return the figures `task_spec path --wait` prints at the end (key value, ...)."""
    line = [ln for ln in out.splitlines() if 'last_result' in ln][-1]
    items = line.split('task_spec: ', 1)[1].split(', ')
    return dict(item.split(' ', 1) for item in items)


def path_errors(obs, start, points, rotation, figures):
    """
    In-plane distance of the tip to the path (m) and the normal force (N) along it.

    The path the commander follows: from where the tip is (``start``) through ``points``.
    """
    t0 = float(figures['start_time_s'])
    t1 = t0 + float(figures['duration_s'])
    points = np.vstack((start, points))
    reference = plan_path(points, [rotation] * len(points), PathLimits(), SPEED_MPS,
                          BLEND_RADIUS_M)
    error = reference.distance_to_path(tip_series(obs, t0, t1), normal=DOWN)
    return error, contact_force(obs, t0, t1), reference


def tip_speeds(obs, figures) -> np.ndarray:
    """Return the tip's speed (m/s) between the joint states of a motion (1 kHz)."""
    t0 = float(figures['start_time_s'])
    t1 = t0 + float(figures['duration_s'])
    states = [js for js in obs.joint_states if t0 <= stamp_to_ns(js.header.stamp) * 1e-9 <= t1]
    tips = np.array([obs.tip_pose(js)[0] for js in states])
    times = np.array([stamp_to_ns(js.header.stamp) * 1e-9 for js in states])
    return np.linalg.norm(np.diff(tips, axis=0), axis=1) / np.diff(times)


def profile_errors(obs, reference, figures) -> np.ndarray:
    """
    In-plane distance (m) of the tip at each time t to the nominal profile's x_d(t - t0).

    The timing as well as the path: a reference that skipped ahead or stood still would be
    on the polyline and far from where the planned time law puts it (issue 32).
    """
    t0 = float(figures['start_time_s'])
    t1 = t0 + float(figures['duration_s'])
    out = []
    for js in obs.joint_states:
        t = stamp_to_ns(js.header.stamp) * 1e-9
        if t0 <= t <= t1:
            d = obs.tip_pose(js)[0] - reference.sample(t - t0).position
            out.append(np.linalg.norm(d - (d @ DOWN) * DOWN))
    return np.array(out)


def test_path_with_force_from_the_command_line(commander_graph):
    graph, obs = commander_graph
    obs.run_for(0.2, graph)
    p_tip, R_tip = obs.tip_pose()
    points, _, _, _ = load_path_file(ZIGZAG, R_tip)
    out = task_spec(graph, obs, 'path', '--file', ZIGZAG, '--newtons', f'{FORCE_N:g}', '--wait')
    assert 'wrench: accepted' in out and 'path: accepted' in out, out
    figures = ended_figures(out)
    assert figures['last_result'] == 'path: done', out
    start = np.array([p_tip[0], p_tip[1], TABLE_TOP])
    error, force, reference = path_errors(obs, start, points, R_tip, figures)
    # from the tip to the zig-zag's start and along it, its corners blended
    assert math.isclose(float(figures['length_m']), reference.length, rel_tol=1e-3), figures
    assert error.size > 0.9 * float(figures['duration_s']) * 1000, error.size
    assert rms(error) <= 1e-3, (rms(error), error.max())
    # and on time: against the planned time law x_d(t - t0), the tip is off by the servo's
    # tracking error of the moving reference (largest where it accelerates), which is what
    # the commander reports against the reference it streams (measured: 1.261 mm RMS and
    # 4.576 mm at most here, its own 1.260 and 4.574 mm): the two agree when the streamed
    # reference is the nominal one. A reference that skipped ahead (issue 32: from 40 % to
    # 91-99 % of the path) or stood still leaves the commander's figure small and this one
    # centimetres; 3 mm RMS is 60 ms of the path's 0.05 m/s.
    late = profile_errors(obs, reference, figures)
    print(f'zig-zag against its nominal profile: RMS {rms(late) * 1e3:.3f} mm, max '
          f'{late.max() * 1e3:.3f} mm; the commander\'s own {figures["tracking_rms_m"]} m, '
          f'{figures["tracking_max_m"]} m')
    assert rms(late) <= 3e-3, (rms(late), late.max())
    assert math.isclose(rms(late), float(figures['tracking_rms_m']), rel_tol=0.1), figures
    assert math.isclose(late.max(), float(figures['tracking_max_m']), rel_tol=0.1), figures
    assert rms(force - FORCE_N) <= 0.3, (rms(force - FORCE_N), force.min(), force.max())
    # one specification per update, each continuing the wrench's task (continues_task): the
    # servos' contact phase and integrals go on through the whole path
    t0 = float(figures['start_time_s'])
    during = [c for c in obs.coefficients
              if t0 <= stamp_to_ns(c.header.stamp) * 1e-9 <= t0 + float(figures['duration_s'])]
    assert len({c.task_revision for c in during}) > 0.5 * len(during) > 50, len(during)
    assert len({c.phase_revision for c in during}) == 1, {c.phase_revision for c in during}
    # the commander's own force figure, from the sensed wrench, agrees with the true force
    # to the sensor's bias (the load-cell carriers' weight, 0.2 N at most: test_contact.py)
    assert abs(float(figures['force_rms_n']) - rms(force - FORCE_N)) <= 0.2, figures


def refused(client, command: str, msg) -> str:
    answer = client.send(command, msg, timeout=30.0)
    assert answer is not None, f'no decision on {command}'
    accepted, text = answer
    assert not accepted, text
    return text


def test_malformed_messages_are_refused_and_the_path_goes_on(commander_graph):
    graph, obs = commander_graph
    client = CommanderClient(obs.node, lambda s: obs.executor.spin_once(timeout_sec=s))
    # Pressing 5 N first, whatever ran before (the path test leaves it pressing; run alone
    # the tip is at home, 5 cm above the table): a path keeps the wrench in force.
    answer = client.wrench(FORCE_N * DOWN, timeout=30.0)
    assert answer is not None and answer[0], answer
    pressed = client.wait_idle(120.0)
    assert pressed is not None and pressed['last_result'].endswith('done'), pressed
    p_tip, R_tip = obs.tip_pose()
    start = np.array([p_tip[0], p_tip[1], TABLE_TOP])
    # a 5 cm square, 20 cm: about 4 s of simulated time for the refusals to be sent in
    points = start + 0.05 * np.array([[-1.0, 0.0, 0.0], [-1.0, -1.0, 0.0], [0.0, -1.0, 0.0],
                                      [0.0, 0.0, 0.0]])
    answer = client.path(points, [R_tip] * len(points), timeout=30.0)
    assert answer is not None and answer[0], answer
    assert client.spin_until(lambda: client.latest_status().get('state') == 'moving', 30.0)
    bad_quaternion = pose_msg(p_tip, R_tip)
    bad_quaternion.pose.orientation.w = bad_quaternion.pose.orientation.x = 0.0
    bad_quaternion.pose.orientation.y = bad_quaternion.pose.orientation.z = 0.0
    nan_path = path_msg(points, [R_tip] * len(points))
    nan_path.poses[1].pose.position.y = float('nan')
    mixed = path_msg(points, [R_tip] * len(points))
    mixed.poses[2].header.frame_id = 'link1'
    # 2 cm in 10 ms: 2 m/s, beyond max_speed_mps
    fast = path_msg(points[:2], [R_tip] * 2, times=[0.0, 0.01])
    # beyond the commander's size limits (max_path_poses, max_string_bytes): unread
    huge = path_msg([], [])
    huge.poses = [path_msg(points[:1], [R_tip]).poses[0]] * 200000
    long_frame = pose_msg(p_tip, R_tip, frame='f' * 300)
    cases = [
        ('target_pose', pose_msg(p_tip + np.array([0.0, 0.0, 0.02]), R_tip), 'in progress'),
        ('target_pose', pose_msg(p_tip, R_tip, frame='nowhere'), 'header.frame_id'),
        ('target_pose', pose_msg([float('nan'), 0.0, 0.3], R_tip), 'pose.position'),
        ('target_pose', bad_quaternion, 'pose.orientation'),
        # the reach and the timing are checked by the planning, which a busy commander
        # does not start: refused as busy, then (below) for what is wrong with them
        ('target_pose', pose_msg([1.5, 0.0, 0.3], R_tip), 'in progress'),
        ('target_wrench', wrench_msg([0.0, float('inf'), -5.0]), 'wrench.force'),
        ('target_wrench', wrench_msg([0.0, 0.0, -5.0], frame='nowhere'), 'header.frame_id'),
        # a Path while busy is refused unread (reading 10000 poses takes 0.2-1 s), then
        # (below) for what is wrong with it
        ('path', path_msg([], []), 'in progress'),
        ('path', nan_path, 'in progress'),
        ('path', mixed, 'in progress'),
        ('path', fast, 'in progress'),
        ('target_pose', long_frame, f'/task_commander/target_pose: '
         f'{len(serialize_message(long_frame))} bytes, beyond the limit of'),
        ('path', huge, f'/task_commander/path: {len(serialize_message(huge))} bytes, beyond '
         'the limit of'),
    ]
    for command, msg, field in cases:
        text = refused(client, command, msg)
        assert field in text, (command, field, text)
        assert client.latest_status().get('state') == 'moving', (field, client.latest_status())
    ended = client.wait_idle(300.0)
    assert ended is not None and ended['last_result'] == 'path: done', ended
    error, force, _ = path_errors(obs, start, points, R_tip, ended)
    assert rms(error) <= 1e-3, (rms(error), error.max())
    assert rms(force - FORCE_N) <= 0.3, rms(force - FORCE_N)
    # issue 32's targets for the path under hostile commands: 3 mm at most, the force
    # within 5 +- 0.5 N all along, the tip never faster than max_speed_mps, no safe hold
    assert error.max() <= 3e-3, error.max()
    assert np.all(np.abs(force - FORCE_N) <= 0.5), (force.min(), force.max())
    assert tip_speeds(obs, ended).max() <= PathLimits().max_speed_mps
    assert not obs.holding, obs.hold_reason
    for command, msg, field in [
            ('target_pose', pose_msg([1.5, 0.0, 0.3], R_tip), 'out of reach'),
            ('path', fast, 'header.stamp'),
            ('path', path_msg([], []), 'path.poses'),
            ('path', nan_path, 'path.poses[1].pose.position'),
            ('path', mixed, 'path.poses[2].header.frame_id')]:
        text = refused(client, command, msg)
        assert field in text, (command, field, text)


def test_pose_lifts_off_in_free_motion_and_bad_commands_are_refused(
        commander_graph, tmp_path):
    graph, obs = commander_graph
    p_tip, _ = obs.tip_pose()
    target = p_tip + np.array([0.0, 0.0, 0.03])
    out = task_spec(graph, obs, 'pose', '--position', *(f'{v:.5f}' for v in target))
    assert 'pose: accepted' in out, out
    client = CommanderClient(obs.node, lambda s: obs.executor.spin_once(timeout_sec=s))
    ended = client.wait_idle(120.0)
    assert ended is not None and ended['last_result'] == 'pose: done', ended
    obs.run_for(0.3, graph)
    assert np.linalg.norm(obs.tip_pose()[0] - target) < 1e-3, obs.tip_pose()[0] - target
    assert float(wrench_to_array(obs.contact[-1].wrench)[:3] @ DOWN) < 0.01
    bad = tmp_path / 'bad.yaml'
    bad.write_text('poses:\n  - [0.5, .nan, 0.25]\n')
    out = task_spec(graph, obs, 'path', '--file', str(bad), expect=2)
    assert 'poses[0].position' in out, out
    out = task_spec(graph, obs, 'pose', '--position', '0.5', '0', '0.3', '--frame', 'nowhere',
                    '--rpy', '0', '0', '0', expect=2)
    assert "header.frame_id = 'nowhere'" in out, out


def test_a_big_path_during_a_path_is_refused_at_once_and_the_path_goes_on(commander_graph):
    graph, obs = commander_graph
    client = CommanderClient(obs.node, lambda s: obs.executor.spin_once(timeout_sec=s))
    p_tip, R_tip = obs.tip_pose()
    holds = len([s for s in obs.safety_states if s.message])
    # a 4 cm square where the tip is (in contact or not: the test order decides), 3.2 s
    points = p_tip + 0.04 * np.array([[-1.0, 0.0, 0.0], [-1.0, -1.0, 0.0], [0.0, -1.0, 0.0],
                                      [0.0, 0.0, 0.0]])
    answer = client.path(points, [R_tip] * len(points), timeout=30.0)
    assert answer is not None and answer[0], answer
    assert client.spin_until(lambda: client.latest_status().get('state') == 'moving', 30.0)
    angles = np.linspace(0.0, 6.0 * np.pi, 10000)
    big = path_msg(p_tip + 0.02 * np.column_stack((np.cos(angles) - 1.0, np.sin(angles),
                                                   np.zeros_like(angles))),
                   [R_tip] * len(angles))
    began = time.monotonic()
    text = refused(client, 'path', big)
    wall_s = time.monotonic() - began
    assert 'a path is in progress' in text, text
    # then a flood of them: as many as the command topics' queue holds (STATUS_QOS depth),
    # published back to back, each stamped anew in its bytes (header.stamp: bytes 4-12)
    data = bytearray(serialize_message(big))
    first = time.time_ns()
    for i in range(STATUS_QOS.depth):
        struct.pack_into('<iI', data, 4, *divmod(first + i, 10**9))
        client.publishers['path'].publish(bytes(data))
    stamps = [first + i for i in range(STATUS_QOS.depth)]
    assert client.spin_until(lambda: all(find_decision(client.decisions, s) is not None
                                         for s in stamps), 60.0), 'the flood not all decided'
    for stamp in stamps:
        decision = find_decision(client.decisions, stamp)
        assert 'a path is in progress' in decision.message, decision.message
    assert client.latest_status().get('state') == 'moving', client.latest_status()
    ended = client.wait_idle(300.0)
    assert ended is not None and ended['last_result'] == 'path: done', ended
    error, _, _ = path_errors(obs, p_tip, points, R_tip, ended)
    assert rms(error) <= 1e-3 and error.max() <= 3e-3, (rms(error), error.max())
    speed = tip_speeds(obs, ended)
    assert speed.max() <= PathLimits().max_speed_mps, speed.max()   # the commander's default
    assert not obs.holding, obs.hold_reason
    assert len([s for s in obs.safety_states if s.message]) == holds
    # a delayed update (beyond extrapolate_s) resumes the motion from rest (interruptions)
    print(f'big path refused in {wall_s:.3f} s of wall time; tip speed max {speed.max():.4f}'
          f' m/s; in-plane RMS {rms(error) * 1e3:.3f} mm, max {error.max() * 1e3:.3f} mm; '
          f"interruptions {ended['interruptions']}")
