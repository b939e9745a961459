"""
The parameter reference: every node's parameter table, rendered into its page in docs/.

Each executable of the graph has a reference page, docs/nodes/<executable>.md; its
parameters are the section between the lines ``BEGIN`` and ``END``, rendered here from the
node's table (cosmos_nodes.parameter_tables, puma_sim.parameters): the name, the default,
the limit the check enforces, whether it is read-only, and the description with its unit.
Nothing else of a page is touched. From the repository's root:

    python -m cosmos_bringup.parameter_reference           # write the sections
    python -m cosmos_bringup.parameter_reference --check   # exit 1 naming a page out of date

A page that is missing, or lacks the two marker lines, is an error naming it (exit 2): the
pages are written by hand, the markers say where the table goes. test_parameter_reference
checks that every section equals the rendering, so a change of a table without running
this fails the tests.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Dict, List, Optional, Sequence

from cosmos_description import load_robot
from cosmos_nodes.parameter_tables import TABLES
from cosmos_nodes.parameters import NodeTable, ParamSpec
from puma_sim.parameters import TABLE as SIMULATOR_TABLE

BEGIN = '<!-- BEGIN GENERATED PARAMETERS -->'
END = '<!-- END GENERATED PARAMETERS -->'
#: The graph's executables with a reference page, in the order of the graph.
EXECUTABLES = ('puma_sim', 'dynamics', 'position_servo', 'orientation_servo', 'posture_servo',
               'force_sensor', 'task_commander')
COMMAND = 'python -m cosmos_bringup.parameter_reference'


class PageError(ValueError):
    """A reference page that is missing or lacks its markers (the message names the page)."""


def tables() -> Dict[str, NodeTable]:
    """Return executable -> its parameter table, for every executable of ``EXECUTABLES``."""
    every = {**TABLES, SIMULATOR_TABLE.executable: SIMULATOR_TABLE}
    return {name: every[name] for name in EXECUTABLES}


def format_value(value) -> str:
    """Return a default as a parameters file (YAML) writes it: true, 0.05, [0.0, 1.0], text."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(format_value(v) for v in value) + ']'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _cell(text: str) -> str:
    """Return ``text`` fit for a markdown table cell (a '|' would end the cell)."""
    return text.replace('|', '\\|')


def format_default(spec: ParamSpec, robot: str) -> str:
    """Return the default's cell: the value, or what it is for a robot's fact."""
    value = f'`{format_value(spec.default)}`'
    if spec.shown_default is None:
        return value
    if isinstance(spec.default, str) and os.path.isabs(spec.default):
        return spec.shown_default        # a path of this machine: not part of the reference
    return f'{spec.shown_default} ({robot}: {value})'


def format_limit(spec: ParamSpec) -> str:
    """Return the limit the check enforces, as the check states it (empty: no check)."""
    return getattr(spec.check, 'limit', '') if spec.check is not None else ''


def render(table: NodeTable) -> str:
    """Return the generated section of ``table``'s page (the lines between the markers)."""
    specs = table.specs(load_robot(table.robot))
    lines = [
        f'<!-- generated from the parameter table by `{COMMAND}`: do not edit here -->',
        '',
        f"A default that is the robot's fact names it and gives {table.robot}'s "
        f'(`robot:={table.robot}`); the limit is what the node checks at start-up and on '
        'every change.',
        '',
        '| Parameter | Default | Limit | Read-only | Description |',
        '|---|---|---|---|---|',
    ]
    for spec in specs:
        lines.append(f'| `{spec.name}` | {_cell(format_default(spec, table.robot))} | '
                     f'{_cell(format_limit(spec))} | {"yes" if spec.read_only else "no"} | '
                     f'{_cell(spec.description)} |')
    return '\n'.join(lines)


def page_path(docs: str, executable: str) -> str:
    """Return the reference page of ``executable`` under ``docs`` (docs/nodes/<name>.md)."""
    return os.path.join(docs, 'nodes', f'{executable}.md')


def split_page(text: str, path: str) -> tuple:
    """Return (before, section, after) of a page; PageError names a missing marker."""
    lines = text.split('\n')
    found = {marker: [i for i, line in enumerate(lines) if line.strip() == marker]
             for marker in (BEGIN, END)}
    for marker, where in found.items():
        if len(where) != 1:
            raise PageError(f'{path}: expected one line {marker!r}, found {len(where)}')
    begin, end = found[BEGIN][0], found[END][0]
    if end < begin:
        raise PageError(f'{path}: {END!r} comes before {BEGIN!r}')
    return ('\n'.join(lines[:begin + 1]), '\n'.join(lines[begin + 1:end]),
            '\n'.join(lines[end:]))


def read_page(path: str) -> str:
    """Return a page's text; PageError when it is missing."""
    if not os.path.isfile(path):
        raise PageError(f'{path}: no such reference page (a page with the lines {BEGIN!r} '
                        f'and {END!r} is needed)')
    with open(path, encoding='utf-8') as f:
        return f.read()


def page_section(docs: str, executable: str) -> str:
    """Return the generated section of ``executable``'s page as it is in ``docs``."""
    path = page_path(docs, executable)
    return split_page(read_page(path), path)[1]


def out_of_date(docs: str, executables: Sequence[str] = EXECUTABLES) -> List[str]:
    """Return the pages whose section differs from the rendering of their table."""
    every = tables()
    return [page_path(docs, name) for name in executables
            if page_section(docs, name) != render(every[name])]


def write(docs: str, executables: Sequence[str] = EXECUTABLES) -> List[str]:
    """Write every page's section; return the pages changed. Checks every page first."""
    every = tables()
    pages = {}
    for name in executables:
        path = page_path(docs, name)
        before, section, after = split_page(read_page(path), path)
        rendered = render(every[name])
        if section != rendered:
            pages[path] = f'{before}\n{rendered}\n{after}'
    for path, text in pages.items():
        with open(path, 'w', encoding='utf-8') as f:
            f.write(text)
    return list(pages)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the generator (module docstring); return the exit status."""
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split('\n\n')[0])
    parser.add_argument('--check', action='store_true',
                        help='change nothing; exit 1 naming each page out of date')
    parser.add_argument('--docs', default='docs',
                        help='the docs directory (default: docs, run from the repository)')
    args = parser.parse_args(argv)
    try:
        if args.check:
            stale = out_of_date(args.docs)
            for path in stale:
                print(f'{path}: the parameter section is out of date; run {COMMAND}',
                      file=sys.stderr)
            return 1 if stale else 0
        for path in write(args.docs):
            print(f'{path}: parameters written')
    except PageError as err:
        print(f'error: {err}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
