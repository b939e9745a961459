"""
The two plants are siblings: each runs with the other's physics engine missing.

Each check runs in a fresh interpreter whose import system refuses an engine (a meta-path
finder raising ModuleNotFoundError for 'pybullet' or 'mujoco', as on a machine without it),
builds the other plant through puma_sim.backends, steps it and prints what it saw; the node
and the shared modules import with both engines refused.
"""

import json
import subprocess
import sys
import textwrap

from puma_sim.backends import BACKENDS, plant_class
import pytest

BLOCKER = textwrap.dedent("""
    import importlib.abc, json, sys

    class Missing(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split('.')[0] in {blocked!r}:
                raise ModuleNotFoundError(f'No module named {{name!r}} (blocked)', name=name)
            return None

    sys.meta_path.insert(0, Missing())
""")


def run_without(blocked: tuple, body: str) -> dict:
    """Run ``body`` with the modules ``blocked`` unimportable; return the JSON it prints last."""
    code = BLOCKER.format(blocked=blocked) + textwrap.dedent(body)
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


STEP = """
    import numpy as np
    from puma_sim.backends import make_plant
    from puma_sim.config import SimulationConfig
    sim = make_plant({backend!r}, SimulationConfig(environment={{}}))
    q0 = sim.joint_state()[0]
    sim.step(np.zeros(6))           # no torque: gravity pulls the arm
    moved = float(np.abs(sim.joint_state()[0] - q0).max())
    sim.close()
    print(json.dumps({{'modules': sorted(m for m in ('pybullet', 'mujoco')
                                         if m in sys.modules),
                      'moved': moved, 'time': sim.time}}))
"""


@pytest.mark.parametrize('backend, blocked', [('mujoco', ('pybullet',)),
                                              ('pybullet', ('mujoco',))])
def test_each_plant_runs_without_the_other_engine(backend, blocked):
    seen = run_without(blocked, STEP.format(backend=backend))
    assert seen['modules'] == [backend]
    assert seen['time'] == 0.005
    assert seen['moved'] > 0.0          # it simulated: the unheld arm fell for 5 ms


def test_the_blocker_blocks():
    """The check above could fail: with its own engine blocked a plant does not load."""
    code = BLOCKER.format(blocked=('mujoco',)) + 'import puma_sim.mujoco_plant\n'
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode != 0 and "No module named 'mujoco'" in done.stderr


def test_the_node_and_the_shared_modules_import_no_engine():
    seen = run_without(('pybullet', 'mujoco'), """
        import puma_sim.assembly, puma_sim.backends, puma_sim.config, puma_sim.drive
        import puma_sim.pacing, puma_sim.plant, puma_sim.puma_sim_node
        print(json.dumps({'modules': [m for m in ('pybullet', 'mujoco') if m in sys.modules]}))
    """)
    assert seen['modules'] == []


def test_plant_class_names_the_backends():
    assert [plant_class(b).__name__ for b in BACKENDS] == ['PumaSimulation',
                                                           'MujocoSimulation']
    with pytest.raises(ValueError, match=r"backend = 'bullet': must be one of pybullet, mujoco"):
        plant_class('bullet')
