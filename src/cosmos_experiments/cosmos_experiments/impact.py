"""
impact: approach the table along its normal at increasing speeds, with and without eq. 18.

Paper (section 4, 6): during the transition from free to constrained motion the active force
command is pure dissipation, F_a = Lambda0 Omega_tilde F_a* (eq. 18), for tens of
milliseconds; "by using the transition control scheme of equation (18), end-effector bounce
was eliminated for impact velocities up to 4.0 in/sec" (0.10 m/s).

Procedure: one graph with impact transition control (the servos' default, eq. 18 for
transition_duration_s = 50 ms), one without (impact_transition_control: false, i.e. eq. 17 /
22 from the first sensed contact) and one whose transition lasts until the speed along the
normal is below 1 cm/s (transition_end_speed_mps; the paper: "the duration of the impact
transition control is a function of the impact velocity"). For
each speed: free motion to a start height above the table (more for faster speeds, so that
the approach reaches its speed), then an impact_transition specification: approach along
-z0 at the speed (only the velocity is servoed along the force direction), 10 N once in
contact. The dynamics node's gains in every graph: K_vf of eq. 18 designed with the force
loop (eq. 19-21), which gives eq. 18 the damping ratio k_vf / (2 sqrt(k_zf / m)) on the
contact spring (reported).

Metrics per speed from the TRUE contact force (/puma_sim/contact): peak normal force and
bounces = losses of contact after the first touch (normal force falling to <= 0.01 N, a
thousandth of the command). Sampling is the 200 Hz control tick: the peak between two
samples and a loss of contact shorter than 5 ms are not seen.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Tuple

from cosmos_commander.coefficients import transition_damping_ratio
from cosmos_commander.metrics import bounces, max_bounce_free_speed, window
from cosmos_experiments import tasks
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.runner import SafeHold
import numpy as np

NAME = 'impact'
TITLE = 'Impact on the table with and without transition control (eq. 18)'
PAPER_BOUNCE_FREE_SPEED_MPS = 4.0 * 0.0254       # 4.0 in/s
CONTACT_THRESHOLD_N = 0.01
FORCE_N = 10.0


@dataclass(frozen=True)
class Config:
    speeds_mps: Tuple[float, ...] = (0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
    after_contact_s: float = 0.4
    modes: tuple = None        # None: every mode of MODES


#: label, impact_transition_control, transition_end_speed_mps (servo parameters)
MODES = (('with', True, 0.0), ('without', False, 0.0), ('speed_end', True, 0.01))
QUICK = Config(speeds_mps=(0.1,), after_contact_s=0.3, modes=MODES[:2])
DESCRIPTIONS = {'with': 'eq. 18 for 50 ms', 'without': 'no transition control',
                'speed_end': 'eq. 18 until < 1 cm/s'}


def start_height(speed: float) -> float:
    """Start this far (m) above the table: 1 cm plus 0.1 s of travel at the speed."""
    return 0.01 + 0.1 * speed


def run_mode(ctx, cfg: Config, label: str, transition: bool, end_speed: float,
             q_start) -> List[Dict]:
    """All speeds in one graph; return per-speed series and metrics."""
    overrides = tasks.merge(
        {'puma_sim': {'initial_q': list(q_start)}},
        {node: {'impact_transition_control': transition,
                'transition_end_speed_mps': end_speed}
         for node in ('position_servo', 'orientation_servo')})
    trials = []
    with ctx.session(f'{label}_transition_control', overrides) as session:
        _, p0, R0 = tasks.home()
        marks = []
        for i, speed in enumerate(cfg.speeds_mps, start=1):
            ctx.progress(f'{DESCRIPTIONS[label]}: {speed:g} m/s ({i}/{len(cfg.speeds_mps)})')
            start = np.array([p0[0], p0[1], tasks.table_top() + start_height(speed)])
            tasks.move_to(session, start, R0, settle_s=0.6)
            revision = session.obs.revision() + 1
            try:
                revision = tasks.touch(session, tasks.DOWN, FORCE_N, approach_speed=speed,
                                       settle_s=cfg.after_contact_s, position=start,
                                       rotation=R0)
                hold = ''
                if 'gains' not in ctx.result.parameters:
                    gains = session.gains(tasks.DOWN)
                    ctx.result.parameters['gains'] = gains
                    ctx.result.parameters['transition_damping_ratio'] = \
                        transition_damping_ratio(gains)
            except SafeHold:
                # The impact threw the arm into a safety limit (docs/safety.md, 'What holds
                # the arm'): the trial's outcome; the drive held the arm, and the next trial
                # starts over.
                hold = session.obs.hold_reason
                ctx.progress(f'{DESCRIPTIONS[label]}: {speed:g} m/s: safe hold ({hold})')
                t_hold = session.sim_time
                session.reset_hold()
                marks.append((speed, revision, t_hold, hold))
                continue
            marks.append((speed, revision, session.sim_time, hold))
        times = session.revision_times()
        t, w = session.wrench_series('/puma_sim/contact')
        force = tasks.applied_force(w, tasks.DOWN)
    for speed, revision, t_end, hold in marks:
        mask = window(t, times[revision], t_end)
        tt, ff = t[mask], force[mask]
        touched = np.flatnonzero(ff > CONTACT_THRESHOLD_N)
        t_touch = float(tt[touched[0]]) if touched.size else float('nan')
        trials.append({'speed_mps': speed, 'peak_force_n': float(ff.max()),
                       'bounces': bounces(tt, ff, CONTACT_THRESHOLD_N), 'safe_hold': hold,
                       't': tt - t_touch, 'force': ff})
    return trials


def bounce_free(trial: Dict) -> int:
    """Return the bounces that count for 'bounce free': a trial ended by a hold is not."""
    return max(trial['bounces'], 1) if trial['safe_hold'] else trial['bounces']


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    q_start, _, _ = tasks.start_above_table(start_height(cfg.speeds_mps[0]))
    ctx.result.parameters.update({'speeds_mps': list(cfg.speeds_mps), 'force_n': FORCE_N,
                                  'contact_threshold_n': CONTACT_THRESHOLD_N})
    modes = cfg.modes or MODES
    results = {}
    for label, transition, end_speed in modes:
        results[label] = run_mode(ctx, cfg, label, transition, end_speed, q_start)
    r = ctx.result
    speeds = list(cfg.speeds_mps)
    for label in results:
        trials = results[label]
        r.add(f'{label}_transition_peak_force_n', [x['peak_force_n'] for x in trials],
              table=False)
        r.add(f'{label}_transition_bounces', [x['bounces'] for x in trials], table=False)
        r.add(f'{label}_transition_safe_holds', [x['speed_mps'] for x in trials
                                                 if x['safe_hold']], table=False)
    r.add('speeds_mps', speeds, table=False)
    for i, speed in enumerate(speeds):
        cells = [f'{results[label][i]["peak_force_n"]:.0f} N {results[label][i]["bounces"]}b'
                 + (' hold' if results[label][i]['safe_hold'] else '') for label in results]
        legend = ' | '.join(DESCRIPTIONS[label] for label in results)
        r.add(f'peak_n_bounces_{speed:.2f}_mps', ' | '.join(cells),
              note='' if i else f'per speed: {legend} (peak force, bounces; hold: the drive '
              'held the arm, docs/safety.md)')
    if 'speed_end' in results:
        r.add('speed_end_max_bounce_free_speed_mps', max_bounce_free_speed(
            speeds, [bounce_free(x) for x in results['speed_end']]),
            note='eq. 18 until the speed along the normal is below 1 cm/s (at least 50 ms): '
            'the duration as a function of the impact velocity, as the paper says')
    with_free = max_bounce_free_speed(speeds, [bounce_free(x) for x in results['with']])
    without_free = max_bounce_free_speed(speeds, [bounce_free(x) for x in results['without']])
    r.add('max_bounce_free_speed_mps', with_free, PAPER_BOUNCE_FREE_SPEED_MPS, ('>=', 0.5),
          note='with transition control (eq. 18); tested speeds only, so a lower bound '
          'when the fastest did not bounce')
    r.add('no_transition_max_bounce_free_speed_mps', without_free,
          note='eq. 17 / 22 from the first sensed contact')
    r.add('no_transition_bounces_total', sum(x['bounces'] for x in results['without']),
          target=('>=', 1), note='the issue asks to show that it bounces without eq. 18')
    r.add('no_transition_safe_holds', sum(bool(x['safe_hold']) for x in results['without']),
          note='impacts after which the drive held the arm (a safety limit reached: '
          'docs/safety.md); with eq. 18: '
          + str(sum(bool(x['safe_hold']) for x in results['with'])))
    r.add('transition_damping_ratio', ctx.result.parameters['transition_damping_ratio'],
          note='eq. 18 on the contact spring with the designed k_vf (> 1: no overshoot '
          'in the linear model)')
    r.series.update(results)
    plot(ctx, results)


def plot(ctx, results) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(len(results), 1, figsize=(9, 3.5 * len(results)), sharex=True)
    for ax, label in zip(axes, results):
        for trial in results[label]:
            ax.plot(trial['t'] * 1e3, trial['force'], '.-', ms=3, lw=1,
                    label=f'{trial["speed_mps"]:g} m/s ({trial["bounces"]} bounces)')
        ax.axhline(FORCE_N, color='k', lw=0.8, ls='--', label='command after contact')
        ax.set_xlim(-20, 300)
        ax.set_title(f'{DESCRIPTIONS[label]}: true contact force')
        ax.set_ylabel('N')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[-1].set_xlabel('time since first touch, ms')
    save(fig, ctx.plot_path('force'))
