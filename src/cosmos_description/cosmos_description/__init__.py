"""
The robot the graph controls: its URDF and its robot configuration.

Every layer asks here for the robot: the controller's model (cosmos_control.load_model of
``urdf_path`` with ``load_cell_joints`` locked), the simulator's plant, the nodes' message
checks (``arm_joints``), the experiments' home pose. The URDF states the joints, their
limits (position, velocity, effort), the links' masses and inertias; the robot
configuration (``<name>.yaml`` next to the URDF) states what a URDF cannot: the home pose,
the force sensor's joints, frames and stiffness, and the joint friction. Units SI, angles
in rad; R0 is the URDF's root link (``Robot.root_frame``: base_link for the PUMA 560 and the
UR5, panda_link0 for the Franka Panda).

Files are found in this package's share directory (share/cosmos_description/urdf, the
top-level urdf/ installed), or, without an installed workspace, in the source tree.

The Panda's and the UR5's URDFs (written by ``python -m cosmos_description.generate`` from
example-robot-data) name their meshes by ``package://`` URIs; ``plant_urdf`` gives a
simulator a copy with the meshes resolved to files (docs/robots.md).
"""

from __future__ import annotations

from dataclasses import dataclass
import hashlib
import os
from pathlib import Path
import sysconfig
import tempfile
from typing import Dict, List, Tuple
import xml.etree.ElementTree as ElementTree

import numpy as np
import yaml

DEFAULT_ROBOT = 'puma560'


def urdf_dir() -> Path:
    """Return the directory of the URDFs and robot configurations."""
    try:
        # here: ament_index_python is optional (a source tree without a ROS workspace)
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('cosmos_description')) / 'urdf'
    except (ImportError, LookupError, OSError):
        # OSError: AMENT_PREFIX_PATH unset or empty (no workspace sourced)
        # the source tree: <repo>/src/cosmos_description/cosmos_description/__init__.py
        return Path(__file__).resolve().parents[3] / 'urdf'


@dataclass(frozen=True)
class Robot:
    """
    One robot: its URDF and its configuration (module docstring).

    - ``urdf_path``: the URDF file.
    - ``arm_joints``: the joints the controller moves, in URDF order (the URDF's non-fixed
      joints that are not load cells): the names of every JointState of the graph.
    - ``load_cell_joints``: the finger sensor's prismatic joints.
    - ``home_q`` (n,): rad, the start configuration.
    - ``contact_frame``: the operational point; ``sensor_frames``: source -> frame of its
      raw reading.
    - ``finger_stiffness``: N/m, k_s of each load cell.
    - ``sensor_range``: source -> (force N, moment N m), the largest raw component each
      sensor reads (a reading beyond it is a bad sample).
    - ``friction``: name -> (n,) arrays: breakaway, coulomb_positive, coulomb_negative
      (N m), viscous (N m s/rad).
    - ``rotor_inertia`` (n,): kg m^2, each joint's reflected rotor inertia Jm G^2 (joint
      side), for a plant and a model that carry it as joint armature.
    - ``root_frame``: R0, the URDF's root link (the one link no joint carries): the frame
      the controller's positions and orientations are expressed in.
    """

    name: str
    urdf_path: str
    arm_joints: Tuple[str, ...]
    load_cell_joints: Tuple[str, ...]
    home_q: np.ndarray
    contact_frame: str
    sensor_frames: Dict[str, str]
    finger_stiffness: float
    friction: Dict[str, np.ndarray]
    sensor_range: Dict[str, Tuple[float, float]]
    rotor_inertia: np.ndarray
    root_frame: str


def _moving_joints(urdf_path: Path) -> Tuple[str, ...]:
    """Return the names of the URDF's non-fixed joints, in file order."""
    root = ElementTree.parse(urdf_path).getroot()
    return tuple(j.get('name') for j in root.findall('joint')
                 if j.get('type') not in ('fixed', 'floating', 'planar'))


