"""The high-level processor's per-update rules (cosmos_control.high_level), without ROS."""

from conftest import contact_task
from cosmos_control import (commanded_force, DEFAULT_FORCE_DESIGN, DEFAULT_GAINS,
                            resolve_gains, TaskLimits)
from cosmos_control.high_level import (Decisions, describe_gains, reference_age_problem,
                                       reference_jump_problem, SingularityWatch,
                                       TASK_LIMIT_PARAMETERS, task_limits, TaskInForce,
                                       update_due)
import numpy as np
import pytest

PERIOD = 0.005      # s, the 200 Hz servo
PARAMS = {**DEFAULT_GAINS, **DEFAULT_FORCE_DESIGN, 'force_gains': 'designed'}


def free(**changes):
    return contact_task(mode=0, wrench_d=[0.0] * 6, **changes)


def test_updates_are_due_every_decimation_ticks():
    assert [t for t in range(9) if update_due(t, None, 2, True)] == [0, 2, 4, 6, 8]
    # lockstep ignores the last update: the servos wait for exactly those ticks
    assert update_due(4, 3, 2, True) and not update_due(5, 2, 2, True)
    # real time: the first, then any at least a decimation after the last
    assert update_due(7, None, 2, False)
    assert not update_due(8, 7, 2, False) and update_due(9, 7, 2, False)
    assert update_due(12, 7, 2, False)      # a tick lost in between


def test_task_limits_take_the_parameters():
    params = {name: float(i + 1) for i, name in enumerate(TASK_LIMIT_PARAMETERS)}
    limits = task_limits(params, PERIOD)
    assert limits == TaskLimits(servo_period_s=PERIOD, **params)
    with pytest.raises(KeyError, match='max_force_n'):
        task_limits({}, PERIOD)


def test_reference_age_problem():
    assert reference_age_problem(0, None, 0.5) is None          # not streamed
    assert reference_age_problem(1_000_000_000, None, 0.5) == (
        'task_spec.reference_stamp: a streamed reference needs the clock of the graph (no '
        'joint state yet)')
    now = 10_000_000_000
    assert reference_age_problem(now - 500_000_000, now, 0.5) is None     # at the limit
    assert reference_age_problem(now - 600_000_000, now, 0.5) == (
        'task_spec.reference_stamp = 9.400000 s: 0.6 s before the latest joint state (limit '
        'max_reference_age_s = 0.5 s)')
    assert 'after the latest joint state' in reference_age_problem(now + 700_000_000, now, 0.5)


def test_revisions_phases_and_the_force_before():
    state = TaskInForce()
    assert state.needs_hold(holding=False)      # nothing in force yet
    hold = free()
    assert not state.put(hold, streamed=False, decided=True)
    assert (state.revision, state.phase_revision, state.gains_to_log) == (1, 1, 1)
    assert np.array_equal(state.force_before, np.zeros(3))
    assert not state.needs_hold(holding=False) and state.needs_hold(holding=True)
    press = contact_task()
    assert not state.put(press, streamed=True, decided=True)     # a new task: no continuation
    assert (state.revision, state.phase_revision, state.gains_to_log) == (2, 2, 2)
    assert np.array_equal(state.force_before, commanded_force(hold))
    # the next segment of a streamed reference continues it: same phase, gains not logged
    assert state.put(contact_task(position_d=[0.56, -0.15, 0.25]), streamed=True, decided=True)
    assert (state.revision, state.phase_revision, state.gains_to_log) == (3, 2, 2)
    assert np.array_equal(state.force_before, commanded_force(hold))
    # the same change unstreamed is a task afresh, whose force step starts from 5 N down
    assert not state.put(contact_task(position_d=[0.57, -0.15, 0.25]), streamed=False,
                         decided=False)
    assert (state.revision, state.phase_revision, state.gains_to_log) == (4, 4, 2)
    np.testing.assert_array_equal(state.force_before, commanded_force(press))
    assert np.linalg.norm(state.force_before) == pytest.approx(5.0)
    state.hold_pending = True
    assert state.needs_hold(holding=False)


def test_the_gains_are_logged_once_at_their_revision():
    state = TaskInForce()
    state.put(free(), streamed=False, decided=True)
    assert state.take_gains_log() and not state.take_gains_log()
    state.put(free(), streamed=False, decided=False)    # a hold's renewal: not logged
    assert not state.take_gains_log()


