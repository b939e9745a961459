"""
dynamics_rate: the two-level architecture of section 3, coefficients at lower rates.

Paper (section 3, 5): "end-effector dynamic decoupling and control can be achieved in a
two-level control system architecture. The real-time computation of these coefficients can
then be paced by the rate of configuration changes, which is much lower than that of the
mechanism dynamics." COSMOS: servos 200 Hz, dynamics 100 Hz.

Procedure: servo 1000 Hz (servo_rate_hz / dynamics_rate_hz must be whole), the dynamics
node at 25, 50, 100, 250 and 1000 Hz (a fresh graph each). The servos use the latest
coefficients (J0, Lambda0, B_tilde, C_tilde, g) for every tick until the next ones; only
the tip pose and velocity are computed from the current joint state. In each graph:

- free motion: from rest, a straight line of line_length_m at line_speed_mps along +y0
  (one specification; pose_d moves with twist_d), then hold;
- step response: touch the table (10 N, eq. 18 then 17) and step the force 10 -> 15 -> 5 N.

Metrics: RMS and worst tip tracking error |p - p_d(t)| over the line (the same start
transient in every run, so the growth over the 1000 Hz run is the staleness), the largest
distance of the path from the 1000 Hz run's path at the same time (the staleness alone),
how much Lambda0 changes between two updates during the line, and the rise time, overshoot
and steady-state error of the steps. Set-up: the 1000 Hz one of experiments.design
(config/cosmos_1khz.yaml), the dynamics rate overridden; the gains are the dynamics node's.

What to expect: along a constant-velocity line the decoupled command F_m* is nearly zero, so
a Lambda0 that is a few per cent off multiplies almost nothing; what acts is the staleness
of g(q) and of J0 (the twist estimate), both small at 0.5 m/s over 40 ms. At rest (the
force steps) the coefficients do not change at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple

from cosmos_commander.metrics import norm_rows, rms, window
from cosmos_experiments import tasks
from cosmos_experiments.design import FAST_SETUP, PAPER_SETUP, Setup
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.step_response import analyse_steps, square_wave, summarise
from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np

NAME = 'dynamics_rate'
TITLE = 'Two-level architecture: dynamics node at 25 Hz ... servo rate'


@dataclass(frozen=True)
class Config:
    dynamics_hz: Tuple[float, ...] = (25.0, 50.0, 100.0, 250.0, 1000.0)
    line_length_m: float = 0.15
    line_speed_mps: float = 0.5
    hold_s: float = 0.2
    half_period_s: float = 0.2
    setup: Setup = FAST_SETUP


QUICK = Config(dynamics_hz=(25.0, 200.0), line_length_m=0.1, hold_s=0.1, half_period_s=0.15,
               setup=PAPER_SETUP)


def coefficient_changes(messages, t0: float, t1: float) -> Dict[str, float]:
    """
    How much the coefficients change from one update to the next while moving (t0..t1).

    The largest relative change of Lambda0 (Frobenius norm) and of g (N m) between
    consecutive /dynamics/coefficients: what a servo's copy is off by just before an update.
    """
    seen = {}
    for m in messages:
        t = stamp_to_ns(m.header.stamp) * 1e-9
        if t0 <= t <= t1 and t not in seen:
            seen[t] = (np.asarray(m.lambda0).reshape(6, 6), np.asarray(m.g))
    ordered = [seen[t] for t in sorted(seen)]
    lam = [float(np.linalg.norm(b[0] - a[0]) / np.linalg.norm(a[0]))
           for a, b in zip(ordered, ordered[1:])]
    grav = [float(np.abs(b[1] - a[1]).max()) for a, b in zip(ordered, ordered[1:])]
    return {'lambda0_change_per_update': max(lam) if lam else None,
            'g_change_per_update_nm': max(grav) if grav else None}


def run_one(ctx, cfg: Config, dynamics_hz: float, q_start, p_start, R_start) -> Dict:
    overrides = {'/**': {'dynamics_rate_hz': float(dynamics_hz)},
                 'puma_sim': {'initial_q': q_start.tolist()}}
    label = f'dynamics_{dynamics_hz:g}hz'
    direction = np.array([0.0, 1.0, 0.0])
    with ctx.session(label, overrides, params_files=cfg.setup.paths()) as session:
        ctx.progress(f'{label}: free-motion line {cfg.line_length_m:g} m at '
                     f'{cfg.line_speed_mps:g} m/s')
        twist = np.r_[cfg.line_speed_mps * direction, 0.0, 0.0, 0.0]
        p0, R0 = p_start, R_start
        line = tasks.move_to(session, p0, R0, settle_s=0.0, twist=twist)
        session.run_for(cfg.line_length_m / cfg.line_speed_mps)
        end = p0 + cfg.line_length_m * direction
        hold = tasks.move_to(session, end, R0, settle_s=cfg.hold_s)
        ctx.progress(f'{label}: back, touch the table, force steps')
        start_touch = np.array([end[0], end[1], tasks.table_top() + 0.01])
        tasks.move_to(session, start_touch, R0, settle_s=0.3)
        tasks.touch(session, tasks.DOWN, 10.0, settle_s=0.2)
        commanded = square_wave(session, tasks.DOWN, 5.0, 15.0, cfg.half_period_s, 2)
        steps, series = analyse_steps(session, tasks.DOWN, commanded, session.sim_time)
        times = session.revision_times()
        tp, positions, _ = session.tip_series()
        coefficients = session.messages('/dynamics/coefficients')
    t0, t1 = times[line], times[hold]
    staleness = coefficient_changes(coefficients, t0, t1)
    desired = p0 + np.outer(np.clip(tp, t0, t1) - t0, twist[:3])
    moving = window(tp, t0, t1)
    error = norm_rows(positions - desired)
    values = summarise(steps)
    return {'dynamics_hz': dynamics_hz, 'tracking_rms_error_m': rms(error[moving]), **staleness,
            'tracking_max_error_m': float(error[moving].max()), **values,
            'error_t': tp[moving] - t0, 'error': error[moving], 'series': series,
            'line_p': positions[moving]}


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    # 5 cm above the table, the line runs along +y0 across it
    _, p_home, _ = tasks.home()
    q_start, p_start, R_start = tasks.start_above_table(
        0.05, xy=(p_home[0], p_home[1] - cfg.line_length_m / 2.0))
    ctx.result.parameters.update({'servo_rate_hz': cfg.setup.servo_hz,
                                  'dynamics_rates_hz': list(cfg.dynamics_hz),
                                  'line_length_m': cfg.line_length_m,
                                  'line_speed_mps': cfg.line_speed_mps,
                                  'setup': cfg.setup.__dict__})
    runs = [run_one(ctx, cfg, hz, q_start, p_start, R_start) for hz in cfg.dynamics_hz]
    reference = runs[-1]     # coefficients at the servo rate
    for run_ in runs:
        # the same motion from the same start: how far the path departs from the reference
        ref_p = np.column_stack([np.interp(run_['error_t'], reference['error_t'],
                                           reference['line_p'][:, i]) for i in range(3)])
        inside = run_['error_t'] <= reference['error_t'][-1]
        run_['deviation_max_m'] = float(norm_rows(run_['line_p'] - ref_p)[inside].max())
    r = ctx.result
    for run_ in runs:
        hz = run_['dynamics_hz']
        ticks = int(round(cfg.setup.servo_hz / hz))
        prefix = f'dynamics_{hz:g}hz_'
        r.add(prefix + 'tracking_rms_error_m', run_['tracking_rms_error_m'],
              note=f'coefficients {ticks} servo tick(s) old at most; x'
              f'{run_["tracking_rms_error_m"] / reference["tracking_rms_error_m"]:.3g} of '
              f'the {reference["dynamics_hz"]:g} Hz run')
        r.add(prefix + 'tracking_max_error_m', run_['tracking_max_error_m'], table=False)
        r.add(prefix + 'deviation_from_servo_rate_run_max_m', run_['deviation_max_m'],
              note='largest distance from the path of the run with coefficients every tick, '
              'at the same time since the start of the line')
        r.add(prefix + 'lambda0_change_per_update', run_['lambda0_change_per_update'],
              note='largest relative change of Lambda0 between two updates during the line')
        r.add(prefix + 'g_change_per_update_nm', run_['g_change_per_update_nm'],
              table=False)
        r.add(prefix + 'rise_time_s', run_['rise_time_s'])
        r.add(prefix + 'overshoot_pct', run_['overshoot_pct'], table=False)
        r.add(prefix + 'steady_state_error_n', run_['steady_state_error_max_n'])
        r.add(prefix + 'tracking_error_growth', run_['tracking_rms_error_m']
              / reference['tracking_rms_error_m'], table=False)
    r.series.update({f'{run_["dynamics_hz"]:g}': run_ for run_ in runs})
    plot(ctx, runs)


def plot(ctx, runs) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    for run_ in runs:
        label = f'dynamics {run_["dynamics_hz"]:g} Hz'
        axes[0].plot(run_['error_t'], run_['error'] * 1e3, lw=1, label=label)
        s = run_['series']
        t0 = s['command_t'][0]
        axes[1].plot((s['t'] - t0) * 1e3, s['force'], lw=1, label=label)
    first = runs[0]['series']
    axes[1].step((first['command_t'] - first['command_t'][0]) * 1e3, first['command_f'],
                 where='post', color='k', lw=0.8, label='command')
    axes[1].set_xlim(-50, (first['command_t'][-1] - first['command_t'][0]) * 1e3)
    axes[0].set_title('free-motion line: tracking error |p - p_d(t)|')
    axes[0].set_xlabel('time since the line started, s')
    axes[0].set_ylabel('mm')
    axes[1].set_title('force steps (true contact force)')
    axes[1].set_xlabel('ms')
    axes[1].set_ylabel('N')
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, ctx.plot_path('error'))
