"""
The parameter reference (cosmos_bringup.parameter_reference) and the tables it renders.

No ROS: the tables are read, no node is constructed. Every page's generated section must
equal the rendering of its node's table (a table changed without running the generator
fails here); every parameter has a description and a check that states its limit, and the
limit printed is the check's: a value at a range's limit is accepted, one just outside
refused; a list of the printed length accepted, one longer or shorter refused.
"""

from __future__ import annotations

import math
import re

from conftest import REPO
from cosmos_bringup import parameter_reference as reference
from cosmos_description import load_robot
from cosmos_nodes.parameters import Check, FiniteList
import pytest

DOCS = f'{REPO}/docs'
TABLES = reference.tables()
#: (executable, spec) of every parameter of every node, for its table's robot.
SPECS = [(name, spec) for name, table in TABLES.items()
         for spec in table.specs(load_robot(table.robot))]
IDS = [f'{name}:{spec.name}' for name, spec in SPECS]

#: '> 0', '>= 0.5', '[1, 1000]', '[0.0, 10.0]': the limits a range prints.
BELOW = re.compile(r'^(>=?) (-?[0-9.e+-]+)$')
INTERVAL = re.compile(r'^\[(-?[0-9.e+-]+), (-?[0-9.e+-]+)\]$')


@pytest.mark.parametrize('executable', reference.EXECUTABLES)
def test_every_page_has_its_tables_rendering(executable):
    """docs/nodes/<executable>.md between the markers is the table's rendering."""
    section = reference.page_section(DOCS, executable)
    assert section == reference.render(TABLES[executable]), (
        f'docs/nodes/{executable}.md is out of date: run {reference.COMMAND}')


def test_every_executable_of_the_graph_has_a_table():
    assert set(TABLES) == set(reference.EXECUTABLES)
    for name, table in TABLES.items():
        names = [spec.name for spec in table.specs(load_robot(table.robot))]
        assert len(names) == len(set(names)), f'{name}: a parameter declared twice'
        assert names[:5] == ['robot', 'servo_rate_hz', 'dynamics_rate_hz', 'lockstep',
                             'realtime_priority'], name


@pytest.mark.parametrize('executable, spec', SPECS, ids=IDS)
def test_every_parameter_has_a_description_and_a_check_stating_its_limit(executable, spec):
    assert spec.description.strip(), spec.name
    assert isinstance(spec.check, Check) and spec.check.limit, (spec.name, spec.check)
    assert spec.check(spec.default) is None, (spec.name, spec.default, spec.check(spec.default))


def _step(limit: float) -> float:
    """Return a step just beyond ``limit`` that floating point still tells apart."""
    return max(abs(limit), 1.0) * 1e-9


def _values_of(text: str):
    return int(text) if re.fullmatch(r'-?[0-9]+', text) else float(text)


RANGES = [(name, spec) for name, spec in SPECS
          if BELOW.match(spec.check.limit) or INTERVAL.match(spec.check.limit)]


@pytest.mark.parametrize('executable, spec', RANGES,
                         ids=[f'{name}:{spec.name}' for name, spec in RANGES])
def test_a_printed_range_is_the_checks_range(executable, spec):
    """At the printed limit accepted (unless it is open), just beyond it refused."""
    limit = spec.check.limit
    below = BELOW.match(limit)
    if below:
        sign, lo = below.group(1), _values_of(below.group(2))
        lows, highs = [lo], []
        closed = {lo: sign == '>='}
    else:
        lo, hi = (_values_of(v) for v in INTERVAL.match(limit).groups())
        lows, highs = [lo], [hi]
        closed = {lo: True, hi: True}
    integer = isinstance(spec.default, int) and not isinstance(spec.default, bool)
    for bound in lows + highs:
        at = int(bound) if integer else float(bound)
        problem = spec.check(at)
        assert (problem is None) == closed[bound], (spec.name, limit, at, problem)
    for lo in lows:
        outside = lo - 1 if integer else lo - _step(lo)
        assert spec.check(outside) is not None, (spec.name, limit, outside)
        if not closed[lo]:
            inside = lo + 1 if integer else lo + _step(lo)
            assert spec.check(inside) is None, (spec.name, limit, inside)
    for hi in highs:
        outside = hi + 1 if integer else hi + _step(hi)
        assert spec.check(outside) is not None, (spec.name, limit, outside)
    assert spec.check(math.nan) is not None, spec.name


