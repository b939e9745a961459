"""
stiffness_sweep: impact and force steps on tables of stiffness k_e from 1e3 to 1e6 N/m.

Paper (section 7): "the effective stiffness will change for every different surface with
which the manipulator makes contact. Thus, force compensators that are robust in the
presence of large variation of effective stiffness are also required." Section 6 designs
the force loop from m_zf and k_zf = (1/k_s + 1/k_e)^-1 (eq. 19-21).

Procedure, per k_e (a fresh graph each, table.stiffness overridden, the paper's 200 Hz
servo): every task tells the dynamics node the surface's stiffness (TaskSpec
environment_stiffness = k_e), and the node designs the gains for it (eq. 19-21: k_zf from
k_s and k_e, the effective mass along -z0, 15 ms rise time, zeta 0.7). The tip starts 1 cm
above the table and hits it at 0.1 m/s (the paper's bounce-free speed) with impact
transition control and 10 N, then a square wave 5 <-> 15 N.

Two things the plain design needs on soft tables, found by running it:
- an acceleration limit: a step df on k_zf = 1e3 N/m is 1 cm of travel, and a 15 ms loop
  asks omega_n^2 df / k_zf ~ 200 m/s^2 for it, far past the arm's torques; saturated, the
  loop lost contact and slammed back (k_f 135: 4 bounces at impact, steps never settled).
  The dynamics node therefore caps omega_n at sqrt(a_max k_zf / df), with
  force_accel_limit_mps2 = 20 m/s^2 and df the task's force;
- the table's damping scaled with sqrt(k_e) (the same damping ratio as config's table):
  config's 500 N s/m on a 1e4 N/m table is a 50 ms viscous lag, and with k_f ~ 12 that
  force-proportional-to-velocity feedback made the 200 Hz loop oscillate without end.
The tables are then as damped as the configured one, and what still varies is reported.

Reported per k_e: the designed k_f, impact peak force and bounces, rise time, overshoot and
steady-state error of the steps, and stability: a run is stable when the force stays
bounded (below 5 times the largest command) and settles (steady-state error under 1 N,
the size of the smallest command's 10 %) in every step.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple

from cosmos_commander.metrics import bounces, window
from cosmos_experiments import tasks
from cosmos_experiments.impact import CONTACT_THRESHOLD_N
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.step_response import analyse_steps, square_wave, summarise
import numpy as np

NAME = 'stiffness_sweep'
TITLE = 'Environment stiffness sweep 1e3 - 1e6 N/m (impact and force steps)'
IMPACT_SPEED_MPS = 0.1
IMPACT_FORCE_N = 10.0


@dataclass(frozen=True)
class Config:
    stiffnesses: Tuple[float, ...] = (1e3, 1e4, 1e5, 1e6)
    low_n: float = 5.0
    high_n: float = 15.0
    half_period_s: float = 0.3
    steps: int = 2


QUICK = Config(stiffnesses=(1e3, 1e6), half_period_s=0.25)


def label_of(k_e: float) -> str:
    return f'ke_{k_e:.0e}'.replace('+0', '').replace('+', '')


def contact_damping(k_e: float) -> float:
    """
    Return the table damping for stiffness k_e: config's scaled by sqrt(k_e / config's k_e).

    Keeps the contact's damping ratio (c / 2 sqrt(k_e m) for any mass) at config's; a fixed
    500 N s/m would make the soft tables mostly viscous (c / k_e = 0.5 s at 1e3 N/m).
    """
    k_config = float(tasks.sim_param('table.stiffness'))
    return float(tasks.sim_param('table.damping')) * (k_e / k_config) ** 0.5


def run_one(ctx, cfg: Config, k_e: float, q_start) -> Dict[str, object]:
    damping = contact_damping(k_e)
    overrides = {'puma_sim': {'initial_q': q_start.tolist(), 'table.stiffness': float(k_e),
                              'table.damping': damping}}
    surface = {'environment_stiffness': float(k_e)}
    label = label_of(k_e)
    with ctx.session(label, overrides) as session:
        ctx.progress(f'k_e = {k_e:.0e} N/m: impact at {IMPACT_SPEED_MPS:g} m/s')
        touch = tasks.touch(session, tasks.DOWN, IMPACT_FORCE_N, approach_speed=IMPACT_SPEED_MPS,
                            settle_s=0.3, design=surface)
        design = session.gains(tasks.DOWN)
        ctx.progress(f'k_e = {k_e:.0e} N/m: k_zf {design["k_zf"]:.4g} N/m, designed k_f '
                     f'{design["k_f"]:.4g}; square wave')
        t_wave = session.sim_time
        commanded = square_wave(session, tasks.DOWN, cfg.low_n, cfg.high_n,
                                cfg.half_period_s, cfg.steps, design=surface)
        # the wave starts from the impact's 10 N: the first step is 10 -> 15 N
        steps, series = analyse_steps(session, tasks.DOWN, commanded, session.sim_time)
        times = session.revision_times()
    t, force = series['t'], series['force']
    impact = window(t, times[touch], t_wave)
    values = summarise(steps)
    bounded = bool(np.all(np.abs(force[window(t, times[touch], np.inf)])
                          < 5.0 * max(cfg.high_n, IMPACT_FORCE_N)))
    settled = all(s.steady_state_error < 1.0 for s in steps)
    return {'k_e': k_e, 'damping': damping, 'design': design, 'steps': steps,
            **values,
            'impact_peak_force_n': float(force[impact].max()),
            'impact_bounces': bounces(t[impact], force[impact], CONTACT_THRESHOLD_N),
            'stable': bounded and settled, 'series': series, 't_impact': times[touch]}


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    q_start, _, _ = tasks.start_above_table(0.01)
    ctx.result.parameters.update({'stiffnesses_n_per_m': list(cfg.stiffnesses),
                                  'impact_speed_mps': IMPACT_SPEED_MPS})
    runs = [run_one(ctx, cfg, k_e, q_start) for k_e in cfg.stiffnesses]
    r = ctx.result
    for run_ in runs:
        label = label_of(run_['k_e'])
        r.parameters[f'{label}_design'] = run_['design']
        r.add(f'{label}_k_f', run_['design']['k_f'], table=False)
        r.add(f'{label}_summary', f'k_f {run_["design"]["k_f"]:.3g}, rise '
              f'{_ms(run_["rise_time_s"])}, overshoot {run_["overshoot_pct"]:.1f} %, error '
              f'{run_["steady_state_error_max_n"]:.3f} N, impact {run_["impact_peak_force_n"]:.1f}'
              f' N / {run_["impact_bounces"]} bounces')
        for key in ('rise_time_s', 'overshoot_pct', 'steady_state_error_max_n',
                    'impact_peak_force_n', 'impact_bounces', 'stable'):
            r.add(f'{label}_{key}', run_[key], table=False)
    for run_ in runs:
        r.add(f'{label_of(run_["k_e"])}_table_damping_n_s_per_m', run_['damping'], table=False)
    r.add('all_stable', all(run_['stable'] for run_ in runs), target=('==', True),
          note='bounded (< 5 x the largest command) and settled (error < 1 N) in every step, '
          'for every k_e; gains redesigned from k_zf for each')
    rises = [run_['rise_time_s'] for run_ in runs if run_['rise_time_s'] is not None]
    if rises:
        r.add('rise_time_spread_s', max(rises) - min(rises),
              note='what varies: largest minus smallest rise time over k_e')
    r.series.update({label_of(run_['k_e']): run_ for run_ in runs})
    plot(ctx, runs)


def _ms(value) -> str:
    return 'n/a' if value is None else f'{value * 1e3:.1f} ms'


def plot(ctx, runs) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    for run_ in runs:
        s = run_['series']
        label = f'k_e {run_["k_e"]:.0e} (k_f {run_["design"]["k_f"]:.3g})'
        t0 = s['command_t'][0]
        axes[1].plot((s['t'] - t0) * 1e3, s['force'], lw=1, label=label)
        axes[0].plot((s['t'] - run_['t_impact']) * 1e3, s['force'], lw=1, label=label)
    first = runs[0]['series']
    axes[1].step((first['command_t'] - first['command_t'][0]) * 1e3, first['command_f'],
                 where='post', color='k', lw=0.8, label='command')
    axes[1].set_xlim(-50, (first['command_t'][-1] - first['command_t'][0]) * 1e3)
    axes[1].set_title('force steps 5 <-> 15 N (true contact force)')
    axes[0].set_xlim(0, 600)
    axes[0].set_title(f'impact at {IMPACT_SPEED_MPS:g} m/s, 10 N (eq. 18 then eq. 17)')
    for ax in axes:
        ax.set_xlabel('ms')
        ax.set_ylabel('N')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, ctx.plot_path('force'))
