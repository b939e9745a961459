"""
ServoTick: one servo's tick, without ROS (cosmos_control.servo_tick).

Each test feeds checked inputs tick by tick (q, qd, the coefficients of the PUMA's model at
the home pose with the default gains, a sensed wrench) and compares what comes out with
the laws evaluated directly: control_laws.servo_contribution for the phase, with the
reference, gains and integral terms the rule gives, plus b_tilde + g (eq. 11, 14).
"""

import dataclasses
from dataclasses import dataclass
import math

from cosmos_control import (DEFAULT_GAINS, EndEffectorState, fixed_gains, IntegralAction,
                            Mode, servo_contribution, ServoSettings, ServoTick,
                            TaskReference, TaskSpecification)
from cosmos_control.control_laws import BLOCK_ROWS, pose_error
from cosmos_control.operational_space import b_tilde_from_coefficients
from cosmos_control.oscillation import MAX_LOWERINGS
import numpy as np
import pytest

T = 0.005                     # s, the servo period
T_NS = 5_000_000
START_NS = 1_000_000_000      # the stamp of the coefficients that carry the task
QD = np.array([0.1, -0.2, 0.15, 0.05, -0.1, 0.2])
DOWN = TaskSpecification.from_flags(sigma_f=(1, 1, 0), sigma_r=(1, 1, 0))   # force along z0
F_D = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.2])       # pressing down on a table, N and N m
PRESSING = np.array([0.5, -0.3, -9.0, 0.01, 0.02, 0.15])
NO_FORCE = np.zeros(6)
#: Test settings (the servo node's parameter defaults are its own: cosmos_nodes.servo_node).
SETTINGS = ServoSettings(transition_duration_s=0.05, contact_threshold_n=1.0,
                         impact_transition_control=True, transition_end_speed_mps=0.0,
                         contact_loss_time_s=0.03, contact_loss_speed_mps=0.02,
                         contact_loss_travel_m=0.01, integral_limit_motion=0.05,
                         integral_limit_force=10.0, integral_delay_s=0.0, gain_ramp_s=0.1,
                         oscillation_action='lower_gains', oscillation_window_s=0.2,
                         oscillation_cycles=3, oscillation_band_n=1.0,
                         oscillation_gain_factor=0.5, add_dynamics_compensation=True)
#: R_d off the tip's rotation: turned by 0.05 rad about x of R0.
TURN = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(0.05), -math.sin(0.05)],
                 [0.0, math.sin(0.05), math.cos(0.05)]])


@dataclass
class Coeffs:
    """What a servo has of one update (the node's CoefficientArrays): eq. 10, 11 and gains."""

    J0: np.ndarray
    Lambda0: np.ndarray
    B_tilde: np.ndarray
    C_tilde: np.ndarray
    g: np.ndarray
    Omega: np.ndarray
    Omega_tilde: np.ndarray
    gains: object


@dataclass
class Task:
    """The specification as the coefficients carry it (the node's ServoTask)."""

    revision: int
    mode: Mode
    position_d: np.ndarray
    rotation_d: np.ndarray
    twist_d: np.ndarray
    twist_duration_s: float
    accel_d: np.ndarray
    wrench_d: np.ndarray
    phase_revision: int = 0
    reference_ns: int = 0


@pytest.fixture(scope='module')
def home(robot):
    return robot.home_q


def settings(**overrides) -> ServoSettings:
    return dataclasses.replace(SETTINGS, **overrides)


def coefficients(osm, q, spec=DOWN, **gains) -> Coeffs:
    c = osm.compute(q)
    return Coeffs(c.J0, c.Lambda0, c.B_tilde, c.C_tilde, c.g, spec.Omega, spec.Omega_tilde,
                  fixed_gains({**DEFAULT_GAINS, **gains}))


def task_at(osm, q, mode=Mode.CONTACT, revision=1, **fields) -> Task:
    """Return a task whose x_d is off the tip at q by a few mm and 0.05 rad (TURN)."""
    position, rotation = osm.contact_pose(q)
    values = {'position_d': position + [0.01, -0.02, 0.005], 'rotation_d': TURN @ rotation,
              'twist_d': np.zeros(6), 'twist_duration_s': 0.0,
              'accel_d': np.array([0.0, 0.1, 0.0, 0.0, 0.0, 0.0]),
              'wrench_d': F_D if mode is not Mode.FREE_MOTION else np.zeros(6)}
    return Task(revision, mode, **{**values, **fields})


