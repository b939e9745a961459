"""
Tool payload compensation through the whole graph: the reported failure and its fix.

Users see newtons of error after reorienting a tool (cartesian_controllers #39, #100, #120,
#216; ros2_controllers #1078): a tare removes the weight of what the sensor carries at the
tare pose only. Here the simulator carries a 0.8 kg tool (COG 3 cm behind the tip, off the
finger axis) on the load cells, beyond the force wrist. One params file section '/**' gives
the tool to every node, as a user would: the simulator mounts it, the dynamics and servo
nodes carry it in their models (no sag: free motion tracks as without a tool), the
force_sensor node subtracts its weight. Per source, in one graph (the source and the
compensation changed at run time through the parameter service, `ros2 param set`):

  with compensation (tool_mass_kg 0.8, compensate_finger_weight true):
      tare with the finger pointing down, turn the finger 90 degrees (to horizontal) in
      free motion about the tip: the sensed force F_s is below 0.05 N;
  without (tool_mass_kg 0, compensate_finger_weight false: the chain as before issue 18):
      tare there, turn back: F_s is the change of the carried weight (tool and what the
      sensor carries of the robot) between the two poses, predicted from the joint states
      (cosmos_control.payload) within the same 0.05 N, vector for vector.

compensate_finger_weight is on with the tool: otherwise the robot's own share would remain,
sqrt(2) x 0.424 kg x g = 5.9 N on the wrist, sqrt(0.024^2 + 0.020^2) x g = 0.31 N on the
finger (its x and z cells trade places), both above 0.05 N.

Tolerance 0.05 N: the issue's target. What the static model leaves is far below it: the
simulator's readings agree with the weight model to 1e-3 N held still
(puma_sim/test/test_tool.py); after the settling wait (SETTLE_S, twenty time constants of the
wn = 20 rad/s servo) the arm's inertial forces are bounded from the joint states
(settled()) to a tenth of it; the low-pass filter (60 Hz) has long converged.
"""

from __future__ import annotations

import math
import time

import conftest
from cosmos_commander.specs import motion_spec
from cosmos_control.payload import carried_payload, Payload
from cosmos_description import load_robot
from cosmos_nodes.conversions import wrench_to_array
import numpy as np
import pinocchio as pin
from std_srvs.srv import Trigger

ROBOT = load_robot()
MASS, COG = 0.8, [0.01, -0.02, -0.03]       # kg; m, finger_contact frame
# The turn: 90 degrees about this horizontal axis of R0, the tip held where it is: the
# finger from pointing down to horizontal. Of the horizontal axes (every 15 degrees) it
# keeps the wrist farthest from trouble along the way (inverse kinematics along the path):
# |q5| >= 0.40 rad (the wrist singularity is q5 = 0; about y0 the path crosses it) and
# every joint >= 0.23 rad inside its limits (the safe hold's margin is 0.1 rad).
TURN_AXIS = np.array([math.cos(math.radians(330.0)), math.sin(math.radians(330.0)), 0.0])
TURN_RATE = 0.5                              # rad/s of the moving reference
TURN_S = (math.pi / 2) / TURN_RATE           # s: twist_duration_s of a 90 degree turn
# s of simulated time after the reference stops: 20 / wn of the default servo (kp 400,
# kv 40: critically damped, wn = 20 rad/s): (1 + wn t) e^(-wn t) = 4e-8 of any error left.
SETTLE_S = 1.0
MEAN_S = 0.25                                # s averaged at the end of the wait
TOLERANCE_N = 0.05
# Inertial forces allowed while averaging: a tenth of the tolerance on the 1.224 kg the
# wrist carries at most 1.5 m from the base (a generous bound on the PUMA's reach).
CARRIED_KG, REACH_M = 0.424 + MASS, 1.5


def set_parameters(obs, graph, node, **values):
    """Set parameters of ``node`` (conftest.set_parameters); every one must be taken."""
    results = conftest.set_parameters(obs, graph, node, **values)
    assert all(ok for ok, _ in results), results


def tare(obs, graph):
    """Call /force_sensor/tare and wait out its average (20 samples) and the filter."""
    client = obs.node.create_client(Trigger, '/force_sensor/tare')
    obs.spin_until(client.service_is_ready, 20.0, 'tare service', graph)
    future = client.call_async(Trigger.Request())
    obs.spin_until(future.done, 20.0, 'tare', graph)
    assert future.result().success
    obs.run_for(0.3, graph)
    return np.asarray(obs.joint_states[-1].position, dtype=float)


def settled(obs, t0):
    """
    Return the largest inertial force (N) the carried mass can feel over the states after t0.

    Bounded by the carried mass times the largest acceleration of a point REACH_M from any
    joint axis: |qdd| from the joint states' velocity differences, |qd|^2 centripetal, both
    summed over the joints (every joint's contribution at full reach).
    """
    states, stamps = [], []
    for js in obs.since(obs.joint_states, t0):
        t = js.header.stamp.sec + 1e-9 * js.header.stamp.nanosec
        if not stamps or t > stamps[-1]:  # a re-sent tick repeats its stamp (dt 0)
            states.append(js)
            stamps.append(t)
    qd = np.array([js.velocity for js in states])
    dt = np.diff(stamps)
    qdd = np.abs(np.diff(qd, axis=0)) / dt[:, None]
    accel = REACH_M * (qdd.sum(axis=1).max() + (np.abs(qd).sum(axis=1) ** 2).max())
    return CARRIED_KG * accel


