"""The simulated robot: numeric Pinocchio forward dynamics, independent of the generated C.

A plant is anything with `accel(q, dq, tau) -> ddq` in the controller's coordinates (one angle per
joint, q, dq in R^n). `PinocchioPlant` is the rigid body of (1) from a URDF (`pin.aba`); joints that
Pinocchio models with nq = 2, nv = 1 (URDF `continuous`, revolute-unbounded: (cos theta, sin theta)) are
mapped from the angle theta, and the state is integrated in angles.

`ActuatedPlant` adds what sits between a commanded torque and the rigid body, in this order:
  commanded tau_c (every control sample)
    -> delay of k samples                        (`Actuator`, discrete)
    -> saturation at +-scale * URDF effort       (`Actuator`, on the torque loop's reference)
    -> torque loop: applied tau_a                (continuous state, integrated with q, dq in the RK4)
    -> rigid body: M ddq + C dq + g = tau_a + tau_f(dq) + tau_ext(t, q)
with joint friction tau_f = -(b dq + c tanh(dq / v_s)) and known external disturbances
tau_ext = sum J_frame(q)^T w(t) + joint torques(t) (wrench w in world axes at the frame origin).
"""

from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import Protocol

import numpy as np

from fndgen.errors import FndgenError
from fndgen.codegen.manifest import Manifest


