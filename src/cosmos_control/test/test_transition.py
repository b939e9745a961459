"""ImpactTransition: approach -> transition (eq. 18) -> contact, or straight to contact."""

from cosmos_control import ImpactTransition, TaskSpecification
import numpy as np
import pytest

DT = 0.005
OMEGA_TILDE = TaskSpecification.from_flags(sigma_f=(1, 1, 0)).Omega_tilde  # force along z0


def wrench(fz: float, fx: float = 0.0) -> np.ndarray:
    return np.array([fx, 0.0, fz, 0.0, 0.0, 0.0])


def test_phases_with_transition_control():
    phases = ImpactTransition(duration=0.02, threshold=1.0)
    assert phases.update(wrench(-0.5), OMEGA_TILDE, DT) == 'approach'
    # a force outside the force directions is not contact
    assert phases.update(wrench(0.0, fx=5.0), OMEGA_TILDE, DT) == 'approach'
    assert phases.update(wrench(-1.5), OMEGA_TILDE, DT) == 'transition'
    seen = [phases.update(wrench(-3.0), OMEGA_TILDE, DT) for _ in range(4)]
    assert seen == ['transition', 'transition', 'transition', 'contact']   # 4 ticks = 20 ms
    # once in contact it stays there, whatever the force does (until reset)
    assert phases.update(wrench(0.0), OMEGA_TILDE, DT) == 'contact'
    phases.reset()
    assert phases.phase == 'approach'


def test_without_transition_control_first_contact_is_eq_17():
    phases = ImpactTransition(duration=0.05, threshold=1.0, enabled=False)
    assert phases.update(wrench(-0.5), OMEGA_TILDE, DT) == 'approach'
    assert phases.update(wrench(-1.5), OMEGA_TILDE, DT) == 'contact'


def test_zero_duration_keeps_eq_18():
    phases = ImpactTransition(duration=0.0, threshold=1.0)
    phases.update(wrench(-2.0), OMEGA_TILDE, DT)
    assert all(phases.update(wrench(-2.0), OMEGA_TILDE, DT) == 'transition' for _ in range(50))


@pytest.mark.parametrize('duration, threshold', [(-1.0, 1.0), (0.1, 0.0), (np.nan, 1.0)])
def test_bad_settings_are_refused(duration, threshold):
    with pytest.raises(ValueError):
        ImpactTransition(duration, threshold)
