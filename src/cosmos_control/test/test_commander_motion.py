"""
The task commander's motion state machine (cosmos_control.commander_motion), without ROS.

Each command is planned at the home pose of the PUMA and carried on update by update (10
ms apart, the dynamics node's default period): the segments against the interpolant and
the approach by hand, the transitions approach -> contact -> settled -> done, the failed
approach, the decisions of the dynamics node, the stops and the refusals.
"""

import math

from cosmos_control import Mode
from cosmos_control.commander_motion import (CommanderMotion, MotionPlanner, MotionSettings,
                                             start_pose, TIMED_START_M, WRENCH_SETTLE_BAND,
                                             WRENCH_SETTLE_S, WRENCH_SETTLE_TIMEOUT_S)
from cosmos_control.path import PathLimits
import numpy as np
import pytest

PERIOD_NS = 10_000_000
SETTINGS = MotionSettings(approach_speed_mps=0.02, approach_travel_m=0.1,
                          contact_threshold_n=1.0, extrapolate_s=0.05, update_period_s=0.01)
DOWN = np.array([0.0, 0.0, -1.0])
NO_FORCE = np.zeros(6)


def pressing(newtons: float) -> np.ndarray:
    """Return the sensed wrench F_s (R0) of the tip pushing down with ``newtons``."""
    return np.r_[newtons * DOWN, np.zeros(3)]


@pytest.fixture
def home(robot, osm):
    """Give (planner at the home pose, the tip's pose there)."""
    q = np.asarray(robot.home_q, dtype=float)
    return MotionPlanner(osm, q, PathLimits(), 0.05, 0.005), osm.contact_pose(q)


def started(core, name, motion, first_ns=1):
    core.accept(name, motion, 7, first_ns)
    return motion


def run(core, t0_ns, updates, sensed, p_tip, settings=SETTINGS):
    """Carry the motion on for ``updates`` updates from t0_ns; return the steps."""
    return [core.update(t0_ns + k * PERIOD_NS, sensed, p_tip, settings)
            for k in range(updates)]


def test_a_pose_streams_its_interpolant_then_holds_its_end(home):
    planner, (p, R) = home
    target = p + np.array([0.02, 0.0, 0.0])
    core = CommanderMotion()
    m = started(core, 'target_pose', planner.pose((p, R), (target, R)))
    assert m.force is None and not m.approach
    updates = int(math.ceil(m.interpolant.duration / 0.01))
    steps = run(core, 0, updates, NO_FORCE, p)
    for k, step in enumerate(steps):
        sample = m.interpolant.sample(k * PERIOD_NS * 1e-9)
        np.testing.assert_array_equal(step.segment.position, sample.position)
        np.testing.assert_array_equal(step.segment.twist, sample.twist)
        np.testing.assert_array_equal(step.segment.accel, sample.accel)
        assert step.segment.duration_s == SETTINGS.extrapolate_s
        assert step.segment.force is None and step.ended is None
        assert step.status['state'] == 'moving'
        # the tracking error: the reference's distance from the tip (held at p here)
        assert float(step.status['tracking_error_m']) == pytest.approx(
            np.linalg.norm(sample.position - p), rel=1e-5)
    assert core.motion is m
    last = core.update(updates * PERIOD_NS, NO_FORCE, p, SETTINGS)
    assert last.ended == 'pose: done' == core.last_result
    assert last.status['state'] == 'idle' and last.status['progress'] == '1'
    np.testing.assert_allclose(last.segment.position, target, atol=1e-12)
    np.testing.assert_array_equal(last.segment.twist, np.zeros(6))
    assert last.segment.duration_s == 0.0
    assert core.motion is None and core.update(0, NO_FORCE, p, SETTINGS) is None
    np.testing.assert_array_equal(core.reference[0], last.segment.position)
    # the next motion starts where this one ended
    assert start_pose(core.reference, (p, R), False, (p, R))[0] is core.reference[0]


