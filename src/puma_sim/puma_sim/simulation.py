"""
Torque-controlled PUMA 560 in PyBullet: the plant of the COSMOS experiments (paper, sec. 6).

Pure simulation (numpy + pybullet, no ROS). `PumaSimulation(SimulationConfig())` loads
urdf/puma560.urdf in its own PyBullet physics client (DIRECT by default, so several
simulations can live in one process), fixed base at the origin of R0, gravity along -z0.

Time: `step(tau)` holds the six arm torques (N m, saturated at the PUMA peak torques) for
one control period (default 5 ms, the COSMOS 200 Hz servo) = `substeps` physics steps of
`physics_dt` (default 0.5 ms). Getters read the state at the end of the last step.

Frames (all right-handed, SI units):
  R0        base frame (URDF base_link): on the mounting surface, z0 up.
  finger    URDF link 'finger'; its axes are those of link6 (z along the finger, pointing
            away from the wrist). 'finger_contact' (the operational point, the sphere's far
            point on the finger axis) has the same orientation: `tip_pose()` returns it.
  wrist_ft_sensor  URDF link of the force wrist, 56 mm beyond the wrist centre, axes of link6.

Signs of the sensed forces (quasi-static, i.e. after transients):
  load_cell_readings()  r = k_s * delta (3,), N, finger axes: the force the ENVIRONMENT
      exerts ON the finger tip, plus the weight of the sprung mass (see below). The force
      the finger applies TO the environment is -r. Pressing straight down on the table
      with the finger pointing down gives r_z < 0 (about -F; z_finger points down).
      Each cell carries the mass beyond it (x: 24 g, y: 22 g, z: 20 g), so r also holds
      m_i * (g - a)_i along its axis: with the finger vertical, r_z = -F + 0.196 N.
  wrist_wrench()  (fx, fy, fz, mx, my, mz), N and N m, wrist_ft_sensor axes, moments about
      the wrist_ft_sensor frame origin: the wrench the tool (everything beyond the sensor:
      sensor plate, finger, load cells, tip, and whatever pushes on them) exerts ON the
      wrist. Quasi-statically = environment wrench on the tip + tool weight (0.424 kg),
      the same sign convention as the load cells. PyBullet's raw joint reaction is the
      wrist on the tool, in the sensor link's centre-of-mass frame and about its centre
      of mass (15 mm beyond the frame origin); it is converted, and the result checked in
      test/test_sensors.py. Zero until the first step (no reaction has been solved).
  contact_wrench_true()  (fx, fy, fz, mx, my, mz) in R0, moments about finger_contact: the
      wrench the TIP APPLIES TO THE ENVIRONMENT (normal + friction, from PyBullet's contact
      points). Ground truth for logging and metrics only, never for control.

Finger force sensor (paper, sec. 6, Fig. 4): the prismatic joints finger_load_cell_x/y/z
are springs -k_s delta - c_s delta_dot applied every physics step (explicit). The reading
comes from the deflection, not from a contact reaction, so it has the sensor's own
dynamics (sprung mass on k_s: about 250 Hz) and sees the tip's inertia and weight.
c_s = 2 zeta sqrt(k_s m_i) with m_i the cell's sprung mass and zeta =
load_cell_damping_ratio (default 0.5: a modelling choice; real flexures ring with
zeta ~ 0.02, which a 200 Hz servo would alias). Being explicit, the spring is stable only
for (w dt)^2 + 4 zeta w dt < 4, w = sqrt(k_s / m_i) (checked: 4 times the stiffness needs
half the physics_dt); the constructor refuses k_s above 3/4 of that bound (at 0.5 ms and
zeta 0.5: k_s < 8e4 N/m). Each cell stops at +/- 5 mm (URDF limit), i.e. 250 N.

Contact model: PyBullet's implicit (ERP/CFM) spring-damper with the body's k_e and damping
(soft contact). Measured with the 0.5 ms step: the force/penetration slope is k_e within
0.3 % up to 1e6 N/m (3 % at 1e7), plus a constant 10 um resting penetration (PyBullet's
slop); stable for k_e from 1e4 to 1e8 N/m in pressing and in 0.1 and 0.5 m/s impacts.
The finger sees k_zf = (1/k_s + 1/k_e)^-1 (paper, eq. 20).

Joint friction (optional, PUMA560.md values times `friction_scale`): a PyBullet velocity
motor with target 0 whose maximum force is, per joint and physics step,
  |qd| <= friction_stick_velocity: the breakaway torque (static friction; the motor holds
      the joint still as long as the torque needed to do so stays below it),
  otherwise: the Coulomb torque of the direction of motion + viscous * |qd|.
The motor is solved implicitly by the constraint solver, so friction opposes motion and
never reverses the velocity within a step (no chatter at qd = 0). Limits: the friction
torque is constant over a physics step (viscous part from the velocity at its start);
there is no Stribeck curve, no position dependence, no rotor inertia; and the table lists
Coulomb torques ABOVE the breakaway torques for joints 1-3 (e.g. 24.7 vs 6.3 N m), so a
torque between the two gives stick-slip on those joints.

URDF checks made at load time (`urdf_fixes` lists what was changed):
  * PyBullet gives a link without <inertial> 1 kg and unit inertia; such links (the
    massless frame finger_contact) are set to zero mass, as Pinocchio treats them.
  * PyBullet zeroes an inertia that violates the triangle inequality (link3 of the AKB
    table: 0.066 + 0.0125 < 0.086); the file's diagonal is restored so the plant has the
    same M(q) as the Pinocchio model of the controller.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
from typing import Optional, Union
import xml.etree.ElementTree as ElementTree

import numpy as np
import pybullet as p

ARM_JOINTS = ('joint1', 'joint2', 'joint3', 'joint4', 'joint5', 'joint6')
LOAD_CELL_JOINTS = ('finger_load_cell_x', 'finger_load_cell_y', 'finger_load_cell_z')
WRIST_SENSOR_JOINT = 'wrist_ft_sensor_joint'
FINGER_LINK = 'finger'
TIP_LINK = 'finger_tip'
CONTACT_LINK = 'finger_contact'

# PUMA560.md, joint side. The saturation uses the URDF effort limits (the same numbers,
# checked in test_saturation.py); these tables are the friction model's data.
PEAK_TORQUE = (97.6, 186.4, 89.4, 24.2, 20.1, 21.3)                 # N m
BREAKAWAY_TORQUE = (6.3, 5.5, 2.6, 1.3, 1.0, 1.2)                   # N m
COULOMB_POSITIVE = (24.7, 13.6, 7.09, 0.85, 0.67, 0.30)             # N m, for qd > 0
COULOMB_NEGATIVE = (27.2, 7.65, 5.64, 1.29, 1.04, 0.81)             # N m (magnitude), qd < 0
VISCOUS = (5.80, 9.50, 3.98, 0.41, 0.43, 0.22)                      # N m s/rad

# Home: finger tip 5 cm above the default table (top z = 0.25 m), pointing straight down;
# finger_contact at (0.550, -0.150, 0.300) in R0.
Q_HOME = (0.0, 0.5301, -3.2017, 0.0, -0.47, math.pi)

Vector = Union[tuple, list, np.ndarray]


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
        q = p.getQuaternionFromEuler([float(a) for a in self.rpy])
        return np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3)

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
    names exactly the bodies created: {} gives free space.
    """

    urdf_path: str = ''                  # '' -> default_urdf_path()
    gui: bool = False                    # PyBullet GUI instead of DIRECT
    control_period: float = 0.005        # s, torque held (ZOH) over it; COSMOS servo 200 Hz
    physics_dt: float = 0.0005           # s, control_period must be a whole multiple
    gravity_z: float = -9.81             # m/s^2, = Pinocchio's default model.gravity
    q_home: Vector = Q_HOME              # rad, initial configuration of the six arm joints
    k_s: float = 5.0e4                   # N/m, stiffness of each load cell (0.2 mm at 10 N)
    load_cell_damping_ratio: float = 0.5  # of each cell with its sprung mass (c_s from it)
    load_cell_bias: Vector = (0.0, 0.0, 0.0)  # N, added to the readings
    load_cell_noise_std: float = 0.0     # N, white Gaussian noise per reading and axis
    noise_seed: int = 0
    friction_enabled: bool = False
    friction_scale: float = 1.0          # multiplies the PUMA560.md friction values
    friction_stick_velocity: float = 1.0e-3  # rad/s, below it the breakaway torque holds
    solver_iterations: int = 50          # PyBullet constraint solver iterations
    # PyBullet stops iterating below this residual; its default 1e-7 lets friction-stuck
    # joints creep (about 3e-4 rad in 0.5 s); 1e-14 costs under 10 % more time.
    solver_residual_threshold: float = 1.0e-14
    environment: dict = field(default_factory=default_environment)

    def __post_init__(self):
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
        _check_vector('q_home', self.q_home, 6)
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
        if (isinstance(self.solver_iterations, bool)
                or not isinstance(self.solver_iterations, (int, np.integer))
                or not 1 <= self.solver_iterations <= 1000):
            _fail('solver_iterations', self.solver_iterations, 'must be an integer in [1, 1000]')
        _check_scalar('solver_residual_threshold', self.solver_residual_threshold, 0.0, 1e-3,
                      strict_lower=True)
        if not isinstance(self.environment, dict):
            _fail('environment', self.environment, 'must be a dict name -> ObjectSpec')
        for name, spec in self.environment.items():
            if not isinstance(spec, ObjectSpec):
                _fail(f'environment.{name}', spec, 'must be an ObjectSpec (dicts are converted on '
                      'construction)')
            spec.validate(f'environment.{name}')


