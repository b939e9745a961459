"""
surface_scan: follow paths on the table and across the incline pressing 5 N (the commander).

Not in the paper's section 6: what its users ask for most (follow a planned path with position
control in the plane and force control along the normal; Omega and Omega_tilde along a
path). Through the task commander (cosmos_nodes.commander_node), as a user drives it
(cosmos_commander.commander_client, what `scripts/task_spec wrench|path` send): a
geometry_msgs/WrenchStamped of 5 N into the surface, then a nav_msgs/Path; the commander
interpolates within its speed and acceleration limits (corner blends of blend_radius_m,
cosmos_control.path) at its speed_mps (5 cm/s) and streams moving references on /task_spec.

Paths (R0, finger down, from 1 cm above the surface):
- circle: radius 5 cm, 72 poses, starting and ending on the circle's +x point;
- zigzag: 10 cm along x0 with five 90-degree corners (+-1 cm in y0, teeth 2 cm long);
- incline: 6 cm across the 20-degree incline of config/cosmos.yaml, diagonally (along x0
  and up the slope), pressing 5 N along its normal.

The 1000 Hz set-up (design.FAST_SETUP, config/cosmos_1khz.yaml) in lockstep, the
commander's defaults. Metrics over the path (from its first segment to its end): the
in-plane path error, the distance of the tip from the path through the given poses with
the commander's corner blends (PathInterpolant.distance_to_path, in the plane normal to
the force), RMS and largest, in mm; and the RMS error of the TRUE normal force
(/puma_sim/contact) against 5 N. Targets (the issue's): path RMS <= 1 mm, force RMS <= 0.3 N.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Dict, List, Tuple

from cosmos_commander.commander_client import CommanderClient
from cosmos_commander.metrics import rms
from cosmos_control import inverse_kinematics
from cosmos_control.path import PathLimits, plan_path
from cosmos_experiments import tasks
from cosmos_experiments.design import FAST_SETUP
from cosmos_experiments.report import pyplot, save
from cosmos_experiments.task_frame import incline_geometry
# the commander's defaults (its parameters speed_mps, blend_radius_m)
from cosmos_nodes.commander_node import BLEND_RADIUS_M, SPEED_MPS
import numpy as np

NAME = 'surface_scan'
TITLE = 'Surface scanning: a circle, a zig-zag and a path across the incline at 5 N'
FORCE_N = 5.0
#: Wall time a command's decision may take, s: this process also records every topic of the
#: graph, and on a slow graph (the Panda's) its executor reaches the decision late.
WALL_TIMEOUT_S = 300.0


@dataclass(frozen=True)
class Config:
    paths: Tuple[str, ...] = ('circle', 'zigzag', 'incline')
    circle_radius_m: float = 0.05
    circle_poses: int = 72
    zigzag_length_m: float = 0.10
    incline_length_m: float = 0.06
    setup: object = FAST_SETUP


QUICK = Config(paths=('zigzag',), zigzag_length_m=0.04)


class PathNotFollowed(RuntimeError):
    """The commander did not carry the path out to its end (the safe hold, a refusal)."""


def circle(cfg: Config, start: np.ndarray) -> np.ndarray:
    """Return the circle's poses (N, 3): from ``start``, its +x point, once round."""
    centre = start - np.array([cfg.circle_radius_m, 0.0, 0.0])
    angles = np.linspace(0.0, 2.0 * np.pi, cfg.circle_poses + 1)
    return centre + cfg.circle_radius_m * np.column_stack(
        (np.cos(angles), np.sin(angles), np.zeros_like(angles)))


def zigzag(cfg: Config, start: np.ndarray) -> np.ndarray:
    """Return the zig-zag's poses: teeth 2 cm long, +-1 cm about the line along x0."""
    teeth = int(round(cfg.zigzag_length_m / 0.02))
    x = np.linspace(0.0, cfg.zigzag_length_m, teeth + 1)
    y = np.array([0.0] + [0.01 * (-1) ** k for k in range(teeth - 1)] + [0.0])
    return start + np.column_stack((x, y, np.zeros_like(x)))


