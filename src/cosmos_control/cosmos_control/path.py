"""
A reference motion through a list of waypoints, within speed and acceleration limits.

This is not from the paper. It produces the moving reference x_d, xdot_d, xddot_d of eq. 9
(position, twist and acceleration of the desired frame) that a task commander samples at
its rate (~100 Hz) while a motion runs.

Frames and units
----------------
R0 is the base frame (URDF ``base_link``). Every position, rotation, twist and acceleration
is in R0, in SI units: positions m, rotations R0 <- desired frame (3, 3), twists
[v; omega] (m/s, rad/s), accelerations [a; alpha] (m/s^2, rad/s^2), times s, arc length s
in m.

Geometry
--------
The positions are merged where consecutive points are closer than MERGE_DISTANCE_M (the
first point of a run is kept; points merged into the first one keep the first rotation,
since the motion starts at the current reference; later runs keep their last rotation).
The curve is the polyline through the merged points with each interior vertex replaced by a
circular arc tangent to both legs (a corner blend). The blend radius at a vertex of turn
angle theta is min(blend_radius_m, the radius whose tangent length r tan(theta / 2) is half
the shorter adjacent leg), counting the whole first and last legs instead of their halves.
A vertex with theta < STRAIGHT_ANGLE_RAD has no arc; a reversal (theta > pi -
REVERSAL_ANGLE_RAD), a blend radius of 0 or a radius below MIN_BLEND_RADIUS_M gives no arc
and the motion stops at the vertex (a stop vertex).

Timing
------
Without stamps: the fastest profile of the arc length s with tangential acceleration
|sddot| <= a' = max_accel_mps2 / sqrt(2), speed <= speed_mps, speed <= sqrt(a' r) on an arc
of radius r (normal acceleration <= a'), angular speed <= max_angular_speed_rps (a leg that
rotates is slowed, not refused), at rest at both ends and at stop vertices. It is the
forward/backward pass over a grid in s of spacing <= GRID_SPACING_M whose nodes include
every segment end and every waypoint; the speed between nodes has constant acceleration
(v^2 linear in s), timed by ds = (v_i + v_{i+1}) / 2 dt.

Grid error: none beyond rounding. The caps are constant between nodes, so between nodes k
and k+1 the exact fastest v^2(s) is min(v_k^2 + 2 a' (s - s_k), v_{k+1}^2 + 2 a' (s_{k+1} -
s), cap^2), a broken line whose kinks (from accelerating to cruising or braking) are added
as nodes; v^2 is then linear in s between nodes (constant acceleration), so the speed and
the normal acceleration between nodes are below their values at the nodes and |sddot| <= a'
in every interval. The sampled profile is the exact fastest one and keeps the limits to a
relative LIMIT_ROUNDING (rounding only); the duration is exact to the same order.

With stamps (``times``, e.g. those of a nav_msgs/Path relative to the first): s(t) is the
piecewise cubic Hermite through (t_i - t_0, s_i), s_i the arc length at waypoint i (the
middle of its arc for a blended vertex), with Fritsch-Carlson (PCHIP) monotone slopes, zero
slope at both ends and at stop vertices. The result is checked by sampling (every grid
spacing in s, at least 16 samples per stamp interval and where the speed peaks): speed <=
max_speed_mps, |tangential + normal acceleration| <= max_accel_mps2 and angular speed <=
max_angular_speed_rps, else ValueError naming the stamp (or orientation) of the offending
leg.

Orientation
-----------
Between waypoints i and i+1 (arc lengths s_i, s_{i+1}): R(s) = R_i exp(lambda w),
w = log3(R_i^T R_{i+1}), lambda = (s - s_i) / (s_{i+1} - s_i); omega = R_i w dlambda/dt and
alpha = R_i w d2lambda/dt2 (R0). The axis is constant within a leg and changes at the
waypoints, so omega is continuous only where the axis does not change or the motion is at
rest. A zero-length path (every point merged) rotates in place from the first rotation to
the last with lambda = 3 u^2 - 2 u^3, u = t / T, whose peak angular speed 1.5 |w| / T is
the limit (PathLimits has no angular acceleration limit; a constant rate would jump).
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence, Union

import numpy as np
import pinocchio as pin

from .task_specification import validate_rotation

#: Consecutive points closer than this are merged (m).
MERGE_DISTANCE_M = 1e-6
#: A vertex turning by less than this is straight through: no arc, no stop (rad).
STRAIGHT_ANGLE_RAD = 1e-9
#: A vertex turning by more than pi minus this is a reversal: no arc, the motion stops (rad).
REVERSAL_ANGLE_RAD = 1e-3
#: A blend radius below this gives no arc: the motion stops at the vertex (m).
MIN_BLEND_RADIUS_M = 1e-6
#: Largest spacing of the grid in arc length of the timing (m).
GRID_SPACING_M = 5e-4
#: Relative rounding allowed on the limits (speed, acceleration, angular speed).
LIMIT_ROUNDING = 1e-9
#: Largest distance between an arc and the chords distance_to_path measures to (m).
DISTANCE_TOLERANCE_M = 1e-7
#: Rotations smaller than this angle are no rotation (rad).
MIN_ROTATION_RAD = 1e-12
#: Largest accepted | |normal| - 1 | of distance_to_path's normal.
NORMAL_NORM_TOLERANCE = 1e-6
#: Fewest samples per stamp interval of the check of a timed path.
MIN_CHECK_SAMPLES = 16

ArrayLike = Union[np.ndarray, Sequence]


def _positive(name: str, value: float, unit: str) -> float:
    """Return ``value`` as a float; refuse anything but a finite number > 0."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f'{name}: expected a number > 0 {unit}, got {value!r}') from None
    if not (math.isfinite(number) and number > 0.0):
        raise ValueError(f'{name}: {value!r} {unit} must be finite and > 0 (limit 0)')
    return number


