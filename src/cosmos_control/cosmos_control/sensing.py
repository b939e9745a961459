"""
Signal processing for the force-sensor processor: filtering, force rate, tare, frames.

All filters are discrete, run at a fixed sample period ``dt`` (s) and work on scalars or
arrays of any fixed shape (a (3,) force, a (6,) wrench). The first sample initialises the
state to the steady state for that input (no start-up transient) unless ``reset`` was
given a value.

Sign convention of wrenches (project-wide, see cosmos_interfaces/TaskSpec): a wrench
[f; m] is the force and moment the finger tip APPLIES TO THE ENVIRONMENT; ``wrench_to_base``
is linear, so it keeps whichever convention its input uses. ``SensingChain`` is where a
raw reading gets that sign: the pieces chained as the force sensor processor runs them.
"""

import math
from typing import Optional, Tuple, Union

import numpy as np

from .payload import GRAVITY, Payload

Signal = Union[float, np.ndarray]
#: The finger's load cells measure forces only: the moment part of its applied wrench.
_NO_MOMENT = np.zeros(3)


def _check_rate(cutoff_hz: float, dt: float) -> None:
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f'dt: must be finite and > 0 s, got {dt!r}')
    nyquist = 0.5 / dt
    if not (np.isfinite(cutoff_hz) and 0.0 < cutoff_hz < nyquist):
        raise ValueError(
            f'cutoff_hz: must be in (0, {nyquist:g}) Hz (Nyquist for dt = {dt:g} s), '
            f'got {cutoff_hz!r}')


def _check_size(size: Optional[int]) -> Optional[int]:
    if size is not None and (int(size) != size or size < 1):
        raise ValueError(f'size: must be a positive integer or None, got {size!r}')
    return None if size is None else int(size)


def _sample(x: Signal, size: Optional[int]) -> np.ndarray:
    x = np.array(x, dtype=float)
    if size is not None and x.shape != (size,):
        raise ValueError(f'sample: expected shape ({size},), got {x.shape}')
    return x


class LowPassFilter:
    """
    First- or second-order (Butterworth) discrete low-pass filter.

    Designed by the bilinear transform with frequency pre-warping, so the gain is exactly
    1 at DC and exactly 1/sqrt(2) (-3 dB) at ``cutoff_hz``.
    """

    def __init__(self, cutoff_hz: float, dt: float, order: int = 2,
                 size: Optional[int] = None) -> None:
        """
        Design the filter: cut-off (Hz), sample period (s), order 1 or 2.

        ``size``: if given, every sample must be a vector of that length (checked).
        """
        _check_rate(cutoff_hz, dt)
        self.size = _check_size(size)
        if order not in (1, 2):
            raise ValueError(f'order: must be 1 or 2, got {order!r}')
        self.cutoff_hz = float(cutoff_hz)
        self.dt = float(dt)
        self.order = order
        K = math.tan(math.pi * cutoff_hz * dt)  # pre-warped analogue cut-off, x dt/2
        if order == 1:
            self.b = np.array([K, K]) / (1.0 + K)
            self.a = np.array([1.0, (K - 1.0) / (K + 1.0)])
        else:
            norm = 1.0 / (1.0 + math.sqrt(2.0) * K + K * K)
            b0 = K * K * norm
            self.b = np.array([b0, 2.0 * b0, b0])
            self.a = np.array([1.0, 2.0 * (K * K - 1.0) * norm,
                               (1.0 - math.sqrt(2.0) * K + K * K) * norm])
        self._x: Optional[list] = None
        self._y: Optional[list] = None

    def reset(self, value: Optional[Signal] = None) -> None:
        """Forget the state; with ``value``, start at the steady state for that input."""
        if value is None:
            self._x = self._y = None
        else:
            v = np.array(value, dtype=float)
            self._x = [v.copy() for _ in range(self.order)]
            self._y = [v.copy() for _ in range(self.order)]

    @property
    def output(self) -> Optional[np.ndarray]:
        """Return the last filtered value, or None before the first sample."""
        return None if self._y is None else self._y[0].copy()

    def update(self, x: Signal) -> np.ndarray:
        """Filter one sample; return the filtered value (same shape as x)."""
        x = _sample(x, self.size)
        if self._x is None:
            self.reset(x)
        y = self.b[0] * x
        for k in range(self.order):
            y = y + self.b[k + 1] * self._x[k] - self.a[k + 1] * self._y[k]
        self._x = [x] + self._x[:-1]
        self._y = [y] + self._y[:-1]
        return y.copy()

    __call__ = update