def test_a_wrench_approaches_makes_contact_and_settles(home):
    planner, (p, R) = home
    core = CommanderMotion()
    m = started(core, 'target_wrench',
                planner.wrench(5.0 * DOWN, np.zeros(3), (p, R), NO_FORCE, 1.0))
    assert m.approach and m.force.mode is Mode.IMPACT_TRANSITION
    np.testing.assert_allclose(m.force.direction, DOWN)
    np.testing.assert_array_equal(m.force.sigma_f, [1, 1, 0])
    steps = run(core, 0, 5, pressing(0.5), p)       # 0.5 N < contact_threshold_n
    for k, step in enumerate(steps):
        # the reference moves down at approach_speed_mps: 0.2 mm per update
        along = 0.02 * 0.01 * (k + 1)
        np.testing.assert_allclose(step.segment.position, p + along * DOWN, atol=1e-15)
        np.testing.assert_allclose(step.segment.twist, np.r_[0.02 * DOWN, np.zeros(3)])
        assert step.status['state'] == 'approaching' and 'force_error_n' not in step.status
        assert step.segment.force is m.force
    # contact (2 N along the force): the approach stops where it got to
    contact = core.update(5 * PERIOD_NS, pressing(2.0), p, SETTINGS)
    assert not m.approach and contact.status['state'] == 'moving'
    np.testing.assert_allclose(contact.segment.position, p + 0.001 * DOWN, atol=1e-15)
    np.testing.assert_array_equal(contact.segment.twist, np.zeros(6))
    assert float(contact.status['force_error_n']) == pytest.approx(3.0)      # 5 N - 2 N
    assert m.contact_ns == 5 * PERIOD_NS
    # within the band, but WRENCH_SETTLE_S after contact only
    near = pressing(5.0 * (1.0 - 0.9 * WRENCH_SETTLE_BAND))
    settle_updates = int(round(WRENCH_SETTLE_S / 0.01))
    steps = run(core, 6 * PERIOD_NS, settle_updates - 1, near, p)
    assert all(step.ended is None for step in steps)
    done = core.update((5 + settle_updates) * PERIOD_NS, near, p, SETTINGS)
    assert done.ended == 'wrench: done' and core.motion is None
    assert done.segment.force is m.force     # the wrench stays in force
    np.testing.assert_allclose(done.segment.position, p + 0.001 * DOWN, atol=1e-15)


def test_a_wrench_off_its_band_is_carried_out_at_the_timeout(home):
    planner, (p, R) = home
    core = CommanderMotion()
    started(core, 'target_wrench', planner.wrench(5.0 * DOWN, np.zeros(3), (p, R),
                                                  pressing(2.0), 1.0))
    far = pressing(5.0 * (1.0 - 1.5 * WRENCH_SETTLE_BAND))
    timeout = int(round(WRENCH_SETTLE_TIMEOUT_S / 0.01))
    steps = run(core, 0, timeout + 1, far, p)
    assert [s.ended for s in steps[:-1]] == [None] * timeout
    assert steps[-1].ended == 'wrench: done'


def test_no_contact_within_the_travel_ends_in_free_motion(home):
    planner, (p, R) = home
    settings = MotionSettings(0.02, 0.004, 1.0, 0.05, 0.01)
    core = CommanderMotion()
    m = started(core, 'target_wrench',
                planner.wrench(3.0 * DOWN, np.zeros(3), (p, R), NO_FORCE, 1.0))
    core.force = m.force                    # as the dynamics node's acceptance sets it
    steps = run(core, 0, 21, NO_FORCE, p, settings)   # 20 updates of 0.2 mm: 4 mm
    assert all(s.ended is None for s in steps[:-1])
    assert m.along == pytest.approx(0.004)
    ended = steps[-1]
    assert ended.ended == ('wrench: no contact within approach_travel_m = 0.004 m: holding '
                           'in free motion')
    assert ended.segment.force is None and core.force is None       # free motion
    np.testing.assert_allclose(ended.segment.position, p + 0.004 * DOWN, atol=1e-15)
    assert ended.status['state'] == 'idle' and ended.status['force_in_force_n'] == '0'


def test_the_wrench_mode_comes_from_the_sensed_force(home):
    planner, (p, R) = home
    # in contact already: MODE_CONTACT at once, no approach
    m = planner.wrench(4.0 * DOWN, np.zeros(3), (p, R), pressing(1.0), 1.0)
    assert m.force.mode is Mode.CONTACT and not m.approach
    # a moment alone: no force direction, contact, carried out at once
    m = planner.wrench(np.zeros(3), np.array([0.0, 0.0, 0.2]), (p, R), NO_FORCE, 1.0)
    assert m.force.direction is None and m.force.mode is Mode.CONTACT and not m.approach
    np.testing.assert_array_equal(m.force.sigma_r, [1, 1, 0])
    core = CommanderMotion()
    started(core, 'target_wrench', m)
    assert core.update(0, NO_FORCE, p, SETTINGS).ended == 'wrench: done'
    # a zero wrench: free motion held where it starts
    m = planner.wrench(np.zeros(3), np.zeros(3), (p, R), pressing(3.0), 1.0)
    assert m.force is None and m.interpolant.length == 0.0