def law(osm, block, c, mode, q, F_s, task, gains, position_d=None, twist_d=None,
        integral=None, compensation=True):
    """Return servo_contribution for the phase (+ b_tilde + g) at q, QD, task's x_d."""
    position, rotation = osm.contact_pose(q)
    reference = TaskReference(mode, c.Omega, c.Omega_tilde,
                              task.position_d if position_d is None else position_d,
                              task.rotation_d, task.twist_d if twist_d is None else twist_d,
                              task.accel_d, task.wrench_d)
    state = EndEffectorState(position, rotation, c.J0 @ QD, F_s, np.zeros(6))
    tau = servo_contribution(block, c, reference, state, gains, integral)
    if compensation:
        tau = tau + b_tilde_from_coefficients(c.B_tilde, c.C_tilde, QD) + c.g
    return tau


def started(osm, block, task, **overrides) -> ServoTick:
    core = ServoTick(block, osm, settings(**overrides))
    core.take_task(task, START_NS)
    return core


def step(core, k, q, c, F_s, designed=False):
    """Run tick k after the task's start (time START_NS + k T)."""
    return core.step(START_NS + k * T_NS, T, q, QD, c, F_s, np.zeros(6), designed)


@pytest.mark.parametrize('block', ['translation', 'rotation'])
def test_a_contact_tick_is_eq_17_with_the_integral_terms(osm, home, block):
    # integral rates for both blocks' motion and force errors (the rotation's default 0)
    c = coefficients(osm, home, ki_orientation=5.0, k_im=5.0)
    task = task_at(osm, home)
    comp = block == 'translation'
    core = started(osm, block, task, add_dynamics_compensation=comp)
    out = step(core, 0, home, c, PRESSING)
    assert out.phase is Mode.CONTACT and out.hold is None and out.warning is None
    gains = c.gains.block(block)
    assert out.gains == gains                    # the first gains at once (no ramp)
    rows = BLOCK_ROWS[block]
    position, rotation = osm.contact_pose(home)
    reference = TaskReference(Mode.CONTACT, c.Omega, c.Omega_tilde, task.position_d,
                              task.rotation_d, task.twist_d, task.accel_d, task.wrench_d)
    state = EndEffectorState(position, rotation, c.J0 @ QD, PRESSING, np.zeros(6))
    integral = IntegralAction(SETTINGS.integral_limit_motion,
                              SETTINGS.integral_limit_force)
    terms = integral.update(c.Omega[rows, rows] @ pose_error(reference, state, block),
                            c.Omega_tilde[rows, rows] @ (F_D - PRESSING)[rows], gains, T)
    expected = law(osm, block, c, Mode.CONTACT, home, PRESSING, task, gains,
                   integral=terms, compensation=comp)
    np.testing.assert_allclose(out.torque, expected, rtol=1e-12, atol=1e-9)
    # the integral terms act, and b_tilde + g are in it only when the servo adds them
    paper = law(osm, block, c, Mode.CONTACT, home, PRESSING, task, gains, compensation=comp)
    assert np.linalg.norm(out.torque - paper) > 1e-6
    other = law(osm, block, c, Mode.CONTACT, home, PRESSING, task, gains, integral=terms,
                compensation=not comp)
    assert np.linalg.norm(out.torque - other) > 1.0


def test_impact_transition_approach_then_eq_18_for_its_duration_then_eq_17(osm, home):
    c = coefficients(osm, home)
    task = task_at(osm, home, Mode.IMPACT_TRANSITION, twist_d=np.array([0, 0, -0.05, 0, 0, 0]))
    cores = {b: started(osm, b, task) for b in BLOCK_ROWS}
    phases = {b: [] for b in BLOCK_ROWS}
    for k in range(16):
        F_s = NO_FORCE if k < 3 else PRESSING
        for block, core in cores.items():
            out = step(core, k, home, c, F_s)
            phases[block].append(out.phase)
            if k in (0, 3):                # approach; the first tick in contact: eq. 18
                gains = c.gains.block(block)
                expected = law(osm, block, c, out.phase, home, F_s, task, gains,
                               position_d=task.position_d + task.twist_d[:3] * k * T)
                np.testing.assert_allclose(out.torque, expected, rtol=1e-12, atol=1e-9)
    # 3 ticks approach, eq. 18 for transition_duration_s (10 ticks), then contact; both
    # servos fed the same wrench change phase on the same tick
    expected = ([Mode.APPROACH] * 3 + [Mode.IMPACT_TRANSITION] * 10 + [Mode.CONTACT] * 3)
    assert phases['translation'] == expected and phases['rotation'] == expected
    # without impact transition control the first contact is eq. 17 at once
    core = started(osm, 'translation', task, impact_transition_control=False)
    seen = [step(core, k, home, c, NO_FORCE if k < 2 else PRESSING).phase for k in range(4)]
    assert seen == [Mode.APPROACH] * 2 + [Mode.CONTACT] * 2


