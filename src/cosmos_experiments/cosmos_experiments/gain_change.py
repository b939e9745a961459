"""
gain_change: k_p raised 4 times at run time while the arm holds a pose against a push.

Not in the paper (issue 18, item 4; ros2_controllers #1169 and #1178: changing gains at
run time caused "a large sudden motion"). A held pose with an error e (a push at the tip:
e = f / (k_p m) along it) asks, at the new gain, for 4 times the restoring command: taken
at once that is a torque step of J0^T Lambda0 (3 k_p) e in one tick. The servos ramp every
gain change over gain_ramp_s (cosmos_control.GainRamp): the same change in
gain_ramp_s / T steps.

Procedure (the paper's 200 Hz servo, the shipped defaults; a fresh graph per run): free
motion holding the home pose; PUSH_N along the push direction at the tip; SETTLE_S; the
dynamics node's kp_position set from its default to 4 times it (its parameter service, as
`ros2 param set /dynamics kp_position ...` does); AFTER_S. Two runs: the servos' default
gain_ramp_s and 0 (the change at once).

Reported per run: the largest change of the position servo's torque from one tick to the
next after the change (N m, largest joint) and before it (the hold's own), the tip's
largest speed after the change (m/s), and how far it moved (m): the error shrinks to a
quarter either way, e (1 - 1/4).
"""

from __future__ import annotations

from cosmos_control import DEFAULT_GAINS
from cosmos_experiments import tasks
from cosmos_experiments.design import PAPER_SETUP
from cosmos_experiments.report import pyplot, save
from cosmos_nodes.lockstep import stamp_to_ns
from cosmos_nodes.servo_node import beyond_paper_specs
import numpy as np

NAME = 'gain_change'
TITLE = 'k_p raised 4x at run time during a hold: with and without the gain ramp'
PUSH_N = np.array([0.0, 0.0, -3.0])       # N, R0: along the heavy direction (about 5 kg)
FACTOR = 4.0
SETTLE_S = 1.0
AFTER_S = 0.6
RUNS = ('ramp', 'at_once')


def torque_steps(session):
    """Return (t, per-tick change of the position servo's torque, N m, largest joint)."""
    msgs = session.messages('/position_servo/torque')
    latest = {stamp_to_ns(m.header.stamp): np.array(m.effort) for m in msgs}
    t = np.array(sorted(latest)) * 1e-9
    tau = np.array([latest[k] for k in sorted(latest)])
    return t[1:], np.abs(np.diff(tau, axis=0)).max(axis=1)


def run_one(ctx, run: str, q_home) -> dict:
    overrides = {'puma_sim': {'initial_q': q_home.tolist()}}
    if run == 'at_once':
        overrides.update({name: {'gain_ramp_s': 0.0}
                          for name in ('position_servo', 'orientation_servo')})
    kp = DEFAULT_GAINS['kp_position']
    with ctx.session(run, overrides) as session:
        ctx.progress(f'{run}: hold against a {np.linalg.norm(PUSH_N):g} N push, then '
                     f'kp_position {kp:g} -> {FACTOR * kp:g} 1/s^2')
        p0, R0 = session.tip_pose()
        session.send(tasks.motion_spec(p0, R0))
        session.push(PUSH_N)
        session.run_for(SETTLE_S)
        t_change = session.set_parameters('dynamics', {'kp_position': FACTOR * kp})
        session.run_for(AFTER_S)
        t, steps = torque_steps(session)
        tp, positions, _ = session.tip_series()
    before = (t > t_change - 0.5) & (t < t_change)
    after = t >= t_change
    after_p = tp >= t_change
    speed = np.linalg.norm(np.diff(positions, axis=0), axis=1) / np.diff(tp)
    start = positions[np.flatnonzero(after_p)[0]]
    return {'run': run, 't_change': t_change, 't': t, 'steps': steps, 'tp': tp,
            'positions': positions,
            'step_before_nm': float(steps[before].max()),
            'step_after_nm': float(steps[after].max()),
            'peak_speed_mps': float(speed[after_p[1:]].max()),
            'moved_m': float(np.linalg.norm(positions[-1] - start)),
            'error_before_m': float(np.linalg.norm(start - p0))}


def ramp_ticks() -> float:
    """Return the ticks of the servos' default gain ramp at the paper's 200 Hz."""
    ramp_s = next(p.default for p in beyond_paper_specs('translation') if p.name == 'gain_ramp_s')
    return ramp_s * PAPER_SETUP.servo_hz


def run(ctx) -> None:
    q_home, _, _ = tasks.home()
    ctx.result.parameters.update({'push_n': PUSH_N.tolist(), 'factor': FACTOR})
    runs = {name: run_one(ctx, name, q_home) for name in RUNS}
    r = ctx.result
    ramp, once = runs['ramp'], runs['at_once']
    for name, run_ in runs.items():
        r.add(f'{name}_largest_torque_step_nm', run_['step_after_nm'],
              note='largest per-tick change of the position servo torque after the change, '
              f'largest joint (before it: {run_["step_before_nm"]:.3g} N m)')
        r.add(f'{name}_peak_tip_speed_mps', run_['peak_speed_mps'])
        r.add(f'{name}_moved_m', run_['moved_m'],
              note=f'the error before the change: {run_["error_before_m"]:.4g} m (it shrinks '
              'to a quarter)')
    ticks = ramp_ticks()
    r.add('torque_step_ratio', ramp['step_after_nm'] / once['step_after_nm'],
          target=('<=', 2.0 / ticks), note=f'ramped over gain_ramp_s against at once: the '
          f'change spread over {ticks:g} ticks (at most twice 1 / {ticks:g})')
    r.series.update(runs)
    plot(ctx, runs)


def plot(ctx, runs) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    for name, run_ in runs.items():
        t0 = run_['t_change']
        axes[0].plot((run_['t'] - t0) * 1e3, run_['steps'], lw=1, label=name)
        axes[1].plot((run_['tp'] - t0) * 1e3,
                     (run_['positions'] - run_['positions'][0]) @ (-PUSH_N / np.linalg.norm(
                         PUSH_N)) * 1e3, lw=1, label=name)
    axes[0].set_ylabel('per-tick torque change, N m (largest joint)')
    axes[1].set_ylabel('tip displacement against the push, mm')
    for ax in axes:
        ax.set_xlim(-100, AFTER_S * 1e3)
        ax.set_xlabel('ms after kp_position was set')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, ctx.plot_path('torque'))