def test_the_matrices_and_gains_of_an_update(osm, robot):
    state = TaskInForce()
    state.put(free(), streamed=False, decided=True)
    Omega, Omega_tilde = state.matrices()
    assert np.array_equal(Omega, np.eye(6)) and np.array_equal(Omega_tilde, np.zeros((6, 6)))
    task = contact_task()
    state.put(task, streamed=False, decided=True)
    Omega, Omega_tilde = state.matrices()
    assert np.array_equal(Omega, task.spec.Omega)
    assert np.array_equal(Omega_tilde, task.spec.Omega_tilde)
    assert np.allclose(Omega + Omega_tilde, np.eye(6))     # eq. 4: the complement
    c = osm.compute(robot.home_q)
    gains = state.gains(PARAMS, c.Lambda0_inv, PERIOD, osm.Lambda0_bound)
    expected = resolve_gains(PARAMS, task, c.Lambda0_inv, PERIOD, osm.Lambda0_bound,
                             state.force_before)
    np.testing.assert_array_equal(gains.K_f, expected.K_f)
    np.testing.assert_array_equal(gains.K_vf, expected.K_vf)
    text = describe_gains(gains)
    assert text.startswith('gains kp 400/400 1/s^2, kv 40/40 1/s (translation/rotation); '
                           'force gains designed (eq. 19-21')
    assert 'z_f: m_eff' in text and 'x_f' not in text     # one force axis: z_f
    fixed = describe_gains(resolve_gains(dict(PARAMS, force_gains='fixed'), task,
                                         c.Lambda0_inv, PERIOD))
    assert fixed.endswith(f"force gains fixed: k_f {DEFAULT_GAINS['k_f']:g}, k_vf "
                          f"{DEFAULT_GAINS['k_vf']:g} 1/s")


def test_decisions_keep_the_latest_stamped_ones():
    kept = Decisions(size=3)
    kept.keep(0, 'unstamped')
    assert kept.get(0) is None
    for stamp in (1, 2, 3, 4):
        kept.keep(stamp, f'decision {stamp}')
    assert kept.get(1) is None and kept.get(2) == 'decision 2' and kept.get(4) == 'decision 4'


def test_the_singularity_watch_says_each_crossing_once():
    watch = SingularityWatch()
    assert watch.look(np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.5]), 0.02, False, 50.0) is None
    near = watch.look(np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.01]), 0.02, True, 50.0)
    assert near == (True, 'near a singularity: smallest singular value of J0 = 0.0100 '
                          '(warning below 0.02); Lambda0 bounded at 1 / sigma_min = 50')
    assert watch.look(np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 0.005]), 0.02, True, 50.0) is None
    assert watch.look(np.eye(6), 0.02, False, 50.0) == (False, 'away from singularities')
    assert watch.look(np.eye(6), 0.02, False, 50.0) is None
    again = SingularityWatch().look(np.diag([1.0] * 5 + [0.01]), 0.02, False, 50.0)
    assert again == (True, 'near a singularity: smallest singular value of J0 = 0.0100 '
                           '(warning below 0.02)')


def test_a_streamed_reference_that_jumps_is_refused():
    """The implied speed of consecutive segments against max_speed_mps (1 m/s here)."""
    limits = TaskLimits()
    previous = contact_task()                           # at [0.55, -0.15, 0.25]
    t0, dt = 10**9, 10_000_000                          # 10 ms apart
    at_the_limit = contact_task(position_d=[0.55 + limits.max_speed_mps * 0.01, -0.15, 0.25])
    assert reference_jump_problem(previous, t0, at_the_limit, t0 + dt, limits) is None
    # 6 cm in 10 ms (the issue's): 6 m/s
    jump = contact_task(position_d=[0.61, -0.15, 0.25])
    assert reference_jump_problem(previous, t0, jump, t0 + dt, limits) == (
        'task_spec.pose_d.position: the streamed reference moves 0.06 m in 0.01 s from the '
        'previous segment (reference_stamp 1.000000 s), 6 m/s, beyond max_speed_mps = 1 m/s')
    assert 'without time' in reference_jump_problem(previous, t0, jump, t0, limits)
    # a turn of 0.1 rad in 10 ms: 10 rad/s, beyond 3 rad/s
    half = 0.05
    turned = contact_task(orientation_d=[np.cos(half), 0.0, 0.0, np.sin(half)])
    assert 'task_spec.pose_d.orientation' in reference_jump_problem(previous, t0, turned,
                                                                    t0 + dt, limits)
    assert 'beyond max_angular_speed_rps = 3 rad/s' in reference_jump_problem(
        previous, t0, turned, t0 + dt, limits)
    # not streamed, nothing streamed before, or a new task (another wrench): not checked
    assert reference_jump_problem(previous, t0, jump, 0, limits) is None
    assert reference_jump_problem(previous, None, jump, t0 + dt, limits) is None
    other = contact_task(position_d=[0.61, -0.15, 0.25], wrench_d=[0, 0, -6.0, 0, 0, 0])
    assert reference_jump_problem(previous, t0, other, t0 + dt, limits) is None