def test_the_reference_moves_with_twist_d_from_the_stamp_or_the_reference_time(osm, home):
    free = TaskSpecification.free_motion()
    c = coefficients(osm, home, free)
    v = np.array([0.02, -0.01, 0.005])
    task = task_at(osm, home, Mode.FREE_MOTION, twist_d=np.concatenate((v, np.zeros(3))))
    gains = c.gains.block('translation')

    def torque_at(core, k):
        return step(core, k, home, c, NO_FORCE).torque

    core = started(osm, 'translation', task)
    # 20 ticks after the stamp: x_d + v 0.1 s, still moving at v
    np.testing.assert_allclose(
        torque_at(core, 20),
        law(osm, 'translation', c, Mode.FREE_MOTION, home, NO_FORCE, task, gains,
            position_d=task.position_d + 0.1 * v), rtol=1e-12, atol=1e-9)
    # a tick before the stamp (a late specification): x_d itself
    np.testing.assert_allclose(
        torque_at(core, -1),
        law(osm, 'translation', c, Mode.FREE_MOTION, home, NO_FORCE, task, gains),
        rtol=1e-12, atol=1e-9)
    # streamed: t counts from its reference time, 50 ms before the stamp
    streamed = dataclasses.replace(task, revision=2, reference_ns=START_NS - 50_000_000)
    core.take_task(streamed, START_NS)
    np.testing.assert_allclose(
        torque_at(core, 20),
        law(osm, 'translation', c, Mode.FREE_MOTION, home, NO_FORCE, task, gains,
            position_d=task.position_d + 0.15 * v), rtol=1e-12, atol=1e-9)
    # with a duration: the reference stops where the motion ends, with zero twist
    timed = dataclasses.replace(task, revision=3, twist_duration_s=0.05)
    core = started(osm, 'translation', timed)
    np.testing.assert_allclose(
        torque_at(core, 20),
        law(osm, 'translation', c, Mode.FREE_MOTION, home, NO_FORCE, task, gains,
            position_d=task.position_d + 0.05 * v, twist_d=np.zeros(6)),
        rtol=1e-12, atol=1e-9)


def test_gain_changes_are_ramped_and_designed_force_gains_taken_at_once(osm, home):
    task = task_at(osm, home)
    before = coefficients(osm, home)
    after = coefficients(osm, home, kp_position=200.0, k_f=5.0)
    for designed, K_f_first in ((False, 3.1), (True, 5.0)):
        core = started(osm, 'translation', task)
        assert step(core, 0, home, before, PRESSING, designed).gains.k_p == 400.0
        out = step(core, 1, home, after, PRESSING, designed)
        # 200 1/s^2 down over gain_ramp_s = 0.1 s: 10 a tick; K_f 3 -> 5 likewise, unless
        # designed (eq. 19-21: at once)
        assert out.gains.k_p == pytest.approx(390.0, abs=1e-9)
        assert out.gains.K_f[2, 2] == pytest.approx(K_f_first, abs=1e-9)
        gains = [step(core, k, home, after, PRESSING, designed).gains for k in range(2, 22)]
        assert gains[-1].k_p == 200.0 and gains[-1].K_f[2, 2] == 5.0
        assert all(a.k_p > b.k_p for a, b in zip(gains[:18], gains[1:19]))


def swinging(k: int) -> np.ndarray:
    """Return the sensed force of tick k: +-3 N about F_d's, beyond the 1 N band."""
    F_s = F_D.copy()
    F_s[2] += 3.0 if k % 2 else -3.0
    return F_s


def swing_until_reported(core, c, q, k0: int):
    """Feed the swing from tick k0 until the core reports; return (tick, its output)."""
    for k in range(k0, k0 + 100):
        out = step(core, k, q, c, swinging(k))
        if out.hold is not None or out.warning is not None:
            return k, out
    raise AssertionError('no oscillation reported in 100 ticks')


