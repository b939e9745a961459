"""The default environment: where the bodies are, and that the finger can reach them."""

import math

from conftest import R_DOWN
import numpy as np
from puma_sim.config import default_environment
import pybullet as p
import pytest


def ray_down(sim, x, y):
    """Height of the first body surface below (x, y), by a ray from z = 2 m."""
    hit = p.rayTest([x, y, 2.0], [x, y, -1.0], physicsClientId=sim.client_id)[0]
    return hit[0], np.array(hit[3]), np.array(hit[4])


def test_table_is_5cm_below_the_home_tip(make_sim):
    sim = make_sim()
    # The arm has no collision shape but the tip sphere: a ray beside it reaches the table.
    body, point, normal = ray_down(sim, 0.55 + 0.02, -0.15)
    assert body == sim.environment_ids['table']
    assert point[2] == pytest.approx(0.25, abs=1e-9)
    assert normal == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)
    closest = p.getClosestPoints(sim.robot_id, sim.environment_ids['table'], 0.1,
                                 sim.tip_idx, -1, physicsClientId=sim.client_id)
    assert closest[0][8] == pytest.approx(0.05, abs=1e-4)
    assert not sim.in_contact()


def test_incline_is_tilted_20_degrees(make_sim):
    sim = make_sim()
    spec = default_environment()['incline']
    top = spec.top_point()
    body, point, normal = ray_down(sim, top[0], top[1])
    assert body == sim.environment_ids['incline']
    assert point == pytest.approx(top, abs=1e-9)
    assert normal == pytest.approx([0.0, -math.sin(math.radians(20)),
                                    math.cos(math.radians(20))], abs=1e-9)


def test_cylinder_lies_along_x0(make_sim):
    sim = make_sim()
    spec = default_environment()['cylinder']
    for x in (0.45, 0.55, 0.65):
        body, point, normal = ray_down(sim, x, -0.55)
        assert body == sim.environment_ids['cylinder']
        assert point[2] == pytest.approx(0.25, abs=1e-9)
    # Along the circumference: a ray at y offset r/2 hits at height sqrt(3)/2 r.
    body, point, normal = ray_down(sim, 0.55, -0.55 + 0.025)
    assert point[2] == pytest.approx(0.20 + math.sqrt(3) / 2 * 0.05, abs=2e-3)
    assert spec.top_point() == pytest.approx([0.55, -0.55, 0.25])


@pytest.mark.parametrize('name', ['table', 'incline', 'cylinder'])
def test_surfaces_are_reachable_with_the_finger_normal(make_sim, model, name):
    """IK puts the finger on each body's top point, normal to it, inside the joint limits."""
    sim = make_sim()
    spec = default_environment()[name]
    normal = spec.top_normal() if spec.shape == 'box' else np.array([0.0, 0.0, 1.0])
    # Finger z along -normal; finger x kept along x0 (the rotation about x0 of R_DOWN).
    angle = math.atan2(-normal[1], normal[2])
    c, s = math.cos(angle), math.sin(angle)
    rotation = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]) @ R_DOWN
    q = model.ik(spec.top_point(), rotation)
    margin = np.minimum(q - sim.joint_lower, sim.joint_upper - q)
    assert margin.min() > 0.05, (name, q, margin)
    sim.reset(q)
    assert sim.tip_pose().position == pytest.approx(spec.top_point(), abs=1e-9)
