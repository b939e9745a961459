"""
sliding: hold a normal force on the table while moving along it, with surface friction.

Paper (section 6): sliding is among the generic operations demonstrated with COSMOS (no
number given). Issue: hold 10 N normal force while moving 0.2 m along the surface at
5 cm/s with friction on (table friction coefficient from config/cosmos.yaml, 0.3).

Procedure: tip 1 cm above the table at x = 0.45 m, touch with 10 N (eq. 18 then eq. 17),
then ONE contact specification: force 10 N along -z0, motion in the plane with pose_d the
current tip and twist_d = 5 cm/s along +x0; the servos move the reference on with twist_d
(x_d(t) = pose_d + twist_d t). After distance / speed a second specification holds the end
point. Two set-ups (experiments.design): the paper's 200 Hz servo with the standard design
(15 ms force loop, config motion gains) and a 1000 Hz servo with a 6 ms force loop.

Metrics over the constant-velocity part (from 0.5 s after the start, when the start
transient of the velocity step has died out, to the stop): RMS and worst error of the TRUE
normal force, RMS and worst in-plane tracking error |p_xy - p_d,xy(t)|, and the mean
tangential (friction) force over the normal force.

Why the normal force sags while sliding: the friction force (0.3 x 10 N along the table)
acts at the finger tip, 0.2 m from the wrist, and through the off-diagonal terms of
Lambda0^-1 it accelerates the decoupled end effector along the normal too (on this PUMA
pose by about twice as much per newton as the normal force itself). The proportional force
loop of eq. 22 answers with a steady error -(u^T Lambda0^-1 f_t) / ((u^T Lambda0^-1 u)
(1 + k_f)) (design.coupled_force_error): about 1.4 N with the 200 Hz design's k_f ~ 5, so
the 0.3 N target needs k_f ~ 25 or more, i.e. a faster force loop than a 200 Hz servo can
run stably. The prediction, evaluated sample by sample from the recorded configuration and
friction force, is reported next to the measurement. The in-plane lag is the friction
over the position loop's stiffness k_p m_x with the light effective mass along x0 (0.13 kg).
"""

from __future__ import annotations

from dataclasses import dataclass

from cosmos_bringup.experiments import tasks
from cosmos_bringup.experiments.design import (coupled_force_error, design_force_gains,
                                               FAST_SETUP, PAPER_SETUP, Setup)
from cosmos_bringup.experiments.metrics import norm_rows, rms, window
from cosmos_bringup.experiments.report import pyplot, save
import numpy as np

NAME = 'sliding'
TITLE = 'Sliding on the table with 10 N normal force and friction'
FORCE_N = 10.0
TRANSIENT_S = 0.5


@dataclass(frozen=True)
class Config:
    distance_m: float = 0.2
    speed_mps: float = 0.05
    start_x_m: float = 0.45
    hold_s: float = 0.5
    runs: tuple = (PAPER_SETUP, FAST_SETUP)


QUICK = Config(distance_m=0.06, hold_s=0.2, runs=(PAPER_SETUP,))