def test_a_sustained_oscillation_lowers_the_force_gains_then_asks_for_the_hold(osm, home):
    c = coefficients(osm, home)
    core = started(osm, 'translation', task_at(osm, home), gain_ramp_s=0.0)
    K_f = c.gains.K_f
    k, scale = 0, 1.0
    for lowering in range(1, MAX_LOWERINGS + 1):
        first = k
        k, out = swing_until_reported(core, c, home, k)
        # 2 x oscillation_cycles sign changes: the 7th tick of a swing every tick
        assert k - first == 6 and out.hold is None
        scale *= 0.5
        assert core.force_scale == scale and core.lowerings == lowering
        assert out.warning == ('force error oscillates (6 sign changes beyond 1 N in 0.2 s): '
                               f'force gains x{scale:g}')
        assert not core.integral.z_f.any()       # the integral starts again with them
        # the next tick has them (a force within the band: no swing counted)
        nxt = step(core, k + 1, home, c, PRESSING)
        np.testing.assert_array_equal(nxt.gains.K_f, K_f * scale)
        assert core.integral.z_f.any()
        k += 2
    k, out = swing_until_reported(core, c, home, k)
    assert out.warning is None and out.hold.startswith('force error oscillates (6 sign')
    assert core.force_scale == scale                 # the hold, not another lowering
    # 'hold': at the first oscillation; 'off': never
    core = started(osm, 'translation', task_at(osm, home), oscillation_action='hold')
    _, out = swing_until_reported(core, c, home, 0)
    assert out.hold is not None and core.force_scale == 1.0
    core = started(osm, 'translation', task_at(osm, home), oscillation_action='off')
    assert all(step(core, k, home, c, swinging(k)).hold is None for k in range(60))
    assert core.force_scale == 1.0


def test_contact_loss_moves_towards_the_surface_and_recontact_is_eq_18(osm, home):
    c = coefficients(osm, home)
    task = task_at(osm, home)
    core = started(osm, 'translation', task)
    gains = c.gains.block('translation')
    qs = [home + 1e-3 * k * np.array([1.0, -0.5, 0.3, 0.0, 0.2, 0.1]) for k in range(30)]
    phases = [step(core, k, qs[k], c, PRESSING if k < 3 else NO_FORCE).phase
              for k in range(9)]
    # contact_loss_time_s 0.03: the 6th tick without force is contact lost
    assert phases == [Mode.CONTACT] * 8 + [Mode.CONTACT_LOST]
    p_lost, _ = osm.contact_pose(qs[8])
    np.testing.assert_array_equal(core.p_lost, p_lost)      # where contact was lost
    assert not core.integral.z_f.any() and core.integral.elapsed == 0.0   # reset
    # then along z0 (F_d's side) down from p_lost at 0.02 m/s, the task's x, y
    for k in (9, 10):
        out = step(core, k, qs[k], c, NO_FORCE)
        s = 0.02 * (k - 8) * T
        position_d = np.array([task.position_d[0], task.position_d[1], p_lost[2] - s])
        twist_d = np.array([0.0, 0.0, -0.02, 0.0, 0.0, 0.0])
        assert out.phase is Mode.CONTACT_LOST
        np.testing.assert_allclose(
            out.torque, law(osm, 'translation', c, Mode.CONTACT_LOST, qs[k], NO_FORCE, task,
                            gains, position_d=position_d, twist_d=twist_d),
            rtol=1e-12, atol=1e-9)
    # the travel ends after contact_loss_travel_m (0.5 s at 0.02 m/s): the reference holds
    core_far = started(osm, 'translation', task)
    for k in range(9):
        step(core_far, k, home, c, PRESSING if k < 3 else NO_FORCE)
    for k in range(9, 120):
        out = step(core_far, k, home, c, NO_FORCE)
    np.testing.assert_allclose(
        out.torque, law(osm, 'translation', c, Mode.CONTACT_LOST, home, NO_FORCE, task, gains,
                        position_d=np.array([task.position_d[0], task.position_d[1],
                                             core_far.p_lost[2] - 0.01]),
                        twist_d=np.zeros(6)), rtol=1e-12, atol=1e-9)
    # contact again: as at first impact, eq. 18; lost again elsewhere: from there
    assert step(core, 11, qs[11], c, PRESSING).phase is Mode.IMPACT_TRANSITION
    phases = [step(core, k, qs[k], c, PRESSING if k < 23 else NO_FORCE).phase
              for k in range(12, 29)]
    assert phases == [Mode.IMPACT_TRANSITION] * 9 + [Mode.CONTACT] * 7 + [Mode.CONTACT_LOST]
    np.testing.assert_array_equal(core.p_lost, osm.contact_pose(qs[28])[0])


