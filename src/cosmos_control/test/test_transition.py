"""ImpactTransition: APPROACH -> IMPACT_TRANSITION (eq. 18) -> CONTACT, or straight to CONTACT."""

from cosmos_control import ImpactTransition, Mode, TaskSpecification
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
