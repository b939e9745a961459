"""plan_path: a reference motion through waypoints within speed and acceleration limits."""

import math

from cosmos_control.path import (DISTANCE_TOLERANCE_M, LIMIT_ROUNDING, PathLimits,
                                 plan_path)
import numpy as np
import pinocchio as pin
import pytest

I3 = np.eye(3)
#: The sampling period of a task commander (s).
PERIOD = 0.01
#: Step of the central differences (s). Positions are O(0.1 m), so rounding adds at most
#: 2.2e-16 * 0.1 / 1e-5 ~ 2e-12 to a difference quotient: negligible against the bounds.
STEP = 1e-5


def tangential_limit(limits: PathLimits) -> float:
    """Return a' = max_accel_mps2 / sqrt(2), the tangential and the normal limit."""
    return limits.max_accel_mps2 / math.sqrt(2.0)


def sampled(path, times):
    """Return positions, twists, accels, s of the samples at ``times``."""
    samples = [path.sample(t) for t in times]
    return (np.array([x.position for x in samples]), np.array([x.twist for x in samples]),
            np.array([x.accel for x in samples]), np.array([x.s for x in samples]))


def derivative_error_bound(accel_max: float) -> float:
    """
    Bound |(p(t + h) - p(t - h)) / 2h - pdot(t)| for |pddot| <= accel_max, h = STEP.

    p(t + h) - p(t - h) - 2 h pdot(t) = int_0^h (h - tau) (a(t + tau) - a(t - tau)) dtau,
    whose norm is at most 2 accel_max h^2 / 2: the quotient is off by at most accel_max h / 2,
    whatever the jumps of a piecewise-constant acceleration.
    """
    return accel_max * STEP / 2.0


def check_velocity_is_derivative(path, accel_max):
    """Assert the twist's linear part is the time derivative of the position."""
    times = np.arange(STEP, path.duration - STEP, PERIOD)
    before, _, _, _ = sampled(path, times - STEP)
    after, _, _, _ = sampled(path, times + STEP)
    _, twist, _, _ = sampled(path, times)
    difference = (after - before) / (2.0 * STEP)
    error = np.linalg.norm(difference - twist[:, :3], axis=1)
    assert error.max() <= derivative_error_bound(accel_max) + 1e-11


def test_a_long_line_cruises_at_the_speed():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    length, speed = 0.2, 0.1
    assert speed ** 2 / a_t < length          # long enough to reach the speed
    path = plan_path([[0.1, 0.2, 0.3], [0.1, 0.2 + length, 0.3]], [I3, I3], limits, speed)
    # accelerate v / a', cruise (L - v^2 / a') / v, brake v / a': L / v + v / a'. The profile
    # is the exact fastest one (rounding only), so the duration is exact to rounding.
    assert math.isclose(path.duration, length / speed + speed / a_t, rel_tol=1e-9)
    assert math.isclose(path.length, length, rel_tol=1e-12)
    _, twist, accel, _ = sampled(path, np.arange(0.0, path.duration, PERIOD))
    speeds = np.linalg.norm(twist[:, :3], axis=1)
    assert speeds.max() <= speed * (1.0 + LIMIT_ROUNDING)
    assert speeds.max() >= speed * (1.0 - LIMIT_ROUNDING)   # the cruise lasts ~1.9 s
    assert np.linalg.norm(accel[:, :3], axis=1).max() <= a_t * (1.0 + LIMIT_ROUNDING)
    np.testing.assert_array_equal(twist[:, 0], 0.0)           # along y only
    check_velocity_is_derivative(path, a_t)


def test_a_short_line_never_reaches_the_speed():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    length, speed = 0.0043, 0.1     # 9 grid intervals: the peak is not a grid node
    assert speed ** 2 / a_t > length
    path = plan_path([[0.0, 0.0, 0.0], [length, 0.0, 0.0]], [I3, I3], limits, speed)
    # accelerate over L/2, brake over L/2: 2 sqrt(L / a'), peak speed sqrt(a' L)
    assert math.isclose(path.duration, 2.0 * math.sqrt(length / a_t), rel_tol=1e-9)
    peak = path.sample(path.duration / 2.0)
    assert math.isclose(np.linalg.norm(peak.twist[:3]), math.sqrt(a_t * length),
                        rel_tol=1e-9)
    check_velocity_is_derivative(path, a_t)