def test_each_tick_has_the_coefficients_it_is_given(osm, home):
    # J0, Lambda0 and the specification change with the update: the tick's own are used,
    # the law's and the integrals' (their errors along that update's Omega, Omega_tilde)
    q1 = home + np.array([0.2, -0.15, 0.1, 0.3, -0.2, 0.25])
    tilted = TaskSpecification.from_flags(
        R_f=np.array([[1.0, 0.0, 0.0], [0.0, 0.8, -0.6], [0.0, 0.6, 0.8]]), sigma_f=(1, 1, 0),
        sigma_r=(1, 1, 0))
    task = task_at(osm, home)
    core = started(osm, 'translation', task, gain_ramp_s=0.0)
    integral = IntegralAction(SETTINGS.integral_limit_motion,
                              SETTINGS.integral_limit_force)
    position, rotation = osm.contact_pose(home)
    for k, c in enumerate((coefficients(osm, home), coefficients(osm, q1, tilted),
                           coefficients(osm, home))):
        out = step(core, k, home, c, PRESSING)
        reference = TaskReference(Mode.CONTACT, c.Omega, c.Omega_tilde, task.position_d,
                                  task.rotation_d, task.twist_d, task.accel_d, task.wrench_d)
        state = EndEffectorState(position, rotation, c.J0 @ QD, PRESSING, np.zeros(6))
        gains = c.gains.block('translation')
        terms = integral.update(c.Omega[:3, :3] @ pose_error(reference, state, 'translation'),
                                c.Omega_tilde[:3, :3] @ (F_D - PRESSING)[:3], gains, T)
        np.testing.assert_allclose(
            out.torque, law(osm, 'translation', c, Mode.CONTACT, home, PRESSING, task, gains,
                            integral=terms), rtol=1e-12, atol=1e-9)


def test_the_integrals_start_after_their_delay_and_stop_outside_contact(osm, home):
    c = coefficients(osm, home)
    task = task_at(osm, home)
    core = started(osm, 'translation', task, integral_delay_s=0.05)
    gains = c.gains.block('translation')
    paper = law(osm, 'translation', c, Mode.CONTACT, home, PRESSING, task, gains)
    torques = [step(core, k, home, c, PRESSING).torque for k in range(12)]
    # the first 9 ticks within the delay: the paper's law; then the integrals act
    for tau in torques[:9]:
        np.testing.assert_allclose(tau, paper, rtol=1e-12, atol=1e-9)
    assert all(np.linalg.norm(tau - paper) > 1e-6 for tau in torques[9:])
    # z_f = 3 ticks of the force error along Omega_tilde (N s)
    np.testing.assert_allclose(core.integral.z_f, [0.0, 0.0, 3 * T * (F_D - PRESSING)[2]])


def test_a_continuing_specification_keeps_the_phase_integrals_and_force_scale(osm, home):
    c = coefficients(osm, home)
    task = task_at(osm, home, Mode.IMPACT_TRANSITION)
    core = started(osm, 'translation', task, gain_ramp_s=0.0)
    for k in range(12):
        step(core, k, home, c, PRESSING)
    k, out = swing_until_reported(core, c, home, 12)
    step(core, k + 1, home, c, PRESSING)
    z_f = core.integral.z_f.copy()
    assert core.phase is Mode.CONTACT and core.force_scale == 0.5 and z_f.any()
    # the next segment of a streamed reference: same phase_revision, new x_d
    moved = dataclasses.replace(task, revision=2, position_d=task.position_d + 0.01,
                                reference_ns=START_NS + 10 * T_NS)
    assert core.needs_task(2) and not core.needs_task(1)
    core.take_task(moved, START_NS + 20 * T_NS)
    assert core.task_start_ns == START_NS + 10 * T_NS
    out = step(core, k + 2, home, c, PRESSING)
    assert out.phase is Mode.CONTACT and core.force_scale == 0.5
    np.testing.assert_allclose(core.integral.z_f, z_f + T * (F_D - PRESSING)[:3] * [0, 0, 1])
    # a new specification: the phase, integrals and force scale start again
    core.take_task(dataclasses.replace(moved, revision=3, phase_revision=3), START_NS)
    assert core.force_scale == 1.0 and core.lowerings == 0 and not core.integral.z_f.any()
    assert step(core, k + 3, home, c, NO_FORCE).phase is Mode.APPROACH