def default_urdf_path() -> str:
    """
    Find urdf/puma560.urdf without ROS: $PUMA_SIM_URDF, the source tree, or an install.

    The install is share/cosmos_bringup/urdf under any prefix of $AMENT_PREFIX_PATH.
    Returns '' if none exists.
    """
    candidates = []
    if os.environ.get('PUMA_SIM_URDF'):
        candidates.append(Path(os.environ['PUMA_SIM_URDF']))
    here = Path(__file__).resolve()
    if len(here.parents) > 3:
        candidates.append(here.parents[3] / 'urdf' / 'puma560.urdf')   # <repo>/src/puma_sim/..
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / 'share' / 'cosmos_bringup' / 'urdf' /
                              'puma560.urdf')
    for c in candidates:
        if c.is_file():
            return str(c)
    return ''


def _rotation_z_to(axis: np.ndarray) -> np.ndarray:
    """Return a rotation matrix whose third column is the unit vector along `axis`."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _quaternion_from_matrix(r: np.ndarray) -> list:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    t = np.trace(r)
    if t > 0.0:
        s = 2.0 * math.sqrt(t + 1.0)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i] = s / 4
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
    return q


def _urdf_inertials(path: str) -> dict:
    """Link name -> (mass, (ixx, iyy, izz), off-diagonal max |.|) or None without <inertial>."""
    out = {}
    for link in ElementTree.parse(path).getroot().iter('link'):
        inertial = link.find('inertial')
        if inertial is None:
            out[link.get('name')] = None
            continue
        mass_el = inertial.find('mass')
        mass = float(mass_el.get('value')) if mass_el is not None else 0.0
        inertia = inertial.find('inertia')
        a = {k: float(inertia.get(k, 0.0)) if inertia is not None else 0.0
             for k in ('ixx', 'iyy', 'izz', 'ixy', 'ixz', 'iyz')}
        out[link.get('name')] = (mass, (a['ixx'], a['iyy'], a['izz']),
                                 max(abs(a['ixy']), abs(a['ixz']), abs(a['iyz'])))
    return out


@dataclass(frozen=True)
class Pose:
    """A frame in R0: position (m), quaternion (x, y, z, w) and rotation matrix R0 <- frame."""

    position: np.ndarray
    quaternion_xyzw: np.ndarray
    rotation: np.ndarray


class PumaSimulation:
    """The PUMA 560 with force wrist and finger force sensor in its own PyBullet client."""

    def __init__(self, config: Optional[SimulationConfig] = None):
        cfg = copy.deepcopy(config) if config is not None else SimulationConfig()
        cfg.validate()
        self.config = cfg
        self.urdf_path = cfg.urdf_path or default_urdf_path()
        if not self.urdf_path:
            _fail('urdf_path', cfg.urdf_path, 'empty and no default puma560.urdf found '
                  '(set PUMA_SIM_URDF or pass the path)')
        self.physics_dt = float(cfg.physics_dt)
        self.control_period = float(cfg.control_period)
        self.substeps = cfg.substeps
        self.client_id = -1
        self.client_id = p.connect(p.GUI if cfg.gui else p.DIRECT)
        if self.client_id < 0:
            raise RuntimeError('could not start a PyBullet physics client')
        try:
            self._build()
        except BaseException:
            self.close()
            raise
        self.reset(np.asarray(cfg.q_home, dtype=float))

    # ------------------------------------------------------------------ construction
    def _build(self) -> None:
        cfg, cid = self.config, self.client_id
        p.setGravity(0.0, 0.0, float(cfg.gravity_z), physicsClientId=cid)
        p.setTimeStep(self.physics_dt, physicsClientId=cid)
        p.setPhysicsEngineParameter(numSolverIterations=int(cfg.solver_iterations),
                                    solverResidualThreshold=float(cfg.solver_residual_threshold),
                                    numSubSteps=0, deterministicOverlappingPairs=1,
                                    physicsClientId=cid)
        # Inertia from the file (not from collision shapes); no merging of fixed links.
        self.robot_id = p.loadURDF(self.urdf_path, basePosition=[0.0, 0.0, 0.0],
                                   useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE,
                                   physicsClientId=cid)
        rid = self.robot_id
        n = p.getNumJoints(rid, physicsClientId=cid)
        infos = [p.getJointInfo(rid, j, physicsClientId=cid) for j in range(n)]
        self.joint_index = {i[1].decode(): i[0] for i in infos}
        self.link_index = {i[12].decode(): i[0] for i in infos}
        self._parent = {i[0]: i[16] for i in infos}
        for name in ARM_JOINTS + LOAD_CELL_JOINTS + (WRIST_SENSOR_JOINT,):
            if name not in self.joint_index:
                raise ValueError(f'urdf_path = {self.urdf_path!r}: no joint {name!r}')
        for name in (FINGER_LINK, TIP_LINK, CONTACT_LINK):
            if name not in self.link_index:
                raise ValueError(f'urdf_path = {self.urdf_path!r}: no link {name!r}')
        self.arm_idx = [self.joint_index[j] for j in ARM_JOINTS]
        self.cell_idx = [self.joint_index[j] for j in LOAD_CELL_JOINTS]
        self.movable_idx = [i[0] for i in infos if i[2] != p.JOINT_FIXED]
        if self.movable_idx != self.arm_idx + self.cell_idx:
            raise ValueError(f'urdf_path = {self.urdf_path!r}: movable joints '
                             f'{[infos[j][1].decode() for j in self.movable_idx]} are not '
                             f'{ARM_JOINTS + LOAD_CELL_JOINTS}')
        self.wrist_idx = self.joint_index[WRIST_SENSOR_JOINT]
        self.finger_idx = self.link_index[FINGER_LINK]
        self.tip_idx = self.link_index[TIP_LINK]
        self.contact_idx = self.link_index[CONTACT_LINK]
        self.joint_lower = np.array([infos[j][8] for j in self.arm_idx])
        self.joint_upper = np.array([infos[j][9] for j in self.arm_idx])
        urdf_effort = np.array([infos[j][10] for j in self.arm_idx])
        # Saturation at the URDF effort limits; a joint without one falls back to the table.
        self.torque_limits = np.where(urdf_effort > 0.0, urdf_effort, np.array(PEAK_TORQUE))

        self.urdf_fixes = self._fix_inertials()
        self._inertial_frames = {}
        for j in range(n):
            info = p.getDynamicsInfo(rid, j, physicsClientId=cid)
            self._inertial_frames[j] = (np.array(info[3]), np.array(
                p.getMatrixFromQuaternion(info[4])).reshape(3, 3))
            if j == self.contact_idx:
                # finger_contact's link frame in its centre-of-mass frame (for the push).
                self._contact_from_com = p.invertTransform(info[3], info[4])
        for link in [-1] + list(range(n)):
            p.changeDynamics(rid, link, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0, physicsClientId=cid)
        # Torque control: switch off the default velocity motors (re-armed as friction).
        p.setJointMotorControlArray(rid, self.movable_idx, p.VELOCITY_CONTROL,
                                    targetVelocities=[0.0] * len(self.movable_idx),
                                    forces=[0.0] * len(self.movable_idx), physicsClientId=cid)
        p.enableJointForceTorqueSensor(rid, self.wrist_idx, True, physicsClientId=cid)
        info = p.getDynamicsInfo(rid, self.wrist_idx, physicsClientId=cid)
        self._wrist_p_inertial = np.array(info[3])            # link frame <- COM, m
        px, py, pz = info[3]     # cross(p, f) = P f: a matrix product costs 1/15 of np.cross
        self._wrist_p_cross = np.array([[0.0, -pz, py], [pz, 0.0, -px], [-py, px, 0.0]])
        self._wrist_r_inertial = np.array(p.getMatrixFromQuaternion(info[4])).reshape(3, 3)
        # Tip friction 1 and no restitution: the environment body's values rule the contact.
        p.changeDynamics(rid, self.tip_idx, lateralFriction=1.0, rollingFriction=0.0,
                         spinningFriction=0.0, restitution=0.0, physicsClientId=cid)

        # Load cells: sprung mass = everything beyond each prismatic joint.
        masses = {j: p.getDynamicsInfo(rid, j, physicsClientId=cid)[0] for j in range(n)}
        self.load_cell_mass = np.array([sum(masses[k] for k in range(n)
                                            if self._in_subtree(k, j)) for j in self.cell_idx])
        self.tool_mass = sum(masses[k] for k in range(n) if self._in_subtree(k, self.wrist_idx))
        self.k_s = float(cfg.k_s)
        self.c_s = 2.0 * cfg.load_cell_damping_ratio * np.sqrt(self.k_s * self.load_cell_mass)
        # The spring is explicit (symplectic Euler): a = w dt must satisfy
        # a^2 + 4 zeta a < 4; demand 3/4 of that for margin (contact stiffens the tip).
        a = math.sqrt(self.k_s / float(self.load_cell_mass.min())) * self.physics_dt
        zeta = float(cfg.load_cell_damping_ratio)
        if a * a + 4.0 * zeta * a >= 3.0:
            _fail('k_s', cfg.k_s, f'too stiff for physics_dt = {self.physics_dt} with the '
                  f'{1e3 * self.load_cell_mass.min():.0f} g sprung mass and damping ratio '
                  f'{zeta}: need (w dt)^2 + 4 zeta w dt < 3, have {a * a + 4 * zeta * a:.3g}')

        self.environment_ids = {}
        for name, spec in cfg.environment.items():
            self.environment_ids[name] = self._create_object(spec)
        self._env_ids = list(self.environment_ids.values())

        self._friction_scale = float(cfg.friction_scale)
        self._breakaway = [self._friction_scale * v for v in BREAKAWAY_TORQUE]
        self._coulomb_pos = [self._friction_scale * v for v in COULOMB_POSITIVE]
        self._coulomb_neg = [self._friction_scale * v for v in COULOMB_NEGATIVE]
        self._viscous = [self._friction_scale * v for v in VISCOUS]
        self._rng = np.random.default_rng(int(cfg.noise_seed))
        self._bias = np.asarray(cfg.load_cell_bias, dtype=float)
        if cfg.gui:
            p.resetDebugVisualizerCamera(1.6, 60.0, -25.0, [0.4, -0.1, 0.4],
                                         physicsClientId=cid)

    def _in_subtree(self, link: int, root: int) -> bool:
        while link >= 0:
            if link == root:
                return True
            link = self._parent[link]
        return False

    def _fix_inertials(self) -> list:
        """Make PyBullet's link inertias those of the file (as Pinocchio reads them)."""
        fixes = []
        cid, rid = self.client_id, self.robot_id
        inertials = _urdf_inertials(self.urdf_path)
        for name, j in self.link_index.items():
            info = p.getDynamicsInfo(rid, j, physicsClientId=cid)
            spec = inertials.get(name, 'absent')
            if spec is None:
                if info[0] != 0.0:
                    p.changeDynamics(rid, j, mass=0.0, localInertiaDiagonal=[0.0, 0.0, 0.0],
                                     physicsClientId=cid)
                    fixes.append(f'{name}: no <inertial>; PyBullet mass {info[0]} kg set to 0')
            elif spec != 'absent':
                mass, diag, off = spec
                if off == 0.0 and not np.allclose(info[2], diag, rtol=1e-9, atol=0.0):
                    p.changeDynamics(rid, j, localInertiaDiagonal=list(diag),
                                     physicsClientId=cid)
                    fixes.append(f'{name}: PyBullet inertia {tuple(info[2])} restored to the '
                                 f"file's {diag} (it violates the triangle inequality)")
        return fixes

    def _create_object(self, spec: ObjectSpec) -> int:
        cid = self.client_id
        rot = spec.rotation()
        if spec.shape == 'box':
            half = [0.5 * float(s) for s in spec.size]
            col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half,
                                      rgbaColor=[0.7, 0.6, 0.45, 1.0], physicsClientId=cid)
        else:
            col = p.createCollisionShape(p.GEOM_CYLINDER, radius=float(spec.radius),
                                         height=float(spec.length), physicsClientId=cid)
            vis = p.createVisualShape(p.GEOM_CYLINDER, radius=float(spec.radius),
                                      length=float(spec.length),
                                      rgbaColor=[0.5, 0.6, 0.7, 1.0], physicsClientId=cid)
        body = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                                 baseVisualShapeIndex=vis,
                                 basePosition=[float(c) for c in spec.center],
                                 baseOrientation=_quaternion_from_matrix(rot),
                                 physicsClientId=cid)
        p.changeDynamics(body, -1, contactStiffness=float(spec.stiffness),
                         contactDamping=float(spec.damping),
                         lateralFriction=float(spec.friction), rollingFriction=0.0,
                         spinningFriction=0.0, restitution=0.0, physicsClientId=cid)
        return body

    # ------------------------------------------------------------------ life cycle
    def close(self) -> None:
        """Disconnect the physics client (idempotent)."""
        if self.client_id >= 0:
            try:
                p.disconnect(physicsClientId=self.client_id)
            except p.error:
                pass
            self.client_id = -1

    def __enter__(self) -> 'PumaSimulation':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def reset(self, q: Optional[Vector] = None, qd: Optional[Vector] = None) -> None:
        """
        Put the arm at q (rad, default q_home) with velocity qd (rad/s, default 0).

        Load cells at zero deflection, time 0, no external force, zero applied torque.
        """
        q = _check_vector('q', self.config.q_home if q is None else q, 6)
        qd = np.zeros(6) if qd is None else _check_vector('qd', qd, 6)
        margin = 1e-9
        bad = np.flatnonzero((q < self.joint_lower - margin) | (q > self.joint_upper + margin))
        if bad.size:
            j = int(bad[0])
            _fail(f'q[{j}]', float(q[j]), f'outside the joint limits [{self.joint_lower[j]:.6g}'
                  f', {self.joint_upper[j]:.6g}] rad')
        cid, rid = self.client_id, self.robot_id
        for j, qj, vj in zip(self.arm_idx, q, qd):
            p.resetJointState(rid, j, float(qj), float(vj), physicsClientId=cid)
        for j in self.cell_idx:
            p.resetJointState(rid, j, 0.0, 0.0, physicsClientId=cid)
        self._steps = 0
        self._physics_steps = 0
        self._friction_fmax = None
        self._applied = np.zeros(6)
        self._forces = [0.0] * len(self.movable_idx)
        self._ext_force = None
        self._ext_end = 0
        self._contacts_valid = False
        self._update_state()

    # ------------------------------------------------------------------ stepping
    def step(self, tau: Vector) -> np.ndarray:
        """
        Apply arm torques tau (6,), N m, for one control period; return them saturated.

        tau is clipped to +/- torque_limits (the PUMA peak torques) and held constant over
        the `substeps` physics steps. Non-finite or mis-shaped input raises ValueError (the
        simulation is not advanced).
        """
        tau = np.asarray(tau, dtype=float)
        # ndarray methods, not np.all / np.clip: their wrappers cost ~10 us per tick here
        if tau.shape != (6,) or not np.isfinite(tau).all():
            _fail('tau', tau.tolist(), 'must be 6 finite joint torques (N m)')
        applied = tau.clip(-self.torque_limits, self.torque_limits)
        self._applied = applied
        cid, rid = self.client_id, self.robot_id
        movable, arm, tip = self.movable_idx, self.arm_idx, self.tip_idx
        forces = self._forces
        forces[:6] = applied.tolist()
        k_s = self.k_s
        c_x, c_y, c_z = (float(c) for c in self.c_s)
        friction = self.config.friction_enabled
        v_stick = float(self.config.friction_stick_velocity)
        zeros6 = [0.0] * 6
        get_states, set_motors, step_sim = (p.getJointStates, p.setJointMotorControlArray,
                                            p.stepSimulation)
        torque_mode, velocity_mode = p.TORQUE_CONTROL, p.VELOCITY_CONTROL
        for _ in range(self.substeps):
            states = get_states(rid, movable, physicsClientId=cid)
            sx, sy, sz = states[6], states[7], states[8]
            forces[6] = -k_s * sx[0] - c_x * sx[1]
            forces[7] = -k_s * sy[0] - c_y * sy[1]
            forces[8] = -k_s * sz[0] - c_z * sz[1]
            set_motors(rid, movable, torque_mode, forces=forces, physicsClientId=cid)
            if friction:
                fmax = []
                for i in range(6):
                    v = states[i][1]
                    if -v_stick <= v <= v_stick:
                        fmax.append(self._breakaway[i])
                    elif v > 0.0:
                        fmax.append(self._coulomb_pos[i] + self._viscous[i] * v)
                    else:
                        fmax.append(self._coulomb_neg[i] - self._viscous[i] * v)
                if fmax != self._friction_fmax:       # all stuck: nothing changes
                    set_motors(rid, arm, velocity_mode, targetVelocities=zeros6, forces=fmax,
                               physicsClientId=cid)
                    self._friction_fmax = fmax
            if self._ext_force is not None:
                if self._physics_steps < self._ext_end:
                    com = p.getLinkState(rid, self.contact_idx, computeForwardKinematics=True,
                                         physicsClientId=cid)
                    pos = p.multiplyTransforms(com[0], com[1], *self._contact_from_com)[0]
                    p.applyExternalForce(rid, tip, self._ext_force, pos, p.WORLD_FRAME,
                                         physicsClientId=cid)
                else:
                    self._ext_force = None
            step_sim(physicsClientId=cid)
            self._physics_steps += 1
        self._steps += 1
        self._contacts_valid = True
        self._update_state()
        return applied.copy()

    def _update_state(self) -> None:
        cid, rid = self.client_id, self.robot_id
        states = p.getJointStates(rid, self.movable_idx, physicsClientId=cid)
        # One array (position, velocity, applied motor torque per movable joint), then
        # columns: five arrays from lists cost twice as much, every tick.
        table = np.array([(s[0], s[1], s[3]) for s in states]).T
        self._q, self._qd, self._friction_torque = table[0, :6], table[1, :6], table[2, :6]
        self._delta, self._delta_dot = table[0, 6:9], table[1, 6:9]
        reading = self.k_s * self._delta + self._bias
        if self.config.load_cell_noise_std > 0.0:
            reading = reading + self._rng.normal(0.0, self.config.load_cell_noise_std, 3)
        self._reading = reading
        self._wrist = None      # read when asked for (wrist_wrench): most runs never do

    # ------------------------------------------------------------------ external push
    def apply_external_force(self, force_R0: Vector, duration: float = math.inf) -> None:
        """
        Push the tip with force_R0 (3,), N, in R0, at finger_contact, for `duration` s.

        The force acts on the finger_tip body (beyond the load cells, so they sense it) and
        starts with the next physics step; it lasts ceil(duration / physics_dt) physics steps
        (math.inf: until replaced). A new call replaces the previous push; a zero force ends
        it.
        """
        f = _check_vector('force_R0', force_R0, 3)
        duration = _check_scalar('duration', duration, 0.0) if duration != math.inf \
            else math.inf
        if not np.any(f) or duration == 0.0:
            self._ext_force = None
            return
        self._ext_force = f.tolist()
        self._ext_end = (self._physics_steps + math.ceil(duration / self.physics_dt - 1e-9)
                         if math.isfinite(duration) else math.inf)

    def set_external_force(self, force_R0: Vector) -> None:
        """Push the tip with force_R0 (N, R0) until replaced; zero removes the push."""
        self.apply_external_force(force_R0, math.inf)

    def external_force(self) -> np.ndarray:
        """Return the push that the next physics step applies (3,), N, R0 (zero if none)."""
        if self._ext_force is None or self._physics_steps >= self._ext_end:
            return np.zeros(3)
        return np.array(self._ext_force)

    # ------------------------------------------------------------------ getters
    @property
    def time(self) -> float:
        """Return the simulated time since the last reset, s (control steps * period)."""
        return self._steps * self.control_period

    @property
    def steps(self) -> int:
        """Return the number of control steps since the last reset."""
        return self._steps

    def joint_state(self) -> tuple:
        """(q, qd) of the six arm joints: rad, rad/s."""
        return self._q.copy(), self._qd.copy()

    def applied_torque(self) -> np.ndarray:
        """Arm torque applied over the last control period, after saturation (6,), N m."""
        return self._applied.copy()

    def friction_torque(self) -> np.ndarray:
        """Joint friction torque of the last physics step (6,), N m, opposing motion (0: off)."""
        return self._friction_torque.copy()

    def load_cell_deflection(self) -> np.ndarray:
        """Deflections delta of the three load cells (3,), m, finger axes."""
        return self._delta.copy()

    def load_cell_velocity(self) -> np.ndarray:
        """Deflection rates of the three load cells (3,), m/s, finger axes."""
        return self._delta_dot.copy()

    def load_cell_readings(self) -> np.ndarray:
        """
        Raw finger sensor r = k_s * delta + bias + noise (3,), N, finger axes.

        r is the force the environment exerts on the tip (plus the sprung mass's weight and
        inertia); the finger applies -r to the environment.
        """
        return self._reading.copy()

    def wrist_wrench(self) -> np.ndarray:
        """
        Force wrist reading (fx, fy, fz, mx, my, mz), N / N m, wrist_ft_sensor frame.

        The wrench the tool exerts on the wrist, moments about the sensor frame origin:
        quasi-statically the environment's wrench on the tip plus the tool's weight.
        """
        if self._wrist is None:
            # The joint reaction of the last physics step (it changes only with the next).
            raw = p.getJointState(self.robot_id, self.wrist_idx,
                                  physicsClientId=self.client_id)[2]
            # PyBullet reports the wrench of the wrist ON the sensor link, in that link's
            # inertial (centre-of-mass) frame and about its centre of mass. Report the tool
            # ON the wrist, in the link frame, about the link frame origin (test_sensors.py).
            f = -(self._wrist_r_inertial @ np.asarray(raw[:3]))
            m = -(self._wrist_r_inertial @ np.asarray(raw[3:])) + self._wrist_p_cross @ f
            self._wrist = np.concatenate([f, m])
        return self._wrist.copy()

    def _tip_contacts(self) -> list:
        if not self._contacts_valid:
            return []
        cid, rid = self.client_id, self.robot_id
        points = []
        for body in self._env_ids:
            points.extend(p.getContactPoints(rid, body, self.tip_idx, -1, physicsClientId=cid))
        return points

    def contact_wrench_true(self) -> np.ndarray:
        """
        Wrench the tip applies to the environment (6,), R0, moments about finger_contact.

        Sum of normal and friction forces of PyBullet's contact points of the last physics
        step. For logging and metrics only: no real sensor measures it.
        """
        origin = self.tip_pose().position
        force = np.zeros(3)
        moment = np.zeros(3)
        for c in self._tip_contacts():
            # contactNormalOnB points from the environment (B) to the tip (A): the normal
            # force on the tip is +normalForce * n; the tip pushes the environment with -.
            f_on_tip = (c[9] * np.asarray(c[7]) + c[10] * np.asarray(c[11])
                        + c[12] * np.asarray(c[13]))
            force -= f_on_tip
            rx, ry, rz = np.asarray(c[5]) - origin      # r x f written out: np.cross costs
            fx, fy, fz = f_on_tip                       # ~40 us here, per contact point
            moment -= np.array((ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx))
        return np.concatenate([force, moment])

    def in_contact(self) -> bool:
        """Return True if the tip pressed on an environment body in the last physics step."""
        return any(c[9] > 0.0 for c in self._tip_contacts())

    def _link_frame(self, link: int, velocity: bool = False) -> tuple:
        """
        (position, R0 <- link rotation[, v, w]) of a link frame, in double precision.

        PyBullet's worldLinkFrame outputs carry about 2e-7 rounding (a single-precision
        step); its centre-of-mass frame is exact, so the link frame is computed from that
        and the (constant) local inertial frame.
        """
        s = p.getLinkState(self.robot_id, link, computeLinkVelocity=velocity,
                           computeForwardKinematics=True, physicsClientId=self.client_id)
        r_com = np.array(p.getMatrixFromQuaternion(s[1])).reshape(3, 3)
        p_in, r_in = self._inertial_frames[link]
        rot = r_com @ r_in.T
        pos = np.array(s[0]) - rot @ p_in
        if not velocity:
            return pos, rot
        w = np.array(s[7])
        return pos, rot, np.array(s[6]) + np.cross(w, pos - np.array(s[0])), w

    def tip_pose(self) -> Pose:
        """Pose of finger_contact in R0 (its axes are the finger axes)."""
        pos, rot = self._link_frame(self.contact_idx)
        return Pose(pos, np.array(_quaternion_from_matrix(rot)), rot)

    def tip_velocity(self) -> tuple:
        """(linear m/s, angular rad/s) velocity of finger_contact in R0."""
        return self._link_frame(self.contact_idx, velocity=True)[2:]

    def finger_rotation(self) -> np.ndarray:
        """R0 <- finger frame (3x3): turns load-cell readings into R0."""
        return self._link_frame(self.finger_idx)[1]
