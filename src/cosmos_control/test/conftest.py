"""Shared fixtures: the PUMA model, seeded random configurations, singular configurations."""

import math

from cosmos_control import load_model, OperationalSpaceModel, validate_task
from cosmos_description import load_robot, Robot
import numpy as np
import pinocchio as pin
import pytest

# PUMA 560 standard-DH lengths (docs/robot.md), m.
A2, A3, D3, D4 = 0.4318, 0.0203, 0.15005, 0.4318
#: q3 at which the forearm (elbow -> wrist centre) is aligned with the upper arm.
ELBOW_SINGULAR_Q3 = -math.atan2(D4, A3)


@pytest.fixture(scope='session')
def robot() -> Robot:
    """Give the PUMA 560 of the robot description (URDF, load cells, contact frame)."""
    return load_robot()


@pytest.fixture(scope='session')
def urdf_path(robot):
    return robot.urdf_path


@pytest.fixture(scope='session')
def puma_model(robot) -> pin.Model:
    """Give the 6-dof controller model: the finger's load-cell joints locked at 0."""
    return load_model(robot.urdf_path, robot.load_cell_joints)


@pytest.fixture(scope='session')
def osm(puma_model, robot) -> OperationalSpaceModel:
    return OperationalSpaceModel(puma_model, robot.contact_frame)


@pytest.fixture(scope='session')
def limits_of(puma_model):
    """Give the joint limits (lower, upper), rad."""
    return puma_model.lowerPositionLimit.copy(), puma_model.upperPositionLimit.copy()


@pytest.fixture
def rng() -> np.random.Generator:
    """Seeded per test, so each test is reproducible on its own."""
    return np.random.default_rng(20240601)


def shoulder_reach(model: pin.Model, q: np.ndarray) -> float:
    """
    Return the wrist centre's x coordinate in the link1 frame (m).

    With the shoulder offset d3 the wrist centre always has y = -d3 in link1; x is its reach
    out of the plane that contains the joint-1 axis and the shoulder offset. x = 0 is the
    shoulder singularity (the offset-arm version of 'wrist centre on the joint-1 axis').
    """
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    link1 = data.oMf[model.getFrameId('link1')]
    return float(link1.actInv(data.oMf[model.getFrameId('link6')].translation)[0])


def is_well_conditioned(model: pin.Model, q: np.ndarray) -> bool:
    """Tell whether q is geometrically away from the wrist, elbow and shoulder singularity."""
    return (0.4 <= abs(q[4]) <= 1.6 and abs(q[2] - ELBOW_SINGULAR_Q3) >= 0.4
            and abs(shoulder_reach(model, q)) >= 0.15)


def random_configurations(model: pin.Model, rng: np.random.Generator,
                          count: int) -> list:
    """Return ``count`` configurations within the joint limits, away from singularities."""
    lower, upper = model.lowerPositionLimit, model.upperPositionLimit
    out = []
    while len(out) < count:
        q = rng.uniform(lower, upper)
        if is_well_conditioned(model, q):
            out.append(q)
    return out


@pytest.fixture
def configurations(puma_model, rng):
    """Give a function count -> list of seeded non-singular configurations."""
    return lambda count: random_configurations(puma_model, rng, count)


def shoulder_singular_q3(q2: float) -> float:
    """Return q3 putting the wrist centre in the singular shoulder plane (reach 0)."""
    # reach = a2 cos q2 + a3 cos(q2 + q3) - d4 sin(q2 + q3) = a2 cos q2 + R cos(q23 + beta)
    radius, beta = math.hypot(A3, D4), math.atan2(D4, A3)
    return math.acos(-A2 * math.cos(q2) / radius) - beta - q2


SINGULAR_CONFIGURATIONS = {
    'wrist_q5_zero': np.array([0.3, 0.7, -2.2, 0.5, 0.0, 0.4]),
    'elbow_stretched': np.array([0.2, 0.3, ELBOW_SINGULAR_Q3, 0.4, 0.8, -0.3]),
    'shoulder_wrist_on_axis_plane': np.array([-0.4, 1.0, shoulder_singular_q3(1.0), 0.3,
                                              -0.9, 0.5]),
}


def finite_difference_jdot_qd(osm: OperationalSpaceModel, q: np.ndarray, qd: np.ndarray,
                              h: float = 1e-6) -> np.ndarray:
    """Return Jdot0 qd by central differences of J0 along the path q + t qd."""
    model = osm.model
    J_plus = osm.compute(pin.integrate(model, q, h * qd)).J0
    J_minus = osm.compute(pin.integrate(model, q, -h * qd)).J0
    return (J_plus - J_minus) / (2.0 * h) @ qd


def sampled_growth(kp, kv, T, steps=2000):
    """Return how much the unit-mass eq. 9 loop, sampled with a held command, grows."""
    x, v, size = (0.0, 1.0, 1.0) if kp is None else (1.0, 0.0, 1.0)
    for _ in range(steps):
        u = -(kp or 0.0) * x - kv * v
        x, v = x + T * v + 0.5 * T * T * u, v + T * u
        size = abs(v) if kp is None else math.hypot(x, v * T)   # damping only: the speed
        if size > 1e6:
            break
    return size


def contact_task(**changes):
    """Return a validated contact task pressing 5 N down (z_f = -z0), sliding along x0."""
    fields = {'mode': 2, 'force_frame': [1.0, 0.0, 0.0, 0.0], 'sigma_f': [1, 1, 0],
              'moment_frame': [0.0, 0.0, 0.0, 1.0], 'sigma_r': [1, 1, 1],
              'position_d': [0.55, -0.15, 0.25], 'orientation_d': [1.0, 0.0, 0.0, 0.0],
              'twist_d': [0.05, 0.0, 0.0, 0.0, 0.0, 0.0], 'accel_d': [0.0] * 6,
              'wrench_d': [0.0, 0.0, -5.0, 0.0, 0.0, 0.0], 'use_gains': False,
              'gains': {}, 'twist_duration_s': 0.05}
    fields.update(changes)
    return validate_task(fields)
