"""
Library benchmarks: what one configuration's coefficients and one servo tick cost.

Each library call is timed next to a straightforward reference computed in the same run:

- coefficients (J0, Lambda0, B_tilde, C_tilde, g at one q): the library's
  ``OperationalSpaceModel.compute`` against the textbook way: CRBA, M^-1 and
  Lambda0 = (J0 M^-1 J0^T)^-1 by explicit inversion, g by RNEA at rest, and B_tilde, C_tilde
  by polarisation with n(n+1)/2 RNEA and second-order kinematics calls.
- one servo evaluation (what a servo computes per tick from q, qd, the sensed wrench and the
  latest coefficients): contact pose, twist J0 qd, ``servo_contribution``, b_tilde from
  B_tilde, C_tilde (eq. 11) and g; against a one-level servo that needs no high-level
  processor: every tick CRBA, explicit inverses for Lambda0, b by a full RNEA and Jdot0 qd
  for b_tilde (eq. 10), g by RNEA, then the same ``servo_contribution``.

Arms: the PUMA 560 of this project (6 joints) and, for the growth with the chain length, the
Franka Emika Panda (7 joints) as the example-robot-data package ships it (Apache-2.0; the
package is BSD). Times are medians of several batches, in microseconds, single-threaded.
"""

from __future__ import annotations

import os
import sysconfig
import time
from types import SimpleNamespace
from typing import Callable, Dict, Optional, Tuple

from cosmos_control import control_laws as laws
from cosmos_control import load_model, OperationalSpaceModel
from cosmos_control.operational_space import b_tilde_from_coefficients
import numpy as np
import pinocchio as pin

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
PANDA_Q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def panda_urdf() -> Optional[str]:
    """Return the Panda URDF of example-robot-data, or None when it is not installed."""
    path = os.path.join(sysconfig.get_paths()['purelib'], 'cmeel.prefix', 'share',
                        'example-robot-data', 'robots', 'panda_description', 'urdf',
                        'panda.urdf')
    return path if os.path.isfile(path) else None


def time_call(fn: Callable[[], object], batch_s: float = 0.05, batches: int = 7) -> float:
    """Return the median over batches of the time per call, us."""
    fn()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.01:      # calibrate the batch size
        fn()
        n += 1
    per_batch = max(1, int(n * batch_s / 0.01))
    results = []
    for _ in range(batches):
        t0 = time.perf_counter()
        for _ in range(per_batch):
            fn()
        results.append((time.perf_counter() - t0) / per_batch)
    return float(np.median(results)) * 1e6


class ReferenceDynamics:
    """The straightforward computations the library is compared with (module docstring)."""

    def __init__(self, model: pin.Model, frame: str) -> None:
        self.model = model
        self.data = model.createData()
        self.fid = model.getFrameId(frame)
        self.n = model.nv
        self.zero = np.zeros(self.n)
        self.m0 = model.copy()
        self.m0.gravity = pin.Motion.Zero()
        self.d0 = self.m0.createData()
        i, j = np.triu_indices(self.n, 1)
        self.pairs = list(zip(i.tolist(), j.tolist()))

    def mass_jacobian(self, q: np.ndarray):
        """Return M (symmetric), its explicit inverse, J0 and Lambda0 = (J0 M^-1 J0^T)^-1."""
        model, data = self.model, self.data
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        M_inv = np.linalg.inv(M)
        J0 = pin.computeFrameJacobian(model, data, q, self.fid, _LWA)
        Lambda0 = np.linalg.inv(J0 @ M_inv @ J0.T)
        return M, M_inv, J0, Lambda0

    def b_tilde(self, q: np.ndarray, qd: np.ndarray, J0: np.ndarray,
                Lambda0: np.ndarray) -> np.ndarray:
        """Return b - J0^T Lambda0 Jdot0 qd: b by a full RNEA, Jdot0 qd by kinematics."""
        b = pin.rnea(self.m0, self.d0, q, qd, self.zero)
        pin.forwardKinematics(self.m0, self.d0, q, qd, self.zero)
        jdot_qd = pin.getFrameClassicalAcceleration(self.m0, self.d0, self.fid, _LWA).vector
        return b - J0.T @ (Lambda0 @ jdot_qd)

    def coefficients(self, q: np.ndarray) -> dict:
        """Return J0, Lambda0, B_tilde, C_tilde, g the textbook way."""
        _, _, J0, Lambda0 = self.mass_jacobian(q)
        g = pin.computeGeneralizedGravity(self.model, self.data, q).copy()
        n = self.n
        eye = np.eye(n)
        squares = [self.b_tilde(q, eye[k], J0, Lambda0) for k in range(n)]
        C_tilde = np.array(squares).T
        B_tilde = np.array([self.b_tilde(q, eye[i] + eye[j], J0, Lambda0) - squares[i]
                            - squares[j] for i, j in self.pairs]).T
        return {'J0': J0, 'Lambda0': Lambda0, 'B_tilde': B_tilde, 'C_tilde': C_tilde, 'g': g}