@dataclass(frozen=True)
class PathLimits:
    """
    Speed and acceleration limits of a path's reference motion (R0, SI).

    - ``max_speed_mps``: largest speed of the reference point (m/s).
    - ``max_accel_mps2``: largest norm of its acceleration, tangential plus normal (m/s^2).
      Without stamps each part is held to max_accel_mps2 / sqrt(2).
    - ``max_angular_speed_rps``: largest angular speed of the reference frame (rad/s).

    :raises ValueError: naming the field and the value, for a value not finite and > 0.
    """

    max_speed_mps: float = 0.25
    max_accel_mps2: float = 1.0
    max_angular_speed_rps: float = 1.0

    def __post_init__(self) -> None:
        """Check that every limit is finite and > 0; store them as floats."""
        for name, unit in (('max_speed_mps', 'm/s'), ('max_accel_mps2', 'm/s^2'),
                           ('max_angular_speed_rps', 'rad/s')):
            object.__setattr__(self, name, _positive(name, getattr(self, name), unit))


@dataclass(frozen=True)
class PathSample:
    """
    The reference at one time: x_d, xdot_d, xddot_d of eq. 9.

    - ``position`` (3,): m, R0.
    - ``rotation`` (3, 3): R0 <- desired frame.
    - ``twist`` (6,): [v; omega], m/s and rad/s, R0.
    - ``accel`` (6,): [a; alpha], m/s^2 and rad/s^2, R0.
    - ``s``: arc length travelled along the path (m).
    - ``progress``: s / length in [0, 1] (1 for a zero-length path).
    """

    position: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    accel: np.ndarray
    s: float
    progress: float


