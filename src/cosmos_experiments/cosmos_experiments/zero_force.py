"""
zero_force: force commanded to zero along one direction, a slowly growing push at the tip.

Paper (section 6): "the end-effector force is commanded to be zero in one direction, while
position and orientation are controlled in the orthogonal directions, so that the
end-effector complies with the task. A minimum of 2.5 ounces of forces was required to
initiate motion of the end-effector in the force controlled direction. This minimum force
is largely due to the effects of joint stiction."

Procedure, with and without the simulated joint friction (Coulomb, viscous and breakaway,
urdf/puma560.yaml; a fresh graph each): the finger in free space at the home pose; a contact-mode
specification with f_d = 0 along +x0 (sigma_f = 1 1 0 in a force frame whose z_f is +x0),
position held along y0, z0 and the orientation held; the dynamics node designs the force
gains along +x0 (eq. 19-21) for what pushes the finger there, a hand: the task gives
environment_stiffness HAND_STIFFNESS_N_PER_M. Then /puma_sim/external_force pushes the tip
along +x0 with a force
growing at ramp_n_per_s until the tip has moved stop_displacement_m. The Observer publishes
the growing push from its own process, so the simulator applies each value a little later
than it was computed; the force at the onset is therefore taken from the finger sensor,
which the push acts through (/force_sensor/wrench, the controller's own measurement).

Motion has started when the tip's speed along the push first exceeds onset_speed_mps
(2 mm/s, from J0 qd of the recorded joint states); the reported force is the push in effect
then. Without friction any push moves the arm: the controller's admittance along x0,
v / f = (1 + k_f) / (m k_vf) with m the effective mass, gives the onset speed at a push of
onset_speed (m k_vf) / (1 + k_f), reported as the prediction (the loop's lag adds the
ramp's growth over a few ms). The displacement criterion (0.5 mm) is in summary.json.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Tuple

from cosmos_commander.coefficients import gains_in_force, lambda0_inverse, latest_at
from cosmos_commander.metrics import crossing_time, value_at, window
from cosmos_commander.specs import force_spec
from cosmos_control import effective_mass
from cosmos_experiments import tasks
from cosmos_experiments.report import pyplot, save
import numpy as np

NAME = 'zero_force'
TITLE = 'Zero force control: push needed to start motion'
PAPER_BREAKAWAY_N = 2.5 * 0.0283495 * 9.80665      # 2.5 oz-force = 0.695 N
DIRECTION = np.array([1.0, 0.0, 0.0])
ONSET_SPEED_MPS = 0.002
ONSET_DISPLACEMENT_M = 0.0005
#: k_e the zero-force task tells the design (eq. 20): a hand pushing the finger. With the
#: table's 1e5 N/m the light effective mass along x0 (0.13 kg) would make the open loop
#: faster than any design at 200 Hz (k_f 0, damping capped at 1 / T: a stiffer admittance).
HAND_STIFFNESS_N_PER_M = 1.0e3


@dataclass(frozen=True)
class Config:
    ramp_n_per_s: float = 0.5
    max_force_n: float = 8.0
    stop_displacement_m: float = 0.005
    runs: Tuple[Tuple[str, bool], ...] = (('no_stiction', False), ('stiction', True))


QUICK = Config(ramp_n_per_s=1.0, max_force_n=6.0, stop_displacement_m=0.002)


def push_until_moving(ctx, session, cfg: Config) -> Tuple:
    """Hold zero force along DIRECTION, ramp the push; return (pushes, t_ramp, p_rest)."""
    p0, R0 = session.tip_pose()
    spec = force_spec(0.0, DIRECTION, p0, R0, mode='contact', sigma_f=(1, 1, 0))
    session.send(tasks.with_design(spec, {'environment_stiffness': HAND_STIFFNESS_N_PER_M}))
    session.run_for(0.3)
    p_rest, _ = session.tip_pose()
    pushes: List[Tuple[float, float]] = []
    t_ramp = session.sim_time

    def ramp(t: float) -> None:
        force = min(cfg.max_force_n, cfg.ramp_n_per_s * max(0.0, t - t_ramp))
        session.push(force * DIRECTION)
        pushes.append((t, force))

    def moved() -> bool:
        p, _ = session.tip_pose()
        return float((p - p_rest) @ DIRECTION) > cfg.stop_displacement_m

    session.push(np.zeros(3))
    pushes.append((t_ramp, 0.0))
    limit = cfg.max_force_n / cfg.ramp_n_per_s + 1.0
    try:
        session.run_until(moved, f'tip moved {cfg.stop_displacement_m} m', action=ramp,
                          max_sim_s=limit)
    except TimeoutError:
        ctx.progress(f'no motion up to {cfg.max_force_n:g} N')
    session.push(np.zeros(3))
    session.run_for(0.05)
    return pushes, t_ramp, p_rest


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    ctx.result.parameters.update({'direction': DIRECTION.tolist(),
                                  'environment_stiffness': HAND_STIFFNESS_N_PER_M,
                                  'ramp_n_per_s': cfg.ramp_n_per_s,
                                  'onset_speed_mps': ONSET_SPEED_MPS,
                                  'onset_displacement_m': ONSET_DISPLACEMENT_M})
    r = ctx.result
    for label, stiction in cfg.runs:
        # The push ramp is published from here: pace lockstep by this process.
        with ctx.session(label, {'puma_sim': {'joint_friction': stiction}},
                         pace=True) as session:
            ctx.progress(f'{label}: zero force along +x0, push growing at '
                         f'{cfg.ramp_n_per_s:g} N/s')
            pushes, t_ramp, p_rest = push_until_moving(ctx, session, cfg)
            # the gains and the mass of the dynamics node's last update before the push
            # (a recorded tick: the same in every run of a lockstep graph)
            ramp_coefficients = latest_at(session.messages('/dynamics/coefficients'),
                                          int(round(t_ramp * 1e9)))
            gains = gains_in_force(ramp_coefficients, DIRECTION)
            m_x = effective_mass(lambda0_inverse(ramp_coefficients), DIRECTION)
            r.parameters[f'{label}_gains'] = gains
            t, q, qd = session.joint_series()
            ts, ws = session.wrench_series('/force_sensor/wrench')
        kin = tasks.controller_model()
        # the push as the finger sensor measures it (it acts beyond the load cells): the
        # tip applies -push to whatever pushes it
        sensed_push = -(ws[:, :3] @ DIRECTION)
        positions = np.array([kin.contact_pose(qi)[0] for qi in q])
        speed = np.array([float((kin.compute(qi).J0 @ vi)[:3] @ DIRECTION)
                          for qi, vi in zip(q, qd)])
        displacement = (positions - p_rest) @ DIRECTION
        push_t = np.array([p[0] for p in pushes])
        push_f = np.array([p[1] for p in pushes])
        after = window(t, t_ramp, np.inf)
        t_speed = crossing_time(t[after], speed[after], ONSET_SPEED_MPS)
        t_disp = crossing_time(t[after], displacement[after], ONSET_DISPLACEMENT_M)
        onset_force = None if t_speed is None else value_at(t_speed, ts, sensed_push)
        disp_force = None if t_disp is None else value_at(t_disp, ts, sensed_push)
        commanded_at_onset = None if t_speed is None else value_at(t_speed, push_t, push_f)
        admittance = (1.0 + gains['k_f']) / (m_x * gains['k_vf'])
        prefix = f'{label}_'
        if stiction:
            r.add(prefix + 'breakaway_force_n', onset_force, PAPER_BREAKAWAY_N,
                  note='push at which the tip first moves at 2 mm/s; joint friction of '
                  'urdf/puma560.yaml (paper: "largely due to the effects of joint stiction")')
        else:
            r.add(prefix + 'breakaway_force_n', onset_force, PAPER_BREAKAWAY_N,
                  ('<', 0.05), note='push at which the tip first moves at 2 mm/s')
            r.add(prefix + 'predicted_onset_force_n', ONSET_SPEED_MPS / admittance,
                  note="the proportional loop's: 2 mm/s / admittance (1 + k_f) / (m k_vf) "
                  f'(the force integral moves the onset earlier), m = {m_x:.3g} kg along '
                  f'x0, designed k_f {gains["k_f"]:.3g}, k_vf {gains["k_vf"]:.3g} 1/s')
        r.add(prefix + 'force_at_0.5mm_n', disp_force, table=False)
        r.add(prefix + 'published_push_at_onset_n', commanded_at_onset, table=False)
        r.add(prefix + 'admittance_mps_per_n', admittance, table=False)
        r.series[label] = {'t': t - t_ramp, 'displacement': displacement, 'speed': speed,
                           'push_t': push_t - t_ramp, 'push_f': push_f,
                           'sensed_t': ts - t_ramp, 'sensed_push': sensed_push,
                           't_onset': None if t_speed is None else t_speed - t_ramp}
    plot(ctx, r.series, cfg)


def plot(ctx, series, cfg: Config) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(2, len(series), figsize=(6.5 * len(series), 6), squeeze=False)
    for col, (label, s) in enumerate(series.items()):
        ax = axes[0, col]
        ax.step(s['push_t'], s['push_f'], where='post', label='push published along +x0')
        ax.plot(s['sensed_t'], s['sensed_push'], lw=1, label='push as the finger sensor '
                'measures it')
        if s['t_onset'] is not None:
            ax.axvline(s['t_onset'], color='r', lw=0.8, ls='--', label='motion (2 mm/s)')
        ax.set_title(f'{label}: zero force along x0')
        ax.set_ylabel('N')
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        ax = axes[1, col]
        ax.plot(s['t'], s['displacement'] * 1e3, label='tip displacement, mm')
        ax.plot(s['t'], s['speed'] * 1e3, label='tip speed, mm/s')
        if s['t_onset'] is not None:
            ax.axvline(s['t_onset'], color='r', lw=0.8, ls='--')
        ax.set_xlim(-0.1, max(s['push_t'][-1], 0.1))
        ax.set_xlabel('time since the push started, s')
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    save(fig, ctx.plot_path('push'))
