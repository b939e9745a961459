"""
Payload compensation: the weight of what a force sensor carries, at the current pose.

Not in the paper (Khatib and Burdick tare the sensor and leave it at that). This is the
standard static gravity compensation of a wrist force sensor: a rigid body of mass m whose
centre of gravity is c (sensor frame) loads the sensor with its weight m g, which in sensor
axes is f = R^T m g and has the moment c x f about the sensor origin (R = R0 <- sensor,
g = (0, 0, -9.81) m/s^2 in R0). The reading minus this weight at the current R is free of
the payload at every pose, so a tare taken on it is a pose-independent bias.

Sign: the weight is given as the wrench the payload EXERTS ON the sensor, the convention of
both raw readings (puma_sim.simulation): the finger's load-cell forces r are the force the
environment exerts on the tip plus the sprung mass times g, and the force wrist reads the
wrench the tool exerts on the wrist. Subtract it from the raw reading, before any sign
change (cosmos_control.sensing.SensingChain does).

``Payload`` holds a weight model that adds up: a mass per sensing axis (kg; the same on all
three for a rigid body, different for the finger's load cells in series, where the x cell
carries the y and z cells too) and the first moment m c (kg m) in the sensor frame.
``carried_payload`` reads from a URDF what a sensor carries of the robot itself (its
finger assembly); the tool is added to that. Pure numpy and the standard library.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Dict, Optional, Sequence, Tuple
import xml.etree.ElementTree as ElementTree

import numpy as np

#: m/s^2 in R0: the simulator's gravity_z and Pinocchio's model.gravity.
GRAVITY = np.array([0.0, 0.0, -9.81])
#: kg: the largest tool mass accepted. The PUMA 560's rated payload is 2.5 kg; twice that
#: leaves room for a heavy test tool and still refuses a mass typed in grams (800 for 0.8).
TOOL_MASS_MAX_KG = 5.0
#: m: the largest distance of the tool's centre of gravity from its frame's origin. The
#: PUMA 560's longest links are 0.43 m; a COG half a metre away from the tip is a typo
#: (centimetres typed as metres), not a tool.
TOOL_COG_MAX_M = 0.5


def tool_mass_check(mass) -> Optional[str]:
    """Return the limit ``mass`` (kg) breaks as a tool's mass ('must be ...'), or None."""
    if (isinstance(mass, bool) or not isinstance(mass, (int, float, np.integer, np.floating))
            or not math.isfinite(mass) or not 0.0 <= mass <= TOOL_MASS_MAX_KG):
        return (f'must be a finite number in [0, {TOOL_MASS_MAX_KG}] kg (twice the PUMA 560 '
                'rated payload)')
    return None


def tool_cog_check(cog) -> Optional[str]:
    """Return the limit ``cog`` (m) breaks as a centre of gravity ('must be ...'), or None."""
    try:
        c = np.array([float(v) for v in cog])
    except (TypeError, ValueError):
        return 'must be 3 numbers (m)'
    if c.shape != (3,) or not np.isfinite(c).all():
        return 'must be 3 finite numbers (m)'
    if float(np.linalg.norm(c)) > TOOL_COG_MAX_M:
        return (f'must lie within {TOOL_COG_MAX_M} m of the frame origin '
                f'(|c| = {np.linalg.norm(c):.3g} m)')
    return None


def tool_problem(mass, cog) -> Optional[str]:
    """
    Return why (mass kg, cog m) is not a tool, naming the field, the value and the limit.

    None when 0 <= mass <= TOOL_MASS_MAX_KG and cog is 3 finite numbers within
    TOOL_COG_MAX_M of the origin.
    """
    for name, value, check in (('tool_mass_kg', mass, tool_mass_check),
                               ('tool_cog_m', cog, tool_cog_check)):
        problem = check(value)
        if problem is not None:
            return f'{name} = {value!r}: {problem}'
    return None


def _check_rotation(R: np.ndarray) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f'R_0s: expected shape (3, 3), got {R.shape}')
    return R


def tool_weight(R_0s: np.ndarray, mass: float, cog: Sequence[float],
                gravity: Sequence[float] = GRAVITY) -> np.ndarray:
    """
    Return the weight of a rigid tool as the wrench it exerts on the sensor, (6,) [f; m].

    :param R_0s: (3, 3) orientation of the sensor frame in R0 (columns: its axes in R0).
    :param mass: kg, the tool's mass (0 <= mass <= TOOL_MASS_MAX_KG).
    :param cog: (3,) m, the tool's centre of gravity in the sensor frame.
    :param gravity: (3,) m/s^2 in R0.
    :returns: f = R^T m g (N, sensor axes) and c x f (N m, about the sensor origin).
    :raises ValueError: for a bad mass or cog (naming the field, the value, the limit).
    """
    problem = tool_problem(mass, cog)
    if problem is not None:
        raise ValueError(problem)
    return Payload.rigid(mass, cog).weight(R_0s, gravity)


