"""
Closed-loop decoupling (eq. 9 + 14) in a pure Pinocchio forward-dynamics loop.

Plant: pin.aba with semi-implicit Euler (v += dt qdd, q = integrate(q, dt v)), dt = 1e-4 s.
Controller: eq. 14 with F* of eq. 9, coefficients recomputed every step (exact model), so
each axis of the contact point must behave as the unit mass x'' = F* (a critically damped
second-order system) and the others must not move.
"""

import math

from cosmos_control import (
    b_tilde,
    BlockGains,
    EndEffectorState,
    free_motion_torque,
    load_model,
    Mode,
    motion_command,
    OperationalSpaceModel,
    TaskReference,
)
import numpy as np
import pinocchio as pin
import pytest

DT = 1e-4
DURATION = 0.5
OMEGA = 20.0                      # rad/s, closed-loop natural frequency of every axis
KP, KV = OMEGA ** 2, 2.0 * OMEGA  # critically damped (zeta = 1)
#: The same k_p, k_v on all six rows; eq. 14 has no force gains.
GAINS = BlockGains(k_p=KP, k_v=KV, K_f=0.0, K_vf=0.0, K_fdot=0.0)
Q_START = np.array([0.3, 0.6, -2.4, 0.4, 0.9, 0.2])  # well away from singularities
STEP_POSITION = 0.05              # m
STEP_ROTATION = 0.1               # rad


def critically_damped(t: np.ndarray, x0: float) -> np.ndarray:
    """Return the closed form of x'' = -KP x - KV x', x(0) = x0, x'(0) = 0."""
    return x0 * (1.0 + OMEGA * t) * np.exp(-OMEGA * t)


def semi_implicit_euler_reference(steps: int, x0: float) -> np.ndarray:
    """Run the same integrator on the ideal unit mass (to measure its own error)."""
    x, v, out = x0, 0.0, np.empty(steps + 1)
    out[0] = x
    for k in range(steps):
        v += DT * (-KP * x - KV * v)
        x += DT * v
        out[k + 1] = x
    return out


def simulate(osm, position_d, rotation_d, trajectory=None, use_b_tilde=True,
             q0=Q_START, qd0=None, duration=DURATION, plant=None):
    """
    Run the loop; return (t, errors) with errors[k] = [x - x_d; delta_phi] at step k.

    ``trajectory(t) -> (p_d, v_d, a_d)`` makes the desired position move (orientation
    fixed). With ``use_b_tilde=False`` the joint Coriolis vector b replaces b_tilde.
    ``plant``: the Pinocchio model the loop integrates (default: the controller's own).
    """
    model = osm.model if plant is None else plant
    data = model.createData()
    q = q0.copy()
    qd = np.zeros(model.nv) if qd0 is None else qd0.copy()
    steps = int(round(duration / DT))
    errors = np.empty((steps + 1, 6))
    t = np.arange(steps + 1) * DT
    zero6 = np.zeros(6)
    for k in range(steps + 1):
        c = osm.compute(q)
        if trajectory is None:
            p_d, v_d, a_d = position_d, zero6, zero6
        else:
            p_d, v_lin, a_lin = trajectory(t[k])
            v_d, a_d = np.r_[v_lin, 0, 0, 0], np.r_[a_lin, 0, 0, 0]
        errors[k, :3] = c.position - p_d
        errors[k, 3:] = pin.log3(c.rotation @ rotation_d.T)
        if k == steps:
            break
        twist = c.J0 @ qd
        reference = TaskReference(Mode.FREE_MOTION, np.eye(6), np.zeros((6, 6)), p_d,
                                  rotation_d, v_d, a_d)
        F_m_star = motion_command(reference, EndEffectorState(c.position, c.rotation, twist),
                                  GAINS)
        coriolis = b_tilde(c, qd) if use_b_tilde else osm.coriolis_centrifugal(q, qd)
        tau = free_motion_torque(c, F_m_star, coriolis, c.g)
        qdd = pin.aba(model, data, q, qd, tau)
        qd = qd + DT * qdd
        q = pin.integrate(model, q, DT * qd)
    return t, errors


@pytest.fixture(scope='module')
def osm_rotors(robot):
    """Give the controller's model with the PUMA's reflected rotor inertias as armature."""
    return OperationalSpaceModel(load_model(robot.urdf_path, robot.load_cell_joints,
                                            armature=robot.rotor_inertia),
                                 robot.contact_frame)


@pytest.fixture(scope='module')
def start_pose(osm):
    c = osm.compute(Q_START)
    return c.position.copy(), c.rotation.copy()


