"""
The robot the graph controls: its URDF and its robot configuration.

Every layer asks here for the robot: the controller's model (cosmos_control.load_model of
``urdf_path`` with ``load_cell_joints`` locked), the simulator's plant, the nodes' message
checks (``arm_joints``), the experiments' home pose. The URDF states the joints, their
limits (position, velocity, effort), the links' masses and inertias; the robot
configuration (``<name>.yaml`` next to the URDF) states what a URDF cannot: the home pose,
the force sensor's joints, frames and stiffness, and the joint friction. Units SI, angles
in rad; R0 is the URDF's root link (base_link).

Files are found in this package's share directory (share/cosmos_description/urdf, the
top-level urdf/ installed), or, without an installed workspace, in the source tree.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Tuple
import xml.etree.ElementTree as ElementTree

import numpy as np

DEFAULT_ROBOT = 'puma560'


def urdf_dir() -> Path:
    """Return the directory of the URDFs and robot configurations."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('cosmos_description')) / 'urdf'
    except (ImportError, LookupError):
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


def _moving_joints(urdf_path: Path) -> Tuple[str, ...]:
    """Return the names of the URDF's non-fixed joints, in file order."""
    root = ElementTree.parse(urdf_path).getroot()
    return tuple(j.get('name') for j in root.findall('joint')
                 if j.get('type') not in ('fixed', 'floating', 'planar'))


def load_robot(name: str = DEFAULT_ROBOT) -> Robot:
    """
    Return the robot ``name`` (its ``<name>.yaml`` and the URDF it names).

    :raises ValueError: naming the file and the field for a missing robot, a missing or
        malformed field, or a load-cell joint the URDF does not have.
    """
    import yaml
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
                 float(field('finger_stiffness')), friction, ranges, rotors)


__all__ = ['DEFAULT_ROBOT', 'load_robot', 'Robot', 'urdf_dir']