def test_the_motion_starts_and_ends_at_rest():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    start, end = np.array([0.1, -0.2, 0.4]), np.array([0.3, 0.1, 0.2])
    path = plan_path([start, end], [I3, I3], limits, 0.2)
    for t in (-1.0, 0.0):
        first = path.sample(t)
        np.testing.assert_array_equal(first.position, start)
        np.testing.assert_array_equal(first.twist, np.zeros(6))
        np.testing.assert_array_equal(first.accel, np.zeros(6))
        assert (first.s, first.progress) == (0.0, 0.0)
    for t in (path.duration, path.duration + 5.0):
        last = path.sample(t)
        np.testing.assert_array_equal(last.position, end)
        np.testing.assert_array_equal(last.twist, np.zeros(6))
        np.testing.assert_array_equal(last.accel, np.zeros(6))
        assert last.progress == 1.0 and math.isclose(last.s, path.length)
    # from rest at most a' t after t, and the same before the end
    for t in (1e-3, path.duration - 1e-3):
        assert np.linalg.norm(path.sample(t).twist[:3]) <= a_t * 1e-3 * (1 + LIMIT_ROUNDING)
    with pytest.raises(ValueError, match='t: must be a finite time'):
        path.sample(math.nan)


def circle_path(limits, speed):
    """Return the path through 73 points of a 5 cm circle (72 legs, back at the start)."""
    radius = 0.05
    angles = 2.0 * math.pi * np.arange(73) / 72
    points = np.column_stack((radius * np.cos(angles), radius * np.sin(angles),
                              np.full(73, 0.3)))
    # blend_radius_m above the radius: the half-leg rule sets every radius
    return radius, plan_path(points, [I3] * 73, limits, speed, blend_radius_m=0.1)


def test_a_sampled_circle_becomes_the_circle():
    limits = PathLimits(max_accel_mps2=0.1)
    a_t = tangential_limit(limits)
    speed = 0.05
    radius, path = circle_path(limits, speed)
    half = math.pi / 72                      # half the angle a leg subtends
    # Each arc is tangent to its legs at their middles (tangent length = half a leg), so its
    # radius is (R sin(half)) / tan(half) = R cos(half): the polygon's incircle. The curve
    # (the arcs and the first and last half legs) lies between it and the circle, i.e.
    # within the sagitta R (1 - cos(half)) of the true circle.
    r_arc = radius * math.cos(half)
    # 71 arcs of 2 * half each, plus the first and last half legs
    sagitta = radius - r_arc
    length = 71 * r_arc * (2.0 * half) + 2.0 * radius * math.sin(half)
    assert math.isclose(path.length, length, rel_tol=1e-12)
    assert math.sqrt(a_t * r_arc) > speed    # the normal acceleration does not bind
    times = np.arange(0.0, path.duration, PERIOD)
    position, twist, accel, _ = sampled(path, times)
    off_circle = np.linalg.norm(position[:, :2], axis=1) - radius
    assert off_circle.max() <= 1e-15 and off_circle.min() >= -sagitta - 1e-15
    assert np.all(np.abs(position[:, 2] - 0.3) <= 1e-15)
    middle = path.sample(path.duration / 2.0)
    assert math.isclose(np.linalg.norm(middle.twist[:3]), speed, rel_tol=1e-9)
    # The limit holds for the returned acceleration (to rounding, module doc) and for finite
    # differences, which are averages of it over the window (norm of a mean <= mean norm).
    bound = limits.max_accel_mps2 * (1.0 + LIMIT_ROUNDING)
    assert np.linalg.norm(accel[:, :3], axis=1).max() <= bound
    forward = np.diff(twist[:, :3], axis=0) / PERIOD
    assert np.linalg.norm(forward, axis=1).max() <= bound + 1e-12
    second = (position[2:] - 2.0 * position[1:-1] + position[:-2]) / PERIOD ** 2
    assert np.linalg.norm(second, axis=1).max() <= bound + 1e-11
    # ... and it is the derivative of the twist. Within a piece of constant sddot and
    # curvature k, d/dt (T sddot + k N v^2) = 3 k v sddot N - k^2 v^3 T, so a central
    # difference is within STEP (3 k v a' + k^2 v^3) of the acceleration, except for windows
    # that straddle one of the jumps of the acceleration: at most 6 (start, end of the
    # acceleration, entry into the first arc, exit from the last, start of braking, end),
    # where it is within a jump, <= 2 max_accel_mps2.
    inner = times[(times > STEP) & (times < path.duration - STEP)]
    _, plus, _, _ = sampled(path, inner + STEP)
    _, minus, _, _ = sampled(path, inner - STEP)
    _, _, accel_inner, _ = sampled(path, inner)
    k = 1.0 / r_arc
    smooth_bound = STEP * (3.0 * k * speed * a_t + k ** 2 * speed ** 3) + 1e-10
    error = np.linalg.norm((plus - minus) / (2.0 * STEP) - accel_inner, axis=1)
    assert np.count_nonzero(error > smooth_bound) <= 6
    assert error.max() <= 2.0 * limits.max_accel_mps2
    check_velocity_is_derivative(path, limits.max_accel_mps2)


