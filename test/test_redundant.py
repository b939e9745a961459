"""
The redundant arm through the graph: the Franka Panda (7 joints) with its posture servo.

The graph a user starts with `scripts/bringup --robot panda` (robot:=panda on every node):
six processes, the sixth the posture servo, whose torque N^T Gamma_0 (Khatib 1987,
cosmos_control.nullspace) the simulator sums with the two servos'. The tests: the graph
holds the home pose; a posture sent to the posture servo (its parameter posture_q, as
`ros2 param set` sets it) moves the elbow through the null space while the finger tip stays
within 1 mm (the issue's bound: N^T Gamma_0 gives the tip no acceleration, J0 M^-1 N^T = 0;
what remains is the sampling of N^T at the dynamics rate and of the torque at the servo
rate); gains that are zero or negative are refused with the reason, and the servo goes on.
"""

from conftest import set_parameters
from cosmos_nodes.lockstep import stamp_to_ns
import numpy as np
import pinocchio as pin
import pytest

ROBOT = 'panda'
TIP_BOUND_M = 1e-3          # the issue's: the tip moves < 1 mm
POSTURE_RAD = 0.3           # the posture step along the null direction (joint 3 by 0.3 rad)
ELBOW = 'panda_link4'       # the elbow link (joint 4: the elbow joint)


def null_direction(kin, q):
    """Return the unit joint-space direction of the tip's self-motion at q (J0 v = 0)."""
    J0 = kin.compute(q).J0
    v = np.linalg.svd(J0)[2][-1]
    return v / np.linalg.norm(v)


@pytest.fixture
def panda(make_graph):
    graph, obs = make_graph(robot=ROBOT)
    assert [p.name for p in graph.processes][-1] == 'posture_servo'
    return graph, obs


def test_posture_moves_the_elbow_and_not_the_tip(panda):
    graph, obs = panda
    obs.run_for(0.2, graph)
    q0 = np.asarray(obs.joint_states[-1].position, dtype=float)
    v = null_direction(obs.kin, q0)
    v *= POSTURE_RAD / abs(v[2])              # joint 3 moves POSTURE_RAD
    start = len(obs.joint_states)
    assert set_parameters(obs, graph, 'posture_servo',
                          posture_q=(q0 + v).tolist()) == [(True, '')]
    obs.run_for(2.0, graph)                   # 10 time constants of the 5 rad/s posture PD
    q = np.array([m.position for m in obs.joint_states[start - 1:]])
    poses = [obs.kin.frame_poses(qi, [obs.kin.frame, ELBOW]) for qi in q]
    tip = np.array([pose[0][0] for pose in poses])
    drift = np.linalg.norm(tip - tip[0], axis=1).max()
    elbow_moved = np.linalg.norm(poses[-1][1][0] - poses[0][1][0])
    R0, R1 = poses[0][1][1], poses[-1][1][1]
    elbow_turned = np.arccos(np.clip(0.5 * (np.trace(R0.T @ R1) - 1.0), -1.0, 1.0))
    made = float((q[-1] - q0) @ v) / float(v @ v)   # share of the posture step made
    # what the step does to the elbow to first order (its frame's Jacobian at q0)
    model = obs.kin.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q0)
    J_elbow = pin.getFrameJacobian(model, data, model.getFrameId(ELBOW),
                                   pin.LOCAL_WORLD_ALIGNED)
    move, turn = np.linalg.norm(J_elbow[:3] @ v), np.linalg.norm(J_elbow[3:] @ v)
    print(f'tip drift {drift * 1e3:.4f} mm; elbow moved {elbow_moved * 1e3:.1f} mm, turned '
          f'{elbow_turned:.3f} rad (first order: {move * 1e3:.1f} mm, {turn:.3f} rad); '
          f'null-space step made {made:.3f}')
    assert drift < TIP_BOUND_M
    # The posture is a straight line in q along the null direction at q0; the self-motion
    # manifold curves away from it at second order, so the null-space coordinate reaches
    # the step to within that curvature (a few % for 0.3 rad), and the elbow follows its
    # first-order motion to within the same.
    assert made > 0.8
    assert elbow_moved > 0.5 * move and elbow_turned > 0.5 * turn


def test_bad_posture_gains_are_refused_and_the_servo_goes_on(panda):
    graph, obs = panda
    for values, field in (({'kv_posture': -1.0}, 'k_v_posture'),
                          ({'kv_posture': 0.0}, 'k_v_posture'),
                          ({'kp_posture': 0.0}, 'k_p_posture')):
        [(ok, reason)] = set_parameters(obs, graph, 'posture_servo', **values)
        assert not ok
        assert field in reason and 'must be' in reason, reason
    q0 = np.asarray(obs.joint_states[-1].position, dtype=float)
    outside = q0.copy()
    outside[3] = 0.5                          # panda_joint4's upper limit is -0.0698 rad
    [(ok, reason)] = set_parameters(obs, graph, 'posture_servo', posture_q=outside.tolist())
    assert not ok and 'joint 3' in reason and 'outside its limits' in reason, reason
    refused_ns = stamp_to_ns(obs.joint_states[-1].header.stamp)
    obs.run_for(0.2, graph)
    graph.check_alive()
    # still answering: torques of the ticks after the refusals come (in lockstep the graph
    # would not have moved on without them; each topic reaches the observer on its own)
    torques = obs.torques['/posture_servo/torque']
    obs.spin_until(lambda: stamp_to_ns(torques[-1].header.stamp) >= refused_ns + 10**8, 10.0,
                   'posture torques after the refusals', graph)
