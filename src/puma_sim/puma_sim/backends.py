"""
The plants by engine name: which module and class a ``backend`` names, and making one.

Each plant module imports its own physics engine (puma_sim.simulation: pybullet,
puma_sim.mujoco_plant: mujoco), an optional heavy dependency: only the module of the backend
asked for is imported (importlib, in ``plant_class``), so a machine with one engine runs
that one's plant. Pure (no ROS).
"""

from __future__ import annotations

import importlib
from typing import Optional

from puma_sim.config import SimulationConfig

#: backend name -> (module, class) of its plant, the default first
BACKENDS = {
    'pybullet': ('puma_sim.simulation', 'PumaSimulation'),
    'mujoco': ('puma_sim.mujoco_plant', 'MujocoSimulation'),
}


def plant_class(backend: str) -> type:
    """Return the plant class of ``backend``; ValueError naming it and the known ones."""
    if backend not in BACKENDS:
        raise ValueError(f'backend = {backend!r}: must be one of {", ".join(BACKENDS)}')
    module, name = BACKENDS[backend]
    # The engine is loaded here, when its plant is asked for (module docstring).
    return getattr(importlib.import_module(module), name)


def make_plant(backend: str, config: Optional[SimulationConfig] = None):
    """Return the plant of ``backend`` ('pybullet' or 'mujoco') built from ``config``."""
    return plant_class(backend)(config)