class Plant(Protocol):
    """What the loop and `ActuatedPlant` need of a rigid plant, in the controller's coordinates."""

    n: int
    joint_names: list[str]

    def accel(self, q: np.ndarray, dq: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ of (1) with tau_ext = 0."""

    def frame_id(self, frame: str, where: str = "") -> int:
        """Index of a frame (FndgenError naming `where` if there is none)."""

    def frame_jacobian(self, frame_id: int, q: np.ndarray) -> np.ndarray:
        """6 x n: linear and angular velocity of the frame origin in world axes."""


def rk4(accel, q, dq, tau, h, steps):
    """`steps` RK4 steps of length h of q̈ = accel(q, q̇, τ); tau is a constant vector (zero-order hold)
    or a callable tau(q, dq) evaluated at every RK4 stage (continuous-time control law)."""
    if callable(tau):
        law = tau

        def f(q, dq, _):
            return accel(q, dq, law(q, dq))
    else:
        f = accel
    for _ in range(steps):
        a1 = f(q, dq, tau)
        q2, v2 = q + 0.5 * h * dq, dq + 0.5 * h * a1
        a2 = f(q2, v2, tau)
        q3, v3 = q + 0.5 * h * v2, dq + 0.5 * h * a2
        a3 = f(q3, v3, tau)
        q4, v4 = q + h * v3, dq + h * a3
        a4 = f(q4, v4, tau)
        q = q + h / 6.0 * (dq + 2 * v2 + 2 * v3 + v4)
        dq = dq + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q, dq


def _load_model(urdf, manifest: Manifest):
    import pinocchio as pin

    urdf = Path(urdf)
    if not urdf.is_file():
        raise FndgenError(f"{urdf}: URDF not found")
    try:
        model = pin.buildModelFromUrdf(str(urdf))
    except Exception as e:  # pinocchio raises plain exceptions on bad files
        raise FndgenError(f"{urdf}: cannot load URDF ({str(e).splitlines()[0] if str(e) else type(e).__name__})")
    locked = manifest.locked_joints
    if locked:
        missing = [j for j in locked if not model.existJointName(j)]
        if missing:
            raise FndgenError(f"{urdf}: no joint(s) {', '.join(missing)} to lock (the build locks {', '.join(locked)})")
        q_ref = pin.neutral(model)
        for j, v in locked.items():
            q_ref[model.joints[model.getJointId(j)].idx_q] = v
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], q_ref)
    model.gravity.linear = np.array(manifest.gravity, float)
    names = [model.names[i] for i in range(1, model.njoints)]
    want = [j["name"] for j in manifest.joints]
    shapes = [(model.joints[i].nq, model.joints[i].nv) for i in range(1, model.njoints)]
    odd = [nm for nm, s in zip(names, shapes) if s not in ((1, 1), (2, 1))]
    if names != want or odd:
        raise FndgenError(f"{urdf}: joints {names} do not match the build's {want}" if names != want else
                          f"{urdf}: joints {odd} have more than one degree of freedom (only 1-DOF joints)")
    return model


class PinocchioPlant:
    """Numeric Pinocchio rigid-body dynamics of a URDF in the controller's angle coordinates."""

    def __init__(self, urdf, manifest: Manifest, model=None):
        import pinocchio as pin

        self.pin = pin
        self.urdf = Path(urdf)
        self.model = model if model is not None else _load_model(urdf, manifest)
        self.data = self.model.createData()
        self.n = self.model.nv
        self.joint_names = [self.model.names[i] for i in range(1, self.model.njoints)]
        joints = [self.model.joints[i] for i in range(1, self.model.njoints)]
        self._angle = None
        if self.model.nq != self.model.nv:
            plain = [(j.idx_q, j.idx_v) for j in joints if j.nq == 1]
            circle = [(j.idx_q, j.idx_v) for j in joints if j.nq == 2]
            self._angle = (np.array([a for a, _ in plain], int), np.array([b for _, b in plain], int),
                           np.array([a for a, _ in circle], int), np.array([b for _, b in circle], int))

    def pin_q(self, q):
        """Pinocchio's configuration of the angles q: theta -> (cos theta, sin theta) for nq = 2 joints."""
        if self._angle is None:
            return q
        iq, iv, cq, cv = self._angle
        out = np.empty(self.model.nq)
        out[iq] = q[iv]
        out[cq], out[cq + 1] = np.cos(q[cv]), np.sin(q[cv])
        return out

    def accel(self, q, dq, tau):
        return self.pin.aba(self.model, self.data, self.pin_q(q), dq, tau)

    def rk4(self, q, dq, tau, h, steps):
        """`rk4` on this plant's forward dynamics."""
        return rk4(self.accel, q, dq, tau, h, steps)

    def mass_matrix(self, q):
        M = self.pin.crba(self.model, self.data, self.pin_q(q))
        return np.triu(M) + np.triu(M, 1).T

    def frame_jacobian(self, frame_id: int, q) -> np.ndarray:
        """6 x n Jacobian of the frame origin's velocity (linear; angular) in world axes."""
        return self.pin.computeFrameJacobian(self.model, self.data, self.pin_q(q), frame_id,
                                             self.pin.LOCAL_WORLD_ALIGNED)

    def frame_id(self, frame: str, where: str = "") -> int:
        if not self.model.existFrame(frame):
            raise FndgenError(f"{where + ': ' if where else ''}the plant model has no frame {frame!r}")
        return self.model.getFrameId(frame)

    def body_factors(self, other: "PinocchioPlant") -> np.ndarray:
        """(bodies x 3) ratios mass, |com|, trace(I_com) of this model's bodies to `other`'s."""
        out = []
        for a, b in zip(self.model.inertias[1:], other.model.inertias[1:]):
            out.append([a.mass / b.mass, _ratio(a.lever, b.lever), _ratio(np.trace(a.inertia), np.trace(b.inertia))])
        return np.array(out)


def _ratio(a, b) -> float:
    nb = np.linalg.norm(b)
    return float(np.linalg.norm(a) / nb) if nb > 0 else float("nan")


def model_error_factors(scale: float, seed: int, bodies: int) -> np.ndarray:
    """(bodies x 3) factors of mass, centre of mass and I_com, uniform in [1 - scale, 1 + scale] from
    numpy default_rng(seed): the draw of `perturbed`, also the C loop's model error."""
    return np.random.default_rng(seed).uniform(1.0 - scale, 1.0 + scale, size=(bodies, 3))


def perturbed(plant: PinocchioPlant, scale: float, seed: int, manifest: Manifest) -> PinocchioPlant:
    """A copy of `plant` whose bodies (Pinocchio's, fixed links merged) have mass, centre of mass (the
    vector) and rotational inertia about the centre of mass each scaled by its own factor drawn uniformly
    in [1 - scale, 1 + scale]; a positive factor on I_com keeps it a valid inertia."""
    pin = plant.pin
    model = plant.model.copy()
    factors = model_error_factors(scale, seed, model.njoints - 1)
    for i, (fm, fc, fi) in enumerate(factors, start=1):
        b = model.inertias[i]
        model.inertias[i] = pin.Inertia(b.mass * fm, b.lever * fc, b.inertia * fi)
    out = PinocchioPlant(plant.urdf, manifest, model=model)
    out.factors = factors
    return out


def build(urdf, manifest: Manifest, model_error=None, where: str = "") -> PinocchioPlant:
    """The rigid plant of a scenario: the controller's URDF, or a model-error variant of it."""
    if model_error is not None and model_error.plant_urdf is not None:
        try:
            return PinocchioPlant(model_error.plant_urdf, manifest)
        except FndgenError as e:
            raise FndgenError(f"{where}: model_error.plant_urdf: {e}") from None
    plant = PinocchioPlant(urdf, manifest)
    if model_error is not None and model_error.scale > 0:
        return perturbed(plant, model_error.scale, model_error.seed, manifest)
    return plant


class Actuator:
    """The discrete part of the chain: a delay line of `delay` control samples (filled with the first
    command), then saturation at [lo, hi] (None: none)."""

    def __init__(self, delay: int = 0, lo=None, hi=None):
        self.delay, self.lo, self.hi = delay, lo, hi
        self.line: deque | None = None

    def reference(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The torque loop's reference for this control period, given this sample's command."""
        out = tau_cmd
        if self.delay:
            if self.line is None:
                self.line = deque([tau_cmd] * self.delay)
            self.line.append(tau_cmd)
            out = self.line.popleft()
        if self.lo is not None:
            out = np.clip(out, self.lo, self.hi)
        return out


class ActuatedPlant:
    """Rigid plant + torque loop + friction + known disturbance; state (q, dq, z), z the loop state
    (first order: tau_a; second order: tau_a, dtau_a; none: empty)."""

    def __init__(self, rigid: Plant, loop=None, viscous=None, coulomb=None, velocity_scale: float = 0.01,
                 disturbance=None, where: str = ""):
        self.rigid, self.loop, self.n = rigid, loop, rigid.n
        self.viscous, self.coulomb, self.inv_v_s = viscous, coulomb, 1.0 / velocity_scale
        self.wrenches, self.joint_torques = [], []
        if disturbance is not None:
            for w in disturbance.wrenches:
                self.wrenches.append((rigid.frame_id(w.frame, where), np.concatenate([w.force, w.torque]), w.profile))
            for jt in disturbance.joint_torques:
                if jt.joint not in rigid.joint_names:
                    raise FndgenError(f"{where}: disturbance joint {jt.joint!r} is not a joint of the plant "
                                      f"({', '.join(rigid.joint_names)})")
                self.joint_torques.append((rigid.joint_names.index(jt.joint), jt.torque, jt.profile))
        self.disturbed = bool(self.wrenches or self.joint_torques)
        self.nz = 0 if loop is None else (self.n if loop.kind == "first_order" else 2 * self.n)
        if loop is not None:                     # z' = A z + B r, the loop's state equation
            w, n, eye = loop.omega, self.n, np.eye(self.n)
            if loop.kind == "first_order":
                self.A, self.B = -w * eye, w * eye
            else:
                self.A = np.block([[np.zeros((n, n)), eye], [-w * w * eye, -2.0 * loop.damping * w * eye]])
                self.B = np.vstack([np.zeros((n, n)), w * w * eye])

    def initial_loop_state(self, tau_ref: np.ndarray) -> np.ndarray:
        """The loop at rest at `tau_ref` (applied = reference, zero rate)."""
        return np.concatenate([tau_ref, np.zeros(self.nz - self.n)]) if self.nz else np.zeros(0)

    def applied(self, z, tau_ref) -> np.ndarray:
        return z[:self.n] if self.nz else tau_ref

    def friction(self, dq) -> np.ndarray:
        """τ_f(q̇) = −(b q̇ + c tanh(q̇ / v_s)) of the plant (zero without friction)."""
        return self.with_friction(np.zeros(self.n), dq)

    def with_friction(self, tau, dq) -> np.ndarray:
        """τ + τ_f(q̇): the torque the rigid body gets from the applied τ."""
        if self.viscous is None:
            return tau
        return tau - self.viscous * dq - self.coulomb * np.tanh(dq * self.inv_v_s)

    def external(self, t: float, q) -> np.ndarray:
        """True tau_ext(t, q) of the disturbance."""
        out = np.zeros(self.n)
        for fid, w, prof in self.wrenches:
            s = prof(t)
            if s != 0.0:
                out += self.rigid.frame_jacobian(fid, q).T @ (s * w)
        for j, torque, prof in self.joint_torques:
            out[j] += torque * prof(t)
        return out

    def _f(self, t, y, tau_ref, loop_input=None):
        """d/dt (q, dq, z) at time t; loop_input = B tau_ref (computed once per held reference)."""
        n = self.n
        q, dq, z = y[:n], y[n:2 * n], y[2 * n:]
        if callable(tau_ref):
            tau_ref = tau_ref(q, dq)
        tau = self.with_friction(z[:n] if self.nz else tau_ref, dq)
        if self.disturbed:
            tau = tau + self.external(t, q)
        ddq = self.rigid.accel(q, dq, tau)
        if not self.nz:
            return np.concatenate((dq, ddq))
        return np.concatenate((dq, ddq, self.A @ z + (self.B @ tau_ref if loop_input is None else loop_input)))

    def step(self, t, q, dq, z, tau_ref, h, steps):
        """`steps` RK4 steps of length h of (q, dq, z) from time t with the reference held; tau_ref may be a
        callable tau(q, dq) (continuous-time law; no torque loop)."""
        n, f = self.n, self._f
        u = self.B @ tau_ref if self.nz else None
        y = np.concatenate((q, dq, z))
        for i in range(steps):
            t0 = t + i * h
            k1 = f(t0, y, tau_ref, u)
            k2 = f(t0 + 0.5 * h, y + 0.5 * h * k1, tau_ref, u)
            k3 = f(t0 + 0.5 * h, y + 0.5 * h * k2, tau_ref, u)
            k4 = f(t0 + h, y + h * k3, tau_ref, u)
            y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return y[:n], y[n:2 * n], y[2 * n:]