def slide(ctx, cfg: Config, run_cfg: Setup, q_start) -> dict:
    """One graph: touch, slide, stop; return the metrics' inputs."""
    k_s = float(tasks.sim_param('finger_stiffness'))
    k_e = float(tasks.sim_param('table.stiffness'))
    direction = np.array([1.0, 0.0, 0.0])
    overrides = tasks.merge(run_cfg.overrides(), {'puma_sim': {'initial_q': q_start.tolist()}})
    with ctx.session(run_cfg.label, overrides) as session:
        c = session.coefficients()
        design = design_force_gains(c.Lambda0, c.Lambda0_inv, tasks.DOWN, k_s, k_e,
                                    rise_time_s=run_cfg.rise_time_s)
        gains = run_cfg.gains(design)
        ctx.result.parameters[f'{run_cfg.label}_design'] = design.as_dict()
        ctx.result.parameters[f'{run_cfg.label}_gains'] = gains
        ctx.progress(f'{run_cfg.label}: touch the table with {FORCE_N:g} N '
                     f'(k_f {design.k_f:.3g})')
        tasks.touch(session, tasks.DOWN, FORCE_N, gains)
        p0, R0 = session.tip_pose()
        ctx.progress(f'{run_cfg.label}: slide {cfg.distance_m:g} m at {cfg.speed_mps:g} m/s')
        twist = np.r_[cfg.speed_mps * direction, 0.0, 0.0, 0.0]
        slide_rev = tasks.hold_force(session, tasks.DOWN, FORCE_N, gains, position=p0,
                                     rotation=R0, twist=twist)
        session.run_for(cfg.distance_m / cfg.speed_mps - 0.01)
        end = p0 + cfg.distance_m * direction
        stop_rev = tasks.hold_force(session, tasks.DOWN, FORCE_N, gains, position=end,
                                    rotation=R0)
        session.run_for(cfg.hold_s)
        times = session.revision_times()
        tc, w = session.wrench_series('/puma_sim/contact')
        tp, positions, _ = session.tip_series()
        tq, q, _ = session.joint_series()
    t_start, t_stop = times[slide_rev], times[stop_rev]
    # The coupling of friction into the force loop, predicted sample by sample from the
    # controller model at the recorded configuration and the recorded friction force.
    kin = tasks.controller_model()
    steady = window(tc, t_start + TRANSIENT_S, t_stop)
    q_at = {round(t, 6): qi for t, qi in zip(tq, q)}
    predicted = np.full(tc.shape, np.nan)
    for i in np.flatnonzero(steady):
        qi = q_at.get(round(tc[i], 6))
        if qi is not None:
            f_t = w[i, :3] - (w[i, :3] @ tasks.DOWN) * tasks.DOWN
            predicted[i] = coupled_force_error(kin.compute(qi).Lambda0_inv, tasks.DOWN, f_t,
                                               design.k_f)
    travelled = np.clip(tp, t_start, t_stop) - t_start
    desired = p0 + np.outer(travelled, twist[:3])
    desired[tp >= t_stop] = end
    return {'tc': tc, 'normal': tasks.applied_force(w, tasks.DOWN),
            'tangential': norm_rows(w[:, :2]), 'tp': tp,
            'in_plane_error': norm_rows((positions - desired)[:, :2]),
            't_start': t_start, 't_stop': t_stop, 'travelled_m': positions[-1, 0] - p0[0],
            'predicted_error': predicted, 'k_f': design.k_f}


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    _, p_home, _ = tasks.home()
    q_start, _, _ = tasks.start_above_table(0.01, xy=(cfg.start_x_m, p_home[1]))
    friction = float(tasks.sim_param('table.friction'))
    ctx.result.parameters.update({'distance_m': cfg.distance_m, 'speed_mps': cfg.speed_mps,
                                  'force_n': FORCE_N, 'table_friction': friction})
    r = ctx.result
    for run_cfg in cfg.runs:
        s = slide(ctx, cfg, run_cfg, q_start)
        steady_c = window(s['tc'], s['t_start'] + TRANSIENT_S, s['t_stop'])
        steady_p = window(s['tp'], s['t_start'] + TRANSIENT_S, s['t_stop'])
        force_error = s['normal'][steady_c] - FORCE_N
        prefix = f'{run_cfg.label}_'
        r.add(prefix + 'normal_force_rms_error_n', rms(force_error), target=('<=', 0.3),
              note=f'true contact force from {TRANSIENT_S} s after the start to the stop; '
              f'design rise time {run_cfg.rise_time_s * 1e3:g} ms, '
              f'{run_cfg.servo_hz:g} Hz servo')
        r.add(prefix + 'normal_force_max_error_n', float(np.abs(force_error).max()))
        r.add(prefix + 'normal_force_mean_error_n', float(force_error.mean()),
              note='mean of N - N_d')
        r.add(prefix + 'predicted_mean_error_n',
              float(np.nanmean(s['predicted_error'][steady_c])),
              note='friction coupled into the force loop through Lambda0^-1 '
              f'(design.coupled_force_error, k_f {s["k_f"]:.3g}): the cause of the error')
        r.add(prefix + 'in_plane_tracking_rms_error_m', rms(s['in_plane_error'][steady_p]),
              note=f'|p_xy - p_d,xy(t)|, k_p {run_cfg.kp_motion:g} 1/s^2')
        r.add(prefix + 'in_plane_tracking_max_error_m',
              float(s['in_plane_error'][steady_p].max()))
        r.add(prefix + 'friction_ratio',
              float(np.mean(s['tangential'][steady_c] / s['normal'][steady_c])),
              note=f'mean tangential / normal force; table friction coefficient {friction:g}')
        r.add(prefix + 'distance_travelled_m', float(s['travelled_m']), table=False)
        r.series[run_cfg.label] = s
    plot(ctx, r.series, cfg)


def plot(ctx, series, cfg: Config) -> None:
    plt = pyplot()
    labels = [run_cfg.label for run_cfg in cfg.runs]
    fig, axes = plt.subplots(2, len(labels), figsize=(7 * len(labels), 6.5), squeeze=False,
                             sharex='col')
    for col, label in enumerate(labels):
        s = series[label]
        t0 = s['t_start']
        ax = axes[0, col]
        ax.plot(s['tc'] - t0, s['normal'], lw=1, label='true normal force')
        ax.plot(s['tc'] - t0, s['tangential'], lw=1, label='true tangential (friction) force')
        ax.axhline(FORCE_N, color='k', lw=0.8, ls='--', label=f'command {FORCE_N:g} N')
        ax.axvspan(TRANSIENT_S, s['t_stop'] - t0, color='0.9', label='evaluated')
        ax.set_ylabel('N')
        ax.set_title(f'{label}: sliding {cfg.distance_m:g} m at {cfg.speed_mps:g} m/s')
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        ax = axes[1, col]
        ax.plot(s['tp'] - t0, s['in_plane_error'] * 1e3, lw=1)
        ax.axvspan(TRANSIENT_S, s['t_stop'] - t0, color='0.9')
        ax.set_ylabel('in-plane tracking error, mm')
        ax.set_xlabel('time since the slide started, s')
        ax.set_xlim(-0.3, s['t_stop'] - t0 + cfg.hold_s)
        ax.grid(True, alpha=0.3)
    save(fig, ctx.plot_path('force'))