@pytest.mark.parametrize('rotors', [False, True], ids=['linkage', 'rotors'])
@pytest.mark.parametrize('axis', range(6))
def test_set_point_step_follows_the_unit_mass_response(osm, osm_rotors, start_pose, axis,
                                                       rotors):
    """
    Step of 5 cm (axes 0-2) or 0.1 rad (axes 3-5) about one R0 axis.

    Rotation: R_d = exp(-0.1 e) R_start, so delta_phi(0) = 0.1 e; about a fixed axis
    log3 is exact and the response is the same linear one. Tolerances come from the
    integrator: the semi-implicit Euler reference on the ideal unit mass deviates from the
    closed form by e_int ~ 0.3 dt omega |step| (6e-4 of the step, computed below); the
    arm is allowed 1.5 e_int + 1e-7 (joint-space integration differs from task-space at
    O(dt^2) per step). Cross-coupling must stay below 1e-4 of the step: ideal decoupling
    gives 0, the integration leaves O(dt) residues. ``rotors``: plant and controller both
    carry the reflected rotor inertias (robot description, as joint armature): eq. 14 with
    that model's Lambda0 decouples the heavier arm to the same unit mass.
    """
    if rotors:
        osm = osm_rotors
    position, rotation = start_pose
    position_d, rotation_d = position.copy(), rotation.copy()
    if axis < 3:
        step = STEP_POSITION
        position_d[axis] -= step        # x - x_d starts at +step
    else:
        step = STEP_ROTATION
        rotation_d = pin.exp3(-step * np.eye(3)[axis - 3]) @ rotation
    t, errors = simulate(osm, position_d, rotation_d)
    closed_form = critically_damped(t, step)
    e_int = np.abs(semi_implicit_euler_reference(len(t) - 1, step) - closed_form).max()
    assert 1e-4 * step < e_int < DT * OMEGA * step  # the estimate is sane: O(dt omega)
    assert np.abs(errors[:, axis] - closed_form).max() < 1.5 * e_int + 1e-7
    others = [i for i in range(6) if i != axis]
    assert np.abs(errors[:, others]).max() < 1e-4 * step
    assert abs(errors[-1, axis]) < 1e-3 * step  # settled: (1 + 10) e^-10 = 5e-4


def test_b_tilde_not_b_is_needed_on_a_fast_trajectory(osm, start_pose):
    """
    Track a circle of radius 0.1 m at 10 rad/s (1 m/s, 10 m/s^2) for 0.3 s, b_tilde vs b.

    The arm starts on the trajectory with its velocity, so with b_tilde the error stays at
    integration level. With the joint Coriolis vector b in place of b_tilde, M qdd =
    J0^T Lambda0 F*, hence xddot = J0 qdd + Jdot0 qd = F* + Jdot0 qd: an unmodelled
    acceleration of order |qd|^2 that the servo turns into an error ~ |Jdot0 qd| / k_p,
    here millimetres.
    """
    position, rotation = start_pose
    radius, rate = 0.1, 10.0
    centre = position - np.array([radius, 0.0, 0.0])

    def trajectory(t):
        c, s = math.cos(rate * t), math.sin(rate * t)
        return (centre + radius * np.array([c, s, 0.0]),
                radius * rate * np.array([-s, c, 0.0]),
                -radius * rate ** 2 * np.array([c, s, 0.0]))

    coeffs = osm.compute(Q_START)
    qd0 = np.linalg.solve(coeffs.J0, np.r_[trajectory(0.0)[1], 0.0, 0.0, 0.0])
    _, errors_b_tilde = simulate(osm, None, rotation, trajectory, True, qd0=qd0,
                                 duration=0.3)
    _, errors_b = simulate(osm, None, rotation, trajectory, False, qd0=qd0, duration=0.3)
    worst_b_tilde = np.abs(errors_b_tilde).max()
    worst_b = np.abs(errors_b[:, :3]).max()
    assert worst_b_tilde < 1e-4   # integration level (m / rad)
    assert worst_b > 1e-3         # millimetres: a real tracking error
    assert worst_b > 20.0 * worst_b_tilde


def test_a_model_without_the_rotors_does_not_decouple_a_plant_with_them(osm, osm_rotors,
                                                                        start_pose):
    """
    Controller without the rotor inertias, plant with them: the wrist no longer follows.

    The 0.1 rad step about x0 asks the wrist for accelerations whose torques the rigid
    model sizes for link inertias 100 to 5000 times smaller than the rotors' (robot
    description): the plant's closed loop becomes x'' = Lambda_true^-1 Lambda0 F*, far
    slower than the unit mass. The same step with both models agreeing follows it to
    1.5 e_int (test above); here the error is a good part of the step, and the rotation
    moves the position by millimetres.
    """
    position, rotation = start_pose
    step = STEP_ROTATION
    rotation_d = pin.exp3(-step * np.eye(3)[0]) @ rotation
    t, errors = simulate(osm, position.copy(), rotation_d, plant=osm_rotors.model)
    closed_form = critically_damped(t, step)
    assert np.abs(errors[:, 3] - closed_form).max() > 0.1 * step
    # and the rotation couples into the position (decoupled: below 1e-4 of the step)
    assert np.abs(errors[:, :3]).max() > 1e-3
