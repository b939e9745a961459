"""ImpactTransition: APPROACH -> IMPACT_TRANSITION (eq. 18) -> CONTACT, or straight to CONTACT."""

from cosmos_control import ImpactTransition, lost_contact_reference, Mode, TaskSpecification
import numpy as np
import pytest

DT = 0.005
OMEGA_TILDE = TaskSpecification.from_flags(sigma_f=(1, 1, 0)).Omega_tilde  # force along z0


def wrench(fz: float, fx: float = 0.0) -> np.ndarray:
    return np.array([fx, 0.0, fz, 0.0, 0.0, 0.0])


def test_phases_with_transition_control():
    phases = ImpactTransition(duration=0.02, threshold=1.0)
    assert phases.update(wrench(-0.5), OMEGA_TILDE, DT) is Mode.APPROACH
    # a force outside the force directions is not contact
    assert phases.update(wrench(0.0, fx=5.0), OMEGA_TILDE, DT) is Mode.APPROACH
    assert phases.update(wrench(-1.5), OMEGA_TILDE, DT) is Mode.IMPACT_TRANSITION
    seen = [phases.update(wrench(-3.0), OMEGA_TILDE, DT) for _ in range(4)]
    assert seen == [Mode.IMPACT_TRANSITION] * 3 + [Mode.CONTACT]   # 4 ticks = 20 ms
    # once in contact it stays there, whatever the force does (until reset)
    assert phases.update(wrench(0.0), OMEGA_TILDE, DT) is Mode.CONTACT
    phases.reset()
    assert phases.phase is Mode.APPROACH


def test_without_transition_control_first_contact_is_eq_17():
    phases = ImpactTransition(duration=0.05, threshold=1.0, enabled=False)
    assert phases.update(wrench(-0.5), OMEGA_TILDE, DT) is Mode.APPROACH
    assert phases.update(wrench(-1.5), OMEGA_TILDE, DT) is Mode.CONTACT


def test_zero_duration_keeps_eq_18():
    phases = ImpactTransition(duration=0.0, threshold=1.0)
    phases.update(wrench(-2.0), OMEGA_TILDE, DT)
    assert all(phases.update(wrench(-2.0), OMEGA_TILDE, DT) is Mode.IMPACT_TRANSITION
               for _ in range(50))


@pytest.mark.parametrize('duration, threshold', [(-1.0, 1.0), (0.1, 0.0), (np.nan, 1.0)])
def test_bad_settings_are_refused(duration, threshold):
    with pytest.raises(ValueError):
        ImpactTransition(duration, threshold)


def test_end_speed_makes_the_transition_last_until_the_impact_is_dissipated():
    phases = ImpactTransition(duration=0.01, threshold=1.0, end_speed=0.01)
    moving = np.array([0.0, 0.0, -0.05, 0.0, 0.0, 0.0])     # still going into the surface
    sliding = np.array([0.5, 0.0, -0.001, 0.0, 0.0, 0.0])   # fast only along the surface
    phases.update(wrench(-2.0), OMEGA_TILDE, DT, moving)
    assert [phases.update(wrench(-9.0), OMEGA_TILDE, DT, moving) for _ in range(4)] == \
        [Mode.IMPACT_TRANSITION] * 4                   # 20 ms > duration, still fast
    assert phases.update(wrench(-9.0), OMEGA_TILDE, DT, sliding) is Mode.CONTACT


def test_end_speed_transition_ends_at_the_latest_after_ten_durations():
    phases = ImpactTransition(duration=0.01, threshold=1.0, end_speed=0.01)
    moving = np.array([0.0, 0.0, -0.05, 0.0, 0.0, 0.0])
    phases.update(wrench(-2.0), OMEGA_TILDE, DT, moving)
    seen = [phases.update(wrench(-9.0), OMEGA_TILDE, DT, moving) for _ in range(20)]
    assert seen.index(Mode.CONTACT) == 19                       # 20 ticks = 0.1 s = 10 x 10 ms
    with pytest.raises(ValueError, match='end_speed'):
        ImpactTransition(0.01, 1.0, end_speed=-1.0)


# ------------------------------------------------------------------ contact loss
F_D = wrench(-10.0)           # pressing 10 N down