def _root_link(urdf_path: Path) -> str:
    """Return the name of the URDF's root link: the one link that is no joint's child."""
    root = ElementTree.parse(urdf_path).getroot()
    children = {c.get('link') for j in root.findall('joint') for c in j.findall('child')}
    roots = [link.get('name') for link in root.findall('link')
             if link.get('name') not in children]
    if len(roots) != 1:
        raise ValueError(f'{urdf_path}: root links {roots}: expected one (a tree of links)')
    return roots[0]


def load_robot(name: str = DEFAULT_ROBOT) -> Robot:
    """
    Return the robot ``name`` (its ``<name>.yaml`` and the URDF it names).

    :raises ValueError: naming the file and the field for a missing robot, a missing or
        malformed field, or a load-cell joint the URDF does not have.
    """
    directory = urdf_dir()
    path = directory / f'{name}.yaml'
    if not path.is_file():
        known = sorted(p.stem for p in directory.glob('*.yaml'))
        raise ValueError(f'robot {name!r}: no {path} (robots: {known})')
    with open(path) as f:
        data = yaml.safe_load(f) or {}

    def field(key: str):
        if key not in data:
            raise ValueError(f'{path}: {key}: missing')
        return data[key]

    urdf = directory / str(field('urdf'))
    if not urdf.is_file():
        raise ValueError(f'{path}: urdf = {urdf}: no such file')
    moving = _moving_joints(urdf)
    load_cells = tuple(str(j) for j in field('load_cell_joints'))
    unknown = [j for j in load_cells if j not in moving]
    if unknown:
        raise ValueError(f'{path}: load_cell_joints: {unknown} are not joints of {urdf.name}')
    arm = tuple(j for j in moving if j not in load_cells)
    home = np.asarray(field('home_q'), dtype=float)
    friction = {k: np.asarray(v, dtype=float) for k, v in dict(field('friction')).items()}
    rotors = np.asarray(field('rotor_inertia'), dtype=float)
    arrays = [('home_q', home), ('rotor_inertia', rotors)] + [
        (f'friction.{k}', v) for k, v in friction.items()]
    for key, values in arrays:
        if values.shape != (len(arm),) or not np.isfinite(values).all():
            raise ValueError(f'{path}: {key} = {values.tolist()}: expected {len(arm)} finite '
                             f'numbers (joints {list(arm)})')
    if (rotors < 0.0).any():
        raise ValueError(f'{path}: rotor_inertia = {rotors.tolist()}: must be >= 0 kg m^2')
    for _, values in arrays:
        values.setflags(write=False)
    frames = {str(k): str(v) for k, v in dict(field('sensor_frames')).items()}
    ranges = {}
    for source, limits in dict(field('sensor_range')).items():
        try:
            force, moment = float(limits['force']), float(limits['moment'])
        except (KeyError, TypeError, ValueError):
            raise ValueError(f'{path}: sensor_range.{source} = {limits!r}: expected '
                             '{force: N, moment: N m}') from None
        if not (np.isfinite(force) and force > 0.0 and np.isfinite(moment) and moment >= 0.0):
            raise ValueError(f'{path}: sensor_range.{source} = {limits!r}: force must be > 0 '
                             'and moment >= 0, both finite')
        ranges[str(source)] = (force, moment)
    missing = sorted(set(frames) - set(ranges))
    if missing:
        raise ValueError(f'{path}: sensor_range: no range for the sensors {missing}')
    return Robot(name, str(urdf), arm, load_cells, home, str(field('contact_frame')), frames,
                 float(field('finger_stiffness')), friction, ranges, rotors, _root_link(urdf))


PACKAGE_URI = 'package://'


def package_share_dirs(package: str) -> List[Path]:
    """
    Return the installed share directories of ``package``, the first one searched first.

    The Python environment's cmeel prefix (``<purelib>/cmeel.prefix/share/<package>``, where
    the example-robot-data wheel installs), then each ament prefix of AMENT_PREFIX_PATH
    (``<prefix>/share/<package>``, a ROS package of that name). Only existing directories.
    """
    candidates = [Path(sysconfig.get_paths()['purelib']) / 'cmeel.prefix' / 'share' / package]
    candidates += [Path(prefix) / 'share' / package
                   for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep)
                   if prefix]
    found = []
    for directory in candidates:
        if directory.is_dir() and directory.resolve() not in [d.resolve() for d in found]:
            found.append(directory)
    return found


