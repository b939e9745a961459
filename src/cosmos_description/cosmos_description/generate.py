"""
Write urdf/panda.urdf and urdf/ur5.urdf from example-robot-data's packaged URDFs.

    python -m cosmos_description.generate [--output-dir DIR] [--check]

Each file is the packaged arm (links, joints, inertials, limits, collision and visual geometry
as packaged, meshes by their ``package://example-robot-data/...`` URIs) up to its flange, with
the PUMA's tool of urdf/puma560.urdf (force wrist, finger, three load cells, tip, contact
frame: the same names, masses, inertias and geometry) mounted at the flange, its z along the
flange's outward axis. The Panda loses its hand and fingers, the UR5 the Gazebo and
transmission tags and its ``world`` link. Every ``<dynamics>`` is neutralised (damping and
friction 0, the Panda's non-standard D, K, mu_coulomb, mu_viscous gone): the plant is exactly
the rigid-body model the controller uses. The output is deterministic (no dates, source order
kept, the same text for the same example-robot-data).

It also solves each robot's home pose by inverse kinematics (Pinocchio, load cells locked):
the finger pointing straight down with the PUMA's home orientation (finger x along x0, z
along -z0) and the contact point at the robot's Source.home_position in R0, and prints it,
with the margins to the joint limits and the smallest singular value of the contact
frame's 6 x n Jacobian. The numbers go by hand, rounded to 4 decimals, into
urdf/<robot>.yaml (home_q); test_robots.py
checks them. See docs/robots.md.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
import importlib.metadata
from pathlib import Path
import sys
import tempfile
import textwrap
from typing import Dict, List, Optional, Sequence, Tuple
import xml.etree.ElementTree as ElementTree

import numpy as np
import pinocchio as pin

from . import package_share_dirs, urdf_dir

#: the package whose robots/ the sources are in, as its package:// URIs name it
PACKAGE = 'example-robot-data'
#: m, in R0: the PUMA's home contact point, 5 cm over the table (urdf/puma560.yaml)
PUMA_HOME_POSITION = (0.550, -0.150, 0.300)
#: R0 <- contact frame at home: the PUMA's home orientation (finger x along x0, z down)
HOME_ROTATION = ((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))
#: the tool of urdf/puma560.urdf, in its file order; the first joint is re-parented
TOOL_LINKS = ('wrist_ft_sensor', 'finger', 'finger_cell_x', 'finger_cell_y', 'finger_tip',
              'finger_contact')
TOOL_JOINTS = ('wrist_ft_sensor_joint', 'finger_joint', 'finger_load_cell_x',
               'finger_load_cell_y', 'finger_load_cell_z', 'finger_contact_joint')
LOAD_CELL_JOINTS = ('finger_load_cell_x', 'finger_load_cell_y', 'finger_load_cell_z')
CONTACT_FRAME = 'finger_contact'


@dataclass(frozen=True)
class Source:
    """One generated robot: where its arm comes from and how it is cut."""

    #: the packaged URDF, relative to example-robot-data's share directory
    file: str
    #: the source's license and where it is stated
    source_license: str
    #: the flange link the tool is mounted on (z outward); everything beyond it is removed
    flange: str
    #: further links removed (and the joints that carry them or hang from them)
    drop_links: Tuple[str, ...]
    #: what else was changed, for the header
    notes: Tuple[str, ...]
    #: rad: the inverse kinematics' start and posture (the natural elbow-up pose)
    ik_start: Tuple[float, ...]
    #: m, in R0: the home contact point, 5 cm over the table
    home_position: Tuple[float, float, float] = PUMA_HOME_POSITION


SOURCES: Dict[str, Source] = {
    'panda': Source(
        file='robots/panda_description/urdf/panda.urdf',
        source_license=('Apache-2.0 (robots/panda_description/LICENSE; README.md there: '
                        'upstream https://github.com/frankaemika/franka_ros/tree/'
                        'noetic-devel/franka_description)'),
        flange='panda_link8',
        drop_links=(),
        notes=('panda_link8 (the flange, 0.107 m beyond panda_link7 along its z) is kept; '
               'its massless inertial is as packaged.',),
        ik_start=(0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785),
        # 10 cm nearer the base than the PUMA's home (still 10 cm inside the table's edge):
        # at the PUMA's point the Panda's upper arm stands vertical (joint 2 at 0.06 rad),
        # joints 1 and 3 nearly aligned, and its self-motion turns them against each other
        # with the elbow still (12 mm/rad); here joint 2 leans back (-0.23 rad) and the
        # self-motion swings the elbow (51 mm/rad).
        home_position=(0.450, -0.150, 0.300)),
    'ur5': Source(
        file='robots/ur_description/urdf/ur5_robot.urdf',
        source_license=('BSD (robots/ur_description/README.md; upstream '
                        'https://github.com/ros-industrial/universal_robot/tree/'
                        'kinetic-devel/ur_description)'),
        flange='tool0',
        drop_links=('world',),
        notes=('tool0 (the flange frame of the UR controller, z outward) carries the tool; '
               'ee_link (x outward, with its 1 cm collision box) and base (the UR '
               "controller's base frame) are kept as packaged.",
               'The world link and world_joint (an identity fixed joint above base_link) are '
               'removed: base_link is the root, R0, as for the PUMA.',
               'The gazebo and transmission elements are removed (no geometry, no dynamics).'),
        ik_start=(0.0, -1.2, 1.8, -2.17, -1.5708, 0.0)),
}


def source_dir() -> Optional[Path]:
    """Return example-robot-data's installed share directory, None when not installed."""
    dirs = [d for d in package_share_dirs(PACKAGE) if (d / 'robots').is_dir()]
    return dirs[0] if dirs else None