def zigzag(blend, speed=0.2, limits=PathLimits()):
    """Return (leg, points, path) of a staircase of 5 legs of 5 cm and 90-degree turns."""
    leg = 0.05
    points = [[0.0, 0.0, 0.0], [leg, 0.0, 0.0], [leg, leg, 0.0], [2 * leg, leg, 0.0],
              [2 * leg, 2 * leg, 0.0], [3 * leg, 2 * leg, 0.0]]
    return leg, np.array(points), plan_path(points, [I3] * 6, limits, speed,
                                            blend_radius_m=blend)


def test_corners_are_blended_and_taken_at_the_normal_acceleration_limit():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    r = 0.005
    leg, points, path = zigzag(r)
    # A 90-degree turn: tangent length r tan(45 deg) = r, below half a leg, so radius r.
    # Each arc replaces 2 r of polyline by r pi / 2.
    assert math.isclose(path.length, 5 * leg - 4 * (2.0 * r - r * math.pi / 2.0),
                        rel_tol=1e-12)
    arc_start = [leg - r + j * (leg - 2.0 * r + r * math.pi / 2.0) for j in range(4)]
    cap = math.sqrt(a_t * r)
    assert cap < 0.2
    _, twist, _, s = sampled(path, np.arange(0.0, path.duration, PERIOD / 10.0))
    speeds = np.linalg.norm(twist[:, :3], axis=1)
    on_arc = np.zeros(len(s), dtype=bool)
    for first in arc_start:
        here = (s >= first) & (s <= first + r * math.pi / 2.0)
        assert np.count_nonzero(here) >= 10
        on_arc |= here
    # The fastest profile brakes to the cap before each arc and holds it across the arc.
    np.testing.assert_allclose(speeds[on_arc], cap, rtol=1e-9)
    # The corner of the polyline is off the arc by |V - C| - r, C the arc's centre: C is on
    # the bisector at distance r from both legs, which meet at V at the angle pi - theta,
    # so |V - C| = r / sin((pi - theta) / 2) = r / cos(theta / 2); theta = pi / 2 here.
    expected = r * (1.0 / math.cos(math.pi / 4.0) - 1.0)
    np.testing.assert_allclose(path.distance_to_path(points[1:-1]), expected,
                               atol=DISTANCE_TOLERANCE_M)
    np.testing.assert_allclose(path.distance_to_path(points[[0, -1]]), 0.0, atol=1e-15)


