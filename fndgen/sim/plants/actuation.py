"""What sits between a commanded torque and the rigid body (`ActuationChain`, built from a scenario's
sections by `actuation_chain`), in this order:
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

import numpy as np

from fndgen.errors import FndgenError
from fndgen.sim.plants.base import Plant, rk4
from fndgen.sim.scenario import Scenario, Setup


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


class ActuationChain:
    """A scenario's plant as the loop drives it, one control period at a time: the command through the
    `Actuator` (or none) into the `ActuatedPlant` (or the ideal rigid plant, integrated by `rk4`)."""

    def __init__(self, rigid: Plant, body: ActuatedPlant | None = None, actuator: Actuator | None = None):
        self.rigid, self.body, self.actuator = rigid, body, actuator
        self.z = None            # the torque loop's state, at rest at the first reference
        self.tau_ref = None      # the reference held over the current control period

    def external(self, t: float, q) -> np.ndarray:
        """True tau_ext(t, q) of the disturbance (zero without one)."""
        body = self.body
        return body.external(t, q) if body is not None and body.disturbed else np.zeros(len(q))

    def command(self, tau: np.ndarray) -> np.ndarray:
        """Take this sample's commanded torque; the torque applied at this sample."""
        body = self.body
        tau_ref = tau if self.actuator is None else self.actuator.reference(tau)
        if body is not None and body.nz and self.z is None:
            self.z = body.initial_loop_state(tau_ref)
        self.tau_ref = tau_ref
        return body.applied(self.z, tau_ref) if body is not None else tau_ref

    def advance(self, t: float, q, dq, h: float, steps: int, law=None):
        """(q, dq) after `steps` RK4 steps of length h from time t with the reference held, or with the
        continuous-time law(q, dq) evaluated at every stage."""
        tau = self.tau_ref if law is None else law
        if self.body is None:
            return rk4(self.rigid.accel, q, dq, tau, h, steps)
        q, dq, self.z = self.body.step(t, q, dq, self.z if self.z is not None else np.zeros(0), tau, h, steps)
        return q, dq


def actuation_chain(rigid: Plant, sc: Scenario, st: Setup) -> ActuationChain:
    """The chain of the scenario's actuation, friction and disturbance sections around `rigid`: no
    `ActuatedPlant` for the ideal rigid plant, no `Actuator` without delay and saturation."""
    act, fric = sc.actuation, sc.friction
    body = None
    if act is not None or fric is not None or sc.disturbance is not None:
        body = ActuatedPlant(rigid, act.torque_loop if act else None, st.friction_viscous, st.friction_coulomb,
                             fric.velocity_scale if fric else 0.01, sc.disturbance, sc.where)
    actuator = None
    if act is not None and (act.delay or act.saturation is not None):
        lim = None if act.saturation is None else act.saturation * st.effort
        actuator = Actuator(act.delay, None if lim is None else -lim, lim)
    return ActuationChain(rigid, body, actuator)
