"""
The force sensor processor (cosmos_control.force_processor), without ROS.

The chain's numbers are worked out by hand at a configuration of the PUMA (the sensor's
pose from the model): the tare of one reading, the sign, the frame change with the moment
about the contact point, the first steps of the second-order low-pass filter and of the
rate estimator (bilinear transform with pre-warping). Then the reading checks, which
parameter change restarts what, and the payload moved into the sensor frame.
"""

import math

from cosmos_control.force_processor import (ForceSensorProcessor, PAYLOAD_PARAMS,
                                            sensor_geometry)
from cosmos_control.payload import GRAVITY, Payload
import numpy as np
import pytest

DT = 0.005                       # s, servo_rate_hz 200
SETTINGS = {'source': 'wrist', 'cutoff_hz': 60.0, 'rate_cutoff_hz': 30.0, 'tare_samples': 1,
            'tool_mass_kg': 0.0, 'tool_cog_m': [0.0, 0.0, 0.0],
            'compensate_finger_weight': False}
Q = np.array([0.3, -0.6, 0.4, 0.2, -0.5, 0.7])


@pytest.fixture(scope='module')
def sensors(robot, osm):
    return sensor_geometry(osm, robot.urdf_path, robot.sensor_frames, robot.sensor_range,
                           robot.load_cell_joints)


def processor(osm, sensors, **overrides) -> ForceSensorProcessor:
    return ForceSensorProcessor(osm, sensors, {**SETTINGS, **overrides}, DT)


def cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@pytest.mark.parametrize('source', ['wrist', 'finger'])
def test_the_chain_by_hand(osm, sensors, robot, source):
    proc = processor(osm, sensors, source=source)
    (p_s, R_s), (p_c, _) = osm.frame_poses(Q, (robot.sensor_frames[source], osm.frame))
    first = np.array([1.0, -2.0, 3.0, 0.1, -0.2, 0.05])
    second = first + np.array([0.5, 0.25, -4.0, 0.02, 0.03, -0.01])
    # the first reading is the bias (tare_samples 1): nothing applied, no rate
    F_s, Fdot = proc.update(first, Q)
    np.testing.assert_array_equal(F_s, np.zeros(6))
    np.testing.assert_array_equal(Fdot, np.zeros(6))
    F_s, Fdot = proc.update(second, Q)
    # applied to the environment: minus the reading less the bias (the finger: no moment)
    tared = second - first
    applied = -tared if source == 'wrist' else np.r_[-tared[:3], np.zeros(3)]
    f_0 = R_s @ applied[:3]
    wrench = np.r_[f_0, R_s @ applied[3:] + cross(p_s - p_c, f_0)]     # about the contact
    # the low-pass filter from rest: y = b0 x, b0 = K^2 / (1 + sqrt(2) K + K^2)
    K = math.tan(math.pi * 60.0 * DT)
    b0 = K * K / (1.0 + math.sqrt(2.0) * K + K * K)
    np.testing.assert_allclose(F_s, b0 * wrench, rtol=1e-12, atol=1e-14)
    # the rate from rest: w_a c / (c + w_a) times the step, c = 2 / dt, w_a = c tan(pi f dt)
    c = 2.0 / DT
    w_a = c * math.tan(math.pi * 30.0 * DT)
    np.testing.assert_allclose(Fdot, w_a * c / (c + w_a) * b0 * wrench, rtol=1e-12,
                               atol=1e-12)
    # held, the filter's DC gain of 1 brings F_s to the wrench, and the rate to zero
    for _ in range(400):
        F_s, Fdot = proc.update(second, Q)
    np.testing.assert_allclose(F_s, wrench, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Fdot, np.zeros(6), atol=1e-9)


def test_readings_beyond_the_sensor_are_bad(osm, sensors, robot):
    proc = processor(osm, sensors)
    force, moment = robot.sensor_range['wrist']
    assert proc.reading_problem('wrist', [force, 0, 0, 0, 0, -moment], 'raw') is None
    assert proc.reading_problem('wrist', [0, 0, 0, float('nan'), 0, 0], 'raw') == \
        'raw = [0.0, 0.0, 0.0, nan, 0.0, 0.0]: not finite'
    beyond = proc.reading_problem('wrist', [0, -1.001 * force, 0, 0, 0, 0], '/wrist_sensor/raw')
    assert beyond.startswith(f'/wrist_sensor/raw = [0.0, {round(-1.001 * force, 3)}, ')
    assert f'beyond the sensor range {force} N / {moment} N m' in beyond
    # the finger's cells measure no moment: any moment is beyond its range
    f_force, f_moment = robot.sensor_range['finger']
    assert f_moment == 0.0
    assert 'beyond the sensor range' in proc.reading_problem('finger', [0, 0, 1, 0.01, 0, 0],
                                                             'raw')
    assert proc.reading_problem('finger', [0, 0, -f_force, 0, 0, 0], 'raw') is None