class _Curve:
    """The blended curve: straight segments and corner arcs, by arc length (R0, m)."""

    def __init__(self, points: np.ndarray, blend_radius: float) -> None:
        """Build the segments through ``points`` (M >= 2, (M, 3)) with corner arcs."""
        count = len(points)
        legs = np.diff(points, axis=0)
        leg_lengths = np.linalg.norm(legs, axis=1)
        units = legs / leg_lengths[:, None]
        # Usable tangent length on each leg: whole first and last legs, half of the others.
        usable = leg_lengths / 2.0
        usable[0] = leg_lengths[0]
        usable[-1] = leg_lengths[-1]
        # Per vertex: tangent length d, radius r (0: no arc), stop flag.
        tangent = np.zeros(count)
        radius = np.zeros(count)
        self.stop_vertex = np.zeros(count, dtype=bool)
        for j in range(1, count - 1):
            cos_turn = float(np.clip(np.dot(units[j - 1], units[j]), -1.0, 1.0))
            turn = math.acos(cos_turn)
            if turn < STRAIGHT_ANGLE_RAD:
                continue
            half_tan = math.tan(turn / 2.0)
            r = 0.0
            if turn <= math.pi - REVERSAL_ANGLE_RAD:
                r = min(blend_radius, min(usable[j - 1], usable[j]) / half_tan)
            if r < MIN_BLEND_RADIUS_M:
                self.stop_vertex[j] = True
                continue
            radius[j], tangent[j] = r, r * half_tan
        kinds, starts, dirs, normals, centres, radii, angles, lengths = ([] for _ in range(8))
        vertex_s = np.zeros(count)
        s = 0.0

        def add(kind, start, direction, normal, centre, r, angle, length):
            kinds.append(kind)
            starts.append(start)
            dirs.append(direction)
            normals.append(normal)
            centres.append(centre)
            radii.append(r)
            angles.append(angle)
            lengths.append(length)

        zero = np.zeros(3)
        for k in range(count - 1):
            start = points[k] + tangent[k] * units[k]
            length = leg_lengths[k] - tangent[k] - tangent[k + 1]
            if length > 1e-12:
                add(False, start, units[k], zero, zero, 0.0, 0.0, length)
                s += length
            if k + 1 < count - 1 and radius[k + 1] > 0.0:
                j = k + 1
                u_in, u_out = units[j - 1], units[j]
                normal = u_out - np.dot(u_out, u_in) * u_in
                normal /= np.linalg.norm(normal)
                arc_start = points[j] - tangent[j] * u_in
                turn = math.acos(float(np.clip(np.dot(u_in, u_out), -1.0, 1.0)))
                arc_length = radius[j] * turn
                add(True, arc_start, u_in, normal, arc_start + radius[j] * normal,
                    radius[j], turn, arc_length)
                vertex_s[j] = s + arc_length / 2.0
                s += arc_length
            elif k + 1 < count:
                vertex_s[k + 1] = s
        vertex_s[-1] = s
        self.length = s
        self.vertex_s = vertex_s
        self.is_arc = np.array(kinds, dtype=bool)
        self.start = np.array(starts)
        self.direction = np.array(dirs)
        self.normal = np.array(normals)
        self.centre = np.array(centres)
        self.radius = np.array(radii)
        self.angle = np.array(angles)
        self.seg_length = np.array(lengths)
        self.seg_s = np.concatenate(([0.0], np.cumsum(self.seg_length)))
        self.end_point = points[-1].copy()

    def segment_index(self, s: np.ndarray) -> np.ndarray:
        """Return the index of the segment holding each arc length ``s``."""
        index = np.searchsorted(self.seg_s, s, side='right') - 1
        return np.clip(index, 0, len(self.seg_length) - 1)

    def curvature(self, s: np.ndarray) -> np.ndarray:
        """Return the curvature at each arc length ``s``: 1/r on arcs, 0 on lines (1/m)."""
        index = self.segment_index(s)
        radius = self.radius[index]
        return np.where(self.is_arc[index], 1.0 / np.where(radius > 0.0, radius, 1.0), 0.0)

    def evaluate(self, s: float):
        """Return (position, unit tangent, curvature vector kappa N) at arc length ``s``."""
        j = int(self.segment_index(s))
        sigma = min(max(s - self.seg_s[j], 0.0), self.seg_length[j])
        u = self.direction[j]
        if not self.is_arc[j]:
            return self.start[j] + sigma * u, u.copy(), np.zeros(3)
        r, n = self.radius[j], self.normal[j]
        phi = sigma / r
        c, sn = math.cos(phi), math.sin(phi)
        position = self.centre[j] + r * (-c * n + sn * u)
        return position, sn * n + c * u, (c * n - sn * u) / r

    def polyline(self) -> np.ndarray:
        """Return points whose chords stay within DISTANCE_TOLERANCE_M of the curve."""
        points = [self.start[0]]
        for j in range(len(self.seg_length)):
            if not self.is_arc[j]:
                points.append(self.start[j] + self.seg_length[j] * self.direction[j])
                continue
            r, angle = self.radius[j], self.angle[j]
            if r > DISTANCE_TOLERANCE_M:
                step = 2.0 * math.acos(1.0 - DISTANCE_TOLERANCE_M / r)
                chords = max(1, math.ceil(angle / step))
            else:
                chords = 1
            phi = angle * np.arange(1, chords + 1) / chords
            points.extend(self.centre[j] + r * (-np.cos(phi)[:, None] * self.normal[j]
                                                + np.sin(phi)[:, None] * self.direction[j]))
        return np.array(points)


def _pchip_slopes(t: np.ndarray, s: np.ndarray, zero: np.ndarray) -> np.ndarray:
    """Return Fritsch-Carlson monotone slopes of s(t); 0 at the ends and where ``zero``."""
    h = np.diff(t)
    delta = np.diff(s) / h
    slopes = np.zeros(len(t))
    if len(t) > 2:
        w1 = 2.0 * h[1:] + h[:-1]
        w2 = h[1:] + 2.0 * h[:-1]
        left, right = delta[:-1], delta[1:]
        both = (left > 0.0) & (right > 0.0)
        safe_left = np.where(both, left, 1.0)
        safe_right = np.where(both, right, 1.0)
        mean = (w1 + w2) / (w1 / safe_left + w2 / safe_right)
        slopes[1:-1] = np.where(both & ~zero[1:-1], mean, 0.0)
    return slopes


