"""
Torque-controlled PUMA 560 in MuJoCo: a second plant with PumaSimulation's interface.

Pure simulation (numpy + mujoco, no ROS). `MujocoSimulation(SimulationConfig())` loads the
same URDF (cosmos_description: urdf/puma560.urdf) with MuJoCo's URDF importer (compiler
options discardvisual, fusestatic="false" so that every URDF link stays a body, and
balanceinertia, see 'URDF checks'), adds the environment bodies, a site and force/torque
sensors on the force wrist, and runs it in its own MjModel / MjData (several can live in
one process). Fixed base at the origin of R0, gravity along -z0. The settings are
puma_sim.config's, the robot's facts those of the robot description, as for
puma_sim.simulation.PumaSimulation, whose public methods and properties this class has.

Time: `step(tau)` holds the six arm torques (N m, saturated at the URDF effort limits) for
one control period = `substeps` physics steps of `physics_dt`, as mj_step with the Euler
integrator: semi-implicit (symplectic) Euler, the velocity first, then the position with
the new velocity, i.e. PyBullet's scheme. Its implicit treatment of joint damping is
switched off (mjDSBL_EULERDAMP), so the load-cell dampers are explicit as in PyBullet.
Getters read the state at the end of the last step.

Frames, units and signs: those of puma_sim.simulation (module docstring), unchanged:
  R0 base frame, z0 up; finger (axes of link6, z along the finger, away from the wrist);
  finger_contact (the operational point, `tip_pose()`); wrist_ft_sensor (the force wrist).
  load_cell_readings()  r = k_s delta + bias + noise (3,), N, finger axes: the force the
      environment exerts on the tip plus the sprung masses' weight (finger down, pressing
      with F on the table: r_z = -F + 0.196 N).
  wrist_wrench()  (f, m) of the tool ON the wrist, wrist_ft_sensor axes, moments about its
      origin: MuJoCo's 'force' and 'torque' sensors at a site at that origin give the
      parent-on-child (wrist on tool) interaction wrench (checked against statics in
      test_mujoco_plant.py); the plant reports their negation.
  contact_wrench_true()  what the tip applies to the environment, R0, moments about
      finger_contact, from mj_contactForce of the tip's contacts of the last physics step.
MuJoCo evaluates the sensors and contacts of a physics step at the state at its start, as
PyBullet does for its joint reaction and contact points.

Finger force sensor: finger_load_cell_x/y/z are MuJoCo joint springs (stiffness k_s,
springref 0) with joint damping c_s = 2 zeta sqrt(k_s m_i), m_i the sprung mass (the MuJoCo
subtree mass beyond the cell), both explicit (the Euler integrator with eulerdamp off), so
they are exactly PumaSimulation's -k_s delta - c_s delta_dot; the same stability bound
refuses the same k_s. Each cell stops at +/- 5 mm (URDF limit, a MuJoCo joint limit).

Contact model (MuJoCo soft contact, elliptic friction cone, condim 3). MuJoCo finds each
contact row's force f from R f = a_ref - a (R: regulariser, a: the row's acceleration),
a_ref = -B v - K d r (v: normal velocity, r: signed distance, < 0 in penetration), with
the impedance d = solimp (here constant: dmin = dmax = d), R = (1 - d) / d A^, A^ the
row's constant inverse-inertia estimate (the tip body's body_invweight0, read from the
compiled model), and, for solref = (-k, -b) (direct mode), K = k / d^2, B = b / d. So
    f = [k (-r) - b v] / ((1 - d) A^)  -  m_v a,      m_v = d / ((1 - d) A^).
Choosing k = k_e (1 - d) A^ and b = c_e (1 - d) A^ gives exactly the environment's spring
k_e (N/m) and damper c_e (N s/m), plus a virtual mass m_v that the contact adds to the tip
along the normal. At rest (a = 0) the force is k_e times the penetration, exactly (no slop,
unlike PyBullet's 10 um). The damper is explicit (v from the start of the step), so the tip
(apparent mass M = m_tip + m_v, springs k_e + k_s, dampers c_e + c_s) is stable only for
(K h^2 + 2 C h) / M < 4; the plant chooses m_v = (K h^2 + 2 C h) / 3 per body (3/4 of the
bound, ignoring the tip's own 20 g) and d = m_v A^ / (1 + m_v A^); for the default bodies
(k_e 1e5, c_e 500, h 0.5 ms) m_v = 0.19 kg, d = 0.90. A body needing d > 0.999 (c_e
above about 6e4 N s/m at 0.5 ms) is refused. Friction rows: R_t = R / impratio with
impratio = 10, so a sticking tip creeps at v_t = f_t / (10 c_e) (2e-4 m/s at 1 N); the
cone is the body's Coulomb coefficient (the environment geom has the higher priority, so
its solref, solimp and friction rule the contact). The finger sees k_zf = (1/k_s +
1/k_e)^-1, as with PyBullet.

Joint friction (optional, the robot description's values times friction_scale): MuJoCo's
dof frictionloss (a velocity-level constraint solved with the contacts, bounded by
+/- frictionloss), set before every physics step to PumaSimulation's bound: the breakaway
torque for |qd| <= friction_stick_velocity, else the Coulomb torque of the direction of
motion + viscous * |qd|. The constraint is soft (solreffriction = (tc, 1), tc = 2
physics_dt, the smallest MuJoCo accepts; solimpfriction d = 0.9999, MuJoCo's largest): a
stuck joint creeps at v = tau R / B = tau (1 - d) A^ tc / 2 (A^ = dof_invweight0): 2e-4
rad/s on joint 6 at 1.1 N m (A^ = 4e3), 1e-7 rad/s on joint 1; PyBullet's motor holds to
about 1e-10 rad/s. The creep must stay below friction_stick_velocity, or the bound drops
to the Coulomb torque (joints 4-6: below the breakaway torque) and the joint breaks away.

Rotor inertia: config.rotor_inertia (kg m^2, joint side, None: none) is each arm joint's
MuJoCo `armature`, added to the diagonal of M(q). PumaSimulation refuses it.

Where it differs from PumaSimulation: the contact's explicit damper with the virtual normal
mass m_v (PyBullet's implicit damper acts as an added mass h (c_e + h k_e), 0.28 kg for the
default table; the quasi-static force is the same), no resting slop, tangential creep while
sticking (PyBullet's friction is a hard velocity constraint), the soft joint friction's
creep, rotor inertia, and no GUI (gui=True is refused). Free motion is the same ODE and the
same integrator: the joint trajectories agree to rounding (1e-14 rad over 1 s).

URDF checks made at load time (`urdf_fixes` lists what was changed):
  * Every arm joint must state its effort limit (puma_sim.plant.urdf_effort_limits,
    shared with PumaSimulation); it is the saturation.
  * MuJoCo refuses an inertia that violates the triangle inequality (link3 of the AKB
    table), unless balanceinertia is set, which changes it; the compiled model's inertia is
    then restored to the file's (rotated into MuJoCo's principal axes) so the plant has the
    same M(q) as the Pinocchio model of the controller, and mj_setConst recomputes the
    derived constants.
"""

