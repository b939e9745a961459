"""
The experiments' short versions (scripts/demo --quick) on the real graph, checked physically.

Each runs as `scripts/demo <name> --quick` would (fresh processes, lockstep, specifications
on /task_spec) and is checked against what the physics says, not against numbers of an
earlier run:

- a force step settles on its command (eq. 22 has no steady-state error without friction;
  0.2 N is the load-cell carriers' weight, the largest bias left, test_contact.py) and rises
  in less than twice the designed loop's rise time, with less overshoot than zeta = 0.4;
- eq. 18 damps the impact (the designed k_vf gives a transition damping ratio > 1: no
  bounce at 0.1 m/s) and lowers the peak against eq. 17 from first contact, which pushes
  with (1 + k_f) f_d as soon as it touches;
- a zero-force direction moves with the push at the controller's admittance
  (1 + k_f) / (m k_vf) or sooner (the force integral); joint stiction (breakaway torques of
  1 to 6 N m) holds it until the push is an order of magnitude larger;
- sliding friction is Coulomb's mu N; the friction coupled through Lambda0^-1 into the
  force direction (cosmos_control.coupled_force_error, evaluated on the recorded states: what
  eq. 22's proportional loop alone would leave) is made up by the force integral, and the
  in-plane lag by the motion integral (cosmos_control.integral);
- contact loss at the table's edge: the tip drops less than the issue's 2 cm, no safe hold,
  and touches again; without the detection eq. 22 pushes it on;
- a 4x k_p change during a hold: the torque step is spread over the ramp's ticks and the
  tip moves by three quarters of its error either way;
- gains designed for a softer surface oscillate into the safe hold; the monitor lowers them
  and the contact settles;
- stale coefficients (section 3) change the path by less than the motion's own error;
- the MCAP file holds every topic with its schema, decodes, and has one message per tick.
"""

from __future__ import annotations

import collections
import math

from cosmos_description import DEFAULT_ROBOT
from cosmos_experiments import load, tasks
from cosmos_experiments.runner import run_experiment
import numpy as np
import pytest

_RESULTS = {}


@pytest.fixture(scope='module')
def run_quick(ros, tmp_path_factory):
    """Run an experiment's quick version once per module (and robot); return its Result."""
    def runner(name: str, robot: str = DEFAULT_ROBOT):
        if (name, robot) not in _RESULTS:
            out = str(tmp_path_factory.mktemp(f'{name}_{robot}'))
            result = run_experiment(load(name), out, quick=True, robot=robot)
            result.out_dir = out
            _RESULTS[name, robot] = result
        result = _RESULTS[name, robot]
        assert result.status == 'ok', result.error
        return result
    return runner


#: the robots the force step and the impacts also run on (scripts/demo --robot R --quick):
#: the Panda (7 joints, with its posture servo) and the UR5, their gains designed from their
#: own m_zf (eq. 19-21), their own home pose
ROBOTS = (DEFAULT_ROBOT, 'ur5', 'panda')


@pytest.mark.parametrize('robot', ROBOTS)
def test_step_response_settles_on_the_command(run_quick, robot):
    from cosmos_experiments.step_response import QUICK
    r = run_quick('step_response', robot)
    steps = r.metrics['200hz_steps']
    assert r.parameters['200hz_gains']['designed'] is True     # the dynamics node's design
    assert len(steps) == QUICK.steps
    for step in steps:
        assert step['steady_state_error_n'] < 0.2, step
        assert 0.0 < step['rise_time_s'] < 2.0 * r.metrics['200hz_model_rise_time_s'], step
        assert step['overshoot_pct'] < 100.0 * math.exp(-0.4 * math.pi / math.sqrt(1 - 0.16))
    assert r.plots and r.bag


