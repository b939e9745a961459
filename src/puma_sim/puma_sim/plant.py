"""
What the plants share (PumaSimulation, MujocoSimulation), without a physics engine (numpy).

The two plants are siblings over this module: puma_sim.simulation (PyBullet) and
puma_sim.mujoco_plant (MuJoCo) each import it and their own engine, never each other, so
either runs without the other's engine installed (puma_sim.backends chooses one by name).

- ``urdf_effort_limits``, ``urdf_inertials``: what both read from the URDF (the peak
  torques, the links' inertias as the file states them);
- ``Pose``, ``quaternion_from_matrix``: a frame in R0 as both report it;
- ``load_cell_damping``: the load cells' damping c_s and the stability rule of their
  explicit springs;
- ``PlantState``: the push on the tip, the state getters, the checked start state of a
  reset and the context manager, on the state a plant keeps after each step:
  ``_steps``, ``_physics_steps``, ``control_period``, ``physics_dt``, ``_q``, ``_qd``,
  ``_applied``, ``_friction_torque``, ``_delta``, ``_delta_dot``, ``_reading``, the push
  ``_ext_force`` / ``_ext_end`` that the plant's step applies, ``config.q_home``,
  ``joint_lower`` / ``joint_upper`` and ``close``.

Units and frames: those of puma_sim.simulation's module docstring.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Tuple
import xml.etree.ElementTree as ElementTree

import numpy as np
from puma_sim.config import _check_scalar, _check_vector, _fail, Vector


def quaternion_from_matrix(r: np.ndarray) -> list:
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


def urdf_inertials(path: str) -> dict:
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


def urdf_effort_limits(path: str, joints: Tuple[str, ...]) -> np.ndarray:
    """
    Return the effort limits of `joints` (N m), from the URDF's <limit effort=...>.

    They are the drive's peak torques (the saturation). A joint that is missing or states
    no finite effort limit > 0 is refused: ValueError naming the file and the joint.
    """
    found = {j.get('name'): j for j in ElementTree.parse(path).getroot().iter('joint')}
    limits = []
    for name in joints:
        if name not in found:
            raise ValueError(f'urdf_path = {path!r}: no joint {name!r}')
        limit = found[name].find('limit')
        text = limit.get('effort') if limit is not None else None
        try:
            effort = float(text)
        except (TypeError, ValueError):
            effort = math.nan
        if not (math.isfinite(effort) and effort > 0.0):
            raise ValueError(f'urdf_path = {path!r}: joint {name!r} has no effort limit '
                             f'(<limit effort=...> = {text!r}; need a peak torque > 0, N m)')
        limits.append(effort)
    return np.array(limits)


@dataclass(frozen=True)
class Pose:
    """A frame in R0: position (m), quaternion (x, y, z, w) and rotation matrix R0 <- frame."""

    position: np.ndarray
    quaternion_xyzw: np.ndarray
    rotation: np.ndarray


def load_cell_damping(k_s: float, sprung_mass, damping_ratio: float, physics_dt: float,
                      k_s_value=None) -> np.ndarray:
    """
    Return c_s = 2 zeta sqrt(k_s m_i) (N s/m) of each load cell, after the stability check.

    The spring -k_s d - c_s d_dot is explicit (semi-implicit Euler at physics_dt): with
    a = w dt, w = sqrt(k_s / m_i), it is stable for a^2 + 4 zeta a < 4; demand 3/4 of that
    (contact stiffens the tip). ``sprung_mass``: (3,) kg beyond each cell. ValueError
    naming k_s (``k_s_value``: the value as given) otherwise.
    """
    masses = np.asarray(sprung_mass, dtype=float)
    a = math.sqrt(k_s / float(masses.min())) * physics_dt
    zeta = float(damping_ratio)
    if a * a + 4.0 * zeta * a >= 3.0:
        _fail('k_s', k_s if k_s_value is None else k_s_value,
              f'too stiff for physics_dt = {physics_dt} with the '
              f'{1e3 * masses.min():.0f} g sprung mass and damping ratio '
              f'{zeta}: need (w dt)^2 + 4 zeta w dt < 3, have {a * a + 4 * zeta * a:.3g}')
    return 2.0 * zeta * np.sqrt(k_s * masses)


class PlantState:
    """The external push and the state getters of a plant (module docstring)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _set_friction(self, cfg, robot, kind=list) -> None:
        """
        Take the robot description's joint friction times cfg.friction_scale (N m, N m s/rad).

        Sets ``_breakaway``, ``_coulomb_pos``, ``_coulomb_neg`` (magnitude) and ``_viscous``,
        each of the six joints as ``kind`` (list: the PyBullet step's float loop; np.array:
        the MuJoCo step's vectorised bound).
        """
        self._friction_scale = float(cfg.friction_scale)
        friction = {k: kind([self._friction_scale * float(v) for v in values])
                    for k, values in robot.friction.items()}
        self._breakaway = friction['breakaway']
        self._coulomb_pos = friction['coulomb_positive']
        self._coulomb_neg = friction['coulomb_negative']
        self._viscous = friction['viscous']

    def _start_state(self, q: Optional[Vector], qd: Optional[Vector]) -> tuple:
        """
        Return the (q, qd) a reset starts from, checked: n finite values each, q in limits.

        q defaults to the config's q_home (rad), qd to rest (rad/s). ValueError naming the
        joint, the value and the limits for a q outside them (1e-9 rad of rounding).
        """
        n = len(self.robot.arm_joints)
        q = _check_vector('q', self.config.q_home if q is None else q, n)
        qd = np.zeros(n) if qd is None else _check_vector('qd', qd, n)
        margin = 1e-9
        bad = np.flatnonzero((q < self.joint_lower - margin) | (q > self.joint_upper + margin))
        if bad.size:
            j = int(bad[0])
            _fail(f'q[{j}]', float(q[j]), f'outside the joint limits [{self.joint_lower[j]:.6g}'
                  f', {self.joint_upper[j]:.6g}] rad')
        return q, qd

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
        """Arm torque applied over the last control period, after saturation (n,), N m."""
        return self._applied.copy()

    def friction_torque(self) -> np.ndarray:
        """Joint friction torque of the last physics step (n,), N m, opposing motion (0: off)."""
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

    def load_cell_wrench(self) -> tuple:
        """Return the load-cell readings as a wrench (rx, ry, rz, 0, 0, 0): N, finger axes."""
        rx, ry, rz = self.load_cell_readings()
        return (rx, ry, rz, 0.0, 0.0, 0.0)
