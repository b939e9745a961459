"""
sliding: hold a normal force on the table while moving along it, with surface friction.

Paper (section 6): sliding is among the generic operations demonstrated with COSMOS (no
number given). Issue: hold 10 N normal force while moving 0.2 m along the surface at
5 cm/s with friction on (table friction coefficient from config/cosmos.yaml, 0.3).

Procedure: tip 1 cm above the table at x = 0.45 m, touch with 10 N (eq. 18 then eq. 17),
then ONE contact specification: force 10 N along -z0, motion in the plane with pose_d the
current tip, twist_d = 5 cm/s along +x0 for distance / speed (twist_duration_s): the servos
move the reference on with twist_d (x_d(t) = pose_d + twist_d t) and then hold the end point,
as `scripts/task_spec force ... --velocity 0.05 0 0 --duration 4` does. Two set-ups
(experiments.design), with the dynamics node's gains (designed from eq. 19-21 at every
update): the paper's 200 Hz servo (config/cosmos.yaml, 15 ms force loop)
and the 1000 Hz one (config/cosmos_1khz.yaml, 5 ms force loop); with `scripts/demo
--realtime` the 1000 Hz one alone, the graph in real time ('1000hz_realtime').

Metrics over the constant-velocity part (from 0.5 s after the start, when the start
transient of the velocity step has died out, to the stop): RMS and worst error of the TRUE
normal force, RMS and worst in-plane tracking error |p_xy - p_d,xy(t)|, and the mean
tangential (friction) force over the normal force.

Why the normal force sags while sliding: the friction force (0.3 x 10 N along the table)
acts at the finger tip, 0.2 m from the wrist, and through the off-diagonal terms of
Lambda0^-1 it accelerates the decoupled end effector along the normal too (on this PUMA
pose by about twice as much per newton as the normal force itself). The proportional force
loop of eq. 22 answers with a steady error -(u^T Lambda0^-1 f_t) / ((u^T Lambda0^-1 u) (1 +
k_f)) (cosmos_control.coupled_force_error). The dynamics node designs k_f at every update
for a constant omega_n (eq. 19-21), so (u^T Lambda0^-1 u)(1 + k_f) = omega_n^2 / k_zf and
the error is -(u^T Lambda0^-1 f_t) k_zf / omega_n^2: about 3 N at 200 Hz, where the sampled
damping bounds omega_n (142 rad/s at zeta 0.7), so the 0.3 N target needs the faster loop a
1000 Hz servo can run. The prediction, evaluated sample by sample from the recorded
configuration, friction force and designed k_f, is reported next to the measurement. The
in-plane lag is the friction over the position loop's stiffness k_p m_x with the light
effective mass along x0 (0.13 kg).

Beyond the paper (cosmos_control.integral): the force and motion integrals make up both in
contact; the predictions above are what eq. 22 and eq. 9 alone would leave, reported next
to what is measured.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from cosmos_commander.coefficients import gains_in_force, lambda0_inverse
from cosmos_commander.metrics import norm_rows, rms, window
from cosmos_control import coupled_force_error
from cosmos_experiments import tasks
from cosmos_experiments.design import FAST_SETUP, PAPER_SETUP, Setup
from cosmos_experiments.report import pyplot, save
from cosmos_nodes.lockstep import stamp_to_ns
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
#: scripts/demo --realtime: the 1000 Hz set-up with the graph in real time (the simulator on
#: its period timer, no lockstep), the same target as in lockstep.
REALTIME = True
REALTIME_RUNS = (replace(FAST_SETUP, label=FAST_SETUP.label + '_realtime'),)


def slide(ctx, cfg: Config, run_cfg: Setup, q_start) -> dict:
    """One graph: touch, slide, stop; return the metrics' inputs."""
    direction = np.array([1.0, 0.0, 0.0])
    overrides = {'puma_sim': {'initial_q': q_start.tolist()}}
    with ctx.session(run_cfg.label, overrides, params_files=run_cfg.paths()) as session:
        ctx.progress(f'{run_cfg.label}: touch the table with {FORCE_N:g} N')
        tasks.touch(session, tasks.DOWN, FORCE_N)
        ctx.result.parameters[f'{run_cfg.label}_gains'] = session.gains(tasks.DOWN)
        p0, R0 = session.tip_pose()
        ctx.progress(f'{run_cfg.label}: slide {cfg.distance_m:g} m at {cfg.speed_mps:g} m/s '
                     f'(designed k_f {session.gains(tasks.DOWN)["k_f"]:.3g})')
        twist = np.r_[cfg.speed_mps * direction, 0.0, 0.0, 0.0]
        duration = cfg.distance_m / cfg.speed_mps
        slide_rev = tasks.hold_force(session, tasks.DOWN, FORCE_N, position=p0, rotation=R0,
                                     twist=twist, duration=duration)
        session.run_for(duration + cfg.hold_s)
        end = p0 + cfg.distance_m * direction
        times = session.revision_times()
        tc, w = session.wrench_series('/puma_sim/contact')
        tp, positions, _ = session.tip_series()
        k_f_t, k_f, Lambda0_inv = designed_k_f(session.messages('/dynamics/coefficients'))
        kp = float(session.messages('/dynamics/coefficients')[-1].kp_position)
        ctx.add_late_ticks(session, f'{run_cfg.label}_')
    t_start = times[slide_rev]
    t_stop = t_start + duration
    # The coupling of friction into the force loop, predicted sample by sample from the
    # recorded friction force with the Lambda0 and the k_f of the dynamics node's last update
    # before it (the model in force: with the rotor inertias when the graph has them).
    steady = window(tc, t_start + TRANSIENT_S, t_stop)
    predicted = np.full(tc.shape, np.nan)
    last = np.clip(np.searchsorted(k_f_t, tc, side='right') - 1, 0, None)
    k_f_at = k_f[last]
    lag = np.full(tc.shape, np.nan)
    for i in np.flatnonzero(steady):
        f_t = w[i, :3] - (w[i, :3] @ tasks.DOWN) * tasks.DOWN
        predicted[i] = coupled_force_error(Lambda0_inv[last[i]], tasks.DOWN, f_t, k_f_at[i])
        # eq. 9 alone: the friction's acceleration of the decoupled end effector over k_p
        lag[i] = np.linalg.norm((Lambda0_inv[last[i]][:3, :3] @ f_t)[:2]) / kp
    travelled = np.clip(tp, t_start, t_stop) - t_start
    desired = p0 + np.outer(travelled, twist[:3])
    desired[tp >= t_stop] = end
    return {'tc': tc, 'normal': tasks.applied_force(w, tasks.DOWN),
            'tangential': norm_rows(w[:, :2]), 'tp': tp,
            'in_plane_error': norm_rows((positions - desired)[:, :2]),
            't_start': t_start, 't_stop': t_stop, 'travelled_m': positions[-1, 0] - p0[0],
            'predicted_error': predicted, 'p_only_lag': lag,
            'k_f': float(np.mean(k_f_at[steady]))}


