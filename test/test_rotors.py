"""
The PUMA with its motors: the MuJoCo plant with the reflected rotor inertias, and the graph.

Started as a user starts it: every node with `ros2 run` and config/cosmos.yaml followed by
config/cosmos_mujoco.yaml (rotor_inertia: true for every node, backend: mujoco for the
simulator). What it checks:

- one parameter feeds plant and model: the coefficients the dynamics node publishes are
  those of the controller model with the robot description's rotor inertias as armature
  (Lambda0 of eq. 7 to rounding), not those of the bare linkage;
- eq. 14 decouples the heavier arm: a 1 cm free-motion step along each axis of R0 follows
  the unit mass x'' = F* of eq. 9 (k_p = 400 1/s^2, k_v = 40 1/s, the node's defaults:
  critically damped at omega = 20 rad/s) to the sampled servo's tolerance (below), and the
  other axes and the orientation do not move beyond what the sampling leaves.

Tolerance of the step, from the sampled-data loop rather than from one run: the servo
computes F* from the joint state of tick k and holds its torque for the tick (5 ms), so the
loop sees a delay of between half a tick and a tick and a half (the zero-order hold, plus
the tick the coefficients may be old: lockstep.coefficients_due). A delay tau changes the
unit-mass response x(t) = s (1 + w t) e^(-w t) by at most |dx/dt|max * tau = s w / e * tau
= 0.37 s w tau: for tau = 7.5 ms and w = 20 rad/s, 0.055 of the step (0.55 mm of 1 cm),
the bound on the step axis. The other axes and the orientation get 0.5 mm and 5 mrad: with
the model decoupling the arm they move only through the sampling and the coefficients'
staleness (a controller model without the rotors leaves millimetres of coupling on this
plant: cosmos_control's test_decoupling).
"""

from __future__ import annotations

from conftest import MUJOCO_FILES, URDF
from cosmos_commander.specs import motion_spec
from cosmos_control import load_model, OperationalSpaceModel
from cosmos_description import load_robot
from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np
import pinocchio as pin

ROBOT = load_robot()
STEP_M = 0.01
OMEGA = 20.0                  # rad/s: sqrt(kp_position) of the dynamics node's default
PERIOD = 0.005                # s, the 200 Hz servo
#: m: the largest effect of a 1.5-tick delay on the unit-mass step (module docstring)
STEP_TOLERANCE_M = STEP_M * OMEGA / np.e * 1.5 * PERIOD
CROSS_TOLERANCE_M = 5e-4
ROTATION_TOLERANCE_RAD = 5e-3


def models():
    """Return the controller models with and without the rotor inertias."""
    rigid = load_model(URDF, ROBOT.load_cell_joints)
    rotors = load_model(URDF, ROBOT.load_cell_joints, armature=ROBOT.rotor_inertia)
    return (OperationalSpaceModel(rotors, ROBOT.contact_frame),
            OperationalSpaceModel(rigid, ROBOT.contact_frame))


def unit_mass_step(t: np.ndarray) -> np.ndarray:
    """Return x(t) - x_d of eq. 9 on the unit mass after a step of STEP_M (zeta = 1)."""
    return -STEP_M * (1.0 + OMEGA * t) * np.exp(-OMEGA * t)


def test_the_puma_with_rotors_is_decoupled_by_its_own_model(make_graph):
    graph, obs = make_graph(params_files=MUJOCO_FILES)
    heavy, bare = models()

    # One parameter feeds both: the node's Lambda0 is the rotor model's.
    obs.run_for(0.2, graph)
    msg = obs.coefficients[-1]
    q = np.asarray(msg.q, dtype=float)
    lambda0 = np.asarray(msg.lambda0, dtype=float).reshape(6, 6)
    expected, rigid = heavy.compute(q).Lambda0, bare.compute(q).Lambda0
    np.testing.assert_allclose(lambda0, expected, rtol=1e-9, atol=1e-9 * np.abs(expected).max())
    assert np.abs(lambda0 - rigid).max() > 0.1 * np.abs(rigid).max()
    # and the Observer started with these files models the same robot (what the
    # experiments' predictions use)
    np.testing.assert_allclose(obs.kin.compute(q).Lambda0, expected, rtol=1e-12, atol=0.0)

    for axis in range(3):
        p0, R0 = obs.tip_pose()
        target = p0 + STEP_M * np.eye(3)[axis]
        t0 = obs.sim_time
        revision = obs.send_task(motion_spec(target, R0), graph)
        obs.run_for(1.0, graph)
        states = [js for js in obs.joint_states if stamp_to_ns(js.header.stamp) * 1e-9 > t0]
        t = np.array([stamp_to_ns(js.header.stamp) * 1e-9 for js in states])
        poses = [obs.kin.contact_pose(np.asarray(js.position, dtype=float)) for js in states]
        error = np.array([p - target for p, _ in poses])
        rotation = np.array([np.linalg.norm(pin.log3(R0.T @ R)) for _, R in poses])
        # the step starts with the first coefficients that carry the new task
        start = min(stamp_to_ns(m.header.stamp) * 1e-9 for m in obs.coefficients
                    if m.task_revision == revision)
        ideal = unit_mass_step(np.clip(t - start, 0.0, None))
        deviation = np.abs(error[:, axis] - ideal).max()
        others = [i for i in range(3) if i != axis]
        cross = np.abs(error[:, others]).max()
        print(f'axis {axis}: step-axis deviation from the unit mass {deviation * 1e3:.3f} mm, '
              f'other axes {cross * 1e3:.3f} mm, rotation {rotation.max() * 1e3:.3f} mrad')
        assert deviation < STEP_TOLERANCE_M, (axis, deviation)
        assert cross < CROSS_TOLERANCE_M, (axis, cross)
        assert rotation.max() < ROTATION_TOLERANCE_RAD, (axis, rotation.max())
        assert np.linalg.norm(error[-1]) < STEP_TOLERANCE_M