def test_blend_radius_zero_stops_at_every_corner():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    leg, points, path = zigzag(0.0)
    # 0.2^2 / a' > 5 cm: each leg is accelerate and brake, 2 sqrt(leg / a'), from rest to rest
    leg_time = 2.0 * math.sqrt(leg / a_t)
    assert math.isclose(path.duration, 5 * leg_time, rel_tol=1e-9)
    assert math.isclose(path.length, 5 * leg, rel_tol=1e-12)
    for j in range(1, 5):
        corner = path.sample(j * leg_time)
        # at rest at the corner: the time is off by rounding only (~1e-16 s), the speed by
        # a' times that
        assert np.linalg.norm(corner.twist) <= 1e-12
        np.testing.assert_allclose(corner.position, points[j], atol=1e-12)
    np.testing.assert_allclose(path.distance_to_path(points), 0.0, atol=1e-15)


def test_a_reversal_stops_at_the_vertex():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    points = [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.02, 0.0, 0.0]]
    path = plan_path(points, [I3] * 3, limits, 0.2)
    first, second = 2.0 * math.sqrt(0.05 / a_t), 2.0 * math.sqrt(0.03 / a_t)
    assert math.isclose(path.duration, first + second, rel_tol=1e-9)
    turn = path.sample(first)
    assert np.linalg.norm(turn.twist) <= 1e-12
    np.testing.assert_allclose(turn.position, points[1], atol=1e-12)
    position, _, _, _ = sampled(path, np.arange(0.0, path.duration, PERIOD))
    assert position[:, 0].max() <= 0.05 + 1e-15


def test_timed_stamps_set_the_speed():
    limits = PathLimits()
    length, duration = 0.1, 4.0
    stamps = 100.0 + np.linspace(0.0, duration, 11)      # relative to the first
    points = np.column_stack((np.linspace(0.0, length, 11), np.zeros(11), np.zeros(11)))
    path = plan_path(points, [I3] * 11, limits, 0.25, times=stamps)
    assert math.isclose(path.duration, duration, rel_tol=1e-12)
    # PCHIP: equal secants give slope L / T at every interior stamp, so the speed is L / T
    # exactly from the second stamp to the one before last; 0 at both ends.
    for t in (0.5, 2.0, 3.5):
        np.testing.assert_allclose(path.sample(t).twist[:3], [length / duration, 0.0, 0.0],
                                   rtol=1e-12, atol=1e-15)
    for t in (0.0, duration):
        np.testing.assert_array_equal(path.sample(t).twist, np.zeros(6))
    # s(t_i - t_0) = s_i: the reference is at each waypoint at its stamp
    for i in range(11):
        np.testing.assert_allclose(path.sample(0.4 * i).position, points[i], atol=1e-15)
    check_velocity_is_derivative(path, limits.max_accel_mps2)


def test_timed_path_stops_at_an_unblended_corner():
    points = [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.05, 0.05, 0.0]]
    path = plan_path(points, [I3] * 3, PathLimits(), 0.2, blend_radius_m=0.0,
                     times=[0.0, 1.0, 2.0])
    corner = path.sample(1.0)
    assert np.linalg.norm(corner.twist) <= 1e-15
    np.testing.assert_allclose(corner.position, points[1], atol=1e-15)


def test_stamps_too_tight_for_the_speed_are_refused():
    points = np.column_stack((np.linspace(0.0, 0.1, 4), np.zeros(4), np.zeros(4)))
    # 1/30 m per 0.1 s: 0.33 m/s between stamps, above max_speed_mps = 0.25 on the first leg
    with pytest.raises(ValueError, match=r'path\.poses\[1\]\.header\.stamp: .*speed .* '
                                         r'exceeds the limit max_speed_mps = 0\.25'):
        plan_path(points, [I3] * 4, PathLimits(), 0.25, times=[0.0, 0.1, 0.2, 0.3])