def designed_k_f(messages):
    """
    Return (t, k_f along -z0, Lambda0^-1) of the /dynamics/coefficients messages, in time order.

    t: s (sim time); Lambda0^-1: (N, 6, 6), the inverse of each update's Lambda0 (R0).
    """
    latest = {stamp_to_ns(m.header.stamp) * 1e-9: m for m in messages}
    times = sorted(latest)
    return (np.array(times),
            np.array([gains_in_force(latest[t], tasks.DOWN)['k_f'] for t in times]),
            np.array([lambda0_inverse(latest[t]) for t in times]))


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    if ctx.realtime:
        cfg = replace(cfg, runs=REALTIME_RUNS)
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
              f'{run_cfg.servo_hz:g} Hz servo, '
              f'{", ".join(("cosmos.yaml",) + run_cfg.params_files)}')
        r.add(prefix + 'normal_force_max_error_n', float(np.abs(force_error).max()))
        r.add(prefix + 'normal_force_mean_error_n', float(force_error.mean()),
              note='mean of N - N_d')
        r.add(prefix + 'predicted_mean_error_n',
              float(np.nanmean(s['predicted_error'][steady_c])),
              note='friction coupled into the force loop through Lambda0^-1 '
              f'(cosmos_control.coupled_force_error, designed k_f {s["k_f"]:.3g} on average): '
              'the '
              'cause of the error')
        r.add(prefix + 'in_plane_tracking_rms_error_m', rms(s['in_plane_error'][steady_p]),
              target=('<=', 1e-3), note='|p_xy - p_d,xy(t)|')
        r.add(prefix + 'in_plane_tracking_max_error_m',
              float(s['in_plane_error'][steady_p].max()))
        r.add(prefix + 'p_only_in_plane_lag_m', float(np.nanmean(s['p_only_lag'][steady_c])),
              note='what eq. 9 alone would leave on the decoupled unit mass: '
              '|(Lambda0^-1 f_t)_xy| / k_p (measured without the motion integral: about half '
              'of it at 200 Hz, docs/beyond_paper.md)')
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
