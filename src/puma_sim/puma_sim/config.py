"""
The simulation's settings: SimulationConfig, ObjectSpec, default_environment.

SimulationConfig holds every setting of the plant, ObjectSpec one environment body and
default_environment the experiments' scene; each validates itself, raising ValueError
naming the field, its value and the limit it breaks. Plain data: numpy only (no physics
engine: both plants read it). Units SI (s, m, N, rad).

The robot's own facts are not settings and are not copied here: the defaults that come
from the robot (the URDF, the home pose q_home, the load cells' k_s) are those of the robot
description the field ``robot`` names (cosmos_description.load_robot, through
config_robot()).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import functools
import math
import os
from typing import Optional, Union

from cosmos_control.payload import TOOL_COG_MAX_M, TOOL_MASS_MAX_KG
from cosmos_description import DEFAULT_ROBOT, load_robot, Robot
import numpy as np

Vector = Union[tuple, list, np.ndarray]
#: the bodies of the experiments' scene (default_environment), in that order
ENV_OBJECTS = ('table', 'incline', 'cylinder')


@functools.lru_cache(maxsize=None)
def robot_named(name: str = DEFAULT_ROBOT) -> Robot:
    """Return the robot ``name`` of cosmos_description (read once per process)."""
    return load_robot(name)


def config_robot(config: 'SimulationConfig') -> Robot:
    """Return the robot a SimulationConfig is of (its field ``robot``)."""
    return robot_named(config.robot)


def _fail(name: str, value, requirement: str) -> None:
    raise ValueError(f'{name} = {value!r}: {requirement}')


def _check_vector(name: str, value, n: int) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        _fail(name, value, f'must be {n} numbers')
    if arr.shape != (n,):
        _fail(name, value, f'must have {n} elements, has shape {arr.shape}')
    if not np.all(np.isfinite(arr)):
        _fail(name, value, 'must be finite')
    return arr


def _check_scalar(name: str, value, lower: Optional[float] = None, upper: Optional[float] = None,
                  strict_lower: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        _fail(name, value, 'must be a number')
    x = float(value)
    if not math.isfinite(x):
        _fail(name, value, 'must be finite')
    if lower is not None and (x <= lower if strict_lower else x < lower):
        _fail(name, value, f'must be {">" if strict_lower else ">="} {lower}')
    if upper is not None and x > upper:
        _fail(name, value, f'must be <= {upper}')
    return x


def _from_dict(cls, data: dict, prefix: str):
    """Build dataclass `cls` from a dict; unknown keys are refused, naming them."""
    if isinstance(data, cls):
        return data
    if not isinstance(data, dict):
        _fail(prefix, data, f'must be a dict or {cls.__name__}')
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        _fail(f'{prefix}.{unknown[0]}', data[unknown[0]],
              f'unknown field (known: {", ".join(sorted(names))})')
    return cls(**data)


def rpy_rotation(rpy) -> np.ndarray:
    """
    Return R0 <- body (3x3) of the URDF angles (roll, pitch, yaw), rad: Rz(yaw) Ry(pitch) Rx(roll).

    Computed as PyBullet's getQuaternionFromEuler and getMatrixFromQuaternion do, operation
    for operation (half-angle quaternion, normalised, then the matrix of the quaternion), so
    a box stands where it stood when PyBullet computed it, to the last bit (test_config).
    """
    phi, the, psi = (float(a) / 2.0 for a in rpy)
    s_phi, c_phi, s_the, c_the = math.sin(phi), math.cos(phi), math.sin(the), math.cos(the)
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    q = [s_phi * c_the * c_psi - c_phi * s_the * s_psi,
         c_phi * s_the * c_psi + s_phi * c_the * s_psi,
         c_phi * c_the * s_psi - s_phi * s_the * c_psi,
         c_phi * c_the * c_psi + s_phi * s_the * s_psi]
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    x, y, z, w = (c / norm for c in q)
    # the matrix of a unit quaternion (Bullet's btMatrix3x3::setRotation)
    d = x * x + y * y + z * z + w * w
    s = 2.0 / d
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    return np.array([[1.0 - (yy + zz), xy - wz, xz + wy],
                     [xy + wz, 1.0 - (xx + zz), yz - wx],
                     [xz - wy, yz + wx, 1.0 - (xx + yy)]])


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """Return a rotation matrix whose third column is the unit vector along `axis`."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass
class ObjectSpec:
    """
    A static environment body (mass 0) in R0, touched only by the finger tip sphere.

    shape 'box': `center` (m) and full extents `size` (m) along the box's own axes, oriented
    by `rpy` (rad; URDF / PyBullet convention R = Rz(yaw) Ry(pitch) Rx(roll)).
    shape 'cylinder': `center` (m), unit `axis` in R0, `radius`, `length` (m).
    Contact: `stiffness` k_e (N/m), `damping` (N s/m) and Coulomb `friction` coefficient,
    set with changeDynamics(contactStiffness, contactDamping, lateralFriction) on the body;
    the tip's own friction is 1 and its stiffness is left infinite, so these are the
    contact's values (PyBullet multiplies frictions, adds dampings, and combines
    stiffnesses in series; the tip's default damping adds 0.1 N s/m).
    """

    shape: str = 'box'
    center: Vector = (0.55, -0.15, 0.125)
    size: Vector = (0.4, 0.4, 0.25)
    rpy: Vector = (0.0, 0.0, 0.0)
    axis: Vector = (1.0, 0.0, 0.0)
    radius: float = 0.05
    length: float = 0.3
    stiffness: float = 1.0e5
    damping: float = 500.0
    friction: float = 0.3

    @classmethod
    def from_dict(cls, data: dict, name: str = 'object') -> 'ObjectSpec':
        """
        Build from a plain dict (e.g. ROS parameters).

        Besides the fields, a box accepts `top_height` (m): the z of its top face centre,
        which then sets center[2].
        """
        if isinstance(data, cls):
            return data
        if not isinstance(data, dict):
            _fail(name, data, 'must be a dict or ObjectSpec')
        data = dict(data)
        top = data.pop('top_height', None)
        if 'shape' not in data and ('radius' in data or 'length' in data or 'axis' in data):
            data['shape'] = 'cylinder'
        spec = _from_dict(cls, data, name)
        if top is not None:
            top = _check_scalar(f'{name}.top_height', top)
            c = list(np.asarray(spec.center, dtype=float))
            c[2] += top - spec.top_point()[2]
            spec.center = tuple(c)
        return spec

    def rotation(self) -> np.ndarray:
        """Return R0 <- body (3x3); a cylinder's local z is its `axis`."""
        if self.shape == 'cylinder':
            return _rotation_z_to(np.asarray(self.axis, dtype=float))
        return rpy_rotation(self.rpy)

    def top_point(self) -> np.ndarray:
        """Centre of the box's top face (local +z face) in R0, m; cylinder: highest point."""
        c = np.asarray(self.center, dtype=float)
        if self.shape == 'cylinder':
            a = np.asarray(self.axis, dtype=float)
            a = a / np.linalg.norm(a)
            up = np.array([0.0, 0.0, 1.0]) - a[2] * a
            n = np.linalg.norm(up)
            return c + (self.radius * up / n if n > 1e-9 else 0.5 * self.length * a)
        return c + self.rotation()[:, 2] * 0.5 * float(np.asarray(self.size, dtype=float)[2])

    def top_normal(self) -> np.ndarray:
        """Outward unit normal of the box's top face in R0."""
        return self.rotation()[:, 2]

    def validate(self, name: str = 'object') -> None:
        """Raise ValueError naming the field, its value and the limit."""
        if self.shape not in ('box', 'cylinder'):
            _fail(f'{name}.shape', self.shape, "must be 'box' or 'cylinder'")
        _check_vector(f'{name}.center', self.center, 3)
        if self.shape == 'box':
            size = _check_vector(f'{name}.size', self.size, 3)
            if np.any(size <= 0.0):
                _fail(f'{name}.size', self.size, 'all extents must be > 0')
            _check_vector(f'{name}.rpy', self.rpy, 3)
        else:
            axis = _check_vector(f'{name}.axis', self.axis, 3)
            if np.linalg.norm(axis) < 1e-9:
                _fail(f'{name}.axis', self.axis, 'must be a non-zero vector')
            _check_scalar(f'{name}.radius', self.radius, 0.0, strict_lower=True)
            _check_scalar(f'{name}.length', self.length, 0.0, strict_lower=True)
        _check_scalar(f'{name}.stiffness', self.stiffness, 0.0, strict_lower=True)
        _check_scalar(f'{name}.damping', self.damping, 0.0)
        _check_scalar(f'{name}.friction', self.friction, 0.0, 10.0)


