"""Force-sensor signal processing: filters, rate, tare, the wrench frame change, the chain."""

import math

from cosmos_control import (
    applied_wrench_bound,
    BiasEstimator,
    ForceRateEstimator,
    LOW_PASS_PEAK_GAIN,
    LowPassFilter,
    SensingChain,
    wrench_to_base,
)
import numpy as np
import pinocchio as pin
import pytest

DT = 1e-3  # 1 kHz sensor


def steady_state_amplitude(filt, frequency_hz: float, cycles: int = 60) -> float:
    """Feed a unit sine; return the output amplitude over the last 10 cycles."""
    n = int(round(cycles / (frequency_hz * DT)))
    t = np.arange(n) * DT
    out = np.array([float(filt.update(math.sin(2 * math.pi * frequency_hz * tk)))
                    for tk in t])
    return float(np.abs(out[-int(round(10 / (frequency_hz * DT))):]).max())


@pytest.mark.parametrize('order', [1, 2])
def test_low_pass_dc_gain_and_cutoff(order):
    """
    DC gain 1 (to rounding); gain 1/sqrt(2) at the cut-off (bilinear with pre-warping).

    The amplitude is read as the peak of the sampled sine (20 samples per period at
    50 Hz), so it under-reads by up to 1 - cos(pi/20) = 1.2 %: tolerance 1.5 %.
    """
    filt = LowPassFilter(50.0, DT, order=order)
    for _ in range(2000):
        y = filt.update(np.array([3.0, -2.0, 0.5]))
    np.testing.assert_allclose(y, [3.0, -2.0, 0.5], rtol=1e-12)
    filt = LowPassFilter(50.0, DT, order=order)
    filt.reset(0.0)
    assert steady_state_amplitude(filt, 50.0) == pytest.approx(1 / math.sqrt(2), rel=0.015)
    filt.reset(0.0)
    low = steady_state_amplitude(filt, 2.0)
    filt.reset(0.0)
    high = steady_state_amplitude(filt, 200.0)
    assert low == pytest.approx(1.0, abs=0.01)
    assert high < (0.3 if order == 1 else 0.08)  # -20 dB/decade vs -40 dB/decade


def test_low_pass_starts_without_transient_and_resets():
    filt = LowPassFilter(10.0, DT)
    assert filt.output is None
    np.testing.assert_allclose(filt.update([1.0, 2.0]), [1.0, 2.0])  # steady state at start
    y = filt.update([2.0, 2.0])
    assert 1.0 < y[0] < 2.0 and y[1] == pytest.approx(2.0)
    filt.reset()
    assert filt.output is None


@pytest.mark.parametrize('kwargs, field', [
    ({'cutoff_hz': 600.0, 'dt': DT}, 'cutoff_hz'),  # above Nyquist (500 Hz)
    ({'cutoff_hz': -1.0, 'dt': DT}, 'cutoff_hz'),
    ({'cutoff_hz': 10.0, 'dt': 0.0}, 'dt'),
    ({'cutoff_hz': 10.0, 'dt': DT, 'order': 3}, 'order'),
])
def test_low_pass_refusals(kwargs, field):
    with pytest.raises(ValueError, match=field):
        LowPassFilter(**kwargs)


def test_force_rate_estimator_ramp_and_sine():
    rate = ForceRateEstimator(40.0, DT)
    out = [rate.update(5.0 + 200.0 * k * DT) for k in range(500)]  # 200 N/s ramp
    assert out[0] == 0.0
    assert out[-1] == pytest.approx(200.0, rel=1e-9)
    # a slow sine: the derivative amplitude 2 pi f A, within the filter's attenuation
    rate.reset()
    f = 2.0
    values = [float(rate.update(math.sin(2 * math.pi * f * k * DT))) for k in range(3000)]
    amplitude = max(abs(v) for v in values[-500:])
    assert amplitude == pytest.approx(2 * math.pi * f, rel=0.01)  # |H| = 1/sqrt(1+(f/fc)^2)


