"""
oscillation: a force loop designed for a soft surface pressing on a stiffer one.

Not in the paper (issue 18, item 5). The dynamics node designs K_f, K_vf for the
environment stiffness the task tells it (eq. 19-21). Here the task says DESIGNED_N_PER_M
and the table is the configured one (1e5 N/m): k_zf = (1/k_s + 1/k_e)^-1 is 4 times the
designed 8333 N/m, omega_n twice the designed 142 rad/s, and the 200 Hz loop of eq. 21
(sampled, ``servo_analysis.force_loop_radius``) has lost its margin (radius 1.007 without
the sensor's filter). Why not the issue's 1e7 N/m table with the 1e5 N/m design: the
finger's own k_s = 5e4 N/m is in series, so k_zf only rises from 3.3e4 to 5.0e4 N/m and the
loop stays stable (run by this experiment before it was changed: 0.010 N RMS error, no
oscillation, docs/experiments.md).

Procedure, per run (a fresh graph each, the paper's 200 Hz servo, the shipped defaults
otherwise): tip 1 cm above the table, impact at 0.1 m/s with eq. 18 and FORCE_N, then
HOLD_S of contact. One run with the servos' oscillation monitor off (oscillation_action
'off'), one with the default 'lower_gains'.

Reported per run: the RMS force error over the last SETTLE_WINDOW_S, whether the safe hold
was requested; with the monitor, when it acted after the first contact and how often.
"""

from __future__ import annotations

from cosmos_commander.metrics import rms, window
from cosmos_experiments import tasks
from cosmos_experiments.design import PAPER_SETUP
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.runner import SafeHold
import numpy as np

NAME = 'oscillation'
TITLE = 'Force loop designed for 1e4 N/m on the 1e5 N/m table: the oscillation monitor'
DESIGNED_N_PER_M = 1.0e4
FORCE_N = 10.0
IMPACT_SPEED_MPS = 0.1
HOLD_S = 3.0
SETTLE_WINDOW_S = 0.3
RUNS = ('off', 'lower_gains')


def monitor_actions(session) -> list:
    """Return (sim time s, message) of the position servo's oscillation reports."""
    out = []
    for msg in session.messages('/diagnostics'):
        for status in msg.status:
            if status.name == 'position_servo' and 'oscillates' in status.message:
                tick = int({kv.key: kv.value for kv in status.values}['tick'])
                out.append((tick / PAPER_SETUP.servo_hz, status.message))
    return out


def held_at(reason: str) -> float:
    """Return the sim time (s) of the safe hold in a SafeHold's text."""
    return float(reason.split('safe hold at sim time ')[1].split(' s')[0])


def run_one(ctx, action: str, q_start) -> dict:
    overrides = {'puma_sim': {'initial_q': q_start.tolist()},
                 'position_servo': {'oscillation_action': action},
                 'orientation_servo': {'oscillation_action': action}}
    held = None
    with ctx.session(f'monitor_{action}', overrides) as session:
        ctx.progress(f'oscillation_action {action}: impact at {IMPACT_SPEED_MPS:g} m/s, '
                     f'{FORCE_N:g} N, gains designed for {DESIGNED_N_PER_M:.0e} N/m')
        try:
            touch = tasks.touch(session, tasks.DOWN, FORCE_N,
                                approach_speed=IMPACT_SPEED_MPS, settle_s=0.0,
                                design={'environment_stiffness': DESIGNED_N_PER_M})
            session.run_for(HOLD_S)
        except SafeHold as err:
            held = str(err)
            touch = None
        design = session.gains(tasks.DOWN)
        times = session.revision_times()
        tc, w = session.wrench_series('/puma_sim/contact')
        actions = monitor_actions(session)
    force = tasks.applied_force(w, tasks.DOWN)
    contact = np.flatnonzero(force > 1.0)
    t_contact = float(tc[contact[0]]) if contact.size else None
    t_end = tc[-1] if held is None else held_at(held)
    end = window(tc, t_end - SETTLE_WINDOW_S, t_end)
    return {'action': action, 'design': design, 'held': held, 'tc': tc, 'force': force,
            't_contact': t_contact, 'touch': None if touch is None else times[touch],
            'rms_end': rms(force[end] - FORCE_N),
            'actions': actions}


def run(ctx) -> None:
    q_start, _, _ = tasks.start_above_table(0.01)
    ctx.result.parameters.update({'table_stiffness_n_per_m':
                                  float(tasks.sim_param('table.stiffness')),
                                  'designed_for_n_per_m': DESIGNED_N_PER_M,
                                  'force_n': FORCE_N, 'impact_speed_mps': IMPACT_SPEED_MPS})
    runs = {action: run_one(ctx, action, q_start) for action in RUNS}
    r = ctx.result
    off, on = runs['off'], runs['lower_gains']
    r.add('without_monitor_end_rms_error_n', off['rms_end'],
          note=f'RMS force error over the last {SETTLE_WINDOW_S} s before the end or the safe '
          f'hold; gains designed for {DESIGNED_N_PER_M:.0e} N/m (k_f {off["design"]["k_f"]:.3g})')
    r.add('without_monitor_hold_after_contact_s',
          None if off['held'] is None else held_at(off['held']) - off['t_contact'],
          note=off['held'] or 'no safe hold')
    first = on['actions'][0][0] - on['t_contact'] if on['actions'] and on['t_contact'] else None
    r.add('monitor_detection_after_contact_s', first,
          note='first oscillation report of the position servo after the first contact')
    r.add('monitor_actions', len(on['actions']))
    r.add('with_monitor_end_rms_error_n', on['rms_end'], target=('<=', 1.0),
          note='settled: the RMS force error over the last '
          f'{SETTLE_WINDOW_S} s under 1 N (10 % of the force)')
    r.add('with_monitor_hold', on['held'] or 'none', target=('==', 'none'))
    r.series.update(runs)
    plot(ctx, runs)


def plot(ctx, runs) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    for action, run_ in runs.items():
        t0 = run_['t_contact'] or 0.0
        ax.plot((run_['tc'] - t0) * 1e3, run_['force'], lw=1, label=f'monitor {action}')
        for t, _ in run_['actions']:
            ax.axvline((t - t0) * 1e3, color='r', lw=0.6, ls='--')
    ax.set_xlim(-50, HOLD_S * 1e3)
    ax.set_xlabel('ms after first contact')
    ax.set_ylabel('N (true contact force)')
    ax.set_title(f'{FORCE_N:g} N on the table, gains designed for {DESIGNED_N_PER_M:.0e} N/m')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, ctx.plot_path('force'))
