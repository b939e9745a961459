"""
Torque-controlled PUMA 560 in PyBullet: the plant of the COSMOS experiments (paper, sec. 6).

Pure simulation (numpy + pybullet, no ROS). `PumaSimulation(SimulationConfig())` loads
the robot description's URDF (cosmos_description: urdf/puma560.urdf) in its own PyBullet
physics client (DIRECT by default, so several simulations can live in one process), fixed
base at the origin of R0, gravity along -z0. The settings are puma_sim.config's; the
robot's facts (joint names, load cells, sensor and contact frames, friction, home pose,
k_s) come from the robot description, its limits (position, effort) from the URDF.

Time: `step(tau)` holds the six arm torques (N m, saturated at the URDF effort limits: the
PUMA peak torques) for one control period (default 5 ms, the COSMOS 200 Hz servo) =
`substeps` physics steps of `physics_dt` (default 0.5 ms). Getters read the state at the
end of the last step.

Frames (all right-handed, SI units; the names are the robot description's sensor_frames
and contact_frame):
  R0        base frame (URDF base_link): on the mounting surface, z0 up.
  finger    URDF link 'finger'; its axes are those of link6 (z along the finger, pointing
            away from the wrist). 'finger_contact' (the operational point, the sphere's far
            point on the finger axis) has the same orientation: `tip_pose()` returns it.
  wrist_ft_sensor  URDF link of the force wrist, 56 mm beyond the wrist centre, axes of link6.
The tip body (contacts, the external push) is the link the last load cell carries
(finger_tip).

Signs of the sensed forces (quasi-static, i.e. after transients):
  load_cell_readings()  r = k_s * delta (3,), N, finger axes: the force the ENVIRONMENT
      exerts ON the finger tip, plus the weight of the sprung mass (see below). The force
      the finger applies TO the environment is -r. Pressing straight down on the table
      with the finger pointing down gives r_z < 0 (about -F; z_finger points down).
      Each cell carries the mass beyond it (x: 24 g, y: 22 g, z: 20 g, plus a tool's), so
      r also holds m_i * (g - a)_i along its axis: with the finger vertical, r_z = -F +
      0.196 N.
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

Tool (SimulationConfig.tool_mass kg, tool_cog m; default none): a link 'tool' fixed to
finger_contact, its centre of mass at tool_cog in that frame (finger axes, origin at the
tip), inertia that of a 2 cm solid sphere of its mass; written into a copy of the URDF that
PyBullet loads. Being beyond the last load cell it is sprung mass of every cell (the
readings r hold its weight, load_cell_mass includes it, c_s is designed with it) and part
of the tool the force wrist carries (tool_mass attribute: 0.424 kg + the tool), inertia
included, so both sensors see its weight and its inertial forces as a real tool's. The
controller knows it only through its own parameters of the same names (tool_mass_kg,
tool_cog_m of the dynamics, servo and force_sensor nodes; cosmos_nodes.parameters.tool_specs).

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

Joint friction (optional: the robot description's friction times `friction_scale`): a
PyBullet velocity motor with target 0 whose maximum force is, per joint and physics step,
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
  * Every arm joint must state its effort limit (<limit effort=...>, N m): it is the
    saturation; a URDF without one is refused, naming the joint.
  * PyBullet gives a link without <inertial> 1 kg and unit inertia; such links (the
    massless frame finger_contact) are set to zero mass, as Pinocchio treats them.
  * PyBullet zeroes an inertia that violates the triangle inequality (link3 of the AKB
    table: 0.066 + 0.0125 < 0.086); the file's diagonal is restored so the plant has the
    same M(q) as the Pinocchio model of the controller.
"""

from __future__ import annotations

import copy
import os
import tempfile
from typing import Optional
import xml.etree.ElementTree as ElementTree

from cosmos_description import plant_urdf
import numpy as np
from puma_sim.config import (_fail, config_robot, ObjectSpec, SimulationConfig,
                             Vector)