def test_bias_estimator_tare():
    rng = np.random.default_rng(7)
    bias = np.array([0.3, -1.2, 0.05])
    tare = BiasEstimator(200)  # starts averaging at construction
    assert tare.collecting and not tare.ready and tare.bias is None
    with pytest.raises(RuntimeError, match='0 of 200'):
        tare.remove(np.zeros(3))
    for _ in range(199):
        reading = bias + 0.01 * rng.normal(size=3)
        np.testing.assert_array_equal(tare.update(reading), reading)  # no bias yet
    tare.update(bias + 0.01 * rng.normal(size=3))
    assert tare.ready and not tare.collecting
    # mean of 200 samples of sigma 0.01: standard error 7e-4; 4e-3 is > 5 standard errors
    np.testing.assert_allclose(tare.bias, bias, atol=4e-3)
    loaded = bias + [0.0, 0.0, 10.0]
    np.testing.assert_allclose(tare.update(loaded), [0.0, 0.0, 10.0], atol=4e-3)
    np.testing.assert_array_equal(tare(loaded), tare.update(loaded))
    # re-tare: the old bias stays in use until the new average is complete
    old = tare.bias
    tare.start()
    assert tare.collecting
    outputs = [tare.update(2.0 * bias) for _ in range(200)]
    np.testing.assert_allclose(tare.bias, 2.0 * bias, atol=1e-12)
    np.testing.assert_allclose(outputs[198], 2.0 * bias - old)  # still the old bias
    np.testing.assert_allclose(outputs[199], np.zeros(3), atol=1e-12)  # new one at once
    assert not BiasEstimator(5, start=False).collecting
    with pytest.raises(ValueError, match='n_samples'):
        BiasEstimator(0)


def test_size_argument_checks_the_sample_shape():
    filt = LowPassFilter(20.0, DT, size=6)
    rate = ForceRateEstimator(20.0, DT, size=6)
    assert filt.update(np.ones(6)).shape == (6,) and rate.update(np.ones(6)).shape == (6,)
    with pytest.raises(ValueError, match=r'sample: expected shape \(6,\)'):
        filt.update(np.ones(3))
    with pytest.raises(ValueError, match='size'):
        ForceRateEstimator(20.0, DT, size=0)


def test_wrench_to_base_hand_computed():
    """
    Sensor turned 90 deg about z0, 0.1 m above the contact point.

    f_s = (1, 0, 0) in the sensor frame is (0, 1, 0) in R0. A moment-free reading at the
    sensor means the force acts through the sensor origin; about the contact point 0.1 m
    below, its moment is r x f = (0, 0, 0.1) x (0, 1, 0) = (-0.1, 0, 0).
    """
    R_0s = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    p_sensor = np.array([0.5, 0.2, 1.1])
    p_contact = p_sensor - [0.0, 0.0, 0.1]
    wrench = wrench_to_base(R_0s, p_sensor, p_contact, [1.0, 0.0, 0.0, 0.0, 0.0, 0.2])
    np.testing.assert_allclose(wrench, [0.0, 1.0, 0.0, -0.1, 0.0, 0.2], atol=1e-15)


def test_wrench_to_base_agrees_with_pinocchio_force_transform(rng):
    """Same as changing the reference point of a pin.Force (SE3.act on a Force)."""
    for _ in range(10):
        R_0s = pin.exp3(rng.normal(size=3))
        p_sensor, p_point = rng.normal(size=3), rng.normal(size=3)
        w = rng.normal(size=6)
        # placement of the sensor frame in a frame at p_point with R0's axes
        expected = pin.SE3(R_0s, p_sensor - p_point).act(pin.Force(w[:3], w[3:])).vector
        np.testing.assert_allclose(wrench_to_base(R_0s, p_sensor, p_point, w), expected,
                                   atol=1e-12)


# ----------------------------------------------------------------------- sensing chain

FINGER_DOWN = pin.exp3(np.array([np.pi, 0.0, 0.0]))     # sensor z along -z0