def test_stamps_too_tight_for_the_acceleration_are_refused():
    points = np.column_stack((np.linspace(0.0, 0.03, 4), np.zeros(4), np.zeros(4)))
    # Legs of 1 cm in 1, 1, 0.1 s. At the third stamp the PCHIP slope is the weighted
    # harmonic mean (1.2 + 2.1) / (1.2 / 0.01 + 2.1 / 0.1) = d = 0.0234 m/s; the last stamp
    # interval (secant D = 0.1 m/s, h = 0.1 s) goes from d to rest, its sddot linearly from
    # 2 (3 D - 2 d) / h = 5.06 to (2 d - 6 D) / h = -5.53 m/s^2, beyond 1 m/s^2, at a peak
    # speed of 0.144 m/s < 0.25 m/s. The first two legs stay below 0.06 m/s^2.
    with pytest.raises(ValueError, match=r'path\.poses\[3\]\.header\.stamp: .*acceleration '
                                         r'5\.53.* exceeds the limit max_accel_mps2 = 1'):
        plan_path(points, [I3] * 4, PathLimits(), 0.25, times=[0.0, 1.0, 2.0, 2.1])


def test_the_earliest_leg_beyond_a_limit_is_named():
    points = np.column_stack(([0.0, 0.005, 0.01, 0.1], np.zeros(4), np.zeros(4)))
    # The last leg, 9 cm in 0.3 s, is beyond the speed limit (0.3 m/s > 0.25 m/s); the
    # first, 5 mm in 0.05 s from rest, is only beyond the acceleration limit (it starts
    # with sddot = 2 (3 * 0.1 - 0.0137) / 0.05 = 11.5 m/s^2, peaks at 0.147 m/s): it is
    # named, not the last.
    with pytest.raises(ValueError, match=r'path\.poses\[1\]\.header\.stamp: .*acceleration'):
        plan_path(points, [I3] * 4, PathLimits(), 0.25, times=[0.0, 0.05, 1.0, 1.3])
    with pytest.raises(ValueError, match=r'path\.poses\[3\]\.header\.stamp: .*speed'):
        plan_path(points, [I3] * 4, PathLimits(), 0.25, times=[0.0, 0.5, 1.0, 1.3])


def test_non_increasing_stamps_are_refused():
    points = np.column_stack((np.linspace(0.0, 0.03, 4), np.zeros(4), np.zeros(4)))
    with pytest.raises(ValueError, match=r'path\.poses\[2\]\.header\.stamp: 1\.0 s is not '
                                         r'after poses\[1\] at 1\.0 s'):
        plan_path(points, [I3] * 4, PathLimits(), 0.25, times=[0.0, 1.0, 1.0, 2.0])


def test_orientation_turns_about_a_fixed_axis():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    start = pin.exp3(np.array([0.3, -0.2, 0.5]))
    w = 0.8 * np.array([1.0, 2.0, -2.0]) / 3.0           # body frame, 0.8 rad
    end = start @ pin.exp3(w)
    length, speed = 0.1, 0.1
    path = plan_path([[0.0, 0.0, 0.0], [0.0, 0.0, length]], [start, end], limits, speed)
    # peak angular speed 0.8 rad / 0.1 m * 0.1 m/s = 0.8 rad/s < 1: the timing is the line's
    assert math.isclose(path.duration, length / speed + speed / a_t, rel_tol=1e-9)
    times = np.arange(STEP, path.duration - STEP, PERIOD)
    samples = [path.sample(t) for t in times]
    rate_bound = np.linalg.norm(w) / length * derivative_error_bound(a_t) + 1e-9
    for t, x in zip(times, samples):
        # R = R_0 exp(lambda w), lambda = s / L: a fixed axis
        np.testing.assert_allclose(pin.log3(start.T @ x.rotation), x.s / length * w,
                                   atol=1e-12)
        # R(t + h) R(t - h)^T = R_0 exp((lambda+ - lambda-) w) R_0^T, so the central
        # difference is R_0 w times that of lambda = s / L: off by at most |w| / L a' h / 2
        after, before = path.sample(t + STEP).rotation, path.sample(t - STEP).rotation
        omega = pin.log3(after @ before.T) / (2.0 * STEP)
        assert np.linalg.norm(omega - x.twist[3:]) <= rate_bound
        sddot = float(np.dot(x.accel[:3], [0.0, 0.0, 1.0]))
        np.testing.assert_allclose(x.accel[3:], start @ w * sddot / length, atol=1e-12)
    assert max(np.linalg.norm(x.twist[3:]) for x in samples) <= 0.8 * (1 + LIMIT_ROUNDING)
    np.testing.assert_allclose(path.sample(path.duration).rotation, end, atol=1e-15)