def in_contact(loss_time=0.03, enabled=True):
    phases = ImpactTransition(duration=0.02, threshold=1.0, enabled=enabled,
                              loss_time=loss_time)
    phases.reset(Mode.CONTACT)
    return phases


def test_contact_lost_after_loss_time_below_the_threshold():
    phases = in_contact()
    assert phases.update(wrench(-10.0), OMEGA_TILDE, DT, F_d=F_D) is Mode.CONTACT
    seen = [phases.update(wrench(-0.5), OMEGA_TILDE, DT, F_d=F_D) for _ in range(7)]
    # 0.03 s = 6 ticks below 1 N: lost on the 6th
    assert seen == [Mode.CONTACT] * 5 + [Mode.CONTACT_LOST] * 2
    assert phases.losses == 1
    # a dip shorter than loss_time is not a loss: the count starts again
    phases = in_contact()
    for _ in range(5):
        phases.update(wrench(-0.5), OMEGA_TILDE, DT, F_d=F_D)
    phases.update(wrench(-3.0), OMEGA_TILDE, DT, F_d=F_D)
    assert all(phases.update(wrench(-0.5), OMEGA_TILDE, DT, F_d=F_D) is Mode.CONTACT
               for _ in range(5))


def test_no_loss_without_a_force_target_or_with_detection_off():
    zero_force = in_contact()          # zero-force control: nothing pressed, nothing lost
    assert all(zero_force.update(wrench(0.0), OMEGA_TILDE, DT, F_d=wrench(0.0))
               is Mode.CONTACT for _ in range(50))
    off = in_contact(loss_time=0.0)
    assert all(off.update(wrench(0.0), OMEGA_TILDE, DT, F_d=F_D) is Mode.CONTACT
               for _ in range(50))
    sideways = in_contact()            # a target only along a motion direction
    assert all(sideways.update(wrench(0.0), OMEGA_TILDE, DT, F_d=wrench(0.0, fx=10.0))
               is Mode.CONTACT for _ in range(50))


@pytest.mark.parametrize('enabled,after', [(True, Mode.IMPACT_TRANSITION),
                                           (False, Mode.CONTACT)])
def test_re_contact_goes_through_eq_18_as_at_first_impact(enabled, after):
    phases = in_contact(enabled=enabled)
    for _ in range(6):
        phases.update(wrench(0.0), OMEGA_TILDE, DT, F_d=F_D)
    assert phases.phase is Mode.CONTACT_LOST
    assert phases.update(wrench(-0.5), OMEGA_TILDE, DT, F_d=F_D) is Mode.CONTACT_LOST
    assert phases.elapsed == pytest.approx(DT)        # time since the loss
    assert phases.update(wrench(-2.0), OMEGA_TILDE, DT, F_d=F_D) is after
    if enabled:
        seen = [phases.update(wrench(-5.0), OMEGA_TILDE, DT, F_d=F_D) for _ in range(4)]
        assert seen[-1] is Mode.CONTACT                 # after the 20 ms of eq. 18


def test_lost_contact_reference_moves_towards_the_surface_then_holds():
    position_d = np.array([0.5, 0.1, 0.2])
    twist_d = np.array([0.0, 0.05, 0.0, 0.0, 0.0, 0.1])
    p_lost = np.array([0.4, 0.12, 0.25])
    speed, travel = 0.02, 0.01
    for elapsed, s, moving in ((0.0, 0.0, True), (0.25, 0.005, True), (0.5, 0.01, False),
                               (3.0, 0.01, False)):
        p, v = lost_contact_reference(position_d, twist_d, OMEGA_TILDE, F_D, p_lost, speed,
                                      travel, elapsed)
        # the motion directions follow the task; along z0 from p_lost down (F_d's side)
        np.testing.assert_allclose(p, [0.5, 0.1, 0.25 - s])
        np.testing.assert_allclose(v, [0.0, 0.05, -speed if moving else 0.0, 0.0, 0.0, 0.1])


def test_loss_time_is_checked():
    with pytest.raises(ValueError, match=r'loss_time = -1: must be a finite number >= 0 s'):
        ImpactTransition(0.05, 1.0, loss_time=-1)
    with pytest.raises(ValueError, match=r'start: expected approach or contact'):
        ImpactTransition(0.05, 1.0).reset(Mode.FREE_MOTION)