def scan(ctx, cfg: Config, name: str) -> Dict[str, object]:
    """One graph: touch with 5 N through the commander, follow the path, measure."""
    q_home, p_home, R_home = tasks.home()
    if name == 'incline':
        top, normal, R_incline = incline_geometry()
        rotation = R_incline @ R_home               # the finger along -normal
        along = np.array([1.0, 0.0, 0.0]) + R_incline[:, 1]
        along /= np.linalg.norm(along)
        start = top - 0.5 * cfg.incline_length_m * along
        q_start = inverse_kinematics(tasks.controller_model(), q_home, start + 0.01 * normal,
                                     rotation).q
        points = start + np.outer(np.linspace(0.0, cfg.incline_length_m, 7), along)
        direction = -normal
    else:
        x0 = p_home[0] + (cfg.circle_radius_m if name == 'circle' else
                          -0.5 * cfg.zigzag_length_m)
        q_start, p, rotation = tasks.start_above_table(0.01, xy=(x0, p_home[1]))
        start = np.array([p[0], p[1], tasks.table_top()])
        points = circle(cfg, start) if name == 'circle' else zigzag(cfg, start)
        direction = tasks.DOWN
    overrides = {'puma_sim': {'initial_q': np.asarray(q_start).tolist()}}
    with ctx.session(f'{cfg.setup.label}_{name}', overrides, params_files=cfg.setup.paths(),
                     commander=True) as session:
        client = CommanderClient(session.obs.node,
                                 lambda s: session.obs.executor.spin_once(timeout_sec=s))
        ctx.progress(f'{name}: press {FORCE_N:g} N through the commander')
        answer = client.wrench(FORCE_N * direction, timeout=WALL_TIMEOUT_S)
        if answer is None or not answer[0]:
            raise RuntimeError(f'{name}: the commander did not take the wrench: {answer}')
        ended = client.wait_idle(120.0)
        if ended is None or not ended.get('last_result', '').endswith('done'):
            raise RuntimeError(f'{name}: no contact: {ended}')
        rotations = [rotation] * len(points)
        ctx.progress(f'{name}: follow {len(points)} poses at {SPEED_MPS:g} m/s')
        answer = client.path(points, rotations, timeout=WALL_TIMEOUT_S)
        if answer is None or not answer[0]:
            raise RuntimeError(f'{name}: the commander refused the path: {answer}')
        ended = client.wait_idle(600.0)
        if ended is None or not ended.get('last_result', '').endswith('done'):
            raise PathNotFollowed(f'{name}: not followed to its end: '
                                  f'{None if ended is None else ended.get("last_result")}')
        t_start, duration = float(ended['start_time_s']), float(ended['duration_s'])
        session.run_for(0.1)
        tc, w = session.wrench_series('/puma_sim/contact')
        tp, positions, _ = session.tip_series()
        ctx.add_late_ticks(session, f'{name}_')
    reference = plan_path(points, rotations, PathLimits(), SPEED_MPS, BLEND_RADIUS_M)
    t_end = t_start + duration
    on_path = (tp >= t_start) & (tp <= t_end)
    in_contact = (tc >= t_start) & (tc <= t_end)
    error = reference.distance_to_path(positions[on_path], normal=direction)
    force = tasks.applied_force(w, direction)
    return {'name': name, 'points': points, 'reference': reference, 'direction': direction,
            'tp': tp[on_path] - t_start, 'positions': positions[on_path], 'error_m': error,
            'tc': tc[in_contact] - t_start, 'force': force[in_contact],
            'duration_s': duration, 'commander': ended}


def run(ctx) -> None:
    cfg = QUICK if ctx.quick else Config()
    if ctx.robot != 'puma560':
        cfg = replace(cfg, paths=tuple(p for p in cfg.paths if p != 'incline'))
    ctx.result.parameters.update({'force_n': FORCE_N, 'speed_mps': SPEED_MPS,
                                  'blend_radius_m': BLEND_RADIUS_M,
                                  'servo_hz': cfg.setup.servo_hz})
    r = ctx.result
    for name in cfg.paths:
        try:
            s = scan(ctx, cfg, name)
        except PathNotFollowed as err:
            # a path that ends in the safe hold misses its targets; the next ones still run
            r.add(f'{name}_path_rms_error_mm', None, target=('<=', 1.0), note=str(err))
            r.add(f'{name}_force_rms_error_n', None, target=('<=', 0.3))
            continue
        r.add(f'{name}_path_rms_error_mm', rms(s['error_m']) * 1e3, target=('<=', 1.0),
              note=f'in-plane distance to the path, {s["reference"].length * 100:.3g} cm in '
              f'{s["duration_s"]:.3g} s at {cfg.setup.servo_hz:g} Hz')
        r.add(f'{name}_path_max_error_mm', float(np.max(s['error_m'])) * 1e3)
        r.add(f'{name}_force_rms_error_n', rms(s['force'] - FORCE_N), target=('<=', 0.3),
              note='true normal force against 5 N along the path')
        r.add(f'{name}_force_max_error_n', float(np.max(np.abs(s['force'] - FORCE_N))))
        r.add(f'{name}_commander_tracking_rms_mm',
              float(s['commander']['tracking_rms_m']) * 1e3, table=False)
        r.series[name] = s
    followed = [r.series[n] for n in cfg.paths if n in r.series]
    if followed:
        plot(ctx, followed)


def plot(ctx, runs: List[Dict[str, object]]) -> None:
    plt = pyplot()
    fig, axes = plt.subplots(2, len(runs), figsize=(5.5 * len(runs), 8), squeeze=False)
    for col, s in enumerate(runs):
        ax = axes[0, col]
        # the path in the plane of the motion: x0 and the in-plane axis across it
        u = s['direction']
        e1 = np.array([1.0, 0.0, 0.0]) - u[0] * u
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(u, e1)
        curve = np.array([s['reference'].sample(t).position for t in
                          np.linspace(0.0, s['reference'].duration, 400)])
        ax.plot(s['points'] @ e1 * 1e3, s['points'] @ e2 * 1e3, 'k.', ms=3, label='poses')
        ax.plot(curve @ e1 * 1e3, curve @ e2 * 1e3, 'k-', lw=0.8, label='path (blended)')
        ax.plot(s['positions'] @ e1 * 1e3, s['positions'] @ e2 * 1e3, lw=1, label='tip')
        ax.set_aspect('equal')
        ax.set_xlabel('mm')
        ax.set_ylabel('mm')
        ax.set_title(f'{s["name"]}: path RMS error {rms(s["error_m"]) * 1e3:.3g} mm')
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
        ax = axes[1, col]
        ax.plot(s['tc'], s['force'], lw=1, label='true normal force')
        ax.axhline(FORCE_N, color='k', lw=0.8, ls='--', label=f'{FORCE_N:g} N')
        ax2 = ax.twinx()
        ax2.plot(s['tp'], s['error_m'] * 1e3, color='tab:red', lw=0.8, label='path error')
        ax2.set_ylabel('path error, mm', color='tab:red')
        ax.set_xlabel('time along the path, s')
        ax.set_ylabel('N')
        ax.legend(fontsize=8, loc='lower left')
        ax.grid(True, alpha=0.3)
    save(fig, ctx.plot_path('paths'))