def _as_time(value: float) -> float:
    """Return ``value`` as a finite float time (s)."""
    t = float(value)
    if not math.isfinite(t):
        raise ValueError(f't: must be a finite time in s, got {value!r}')
    return t


class PathInterpolant:
    """
    A reference motion along a blended path, built by ``plan_path`` (module doc).

    - ``duration``: s from the start at rest to the end at rest.
    - ``length``: m, the arc length of the blended curve.
    - ``waypoints`` (M, 3): the positions after merging (m, R0), for plots.

    ``sample(t)`` gives x_d, xdot_d, xddot_d of eq. 9 at t s since the start (cheap: two
    ``np.searchsorted`` into precomputed tables). ``distance_to_path`` measures how far points
    are from the blended curve.
    """

    def __init__(self, curve: Optional[_Curve], waypoints: np.ndarray, rotations: np.ndarray,
                 knot_t: np.ndarray, coeffs: np.ndarray, duration: float) -> None:
        """Store the tables; ``curve`` None is a zero-length path (a rotation in place)."""
        self._curve = curve
        self.waypoints = waypoints
        self.waypoints.setflags(write=False)
        self._rotations = rotations
        self._knot_t = knot_t
        self._coeffs = coeffs
        self.duration = float(duration)
        self.length = 0.0 if curve is None else float(curve.length)
        if curve is None:
            self._in_place_axis = pin.log3(rotations[0].T @ rotations[-1])
            self._polyline = waypoints[:1].copy()
            return
        self._wp_s = curve.vertex_s
        legs = len(waypoints) - 1
        self._leg_w = np.array([pin.log3(rotations[i].T @ rotations[i + 1])
                                for i in range(legs)])
        self._leg_ds = np.diff(self._wp_s)
        # omega per unit arc-length rate (R0): R_i w / (s_{i+1} - s_i)
        self._leg_omega = np.einsum('ijk,ik->ij', rotations[:-1], self._leg_w) / \
            self._leg_ds[:, None]
        self._polyline = curve.polyline()

    def _leg_index(self, s):
        """Return the orientation leg (waypoint i to i+1) holding arc length ``s``."""
        index = np.searchsorted(self._wp_s, s, side='right') - 1
        return np.clip(index, 0, len(self._leg_ds) - 1)

    def _timing(self, t: float):
        """Return (s, sdot, sddot) at t in (0, duration)."""
        k = int(np.clip(np.searchsorted(self._knot_t, t, side='right') - 1, 0,
                        len(self._coeffs) - 1))
        c0, c1, c2, c3 = self._coeffs[k]
        tau = t - self._knot_t[k]
        s = c0 + tau * (c1 + tau * (c2 + tau * c3))
        return s, c1 + tau * (2.0 * c2 + 3.0 * tau * c3), 2.0 * c2 + 6.0 * tau * c3

    def _at_rest(self, end: bool) -> PathSample:
        """Return the start (or the end) of the motion at rest."""
        position = self.waypoints[-1 if end else 0].copy()
        rotation = self._rotations[-1 if end else 0].copy()
        s = self.length if end else 0.0
        progress = 1.0 if (end or self.length == 0.0) else 0.0
        return PathSample(position, rotation, np.zeros(6), np.zeros(6), s, progress)

    def sample(self, t: float) -> PathSample:
        """
        Return the reference x_d, xdot_d, xddot_d at ``t`` s since the start (R0, SI).

        t <= 0 gives the start at rest, t >= duration the end at rest (zero twist and
        acceleration). Velocity is the time derivative of position and acceleration that of
        velocity (exactly for the position part; the tangential acceleration is piecewise
        constant without stamps, piecewise linear with them).
        """
        t = _as_time(t)
        if t <= 0.0:
            return self._at_rest(end=False)
        if t >= self.duration:
            return self._at_rest(end=True)
        if self._curve is None:
            u = t / self.duration
            lam = u * u * (3.0 - 2.0 * u)
            rate = 6.0 * u * (1.0 - u) / self.duration
            rate2 = (6.0 - 12.0 * u) / self.duration ** 2
            start = self._rotations[0]
            axis = start @ self._in_place_axis
            rotation = start @ pin.exp3(lam * self._in_place_axis)
            return PathSample(self.waypoints[0].copy(), rotation,
                              np.concatenate((np.zeros(3), axis * rate)),
                              np.concatenate((np.zeros(3), axis * rate2)), 0.0, 1.0)
        s, sdot, sddot = self._timing(t)
        s = min(max(s, 0.0), self.length)
        position, tangent, curvature = self._curve.evaluate(s)
        leg = int(self._leg_index(s))
        lam = min(max((s - self._wp_s[leg]) / self._leg_ds[leg], 0.0), 1.0)
        rotation = self._rotations[leg] @ pin.exp3(lam * self._leg_w[leg])
        omega = self._leg_omega[leg]
        twist = np.concatenate((tangent * sdot, omega * sdot))
        accel = np.concatenate((tangent * sddot + curvature * sdot * sdot, omega * sddot))
        return PathSample(position, rotation, twist, accel, float(s), float(s / self.length))

    def distance_to_path(self, points: ArrayLike,
                         normal: Optional[ArrayLike] = None) -> np.ndarray:
        """
        Return the distance (m) of each point to the blended curve.

        :param points: (N, 3) (or one (3,)) positions, m, R0.
        :param normal: optional unit (3,) vector of R0: the distance is then measured in the
            plane normal to it (the components along ``normal`` removed from the points and
            the curve), e.g. the distance across a table seen from above.
        :returns: (N,) distances, within DISTANCE_TOLERANCE_M of the exact ones (arcs are
            measured as chords).
        :raises ValueError: naming ``points`` or ``normal`` and the value.
        """
        try:
            query = np.array(points, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f'points: expected (N, 3) positions in m, got {points!r}') from None
        if query.shape == (3,):
            query = query[None, :]
        if query.ndim != 2 or query.shape[1] != 3 or not np.all(np.isfinite(query)):
            raise ValueError(
                f'points: expected finite (N, 3) positions in m, got shape {query.shape} '
                f'({query.tolist()!r})')
        poly = self._polyline
        if normal is not None:
            try:
                axis = np.array(normal, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f'normal: expected a unit 3-vector, got {normal!r}') from None
            if axis.shape != (3,) or not np.all(np.isfinite(axis)):
                raise ValueError(f'normal: expected a finite unit 3-vector, got {normal!r}')
            norm = float(np.linalg.norm(axis))
            if abs(norm - 1.0) > NORMAL_NORM_TOLERANCE:
                raise ValueError(
                    f'normal: norm {norm:.6g} differs from 1 by more than the limit '
                    f'{NORMAL_NORM_TOLERANCE:g} (got {axis.tolist()!r})')
            axis = axis / norm
            query = query - np.outer(query @ axis, axis)
            poly = poly - np.outer(poly @ axis, axis)
        if len(poly) == 1:
            return np.linalg.norm(query - poly[0], axis=1)
        a, ab = poly[:-1], np.diff(poly, axis=0)
        ab2 = np.einsum('ij,ij->i', ab, ab)
        inv = np.where(ab2 > 0.0, 1.0 / np.where(ab2 > 0.0, ab2, 1.0), 0.0)
        out = np.empty(len(query))
        chunk = max(1, 200000 // len(a))
        for first in range(0, len(query), chunk):
            ap = query[first:first + chunk, None, :] - a[None, :, :]
            frac = np.clip(np.einsum('mij,ij->mi', ap, ab) * inv, 0.0, 1.0)
            gap = ap - frac[:, :, None] * ab[None, :, :]
            out[first:first + chunk] = np.sqrt(np.einsum('mij,mij->mi', gap, gap).min(axis=1))
        return out


def _poses(positions, rotations, times, field: str):
    """Validate the poses; return (positions (N, 3), rotations (N, 3, 3), times or None)."""
    try:
        count = len(positions)
    except TypeError:
        raise ValueError(
            f'{field}.poses: expected N >= 1 positions (N, 3) in m, got {positions!r}') from None
    if count < 1:
        raise ValueError(f'{field}.poses: expected N >= 1 positions, got none')
    pos = np.empty((count, 3))
    for i, value in enumerate(positions):
        name = f'{field}.poses[{i}].pose.position'
        try:
            item = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f'{name}: expected 3 finite numbers (m), got {value!r}') from None
        if item.shape != (3,) or not np.all(np.isfinite(item)):
            raise ValueError(
                f'{name}: expected 3 finite numbers (m), got {value!r} (shape {item.shape})')
        pos[i] = item
    try:
        rotation_count = len(rotations)
    except TypeError:
        rotation_count = None
    if rotation_count != count:
        raise ValueError(
            f'{field}.poses: {count} positions but {rotation_count} rotations (expected '
            f'{count} 3x3 matrices)')
    rot = np.array([validate_rotation(rotations[i], f'{field}.poses[{i}].pose.orientation')
                    for i in range(count)])
    if times is None:
        return pos, rot, None
    try:
        stamps = np.array(times, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{field}.times: expected {count} stamps in s, got {times!r}') from None
    if stamps.shape != (count,):
        raise ValueError(
            f'{field}.times: expected shape ({count},) (one stamp per pose), got '
            f'{stamps.shape}')
    for i in range(count):
        if not math.isfinite(stamps[i]):
            raise ValueError(
                f'{field}.poses[{i}].header.stamp: must be finite, got {float(stamps[i])!r} s')
    return pos, rot, stamps


def _merge(positions: np.ndarray):
    """Return (kept index of each run's first point, run index of every point)."""
    first = [0]
    run = np.zeros(len(positions), dtype=int)
    for i in range(1, len(positions)):
        if np.linalg.norm(positions[i] - positions[first[-1]]) >= MERGE_DISTANCE_M:
            first.append(i)
        run[i] = len(first) - 1
    return np.array(first), run


def _grid(curve: _Curve, breaks: np.ndarray) -> np.ndarray:
    """Return the grid in s: every break, and spacing <= GRID_SPACING_M between them."""
    breaks = np.unique(np.clip(breaks, 0.0, curve.length))
    breaks = breaks[np.concatenate(([True], np.diff(breaks) > 1e-12))]
    pieces = [breaks[:1]]
    for a, b in zip(breaks[:-1], breaks[1:]):
        if b - a <= 0.0:
            continue
        count = max(1, math.ceil((b - a) / GRID_SPACING_M))
        pieces.append(np.linspace(a, b, count + 1)[1:])
    grid = np.concatenate(pieces)
    grid[-1] = curve.length
    return grid


def _fastest_timing(curve: _Curve, stop_s: np.ndarray, leg_cap: np.ndarray,
                    wp_s: np.ndarray, speed: float, accel: float):
    """Return (knot times, coefficients (K, 4)) of the fastest profile (module doc)."""
    grid = _grid(curve, np.concatenate((curve.seg_s, wp_s)))
    h = np.diff(grid)
    middle = grid[:-1] + h / 2.0
    segment = curve.segment_index(middle)
    cap = np.full(len(h), speed)
    arc = curve.is_arc[segment]
    cap[arc] = np.minimum(cap[arc], np.sqrt(accel * curve.radius[segment[arc]]))
    leg = np.clip(np.searchsorted(wp_s, middle, side='right') - 1, 0, len(leg_cap) - 1)
    cap = np.minimum(cap, leg_cap[leg])
    node_cap = np.concatenate(([0.0], np.minimum(cap[:-1], cap[1:]), [0.0]))
    if len(stop_s):
        index = np.clip(np.searchsorted(grid, stop_s), 1, len(grid) - 1)
        nearer = np.abs(grid[index - 1] - stop_s) < np.abs(grid[index] - stop_s)
        node_cap[index - nearer] = 0.0
    c2 = node_cap ** 2
    remaining = curve.length - grid
    forward = 2.0 * accel * grid + np.minimum.accumulate(c2 - 2.0 * accel * grid)
    backward = 2.0 * accel * remaining + \
        np.minimum.accumulate((c2 - 2.0 * accel * remaining)[::-1])[::-1]
    v2 = np.maximum(np.minimum(np.minimum(forward, backward), c2), 0.0)
    # Between nodes k, k+1 the exact fastest v^2 is min(rising from node k, falling to node
    # k+1, the interval's cap^2), a concave broken line: add its kinks as nodes.
    lo, hi, top = v2[:-1], v2[1:], cap ** 2
    kinks = np.concatenate((grid[:-1] + (top - lo) / (2.0 * accel),
                            grid[1:] - (top - hi) / (2.0 * accel),
                            middle + (hi - lo) / (4.0 * accel)))
    owner = np.tile(np.arange(len(h)), 3)
    inside = (kinks > grid[owner] + 1e-12) & (kinks < grid[owner + 1] - 1e-12)
    kinks, owner = kinks[inside], owner[inside]
    kink_v2 = np.minimum(np.minimum(lo[owner] + 2.0 * accel * (kinks - grid[owner]),
                                    hi[owner] + 2.0 * accel * (grid[owner + 1] - kinks)),
                         top[owner])
    order = np.argsort(np.concatenate((grid, kinks)), kind='stable')
    grid = np.concatenate((grid, kinks))[order]
    v = np.sqrt(np.maximum(np.concatenate((v2, kink_v2))[order], 0.0))
    h = np.diff(grid)
    dt = 2.0 * h / (v[:-1] + v[1:])
    a = np.clip((v[1:] - v[:-1]) / dt, -accel, accel)
    knot_t = np.concatenate(([0.0], np.cumsum(dt)))
    coeffs = np.column_stack((grid[:-1], v[:-1], a / 2.0, np.zeros(len(h))))
    return knot_t, coeffs


def _check_timed(curve: _Curve, knot_t, coeffs, knot_pose, leg_rate, leg_pose,
                 wp_s, limits: PathLimits, field: str) -> None:
    """Sample a timed path; refuse it where it first exceeds a limit (module doc)."""
    h = np.diff(knot_t)
    ds = np.diff(np.append(coeffs[:, 0], curve.length))
    counts = np.maximum(MIN_CHECK_SAMPLES, np.ceil(ds / GRID_SPACING_M).astype(int)) + 1
    interval = np.repeat(np.arange(len(h)), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    tau = offset / np.repeat(counts - 1, counts) * h[interval]
    c0, c1, c2, c3 = coeffs.T
    with np.errstate(divide='ignore', invalid='ignore'):
        peak = np.where(c3 != 0.0, -c2 / (3.0 * c3), -1.0)
    inside = (peak > 0.0) & (peak < h)
    interval = np.concatenate((interval, np.flatnonzero(inside)))
    tau = np.concatenate((tau, peak[inside]))
    k = interval
    s = c0[k] + tau * (c1[k] + tau * (c2[k] + tau * c3[k]))
    sdot = c1[k] + tau * (2.0 * c2[k] + 3.0 * tau * c3[k])
    sddot = 2.0 * c2[k] + 6.0 * tau * c3[k]
    accel = np.hypot(sddot, curve.curvature(s) * sdot * sdot)
    leg = np.clip(np.searchsorted(wp_s, c0 + ds / 2.0, side='right') - 1, 0,
                  len(leg_rate) - 1)
    omega = np.abs(sdot) * leg_rate[leg[k]]
    slack = 1.0 + LIMIT_ROUNDING
    checks = (
        (np.abs(sdot), limits.max_speed_mps, 'speed', 'm/s', 'max_speed_mps', False),
        (accel, limits.max_accel_mps2, 'acceleration', 'm/s^2', 'max_accel_mps2', False),
        (omega, limits.max_angular_speed_rps, 'angular speed', 'rad/s',
         'max_angular_speed_rps', True))
    # The earliest stamp interval beyond any limit (speed first, then acceleration, then
    # angular speed within it).
    found = [(int(k[values > limit * slack].min()), order)
             for order, (values, limit, *_) in enumerate(checks)
             if np.any(values > limit * slack)]
    if found:
        first, order = min(found)
        values, limit, what, unit, limit_name, angular = checks[order]
        reached = float(values[k == first].max())
        if angular:
            name = f'{field}.poses[{leg_pose[leg[first]]}].pose.orientation'
            reason = 'rotates too fast for the stamps'
        else:
            name = f'{field}.poses[{knot_pose[first + 1]}].header.stamp'
            reason = f'follows poses[{knot_pose[first]}] too closely'
        raise ValueError(
            f'{name}: {reason}: {what} {reached:.6g} {unit} between t = '
            f'{knot_t[first]:.6g} and {knot_t[first + 1]:.6g} s exceeds the limit '
            f'{limit_name} = {limit:g} {unit}')


def plan_path(positions: ArrayLike, rotations: ArrayLike, limits: PathLimits,
              speed_mps: float, blend_radius_m: float = 0.005,
              times: Optional[ArrayLike] = None, field: str = 'path') -> PathInterpolant:
    """
    Plan the reference motion through waypoints (module doc): x_d, xdot_d, xddot_d of eq. 9.

    Not from the paper. Everything in R0, SI units.

    :param positions: (N, 3) m, N >= 1; positions[0] is where the motion starts (the caller
        puts the current reference there).
    :param rotations: (N, 3, 3), R0 <- desired frame at each waypoint, checked and projected
        as by ``task_specification.validate_rotation``.
    :param limits: the speed and acceleration limits.
    :param speed_mps: cruise speed without ``times`` (finite, > 0, <= limits.max_speed_mps;
        checked but unused with ``times``, whose stamps set the speed).
    :param blend_radius_m: largest corner blend radius (m, >= 0; 0: stop at every corner).
    :param times: optional (N,) stamps (s): strictly increasing between distinct positions,
        non-decreasing between merged ones (a dwell).
    :param field: name of the input in error messages (f'{field}.poses[{i}]...').
    :raises ValueError: naming the field, the value and the limit, for non-finite or
        wrong-shape poses, bad limits or stamps, or a timed motion beyond the limits.
    """
    if not isinstance(limits, PathLimits):
        raise ValueError(f'{field}.limits: expected a PathLimits, got {limits!r}')
    try:
        speed = float(speed_mps)
    except (TypeError, ValueError):
        raise ValueError(f'{field}.speed: speed_mps = {speed_mps!r} is not a number') from None
    if not (math.isfinite(speed) and 0.0 < speed <= limits.max_speed_mps):
        raise ValueError(
            f'{field}.speed: speed_mps = {speed_mps!r} m/s must be finite, > 0 and <= the '
            f'limit max_speed_mps = {limits.max_speed_mps:g} m/s')
    try:
        blend = float(blend_radius_m)
    except (TypeError, ValueError):
        raise ValueError(
            f'{field}.blend_radius_m: {blend_radius_m!r} is not a number (m)') from None
    if not (math.isfinite(blend) and blend >= 0.0):
        raise ValueError(
            f'{field}.blend_radius_m: {blend_radius_m!r} m must be finite and >= 0 (limit 0)')
    pos, rot, stamps = _poses(positions, rotations, times, field)
    first, run = _merge(pos)
    if stamps is not None:
        for i in range(1, len(stamps)):
            distinct = run[i] != run[i - 1]
            if stamps[i] < stamps[i - 1] or (distinct and stamps[i] == stamps[i - 1]):
                raise ValueError(
                    f'{field}.poses[{i}].header.stamp: {float(stamps[i])!r} s is not after '
                    f'poses[{i - 1}] at {float(stamps[i - 1])!r} s (stamps must increase strictly '
                    f'between distinct positions)')
    # Each run's pose index: its last point (its rotation is kept); the first run keeps 0.
    last = np.append(first[1:] - 1, len(pos) - 1)
    pose_of = last.copy()
    pose_of[0] = 0
    waypoints = pos[first].copy()
    wp_rot = rot[pose_of].copy()
    if len(first) == 1:
        return _in_place(pos, rot, stamps, limits, field)
    curve = _Curve(waypoints, blend)
    wp_s = curve.vertex_s
    leg_angle = np.array([np.linalg.norm(pin.log3(wp_rot[i].T @ wp_rot[i + 1]))
                          for i in range(len(first) - 1)])
    leg_rate = leg_angle / np.diff(wp_s)   # rad per m of arc length
    if stamps is None:
        with np.errstate(divide='ignore'):
            leg_cap = np.where(leg_angle > MIN_ROTATION_RAD,
                               limits.max_angular_speed_rps / leg_rate, np.inf)
        knot_t, coeffs = _fastest_timing(curve, wp_s[curve.stop_vertex], leg_cap, wp_s, speed,
                                         limits.max_accel_mps2 / math.sqrt(2.0))
    else:
        t_rel = stamps - stamps[0]
        keep = np.concatenate(([True], np.diff(t_rel) > 0.0))
        knot_t = t_rel[keep]
        knot_s = wp_s[run[keep]]
        knot_pose = np.flatnonzero(keep)
        zero = curve.stop_vertex[run[keep]]
        slopes = _pchip_slopes(knot_t, knot_s, zero)
        h = np.diff(knot_t)
        delta = np.diff(knot_s) / h
        coeffs = np.column_stack((knot_s[:-1], slopes[:-1],
                                  (3.0 * delta - 2.0 * slopes[:-1] - slopes[1:]) / h,
                                  (slopes[:-1] + slopes[1:] - 2.0 * delta) / h ** 2))
        _check_timed(curve, knot_t, coeffs, knot_pose, leg_rate, last[1:], wp_s, limits,
                     field)
    return PathInterpolant(curve, waypoints, wp_rot, knot_t, coeffs, float(knot_t[-1]))


def _in_place(pos, rot, stamps, limits: PathLimits, field: str) -> PathInterpolant:
    """Return the zero-length path: a rotation in place from the first to the last pose."""
    angle = float(np.linalg.norm(pin.log3(rot[0].T @ rot[-1])))
    rotations = np.array([rot[0], rot[-1]])
    if stamps is None:
        duration = 1.5 * angle / limits.max_angular_speed_rps if angle > MIN_ROTATION_RAD \
            else 0.0
    else:
        duration = float(stamps[-1] - stamps[0])
        if angle > MIN_ROTATION_RAD:
            rate = 1.5 * angle / duration if duration > 0.0 else math.inf
            if rate > limits.max_angular_speed_rps * (1.0 + LIMIT_ROUNDING):
                raise ValueError(
                    f'{field}.poses[{len(rot) - 1}].pose.orientation: rotates too fast for '
                    f'the stamps: angular speed {rate:.6g} rad/s in place over {duration:.6g} '
                    f's exceeds the limit max_angular_speed_rps = '
                    f'{limits.max_angular_speed_rps:g} rad/s')
    return PathInterpolant(None, pos[:1].copy(), rotations, np.zeros(1), np.zeros((0, 4)),
                           duration)