def turn(obs, graph, p, R_from, sign):
    """
    Turn the finger by sign x 90 degrees about TURN_AXIS from R_from, the tip held at p.

    A free-motion specification whose reference moves (twist_d, twist_duration_s) from the
    pose it names: it starts where the arm is, so no step is asked of the servo. Then
    SETTLE_S s of rest. Returns
    (mean F_s over the last MEAN_S s, N and N m in R0; the joint positions at the end; the
    orientation reached by the reference).
    """
    spec = motion_spec(p, R_from, twist=np.r_[0.0, 0.0, 0.0, sign * TURN_RATE * TURN_AXIS])
    spec.twist_duration_s = TURN_S
    obs.send_task(spec, graph)
    obs.run_for(TURN_S + SETTLE_S, graph)
    t0 = obs.sim_time - MEAN_S
    inertial = settled(obs, t0)
    assert inertial < 0.1 * TOLERANCE_N, f'not settled: inertial forces up to {inertial} N'
    contact = [np.linalg.norm(wrench_to_array(m.wrench)) for m in obs.since(obs.contact, t0)]
    assert max(contact, default=0.0) == 0.0, 'the finger touched something: not free motion'
    F = np.mean([wrench_to_array(m.wrench) for m in obs.since(obs.wrench, t0)], axis=0)
    return F, np.asarray(obs.joint_states[-1].position, dtype=float), \
        pin.exp3(sign * TURN_AXIS * math.pi / 2) @ R_from


def carried(obs, source) -> Payload:
    """Return what the source's sensor carries in the simulator: finger assembly, tool."""
    frame = ROBOT.sensor_frames[source]
    cells = ROBOT.load_cell_joints if source == 'finger' else None
    own = carried_payload(ROBOT.urdf_path, frame, cells)
    (p_s, R_s), (p_c, R_c) = obs.kin.frame_poses(np.zeros(6), [frame, ROBOT.contact_frame])
    return own + Payload.rigid(MASS, COG).moved(R_s.T @ R_c, R_s.T @ (p_c - p_s))


def predicted_change(obs, source, q_tare, q_now) -> np.ndarray:
    """
    Return F_s (N, R0) of a chain without compensation, tared at q_tare, read at q_now.

    The reading holds the carried weight W(R_s) (sensor axes, what it exerts on the sensor);
    the tare removes W(R_s(q_tare)); the applied force is minus the tared reading, turned
    into R0 with R_s(q_now).
    """
    weight = carried(obs, source)
    frame = ROBOT.sensor_frames[source]
    R_tare = obs.kin.frame_poses(q_tare, [frame])[0][1]
    R_now = obs.kin.frame_poses(q_now, [frame])[0][1]
    return R_now @ -(weight.weight(R_now) - weight.weight(R_tare))[:3]


def test_tool_weight_is_compensated_after_a_wrist_turn(make_graph, tmp_path, record_property):
    started = time.monotonic()
    tool = tmp_path / 'tool.yaml'       # the user's way: one fact for every node
    tool.write_text('/**:\n  ros__parameters:\n'
                    f'    tool_mass_kg: {MASS!r}\n    tool_cog_m: {list(COG)!r}\n')
    graph, obs = make_graph(params_files=(str(tool),),
                            overrides={'force_sensor': {'compensate_finger_weight': True}})
    obs.run_for(0.2, graph)
    p_home, R_home = obs.tip_pose()
    figures = {}
    for source in ('finger', 'wrist'):
        set_parameters(obs, graph, 'force_sensor', source=source, tool_mass_kg=MASS,
                       compensate_finger_weight=True)
        q_home = tare(obs, graph)
        with_comp, q_turned, R_turned = turn(obs, graph, p_home, R_home, +1.0)
        R_a, R_b = (obs.kin.frame_poses(q, [ROBOT.sensor_frames[source]])[0][1]
                    for q in (q_home, q_turned))
        turned_deg = math.degrees(pin.log3(R_a.T @ R_b) @ (R_a.T @ TURN_AXIS))
        assert abs(turned_deg - 90.0) < 0.5, turned_deg
        # without: the chain as before issue 18; tared at the turned pose, turned back
        set_parameters(obs, graph, 'force_sensor', tool_mass_kg=0.0,
                       compensate_finger_weight=False)
        q_tare = tare(obs, graph)
        without, q_back, _ = turn(obs, graph, p_home, R_turned, -1.0)
        predicted = predicted_change(obs, source, q_tare, q_back)
        figures[source] = {'with_N': float(np.linalg.norm(with_comp[:3])),
                           'without_N': float(np.linalg.norm(without[:3])),
                           'predicted_N': float(np.linalg.norm(predicted)),
                           'without_minus_predicted_N':
                               float(np.linalg.norm(without[:3] - predicted)),
                           'turn_deg': turned_deg}
        record_property(f'{source}_residual', figures[source])
        print(f'\n{source}: residual with compensation {figures[source]["with_N"]:.2e} N; '
              f'without {figures[source]["without_N"]:.3f} N, predicted '
              f'{figures[source]["predicted_N"]:.3f} N (difference '
              f'{figures[source]["without_minus_predicted_N"]:.2e} N); turn {turned_deg:.2f} '
              f'deg; of it the tool alone: sqrt(2) m g = {math.sqrt(2.0) * MASS * 9.81:.3f} N')
        assert figures[source]['with_N'] < TOLERANCE_N, (source, with_comp)
        assert figures[source]['without_minus_predicted_N'] < TOLERANCE_N, (
            source, without, predicted)
    print(f'wall time {time.monotonic() - started:.1f} s')