def test_a_fast_rotation_slows_the_leg_without_stamps():
    limits = PathLimits()
    a_t = tangential_limit(limits)
    angle, length = 1.5, 0.01
    end = pin.exp3(np.array([0.0, 0.0, angle]))
    path = plan_path([[0.0, 0.0, 0.0], [length, 0.0, 0.0]], [I3, end], limits, 0.25)
    # omega = angle / L * v <= 1 rad/s: v <= L / angle * 1 rad/s; cruise at that cap
    cap = length / angle * limits.max_angular_speed_rps
    assert math.isclose(path.duration, length / cap + cap / a_t, rel_tol=1e-9)
    _, twist, _, _ = sampled(path, np.arange(0.0, path.duration, PERIOD))
    omega = np.linalg.norm(twist[:, 3:], axis=1)
    assert omega.max() <= limits.max_angular_speed_rps * (1.0 + LIMIT_ROUNDING)
    assert omega.max() >= limits.max_angular_speed_rps * (1.0 - LIMIT_ROUNDING)


def test_a_fast_rotation_with_stamps_is_refused():
    end = pin.exp3(np.array([3.0, 0.0, 0.0]))
    # one stamp interval, rest to rest: peak dlambda/dt = 1.5 / T, 1.5 * 3 rad / 2 s
    with pytest.raises(ValueError, match=r'path\.poses\[1\]\.pose\.orientation: .*angular '
                                         r'speed 2\.25 rad/s .*max_angular_speed_rps = 1'):
        plan_path([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]], [I3, end], PathLimits(), 0.25,
                  times=[0.0, 2.0])