def test_the_swings_go_on_only_with_a_continuing_specification(osm, home):
    c = coefficients(osm, home)
    task = task_at(osm, home)
    for phase_revision, reported in ((0, True), (2, False)):
        core = started(osm, 'translation', task)
        assert not any(step(core, k, home, c, swinging(k)).warning for k in range(4))
        core.take_task(dataclasses.replace(task, revision=2, phase_revision=phase_revision),
                       START_NS)
        # 3 sign changes before, 3 after: an oscillation only when they are counted on
        outs = [step(core, k, home, c, swinging(k)) for k in range(4, 8)]
        assert any(out.warning for out in outs) is reported


def test_configure_changes_the_settings_and_keeps_the_state(osm, home):
    c = coefficients(osm, home)
    core = started(osm, 'translation', task_at(osm, home, Mode.IMPACT_TRANSITION))
    core.configure(settings(contact_threshold_n=20.0))        # 9 N is no contact now
    assert step(core, 0, home, c, PRESSING).phase is Mode.APPROACH
    core.configure(settings(transition_duration_s=0.01))
    assert [step(core, k, home, c, 2 * PRESSING).phase for k in (1, 2, 3)] == [
        Mode.IMPACT_TRANSITION, Mode.IMPACT_TRANSITION, Mode.CONTACT]
    # a wider band: the +-3 N swing is no oscillation now
    core.configure(settings(transition_duration_s=0.01, oscillation_band_n=5.0))
    assert all(step(core, k, home, c, swinging(k)).warning is None for k in range(4, 60))
    assert core.phase is Mode.CONTACT and core.force_scale == 1.0
    # every setting is taken, as by a servo built with them
    new = settings(transition_duration_s=0.02, contact_threshold_n=2.0,
                   impact_transition_control=False, transition_end_speed_mps=0.01,
                   contact_loss_time_s=0.04, integral_limit_motion=0.02,
                   integral_limit_force=5.0, integral_delay_s=0.1, gain_ramp_s=0.2,
                   oscillation_window_s=0.3, oscillation_cycles=4, oscillation_band_n=2.0)

    def taken(tick):
        t, i, o = tick.transition, tick.integral, tick.oscillation
        return [t.duration, t.threshold, t.enabled, t.end_speed, t.loss_time, i.motion_limit,
                i.force_limit, i.delay, tick.ramp.ramp_s, o.window, o.cycles, o.band]
    fresh = ServoTick('translation', osm, new)
    assert all(a != b for a, b in zip(taken(core), taken(fresh)))
    core.configure(new)
    assert taken(core) == taken(fresh) and core.settings is new
    assert core.phase is Mode.CONTACT                        # the state goes on
    # without the dynamics compensation: the same tick less b_tilde + g
    task = task_at(osm, home)
    with_it, without = (started(osm, 'translation', task) for _ in range(2))
    without.configure(settings(add_dynamics_compensation=False))
    difference = (step(with_it, 0, home, c, PRESSING).torque
                  - step(without, 0, home, c, PRESSING).torque)
    compensation = b_tilde_from_coefficients(c.B_tilde, c.C_tilde, QD) + c.g
    np.testing.assert_allclose(difference, compensation, rtol=1e-12, atol=1e-9)
    assert np.linalg.norm(compensation) > 1.0


@pytest.mark.parametrize('field, value, says', [
    ('transition_duration_s', -0.01, '>= 0 s'), ('contact_threshold_n', 0.0, '> 0 N'),
    ('gain_ramp_s', float('nan'), '>= 0 s'), ('integral_limit_force', -1.0, '> 0 N or N m'),
    ('oscillation_action', 'panic', "one of ['lower_gains', 'hold', 'off']"),
    ('oscillation_cycles', 2.5, 'integer >= 1'), ('oscillation_gain_factor', 1.0, '(0, 1)')])
def test_bad_settings_are_refused_naming_the_field_value_and_limit(field, value, says):
    with pytest.raises(ValueError) as err:
        settings(**{field: value})
    message = str(err.value)
    assert message.startswith(f'{field} = {value!r}') and says in message, message


def test_a_tick_needs_a_block_and_a_specification(osm, home):
    with pytest.raises(ValueError, match='block: expected one of'):
        ServoTick('elbow', osm, settings())
    core = ServoTick('rotation', osm, settings())
    assert core.needs_task(0)
    with pytest.raises(RuntimeError, match='take_task first'):
        step(core, 0, home, coefficients(osm, home), PRESSING)