class ForceRateEstimator:
    """
    Filtered derivative of a force signal (N/s), for the force-rate feedback of eq. 18-21.

    H(s) = s w_c / (s + w_c), discretised by the bilinear transform with pre-warping: the
    derivative for frequencies well below ``cutoff_hz``, rolled off above it (sensor
    noise). A ramp of slope r gives r in steady state exactly.
    """

    def __init__(self, cutoff_hz: float, dt: float, size: Optional[int] = None) -> None:
        """Design the estimator: cut-off (Hz), sample period (s), optional vector size."""
        _check_rate(cutoff_hz, dt)
        self.size = _check_size(size)
        self.cutoff_hz = float(cutoff_hz)
        self.dt = float(dt)
        K = math.tan(math.pi * cutoff_hz * dt)
        c = 2.0 / dt
        w_a = K * c  # pre-warped analogue cut-off (rad/s)
        self._gain = w_a * c / (c + w_a)
        self._a1 = (w_a - c) / (c + w_a)
        self._x_prev: Optional[np.ndarray] = None
        self._y_prev: Optional[np.ndarray] = None

    def reset(self) -> None:
        """Forget the state (the next sample gives a zero rate)."""
        self._x_prev = self._y_prev = None

    def update(self, x: Signal) -> np.ndarray:
        """Add one force sample; return the estimated rate (N/s, same shape)."""
        x = _sample(x, self.size)
        if self._x_prev is None:
            self._x_prev = x.copy()
            self._y_prev = np.zeros_like(x)
        y = self._gain * (x - self._x_prev) - self._a1 * self._y_prev
        self._x_prev, self._y_prev = x, y
        return y.copy()

    __call__ = update


class BiasEstimator:
    """
    Tare: average ``n_samples`` unloaded readings (the bias), then subtract it.

    Averaging starts at construction (unless ``start=False``) and again on each ``start()``
    (alias ``tare()``). ``update(reading)`` feeds the average while one is being taken and
    always returns reading - bias, with the last completed bias (no bias yet: the reading
    unchanged), so it can sit in a sensor pipeline like a filter. ``remove`` only
    subtracts, and refuses before any bias is known.
    """

    def __init__(self, n_samples: int, start: bool = True) -> None:
        """Set the number of samples to average (>= 1); optionally start averaging now."""
        if int(n_samples) != n_samples or n_samples < 1:
            raise ValueError(f'n_samples: must be an integer >= 1, got {n_samples!r}')
        self.n_samples = int(n_samples)
        self._bias: Optional[np.ndarray] = None
        self._sum: Optional[np.ndarray] = None
        self._count = 0
        self._collecting = False
        if start:
            self.start()

    def start(self) -> None:
        """Average the next ``n_samples`` readings as the new bias (old one used until then)."""
        self._sum = None
        self._count = 0
        self._collecting = True

    tare = start

    @property
    def collecting(self) -> bool:
        """Tell whether an average is being taken."""
        return self._collecting

    @property
    def ready(self) -> bool:
        """Tell whether a bias is known."""
        return self._bias is not None

    @property
    def bias(self) -> Optional[np.ndarray]:
        """Return the estimated bias, or None until ready."""
        return None if self._bias is None else self._bias.copy()

    def update(self, reading: Signal) -> np.ndarray:
        """Feed the average if one is being taken; return reading - bias."""
        reading = np.array(reading, dtype=float)
        if self._collecting:
            self._sum = reading.copy() if self._sum is None else self._sum + reading
            self._count += 1
            if self._count >= self.n_samples:
                self._bias = self._sum / self._count
                self._collecting = False
        return reading if self._bias is None else reading - self._bias

    def remove(self, reading: Signal) -> np.ndarray:
        """Return reading - bias. Raises RuntimeError before the bias is known."""
        if self._bias is None:
            raise RuntimeError(
                f'bias: not known yet ({self._count} of {self.n_samples} samples)')
        return np.array(reading, dtype=float) - self._bias

    __call__ = remove