from puma_sim.plant import (load_cell_damping, PlantState, Pose, quaternion_from_matrix,
                            urdf_effort_limits, urdf_inertials)
# PyBullet is this plant's engine and only this plant's (the MuJoCo plant runs without it).
import pybullet as p


class PumaSimulation(PlantState):
    """The PUMA 560 with force wrist and finger force sensor in its own PyBullet client."""

    def __init__(self, config: Optional[SimulationConfig] = None):
        cfg = copy.deepcopy(config) if config is not None else SimulationConfig()
        cfg.validate()
        if cfg.rotor_inertia is not None and np.any(np.asarray(cfg.rotor_inertia) != 0.0):
            _fail('rotor_inertia', cfg.rotor_inertia, 'PumaSimulation cannot model rotor '
                  'inertia (PyBullet has no joint armature); use None or zeros here, or the '
                  'MuJoCo plant (puma_sim.mujoco_plant.MujocoSimulation)')
        self.config = cfg
        self.robot = config_robot(cfg)
        # the robot's own URDF as PyBullet loads it (package:// meshes resolved)
        self.urdf_path = (plant_urdf(self.robot) if cfg.urdf_path in ('', self.robot.urdf_path)
                          else cfg.urdf_path)
        self.n = len(self.robot.arm_joints)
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
        self.robot_id = self._load_robot()
        rid = self.robot_id
        n = p.getNumJoints(rid, physicsClientId=cid)
        infos = [p.getJointInfo(rid, j, physicsClientId=cid) for j in range(n)]
        self.joint_index = {i[1].decode(): i[0] for i in infos}
        self.link_index = {i[12].decode(): i[0] for i in infos}
        self._parent = {i[0]: i[16] for i in infos}
        robot = self.robot
        arm_joints, cell_joints = robot.arm_joints, robot.load_cell_joints
        for name in arm_joints + cell_joints:
            if name not in self.joint_index:
                raise ValueError(f'urdf_path = {self.urdf_path!r}: no joint {name!r}')
        finger, wrist = robot.sensor_frames['finger'], robot.sensor_frames['wrist']
        for name in (finger, wrist, robot.contact_frame):
            if name not in self.link_index:
                raise ValueError(f'urdf_path = {self.urdf_path!r}: no link {name!r}')
        self.arm_idx = [self.joint_index[j] for j in arm_joints]
        self.cell_idx = [self.joint_index[j] for j in cell_joints]
        self.movable_idx = [i[0] for i in infos if i[2] != p.JOINT_FIXED]
        if self.movable_idx != self.arm_idx + self.cell_idx:
            raise ValueError(f'urdf_path = {self.urdf_path!r}: movable joints '
                             f'{[infos[j][1].decode() for j in self.movable_idx]} are not '
                             f'{arm_joints + cell_joints}')
        # A PyBullet joint's index is that of its child link: the force wrist is the joint
        # that carries the wrist sensor's frame, the tip body the link the last cell carries.
        self.wrist_idx = self.link_index[wrist]
        self.finger_idx = self.link_index[finger]
        self.tip_idx = self.cell_idx[-1]
        self.contact_idx = self.link_index[robot.contact_frame]
        if not self._in_subtree(self.contact_idx, self.tip_idx):
            raise ValueError(f'urdf_path = {self.urdf_path!r}: the contact frame '
                             f'{robot.contact_frame!r} is not carried by the load cells')
        self.joint_lower = np.array([infos[j][8] for j in self.arm_idx])
        self.joint_upper = np.array([infos[j][9] for j in self.arm_idx])
        # Saturation at the URDF effort limits (the peak torques); refused without them.
        self.torque_limits = urdf_effort_limits(self.urdf_path, arm_joints)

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
        self.c_s = load_cell_damping(self.k_s, self.load_cell_mass,
                                     cfg.load_cell_damping_ratio, self.physics_dt, cfg.k_s)

        self.environment_ids = {}
        for name, spec in cfg.environment.items():
            self.environment_ids[name] = self._create_object(spec)
        self._env_ids = list(self.environment_ids.values())

        self._set_friction(cfg, robot)
        self._rng = np.random.default_rng(int(cfg.noise_seed))
        self._bias = np.asarray(cfg.load_cell_bias, dtype=float)
        if cfg.gui:
            p.resetDebugVisualizerCamera(1.6, 60.0, -25.0, [0.4, -0.1, 0.4],
                                         physicsClientId=cid)

    #: m: the tool's inertia is that of a solid sphere of this radius (module docstring).
    _TOOL_RADIUS = 0.02

    def _load_robot(self) -> int:
        """Load the URDF; with a tool, a copy with the 'tool' link on the contact frame."""
        cfg = self.config
        kwargs = {'basePosition': [0.0, 0.0, 0.0], 'useFixedBase': True,
                  'flags': p.URDF_USE_INERTIA_FROM_FILE, 'physicsClientId': self.client_id}
        if float(cfg.tool_mass) == 0.0:
            return p.loadURDF(self.urdf_path, **kwargs)
        tree = ElementTree.parse(self.urdf_path)
        root = tree.getroot()
        names = {e.get('name') for e in root.iter('link')} | {
            e.get('name') for e in root.iter('joint')}
        contact = self.robot.contact_frame
        if contact not in names:
            raise ValueError(f'urdf_path = {self.urdf_path!r}: no link {contact!r}')
        if 'tool' in names or 'tool_joint' in names:
            raise ValueError(f'urdf_path = {self.urdf_path!r}: has a link or joint named '
                             "'tool'/'tool_joint' already: cannot mount tool_mass on it")
        m = float(cfg.tool_mass)
        inertia = 0.4 * m * self._TOOL_RADIUS ** 2
        cx, cy, cz = (float(c) for c in cfg.tool_cog)
        joint = ElementTree.SubElement(root, 'joint', name='tool_joint', type='fixed')
        ElementTree.SubElement(joint, 'parent', link=contact)
        ElementTree.SubElement(joint, 'child', link='tool')
        ElementTree.SubElement(joint, 'origin', xyz='0 0 0', rpy='0 0 0')
        link = ElementTree.SubElement(root, 'link', name='tool')
        inertial = ElementTree.SubElement(link, 'inertial')
        ElementTree.SubElement(inertial, 'origin', xyz=f'{cx!r} {cy!r} {cz!r}', rpy='0 0 0')
        ElementTree.SubElement(inertial, 'mass', value=repr(m))
        ElementTree.SubElement(inertial, 'inertia', ixx=repr(inertia), iyy=repr(inertia),
                               izz=repr(inertia), ixy='0', ixz='0', iyz='0')
        # Next to the original, so that any relative mesh path still resolves (the PUMA's
        # URDF has none: a read-only directory falls back to the temporary one).
        try:
            fd, path = tempfile.mkstemp(suffix='.urdf', prefix='.tool_',
                                        dir=os.path.dirname(os.path.abspath(self.urdf_path)))
        except OSError:
            fd, path = tempfile.mkstemp(suffix='.urdf', prefix='tool_')
        try:
            with os.fdopen(fd, 'wb') as f:
                tree.write(f)
            return p.loadURDF(path, **kwargs)
        finally:
            os.unlink(path)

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
        inertials = urdf_inertials(self.urdf_path)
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
                                 baseOrientation=quaternion_from_matrix(rot),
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
        q, qd = self._start_state(q, qd)
        cid, rid = self.client_id, self.robot_id
        for j, qj, vj in zip(self.arm_idx, q, qd):
            p.resetJointState(rid, j, float(qj), float(vj), physicsClientId=cid)
        for j in self.cell_idx:
            p.resetJointState(rid, j, 0.0, 0.0, physicsClientId=cid)
        self._steps = 0
        self._physics_steps = 0
        self._friction_fmax = None
        self._applied = np.zeros(self.n)
        self._forces = [0.0] * len(self.movable_idx)
        self._ext_force = None
        self._ext_end = 0
        self._contacts_valid = False
        self._update_state()

    # ------------------------------------------------------------------ stepping
    def step(self, tau: Vector) -> np.ndarray:
        """
        Apply arm torques tau (n,), N m, for one control period; return them saturated.

        tau is clipped to +/- torque_limits (the PUMA peak torques) and held constant over
        the `substeps` physics steps. Non-finite or mis-shaped input raises ValueError (the
        simulation is not advanced).
        """
        tau = np.asarray(tau, dtype=float)
        # ndarray methods, not np.all / np.clip: their wrappers cost ~10 us per tick here
        n = self.n
        if tau.shape != (n,) or not np.isfinite(tau).all():
            _fail('tau', tau.tolist(), f'must be {n} finite joint torques (N m)')
        applied = tau.clip(-self.torque_limits, self.torque_limits)
        self._applied = applied
        cid, rid = self.client_id, self.robot_id
        movable, arm, tip = self.movable_idx, self.arm_idx, self.tip_idx
        forces = self._forces
        forces[:n] = applied.tolist()
        ix, iy, iz = n, n + 1, n + 2      # the load cells follow the arm joints
        k_s = self.k_s
        c_x, c_y, c_z = (float(c) for c in self.c_s)
        friction = self.config.friction_enabled
        v_stick = float(self.config.friction_stick_velocity)
        zeros = [0.0] * n
        get_states, set_motors, step_sim = (p.getJointStates, p.setJointMotorControlArray,
                                            p.stepSimulation)
        torque_mode, velocity_mode = p.TORQUE_CONTROL, p.VELOCITY_CONTROL
        for _ in range(self.substeps):
            states = get_states(rid, movable, physicsClientId=cid)
            sx, sy, sz = states[ix], states[iy], states[iz]
            forces[ix] = -k_s * sx[0] - c_x * sx[1]
            forces[iy] = -k_s * sy[0] - c_y * sy[1]
            forces[iz] = -k_s * sz[0] - c_z * sz[1]
            set_motors(rid, movable, torque_mode, forces=forces, physicsClientId=cid)
            if friction:
                fmax = []
                for i in range(n):
                    v = states[i][1]
                    if -v_stick <= v <= v_stick:
                        fmax.append(self._breakaway[i])
                    elif v > 0.0:
                        fmax.append(self._coulomb_pos[i] + self._viscous[i] * v)
                    else:
                        fmax.append(self._coulomb_neg[i] - self._viscous[i] * v)
                if fmax != self._friction_fmax:       # all stuck: nothing changes
                    set_motors(rid, arm, velocity_mode, targetVelocities=zeros, forces=fmax,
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
        n = self.n
        self._q, self._qd, self._friction_torque = table[0, :n], table[1, :n], table[2, :n]
        self._delta, self._delta_dot = table[0, n:n + 3], table[1, n:n + 3]
        reading = self.k_s * self._delta + self._bias
        if self.config.load_cell_noise_std > 0.0:
            reading = reading + self._rng.normal(0.0, self.config.load_cell_noise_std, 3)
        self._reading = reading
        self._wrist = None      # read when asked for (wrist_wrench): most runs never do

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
        return Pose(pos, np.array(quaternion_from_matrix(rot)), rot)

    def tip_velocity(self) -> tuple:
        """(linear m/s, angular rad/s) velocity of finger_contact in R0."""
        return self._link_frame(self.contact_idx, velocity=True)[2:]

    def finger_rotation(self) -> np.ndarray:
        """R0 <- finger frame (3x3): turns load-cell readings into R0."""
        return self._link_frame(self.finger_idx)[1]