def servo_inputs(osm: OperationalSpaceModel, q: np.ndarray
                 ) -> Tuple[laws.TaskReference, laws.BlockGains]:
    """
    Return a contact-mode task near the current pose (every term of eq. 17 active), gains.

    The force gains are 3 x 3 matrices in R0, as the dynamics node sends them (designed
    along z_f: cosmos_control.resolve_gains).
    """
    position, rotation = osm.contact_pose(q)
    Omega_tilde = np.diag([0.0, 0.0, 1.0, 0.0, 0.0, 1.0])
    reference = laws.TaskReference(laws.Mode.CONTACT, np.eye(6) - Omega_tilde, Omega_tilde,
                                   position + 0.01, rotation, np.zeros(6), np.zeros(6),
                                   np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.1]))
    gains = laws.BlockGains(400.0, 40.0, np.diag([0.0, 0.0, 3.0]), np.diag([0.0, 0.0, 200.0]),
                            0.0)
    return reference, gains


#: The sensed wrench of the benchmark's servo tick (N, N m, R0).
F_S = np.array([0.1, 0.2, -9.0, 0.0, 0.0, 0.05])


def bench_arm(name: str, model: pin.Model, frame: str, q: np.ndarray) -> Dict[str, object]:
    """Time the library and the reference on one arm; check that they agree."""
    rng = np.random.default_rng(0)
    qd = rng.uniform(-0.5, 0.5, model.nv)
    osm = OperationalSpaceModel(model, frame=frame)
    ref = ReferenceDynamics(model, frame)
    lib = osm.compute(q)
    expected = ref.coefficients(q)
    for key in ('J0', 'Lambda0', 'B_tilde', 'C_tilde', 'g'):
        value = getattr(lib, key)
        scale = max(1.0, float(np.abs(expected[key]).max()))
        if not np.allclose(value, expected[key], atol=1e-8 * scale, rtol=1e-7):
            raise AssertionError(f'{name}: library {key} differs from the reference')
    reference, gains = servo_inputs(osm, q)

    def servo_library():
        # what the servo node does per tick, its grouped arguments built each time
        position, rotation = osm.contact_pose(q)
        state = laws.EndEffectorState(position, rotation, lib.J0 @ qd, F_S, np.zeros(6))
        tau = laws.servo_contribution('translation', lib, reference, state, gains)
        return tau + b_tilde_from_coefficients(lib.B_tilde, lib.C_tilde, qd) + lib.g

    def servo_reference():
        _, _, J0, Lambda0 = ref.mass_jacobian(q)
        placement = ref.data.oMf[ref.fid]
        state = laws.EndEffectorState(placement.translation, placement.rotation, J0 @ qd, F_S,
                                      np.zeros(6))
        tau = laws.servo_contribution('translation', SimpleNamespace(J0=J0, Lambda0=Lambda0),
                                      reference, state, gains)
        g = pin.computeGeneralizedGravity(ref.model, ref.data, q)
        return tau + ref.b_tilde(q, qd, J0, Lambda0) + g

    pin.updateFramePlacements(ref.model, ref.data)
    if not np.allclose(servo_library(), servo_reference(), atol=1e-7):
        raise AssertionError(f'{name}: library servo torque differs from the reference')
    rows = {}
    for item, fn_lib, fn_ref in (
            ('coefficients', lambda: osm.compute(q), lambda: ref.coefficients(q)),
            ('servo tick', servo_library, servo_reference)):
        t_lib, t_ref = time_call(fn_lib), time_call(fn_ref)
        rows[item] = {'library_us': round(t_lib, 1), 'reference_us': round(t_ref, 1),
                      'speedup': round(t_ref / t_lib, 2)}
    return {'arm': name, 'dof': int(model.nv), 'frame': frame, **rows}


def run(puma) -> dict:
    """Benchmark the PUMA (a cosmos_description Robot) and, if installed, the Panda."""
    arms = [bench_arm('PUMA 560', load_model(puma.urdf_path, puma.load_cell_joints),
                      puma.contact_frame, puma.home_q)]
    note = None
    panda = panda_urdf()
    if panda is None:
        note = 'example-robot-data not installed: no 7-dof arm (pip install -r ' \
               'scripts/requirements.txt)'
    else:
        model = load_model(panda, ('panda_finger_joint1', 'panda_finger_joint2'))
        arms.append(bench_arm('Franka Panda', model, 'panda_hand_tcp', PANDA_Q))
    growth = {}
    if len(arms) == 2:
        for item in ('coefficients', 'servo tick'):
            growth[item] = round(arms[1][item]['library_us'] / arms[0][item]['library_us'], 2)
    return {'arms': arms, 'growth_7_over_6': growth, 'note': note}