def test_what_a_parameter_change_restarts(osm, sensors):
    proc = processor(osm, sensors, tare_samples=2)
    for reading in ([1.0, 0, 0, 0, 0, 0], [3.0, 0, 0, 0, 0, 0], [5.0, 0, 0, 0, 0, 0]):
        proc.update(reading, Q)
    chain, output = proc.chain, proc.chain.filter.output
    np.testing.assert_array_equal(chain.bias.bias, [2.0, 0, 0, 0, 0, 0])
    # the payload's parameters: the same chain, its filters' state and its bias
    settings = {**SETTINGS, 'tare_samples': 2, 'tool_mass_kg': 0.5}
    proc.configure(settings, DT, {'tool_mass_kg': 0.5})
    assert proc.chain is chain and proc.payload is not None
    np.testing.assert_array_equal(proc.chain.filter.output, output)
    np.testing.assert_array_equal(proc.chain.bias.bias, [2.0, 0, 0, 0, 0, 0])
    assert {'tool_mass_kg', 'tool_cog_m', 'compensate_finger_weight'} == PAYLOAD_PARAMS
    # a cut-off: the filters restart, the bias is kept
    settings['cutoff_hz'] = 20.0
    proc.configure(settings, DT, {'cutoff_hz': 20.0})
    assert proc.chain is chain and proc.chain.filter.output is None
    assert proc.chain.filter.cutoff_hz == 20.0
    np.testing.assert_array_equal(proc.chain.bias.bias, [2.0, 0, 0, 0, 0, 0])
    # the source or the tare's size: a new chain, the bias taken afresh
    for change in ({'source': 'finger'}, {'tare_samples': 3}):
        settings.update(change)
        proc.configure(settings, DT, change)
        assert proc.chain is not chain and proc.chain.bias.collecting
        assert proc.chain.source == settings['source']
        chain = proc.chain
    # the tare: averaging again, the old bias used until then
    proc = processor(osm, sensors)
    proc.update([1.0, 0, 0, 0, 0, 0], Q)
    proc.tare()
    assert proc.chain.bias.collecting
    np.testing.assert_array_equal(proc.chain.bias.bias, [1.0, 0, 0, 0, 0, 0])


def test_the_payload_in_the_sensor_frame(osm, sensors, robot):
    proc = processor(osm, sensors)
    assert proc.payload is None                     # defaults: no compensation
    cog = [0.01, -0.02, 0.03]                       # m, contact frame
    for source in ('wrist', 'finger'):
        s = sensors[source]
        tool = proc.payload_of({**SETTINGS, 'source': source, 'tool_mass_kg': 0.4,
                                'tool_cog_m': cog})
        np.testing.assert_allclose(tool.axis_mass, [0.4] * 3)
        # its centre of gravity, moved into the sensor frame: p_sc + R_sc c
        np.testing.assert_allclose(tool.first_moment, 0.4 * (s.p_sc + s.R_sc @ cog),
                                   atol=1e-15)
        both = proc.payload_of({**SETTINGS, 'source': source, 'tool_mass_kg': 0.4,
                                'tool_cog_m': cog, 'compensate_finger_weight': True})
        np.testing.assert_allclose(both.axis_mass, s.carried.axis_mass + 0.4)
    assert sensors['wrist'].carried.axis_mass[0] == pytest.approx(0.424, abs=5e-4)
    np.testing.assert_allclose(sensors['finger'].carried.axis_mass, [0.024, 0.022, 0.020],
                               atol=5e-4)
    # with the tool set, the chain subtracts its weight at the sensor's pose: a reading of
    # exactly that weight (plus the bias of the first reading) reads nothing applied
    settings = {**SETTINGS, 'tool_mass_kg': 0.4, 'tool_cog_m': cog}
    proc = processor(osm, sensors, **settings)
    _, R_s = osm.frame_poses(Q, [robot.sensor_frames['wrist']])[0]
    bias = np.array([0.3, 0.1, -0.2, 0.0, 0.01, 0.0])
    weight = Payload.rigid(0.4, sensors['wrist'].p_sc + sensors['wrist'].R_sc @ cog) \
        .weight(R_s, GRAVITY)
    proc.update(bias + weight, Q)
    for _ in range(5):
        F_s, _ = proc.update(bias + weight, Q)
    np.testing.assert_allclose(F_s, np.zeros(6), atol=1e-12)


def test_an_unknown_sensor_frame_is_named(osm, robot):
    with pytest.raises(ValueError, match='no_such_frame'):
        sensor_geometry(osm, robot.urdf_path, {'wrist': 'no_such_frame'},
                        robot.sensor_range, robot.load_cell_joints)