LISTS = [(name, spec) for name, spec in SPECS if re.match(r'^\d+ ', spec.check.limit)]


@pytest.mark.parametrize('executable, spec', LISTS,
                         ids=[f'{name}:{spec.name}' for name, spec in LISTS])
def test_a_printed_length_is_the_checks_length(executable, spec):
    """A list of the printed length (the default's) is accepted, one more or less refused."""
    length = int(spec.check.limit.split()[0])
    default = [float(v) for v in spec.default]
    assert len(default) == length, (spec.name, spec.check.limit)
    assert spec.check(default) is None
    assert spec.check(default[:-1]) is not None, spec.name
    assert spec.check(default + [default[-1]]) is not None, spec.name
    if isinstance(spec.check, FiniteList) or 'finite' in spec.check.limit:
        assert spec.check(default[:-1] + [math.inf]) is not None, spec.name


@pytest.mark.parametrize('executable, spec', [(n, s) for n, s in SPECS
                                              if s.check.limit == 'true, false'])
def test_a_switch_takes_true_and_false_only(executable, spec):
    assert spec.check(True) is None and spec.check(False) is None
    assert spec.check('yes') is not None, spec.name


def test_the_rendering_gives_every_parameter_its_default_limit_and_flag():
    table = TABLES['dynamics']
    text = reference.render(table)
    rows = {line.split(' | ')[0].strip('| `'): line.split(' | ')
            for line in text.splitlines() if line.startswith('| `')}
    assert rows['k_f'][1:4] == ['`3.0`', '>= 0', 'no'], rows['k_f']
    assert rows['kp_position'][1:3] == ['`400.0`', '> 0'], rows['kp_position']
    assert rows['realtime_priority'][1:4] == ['`0`', '[0, 98]', 'yes']
    assert rows['force_gains'][2] == 'designed, fixed'
    # a robot's fact names it; a path of this machine is not part of the reference
    assert rows['finger_stiffness'][1] == "the robot's k_s (puma560: `50000.0`)"
    assert rows['urdf_path'][1] == "the robot's URDF" and REPO not in text
    # a '|' of a description does not end its cell
    assert rows['max_force_n'][4] == 'Largest \\|force\\| of a task wrench_d, N. |'


def test_a_missing_page_or_marker_is_an_error_naming_the_page(tmp_path):
    with pytest.raises(reference.PageError, match='dynamics.md: no such reference page'):
        reference.page_section(str(tmp_path), 'dynamics')
    (tmp_path / 'nodes').mkdir()
    page = tmp_path / 'nodes' / 'dynamics.md'
    page.write_text(f'# dynamics\n\n{reference.BEGIN}\n')
    with pytest.raises(reference.PageError, match='dynamics.md: expected one line'):
        reference.write(str(tmp_path), ['dynamics'])
    assert page.read_text() == f'# dynamics\n\n{reference.BEGIN}\n'     # nothing written


def test_write_fills_the_section_only_and_check_then_passes(tmp_path, capsys):
    (tmp_path / 'nodes').mkdir()
    for name in reference.EXECUTABLES:
        (tmp_path / 'nodes' / f'{name}.md').write_text(
            f'# {name}\n\nBy hand.\n\n{reference.BEGIN}\nold\n{reference.END}\n\nAfter.\n')
    docs = str(tmp_path)
    assert reference.main(['--check', '--docs', docs]) == 1
    err = capsys.readouterr().err
    assert all(f'{name}.md: the parameter section is out of date' in err
               for name in reference.EXECUTABLES), err
    assert reference.main(['--docs', docs]) == 0
    assert reference.main(['--check', '--docs', docs]) == 0
    text = (tmp_path / 'nodes' / 'force_sensor.md').read_text()
    assert text.startswith('# force_sensor\n\nBy hand.\n\n' + reference.BEGIN + '\n')
    assert text.endswith(f'\n{reference.END}\n\nAfter.\n') and '\nold\n' not in text
    assert reference.page_section(docs, 'force_sensor') == reference.render(
        TABLES['force_sensor'])
    assert reference.write(docs) == []        # up to date: nothing written again
    missing = tmp_path / 'nodes' / 'puma_sim.md'
    missing.unlink()
    assert reference.main(['--check', '--docs', docs]) == 2
    assert 'puma_sim.md: no such reference page' in capsys.readouterr().err