@dataclass(frozen=True)
class Payload:
    """
    What a sensor carries, as its weight model (sensor frame, SI units).

    ``axis_mass`` (3,) kg: the mass whose weight each sensing axis carries (equal for a
    rigid body; the finger's load cells in series carry 24, 22 and 20 g). ``first_moment``
    (3,) kg m: sum of m_i c_i in the sensor frame (c_i: centres of gravity), for the moment
    about the sensor origin. ``weight(R)`` is linear in both, so payloads add.
    """

    axis_mass: np.ndarray
    first_moment: np.ndarray

    def __post_init__(self):
        for name in ('axis_mass', 'first_moment'):
            value = np.array(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.isfinite(value).all():
                raise ValueError(f'{name} = {getattr(self, name)!r}: must be 3 finite numbers')
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        if (self.axis_mass < 0.0).any():
            raise ValueError(f'axis_mass = {self.axis_mass.tolist()}: must be >= 0 kg')

    @classmethod
    def none(cls) -> 'Payload':
        """Return the empty payload (no weight)."""
        return cls(np.zeros(3), np.zeros(3))

    @classmethod
    def rigid(cls, mass: float, cog: Sequence[float]) -> 'Payload':
        """Return a rigid body of ``mass`` kg with its centre of gravity at ``cog`` (m)."""
        problem = tool_problem(mass, cog)
        if problem is not None:
            raise ValueError(problem)
        return cls(np.full(3, float(mass)), float(mass) * np.asarray(cog, dtype=float))

    @property
    def empty(self) -> bool:
        """Tell whether it weighs nothing (then compensation is skipped altogether)."""
        return not (self.axis_mass.any() or self.first_moment.any())

    def __add__(self, other: 'Payload') -> 'Payload':
        """Return both payloads together (same sensor frame)."""
        return Payload(self.axis_mass + other.axis_mass, self.first_moment + other.first_moment)

    def moved(self, R_sf: np.ndarray, p_sf: Sequence[float]) -> 'Payload':
        """
        Return this RIGID payload, given in frame f, expressed in the sensor frame s.

        :param R_sf: (3, 3) orientation of f in s; :param p_sf: (3,) m, origin of f in s.
        Only a rigid payload (equal axis masses) can be moved: the per-axis masses belong
        to the sensing axes.
        """
        m = float(self.axis_mass[0])
        if not np.all(self.axis_mass == m):
            raise ValueError(f'axis_mass = {self.axis_mass.tolist()}: only a rigid payload '
                             '(equal masses) can be expressed in another frame')
        R = _check_rotation(R_sf)
        return Payload(self.axis_mass, R @ self.first_moment + m * np.asarray(p_sf, float))

    def weight(self, R_0s: np.ndarray, gravity: Sequence[float] = GRAVITY) -> np.ndarray:
        """
        Return the weight as the wrench on the sensor, (6,) [f; m], sensor axes.

        f_i = axis_mass_i (R^T g)_i (N); m = first_moment x (R^T g) (N m, about the sensor
        origin; = c x f for a rigid body). ``R_0s``: R0 <- sensor (3, 3); ``gravity``
        (3,) m/s^2 in R0.
        """
        g_s = _check_rotation(R_0s).T @ np.asarray(gravity, dtype=float)
        x, y, z = self.first_moment
        gx, gy, gz = g_s
        return np.array((self.axis_mass[0] * gx, self.axis_mass[1] * gy,
                         self.axis_mass[2] * gz, y * gz - z * gy, z * gx - x * gz,
                         x * gy - y * gx))


def _rpy_matrix(rpy: Sequence[float]) -> np.ndarray:
    """URDF rpy (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _origin(element) -> Tuple[np.ndarray, np.ndarray]:
    origin = element.find('origin') if element is not None else None
    if origin is None:
        return np.zeros(3), np.eye(3)
    xyz = [float(v) for v in origin.get('xyz', '0 0 0').split()]
    rpy = [float(v) for v in origin.get('rpy', '0 0 0').split()]
    return np.array(xyz), _rpy_matrix(rpy)


class _UrdfTree:
    """Links' (mass, centre of mass in the link frame) and joints of a URDF, by name."""

    def __init__(self, path: str) -> None:
        root = ElementTree.parse(path).getroot()
        self.path = path
        self.inertial: Dict[str, Tuple[float, np.ndarray]] = {}
        for link in root.iter('link'):
            inertial = link.find('inertial')
            if inertial is None:
                self.inertial[link.get('name')] = (0.0, np.zeros(3))
                continue
            mass_el = inertial.find('mass')
            mass = float(mass_el.get('value')) if mass_el is not None else 0.0
            self.inertial[link.get('name')] = (mass, _origin(inertial)[0])
        self.joints = {}      # name -> (parent, child, p_parent_child, R_parent_child, axis)
        self.children: Dict[str, list] = {}
        for joint in root.iter('joint'):
            parent, child = joint.find('parent').get('link'), joint.find('child').get('link')
            p, R = _origin(joint)
            axis_el = joint.find('axis')
            text = axis_el.get('xyz') if axis_el is not None else '1 0 0'
            axis = np.array([float(v) for v in text.split()])
            self.joints[joint.get('name')] = (parent, child, p, R, axis)
            self.children.setdefault(parent, []).append((child, p, R))

    def link(self, name: str) -> None:
        if name not in self.inertial:
            raise ValueError(f'link = {name!r}: not in {self.path}')

    def subtree(self, root: str) -> Tuple[float, np.ndarray]:
        """Return (mass kg, first moment kg m in root's frame) of root and all beyond it."""
        self.link(root)
        mass, moment = 0.0, np.zeros(3)
        stack = [(root, np.zeros(3), np.eye(3))]        # every joint at position 0
        while stack:
            name, p, R = stack.pop()
            m, com = self.inertial[name]
            mass += m
            moment += m * (p + R @ com)
            for child, p_c, R_c in self.children.get(name, ()):
                stack.append((child, p + R @ p_c, R @ R_c))
        return mass, moment

    def pose_in(self, link: str, ancestor: str) -> Tuple[np.ndarray, np.ndarray]:
        """Return (p, R) of ``link``'s frame in ``ancestor``'s (joints at 0)."""
        self.link(link)
        self.link(ancestor)
        parent_of = {child: (parent, p, R) for parent, child, p, R, _ in self.joints.values()}
        p, R = np.zeros(3), np.eye(3)
        name = link
        while name != ancestor:
            if name not in parent_of:
                raise ValueError(f'link = {link!r}: not beyond {ancestor!r} in {self.path}')
            parent, p_j, R_j = parent_of[name]
            p, R = p_j + R_j @ p, R_j @ R
            name = parent
        return p, R


def carried_payload(urdf_path: str, sensor_link: str,
                    load_cell_joints: Optional[Sequence[str]] = None) -> Payload:
    """
    Return what a sensor carries of the robot described by the URDF, in the sensor frame.

    Every joint at position 0 (the load cells undeflected), masses and centres of mass
    from the links' <inertial>.

    - ``load_cell_joints`` None (a six-axis sensor measuring at the joint that carries
      ``sensor_link``, as the simulator's force wrist does): the rigid body of
      ``sensor_link`` and every link beyond it (the PUMA's wrist: 0.424 kg).
    - ``load_cell_joints`` given (the finger): prismatic cells whose axes are the sensor
      frame's x, y, z in that order; each axis carries the links beyond its cell (the PUMA's
      finger: 24, 22, 20 g), the first moment is that of everything beyond the first cell.

    :raises ValueError: naming a link or joint that is missing, or a cell axis that is not
        the sensor axis of its place.
    """
    tree = _UrdfTree(urdf_path)
    if load_cell_joints is None:
        mass, moment = tree.subtree(sensor_link)
        return Payload(np.full(3, mass), moment)
    cells = list(load_cell_joints)
    if len(cells) != 3:
        raise ValueError(f'load_cell_joints = {cells!r}: must name 3 joints (x, y, z)')
    axis_mass = np.zeros(3)
    moment = np.zeros(3)
    for i, name in enumerate(cells):
        if name not in tree.joints:
            raise ValueError(f'load_cell_joints: no joint {name!r} in {urdf_path}')
        parent, child, p_j, R_j, axis = tree.joints[name]
        p_parent, R_parent = tree.pose_in(parent, sensor_link)
        axis_s = R_parent @ R_j @ (axis / np.linalg.norm(axis))
        if not np.allclose(axis_s, np.eye(3)[i], atol=1e-9):
            raise ValueError(f'load_cell_joints: {name!r} has axis {axis_s.round(6).tolist()} '
                             f'in {sensor_link!r}, must be its axis {"xyz"[i]}')
        mass, first = tree.subtree(child)
        axis_mass[i] = mass
        if i == 0:
            moment = (p_parent + R_parent @ p_j) * mass + R_parent @ R_j @ first
    return Payload(axis_mass, moment)
