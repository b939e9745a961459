"""
task_frame: force control in task frames that are not base axes, constant and time-varying.

Paper (section 2, 6): Omega and Omega_tilde (eq. 3, 4) are formed in R0 from a task frame
R_f whose z_f is the force direction; they "can be constant, configuration-varying, or
time-varying matrices", e.g. "moving the end-effector while maintaining a normal force to a
non-planar surface"; experiments "in arbitrary task frames were conducted".

incline: the 20 degree inclined plane of config/cosmos.yaml. The finger starts 2 cm above
its top centre pointing along -normal; approach along -normal (eq. 18, then eq. 17) with
10 N, then ONE specification: 10 N along -normal, motion in the plane at 5 cm/s along the
in-plane diagonal of x0 and the up-slope direction (pose_d moves with twist_d for
incline_distance_m / 5 cm/s, twist_duration_s, then holds). Omega_tilde
in R0 is then a full 3 x 3 block (n n^T), not a diagonal selection.

cylinder: the cylinder of config/cosmos.yaml (radius 5 cm, axis along x0). The finger starts
2 cm off its surface at 40 degrees from the top line, pointing along -normal; approach, 10 N,
then the tip moves along the circumference to the top line at 5 cm/s (1 rad/s) while the
specification is re-sent every update_period_s of simulated time: R_f from the surface
normal at the tip's CURRENT position (a configuration-varying Omega, Omega_tilde), pose_d
and orientation from the desired angle, twist_d its tangent velocity and the rotation rate
about the axis (so the reference moves on between updates). The Observer sends these as a
user would, from its own process, so an update reaches the servos a few ticks late; the
angle between the force direction in force and the true normal is reported.

Metrics from the TRUE contact force and the recorded joint states: normal-force RMS error,
tracking error in the surface, friction ratio, and (cylinder) the force-direction error.
Set-up: the 1000 Hz one of experiments.design (config/cosmos_1khz.yaml), because friction
along the surface couples into the force loop and the paper-rate design leaves the tip soft
along it (see sliding.py). The gains are the dynamics node's, designed along the force
direction at every update.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Dict, List

from cosmos_commander.metrics import rms, window
from cosmos_commander.specs import force_spec
from cosmos_experiments import tasks
from cosmos_experiments.design import cylinder_point, FAST_SETUP, inverse_kinematics, rot_x, Setup
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.runner import SafeHold
from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np
import pinocchio as pin

NAME = 'task_frame'
TITLE = 'Force control in task frames: inclined plane, cylinder (time-varying)'
FORCE_N = 10.0
SPEED_MPS = 0.05
TRANSIENT_S = 0.3


@dataclass(frozen=True)
class Config:
    incline_distance_m: float = 0.06
    cylinder_start_deg: float = -40.0
    cylinder_end_deg: float = 0.0
    update_period_s: float = 0.01
    hold_s: float = 0.3
    setup: Setup = FAST_SETUP


QUICK = Config(incline_distance_m=0.03, cylinder_start_deg=-25.0, hold_s=0.2)


def incline_geometry():
    """(top-face centre, unit normal, R0 <- incline) of the inclined plane (R0)."""
    roll, pitch, yaw = (float(v) for v in tasks.sim_param('incline.rpy'))
    R_incline = pin.rpy.rpyToMatrix(roll, pitch, yaw)
    normal = R_incline[:, 2]
    top = (np.asarray(tasks.sim_param('incline.center'), dtype=float)
           + normal * float(tasks.sim_param('incline.size')[2]) / 2.0)
    return top, normal, R_incline


def cylinder_geometry():
    center = np.asarray(tasks.sim_param('cylinder.center'), dtype=float)
    axis = np.asarray(tasks.sim_param('cylinder.axis'), dtype=float)
    return center, axis / np.linalg.norm(axis), float(tasks.sim_param('cylinder.radius'))


def cylinder_angle(center, axis, p) -> float:
    """Angle (rad) of point p about the axis from the top line (cylinder_point's sense)."""
    up = np.array([0.0, 0.0, 1.0]) - axis[2] * axis
    up /= np.linalg.norm(up)
    side = np.cross(axis, up)
    r = np.asarray(p, dtype=float) - center
    return math.atan2(float(r @ side), float(r @ up))


def touch_along(ctx, session, label: str, normal) -> None:
    """Touch the surface along -normal (R0) with 10 N; record the gains in force."""
    ctx.progress(f'{label}: approach along -normal, 10 N')
    tasks.touch(session, -normal, FORCE_N)
    ctx.result.parameters[f'{label}_gains'] = session.gains(-normal)


def run_incline(ctx, cfg: Config) -> Dict[str, object]:
    kin = tasks.controller_model()
    q_home, _, R_home = tasks.home()
    top, normal, R_incline = incline_geometry()
    R_start = R_incline @ R_home          # finger along -normal
    q_start = inverse_kinematics(kin, q_home, top + 0.02 * normal, R_start)
    up_slope = R_incline[:, 1]
    along = np.array([1.0, 0.0, 0.0]) + up_slope
    along /= np.linalg.norm(along)
    overrides = {'puma_sim': {'initial_q': q_start.tolist()}}
    with ctx.session('incline', overrides, params_files=cfg.setup.paths()) as session:
        touch_along(ctx, session, 'incline', normal)
        p0, R0 = session.tip_pose()
        ctx.progress(f'incline: move {cfg.incline_distance_m:g} m in the plane')
        twist = np.r_[SPEED_MPS * along, 0.0, 0.0, 0.0]
        duration = cfg.incline_distance_m / SPEED_MPS
        move = tasks.hold_force(session, -normal, FORCE_N, position=p0, rotation=R0,
                                twist=twist, duration=duration)
        session.run_for(duration + cfg.hold_s)
        times = session.revision_times()
        omega_tilde = np.asarray(session.messages('/dynamics/coefficients')[-1].omega_tilde)
        tc, w = session.wrench_series('/puma_sim/contact')
        tp, positions, _ = session.tip_series()
    t0 = times[move]
    t1 = t0 + duration
    normal_force = tasks.applied_force(w, -normal)
    tangential = np.linalg.norm(w[:, :3] - np.outer(normal_force, -normal), axis=1)
    desired = p0 + np.outer(np.clip(tp, t0, t1) - t0, twist[:3])
    error = positions - desired
    in_plane = np.linalg.norm(error - np.outer(error @ normal, normal), axis=1)
    sc, sp = window(tc, t0 + TRANSIENT_S, t1), window(tp, t0 + TRANSIENT_S, t1)
    return {'tc': tc - t0, 'normal_force': normal_force, 'tangential': tangential,
            'tp': tp - t0, 'in_plane_error': in_plane, 't_stop': t1 - t0,
            'force_rms_error_n': rms(normal_force[sc] - FORCE_N),
            'in_plane_rms_error_m': rms(in_plane[sp]),
            'friction_ratio': float(np.mean(tangential[sc] / normal_force[sc])),
            'omega_tilde_yz': float(omega_tilde.reshape(6, 6)[1, 2]), 'normal': normal}


def run_cylinder(ctx, cfg: Config) -> Dict[str, object]:
    kin = tasks.controller_model()
    q_home, _, R_home = tasks.home()
    center, axis, radius = cylinder_geometry()
    theta0 = math.radians(cfg.cylinder_start_deg)
    theta1 = math.radians(cfg.cylinder_end_deg)
    rate = math.copysign(SPEED_MPS / radius, theta1 - theta0)     # rad/s about the axis
    point0, normal0 = cylinder_point(center, axis, radius, theta0)
    q_start = inverse_kinematics(kin, q_home, point0 + 0.02 * normal0,
                                 rot_x(theta0) @ R_home)
    updates: List[tuple] = []        # (sim time sent, theta of the force frame, theta_d)
    overrides = {'puma_sim': {'initial_q': q_start.tolist()}}
    # The specification is streamed from here: pace lockstep by this process.
    with ctx.session('cylinder', overrides, pace=True,
                     params_files=cfg.setup.paths()) as session:
        touch_along(ctx, session, 'cylinder', normal0)
        ctx.progress(f'cylinder: along the surface from {cfg.cylinder_start_deg:g} to '
                     f'{cfg.cylinder_end_deg:g} deg, specification every '
                     f'{cfg.update_period_s * 1e3:g} ms')
        t_start = session.sim_time
        duration = (theta1 - theta0) / rate
        state = {'next': t_start}

        def spec_at(t: float):
            p, _ = session.tip_pose()
            theta_now = cylinder_angle(center, axis, p)
            theta_d = theta0 + rate * min(max(0.0, t - t_start), duration)
            moving = t - t_start < duration
            point_d, normal_d = cylinder_point(center, axis, radius, theta_d)
            _, normal_now = cylinder_point(center, axis, radius, theta_now)
            tangent = np.cross(axis, normal_d) * math.copysign(1.0, rate)
            twist = (np.r_[SPEED_MPS * tangent, rate * axis] if moving else np.zeros(6))
            spec = force_spec(FORCE_N, -normal_now, point_d, rot_x(theta_d) @ R_home,
                              mode='contact', twist=twist)
            updates.append((t, theta_now, theta_d))
            return spec

        def update(t: float) -> None:
            if t >= state['next']:
                state['next'] = t + cfg.update_period_s
                session.publish(spec_at(t))

        first = session.send(spec_at(session.sim_time))
        session.run_for(duration + cfg.hold_s, action=update)
        times = session.revision_times()
        tc, w = session.wrench_series('/puma_sim/contact')
        tp, positions, _ = session.tip_series()
        coeff = session.messages('/dynamics/coefficients')
    t0 = times[first]
    theta = np.array([cylinder_angle(center, axis, p) for p in positions])
    # the true normal at the contact (the tip), and the force direction in force per tick
    normals_c = np.array([cylinder_point(center, axis, radius, th)[1] for th in
                          np.interp(tc, tp, theta)])
    normal_force = np.einsum('ij,ij->i', w[:, :3], -normals_c)
    tangential = np.linalg.norm(w[:, :3] + np.einsum('i,ij->ij', normal_force, normals_c),
                                axis=1)
    theta_d = theta0 + rate * np.clip(tp - t0, 0.0, duration)
    arc_error = radius * np.abs(theta - theta_d)
    ct = np.array([stamp_to_ns(m.header.stamp) * 1e-9 for m in coeff])
    zf = np.array([np.asarray(m.omega_tilde).reshape(6, 6)[:3, :3] for m in coeff])
    # the force direction in force: the eigenvector of the Omega_tilde block (= n n^T)
    directions = np.array([np.linalg.eigh(b)[1][:, -1] for b in zf])
    true_n = np.array([cylinder_point(center, axis, radius, th)[1] for th in
                       np.interp(ct, tp, theta)])
    angle = np.degrees(np.arccos(np.clip(np.abs(np.einsum('ij,ij->i', directions, true_n)),
                                         0.0, 1.0)))
    moving_c = window(tc, t0 + TRANSIENT_S, t0 + duration)
    moving_p = window(tp, t0 + TRANSIENT_S, t0 + duration)
    moving_k = window(ct, t0 + TRANSIENT_S, t0 + duration)
    sent = np.array([u[0] for u in updates])
    return {'tc': tc - t0, 'normal_force': normal_force, 'tangential': tangential,
            'tp': tp - t0, 'arc_error': arc_error, 'theta': theta, 't_stop': duration,
            'force_rms_error_n': rms(normal_force[moving_c] - FORCE_N),
            'arc_rms_error_m': rms(arc_error[moving_p]),
            'friction_ratio': float(np.mean(tangential[moving_c] / normal_force[moving_c])),
            'direction_max_error_deg': float(angle[moving_k].max()),
            'updates': len(updates),
            'update_interval_s': float(np.mean(np.diff(sent))) if sent.size > 1 else None,
            'swept_deg': float(np.degrees(theta[-1] - theta[0]))}


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    ctx.result.parameters.update({'force_n': FORCE_N, 'speed_mps': SPEED_MPS,
                                  'update_period_s': cfg.update_period_s,
                                  'setup': cfg.setup.__dict__})
    incline = run_incline(ctx, cfg)
    r = ctx.result
    try:
        cylinder = run_cylinder(ctx, cfg)
    except SafeHold as err:       # the incline's results stand; the hold is the result
        cylinder = None
        r.add('cylinder_hold', str(err), target=('==', 'none'),
              note='the drive held the arm during the cylinder run (docs/safety.md)')
    r.add('incline_normal_force_rms_error_n', incline['force_rms_error_n'],
          note='along the plane normal (0, -0.342, 0.940): not a base axis; '
          f'Omega_tilde[y, z] = {incline["omega_tilde_yz"]:.3f} in R0')
    r.add('incline_in_plane_tracking_rms_error_m', incline['in_plane_rms_error_m'])
    r.add('incline_friction_ratio', incline['friction_ratio'])
    r.series['incline'] = incline
    if cylinder is None:
        plot(ctx, incline, None)
        return
    r.add('cylinder_normal_force_rms_error_n', cylinder['force_rms_error_n'],
          note='force along the true surface normal at the tip while moving')
    r.add('cylinder_arc_tracking_rms_error_m', cylinder['arc_rms_error_m'])
    r.add('cylinder_force_direction_max_error_deg', cylinder['direction_max_error_deg'],
          note='angle between the force direction in force and the true normal: the '
          'time-varying specification lags the motion by its update latency')
    r.add('cylinder_specification_updates', cylinder['updates'],
          note=f'mean interval {cylinder["update_interval_s"] or float("nan"):.4f} s of '
          'simulated time (asked: every update_period_s)')
    r.add('cylinder_friction_ratio', cylinder['friction_ratio'], table=False)
    r.add('cylinder_swept_deg', cylinder['swept_deg'], table=False)
    r.series['cylinder'] = cylinder
    plot(ctx, incline, cylinder)


def plot(ctx, incline, cylinder) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(13, 6.5), sharex='col')
    for col, (label, s, err_key) in enumerate((('inclined plane', incline, 'in_plane_error'),
                                               ('cylinder', cylinder, 'arc_error'))):
        if s is None:             # the run ended in a safe hold: nothing to plot
            axes[0, col].set_title(f'{label}: safe hold (see the table)')
            continue
        ax = axes[0, col]
        ax.plot(s['tc'], s['normal_force'], lw=1, label='true normal force')
        ax.plot(s['tc'], s['tangential'], lw=1, label='true tangential force')
        ax.axhline(FORCE_N, color='k', lw=0.8, ls='--', label='command')
        ax.axvspan(TRANSIENT_S, s['t_stop'], color='0.9', label='evaluated')
        ax.set_title(f'{label}: force along the surface normal while moving')
        ax.set_ylabel('N')
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        ax = axes[1, col]
        ax.plot(s['tp'], s[err_key] * 1e3, lw=1)
        ax.axvspan(TRANSIENT_S, s['t_stop'], color='0.9')
        ax.set_ylabel('tracking error in the surface, mm')
        ax.set_xlabel('time since the motion started, s')
        ax.set_xlim(-0.2, s['t_stop'] + 0.3)
        ax.grid(True, alpha=0.3)
    save(fig, ctx.plot_path('force'))
