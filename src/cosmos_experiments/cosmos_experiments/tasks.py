"""
Task-level steps shared by the experiments: what a user sends on /task_spec, and where from.

Everything goes through TaskSpec messages (cosmos_commander.specs) and the Session of the
runner; geometry comes from config/cosmos.yaml, the file the graph itself is started with.
"""

from __future__ import annotations

import functools
from typing import Dict, Optional, Sequence, Tuple

from cosmos_bringup.graph import simulator_parameters
from cosmos_commander.specs import force_spec, motion_spec
from cosmos_control import load_model, OperationalSpaceModel
from cosmos_description import DEFAULT_ROBOT, load_robot
from cosmos_experiments.design import inverse_kinematics
from cosmos_nodes.conversions import wrench_to_array
import numpy as np
import pinocchio as pin

DOWN = np.array([0.0, 0.0, -1.0])


#: The robot the experiments run on (select_robot; cosmos_description's name).
_ROBOT = [DEFAULT_ROBOT]


def select_robot(name: str) -> None:
    """Make ``name`` the robot of the experiments that follow (their poses and scene)."""
    if name != _ROBOT[0]:
        _ROBOT[0] = name
        simulator.cache_clear()
        controller_model.cache_clear()


def robot_name() -> str:
    """Return the robot the experiments run on (select_robot)."""
    return _ROBOT[0]


@functools.lru_cache(maxsize=1)
def simulator() -> Dict[str, object]:
    """Return the simulator's parameters with config/cosmos.yaml (simulator_parameters)."""
    return simulator_parameters(robot=_ROBOT[0])


def sim_param(key: str):
    return simulator()[key]


@functools.lru_cache(maxsize=1)
def controller_model():
    """
    Return the robot's model without rotors, for kinematics only (poses, inverse kinematics).

    Dynamics come from the graph: Session.coefficients() (the Observer's model, with the
    rotor inertias when the graph has them) or the dynamics node's /dynamics/coefficients.
    """
    robot = load_robot(_ROBOT[0])
    return OperationalSpaceModel(load_model(robot.urdf_path, robot.load_cell_joints),
                                 frame=robot.contact_frame)


def home() -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, tip position, tip rotation) of the configured initial_q."""
    q = np.asarray(sim_param('initial_q'), dtype=float)
    p, R = controller_model().contact_pose(q)
    return q, p, R


def table_top() -> float:
    """Return z of the table's top face in R0 (m)."""
    return float(sim_param('table.center')[2]) + 0.5 * float(sim_param('table.size')[2])