def test_mcap_holds_every_topic_decodable_with_a_message_per_tick(run_quick):
    from cosmos_nodes.lockstep import stamp_to_ns
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    r = run_quick('step_response')
    path = f'{r.out_dir}/{r.bag}'
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        counts = {summary.channels[c].topic: n
                  for c, n in summary.statistics.channel_message_counts.items()}
        stamps = collections.defaultdict(set)
        decoded_topics = set()
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            decoded_topics.add(channel.topic)
            if hasattr(decoded, 'header'):
                stamps[channel.topic].add(stamp_to_ns(decoded.header.stamp))
    assert header.profile == 'ros2'
    graph_topics = {'/joint_states', '/finger_sensor/raw', '/puma_sim/contact',
                    '/force_sensor/wrench', '/force_sensor/wrench_rate',
                    '/dynamics/coefficients', '/position_servo/torque',
                    '/orientation_servo/torque', '/task_spec', '/diagnostics', '/rosout'}
    assert graph_topics <= set(topics)
    assert graph_topics <= decoded_topics
    for topic in graph_topics:
        channel = topics[topic]
        assert channel.message_encoding == 'cdr'
        schema = summary.schemas[channel.schema_id]
        assert schema.encoding == 'ros2msg' and '/msg/' in schema.name
        assert 'offered_qos_profiles' in channel.metadata
    assert counts == r.bag_counts
    # the specifications sent: the approach and one per step of the square wave
    from cosmos_experiments.step_response import QUICK
    assert counts['/task_spec'] == 1 + QUICK.steps
    # one joint state per control tick, none missing between the first and the last
    period = int(round(1e9 / 200.0))
    ticks = sorted(stamps['/joint_states'])
    assert np.all(np.diff(ticks) == period)
    # the dynamics node every second tick (100 Hz at a 200 Hz servo)
    coeff = sorted(stamps['/dynamics/coefficients'])
    assert np.all(np.diff(coeff) == 2 * period)


@pytest.mark.parametrize('robot', ROBOTS)
def test_transition_control_damps_the_impact(run_quick, robot):
    r = run_quick('impact', robot)
    assert r.parameters['transition_damping_ratio'] > 1.0
    with_peak = r.metrics['with_transition_peak_force_n']
    without_peak = r.metrics['without_transition_peak_force_n']
    assert r.metrics['with_transition_bounces'] == [0] * len(with_peak)
    for w, wo in zip(with_peak, without_peak):
        assert 10.0 < w < wo


def test_zero_force_moves_with_the_push_and_stiction_holds(run_quick):
    from cosmos_experiments.zero_force import QUICK
    r = run_quick('zero_force')
    free = r.metrics['no_stiction_breakaway_force_n']
    predicted = r.metrics['no_stiction_predicted_onset_force_n']
    # the proportional loop's admittance gives the onset push, plus what the ramp adds
    # during the loop's lag (<= 50 ms); the force integral (cosmos_control.integral) only
    # adds motion along the zero-force direction, so it can move the onset earlier only
    assert 0.0 < free < predicted + QUICK.ramp_n_per_s * 0.05
    stuck = r.metrics['stiction_breakaway_force_n']
    assert stuck is not None and stuck > 10.0 * free


def test_sliding_friction_and_the_coupled_force_error(run_quick):
    from cosmos_experiments.sliding import QUICK
    r = run_quick('sliding')
    label = QUICK.runs[0].label
    friction = float(tasks.sim_param('table.friction'))
    assert abs(r.metrics[f'{label}_friction_ratio'] - friction) < 0.03
    measured = r.metrics[f'{label}_normal_force_mean_error_n']
    predicted = r.metrics[f'{label}_predicted_mean_error_n']
    # the proportional loop would leave several newtons; the integral makes them up
    assert abs(predicted) > 1.0
    assert abs(measured) < 0.1 * abs(predicted)
    lag = r.metrics[f'{label}_p_only_in_plane_lag_m']
    assert lag > 5e-3 and r.metrics[f'{label}_in_plane_tracking_rms_error_m'] < 0.25 * lag
    assert r.metrics[f'{label}_distance_travelled_m'] > QUICK.distance_m - 0.04


def test_surface_scan_follows_the_zigzag_pressing_5_n(run_quick):
    from cosmos_experiments.surface_scan import QUICK, SPEED_MPS
    r = run_quick('surface_scan')
    # the README's targets (the issue's, at 1 kHz lockstep) on the quick zig-zag
    for check in r.checks:
        assert check.passed is not False, check
    assert r.metrics['zigzag_path_rms_error_mm'] <= 1.0
    assert r.metrics['zigzag_force_rms_error_n'] <= 0.3
    s = r.series['zigzag']
    # the whole path was followed at the commander's speed: its length over the speed, plus
    # the time the start and the corners' blends take (at most a few tenths of a second)
    assert QUICK.zigzag_length_m <= s['reference'].length
    assert s['reference'].length / SPEED_MPS <= s['duration_s'] <= (
        s['reference'].length / SPEED_MPS + 0.5)
    assert np.linalg.norm((s['positions'][-1] - s['points'][-1])[:2]) < 1e-3


