"""
contact_loss: slide off the table's edge pressing 10 N, then touch the table again.

Not in the paper (issue 18, item 3; Isaac Lab PR #913, cartesian_controllers #3 and #178:
runaway when the force target stays and the surface is gone). The servos detect the loss
(cosmos_control.transition: the sensed force along the force directions below
contact_threshold_n for contact_loss_time_s while the task presses) and fall back to
motion control towards the lost surface at contact_loss_speed_mps for at most
contact_loss_travel_m; contact sensed again re-enters through eq. 18 as at first impact.

Procedure (the paper's 200 Hz servo, the shipped defaults; a fresh graph per run): the tip
1 cm above the table, EDGE_MARGIN_M inside its +y0 edge; touch with FORCE_N (eq. 18, then
eq. 17); ONE contact specification slides at SPEED_MPS along +y0 for DISTANCE_M, past the
edge; then free motion back over the table, RETURN_HEIGHT_M above it, and a touch again.
A second run has the detection off (contact_loss_time_s 0), the paper's controller: eq. 22
keeps pushing towards where the surface was.

Reported: the drop of the contact point below the table top after it left the edge (the
largest, m), when the servos saw the loss, whether the safe hold was needed, the force
after the second touch; for the run without detection the drop at the end of the slide.
"""

from __future__ import annotations

from cosmos_experiments import tasks
from cosmos_experiments.design import PAPER_SETUP
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.runner import SafeHold
import numpy as np

NAME = 'contact_loss'
TITLE = 'Contact loss: slide off the table edge at 5 cm/s pressing 10 N, then touch again'
FORCE_N = 10.0
SPEED_MPS = 0.05
EDGE_MARGIN_M = 0.06
DISTANCE_M = 0.12
RETURN_HEIGHT_M = 0.03
DROP_LIMIT_M = 0.02
RUNS = ('detection', 'no_detection')


def edge_y() -> float:
    """Return y0 (m) of the table's +y0 edge."""
    center, size = tasks.sim_param('table.center'), tasks.sim_param('table.size')
    return float(center[1]) + 0.5 * float(size[1])


def lost_ticks(session) -> list:
    """Return the ticks at which the position servo reported the contact_lost phase."""
    ticks = []
    for msg in session.messages('/diagnostics'):
        for status in msg.status:
            if status.name == 'position_servo' and status.message == 'contact_lost':
                ticks.append(int({kv.key: kv.value for kv in status.values}['tick']))
    return ticks


def run_one(ctx, run: str, q_start, p_start, R_start) -> dict:
    overrides = {'puma_sim': {'initial_q': q_start.tolist()}}
    if run == 'no_detection':
        overrides.update({name: {'contact_loss_time_s': 0.0}
                          for name in ('position_servo', 'orientation_servo')})
    out = {'run': run, 'held': None, 'force_again_n': None}
    with ctx.session(run, overrides) as session:
        try:
            ctx.progress(f'{run}: touch, then slide {DISTANCE_M:g} m along +y0 past the edge')
            tasks.touch(session, tasks.DOWN, FORCE_N)
            p0, R0 = session.tip_pose()
            twist = np.r_[0.0, SPEED_MPS, 0.0, 0.0, 0.0, 0.0]
            slide = tasks.hold_force(session, tasks.DOWN, FORCE_N, position=p0, rotation=R0,
                                     twist=twist, duration=DISTANCE_M / SPEED_MPS)
            session.run_for(DISTANCE_M / SPEED_MPS + 0.3)
            out['t_end_slide'] = session.sim_time
            if run == 'detection':
                ctx.progress(f'{run}: back over the table and touch again')
                above = np.array([p_start[0], p_start[1], tasks.table_top() + RETURN_HEIGHT_M])
                current, _ = session.tip_pose()
                tasks.move_to(session, np.r_[current[:2], above[2]], R_start)
                tasks.move_to(session, above, R_start)
                tasks.touch(session, tasks.DOWN, FORCE_N)
                out['force_again_n'] = tasks.latest_applied(session, tasks.DOWN)
        except SafeHold as err:
            out['held'] = str(err)
        out['t_slide'] = session.revision_times()[slide]
        out['tp'], out['positions'], _ = session.tip_series()
        out['tc'], w = session.wrench_series('/puma_sim/contact')
        out['force'] = tasks.applied_force(w, tasks.DOWN)
        out['lost'] = [tick / PAPER_SETUP.servo_hz for tick in lost_ticks(session)]
    return out


