"""
Measure the simulation's speed: control steps and physics steps per second.

Run: python -m puma_sim.benchmark [seconds-of-simulated-time]. Reports each case next to
PyBullet's bare stepSimulation() on the same model, so the numbers are read as ratios
(machines are shared and noisy; see shared/ENVIRONMENT.md).
"""

import sys
import time

import numpy as np
from puma_sim.simulation import PumaSimulation, SimulationConfig
import pybullet as p


def _rate(fn, n: int) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return n / (time.perf_counter() - t0)


def run(sim_seconds: float = 2.0) -> list:
    """Return rows (case, control steps/s, physics steps/s, realtime factor)."""
    rows = []
    table = {'table': {'center': [0.55, -0.15, 0.0], 'size': [0.4, 0.4, 0.1],
                       'top_height': 0.2999}}       # 0.1 mm under the home tip
    cases = [
        ('free space, gravity held', {'environment': {}}, None),
        ('friction on', {'environment': {}, 'friction_enabled': True}, None),
        ('external push on', {'environment': {}}, [0.0, 0.0, 1.0]),
        ('tip pushed onto a table', {'environment': table}, [0.0, 0.0, -5.0]),
    ]
    for name, kwargs, push in cases:
        sim = PumaSimulation(SimulationConfig(**kwargs))
        if push is not None:
            sim.set_external_force(push)
        # Hold the home pose with its (constant) gravity torque, from PyBullet's RNEA.
        q = list(sim.config.q_home) + [0.0] * 3
        tau = np.array(p.calculateInverseDynamics(sim.robot_id, q, [0.0] * 9, [0.0] * 9,
                                                  physicsClientId=sim.client_id)[:6])
        n = int(round(sim_seconds / sim.control_period))
        rate = _rate(lambda: sim.step(tau), n)
        rows.append((name, rate, rate * sim.substeps, rate * sim.control_period))
        if name.startswith('free space'):
            bare = _rate(lambda: p.stepSimulation(physicsClientId=sim.client_id),
                         n * sim.substeps)
            rows.append(('bare p.stepSimulation()', bare / sim.substeps, bare,
                         bare * sim.physics_dt))
        if name.startswith('tip pushed'):
            assert sim.in_contact(), 'benchmark: the tip left the table'
        sim.close()
    return rows


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    seconds = float(argv[0]) if argv else 2.0
    print(f'{"case":28s} {"control steps/s":>16s} {"physics steps/s":>16s} {"x realtime":>11s}')
    for name, control, physics, realtime in run(seconds):
        print(f'{name:28s} {control:16.0f} {physics:16.0f} {realtime:11.1f}')


if __name__ == '__main__':
    main()