def test_contact_loss_at_the_edge_is_caught_and_the_table_touched_again(run_quick):
    from cosmos_experiments.contact_loss import DROP_LIMIT_M, FORCE_N
    r = run_quick('contact_loss')
    assert r.metrics['hold'] == 'none'
    assert 0.0 < r.metrics['drop_m'] < DROP_LIMIT_M
    # seen within contact_loss_time_s (0.03 s) of the force falling, plus the roll over
    # the edge
    assert 0.0 < r.metrics['loss_detected_after_edge_s'] < 0.2
    assert abs(r.metrics['force_after_touching_again_n'] - FORCE_N) < 0.5
    assert r.metrics['no_detection_end_drop_m'] > 3.0 * r.metrics['drop_m']


def test_gain_change_is_ramped_and_moves_the_tip_as_much(run_quick):
    from cosmos_experiments.gain_change import FACTOR, ramp_ticks
    r = run_quick('gain_change')
    ticks = ramp_ticks()
    ratio = r.metrics['torque_step_ratio']
    assert 0.5 / ticks < ratio < 2.0 / ticks
    assert r.metrics['ramp_peak_tip_speed_mps'] < r.metrics['at_once_peak_tip_speed_mps']
    for run in ('ramp', 'at_once'):
        error = r.series[run]['error_before_m']
        assert r.metrics[f'{run}_moved_m'] == pytest.approx(error * (1 - 1 / FACTOR), rel=0.1)


def test_oscillation_monitor_catches_it_and_the_contact_settles(run_quick):
    r = run_quick('oscillation')
    off = r.series['off']
    assert off['held'] is not None or r.metrics['without_monitor_end_rms_error_n'] > 3.0
    assert r.metrics['with_monitor_hold'] == 'none'
    assert r.metrics['monitor_actions'] >= 1
    assert 0.0 < r.metrics['monitor_detection_after_contact_s'] < 0.5
    assert r.metrics['with_monitor_end_rms_error_n'] < 1.0


def test_task_frames_keep_contact_along_their_normals(run_quick):
    r = run_quick('task_frame')
    incline, cylinder = r.series['incline'], r.series['cylinder']
    for s in (incline, cylinder):
        moving = (s['tc'] > 0.0) & (s['tc'] < s['t_stop'])
        assert np.all(s['normal_force'][moving] > 0.0)       # contact kept throughout
    # sliding on the plane: Coulomb friction along it
    assert abs(incline['friction_ratio'] - 0.3) < 0.03
    # the time-varying specification follows the surface: swept most of the arc, and the
    # force direction lags the normal by at most the rotation during 0.1 s at 1 rad/s
    from cosmos_experiments.task_frame import QUICK
    asked = QUICK.cylinder_end_deg - QUICK.cylinder_start_deg
    assert cylinder['swept_deg'] > 0.8 * asked
    assert r.metrics['cylinder_force_direction_max_error_deg'] < math.degrees(0.1)
    assert r.metrics['cylinder_specification_updates'] > 10


def test_stiffness_sweep_redesigned_gains_stay_stable(run_quick):
    r = run_quick('stiffness_sweep')
    assert r.metrics['all_stable'] is True
    k_f = [v for k, v in r.metrics.items() if k.endswith('_k_f')]
    assert max(k_f) > 5.0 * min(k_f)          # the design follows k_zf over three decades


def test_dynamics_rate_stale_coefficients_still_decouple(run_quick):
    r = run_quick('dynamics_rate')
    slow = r.metrics['dynamics_25hz_tracking_rms_error_m']
    fast = r.metrics['dynamics_200hz_tracking_rms_error_m']
    # section 3: coefficients paced by configuration changes; 8 ticks old at 0.5 m/s do
    # not change the decoupled behaviour by more than half, and the path departs from the
    # one with fresh coefficients by less than the tracking error of the motion itself
    assert 0.5 < slow / fast < 1.5
    assert 0.0 < r.metrics['dynamics_25hz_deviation_from_servo_rate_run_max_m'] < fast
    assert (r.metrics['dynamics_25hz_lambda0_change_per_update']
            > r.metrics['dynamics_200hz_lambda0_change_per_update'])
    for hz in (25, 200):
        assert r.metrics[f'dynamics_{hz}hz_steady_state_error_n'] < 0.2