def test_the_first_segment_decides_the_command(home):
    planner, (p, R) = home
    core = CommanderMotion()
    m = planner.wrench(5.0 * DOWN, np.zeros(3), (p, R), NO_FORCE, 1.0)
    core.accept('target_wrench', m, 42, 1000)
    assert core.last_result == '' and core.pending == ('target_wrench', 42, None)
    core.update(0, NO_FORCE, p, SETTINGS)
    core.sent(1500)
    core.sent(1600)                     # only the first segment decides
    assert core.pending == ('target_wrench', 42, 1500)
    assert core.on_task_status(1400, True, 'ok') == (None, None)      # another segment's
    decision, ended = core.on_task_status(1500, True, 'ok')
    assert decision == ('target_wrench', 42, True, 'accepted: 0 m in 0 s') and ended is None
    assert core.force is m.force and core.pending is None
    # a later segment of this motion refused: stopped where it is, the reference forgotten
    decision, ended = core.on_task_status(1600, False, 'beyond x')
    assert decision is None and core.motion is None and core.reference is None
    assert ended['state'] == 'idle'
    assert ended['last_result'] == core.last_result == \
        'wrench: stopped, the dynamics node refused a segment: beyond x'


def test_a_refused_first_segment_refuses_the_command_and_stops(home):
    planner, (p, R) = home
    core = CommanderMotion()
    core.accept('target_pose', planner.pose((p, R), (p + [0.0, 0.01, 0.0], R)), 3, 100)
    core.update(0, NO_FORCE, p, SETTINGS)
    core.sent(200)
    decision, ended = core.on_task_status(200, False, 'no')
    assert decision == ('target_pose', 3, False, 'refused by the dynamics node: no')
    assert ended['last_result'] == 'pose: stopped, the dynamics node refused a segment: no'
    # a refusal of a segment older than the motion does not stop the next one
    core.accept('target_pose', planner.pose((p, R), (p + [0.0, 0.01, 0.0], R)), 4, 300)
    assert core.on_task_status(250, False, 'old') == (None, None) and core.motion is not None


def test_busy_and_stop(home):
    planner, (p, R) = home
    core = CommanderMotion()
    core.check_idle()                           # idle: no refusal
    assert core.stop('why') is None and core.last_result == ''
    m = started(core, 'target_pose', planner.pose((p, R), (p + [0.02, 0.0, 0.0], R)))
    with pytest.raises(ValueError, match=r'a pose is in progress \(0 % done'):
        core.check_idle()
    # half the duration in updates: the progress is the motion's, half its length (the
    # profile is symmetric)
    updates = int(round(0.5e9 * m.interpolant.duration / PERIOD_NS))
    run(core, 0, updates + 1, NO_FORCE, p)
    done = m.interpolant.sample(updates * PERIOD_NS * 1e-9).progress
    # within one update at the speed (0.05 m/s) of the middle
    assert abs(done - 0.5) <= 0.05 * PERIOD_NS * 1e-9 / m.interpolant.length
    with pytest.raises(ValueError, match=rf'a pose is in progress \({100 * done:.0f} % done; '
                       'commands are taken one at a time\\)'):
        core.check_idle()
    values = core.stop('ended by the safe hold (x)')
    assert values['state'] == 'idle' and values['command'] == 'pose'
    assert core.last_result == 'pose: ended by the safe hold (x)' and core.motion is None


def test_a_path_keeps_the_force_and_leaves_its_direction_to_the_force_loop(home):
    planner, (p, R) = home
    force = planner.wrench(5.0 * DOWN, np.zeros(3), (p, R), pressing(5.0), 1.0).force
    points = [p + [0.0, 0.02, 0.004], p + [0.02, 0.02, -0.003]]
    m = planner.path(points, [R, R], [0, 0], (p, R), force)
    assert m.force is force and m.command == 'path'
    end = m.interpolant.sample(m.interpolant.duration).position
    np.testing.assert_allclose(end, p + [0.02, 0.02, 0.0], atol=1e-9)   # z projected out
    # two 2 cm legs in the plane, the right-angle corner blended at blend_radius_m = 5 mm
    assert m.interpolant.length == pytest.approx(0.04 - (2.0 - math.pi / 2) * 0.005, rel=1e-9)
    # without a force the path keeps its z
    m = planner.path(points, [R, R], [0, 0], (p, R), None)
    np.testing.assert_allclose(m.interpolant.sample(m.interpolant.duration).position,
                               points[-1], atol=1e-9)


