"""
The force sensor processor (section 5) at the robot's configuration, without ROS.

``ForceSensorProcessor`` is what the force_sensor node runs per reading: the checks of a
raw reading against the sensor (finite, within its range), and the chain
(sensing.SensingChain: payload and tare, the sensor's sign, the frame change to R0 with
the moment about the contact point, low-pass filter, force rate) with the sensor's pose
from the configuration q. ``configure`` takes the node's parameters and says which change
restarts what: a new source or tare size takes the bias afresh, new cut-offs redesign the
filters (bias kept), the payload's parameters change only the compensation (filters and
bias kept).

Payload compensation (not in the paper; cosmos_control.payload): with a tool (tool_mass_kg
> 0 at tool_cog_m, given in the contact frame) and/or compensate_finger_weight (what the
selected sensor carries of the robot itself, from the URDF's inertials), the chain
subtracts that weight at the current pose before the tare. The tool is one object whatever
sensor is selected: it is moved into the selected sensor's frame with the model's fixed
sensor-to-contact transform (``sensor_geometry``).

Frames: R0 (base_link); sensor frames as the robot description names them. Units: N, N m,
m, s, Hz.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from .operational_space import OperationalSpaceModel
from .payload import carried_payload, Payload
from .sensing import SensingChain

#: The parameters of the payload compensation: changing them keeps the filters' state and
#: the bias.
PAYLOAD_PARAMS = frozenset(('tool_mass_kg', 'tool_cog_m', 'compensate_finger_weight'))


@dataclass(frozen=True)
class SensorGeometry:
    """
    One sensor's facts: its frame, its range, what it carries, the contact frame in it.

    ``force_range`` N and ``moment_range`` N m: the largest reading per component (the
    robot description's sensor_range); ``carried``: the weight model of what the sensor
    carries of the robot itself (sensor frame); ``R_sc``, ``p_sc`` (m): the contact frame's
    orientation and origin in the sensor frame (rigid beyond link6: the load cells locked).
    """

    frame: str
    force_range: float
    moment_range: float
    carried: Payload
    R_sc: np.ndarray
    p_sc: np.ndarray


def sensor_geometry(kinematics: OperationalSpaceModel, urdf_path: str,
                    sensor_frames: Mapping[str, str],
                    sensor_range: Mapping[str, Tuple[float, float]],
                    load_cell_joints: Optional[Sequence[str]]) -> Dict[str, SensorGeometry]:
    """
    Return each source's SensorGeometry (source -> frame: the robot description's).

    The carried part comes from the URDF's inertials (the finger: per load cell,
    ``load_cell_joints``; the wrist: the rigid body beyond it); the contact frame's pose
    in each sensor frame from the model at q = 0. Every sensor frame must be in the model
    (ValueError from frame_poses names the one that is not).
    """
    q0 = np.zeros(kinematics.model.nq)
    kinematics.frame_poses(q0, sensor_frames.values())
    out = {}
    for source, frame in sensor_frames.items():
        cells = load_cell_joints if source == 'finger' else None
        own = carried_payload(urdf_path, frame, cells)
        (p_s, R_s), (p_c, R_c) = kinematics.frame_poses(q0, (frame, kinematics.frame))
        force_range, moment_range = sensor_range[source]
        out[source] = SensorGeometry(frame, force_range, moment_range, own, R_s.T @ R_c,
                                     R_s.T @ (np.asarray(p_c) - p_s))
    return out


class ForceSensorProcessor:
    """
    Raw readings of the selected sensor and the configuration -> F_s, Fdot_s in R0.

    ``settings``: the force_sensor node's parameters by name: 'source' ('finger' or
    'wrist'), 'cutoff_hz', 'rate_cutoff_hz' (Hz, below 1 / (2 dt)), 'tare_samples',
    'tool_mass_kg' (kg), 'tool_cog_m' (m, contact frame), 'compensate_finger_weight'.
    ``dt``: the sample period, s.
    """

    def __init__(self, kinematics: OperationalSpaceModel, sensors: Mapping[str, SensorGeometry],
                 settings: Mapping[str, Any], dt: float) -> None:
        """Build the chain of the selected source (``configure`` with every setting new)."""
        self.kinematics = kinematics
        self.sensors = dict(sensors)
        self.chain: Optional[SensingChain] = None
        self.configure(settings, dt, {})

    def configure(self, settings: Mapping[str, Any], dt: float, changed: Mapping[str, Any]
                  ) -> None:
        """
        Take the settings after the parameters in ``changed`` changed (empty: all new).

        A new source or tare_samples: a new chain (the bias taken afresh); another change
        beyond the payload's (PAYLOAD_PARAMS): the filters redesigned, the bias kept; the
        payload is set anew every time.
        """
        s = settings
        if self.chain is None or 'source' in changed or 'tare_samples' in changed:
            # a new sensor, or a new tare: the bias is taken afresh
            self.chain = SensingChain(s['source'], s['cutoff_hz'], s['rate_cutoff_hz'], dt,
                                      s['tare_samples'])
        elif set(changed) - PAYLOAD_PARAMS:
            self.chain.set_filters(s['cutoff_hz'], s['rate_cutoff_hz'], dt)
        self.chain.set_payload(self.payload_of(s))

    def payload_of(self, settings: Mapping[str, Any]) -> Payload:
        """Return the payload to compensate for the selected sensor (its frame)."""
        sensor = self.sensors[settings['source']]
        payload = sensor.carried if settings['compensate_finger_weight'] else Payload.none()
        if settings['tool_mass_kg'] > 0.0:
            tool = Payload.rigid(settings['tool_mass_kg'],
                                 [float(c) for c in settings['tool_cog_m']])
            payload = payload + tool.moved(sensor.R_sc, sensor.p_sc)
        return payload

    @property
    def payload(self) -> Optional[Payload]:
        """Return the payload compensated (None: none)."""
        return self.chain.payload

    def reading_problem(self, source: str, reading: np.ndarray, field: str) -> Optional[str]:
        """
        Return why a raw reading of ``source`` is bad, naming ``field``; None: it is good.

        Bad: a value not finite, or a component beyond the sensor's range (force_range N,
        moment_range N m).
        """
        reading = np.asarray(reading, dtype=float)
        if not np.isfinite(reading).all():
            return f'{field} = {reading.tolist()}: not finite'
        sensor = self.sensors[source]
        peak_force, peak_moment = np.abs(reading[:3]).max(), np.abs(reading[3:]).max()
        if peak_force > sensor.force_range or peak_moment > sensor.moment_range:
            return (f'{field} = {reading.round(3).tolist()}: beyond the sensor range '
                    f'{sensor.force_range} N / {sensor.moment_range} N m (robot description, '
                    'sensor_range)')
        return None

    def tare(self) -> None:
        """Average the next tare_samples readings as the new bias (unloaded sensor)."""
        self.chain.tare()

    def update(self, reading: np.ndarray, q: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """
        Process one raw reading of the selected sensor at the configuration q (rad).

        Returns (F_s, Fdot_s), each (6,) [f; m] in R0: the wrench the tip applies to the
        environment (N, N m; the moment about the contact point), low-pass filtered, and
        its rate (N/s, N m/s). sensing.SensingChain.update has the steps.
        """
        (p_sensor, R_sensor), (p_contact, _) = self.kinematics.frame_poses(
            q, (self.sensors[self.chain.source].frame, self.kinematics.frame))
        return self.chain.update(reading, R_sensor, p_sensor, p_contact)


__all__ = ['ForceSensorProcessor', 'PAYLOAD_PARAMS', 'sensor_geometry', 'SensorGeometry']
