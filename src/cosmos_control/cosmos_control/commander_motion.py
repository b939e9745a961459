"""
The task commander's motion state machine (cosmos_nodes.commander_node), without ROS.

A command (a target pose, a desired wrench, a path; cosmos_control.commands has the checks
of its message's values) becomes a ``Motion``: an interpolant (cosmos_control.path) and,
for a wrench, the task in force (``ForceTask``: the selection of eq. 1-4 and F_d of eq.
22). ``MotionPlanner`` builds it, checked against the limits and the joint limits, from
where the motion starts (``start_pose``). ``CommanderMotion`` carries it out, one
``Segment`` per dynamics update:

- a wrench away from contact approaches along the force at approach_speed_mps (eq. 18's
  impact transition) for approach_travel_m at most ('approaching'); the sensed force along
  it at contact_threshold_n or more is contact (eq. 17, 22: the servos take over);
  approach_travel_m without contact ends the motion in free motion (failed);
- the motion is done once its interpolant is over, not approaching, and for a wrench the
  sensed force has settled on it (``settled``); a last segment holds its end; a motion the
  tip does not follow (tracking error beyond max_tracking_error_m) ends 'stopped' with the
  error, a last segment holding where the tip is, never 'done';
- the dynamics node's decision on the first segment decides the command
  (``on_task_status``); a refused segment later, the safe hold or an exception stop the
  motion where it is (``stop``);
- the motion's progress is its own time along the interpolant (``Motion.tau``), moved on by
  the updates, not read off the clock: after a gap between updates longer than
  extrapolate_s (a stalled process, lost coefficients) the servos have moved the last
  segment on for extrapolate_s and held it there, and the motion resumes from that point,
  from rest, its rate r (0 to 1: the reference moves at r times the interpolant's speed)
  rising at dr/dt = max_accel_mps2 (1 - r^2) / max_speed_mps. The streamed reference is
  then r xdot(tau) and r^2 xddot(tau) + dr/dt xdot(tau) (chain rule), within the speed,
  acceleration and angular-speed limits the interpolant keeps (|xddot| <= max_accel_mps2,
  |xdot| <= max_speed_mps); it never jumps ahead, whatever the gap.

The node decodes and checks the messages, gives this object plain values (the update's
time, the sensed wrench, the tip's position), and publishes what it returns: the segments
(as TaskSpecs), the status values (~/status), the decisions (~/command_status).

Frames: R0 (base_link, z up). Units: m, rad, s, N, N m; times in ns of the graph's clock.
Not in the paper: the paper's user gives the specification itself (docs/commander.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
import math
from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from .commands import (check_reachable, project_out, safe_norm, streamed_reference,
                       wrench_selection)
from .control_laws import Mode
from .operational_space import OperationalSpaceModel
from .path import PathInterpolant, PathLimits, PathSample, plan_path

#: Path poses between workspace checks, m (each an inverse kinematics from the last).
REACH_CHECK_STEP_M = 0.01
#: A timed path's first pose is where the motion starts, within this, m.
TIMED_START_M = 1e-3
#: A wrench is carried out once the sensed force is within this fraction of it, at least
#: WRENCH_SETTLE_S after contact (the servos' transition_duration_s is 0.05 s), or
#: WRENCH_SETTLE_TIMEOUT_S after contact (s).
WRENCH_SETTLE_BAND = 0.1
WRENCH_SETTLE_S = 0.1
WRENCH_SETTLE_TIMEOUT_S = 1.0
#: The default largest tracking error (m, in the motion directions) of a motion that goes
#: on; beyond it the motion could not be followed and stops where the tip is.
MAX_TRACKING_ERROR_M = 0.05
#: A resuming motion's rate r within this of 1 is 1 (the speed then differs by this
#: fraction of it).
RATE_SNAP = 1e-6

Pose = Tuple[np.ndarray, np.ndarray]
#: A decision on a command: (command, its message's stamp in ns, accepted, text).
Decision = Tuple[str, int, bool, str]


@dataclass
class ForceTask:
    """The wrench in force: selection (eq. 1-4), F_d (eq. 22, N and N m), frames in R0."""

    mode: Mode                       # Mode.IMPACT_TRANSITION (approaching) or Mode.CONTACT
    direction: Optional[np.ndarray]  # unit force direction, R0 (None: a moment only)
    wrench: np.ndarray               # (6,) F_d, N, N m
    R_f: np.ndarray
    sigma_f: np.ndarray
    R_r: np.ndarray
    sigma_r: np.ndarray


@dataclass
class Motion:
    """One command being carried out (times: ns of the graph's clock)."""

    command: str                    # 'pose', 'wrench' or 'path'
    interpolant: PathInterpolant
    force: Optional[ForceTask]
    approach: bool                  # approaching the surface along the force
    stamp_ns: int = 0               # the command message's stamp (its decision's key)
    start_ns: Optional[int] = None  # the update it started at (sim time)
    along: float = 0.0              # m travelled along the force while approaching
    first_ns: int = 0               # ns, clock of the node: its first segment's stamp
    contact_ns: Optional[int] = None  # the update contact was sensed at (a wrench)
    last_sample: Optional[PathSample] = None  # the interpolant's sample at the latest update
    tau: float = 0.0                # s, the motion's time along its interpolant (progress)
    rate: float = 1.0               # r, dtau/dt (below 1 while resuming from an interruption)
    last_ns: Optional[int] = None   # the latest update's stamp
    anchor: Optional[Tuple[int, float]] = None  # (update ns, tau) since r is 1: tau exact
    interruptions: int = 0          # gaps between updates longer than extrapolate_s
    errors: List[float] = field(default_factory=list)         # m, per update
    force_errors: List[float] = field(default_factory=list)   # N, per update in contact


@dataclass(frozen=True)
class Segment:
    """
    One streamed segment: the task (``force``; None: free motion) with a moving reference.

    x_d ``position`` (3,) m, ``rotation`` (3, 3) R0 <- desired frame, xdot_d ``twist`` (6,)
    m/s and rad/s, xddot_d ``accel`` (6,) (eq. 9's inputs, R0), moved on by the servos for
    ``duration_s`` at most after the update it is stamped with.
    """

    position: np.ndarray
    rotation: np.ndarray
    twist: np.ndarray
    accel: np.ndarray
    duration_s: float
    force: Optional[ForceTask]


@dataclass(frozen=True)
class Step:
    """What one update decided: the segment to send and the status values to publish."""

    segment: Segment
    status: Dict[str, str]
    ended: Optional[str] = None     # how the motion ended at this update (None: it goes on)


@dataclass(frozen=True)
class MotionSettings:
    """The commander's parameters the updates read (their names; units in the names)."""

    approach_speed_mps: float
    approach_travel_m: float
    contact_threshold_n: float
    extrapolate_s: float
    update_period_s: float          # the dynamics node's update period, s
    max_speed_mps: float = PathLimits.max_speed_mps       # a resuming motion's rate rise
    max_accel_mps2: float = PathLimits.max_accel_mps2
    max_tracking_error_m: float = MAX_TRACKING_ERROR_M    # beyond: the motion stops

    @classmethod
    def of(cls, params: Mapping[str, float], update_period_s: float) -> 'MotionSettings':
        """Return the settings from a mapping of parameter names to values."""
        return cls(update_period_s=float(update_period_s),
                   **{name: float(params[name]) for name in _PARAMETER_FIELDS})


#: The fields of MotionSettings that are parameters of the commander.
_PARAMETER_FIELDS = tuple(f.name for f in fields(MotionSettings) if f.name != 'update_period_s')


def start_pose(reference: Optional[Pose], held: Pose, held_moving: bool, tip: Pose) -> Pose:
    """
    Return where a new motion starts (R0): the reference the task in force holds.

    ``reference``: the last segment's end while the task in force is the commander's (a
    streamed one); after a specification from elsewhere (task_spec, the safe hold's:
    ``CommanderMotion.forget_task``) None, and then the task's ``held`` pose (x_d, R_d of
    the coefficients) unless it moves (``held_moving``: xdot_d not zero), else the tip's.
    """
    if reference is not None:
        return reference
    if not held_moving:
        return (np.array(held[0], dtype=float), np.array(held[1], dtype=float).reshape(3, 3))
    return tip


@dataclass(frozen=True)
class MotionPlanner:
    """
    Build a command's Motion within the limits and the joint limits (R0, SI).

    ``model`` at the configuration ``q`` (rad) checks the reach; ``speed_mps`` is the speed
    of a pose and of a path without stamps, ``blend_radius_m`` the largest corner blend.
    """

    model: OperationalSpaceModel
    q: np.ndarray
    limits: PathLimits
    speed_mps: float
    blend_radius_m: float

    def plan(self, positions, rotations, times=None, field: str = 'path') -> PathInterpolant:
        """Plan the interpolant through the poses and check its reach (ValueError names it)."""
        if self.speed_mps > self.limits.max_speed_mps:
            raise ValueError(f'parameter speed_mps = {self.speed_mps:g} m/s: above '
                             f'max_speed_mps = {self.limits.max_speed_mps:g} m/s')
        interpolant = plan_path(positions, rotations, self.limits, self.speed_mps,
                                self.blend_radius_m, times=times, field=field)
        steps = max(1, int(math.ceil(interpolant.length / REACH_CHECK_STEP_M)))
        samples = [interpolant.sample(interpolant.duration * k / steps)
                   for k in range(1, steps + 1)]
        check_reachable(self.model, self.q, [(s.position, s.rotation) for s in samples],
                        lambda i: f'{field} at {100 * (i + 1) / steps:.0f} % of its length')
        return interpolant

    def pose(self, start: Pose, target: Pose) -> Motion:
        """Return a straight line from ``start`` to ``target`` in free motion (Omega = I)."""
        interpolant = self.plan([start[0], target[0]], [start[1], target[1]], field='pose')
        return Motion('pose', interpolant, None, False)

    def wrench(self, force: np.ndarray, moment: np.ndarray, start: Pose,
               sensed: np.ndarray, contact_threshold_n: float) -> Motion:
        """
        Return the motion of a desired wrench [force; moment] (R0, N and N m) held at start.

        The selection comes from the wrench (commands.wrench_selection). ``sensed``: the
        sensed wrench F_s (6,); its force along the wrench's below ``contact_threshold_n``
        (N): not in contact, the motion approaches (Mode.IMPACT_TRANSITION, eq. 18),
        otherwise Mode.CONTACT (eq. 17, 22). A zero wrench: free motion where it starts.
        """
        hold = plan_path([start[0]], [start[1]], self.limits, self.speed_mps)
        if not np.any(np.r_[force, moment]):
            return Motion('wrench', hold, None, False)
        R_f, sigma_f, R_r, sigma_r = wrench_selection(force, moment)
        magnitude = safe_norm(force)    # no overflow near the float range
        direction = (force / magnitude if magnitude > 0.0 else None)
        contact = direction is not None and \
            float(np.asarray(sensed)[:3] @ direction) >= contact_threshold_n
        approach = direction is not None and not contact
        mode = Mode.IMPACT_TRANSITION if approach else Mode.CONTACT
        task = ForceTask(mode, direction, np.r_[force, moment], R_f, sigma_f, R_r, sigma_r)
        return Motion('wrench', hold, task, approach)

    def path(self, positions: Sequence[np.ndarray], rotations: Sequence[np.ndarray],
             stamps_ns: Sequence[int], start: Pose, force: Optional[ForceTask]) -> Motion:
        """
        Return the motion through the poses (R0) from ``start``, keeping ``force`` in force.

        Along the force direction the path's coordinate is left to the force loop
        (commands.project_out). ``stamps_ns`` all zero: at speed_mps; otherwise each pose's
        time from the first, which the limits must allow, and the first pose is where the
        motion starts, within TIMED_START_M.
        """
        p0, R0 = start
        if force is not None and force.direction is not None:
            positions = list(project_out(np.array(positions), force.direction, p0))
        else:
            positions = list(positions)
        rotations = list(rotations)
        times = None
        if any(stamps_ns):
            # a timed path starts at its first pose, at that pose's stamp: where the motion
            # starts (the reference the last segment left), within TIMED_START_M
            times = [(stamp - stamps_ns[0]) * 1e-9 for stamp in stamps_ns]
            # the stamps are checked against the limits first, on the poses as given
            plan_path(positions, rotations, self.limits, self.speed_mps,
                      self.blend_radius_m, times=times, field='path')
            gap = float(np.linalg.norm(positions[0] - p0))
            if gap > TIMED_START_M:
                raise ValueError(f'path.poses[0].pose.position: a timed path (stamped poses) '
                                 f'starts where the motion starts, {np.round(p0, 4).tolist()} '
                                 f'm; it is {gap:.4g} m away (limit {TIMED_START_M:g} m): '
                                 'send a target_pose to it first')
            positions[0] = p0
        else:
            positions, rotations = [p0] + positions, [R0] + rotations
        interpolant = self.plan(positions, rotations, times, field='path')
        return Motion('path', interpolant, force, False)


class CommanderMotion:
    """
    The commander's state: the motion in progress, the task in force, the last reference.

    ``force``: the wrench in force (None: free motion); ``reference``: (p, R) the last
    segment ends at (R0); ``pending``: (command, its stamp, its first segment's stamp or
    None) awaiting the dynamics node's decision on that segment; ``planning``: the command
    being planned (off the streaming thread; None: none), which makes the commander busy.
    """

    def __init__(self) -> None:
        """Start idle, in free motion, without a reference."""
        self.motion: Optional[Motion] = None
        self.force: Optional[ForceTask] = None
        self.reference: Optional[Pose] = None
        self.last_result = ''           # how the last motion ended
        self.pending: Optional[Tuple[str, int, Optional[int]]] = None
        self.pending_motion: Optional[Motion] = None
        self.planning: Optional[str] = None

    def forget_task(self) -> None:
        """Forget the wrench in force and the reference: a task from elsewhere is in force."""
        self.force, self.reference = None, None

    def progress(self) -> float:
        """Return how far the motion is along its interpolant, 0 to 1 (not started: 0)."""
        m = self.motion
        if m is None or m.last_sample is None:
            return 0.0
        return m.last_sample.progress

    def check_idle(self) -> None:
        """Refuse a command while one is planned or in progress (ValueError: how far)."""
        if self.planning is not None:
            raise ValueError(f'a {self.planning} is being planned (commands are taken one at '
                             'a time)')
        m = self.motion
        if m is not None:
            raise ValueError(f'a {m.command} is in progress ({100 * self.progress():.0f} '
                             '% done; commands are taken one at a time)')

    def accept(self, name: str, motion: Motion, stamp_ns: int, first_ns: int) -> None:
        """Start ``motion`` for command ``name`` (message stamp ``stamp_ns``) at ``first_ns``."""
        motion.stamp_ns = stamp_ns
        motion.first_ns = first_ns
        self.motion, self.pending, self.pending_motion = motion, (name, stamp_ns, None), motion
        self.last_result = ''

    def sent(self, stamp_ns: int) -> None:
        """Note a segment sent, stamped ``stamp_ns``: the first after a command decides it."""
        if self.pending is not None and self.pending[2] is None:
            self.pending = (*self.pending[:2], stamp_ns)

    def update(self, now_ns: int, sensed: np.ndarray, p_tip: np.ndarray,
               settings: MotionSettings) -> Optional[Step]:
        """
        Carry the motion on at the update stamped ``now_ns``; None when idle.

        ``sensed``: F_s (6,), N and N m, R0; ``p_tip``: the contact point at this update,
        m, R0 (the tracking error). Returns the segment to send and the status values.
        """
        m = self.motion
        if m is None:
            return None
        if m.start_ns is None:
            m.start_ns = now_ns
        # the same update again (coefficients sent twice): the motion does not move on
        fresh = m.last_ns is None or now_ns > m.last_ns
        rate_dot = self.advance(m, now_ns, settings)
        sample = m.last_sample = m.interpolant.sample(m.tau)
        u = None if m.force is None else m.force.direction
        if m.approach:
            if float(sensed[:3] @ u) >= settings.contact_threshold_n:
                m.approach = False      # in contact: the servos have taken over (eq. 18, 17)
            elif m.along >= settings.approach_travel_m:
                return self.finish(m, sample, 'no contact within approach_travel_m = '
                                   f'{settings.approach_travel_m:g} m: holding in free '
                                   'motion', failed=True)
            elif fresh:
                m.along = min(m.along + settings.approach_speed_mps * settings.update_period_s,
                              settings.approach_travel_m)
        if m.tau >= m.interpolant.duration and not m.approach \
                and self.settled(m, now_ns, sensed):
            return self.finish(m, sample, 'done')
        # the reference moved on at r times the interpolant's rate (module doc)
        position, twist, accel = streamed_reference(
            sample.position, m.rate * sample.twist,
            m.rate ** 2 * sample.accel + rate_dot * sample.twist, u, m.along,
            settings.approach_speed_mps if m.approach else 0.0)
        segment = Segment(position, sample.rotation, twist, accel, settings.extrapolate_s,
                          m.force)
        self.reference = (np.asarray(position, dtype=float),
                          np.asarray(sample.rotation, dtype=float))
        self.track(m, position, u, p_tip, sensed)
        if m.errors[-1] > settings.max_tracking_error_m:
            return self.finish(m, sample, 'stopped, the motion could not be followed: tracking '
                               f'error {m.errors[-1]:.4g} m beyond max_tracking_error_m = '
                               f'{settings.max_tracking_error_m:g} m', hold_at=p_tip)
        return Step(segment, self.status(m, sample))

    @staticmethod
    def advance(m: Motion, now_ns: int, settings: MotionSettings) -> float:
        """
        Move the motion's time ``m.tau`` on to the update ``now_ns``; return dr/dt (1/s).

        Module doc: by the time between updates while the rate r is 1 (exactly: from the
        anchor); after a gap longer than extrapolate_s from where the servos held the last
        segment (extrapolate_s at r times the rate), from rest; r then rises at
        max_accel_mps2 (1 - r^2) / max_speed_mps.
        """
        if m.last_ns is None:
            m.last_ns, m.anchor = now_ns, (now_ns, m.tau)
            return 0.0
        dt = (now_ns - m.last_ns) * 1e-9
        m.last_ns = now_ns
        if dt <= 0.0:
            return 0.0
        slope = settings.max_accel_mps2 / settings.max_speed_mps
        if dt > settings.extrapolate_s:
            m.tau = min(m.tau + m.rate * settings.extrapolate_s, m.interpolant.duration)
            m.rate, m.anchor = 0.0, None
            m.interruptions += 1
            return slope
        if m.anchor is not None:
            m.tau = m.anchor[1] + (now_ns - m.anchor[0]) * 1e-9
            return 0.0
        rate = min(1.0, m.rate + slope * (1.0 - m.rate ** 2) * dt)
        m.tau += 0.5 * (m.rate + rate) * dt
        m.rate = rate
        if rate >= 1.0 - RATE_SNAP:
            m.rate, m.anchor = 1.0, (now_ns, m.tau)
            return 0.0
        return slope * (1.0 - rate ** 2)

    def settled(self, m: Motion, now_ns: int, sensed: np.ndarray) -> bool:
        """
        Return whether a wrench is carried out: the sensed force has settled on it.

        A path sent then starts from the wrench, not from the impact: within
        WRENCH_SETTLE_BAND of it and at least WRENCH_SETTLE_S after contact (eq. 18's
        transition is over), or WRENCH_SETTLE_TIMEOUT_S after contact whatever the force.
        Any other motion: True.
        """
        if m.command != 'wrench' or m.force is None or m.force.direction is None:
            return True
        if m.contact_ns is None:
            m.contact_ns = now_ns
        since = (now_ns - m.contact_ns) * 1e-9
        f_d = float(m.force.wrench[:3] @ m.force.direction)
        force = float(sensed[:3] @ m.force.direction)
        return (since >= WRENCH_SETTLE_S and abs(force - f_d) <= WRENCH_SETTLE_BAND * f_d) \
            or since >= WRENCH_SETTLE_TIMEOUT_S

    def finish(self, m: Motion, sample: PathSample, result: str, failed: bool = False,
               hold_at: Optional[np.ndarray] = None) -> Step:
        """
        End the motion with a last segment holding its end (failed: in free motion).

        ``hold_at``: a point (R0, m; the tip) the last segment holds instead, in the motion
        directions (along the force the force loop keeps deciding).
        """
        u = None if m.force is None else m.force.direction
        position, _, _ = streamed_reference(sample.position, np.zeros(6), np.zeros(6), u,
                                            m.along)
        if hold_at is not None:
            hold_at = np.asarray(hold_at, dtype=float)
            position = hold_at if u is None else hold_at + ((position - hold_at) @ u) * u
        segment = Segment(position, sample.rotation, np.zeros(6), np.zeros(6), 0.0,
                          None if failed else m.force)
        self.reference = (np.asarray(position, dtype=float),
                          np.asarray(sample.rotation, dtype=float))
        if failed:
            self.force = None
        self.last_result = f'{m.command}: {result}'
        self.motion = None
        return Step(segment, self.status(m, sample, ended=True), self.last_result)

    def stop(self, result: str) -> Optional[Dict[str, str]]:
        """
        End the motion in progress where it is, without a last segment, saying why.

        Returns the status values to publish (None: no motion was in progress); the
        ``last_result`` says how it ended. The last segment sent moves the reference on for
        extrapolate_s at most, then it holds (the safe hold, a refusal: the graph no longer
        takes the commander's segments).
        """
        m = self.motion
        if m is None:
            return None
        self.motion = None
        self.last_result = f'{m.command}: {result}'
        return self.status(m, m.last_sample, ended=True)

    def on_task_status(self, stamp_ns: Optional[int], accepted: bool,
                       message: str) -> Tuple[Optional[Decision], Optional[Dict[str, str]]]:
        """
        Take the dynamics node's decision on the segment stamped ``stamp_ns``.

        The first segment's decides the command: returns (the decision to publish or None,
        the status values of a motion this stopped or None). A refusal of a later segment
        of the motion in progress stops it and forgets the reference.
        """
        decision = None
        if self.pending is not None and stamp_ns == self.pending[2]:
            name, command_stamp, _ = self.pending
            self.pending = None
            if accepted:
                m = self.pending_motion
                if name == 'target_wrench':
                    self.force = m.force
                elif name == 'target_pose':
                    self.force = None
                return (name, command_stamp, True, f'accepted: {m.interpolant.length:.4g} m '
                        f'in {m.interpolant.duration:.4g} s'), None
            decision = (name, command_stamp, False, f'refused by the dynamics node: {message}')
        ended = None
        if not accepted and self.motion is not None and stamp_ns is not None \
                and stamp_ns >= self.motion.first_ns:
            ended = self.stop(f'stopped, the dynamics node refused a segment: {message}')
            self.reference = None
        return decision, ended

    def track(self, m: Motion, position: np.ndarray, u: Optional[np.ndarray],
              p_tip: np.ndarray, sensed: np.ndarray) -> None:
        """Record this update's tracking error (motion directions, m) and force error (N)."""
        error = np.asarray(position) - p_tip
        if u is not None:
            error = error - (error @ u) * u
        m.errors.append(float(np.linalg.norm(error)))
        if m.force is not None and u is not None and not m.approach:
            m.force_errors.append(float(m.force.wrench[:3] @ u - sensed[:3] @ u))

    def status(self, m: Optional[Motion], sample: Optional[PathSample],
               ended: bool = False) -> Dict[str, str]:
        """
        Return the ~/status values: state, the motion's figures and errors so far.

        state: 'idle' (no motion, or ``ended``), 'approaching' or 'moving'; the tracking
        error in the motion directions (m) and the force error along the force (N): the
        latest, the RMS and (tracking) the largest.
        """
        force = 0.0 if self.force is None else float(np.linalg.norm(self.force.wrench[:3]))
        state = 'idle' if m is None or ended else ('approaching' if m.approach else 'moving')
        values = {'state': state, 'last_result': self.last_result,
                  'force_in_force_n': f'{force:.6g}'}
        if m is not None:
            values.update(command=m.command, length_m=f'{m.interpolant.length:.6g}',
                          duration_s=f'{m.interpolant.duration:.6g}',
                          progress=f'{0.0 if sample is None else sample.progress:.6g}',
                          start_time_s=f'{(m.start_ns or 0) * 1e-9:.9f}',
                          interruptions=str(m.interruptions))
            if m.errors:
                e = np.asarray(m.errors)
                values.update(tracking_error_m=f'{e[-1]:.6g}',
                              tracking_rms_m=f'{math.sqrt(np.mean(e ** 2)):.6g}',
                              tracking_max_m=f'{e.max():.6g}')
            if m.force_errors:
                f = np.asarray(m.force_errors)
                values.update(force_error_n=f'{f[-1]:.6g}',
                              force_rms_n=f'{math.sqrt(np.mean(f ** 2)):.6g}')
        return values


__all__ = ['CommanderMotion', 'Decision', 'ForceTask', 'MAX_TRACKING_ERROR_M', 'Motion',
           'MotionPlanner', 'MotionSettings', 'RATE_SNAP', 'REACH_CHECK_STEP_M', 'Segment',
           'start_pose', 'Step', 'TIMED_START_M', 'WRENCH_SETTLE_BAND', 'WRENCH_SETTLE_S',
           'WRENCH_SETTLE_TIMEOUT_S']