def test_a_timed_path_starts_where_the_motion_starts(home):
    planner, (p, R) = home
    points = [p + [TIMED_START_M / 2, 0.0, 0.0], p + [0.02, 0.0, 0.0]]
    m = planner.path(points, [R, R], [5 * 10**9, 6 * 10**9], (p, R), None)
    assert m.interpolant.duration == pytest.approx(1.0)
    np.testing.assert_array_equal(m.interpolant.sample(0.0).position, p)
    far = [p + [0.01, 0.0, 0.0], p + [0.02, 0.0, 0.0]]
    with pytest.raises(ValueError, match=r'path.poses\[0\].pose.position: a timed path .* it '
                       r'is 0.01 m away \(limit 0.001 m\)'):
        planner.path(far, [R, R], [10**9, 2 * 10**9], (p, R), None)


def test_plans_beyond_the_limits_are_refused(home, osm, robot):
    planner, (p, R) = home
    fast = MotionPlanner(osm, planner.q, PathLimits(), 0.3, 0.005)
    with pytest.raises(ValueError, match='parameter speed_mps = 0.3 m/s: above max_speed_mps '
                       '= 0.25 m/s'):
        fast.pose((p, R), (p + [0.01, 0.0, 0.0], R))
    with pytest.raises(ValueError, match=r'pose at \d+ % of its length: the pose at .* is out '
                       'of reach within the joint limits'):
        planner.pose((p, R), (p + [2.0, 0.0, 0.0], R))
    with pytest.raises(ValueError, match='path'):
        planner.path([p + [0.02, 0.0, 0.0]], [R], [10**9, 10**9 + 1], (p, R), None)


def test_where_a_motion_starts():
    reference = (np.ones(3), np.eye(3))
    held = ([0.1, 0.2, 0.3], list(np.eye(3).reshape(-1)))
    tip = (np.zeros(3), np.eye(3))
    assert start_pose(reference, held, True, tip) is reference
    p, R = start_pose(None, held, False, tip)
    np.testing.assert_array_equal(p, [0.1, 0.2, 0.3])
    assert R.shape == (3, 3)
    assert start_pose(None, held, True, tip) is tip


def test_settings_from_the_parameters():
    params = {'approach_speed_mps': 0.03, 'approach_travel_m': 0.2, 'contact_threshold_n': 2.0,
              'extrapolate_s': 0.04, 'speed_mps': 0.05, 'max_speed_mps': 0.2,
              'max_accel_mps2': 0.5, 'max_tracking_error_m': 0.03}
    s = MotionSettings.of(params, 0.01)
    assert (s.approach_speed_mps, s.approach_travel_m, s.contact_threshold_n,
            s.extrapolate_s, s.update_period_s, s.max_speed_mps, s.max_accel_mps2,
            s.max_tracking_error_m) == (0.03, 0.2, 2.0, 0.04, 0.01, 0.2, 0.5, 0.03)
    with pytest.raises(KeyError):
        MotionSettings.of({'approach_speed_mps': 0.03}, 0.01)


def test_after_a_stall_the_reference_resumes_where_the_servos_held_it(home, osm):
    """A gap of 5 s between updates: no jump ahead, within the limits, then done."""
    planner, (p, R) = home
    limits = PathLimits()
    fast = MotionPlanner(osm, planner.q, limits, limits.max_speed_mps, 0.005)
    m = fast.path([p + [0.12, 0.0, 0.0], p + [0.12, 0.05, 0.0]], [R, R], [0, 0], (p, R), None)
    settings = MotionSettings.of({'approach_speed_mps': 0.02, 'approach_travel_m': 0.1,
                                  'contact_threshold_n': 1.0, 'extrapolate_s': 0.05,
                                  'max_speed_mps': limits.max_speed_mps,
                                  'max_accel_mps2': limits.max_accel_mps2,
                                  'max_tracking_error_m': 0.05}, 0.01)
    core = CommanderMotion()
    started(core, 'path', m)
    T, stall_ns = settings.update_period_s, 5 * 10**9
    tip, before = p, []             # the tip follows the reference one update behind
    for k in range(45):
        before.append(core.update(k * PERIOD_NS, NO_FORCE, tip, settings))
        tip = before[-1].segment.position
    last = before[-1].segment
    assert np.linalg.norm(last.twist[:3]) == pytest.approx(limits.max_speed_mps)  # cruising
    progress = m.last_sample.progress
    t0 = 44 * PERIOD_NS + stall_ns
    # the servos held the last segment where it was after extrapolate_s at its twist
    held = tip = last.position + last.twist[:3] * settings.extrapolate_s
    after = []
    for k in range(2000):
        step = core.update(t0 + k * PERIOD_NS, NO_FORCE, tip, settings)
        after.append(step)
        tip = step.segment.position
        if step.ended is not None:
            break
    assert after[-1].ended == 'path: done'
    # resumed there, to the second order of the acceleration, from rest
    first = after[0].segment
    assert np.linalg.norm(first.position - held) <= \
        0.5 * limits.max_accel_mps2 * settings.extrapolate_s ** 2
    np.testing.assert_array_equal(first.twist, np.zeros(6))
    assert float(after[0].status['progress']) - progress <= \
        limits.max_speed_mps * settings.extrapolate_s / m.interpolant.length
    assert after[0].status['interruptions'] == '1'
    # then, update by update, within the speed, the acceleration and the angular speed
    segments = [s.segment for s in after[:-1]]
    positions = np.array([s.position for s in segments])
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    assert steps.max() <= limits.max_speed_mps * T * (1 + 1e-9), steps.max()
    speeds = np.linalg.norm([s.twist[:3] for s in segments], axis=1)
    accels = np.linalg.norm([s.accel[:3] for s in segments], axis=1)
    assert speeds.max() <= limits.max_speed_mps * (1 + 1e-9)
    assert accels.max() <= limits.max_accel_mps2 * (1 + 1e-9), accels.max()
    second = np.linalg.norm(np.diff(positions, 2, axis=0), axis=1) / T ** 2
    assert second.max() <= limits.max_accel_mps2 * (1 + 1e-9), second.max()
    # the rest of the path at the interpolant's pace, the ramp's lag aside: not skipped
    rest = m.interpolant.duration - 0.44 - settings.extrapolate_s
    assert len(after) * T >= rest