from __future__ import annotations

import copy
import math
from typing import Optional
import xml.etree.ElementTree as ElementTree

# MuJoCo is this plant's engine and only this plant's (the PyBullet plant runs without it).
import mujoco
import numpy as np
from puma_sim.config import _fail, config_robot, ObjectSpec, SimulationConfig, Vector
from puma_sim.plant import (load_cell_damping, PlantState, Pose, quaternion_from_matrix,
                            urdf_effort_limits, urdf_inertials)

IMPRATIO = 10.0           # friction-row regulariser R_t = R / IMPRATIO (module docstring)
FRICTION_IMPEDANCE = 0.9999  # solimp d of the joint frictionloss constraints (MuJoCo max)
MAX_CONTACT_IMPEDANCE = 0.999


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF rotation R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), \
        math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _urdf_inertia_tensors(path: str) -> dict:
    """Link name -> (3x3 inertia about the COM in the link frame) for links with one."""
    out = {}
    for link in ElementTree.parse(path).getroot().iter('link'):
        inertial = link.find('inertial')
        if inertial is None or inertial.find('inertia') is None:
            continue
        a = {k: float(inertial.find('inertia').get(k, 0.0))
             for k in ('ixx', 'iyy', 'izz', 'ixy', 'ixz', 'iyz')}
        tensor = np.array([[a['ixx'], a['ixy'], a['ixz']], [a['ixy'], a['iyy'], a['iyz']],
                           [a['ixz'], a['iyz'], a['izz']]])
        origin = inertial.find('origin')
        rpy = [float(v) for v in origin.get('rpy', '0 0 0').split()] if origin is not None \
            else [0.0, 0.0, 0.0]
        rot = _rpy_matrix(rpy)
        out[link.get('name')] = rot @ tensor @ rot.T
    return out