def analyse(run: dict, top: float, edge: float) -> dict:
    """Return the drop below the table top after the edge and the time the edge was left."""
    tp, p = run['tp'], run['positions']
    during = (tp >= run['t_slide']) & (tp <= run.get('t_end_slide', tp[-1]))
    off = during & (p[:, 1] > edge)
    drop = float(top - p[off, 2].min()) if off.any() else 0.0
    end_drop = float(top - p[during, 2][-1]) if during.any() else None
    t_off = float(tp[off][0]) if off.any() else None
    return {'drop_m': drop, 'end_drop_m': end_drop, 't_off': t_off}


def run(ctx) -> None:
    edge = edge_y()
    q_home, p_home, _ = tasks.home()
    q_start, p_start, R_start = tasks.start_above_table(
        0.01, xy=(p_home[0], edge - EDGE_MARGIN_M))
    top = tasks.table_top()
    ctx.result.parameters.update({'force_n': FORCE_N, 'speed_mps': SPEED_MPS,
                                  'edge_y_m': edge, 'start_y_m': float(p_start[1]),
                                  'distance_m': DISTANCE_M})
    runs = {name: run_one(ctx, name, q_start, p_start, R_start) for name in RUNS}
    r = ctx.result
    on, off = runs['detection'], runs['no_detection']
    a_on, a_off = analyse(on, top, edge), analyse(off, top, edge)
    r.add('drop_m', a_on['drop_m'], target=('<=', DROP_LIMIT_M),
          note='largest drop of the contact point below the table top once past the edge')
    loss = on['lost'][0] - a_on['t_off'] if on['lost'] and a_on['t_off'] is not None else None
    r.add('loss_detected_after_edge_s', loss,
          note="from the contact point passing the edge to the servos' contact_lost phase")
    r.add('hold', on['held'] or 'none', target=('==', 'none'))
    r.add('force_after_touching_again_n', on['force_again_n'],
          target=('>=', 0.9 * FORCE_N), note='the applied force after the second touch')
    r.add('no_detection_end_drop_m', a_off['end_drop_m'],
          note='without the detection (contact_loss_time_s 0): where eq. 22 had pushed the '
          f'tip {DISTANCE_M / SPEED_MPS - EDGE_MARGIN_M / SPEED_MPS + 0.3:.1f} s after the edge')
    r.add('no_detection_hold', off['held'] or 'none')
    r.series.update(runs)
    plot(ctx, runs, top, edge)


def plot(ctx, runs, top: float, edge: float) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.5))
    for name, run_ in runs.items():
        t0 = run_['t_slide']
        axes[0].plot(run_['tp'] - t0, (run_['positions'][:, 2] - top) * 1e3, lw=1, label=name)
        axes[1].plot(run_['tc'] - t0, run_['force'], lw=1, label=name)
    t_edge = EDGE_MARGIN_M / SPEED_MPS
    for ax in axes:
        ax.axvline(t_edge, color='k', lw=0.6, ls='--')
        ax.set_xlabel('s after the slide started (dashed: the edge)')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel('contact point z - table top, mm')
    axes[1].set_ylabel('N (true contact force)')
    axes[0].set_title('height of the contact point')
    axes[1].set_title(f'{FORCE_N:g} N along -z0 while sliding at {SPEED_MPS:g} m/s')
    save(fig, ctx.plot_path('drop'))