def test_a_command_being_planned_makes_the_commander_busy(home):
    planner, (p, R) = home
    core = CommanderMotion()
    core.planning = 'path'
    with pytest.raises(ValueError, match=r'a path is being planned \(commands are taken one '
                       r'at a time\)'):
        core.check_idle()


def test_a_wrench_near_the_float_range_has_a_direction(home):
    """The direction and the frame of a finite wrench never overflow (commands.safe_norm)."""
    planner, (p, R) = home
    huge = np.array([1e308, 1e308, 0.0])       # |f| = 1.4e308: its square overflows
    m = planner.wrench(huge, np.zeros(3), (p, R), NO_FORCE, 1.0)
    u = np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0)
    np.testing.assert_allclose(m.force.direction, u, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.force.R_f[:, 2], u, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.force.R_f.T @ m.force.R_f, np.eye(3), atol=1e-15)


def test_a_motion_the_tip_does_not_follow_stops_where_the_tip_is(home):
    planner, (p, R) = home
    core = CommanderMotion()
    m = started(core, 'target_pose', planner.pose((p, R), (p + [0.1, 0.0, 0.0], R)))
    limit = 0.01                    # the tip held at the start: 1 cm behind after ~0.3 s
    settings = MotionSettings(**{**SETTINGS.__dict__, 'max_tracking_error_m': limit})
    steps = []
    for k in range(1000):
        steps.append(core.update(k * PERIOD_NS, NO_FORCE, p, settings))
        if steps[-1].ended is not None:
            break
    error = np.linalg.norm(m.last_sample.position - p)
    assert limit < error <= limit + 0.05 * PERIOD_NS * 1e-9     # one update at 5 cm/s
    assert steps[-1].ended == ('pose: stopped, the motion could not be followed: tracking '
                               f'error {error:.4g} m beyond max_tracking_error_m = 0.01 m')
    assert steps[-1].status['state'] == 'idle' and core.motion is None
    # the last segment holds where the tip is, at rest
    np.testing.assert_array_equal(steps[-1].segment.position, p)
    np.testing.assert_array_equal(steps[-1].segment.twist, np.zeros(6))
    assert float(steps[-2].status['progress']) < 1.0


def test_the_same_update_again_does_not_move_the_reference(home):
    """Coefficients sent twice (a re-sent tick): the second gives the same reference."""
    planner, (p, R) = home
    core = CommanderMotion()
    started(core, 'target_wrench', planner.wrench(5.0 * DOWN, np.zeros(3), (p, R), NO_FORCE,
                                                  1.0))
    first = core.update(PERIOD_NS, NO_FORCE, p, SETTINGS).segment
    again = core.update(PERIOD_NS, NO_FORCE, p, SETTINGS).segment
    np.testing.assert_array_equal(again.position, first.position)
    later = core.update(2 * PERIOD_NS, NO_FORCE, p, SETTINGS).segment     # approaching
    np.testing.assert_allclose(later.position - first.position,
                               SETTINGS.approach_speed_mps * SETTINGS.update_period_s * DOWN,
                               rtol=0, atol=1e-15)