def wrench_to_base(R_0s: np.ndarray, p_sensor_0: np.ndarray, p_point_0: np.ndarray,
                   wrench_sensor: np.ndarray) -> np.ndarray:
    """
    Express a wrench measured in a sensor frame in R0, with its moment about a given point.

    :param R_0s: orientation of the sensor frame in R0 (3, 3; columns: sensor axes in R0).
    :param p_sensor_0: sensor frame origin in R0 (m), the point the measured moment is
        taken about.
    :param p_point_0: point in R0 (m) to take the moment about (e.g. the contact point).
    :param wrench_sensor: [f_s; m_s] (6,) in sensor coordinates (N, N m).
    :returns: [f_0; m_0] (6,) in R0 with f_0 = R_0s f_s and
        m_0 = R_0s m_s + (p_sensor_0 - p_point_0) x f_0, i.e. the moment of the same force
        system about p_point_0. The sign convention (wrench applied to the environment, or
        by it) is whatever the input uses.
    """
    R = np.asarray(R_0s, dtype=float)
    w = np.asarray(wrench_sensor, dtype=float)
    if R.shape != (3, 3) or w.shape != (6,):
        raise ValueError(f'R_0s / wrench_sensor: expected (3, 3) and (6,), got {R.shape} and '
                         f'{w.shape}')
    f_0 = R @ w[:3]
    x, y, z = np.asarray(p_sensor_0, dtype=float) - np.asarray(p_point_0, dtype=float)
    fx, fy, fz = f_0
    # lever x f_0 written out: np.cross costs ten times more on 3-vectors (per servo tick)
    m_0 = R @ w[3:] + np.array((y * fz - z * fy, z * fx - x * fz, x * fy - y * fx))
    return np.concatenate((f_0, m_0))


#: Force sources: the finger's three load cells, or the six-axis force wrist.
#: The largest sum of |impulse response| (the peak gain for any input) of the second-order
#: LowPassFilter over every cut-off below Nyquist: 1.0 at low cut-offs, 2.41 just below
#: Nyquist (tested). A filtered signal never exceeds its input's bound times this.
LOW_PASS_PEAK_GAIN = 2.5


def applied_wrench_bound(force_range: float, moment_range: float,
                         lever: float) -> Tuple[float, float]:
    """
    Return (force N, moment N m): the largest |F_s| components a sensor can give.

    A raw reading within the sensor's range per component (``force_range`` N,
    ``moment_range`` N m) and a bias within it too make |reading - bias| at most
    2 sqrt(3) times the range; ``wrench_to_base`` keeps the force's norm and adds at most
    ``lever`` (m, from the sensor frame to the contact point) times it to the moment; the
    low-pass filter multiplies by at most LOW_PASS_PEAK_GAIN. A wrench beyond this did not
    come from the sensor: it is a bad sample at every reader.
    """
    scale = 2.0 * math.sqrt(3.0) * LOW_PASS_PEAK_GAIN
    return scale * force_range, scale * (moment_range + lever * force_range)


SENSOR_SOURCES = ('finger', 'wrist')