def resolve_package_uri(uri: str) -> Path:
    """
    Return the file a ``package://<package>/<path>`` URI names (absolute path).

    :raises ValueError: naming the URI and the directories searched when no share directory
        of the package (package_share_dirs) has the file.
    """
    if not uri.startswith(PACKAGE_URI) or '/' not in uri[len(PACKAGE_URI):]:
        raise ValueError(f'{uri!r}: not a package://<package>/<path> URI')
    package, relative = uri[len(PACKAGE_URI):].split('/', 1)
    searched = package_share_dirs(package)
    for directory in searched:
        path = directory / relative
        if path.is_file():
            return path.resolve()
    raise ValueError(f'mesh {uri!r} not found: no {relative!r} in the share directories of '
                     f'{package!r} ({[str(d) for d in searched] or "none installed"}; '
                     'install example-robot-data: pip install example-robot-data)')


#: source URDF path -> the path plant_urdf returned for it in this process.
_PLANT_URDFS: Dict[str, str] = {}


def plant_urdf(robot: Robot) -> str:
    """
    Return the path of a URDF of ``robot`` that PyBullet can load (meshes as file paths).

    The URDF itself when it names no ``package://`` URI (the PUMA 560); else a copy whose
    every ``filename`` attribute (meshes, textures) is resolved (resolve_package_uri), and a
    relative one made absolute from the URDF's directory: in
    ``<tempdir>/cosmos_description-<uid>/``, named ``<urdf stem>-<digest of its text>.urdf``
    (the same name for the same robot and installation), written once per process. The model
    is otherwise the URDF's, element for element.

    :raises ValueError: naming the URI of a mesh that cannot be found.
    """
    source = str(robot.urdf_path)
    if source in _PLANT_URDFS:
        return _PLANT_URDFS[source]
    text = Path(source).read_text()
    if PACKAGE_URI not in text:
        _PLANT_URDFS[source] = source
        return source
    parser = ElementTree.XMLParser(target=ElementTree.TreeBuilder(insert_comments=True))
    root = ElementTree.fromstring(text, parser=parser)
    base = Path(source).resolve().parent
    for element in root.iter():
        filename = element.get('filename')
        if filename is None:
            continue
        if filename.startswith(PACKAGE_URI):
            element.set('filename', str(resolve_package_uri(filename)))
        elif '://' not in filename and not os.path.isabs(filename):
            element.set('filename', str(base / filename))
    root.insert(0, ElementTree.Comment(
        f' {source}, its mesh URIs resolved to files by cosmos_description.plant_urdf '))
    resolved = ElementTree.tostring(root, encoding='unicode')
    resolved = '<?xml version="1.0"?>\n' + resolved + '\n'
    digest = hashlib.sha256(resolved.encode()).hexdigest()[:12]
    uid = os.getuid() if hasattr(os, 'getuid') else 'user'
    directory = Path(tempfile.gettempdir()) / f'cosmos_description-{uid}'
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f'{Path(source).stem}-{digest}.urdf'
    if not (path.is_file() and path.read_text() == resolved):
        # written whole under another name, then renamed: a concurrent reader sees all or none
        fd, partial = tempfile.mkstemp(suffix='.urdf.partial', dir=directory)
        try:
            with os.fdopen(fd, 'w') as f:
                f.write(resolved)
            os.replace(partial, path)
        except BaseException:
            if os.path.exists(partial):
                os.unlink(partial)
            raise
    _PLANT_URDFS[source] = str(path)
    return str(path)


__all__ = ['DEFAULT_ROBOT', 'load_robot', 'package_share_dirs', 'plant_urdf',
           'resolve_package_uri', 'Robot', 'urdf_dir']
