"""
The project's import graph, read from the source without ROS: no circle, no import upward.

Every module of every package (src/<package>/<package>/**.py) is parsed with ast; each of
its imports, at module level or inside a function, is an arrow to the most specific
project module it names (`from a.b import c` names a.b.c when that is a module, else a.b).
An import inside a function hides a circle from Python but not from this graph.
"""

import ast
from pathlib import Path
import sys
from typing import Dict, List, Optional, Sequence, Set

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The floor each package stands on: a package imports only packages of lower floors.
#: The pure ground (the robot, the control library, the operator's shell), the nodes' glue,
#: the nodes that stand on it, the graph's start-up, and what runs whole graphs.
FLOORS = {
    'cosmos_description': 1, 'cosmos_control': 1, 'cosmos_cli': 1,
    'cosmos_nodes': 2,
    'puma_sim': 3, 'cosmos_commander': 3,
    'cosmos_bringup': 4,
    'cosmos_experiments': 5, 'cosmos_benchmark': 5,
}
#: What the control library may import besides the standard library: numpy and Pinocchio,
#: itself and the robot's description (no rclpy, no message types, no other package).
CONTROL_LIBRARY_IMPORTS = ('numpy', 'pinocchio', 'cosmos_control', 'cosmos_description')


def project_modules(root: Path = ROOT) -> Dict[str, Path]:
    """Return {dotted module name: file} of every package's modules under root/src."""
    out = {}
    for init in sorted(root.glob('src/*/*/__init__.py')):
        package = init.parent
        if package.name != package.parent.name:
            continue
        for path in sorted(package.rglob('*.py')):
            parts = list(path.relative_to(package.parent).with_suffix('').parts)
            if parts[-1] == '__init__':
                parts.pop()
            out['.'.join(parts)] = path
    return out


def imported_names(module: str, path: Path) -> List[str]:
    """Return the dotted names every import statement of the module names (all levels)."""
    names = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split('.') if path.name == '__init__.py' \
                    else module.split('.')[:-1]
                base = base[:len(base) - (node.level - 1)]
                prefix = '.'.join(base + ([node.module] if node.module else []))
            else:
                prefix = node.module
            names += [f'{prefix}.{a.name}' for a in node.names] or [prefix]
    return names


def resolve(name: str, modules: Sequence[str]) -> Optional[str]:
    """Return the longest project module that is ``name`` or a prefix of it, else None."""
    parts = name.split('.')
    for end in range(len(parts), 0, -1):
        candidate = '.'.join(parts[:end])
        if candidate in modules:
            return candidate
    return None


def import_graph(modules: Dict[str, Path]) -> Dict[str, Set[str]]:
    """Return {module: project modules it imports} (an arrow to itself is dropped)."""
    graph = {}
    for module, path in modules.items():
        targets = {resolve(n, modules) for n in imported_names(module, path)}
        graph[module] = {t for t in targets if t is not None and t != module}
    return graph


def find_cycle(graph: Dict[str, Set[str]]) -> Optional[List[str]]:
    """Return one circle as [a, b, ..., a] (each imports the next), or None."""
    state: Dict[str, int] = {}     # 1: on the current path, 2: done
    path: List[str] = []

    def visit(node: str) -> Optional[List[str]]:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state:
            found = visit(start)
            if found:
                return found
    return None


def package_of(module: str) -> str:
    return module.split('.')[0]


def test_the_tree_is_read():
    modules = project_modules()
    assert set(FLOORS) == {package_of(m) for m in modules}, (
        'a package without a floor (or a floor without a package): '
        f'{sorted(set(FLOORS) ^ {package_of(m) for m in modules})}')
    graph = import_graph(modules)
    assert 'cosmos_bringup.hosts' in graph['cosmos_bringup.graph']
    assert 'cosmos_bringup.executables' in graph['cosmos_bringup.container']


def test_no_import_circle():
    cycle = find_cycle(import_graph(project_modules()))
    assert cycle is None, 'import circle: ' + ' -> '.join(cycle)


def test_no_import_upward():
    """A package imports only packages on lower floors (FLOORS), at any level."""
    upward = sorted(
        f'{module} -> {target}'
        for module, targets in import_graph(project_modules()).items() for target in targets
        if package_of(target) != package_of(module)
        and FLOORS[package_of(target)] >= FLOORS[package_of(module)])
    assert not upward, 'imports upward or sideways across the floors:\n' + '\n'.join(upward)


def test_control_library_is_pure():
    """cosmos_control: the standard library, CONTROL_LIBRARY_IMPORTS, nothing else."""
    bad = sorted(
        f'{module}: {name}'
        for module, path in project_modules().items() if package_of(module) == 'cosmos_control'
        for name in imported_names(module, path)
        if package_of(name) not in sys.stdlib_module_names
        and package_of(name) not in CONTROL_LIBRARY_IMPORTS)
    assert not bad, 'the control library imports beyond numpy and Pinocchio:\n' + '\n'.join(
        bad)


@pytest.mark.parametrize('extra', ['function', 'module'])
def test_a_circle_is_found(tmp_path, extra):
    """A circle made on purpose (at either level) in a copy of a tree is named."""
    for package, body in (
            ('low', 'import os\n\n\ndef f():\n    import high.top  # noqa\n'
             if extra == 'function' else 'from high import top\n'),
            ('high', '')):
        directory = tmp_path / 'src' / package / package
        directory.mkdir(parents=True)
        (directory / '__init__.py').write_text('')
        (directory / ('base.py' if package == 'low' else 'top.py')).write_text(
            body if package == 'low' else 'from low.base import os\n')
    cycle = find_cycle(import_graph(project_modules(tmp_path)))
    assert cycle is not None and set(cycle) == {'low.base', 'high.top'}, cycle


if __name__ == '__main__':
    sys.exit(pytest.main([__file__, '-q']))