def test_finger_pressing_down_reads_minus_z():
    """
    The table pushes the tip up with 10 N: the load cells read the environment's force.

    The sensor's z is -z0, so that force (0, 0, +10) N in R0 reads r = (0, 0, -10) in the
    sensor frame; the applied wrench is -r, in R0 (0, 0, -10): F_d's sign for pressing.
    The first reading passes untared (the bias is still being averaged) and starts the
    filter at its steady state, so it comes out exactly.
    """
    chain = SensingChain('finger', 60.0, 30.0, DT, tare_samples=100)
    p = np.array([0.5, -0.1, 0.3])
    F_s, Fdot_s = chain.update([0.0, 0.0, -10.0, 0.0, 0.0, 0.0], FINGER_DOWN, p, p)
    np.testing.assert_allclose(F_s, [0.0, 0.0, -10.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_array_equal(Fdot_s, np.zeros(6))
    # the wrist reads what the tool exerts on it (the environment's push): minus it too
    wrist = SensingChain('wrist', 60.0, 30.0, DT, tare_samples=100)
    F_s, _ = wrist.update([0.0, 0.0, -10.0, 0.0, 0.0, 0.0], FINGER_DOWN, p, p)
    np.testing.assert_allclose(F_s, [0.0, 0.0, -10.0, 0.0, 0.0, 0.0], atol=1e-12)


def test_frame_change_is_wrench_to_base_of_the_applied_wrench(rng):
    """Finger [-r; 0] (its moment entries unused) and wrist [-f; -m], to R0 at p_contact."""
    for _ in range(10):
        R, p_sensor, p_contact = pin.exp3(rng.normal(size=3)), rng.normal(size=3), \
            rng.normal(size=3)
        reading = rng.normal(size=6)
        finger = SensingChain('finger', 60.0, 30.0, DT, tare_samples=100)
        np.testing.assert_allclose(
            finger.update(reading, R, p_sensor, p_contact)[0],
            wrench_to_base(R, p_sensor, p_contact, np.r_[-reading[:3], 0.0, 0.0, 0.0]),
            rtol=1e-12, atol=1e-12)
        wrist = SensingChain('wrist', 60.0, 30.0, DT, tare_samples=100)
        np.testing.assert_allclose(wrist.update(reading, R, p_sensor, p_contact)[0],
                                   wrench_to_base(R, p_sensor, p_contact, -reading),
                                   rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize('source', ['finger', 'wrist'])
def test_chain_equals_the_pieces_with_a_tare(rng, source):
    """
    Tare, sign, frame change, low-pass and rate: the pieces one by one, tick by tick.

    As the force sensor node ran them: BiasEstimator on the raw reading, [-r; 0] for the
    finger and minus the reading for the wrist, wrench_to_base, LowPassFilter (6,),
    ForceRateEstimator of its output; a tare in the middle and a moving sensor. The same
    operations: equal to 1e-12.
    """
    chain = SensingChain(source, 40.0, 20.0, DT, tare_samples=20)
    bias, low_pass, rate = (BiasEstimator(20), LowPassFilter(40.0, DT, size=6),
                            ForceRateEstimator(20.0, DT, size=6))
    offset = rng.normal(size=6)
    for k in range(300):
        if k == 150:
            chain.tare()
            bias.start()
        R = pin.exp3(np.array([np.pi, 0.0, 0.001 * k]))
        p_sensor, p_contact = np.array([0.5, 0.0, 0.3 - 1e-4 * k]), np.array([0.5, 0.0, 0.25])
        load = np.r_[0.0, 0.0, -10.0 * min(1.0, k / 100.0), 0.0, 0.0, 0.0]
        reading = offset + load + 0.05 * rng.normal(size=6)
        tared = bias.update(reading)
        applied = np.r_[-tared[:3], 0.0, 0.0, 0.0] if source == 'finger' else -tared
        F_s = low_pass.update(wrench_to_base(R, p_sensor, p_contact, applied))
        Fdot_s = rate.update(F_s)
        got = chain.update(reading, R, p_sensor, p_contact)
        np.testing.assert_allclose(got[0], F_s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got[1], Fdot_s, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(chain.bias.bias, bias.bias, rtol=1e-12)


def test_tare_removes_the_unloaded_reading():
    """After tare_samples unloaded readings the bias is theirs; a load then reads alone."""
    p = np.zeros(3)
    chain = SensingChain('finger', 60.0, 30.0, DT, tare_samples=10)
    offset = np.array([0.3, -1.2, 0.5, 0.0, 0.0, 0.0])
    for _ in range(10):
        chain.update(offset, np.eye(3), p, p)
    assert chain.bias.ready
    np.testing.assert_allclose(chain.bias.bias, offset, rtol=1e-12)
    for _ in range(500):                      # 0.5 s: the 60 Hz low-pass has settled
        F_s, Fdot_s = chain.update(offset + [0.0, 0.0, 10.0, 0.0, 0.0, 0.0], np.eye(3), p, p)
    np.testing.assert_allclose(F_s, [0.0, 0.0, -10.0, 0.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(Fdot_s, np.zeros(6), atol=1e-6)
    # new filters (parameters changed) keep the bias; a tare averages again
    chain.set_filters(30.0, 10.0, DT)
    F_s, _ = chain.update(offset + [0.0, 0.0, 10.0, 0.0, 0.0, 0.0], np.eye(3), p, p)
    np.testing.assert_allclose(F_s, [0.0, 0.0, -10.0, 0.0, 0.0, 0.0], atol=1e-12)
    chain.tare()
    assert chain.bias.collecting


def test_chain_refusals():
    with pytest.raises(ValueError, match="source:.*'elbow'"):
        SensingChain('elbow', 60.0, 30.0, DT, 10)
    with pytest.raises(ValueError, match='cutoff_hz'):
        SensingChain('finger', 600.0, 30.0, DT, 10)
    with pytest.raises(ValueError, match='n_samples'):
        SensingChain('finger', 60.0, 30.0, DT, 0)
    with pytest.raises(ValueError, match=r'sample: expected shape \(6,\)'):
        SensingChain('finger', 60.0, 30.0, DT, 10).update(np.ones(3), np.eye(3), np.zeros(3),
                                                          np.zeros(3))


def test_low_pass_peak_gain_bound_holds_at_every_cutoff():
    """LOW_PASS_PEAK_GAIN bounds the filter's sum |h| (its gain for the worst input)."""
    worst = 0.0
    for cutoff in np.linspace(0.01, 0.499, 60) / 0.005:      # every cut-off below Nyquist
        f = LowPassFilter(cutoff, 0.005)
        b, a = f.b, f.a
        y = np.zeros(3000)
        for n in range(3000):
            y[n] = (b[0] * (n == 0) + b[1] * (n == 1) + b[2] * (n == 2)
                    - a[1] * (y[n - 1] if n > 0 else 0.0) - a[2] * (y[n - 2] if n > 1 else 0.0))
        worst = max(worst, float(np.abs(y).sum()))
    assert 2.0 < worst <= LOW_PASS_PEAK_GAIN       # near Nyquist it rings: the bound matters


def test_the_applied_wrench_never_exceeds_its_bound(rng):
    """Readings at the range's edge, a bias at the other edge, any frame: within the bound."""
    force_range, moment_range, lever = 200.0, 20.0, 0.1
    bound_f, bound_m = applied_wrench_bound(force_range, moment_range, lever)
    chain = SensingChain('wrist', 99.0, 30.0, 0.005, tare_samples=1)
    R = pin.rpy.rpyToMatrix(*rng.uniform(-3, 3, 3))
    p_sensor, p_contact = np.zeros(3), R @ np.array([0.0, 0.0, lever])
    edge = np.r_[np.full(3, force_range), np.full(3, moment_range)]
    chain.update(edge, R, p_sensor, p_contact)                   # the bias: +range
    peak = np.zeros(6)
    for k in range(400):                                          # then -range, +range, ...
        F, _ = chain.update(edge * (-1.0 if (k // 3) % 2 == 0 else 1.0), R, p_sensor,
                            p_contact)
        peak = np.maximum(peak, np.abs(F))
    assert peak[:3].max() <= bound_f and peak[3:].max() <= bound_m
    assert peak[:3].max() > force_range                           # the bound is not idle
