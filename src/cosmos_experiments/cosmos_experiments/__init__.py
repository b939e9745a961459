"""
The paper's experiments (section 6) and the issue's extensions, on the five-node graph.

One module per experiment, each with NAME, TITLE and run(ctx) (see runner.py); shared code:
runner (graph sessions, results), tasks (task specifications a user sends), design (gains,
start configurations), metrics (pure numpy), recording (MCAP of every topic), report
(table, summary.json, plots).
"""

import importlib

#: Run order of `scripts/demo` (cheap and paper-first).
NAMES = ('zero_force', 'impact', 'sliding', 'step_response', 'task_frame', 'stiffness_sweep',
         'dynamics_rate', 'contact_loss', 'gain_change', 'oscillation', 'surface_scan')


def load(name: str):
    """Return the module of experiment ``name``; ValueError naming the known ones."""
    if name not in NAMES:
        raise ValueError(f'unknown experiment {name!r}; known: {", ".join(NAMES)}')
    return importlib.import_module(f'cosmos_experiments.{name}')