class SensingChain:
    """
    The force sensor processor's work per tick (section 5): raw reading -> F_s, Fdot_s in R0.

    Sign convention: F_s is the wrench the finger tip APPLIES TO THE ENVIRONMENT, the sign
    of F_d in eq. 22 and of the operational force in Gamma = J0^T F (eq. 6). Pressing down
    on a table with 10 N gives F_s = (0, 0, -10, 0, 0, 0) N, N m.

    - ``source='finger'``: the reading's forces r (N, in the finger sensor frame) are
      k_s times the load cells' deflections, i.e. the force the ENVIRONMENT exerts on the
      tip; so the applied wrench in the sensor frame is [-r; 0]. The load cells measure no
      moment: the reading's moment entries are not used.
    - ``source='wrist'``: the six-axis wrist's reading [f; m] (sensor frame, moment about
      its origin) is the wrench the tool exerts ON the wrist, quasi-statically the
      environment's wrench on the tip plus the tool's weight (puma_sim.simulation), the
      load cells' sense: the applied wrench is [-f; -m]. (Until issue 18 the reading was
      taken as the applied wrench itself: pressing down read as pulling up.)

    Both raw readings hold the weight of what the sensor carries (the finger: its sprung
    masses; the wrist: the finger assembly, and a tool on either), in the sense of the
    reading: what the payload exerts on the sensor. ``payload`` (cosmos_control.payload,
    sensor frame; default none) is that weight's model, subtracted at the current
    orientation: not in the paper, the standard static gravity compensation.

    ``update`` chains, per reading:

    1. payload and tare: reading - W(R_sensor) - bias, on the raw reading, W = the payload's
       weight at this sample's orientation (cosmos_control.payload.Payload.weight; skipped
       altogether for an empty payload: then this is reading - bias exactly). The tare
       (``BiasEstimator`` averaging ``tare_samples`` samples of reading - W(R_sensor); it
       starts at construction and again on ``tare()``, the reading passes unchanged until
       the first average is complete) is thus the sensor's own offset, the same at every
       pose when the payload is right;
    2. the sign above (both: minus the reading): the applied wrench in the sensor frame;
    3. ``wrench_to_base``: forces in R0, the moment about the contact point p_contact;
    4. ``LowPassFilter`` (second order, ``cutoff_hz``): F_s;
    5. ``ForceRateEstimator`` (``rate_cutoff_hz``) of the filtered F_s: Fdot_s (N/s, N m/s).
    """

    def __init__(self, source: str, cutoff_hz: float, rate_cutoff_hz: float, dt: float,
                 tare_samples: int, payload: Optional[Payload] = None,
                 gravity=GRAVITY) -> None:
        """
        Build the chain for ``source`` ('finger' or 'wrist'), sampled every ``dt`` s.

        ``cutoff_hz``, ``rate_cutoff_hz``: Hz, below the Nyquist frequency 1 / (2 dt);
        ``tare_samples``: readings averaged for the bias (>= 1); ``payload``: the weight
        model of what the sensor carries, sensor frame (None: none); ``gravity``: (3,)
        m/s^2 in R0.
        """
        if source not in SENSOR_SOURCES:
            raise ValueError(f'source: expected one of {list(SENSOR_SOURCES)}, got {source!r}')
        self.source = source
        self.bias = BiasEstimator(tare_samples)
        self.gravity = np.array(gravity, dtype=float)
        if self.gravity.shape != (3,) or not np.isfinite(self.gravity).all():
            raise ValueError(f'gravity = {gravity!r}: must be 3 finite numbers (m/s^2, R0)')
        self.payload: Optional[Payload] = None
        self.set_payload(payload)
        self.set_filters(cutoff_hz, rate_cutoff_hz, dt)

    def set_payload(self, payload: Optional[Payload]) -> None:
        """
        Compensate ``payload`` (sensor frame) from the next reading on; None: none.

        The bias is kept: it is the sensor's offset when it was taken with the right
        payload. A tare taken without the payload now given holds that payload's weight at
        the tare pose: tare again.
        """
        if payload is not None and not isinstance(payload, Payload):
            raise ValueError(f'payload = {payload!r}: must be a cosmos_control.Payload or None')
        self.payload = None if payload is None or payload.empty else payload

    def set_filters(self, cutoff_hz: float, rate_cutoff_hz: float, dt: float) -> None:
        """Design the low-pass filter and the rate estimator anew (state restarts; bias kept)."""
        self.filter = LowPassFilter(cutoff_hz, dt, size=6)
        self.rate = ForceRateEstimator(rate_cutoff_hz, dt, size=6)

    def tare(self) -> None:
        """Average the next ``tare_samples`` readings as the new bias (unloaded sensor)."""
        self.bias.start()

    def update(self, reading: np.ndarray, R_sensor: np.ndarray, p_sensor: np.ndarray,
               p_contact: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """
        Process one raw reading; return (F_s, Fdot_s), each (6,) [f; m] in R0.

        :param reading: (6,) [f; m], N and N m, in the sensor frame, as the sensor gives it
            (class docstring: the sign of each source).
        :param R_sensor: (3, 3) orientation of the sensor frame in R0 (columns: its axes).
        :param p_sensor: (3,) m, the sensor frame's origin in R0 (the reading's moment point).
        :param p_contact: (3,) m, the contact point in R0 that F_s's moment is taken about.
        :returns: F_s (N, N m), applied to the environment, low-pass filtered, and its rate
            Fdot_s (N/s, N m/s).
        """
        reading = _sample(reading, 6)
        if self.payload is not None:
            reading = reading - self.payload.weight(R_sensor, self.gravity)
        tared = self.bias.update(reading)
        if self.source == 'finger':
            applied = np.concatenate((-tared[:3], _NO_MOMENT))
        else:
            applied = -tared
        F_s = self.filter.update(wrench_to_base(R_sensor, p_sensor, p_contact, applied))
        return F_s, self.rate.update(F_s)
