"""
Whole-graph contact tests: five nodes as separate processes in lockstep.

Tolerances: 0.2 N in steady state and 1 mm in the surface plane are the task's targets.
With the finger at rest on the surface, eq. 22 has no steady-state error in the force
direction except the load-cell carriers' own weight (0.02-0.024 kg, 0.2 N, largely removed
because gravity compensation g(q) includes them) and the numerical noise of the contact;
static friction (mu = 0.3) holds the tangential position.
"""

from __future__ import annotations

from cosmos_commander.specs import force_spec
from cosmos_nodes.conversions import wrench_to_array
import numpy as np


def steady_force(obs, t0):
    """Mean applied wrench (true contact, R0) and sensed wrench over records after t0."""
    true = np.array([wrench_to_array(m.wrench) for m in obs.since(obs.contact, t0)])
    sensed = np.array([wrench_to_array(m.wrench) for m in obs.since(obs.wrench, t0)])
    return true.mean(axis=0), sensed.mean(axis=0)


def test_contact_holds_normal_force_on_table(make_graph):
    graph, obs = make_graph()
    p0, R0 = obs.tip_pose()
    # The paper's way into contact: approach at 5 cm/s, eq. 18 at impact, then eq. 17/22.
    obs.send_task(force_spec(10.0, [0.0, 0.0, -1.0], p0, R0, mode='impact_transition',
                             twist=[0.0, 0.0, -0.05, 0.0, 0.0, 0.0]), graph)
    obs.run_for(2.0, graph)
    t_start = obs.sim_time
    obs.run_for(0.5, graph)
    true, sensed = steady_force(obs, t_start)
    assert abs(true[2] - (-10.0)) < 0.2, true
    assert abs(sensed[2] - (-10.0)) < 0.2, sensed
    for js in obs.since(obs.joint_states, t_start):
        p, _ = obs.tip_pose(js)
        assert np.linalg.norm(p[:2] - p0[:2]) < 1e-3


def test_force_along_inclined_plane_normal(make_graph):
    from conftest import incline_start
    q_start, p_start, R_start, normal = incline_start()
    graph, obs = make_graph({'puma_sim': {'initial_q': q_start.tolist()}})
    p0, R0 = obs.tip_pose()
    assert np.linalg.norm(p0 - p_start) < 1e-3
    obs.send_task(force_spec(10.0, -normal, p0, R0, mode='impact_transition',
                             twist=np.r_[-0.05 * normal, 0.0, 0.0, 0.0]), graph)
    obs.run_for(2.0, graph)
    t_start = obs.sim_time
    obs.run_for(0.5, graph)
    true, sensed = steady_force(obs, t_start)
    along = float(true[:3] @ -normal)
    assert abs(along - 10.0) < 0.2, true
    tangential = true[:3] - along * -normal
    # Static friction can hold at most mu * N tangentially (mu = 0.3).
    assert np.linalg.norm(tangential) <= 0.3 * along + 0.05
    p, _ = obs.tip_pose()
    in_plane = (p - p0) - ((p - p0) @ normal) * normal
    assert np.linalg.norm(in_plane) < 1e-3