def default_environment() -> dict:
    """
    Table, 20-degree inclined plane and cylinder, all within reach of the finger.

    table     top z = 0.25 m, 0.4 x 0.4 m, centred under the home tip (0.55, -0.15).
    incline   0.3 x 0.3 x 0.1 m box turned 20 deg about x0, centred at (0.55, 0.30, 0.15)
              (top face centre about (0.55, 0.283, 0.197); normal (0, -0.342, 0.940)).
    cylinder  radius 0.05 m, 0.3 m long, lying along x0 at (0.55, -0.55, 0.20).
    Contact: k_e = 1e5 N/m, 500 N s/m, friction 0.3 (module docstring: contact model).
    """
    return {
        'table': ObjectSpec('box', (0.55, -0.15, 0.125), (0.4, 0.4, 0.25), (0.0, 0.0, 0.0)),
        'incline': ObjectSpec('box', (0.55, 0.30, 0.15), (0.3, 0.3, 0.1),
                              (math.radians(20.0), 0.0, 0.0)),
        'cylinder': ObjectSpec('cylinder', (0.55, -0.55, 0.20), axis=(1.0, 0.0, 0.0),
                               radius=0.05, length=0.3),
    }


@dataclass
class SimulationConfig:
    """
    Every setting of the simulation, with defaults. Units SI (s, m, N, rad).

    environment: name -> ObjectSpec (or a plain dict for ObjectSpec.from_dict). The dict
    names exactly the bodies created: {} gives free space. robot: the robot of
    cosmos_description; its facts are the defaults of urdf_path (''), q_home (None) and
    k_s (None).

    tool_mass (kg) and tool_cog (m, in the contact frame finger_contact: finger axes,
    origin at the tip): a tool mounted between the sensors and the tip, i.e. carried by
    the load cells and beyond the force wrist (puma_sim.simulation: 'Tool'); mass 0: none.
    """

    robot: str = DEFAULT_ROBOT           # cosmos_description's robot (urdf/<robot>.yaml)
    urdf_path: str = ''                  # '' -> the robot's URDF
    gui: bool = False                    # PyBullet GUI instead of DIRECT
    control_period: float = 0.005        # s, torque held (ZOH) over it; COSMOS servo 200 Hz
    physics_dt: float = 0.0005           # s, control_period must be a whole multiple
    gravity_z: float = -9.81             # m/s^2, = Pinocchio's default model.gravity
    # rad, initial configuration of the n arm joints; None: the robot's home pose
    q_home: Optional[Vector] = None
    # N/m, stiffness of each load cell; None: the robot's finger_stiffness
    k_s: Optional[float] = None
    load_cell_damping_ratio: float = 0.5  # of each cell with its sprung mass (c_s from it)
    load_cell_bias: Vector = (0.0, 0.0, 0.0)  # N, added to the readings
    load_cell_noise_std: float = 0.0     # N, white Gaussian noise per reading and axis
    noise_seed: int = 0
    friction_enabled: bool = False
    friction_scale: float = 1.0          # multiplies the robot's friction values
    friction_stick_velocity: float = 1.0e-3  # rad/s, below it the breakaway torque holds
    # kg m^2, joint side, per arm joint: the motors' reflected rotor inertia (G^2 J_m),
    # MuJoCo's joint armature (added to the diagonal of M(q)); None: no rotors. PyBullet has
    # no joint armature: PumaSimulation refuses a nonzero value.
    rotor_inertia: Optional[Vector] = None
    solver_iterations: int = 50          # PyBullet constraint solver iterations
    # PyBullet stops iterating below this residual; its default 1e-7 lets friction-stuck
    # joints creep (about 3e-4 rad in 0.5 s); 1e-14 costs under 10 % more time.
    solver_residual_threshold: float = 1.0e-14
    environment: dict = field(default_factory=default_environment)
    tool_mass: float = 0.0               # kg, 0: no tool
    tool_cog: Vector = (0.0, 0.0, 0.0)   # m, the tool's centre of gravity, finger_contact frame

    def __post_init__(self):
        if not isinstance(self.robot, str):
            _fail('robot', self.robot, 'must be the name of a robot of cosmos_description')
        try:
            robot = robot_named(self.robot)
        except ValueError as err:
            _fail('robot', self.robot, str(err))
        if self.q_home is None:
            self.q_home = tuple(robot.home_q.tolist())
        if self.k_s is None:
            self.k_s = robot.finger_stiffness
        if isinstance(self.environment, dict):
            self.environment = {str(k): ObjectSpec.from_dict(v, f'environment.{k}')
                                for k, v in self.environment.items()}

    @classmethod
    def from_dict(cls, data: dict) -> 'SimulationConfig':
        """Build from a plain dict; keys may be nested or dotted ('environment.table.size')."""
        nested: dict = {}
        for key, value in data.items():
            parts = str(key).split('.')
            node = nested
            for part in parts[:-1]:
                node = node.setdefault(part, {})
            if isinstance(value, dict) and isinstance(node.get(parts[-1]), dict):
                node[parts[-1]].update(value)
            else:
                node[parts[-1]] = value
        return _from_dict(cls, nested, 'SimulationConfig')

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_period / self.physics_dt))

    def validate(self) -> None:
        """Raise ValueError naming the field, its value and the limit it breaks."""
        if not isinstance(self.urdf_path, (str, os.PathLike)):
            _fail('urdf_path', self.urdf_path, 'must be a path')
        if self.urdf_path and not os.path.isfile(self.urdf_path):
            _fail('urdf_path', self.urdf_path, 'must name an existing file')
        if not isinstance(self.gui, bool):
            _fail('gui', self.gui, 'must be a bool')
        dt = _check_scalar('physics_dt', self.physics_dt, 0.0, 0.002, strict_lower=True)
        period = _check_scalar('control_period', self.control_period, 0.0, 1.0,
                               strict_lower=True)
        ratio = period / dt
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * ratio:
            _fail('control_period', self.control_period,
                  f'must be a whole multiple (>= 1) of physics_dt = {dt} (ratio {ratio:.6g})')
        _check_scalar('gravity_z', self.gravity_z, -100.0, 100.0)
        n = len(config_robot(self).arm_joints)
        _check_vector('q_home', self.q_home, n)
        _check_scalar('k_s', self.k_s, 0.0, strict_lower=True)
        _check_scalar('load_cell_damping_ratio', self.load_cell_damping_ratio, 0.0, 10.0)
        _check_vector('load_cell_bias', self.load_cell_bias, 3)
        _check_scalar('load_cell_noise_std', self.load_cell_noise_std, 0.0)
        if isinstance(self.noise_seed, bool) or not isinstance(self.noise_seed, (int, np.integer)):
            _fail('noise_seed', self.noise_seed, 'must be an integer')
        if not isinstance(self.friction_enabled, bool):
            _fail('friction_enabled', self.friction_enabled, 'must be a bool')
        _check_scalar('friction_scale', self.friction_scale, 0.0, 10.0)
        _check_scalar('friction_stick_velocity', self.friction_stick_velocity, 0.0, 1.0,
                      strict_lower=True)
        if self.rotor_inertia is not None:
            rotor = _check_vector('rotor_inertia', self.rotor_inertia, n)
            if np.any(rotor < 0.0):
                _fail('rotor_inertia', self.rotor_inertia,
                      'must be >= 0 (kg m^2, joint side) for every arm joint')
        if (isinstance(self.solver_iterations, bool)
                or not isinstance(self.solver_iterations, (int, np.integer))
                or not 1 <= self.solver_iterations <= 1000):
            _fail('solver_iterations', self.solver_iterations, 'must be an integer in [1, 1000]')
        _check_scalar('solver_residual_threshold', self.solver_residual_threshold, 0.0, 1e-3,
                      strict_lower=True)
        _check_scalar('tool_mass', self.tool_mass, 0.0, TOOL_MASS_MAX_KG)
        cog = _check_vector('tool_cog', self.tool_cog, 3)
        if np.linalg.norm(cog) > TOOL_COG_MAX_M:
            _fail('tool_cog', self.tool_cog, f'must lie within {TOOL_COG_MAX_M} m of the tip '
                  '(finger_contact frame)')
        if not isinstance(self.environment, dict):
            _fail('environment', self.environment, 'must be a dict name -> ObjectSpec')
        for name, spec in self.environment.items():
            if not isinstance(spec, ObjectSpec):
                _fail(f'environment.{name}', spec, 'must be an ObjectSpec (dicts are converted on '
                      'construction)')
            spec.validate(f'environment.{name}')
