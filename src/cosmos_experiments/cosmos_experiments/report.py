"""
What a person gets at the end: the table, results/<run>/summary.json, the plots' figure style.

The table has one row per checked metric: experiment, metric, the paper's value where it has
one, this run's value, the target and PASS / FAIL (or '-' when there is no target). A failed
or interrupted experiment gets a row saying so. Pure Python + matplotlib (Agg backend).
"""

from __future__ import annotations

import datetime
import json
import os
from typing import Dict, Iterable, List, Optional, Sequence

COLUMNS = ('experiment', 'metric', 'paper', 'this run', 'target', 'result')


def format_value(value) -> str:
    """Numbers with 4 significant digits, bools as yes/no, None as 'n/a'."""
    if value is None:
        return 'n/a'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value == 0.0:
            return '0'
        if abs(value) >= 1e4 or abs(value) < 1e-3:
            return f'{value:.3e}'
        return f'{value:.4g}'
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(format_value(v) for v in value) + ']'
    return str(value)


def table_rows(results: Iterable) -> List[List[str]]:
    """Rows of the table (strings) from experiment Results."""
    rows = []
    for result in results:
        if result.status != 'ok':
            first = result.error.splitlines()[0] if result.error else ''
            rows.append([result.name, '(experiment)', '', result.status.upper(), '',
                         'FAIL' if result.status == 'error' else '-'])
            if first:
                rows.append(['', first[:90], '', '', '', ''])
        for check in result.checks:
            verdict = '-' if check.passed is None else ('PASS' if check.passed else 'FAIL')
            target = '' if check.target is None else f'{check.target[0]} ' \
                f'{format_value(check.target[1])}'
            rows.append([result.name, check.metric, format_value(check.paper)
                         if check.paper is not None else '', format_value(check.value),
                         target, verdict])
    return rows


def format_table(rows: Sequence[Sequence[str]], columns: Sequence[str] = COLUMNS) -> str:
    """Plain-text table with aligned columns."""
    widths = [len(c) for c in columns]
    for row in rows:
        widths = [max(w, len(cell)) for w, cell in zip(widths, row)]
    line = '  '.join('-' * w for w in widths)
    out = ['  '.join(c.ljust(w) for c, w in zip(columns, widths)), line]
    previous = None
    for row in rows:
        cells = list(row)
        if cells[0] == previous:
            cells[0] = ''
        elif cells[0]:
            previous = cells[0]
        out.append('  '.join(c.ljust(w) for c, w in zip(cells, widths)).rstrip())
    return '\n'.join(out)


def notes(results: Iterable) -> List[str]:
    """Return the notes of the checks, one line each: 'experiment.metric: note'."""
    out = []
    for result in results:
        for check in result.checks:
            if check.note:
                out.append(f'{result.name}.{check.metric}: {check.note}')
    return out


def summary(results: Iterable, run: str, wall_time_s: float, args: Optional[Dict] = None
            ) -> Dict:
    """Return the content of summary.json."""
    results = list(results)
    checks = [c for r in results for c in r.checks if c.passed is not None]
    return {
        'run': run,
        'written_utc': datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec='seconds'),
        'wall_time_s': round(wall_time_s, 3),
        'arguments': args or {},
        'targets_passed': sum(1 for c in checks if c.passed),
        'targets_failed': sum(1 for c in checks if not c.passed),
        'experiments': {r.name: r.as_dict() for r in results},
    }


def write_summary(path: str, content: Dict) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path + '.tmp', 'w') as f:
        json.dump(content, f, indent=2, sort_keys=False, allow_nan=False)
        f.write('\n')
    os.replace(path + '.tmp', path)


def pyplot():
    """matplotlib.pyplot with the non-interactive Agg backend."""
    # here, not at the top: matplotlib is heavy and only the figures need it; the backend is
    # chosen before pyplot is first imported
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt


def save(fig, path: str) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