def test_a_zero_length_path_rotates_in_place():
    limits = PathLimits()
    end = pin.exp3(np.array([0.0, 0.6, 0.0]))
    where = [0.1, 0.2, 0.3]
    path = plan_path([where, [0.1, 0.2, 0.3 + 5e-7]], [I3, end], limits, 0.1)
    np.testing.assert_array_equal(path.waypoints, [where])
    assert path.length == 0.0
    # lambda = 3u^2 - 2u^3: peak rate 1.5 / T at u = 1/2, set to the limit: T = 1.5 * 0.6 / 1
    assert math.isclose(path.duration, 0.9, rel_tol=1e-12)
    middle = path.sample(0.45)
    np.testing.assert_allclose(middle.twist, [0.0, 0.0, 0.0, 0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(pin.log3(middle.rotation), [0.0, 0.3, 0.0], atol=1e-12)
    assert middle.progress == 1.0
    np.testing.assert_allclose(path.sample(0.9).rotation, end, atol=1e-15)
    still = plan_path([where], [I3], limits, 0.1)
    assert still.duration == 0.0
    np.testing.assert_array_equal(still.sample(1.0).position, where)


def test_close_points_are_merged_keeping_the_later_rotation():
    turned = pin.exp3(np.array([0.0, 0.0, 0.4]))
    points = [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.05 + 5e-7, 0.0, 0.0], [0.1, 0.0, 0.0]]
    path = plan_path(points, [I3, I3, turned, turned], PathLimits(), 0.1)
    np.testing.assert_array_equal(path.waypoints, [points[0], points[1], points[3]])
    # the merged waypoint has the later rotation: the first leg turns by 0.4 rad
    at_merged = path.sample(path.duration / 2.0)
    np.testing.assert_allclose(at_merged.position, points[1], atol=1e-12)
    np.testing.assert_allclose(at_merged.rotation, turned, atol=1e-12)
    # points merged into the first keep the first rotation: the motion starts at the
    # current reference, without a jump
    start = plan_path([points[0], [5e-7, 0.0, 0.0], points[3]], [I3, turned, I3],
                      PathLimits(), 0.1)
    np.testing.assert_array_equal(start.waypoints, [points[0], points[3]])
    for t in (0.0, start.duration / 2.0):
        np.testing.assert_allclose(start.sample(t).rotation, I3, atol=1e-15)


@pytest.mark.parametrize('name', ['max_speed_mps', 'max_accel_mps2', 'max_angular_speed_rps'])
@pytest.mark.parametrize('value', [0.0, -1.0, math.nan, math.inf])
def test_bad_limits_are_refused(name, value):
    with pytest.raises(ValueError, match=rf'{name}: {value!r}.* finite and > 0 \(limit 0\)'):
        PathLimits(**{name: value})


def test_bad_poses_are_refused():
    limits = PathLimits()
    good = [[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.1, 0.0]]
    with pytest.raises(ValueError, match=r'goal\.poses\[2\]\.pose\.position: .*nan'):
        plan_path(good[:2] + [[0.1, math.nan, 0.0]], [I3] * 3, limits, 0.1, field='goal')
    with pytest.raises(ValueError, match=r'path\.poses\[1\]\.pose\.position: .*shape \(2,\)'):
        plan_path([[0.0, 0.0, 0.0], [0.1, 0.0]], [I3] * 2, limits, 0.1)
    with pytest.raises(ValueError, match=r'path\.poses\[1\]\.pose\.orientation'):
        plan_path(good, [I3, np.eye(2), I3], limits, 0.1)
    with pytest.raises(ValueError, match=r'path\.poses: 3 positions but 2 rotations'):
        plan_path(good, [I3] * 2, limits, 0.1)
    with pytest.raises(ValueError, match=r'path\.poses\[1\]\.header\.stamp: .*nan'):
        plan_path(good, [I3] * 3, limits, 0.1, times=[0.0, math.nan, 1.0])


@pytest.mark.parametrize('speed', [0.3, 0.0, -0.1, math.nan])
def test_a_bad_speed_is_refused(speed):
    with pytest.raises(ValueError, match=rf'path\.speed: speed_mps = {speed!r} m/s .*limit '
                                         r'max_speed_mps = 0\.25'):
        plan_path([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]], [I3] * 2, PathLimits(), speed)


def test_distance_to_path():
    _, _, path = zigzag(0.005)
    position, _, _, _ = sampled(path, np.arange(0.0, path.duration, PERIOD))
    # points of the curve: within the chord tolerance of the arcs (exact on the legs)
    assert path.distance_to_path(position).max() <= DISTANCE_TOLERANCE_M
    # 1 cm off the first leg (y = 0, 0 <= x <= 5 cm), on the side away from the rest
    # of the staircase (which is at y >= 0): the leg is the nearest part, at 1 cm
    d = 0.01
    np.testing.assert_allclose(path.distance_to_path([0.02, -d, 0.0]), [d], rtol=1e-12)
    np.testing.assert_allclose(path.distance_to_path([[0.02, 0.0, 0.3]]), [0.3], rtol=1e-12)
    # seen along z, an offset along z disappears; an in-plane offset does not
    up = [0.0, 0.0, 1.0]
    np.testing.assert_allclose(path.distance_to_path([[0.02, -d, 0.3], [0.02, 0.0, 0.3]],
                                                     normal=up), [d, 0.0], atol=1e-15)
    with pytest.raises(ValueError, match='normal: norm 2'):
        path.distance_to_path([[0.0, 0.0, 0.0]], normal=[0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match='points'):
        path.distance_to_path([[0.0, 0.0]])