def start_above_table(height: float, xy: Optional[Sequence[float]] = None,
                      ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(q, p, R): the finger pointing down, tip `height` m above the table at xy."""
    q0, p0, R0 = home()
    p = np.array([p0[0], p0[1], table_top() + height]) if xy is None else np.array(
        [xy[0], xy[1], table_top() + height])
    return inverse_kinematics(controller_model(), q0, p, R0), p, R0


def with_design(spec, design: Optional[Dict[str, float]] = None):
    """
    Set a TaskSpec's force-design fields and return it (no gains: the dynamics node's).

    design: {'force_rise_time_s': s, 'environment_stiffness': N/m}, any of them; what is
    not given stays 0, the node's parameter.
    """
    for name, value in (design or {}).items():
        setattr(spec, name, float(value))
    return spec


def applied_force(wrench: np.ndarray, direction: Sequence[float]) -> np.ndarray:
    """Force component along ``direction`` (R0) of (N, 6) wrenches applied by the tip, N."""
    d = np.asarray(direction, dtype=float)
    return np.asarray(wrench, dtype=float)[:, :3] @ (d / np.linalg.norm(d))


def latest_applied(session, direction) -> float:
    """Return the latest true contact force along ``direction`` the Observer saw (N)."""
    if not session.obs.contact:
        return 0.0
    w = wrench_to_array(session.obs.contact[-1].wrench)
    return float(applied_force(w[None, :], direction)[0])


def touch(session, direction, newtons: float, approach_speed: float = 0.05,
          settle_s: float = 0.3, position=None, rotation=None, max_sim_s: float = 5.0,
          design: Optional[Dict[str, float]] = None) -> int:
    """
    Approach along ``direction`` at approach_speed, impact transition (eq. 18), contact.

    The gains are the dynamics node's (``design``: see with_design), as a user's are.

    Returns the revision of the specification; returns once the contact force has reached
    half of ``newtons`` and then ``settle_s`` more of simulated time have passed.
    """
    direction = np.asarray(direction, dtype=float)
    direction = direction / np.linalg.norm(direction)
    p0, R0 = session.tip_pose()
    p = p0 if position is None else position
    R = R0 if rotation is None else rotation
    spec = force_spec(newtons, direction, p, R, mode='impact_transition',
                      twist=np.r_[approach_speed * direction, 0.0, 0.0, 0.0])
    revision = session.send(with_design(spec, design))
    session.run_until(lambda: latest_applied(session, direction) > 0.5 * newtons,
                      'contact', max_sim_s=max_sim_s)
    session.run_for(settle_s)
    return revision


def hold_force(session, direction, newtons: float, position=None, rotation=None,
               twist=None, sigma_f=(1, 1, 0), design: Optional[Dict[str, float]] = None,
               duration: float = 0.0) -> int:
    """
    Send a contact-mode specification (eq. 17 / 22) and return its revision.

    duration: s the twist lasts, then the reference holds where it got (0: for ever).
    """
    p0, R0 = session.tip_pose()
    spec = force_spec(newtons, direction, p0 if position is None else position,
                      R0 if rotation is None else rotation, mode='contact',
                      sigma_f=sigma_f, twist=twist)
    spec.twist_duration_s = float(duration)
    return session.send(with_design(spec, design))


#: Longest free-motion step move_to sends at once, m and rad: with k_p = 400 1/s^2
#: (critically damped) the servo of eq. 9 peaks at 0.08 * 20 / e = 0.59 m/s and
#: 0.3 * 20 / e = 2.2 rad/s, inside the dynamics node's max_speed_mps (1 m/s) and
#: max_angular_speed_rps (3 rad/s), which refuse a first target whose step would pass them.
MAX_STEP_M = 0.08
MAX_STEP_RAD = 0.3
#: rad/s: the omega = sqrt(k_p) those steps are for; with stiffer gains (the 1000 Hz set-up,
#: omega = 50 rad/s) a step is shortened by STEP_OMEGA / omega, so that its peak speed stays
#: the same (an 8 cm step at omega = 50 would peak at 1.5 m/s and take joint 2 past its
#: URDF velocity limit, where the drive holds).
STEP_OMEGA = 20.0


def move_to(session, position, rotation, settle_s: float = 0.5, twist=None) -> int:
    """
    Free motion to a pose (eq. 9, 14); run settle_s; return the revision.

    A move longer than MAX_STEP_M or MAX_STEP_RAD goes through evenly spaced waypoints (a
    straight line, a rotation about one axis), each given 0.2 s, so no step is refused for
    its speed.
    """
    p0, R0 = session.tip_pose()
    position = np.asarray(position, dtype=float)
    turn = pin.log3(R0.T @ np.asarray(rotation, dtype=float))      # in the tip frame, rad
    coefficients = session.obs.coefficients[-1]
    # the waypoints' peak speeds stay those of omega = 20 rad/s at the node's own gains
    scale_p = STEP_OMEGA / np.sqrt(max(coefficients.kp_position, STEP_OMEGA ** 2))
    scale_r = STEP_OMEGA / np.sqrt(max(coefficients.kp_orientation, STEP_OMEGA ** 2))
    steps = 1 if twist is not None else int(max(
        np.ceil(np.linalg.norm(position - p0) / (MAX_STEP_M * scale_p)),
        np.ceil(np.linalg.norm(turn) / (MAX_STEP_RAD * scale_r)), 1))
    for k in range(1, steps):
        waypoint = motion_spec(p0 + (position - p0) * k / steps, R0 @ pin.exp3(turn * k / steps))
        session.send(waypoint)
        session.run_for(0.2)
    revision = session.send(motion_spec(position, rotation, twist=twist))
    session.run_for(settle_s)
    return revision


def merge(*dicts: Dict[str, Dict[str, object]]) -> Dict[str, Dict[str, object]]:
    """Merge {node: {param: value}} override dicts (later ones win)."""
    out: Dict[str, Dict[str, object]] = {}
    for d in dicts:
        for node, params in d.items():
            out.setdefault(node, {}).update(params)
    return out