def _quat_matrix(quat_wxyz) -> np.ndarray:
    res = np.zeros(9)
    mujoco.mju_quat2Mat(res, np.asarray(quat_wxyz, dtype=float))
    return res.reshape(3, 3)


def contact_solref_solimp(stiffness: float, damping: float, k_s: float, c_s: float,
                          inv_weight: float, dt: float) -> tuple:
    """
    Return (solref, solimp, m_v) giving a MuJoCo contact the spring k_e and damper c_e.

    inv_weight: the contact's A^ (1/kg, the tip body's body_invweight0); dt: physics step,
    s. Derivation in the module docstring: m_v = (K dt^2 + 2 C dt) / 3 with K = k_e + k_s,
    C = c_e + c_s; d = m_v A^ / (1 + m_v A^); solref = (-k_e (1 - d) A^, -c_e (1 - d) A^).
    """
    big_k, big_c = stiffness + k_s, damping + c_s
    m_v = (big_k * dt * dt + 2.0 * big_c * dt) / 3.0
    d = m_v * inv_weight / (1.0 + m_v * inv_weight)
    scale = (1.0 - d) * inv_weight
    solref = [-stiffness * scale, -damping * scale]
    solimp = [d, d, 0.001, 0.5, 2.0]
    return solref, solimp, m_v