def source_version(share: Path) -> str:
    """Return example-robot-data's version: its Python distribution's, else its package.xml's."""
    try:
        return importlib.metadata.version(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        pass
    manifest = share / 'package.xml'
    if manifest.is_file():
        version = ElementTree.parse(manifest).getroot().findtext('version')
        if version:
            return version.strip()
    return 'unknown version'


def puma_urdf() -> Path:
    """Return urdf/puma560.urdf (the source of the tool): the source tree's, else installed."""
    # the source tree: <repo>/src/cosmos_description/cosmos_description/generate.py
    path = Path(__file__).resolve().parents[3] / 'urdf' / 'puma560.urdf'
    if path.is_file():
        return path
    return urdf_dir() / 'puma560.urdf'


def _subtree(root: ElementTree.Element, link: str) -> List[str]:
    """Return the links carried by ``link`` (not itself), through any joints."""
    children: Dict[str, List[str]] = {}
    for joint in root.findall('joint'):
        children.setdefault(joint.find('parent').get('link'), []).append(
            joint.find('child').get('link'))
    out, stack = [], list(children.get(link, []))
    while stack:
        name = stack.pop(0)
        out.append(name)
        stack.extend(children.get(name, []))
    return out


def _header(name: str, spec: Source, version: str, removed: Sequence[str],
            was: str) -> str:
    """Return the generated file's header comment (without the comment delimiters)."""
    def bullet(text: str) -> List[str]:
        return textwrap.wrap(text, 88, initial_indent='- ', subsequent_indent='  ',
                             break_long_words=False, break_on_hyphens=False)

    lines = [
        f'{name}.urdf: GENERATED, DO NOT EDIT. Written by',
        '    python -m cosmos_description.generate',
        f'from example-robot-data {version}, file {spec.file}.',
        *textwrap.wrap(f'Source license: {spec.source_license}.', 90, break_long_words=False,
                       break_on_hyphens=False),
        '',
        'Changes to the packaged file:',
        *bullet(f'Removed links, with their joints: {", ".join(removed)}. Removed: the '
                'packaged comments.'),
        *bullet('Every moving joint\'s <dynamics> is neutralised to damping="0.0" '
                f'friction="0.0" (packaged: {was}): no joint damping or friction, so that a '
                'plant loading this file is exactly the rigid-body model of the URDF that the '
                'controller (Pinocchio) also uses. No joint friction model is shipped for this '
                f'arm (urdf/{name}.yaml: friction all zeros).'),
    ]
    for note in spec.notes:
        lines += bullet(note)
    lines += bullet(
        f'Mounted at {spec.flange}: the tool of urdf/puma560.urdf (the same links, joints, '
        'masses, inertias and geometry: force wrist wrist_ft_sensor, finger, load cells '
        'finger_load_cell_x/y/z, tip finger_tip, operational point finger_contact), its '
        f"wrist_ft_sensor_joint at the origin of {spec.flange} (the tool's z along the "
        "flange's outward axis) instead of 0.056 m beyond the PUMA's link6.")
    lines += bullet('Meshes keep their package:// URIs (cosmos_description.plant_urdf '
                    'resolves them to files for PyBullet).')
    lines.append('Units: m, kg, kg m^2, rad, rad/s, N m. See docs/robots.md.')
    for line in lines:
        if '--' in line:
            raise ValueError(f'header line {line!r}: "--" cannot be in an XML comment')
    return '\n'.join('  ' + line if line else '' for line in lines)


def _neutral_dynamics(joint: ElementTree.Element) -> str:
    """Replace the joint's <dynamics> by damping 0, friction 0 (none on a fixed joint)."""
    old = joint.find('dynamics')
    was = ' '.join(f'{k}={v}' for k, v in old.attrib.items()) if old is not None else ''
    was = was or 'no <dynamics>'
    index = list(joint).index(old) if old is not None else len(joint)
    if old is not None:
        joint.remove(old)
    if joint.get('type') != 'fixed':
        dynamics = ElementTree.Element('dynamics', damping='0.0', friction='0.0')
        joint.insert(index, dynamics)
    return was


def generate_urdf(name: str, share: Optional[Path] = None) -> str:
    """
    Return the text of urdf/<name>.urdf (module docstring), from the installed source.

    :raises ValueError: for an unknown robot, a missing source, or a source that does not
        have the expected structure (no flange, a name clash with the tool).
    """
    if name not in SOURCES:
        raise ValueError(f'robot {name!r}: not generated (generated: {sorted(SOURCES)})')
    spec = SOURCES[name]
    share = share or source_dir()
    if share is None:
        raise ValueError(f'{PACKAGE} is not installed (pip install example-robot-data)')
    path = share / spec.file
    if not path.is_file():
        raise ValueError(f'{path}: no such file ({PACKAGE} {source_version(share)})')
    root = ElementTree.parse(path).getroot()
    links = [e.get('name') for e in root.findall('link')]
    if spec.flange not in links:
        raise ValueError(f'{path}: no flange link {spec.flange!r}')
    removed = _subtree(root, spec.flange) + list(spec.drop_links)
    for link in removed:
        if link not in links:
            raise ValueError(f'{path}: no link {link!r} to remove')

    robot = ElementTree.Element('robot', dict(root.attrib))
    packaged: List[str] = []    # the moving joints' packaged <dynamics>, distinct
    for element in root:
        if element.tag == 'link' and element.get('name') not in removed:
            robot.append(element)
        elif element.tag == 'joint':
            ends = {element.find('parent').get('link'), element.find('child').get('link')}
            if not ends & set(removed):
                was = _neutral_dynamics(element)
                if element.get('type') != 'fixed' and was not in packaged:
                    packaged.append(was)
                robot.append(element)
        elif element.tag == 'material':
            robot.append(element)
        # gazebo, transmission and any other element: removed

    puma = ElementTree.parse(puma_urdf()).getroot()
    tool_links = {e.get('name'): e for e in puma.findall('link') if e.get('name') in TOOL_LINKS}
    tool_joints = {e.get('name'): e for e in puma.findall('joint')
                   if e.get('name') in TOOL_JOINTS}
    if set(tool_links) != set(TOOL_LINKS) or set(tool_joints) != set(TOOL_JOINTS):
        raise ValueError(f'{puma_urdf()}: does not have the tool {TOOL_LINKS} {TOOL_JOINTS}')
    names = {e.get('name') for e in robot.findall('link')} | {
        e.get('name') for e in robot.findall('joint')}
    clash = sorted(names & (set(TOOL_LINKS) | set(TOOL_JOINTS)))
    if clash:
        raise ValueError(f'{path}: already has {clash}: cannot mount the tool')
    used = {m.get('name') for link in tool_links.values() for m in link.iter('material')}
    materials = [m for m in puma.findall('material') if m.get('name') in used]
    have = {m.get('name') for m in robot.findall('material')}
    if have & used:
        raise ValueError(f'{path}: already has materials {sorted(have & used)}')
    for i, material in enumerate(materials):
        robot.insert(i, material)
    robot.append(ElementTree.Comment(
        f' The tool of urdf/puma560.urdf, mounted at the flange {spec.flange} '))
    for element in puma:
        if element.tag == 'joint' and element.get('name') == TOOL_JOINTS[0]:
            element.find('parent').set('link', spec.flange)
            element.find('origin').attrib.update({'xyz': '0 0 0', 'rpy': '0 0 0'})
        if element.get('name') in TOOL_LINKS + TOOL_JOINTS and element.tag in ('link', 'joint'):
            robot.append(element)

    ElementTree.indent(robot, space='  ')
    removed_names = removed if removed else ['nothing']
    header = _header(name, spec, source_version(share), removed_names,
                     '; '.join(packaged) or 'none')
    return ('<?xml version="1.0"?>\n<!--\n' + header + '\n-->\n'
            + ElementTree.tostring(robot, encoding='unicode') + '\n')


@dataclass(frozen=True)
class Home:
    """A solved home pose."""

    q: np.ndarray            # rad
    position: np.ndarray     # m, contact point in R0
    rotation: np.ndarray     # R0 <- contact frame
    sigma_min: float         # smallest singular value of the 6 x n contact Jacobian
    margins: np.ndarray      # rad, distance of each joint to its nearer limit


def reduced_model(urdf_path: Path):
    """Return the Pinocchio model of ``urdf_path`` with the load cells locked at 0."""
    full = pin.buildModelFromUrdf(str(urdf_path))
    ids = [full.getJointId(j) for j in LOAD_CELL_JOINTS]
    return pin.buildReducedModel(full, ids, pin.neutral(full))


def contact_pose(model, q: np.ndarray):
    """Return (position, rotation, 6 x n Jacobian LOCAL_WORLD_ALIGNED) of the contact frame."""
    data = model.createData()
    frame = model.getFrameId(CONTACT_FRAME)
    pin.framesForwardKinematics(model, data, q)
    jacobian = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    placement = data.oMf[frame]
    return placement.translation.copy(), placement.rotation.copy(), jacobian


def solve_home(urdf_path: Path, q_start: Sequence[float], home_position: Sequence[float],
               iterations: int = 2000) -> Home:
    """
    Solve the home pose by damped least squares from ``q_start``, kept near it.

    The task is the full pose (home_position, HOME_ROTATION) of the contact frame; a redundant
    arm's null space pulls towards ``q_start`` (the posture) and away from the joint limits.
    """
    model = reduced_model(urdf_path)
    lower, upper = model.lowerPositionLimit.copy(), model.upperPositionLimit.copy()
    mid, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
    posture = np.asarray(q_start, dtype=float)
    q = posture.copy()
    target_p, target_r = np.asarray(home_position, dtype=float), np.asarray(HOME_ROTATION)
    for _ in range(iterations):
        p, r, jacobian = contact_pose(model, q)
        error = np.concatenate([target_p - p, pin.log3(target_r @ r.T)])
        damping = 1e-6
        jjt = jacobian @ jacobian.T + damping * np.eye(6)
        pinv = jacobian.T @ np.linalg.solve(jjt, np.eye(6))
        null = np.eye(model.nv) - pinv @ jacobian
        # posture and limit avoidance: the gradient of |q - posture|^2 + |(q - mid)/half|^4
        pull = -(q - posture) - 2.0 * ((q - mid) / half) ** 3 / half
        step = pinv @ error + null @ (0.1 * pull)
        q = q + np.clip(step, -0.1, 0.1)
        if np.linalg.norm(error) < 1e-12 and np.linalg.norm(null @ pull) < 1e-10:
            break
    p, r, jacobian = contact_pose(model, q)
    sigma = float(np.linalg.svd(jacobian, compute_uv=False)[-1])
    margins = np.minimum(q - lower, upper - q)
    return Home(q, p, r, sigma, margins)


def _write_or_check(path: Path, text: str, check: bool) -> bool:
    """Write ``text`` to ``path`` (or only compare); return whether the file was current."""
    current = path.is_file() and path.read_text() == text
    if not check and not current:
        path.write_text(text)
    return current


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write (or check) urdf/panda.urdf and urdf/ur5.urdf and print the home poses."""
    parser = argparse.ArgumentParser(prog='python -m cosmos_description.generate',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--output-dir', type=Path, default=None,
                        help="where to write (default: the repository's urdf/ directory)")
    parser.add_argument('--check', action='store_true',
                        help='write nothing; exit 1 if a file differs from what it would be')
    args = parser.parse_args(argv)
    share = source_dir()
    if share is None:
        print(f'{PACKAGE} is not installed (pip install example-robot-data)', file=sys.stderr)
        return 2
    out = args.output_dir
    if out is None:
        # the source tree: <repo>/src/cosmos_description/cosmos_description/generate.py
        out = Path(__file__).resolve().parents[3] / 'urdf'
        if not (out / 'puma560.urdf').is_file():
            print(f"{out}: not the repository's urdf/ directory; give --output-dir",
                  file=sys.stderr)
            return 2
    print(f'source: {PACKAGE} {source_version(share)} at {share}')
    stale = []
    np.set_printoptions(precision=6, suppress=True)
    for name, spec in SOURCES.items():
        path = out / f'{name}.urdf'
        text = generate_urdf(name, share)
        current = _write_or_check(path, text, args.check)
        state = 'up to date' if current else ('DIFFERS' if args.check else 'written')
        print(f'{path}: {state}')
        if not current:
            stale.append(path)
        with tempfile.TemporaryDirectory() as scratch:
            urdf = Path(scratch) / f'{name}.urdf'
            urdf.write_text(text)
            home = solve_home(urdf, spec.ik_start, spec.home_position)
        print(f'  home_q: [{", ".join(f"{v:.4f}" for v in home.q)}]')
        print(f'  contact point {home.position} m, z axis {home.rotation[:, 2]}')
        print(f'  smallest singular value of the 6 x {len(home.q)} Jacobian: '
              f'{home.sigma_min:.4f}; joint-limit margins {home.margins} rad')
    return 1 if args.check and stale else 0


if __name__ == '__main__':
    sys.exit(main())
