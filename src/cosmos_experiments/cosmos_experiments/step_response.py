"""
step_response: the finger presses on the table; the force command is a square wave.

Paper (section 6): "a rise time of 18 milliseconds, and a steady state error of 2.4 ounces
was achieved in response to a square wave force command"; the error is "attributed in part
to joint stiction effects".

Procedure, per run (a fresh graph each): start with the tip 1 cm above the table, approach
at 5 cm/s with impact transition control, then command the square wave low <-> high along
-z0 in contact mode (eq. 17 / 22), each level for half_period_s. The gains are the dynamics
node's: designed from eq. 19-21 at every update (effective mass along -z0, k_zf of the
finger and the table, 15 ms rise time, zeta 0.7). Runs: the paper's 200 Hz servo
(config/cosmos.yaml) without and with joint stiction, and the 1000 Hz set-up
(config/cosmos_1khz.yaml: a 5 ms loop, the sensor's cut-off raised to 200 Hz). With
`scripts/demo --realtime` the 1000 Hz run alone, the graph in real time ('1000hz_realtime').

Metrics per run, from the TRUE contact force (/puma_sim/contact; the sensed force is
plotted next to it): 10-90 % rise time, overshoot and steady-state error of every step
(mean and worst). Sampling is the control tick (5 ms at 200 Hz): a 10 ms rise spans two
samples, so the rise time is interpolated linearly between them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Dict, List, Sequence, Tuple

from cosmos_commander.metrics import step_metrics, StepMetrics, window
from cosmos_control import rise_time_10_90
from cosmos_experiments import tasks
from cosmos_experiments.design import FAST_SETUP, PAPER_SETUP, Setup
from cosmos_experiments.report import pyplot, save
import numpy as np

NAME = 'step_response'
TITLE = 'Force step response (square wave)'
PAPER_RISE_TIME_S = 0.018
PAPER_STEADY_STATE_ERROR_N = 0.0283495 * 9.80665 * 2.4     # 2.4 oz-force = 0.667 N


@dataclass(frozen=True)
class Run:
    label: str
    setup: Setup
    stiction: bool
    targets: bool        # the targets apply (no stiction)


@dataclass(frozen=True)
class Config:
    low_n: float = 5.0
    high_n: float = 15.0
    half_period_s: float = 0.3
    steps: int = 4
    runs: Tuple[Run, ...] = (Run('200hz', PAPER_SETUP, False, True),
                             Run('200hz_stiction', PAPER_SETUP, True, False),
                             Run('1000hz', FAST_SETUP, False, True))


QUICK = Config(half_period_s=0.25, steps=2, runs=(Run('200hz', PAPER_SETUP, False, True),))
#: scripts/demo --realtime: the 1000 Hz set-up with the graph in real time (the simulator on
#: its period timer, no lockstep), the same targets as in lockstep.
REALTIME = True
REALTIME_RUNS = (Run('1000hz_realtime', FAST_SETUP, False, True),)


def square_wave(session, direction, low: float, high: float, half_period_s: float,
                steps: int, design=None) -> List[Tuple[int, float]]:
    """Command high, low, high, ... (steps levels, from low); return (revision, level)s."""
    out = []
    level = low
    for _ in range(steps):
        level = high if level == low else low
        revision = tasks.hold_force(session, direction, level, design=design)
        out.append((revision, level))
        session.run_for(half_period_s)
    return out


def analyse_steps(session, direction, commanded: Sequence[Tuple[int, float]],
                  t_last: float) -> Tuple[List[StepMetrics], Dict[str, np.ndarray]]:
    """Return StepMetrics of each commanded level (true contact force), series to plot."""
    times = session.revision_times()
    t, w = session.wrench_series('/puma_sim/contact')
    force = tasks.applied_force(w, direction)
    ts, ws = session.wrench_series('/force_sensor/wrench')
    sensed = tasks.applied_force(ws, direction)
    steps = []
    starts = [times[rev] for rev, _ in commanded]
    for i, (_, level) in enumerate(commanded):
        t_step = starts[i]
        t_end = starts[i + 1] if i + 1 < len(starts) else t_last
        before = window(t, t_step - 0.05, t_step)
        initial = float(force[before].mean())
        steps.append(step_metrics(t, force, t_step, t_end, level, initial))
    command_t = np.array(starts + [t_last])
    command_f = np.array([level for _, level in commanded] + [commanded[-1][1]])
    series = {'t': t, 'force': force, 't_sensed': ts, 'sensed': sensed,
              'command_t': command_t, 'command_f': command_f}
    return steps, series


def summarise(steps: Sequence[StepMetrics]) -> Dict[str, float]:
    """Mean and worst rise time, worst overshoot, mean and worst steady-state error."""
    rises = [s.rise_time_s for s in steps]
    measured = [r for r in rises if r is not None]
    return {
        'rise_time_s': float(np.mean(measured)) if len(measured) == len(rises) else None,
        'rise_time_max_s': max(measured) if len(measured) == len(rises) else None,
        'overshoot_pct': max(s.overshoot_pct for s in steps),
        'steady_state_error_n': float(np.mean([s.steady_state_error for s in steps])),
        'steady_state_error_max_n': max(s.steady_state_error for s in steps),
    }


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    if ctx.realtime:
        cfg = replace(cfg, runs=REALTIME_RUNS)
    q_start, _, _ = tasks.start_above_table(0.01)
    ctx.result.parameters.update({'low_n': cfg.low_n, 'high_n': cfg.high_n,
                                  'half_period_s': cfg.half_period_s, 'steps': cfg.steps})
    all_series = {}
    for run_cfg in cfg.runs:
        overrides = {'puma_sim': {'initial_q': q_start.tolist(),
                                  'joint_friction': run_cfg.stiction}}
        # paced: the run is a lockstep participant, each step on a tick fixed by the run
        with ctx.session(run_cfg.label, overrides, pace=True,
                         params_files=run_cfg.setup.paths()) as session:
            ctx.progress(f'{run_cfg.label}: approach and touch')
            tasks.touch(session, tasks.DOWN, cfg.low_n)
            gains = session.gains(tasks.DOWN)
            ctx.result.parameters[f'{run_cfg.label}_gains'] = gains
            ctx.progress(f'{run_cfg.label}: square wave {cfg.low_n:g} <-> {cfg.high_n:g} N, '
                         f'{cfg.steps} steps (designed k_f {gains["k_f"]:.3g}, k_vf '
                         f'{gains["k_vf"]:.3g} 1/s)')
            commanded = square_wave(session, tasks.DOWN, cfg.low_n, cfg.high_n,
                                    cfg.half_period_s, cfg.steps)
            steps, series = analyse_steps(session, tasks.DOWN, commanded, session.sim_time)
            ctx.add_late_ticks(session, f'{run_cfg.label}_')
        all_series[run_cfg.label] = series
        values = summarise(steps)
        prefix = f'{run_cfg.label}_'
        result = ctx.result
        paper_note = 'paper: PUMA 560, finger sensor, 200 Hz servo'
        if run_cfg.targets:
            result.add(prefix + 'rise_time_s', values['rise_time_s'], PAPER_RISE_TIME_S,
                       ('<=', 0.018), note=f'mean of {len(steps)} steps, 10-90 %, '
                       f'interpolated between {1e3 / run_cfg.setup.servo_hz:g} ms samples')
            result.add(prefix + 'overshoot_pct', values['overshoot_pct'], None, ('<=', 10.0),
                       note='worst step')
            result.add(prefix + 'steady_state_error_n', values['steady_state_error_max_n'],
                       PAPER_STEADY_STATE_ERROR_N, ('<=', 0.05),
                       note='worst step; ' + paper_note)
        else:
            result.add(prefix + 'rise_time_s', values['rise_time_s'], PAPER_RISE_TIME_S)
            result.add(prefix + 'overshoot_pct', values['overshoot_pct'])
            result.add(prefix + 'steady_state_error_n', values['steady_state_error_max_n'],
                       PAPER_STEADY_STATE_ERROR_N,
                       note='with the joint friction of urdf/puma560.yaml, as the paper had '
                       'stiction (no target): the proportional loop stops where (1 + k_f) '
                       'times the force error, mapped to the joints, no longer beats their '
                       'breakaway torques (5.5 N m on joint 2, 2.6 N m on joint 3; once moving, '
                       'the larger Coulomb torques stop them again)')
        result.add(prefix + 'rise_time_max_s', values['rise_time_max_s'], table=False)
        result.add(prefix + 'steady_state_error_mean_n', values['steady_state_error_n'],
                   table=False)
        result.add(prefix + 'model_rise_time_s', rise_time_10_90(gains['omega_n'],
                                                                 gains['zeta']), table=False)
        result.add(prefix + 'steps', [{'command_n': s.command, 'initial_n': s.initial,
                                       'rise_time_s': s.rise_time_s,
                                       'overshoot_pct': s.overshoot_pct,
                                       'steady_state_error_n': s.steady_state_error}
                                      for s in steps], table=False)
    ctx.result.series.update(all_series)
    plot(ctx, all_series)


def plot(ctx, all_series: Dict[str, Dict[str, np.ndarray]]) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(len(all_series), 1, figsize=(9, 3.2 * len(all_series)),
                             squeeze=False)
    for ax, (label, s) in zip(axes[:, 0], all_series.items()):
        t0 = s['command_t'][0] - 0.1
        ax.step(s['command_t'] - t0, s['command_f'], where='post', color='k', lw=1,
                label='command')
        ax.plot(s['t'] - t0, s['force'], '.-', ms=3, label='true contact force')
        ax.plot(s['t_sensed'] - t0, s['sensed'], '-', lw=0.8, alpha=0.8,
                label='sensed (filtered)')
        ax.set_xlim(0.0, s['command_t'][-1] - t0)
        ax.set_title(f'{label}: force along -z0 (paper: rise 18 ms, error 0.67 N)')
        ax.set_xlabel('time since 0.1 s before the first step, s')
        ax.set_ylabel('N')
        ax.grid(True, alpha=0.3)
        ax.legend(loc='lower right', fontsize=8)
    save(fig, ctx.plot_path('force'))