class MujocoSimulation(PlantState):
    """The PUMA 560 with force wrist and finger force sensor in its own MuJoCo model."""

    def __init__(self, config: Optional[SimulationConfig] = None):
        cfg = copy.deepcopy(config) if config is not None else SimulationConfig()
        cfg.validate()
        if cfg.gui:
            _fail('gui', cfg.gui, 'MujocoSimulation has no GUI; use gui=False')
        if cfg.tool_mass != 0.0:
            _fail('tool_mass', cfg.tool_mass, 'MujocoSimulation cannot mount a tool; use 0 '
                  'here, or the PyBullet plant (puma_sim.simulation.PumaSimulation)')
        self.config = cfg
        self.robot = config_robot(cfg)
        self.urdf_path = cfg.urdf_path or self.robot.urdf_path
        self.n = len(self.robot.arm_joints)
        with open(self.urdf_path) as f:
            if 'package://' in f.read():
                _fail('robot', cfg.robot, 'MujocoSimulation loads URDFs without package:// '
                      'meshes only (the PUMA 560); use the PyBullet plant '
                      '(puma_sim.simulation.PumaSimulation)')
        self.physics_dt = float(cfg.physics_dt)
        self.control_period = float(cfg.control_period)
        self.substeps = cfg.substeps
        self.model = None
        self.data = None
        self._build()
        self.reset(np.asarray(cfg.q_home, dtype=float))

    # ------------------------------------------------------------------ construction
    def _load_spec(self) -> mujoco.MjSpec:
        root = ElementTree.parse(self.urdf_path).getroot()
        ext = ElementTree.Element('mujoco')
        ElementTree.SubElement(ext, 'compiler', {
            'discardvisual': 'true', 'fusestatic': 'false', 'balanceinertia': 'true',
            'angle': 'radian'})
        root.insert(0, ext)
        return mujoco.MjSpec.from_string(ElementTree.tostring(root, encoding='unicode'))

    def _build(self) -> None:
        cfg, robot = self.config, self.robot
        arm_joints, cell_joints = robot.arm_joints, robot.load_cell_joints
        self.torque_limits = urdf_effort_limits(self.urdf_path, arm_joints)
        spec = self._load_spec()
        spec.option.timestep = self.physics_dt
        spec.option.gravity = [0.0, 0.0, float(cfg.gravity_z)]
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        spec.option.impratio = IMPRATIO
        spec.option.iterations = int(cfg.solver_iterations)
        spec.option.tolerance = float(cfg.solver_residual_threshold)
        bodies = {b.name: b for b in spec.bodies}
        joints = {j.name: j for j in spec.joints}
        for name in arm_joints + cell_joints:
            if name not in joints:
                raise ValueError(f'urdf_path = {self.urdf_path!r}: no joint {name!r}')
        finger, wrist = robot.sensor_frames['finger'], robot.sensor_frames['wrist']
        for name in (finger, wrist, robot.contact_frame):
            if name not in bodies:
                raise ValueError(f'urdf_path = {self.urdf_path!r}: no link {name!r}')
        site = bodies[wrist].add_site(name='wrist_ft_site', pos=[0.0, 0.0, 0.0],
                                      quat=[1.0, 0.0, 0.0, 0.0])
        for kind, sname in ((mujoco.mjtSensor.mjSENS_FORCE, 'wrist_force'),
                            (mujoco.mjtSensor.mjSENS_TORQUE, 'wrist_torque')):
            spec.add_sensor(name=sname, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE,
                            objname=site.name)
        for name, spec_obj in cfg.environment.items():
            self._add_object(spec, name, spec_obj)
        model = spec.compile()
        self.model = model
        self.data = mujoco.MjData(model)

        def jid(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

        def bid(name):
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

        self.arm_qpos = np.array([model.jnt_qposadr[jid(j)] for j in arm_joints])
        self.arm_dof = np.array([model.jnt_dofadr[jid(j)] for j in arm_joints])
        self.cell_qpos = np.array([model.jnt_qposadr[jid(j)] for j in cell_joints])
        self.cell_dof = np.array([model.jnt_dofadr[jid(j)] for j in cell_joints])
        if (model.nq != 9 or model.nv != 9
                or list(self.arm_dof) + list(self.cell_dof) != list(range(9))):
            raise ValueError(f'urdf_path = {self.urdf_path!r}: movable joints are not '
                             f'{arm_joints + cell_joints}')
        self.wrist_idx = bid(wrist)
        self.finger_idx = bid(finger)
        self.contact_idx = bid(robot.contact_frame)
        self.tip_idx = int(model.jnt_bodyid[jid(cell_joints[-1])])
        body = self.contact_idx
        while body not in (0, self.tip_idx):
            body = int(model.body_parentid[body])
        if body != self.tip_idx:
            raise ValueError(f'urdf_path = {self.urdf_path!r}: the contact frame '
                             f'{robot.contact_frame!r} is not carried by the load cells')
        self.tip_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == self.tip_idx]
        for g in self.tip_geoms:      # the environment's geoms (priority 1) rule the contact
            model.geom_priority[g] = 0
            model.geom_condim[g] = 3
        self.joint_lower = np.array([model.jnt_range[jid(j)][0] for j in arm_joints])
        self.joint_upper = np.array([model.jnt_range[jid(j)][1] for j in arm_joints])

        self.urdf_fixes = self._fix_inertials()
        rotor = np.zeros(self.n)
        if cfg.rotor_inertia is not None:
            rotor = np.asarray(cfg.rotor_inertia, dtype=float)
        self.rotor_inertia = rotor.copy()
        model.dof_armature[self.arm_dof] = rotor
        model.dof_armature[self.cell_dof] = 0.0
        mujoco.mj_setConst(model, self.data)

        # Load cells: sprung mass = everything beyond each prismatic joint.
        cell_bodies = [int(model.jnt_bodyid[jid(j)]) for j in cell_joints]
        self.load_cell_mass = np.array([model.body_subtreemass[b] for b in cell_bodies])
        self.tool_mass = float(model.body_subtreemass[self.wrist_idx])
        self.k_s = float(cfg.k_s)
        self.c_s = load_cell_damping(self.k_s, self.load_cell_mass,
                                     cfg.load_cell_damping_ratio, self.physics_dt, cfg.k_s)
        for j, dof, c in zip(cell_joints, self.cell_dof, self.c_s):
            model.jnt_stiffness[jid(j)] = self.k_s
            model.qpos_spring[model.jnt_qposadr[jid(j)]] = 0.0
            model.dof_damping[dof] = c
        model.dof_damping[self.arm_dof] = 0.0
        model.dof_frictionloss[:] = 0.0
        model.dof_solref[self.arm_dof] = [2.0 * self.physics_dt, 1.0]
        model.dof_solimp[self.arm_dof] = [FRICTION_IMPEDANCE, FRICTION_IMPEDANCE, 0.001, 0.5,
                                          2.0]

        # Environment contacts: k_e and c_e through solref / solimp (module docstring).
        self.contact_inv_weight = float(model.body_invweight0[self.tip_idx, 0])
        self.environment_ids = {}
        self.contact_virtual_mass = {}
        for name, spec_obj in cfg.environment.items():
            g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f'env_{name}')
            solref, solimp, m_v = contact_solref_solimp(
                float(spec_obj.stiffness), float(spec_obj.damping), self.k_s,
                float(self.c_s[2]), self.contact_inv_weight, self.physics_dt)
            if solimp[0] > MAX_CONTACT_IMPEDANCE:
                _fail(f'environment.{name}.damping', spec_obj.damping,
                      f"too large for MuJoCo's explicit contact damper at physics_dt = "
                      f'{self.physics_dt}: needs impedance {solimp[0]:.6f} > '
                      f'{MAX_CONTACT_IMPEDANCE}')
            model.geom_solref[g] = solref
            model.geom_solimp[g] = solimp
            self.environment_ids[name] = g
            self.contact_virtual_mass[name] = m_v
        self._env_geoms = set(self.environment_ids.values())

        self._set_friction(cfg, robot, np.array)
        self._rng = np.random.default_rng(int(cfg.noise_seed))
        self._bias = np.asarray(cfg.load_cell_bias, dtype=float)
        self._force_adr = int(model.sensor_adr[mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_SENSOR, 'wrist_force')])
        self._torque_adr = int(model.sensor_adr[mujoco.mj_name2id(
            model, mujoco.mjtObj.mjOBJ_SENSOR, 'wrist_torque')])
        # finger_contact in the tip body's frame (for the push's moment about the COM)
        self._contact_in_tip = np.array(model.body_pos[self.contact_idx])
        self._tip_ipos = np.array(model.body_ipos[self.tip_idx])

    def _add_object(self, spec: mujoco.MjSpec, name: str, obj: ObjectSpec) -> None:
        rot = obj.rotation()
        x, y, z, w = quaternion_from_matrix(rot)
        if obj.shape == 'box':
            kind = mujoco.mjtGeom.mjGEOM_BOX
            size = [0.5 * float(s) for s in obj.size]
        else:
            kind = mujoco.mjtGeom.mjGEOM_CYLINDER
            size = [float(obj.radius), 0.5 * float(obj.length), 0.0]
        spec.worldbody.add_geom(name=f'env_{name}', type=kind, size=size,
                                pos=[float(c) for c in obj.center], quat=[w, x, y, z],
                                friction=[float(obj.friction), 0.0, 0.0], condim=3,
                                priority=1)

    def _fix_inertials(self) -> list:
        """Restore the file's inertias where MuJoCo's balanceinertia changed them."""
        model, fixes = self.model, []
        tensors = _urdf_inertia_tensors(self.urdf_path)
        inertials = urdf_inertials(self.urdf_path)
        for name, tensor in tensors.items():
            b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            if b < 0 or inertials.get(name) is None:
                continue
            rot = _quat_matrix(model.body_iquat[b])
            local = rot.T @ tensor @ rot          # the file's tensor in MuJoCo's axes
            diag = np.diag(local).copy()
            off = np.abs(local - np.diag(diag)).max()
            if off > 1e-9 * max(1e-12, np.abs(diag).max()):
                raise ValueError(f'urdf_path = {self.urdf_path!r}: link {name!r}: MuJoCo '
                                 "chose inertial axes that are not the file's principal axes")
            if not np.allclose(model.body_inertia[b], diag, rtol=1e-9, atol=0.0):
                fixes.append(f'{name}: MuJoCo inertia {tuple(model.body_inertia[b].tolist())} '
                             f"(balanceinertia) restored to the file's {tuple(diag.tolist())}")
                model.body_inertia[b] = diag
        return fixes

    # ------------------------------------------------------------------ life cycle
    def close(self) -> None:
        """Release the model and data (idempotent)."""
        self.model = None
        self.data = None

    def reset(self, q: Optional[Vector] = None, qd: Optional[Vector] = None) -> None:
        """
        Put the arm at q (rad, default q_home) with velocity qd (rad/s, default 0).

        Load cells at zero deflection, time 0, no external force, zero applied torque.
        """
        q, qd = self._start_state(q, qd)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self.arm_qpos] = q
        d.qvel[self.arm_dof] = qd
        m.dof_frictionloss[:] = 0.0
        self._steps = 0
        self._physics_steps = 0
        self._applied = np.zeros(self.n)
        self._ext_force = None
        self._ext_end = 0
        self._contacts_valid = False
        self._friction_torque = np.zeros(self.n)
        self._update_state()

    # ------------------------------------------------------------------ stepping
    def step(self, tau: Vector) -> np.ndarray:
        """
        Apply arm torques tau (n,), N m, for one control period; return them saturated.

        tau is clipped to +/- torque_limits and held constant over the `substeps` physics
        steps. Non-finite or mis-shaped input raises ValueError (not advanced).
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (self.n,) or not np.isfinite(tau).all():
            _fail('tau', tau.tolist(), f'must be {self.n} finite joint torques (N m)')
        applied = tau.clip(-self.torque_limits, self.torque_limits)
        self._applied = applied
        m, d = self.model, self.data
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[self.arm_dof] = applied
        d.xfrc_applied[:] = 0.0
        friction = self.config.friction_enabled
        if not friction and self._ext_force is None:
            mujoco.mj_step(m, d, self.substeps)
            self._physics_steps += self.substeps
        else:
            v_stick = float(self.config.friction_stick_velocity)
            for _ in range(self.substeps):
                if friction:
                    v = d.qvel[self.arm_dof]
                    m.dof_frictionloss[self.arm_dof] = np.where(
                        np.abs(v) <= v_stick, self._breakaway,
                        np.where(v > 0.0, self._coulomb_pos + self._viscous * v,
                                 self._coulomb_neg - self._viscous * v))
                mujoco.mj_step1(m, d)        # kinematics of the current state
                push = self.external_force()
                if push.any():
                    rot = d.xmat[self.tip_idx].reshape(3, 3)
                    arm = rot @ (self._contact_in_tip - self._tip_ipos)
                    d.xfrc_applied[self.tip_idx, :3] = push
                    d.xfrc_applied[self.tip_idx, 3:] = np.cross(arm, push)
                else:
                    d.xfrc_applied[self.tip_idx] = 0.0
                    if self._ext_force is not None and self._physics_steps >= self._ext_end:
                        self._ext_force = None
                mujoco.mj_step2(m, d)
                self._physics_steps += 1
        self._steps += 1
        self._contacts_valid = True
        self._update_state()
        return applied.copy()

    def _update_state(self) -> None:
        d = self.data
        self._q = d.qpos[self.arm_qpos].copy()
        self._qd = d.qvel[self.arm_dof].copy()
        self._delta = d.qpos[self.cell_qpos].copy()
        self._delta_dot = d.qvel[self.cell_dof].copy()
        ft = np.zeros(self.n)
        if self._contacts_valid and d.nefc:
            types = d.efc_type[:d.nefc]
            rows = np.flatnonzero(types == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF)
            for r in rows:
                dof = int(d.efc_id[r])
                if dof < self.n:
                    ft[dof] = d.efc_force[r]
        self._friction_torque = ft
        reading = self.k_s * self._delta + self._bias
        if self.config.load_cell_noise_std > 0.0:
            reading = reading + self._rng.normal(0.0, self.config.load_cell_noise_std, 3)
        self._reading = reading
        self._kinematics_valid = False

    def _kinematics(self) -> None:
        """Forward kinematics and body velocities of the current state (d.qpos, d.qvel)."""
        if not self._kinematics_valid:
            m, d = self.model, self.data
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_comVel(m, d)
            self._kinematics_valid = True

    def wrist_wrench(self) -> np.ndarray:
        """
        Force wrist reading (fx, fy, fz, mx, my, mz), N / N m, wrist_ft_sensor frame.

        The wrench the tool exerts on the wrist, moments about the sensor frame origin
        (zero until the first step).
        """
        s = self.data.sensordata
        if not self._contacts_valid:
            return np.zeros(6)
        return -np.concatenate([s[self._force_adr:self._force_adr + 3],
                                s[self._torque_adr:self._torque_adr + 3]])

    def _tip_contacts(self) -> list:
        """(contact index, force on the tip in R0, point in R0) of the last physics step."""
        if not self._contacts_valid:
            return []
        m, d = self.model, self.data
        out = []
        tip = set(self.tip_geoms)
        res = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if g1 in tip and g2 in self._env_geoms:
                sign = -1.0          # the contact force acts on geom2; geom1 gets its negative
            elif g2 in tip and g1 in self._env_geoms:
                sign = 1.0
            else:
                continue
            mujoco.mj_contactForce(m, d, i, res)
            frame = np.asarray(c.frame).reshape(3, 3)       # rows: normal, tangent1, tangent2
            out.append((res[0], sign * (frame.T @ res[:3]), np.array(c.pos)))
        return out

    def contact_wrench_true(self) -> np.ndarray:
        """
        Wrench the tip applies to the environment (6,), R0, moments about finger_contact.

        From mj_contactForce of the tip's contacts of the last physics step. For logging and
        metrics only.
        """
        origin = self.tip_pose().position
        force = np.zeros(3)
        moment = np.zeros(3)
        for _, f_on_tip, point in self._tip_contacts():
            force -= f_on_tip
            moment -= np.cross(point - origin, f_on_tip)
        return np.concatenate([force, moment])

    def in_contact(self) -> bool:
        """Return True if the tip pressed on an environment body in the last physics step."""
        return any(normal > 0.0 for normal, _, _ in self._tip_contacts())

    def _body_frame(self, body: int) -> tuple:
        """(position, R0 <- body rotation) of a body (URDF link) frame, current state."""
        self._kinematics()
        d = self.data
        return d.xpos[body].copy(), d.xmat[body].reshape(3, 3).copy()

    _link_frame = _body_frame      # PumaSimulation's name (tests read the wrist frame)

    def tip_pose(self) -> Pose:
        """Pose of finger_contact in R0 (its axes are the finger axes)."""
        pos, rot = self._body_frame(self.contact_idx)
        return Pose(pos, np.array(quaternion_from_matrix(rot)), rot)

    def tip_velocity(self) -> tuple:
        """(linear m/s, angular rad/s) velocity of finger_contact in R0."""
        self._kinematics()
        res = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY,
                                 self.contact_idx, res, 0)
        return res[3:].copy(), res[:3].copy()

    def finger_rotation(self) -> np.ndarray:
        """R0 <- finger frame (3x3): turns load-cell readings into R0."""
        return self._body_frame(self.finger_idx)[1]
