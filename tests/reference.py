"""Independent numeric reference written from the paper's formulas with numeric Pinocchio + numpy.

Nothing here uses casadi or fndgen's symbolic path: frame Jacobians come from Pinocchio with the
Euler-rate mapping, Ω from (15) with numpy inverses, the laws term by term.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import yaml

AXES = "xyz"
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Reference:
    def __init__(self, urdf, tasks_yaml):
        doc = yaml.safe_load(open(tasks_yaml))
        full = pin.buildModelFromUrdf(str(urdf))
        locked = doc.get("locked_joints") or {}
        if locked:
            q_ref = pin.neutral(full)
            for j, v in locked.items():
                q_ref[full.joints[full.getJointId(j)].idx_q] = v
            full = pin.buildReducedModel(full, [full.getJointId(j) for j in locked], q_ref)
        self.model = full
        self.model.gravity.linear = np.array(doc.get("gravity", [0, 0, -9.81]), float)
        self.data = self.model.createData()
        self.n = self.model.nv
        self.tasks = doc["tasks"]
        self.q0 = np.array(doc.get("q0", np.zeros(self.n)), float)
        self.slices, start = [], 0
        for t in self.tasks:
            m = self._dim(t)
            self.slices.append(slice(start, start + m))
            start += m
        self.K, self.D = np.zeros((self.n, self.n)), np.zeros((self.n, self.n))
        self.damping_ratios = [t.get("damping_ratio") for t in self.tasks]   # None: D given
        for t, s in zip(self.tasks, self.slices):
            m = s.stop - s.start
            for G, key in ((self.K, "K"), (self.D, "D")):
                if key in t:
                    a = np.asarray(t[key], float)
                    G[s, s] = a * np.eye(m) if a.ndim == 0 else (np.diag(a) if a.ndim == 1 else a)

    @staticmethod
    def _dim(t):
        if t["type"] == "position":
            return len(t.get("axes", AXES))
        if t["type"] == "orientation":
            return 3 if t.get("coordinates", "euler_xyz") == "euler_xyz" else 1
        return len(t["joints"])

    # --------------------------------------------------------------------- joint space (1)
    def dynamics(self, q, dq):
        m, d = self.model, self.data
        M = pin.crba(m, d, q).copy()
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(m, d, q, dq).copy()
        g = pin.computeGeneralizedGravity(m, d, q).copy()
        return M, C, g

    # --------------------------------------------------------------------- tasks (2)-(4)
    def tasks_full(self, q, dq):
        """x, J, J̇ (matrix), J̇q̇ (from the classical frame acceleration)."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, q, dq, np.zeros(self.n))
        pin.updateFramePlacements(m, d)
        pin.computeJointJacobians(m, d, q)
        pin.computeJointJacobiansTimeVariation(m, d, q, dq)
        xs, Js, Jds, adqs = [], [], [], []
        for t in self.tasks:
            if t["type"] == "joint":
                idx = [m.joints[m.getJointId(j)].idx_v for j in t["joints"]]
                Jt = np.zeros((len(idx), self.n))
                Jt[range(len(idx)), idx] = 1.0
                xs.append(q[idx]); Js.append(Jt); Jds.append(np.zeros_like(Jt)); adqs.append(np.zeros(len(idx)))
                continue
            fid = m.getFrameId(t["frame"])
            oMf = d.oMf[fid]
            J6 = pin.getFrameJacobian(m, d, fid, LWA)
            Jd6 = pin.getFrameJacobianTimeVariation(m, d, fid, LWA)
            acc = pin.getFrameClassicalAcceleration(m, d, fid, LWA)
            if t["type"] == "position":
                idx = [AXES.index(a) for a in t.get("axes", AXES)]
                xs.append(oMf.translation[idx]); Js.append(J6[:3][idx]); Jds.append(Jd6[:3][idx])
                adqs.append(acc.linear[idx])
            elif t.get("coordinates", "euler_xyz") == "euler_xyz":
                rpy = pin.rpy.matrixToRpy(oMf.rotation)
                E = pin.rpy.computeRpyJacobian(rpy, pin.ReferenceFrame.WORLD)   # ω = E ṙpy
                Einv = np.linalg.inv(E)
                Jw, Jdw = J6[3:], Jd6[3:]
                rpy_dot = Einv @ (Jw @ dq)
                Ed = pin.rpy.computeRpyJacobianTimeDerivative(rpy, rpy_dot, pin.ReferenceFrame.WORLD)
                xs.append(rpy); Js.append(Einv @ Jw)
                Jds.append(Einv @ (Jdw - Ed @ Einv @ Jw))
                adqs.append(Einv @ (acc.angular - Ed @ rpy_dot))
            else:
                R, a = oMf.rotation, AXES.index(t["coordinates"])
                angle = {0: np.arctan2(R[2, 1], R[1, 1]), 1: np.arctan2(R[0, 2], R[0, 0]),
                         2: np.arctan2(R[1, 0], R[0, 0])}[a]
                xs.append(np.array([angle])); Js.append(J6[3 + a:4 + a]); Jds.append(Jd6[3 + a:4 + a])
                adqs.append(acc.angular[a:a + 1])
        return np.concatenate(xs), np.vstack(Js), np.vstack(Jds), np.concatenate(adqs)

    # --------------------------------------------------------------------- (15)-(23)
    def task_error(self, x, x_d):
        """x − x_d with orientation coordinates compared on the circle, in [−π, π)."""
        e = np.asarray(x, float) - x_d
        for t, s in zip(self.tasks, self.slices):
            if t["type"] == "orientation":
                e[s] = (e[s] + np.pi) % (2 * np.pi) - np.pi
        return e

    def ratio_damping(self, K, inertia, D=None):
        """D with the blocks of ratio-damped tasks replaced by ζ(L^½K^½ + K^½L^½), L = inertia[s, s]
        (None: I), square roots by eigendecomposition."""
        def sqrtm(A):
            w, V = np.linalg.eigh(0.5 * (A + A.T))
            return V @ np.diag(np.sqrt(w)) @ V.T
        D = (self.D if D is None else D).copy()
        for z, s in zip(self.damping_ratios, self.slices):
            if z is not None:
                Kh = sqrtm(K[s, s])
                Lh = np.eye(s.stop - s.start) if inertia is None else sqrtm(inertia[s, s])
                D[s, s] = z * (Lh @ Kh + Kh @ Lh)
        return D

    def blockdiag(self, A):
        out = np.zeros_like(A)
        for s in self.slices:
            out[s, s] = A[s, s]
        return out

    def quantities(self, q, dq):
        M, C, g = self.dynamics(q, dq)
        x, J, Jd, Jd_dq = self.tasks_full(q, dq)
        Minv, Jinv = np.linalg.inv(M), np.linalg.inv(J)
        Omega = np.linalg.inv(J @ Minv @ J.T)                         # (15)
        mu = Omega @ (J @ Minv @ C - Jd) @ Jinv                       # (17)
        Omega_d = self.blockdiag(Omega)                               # (19)
        mu_d = self.blockdiag(mu)                                     # (23)
        mu_hat = Omega_d @ (J @ Minv @ C - Jd) @ Jinv                 # (21)
        return dict(M=M, C=C, g=g, x=x, J=J, Jdot=Jd, Jdot_dq=Jd_dq, Omega=Omega, mu=mu,
                    Omega_d=Omega_d, mu_d=mu_d, mu_hat=mu_hat)

    def fnd(self, q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D):
        """τ of (25), term by term."""
        Q = self.quantities(q, dq)
        J, Om, Omd, mud, muh = Q["J"], Q["Omega"], Q["Omega_d"], Q["mu_d"], Q["mu_hat"]
        S = J.T @ Om @ np.linalg.inv(Omd)
        xdot = J @ dq
        xt, xdt = self.task_error(Q["x"], x_d), xdot - dx_d
        return (alpha * (S @ F_ext - tau_ext) + Q["g"]
                + S @ (muh @ xdot - mud @ xdot)
                + S @ (Omd @ ddx_d + mud @ dx_d - D @ xdt - K @ xt))

    def scaling_fnd(self, q):
        Q = self.quantities(q, np.zeros(self.n))
        return Q["J"].T @ Q["Omega"] @ np.linalg.inv(Q["Omega_d"])

    def storage(self, q, dq, x_d, dx_d, K):
        Q = self.quantities(q, dq)
        xt, xdt = self.task_error(Q["x"], x_d), Q["J"] @ dq - dx_d
        return np.array([0.5 * xdt[s] @ Q["Omega"][s, s] @ xdt[s] + 0.5 * xt[s] @ K[s, s] @ xt[s]
                         for s in self.slices])

    def pitches(self, x):
        """Euler pitch of every euler_xyz task (the Euler-rate map is singular at ±π/2)."""
        return [x[s][1] for t, s in zip(self.tasks, self.slices)
                if t["type"] == "orientation" and t.get("coordinates", "euler_xyz") == "euler_xyz"]

    def random_state(self, rng, sigma_min=0.05, max_pitch=1.25):
        """q uniform within limits with σ_min(J) ≥ sigma_min and Euler pitch within ±max_pitch
        (≥ 0.32 rad from gimbal lock, where the Euler-rate map loses rank), plus random velocities."""
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        while True:
            q = rng.uniform(lo, hi)
            x, J, _, _ = self.tasks_full(q, np.zeros(self.n))
            s = np.linalg.svd(J, compute_uv=False)
            if s[-1] >= sigma_min and all(abs(p) <= max_pitch for p in self.pitches(x)):
                return q, rng.normal(size=self.n)


class Baselines:
    """Table I's other four controllers, written literally with numpy inverses."""

    def __init__(self, ref: Reference):
        self.ref = ref

    def _common(self, q, dq, x_d, dx_d):
        Q = self.ref.quantities(q, dq)
        Q["xdot"] = Q["J"] @ dq
        Q["x_err"], Q["xdot_err"] = self.ref.task_error(Q["x"], x_d), Q["xdot"] - dx_d
        Q["Minv"], Q["Jinv"] = np.linalg.inv(Q["M"]), np.linalg.inv(Q["J"])
        return Q

    def id1(self, q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D):
        """JᵀΩ(ẍ_d + μ̂ẋ − Dẋ̃ − Kx̃) + g with Ω_d = I, plus α(JᵀΩF_ext − τ_ext)."""
        Q = self._common(q, dq, x_d, dx_d)
        J, Om = Q["J"], Q["Omega"]
        mu_hat = (J @ Q["Minv"] @ Q["C"] - Q["Jdot"]) @ Q["Jinv"]
        return (alpha * (J.T @ Om @ F_ext - tau_ext) + Q["g"]
                + J.T @ Om @ (ddx_d + mu_hat @ Q["xdot"] - D @ Q["xdot_err"] - K @ Q["x_err"]))

    def id2(self, q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D, Omega_d_ref):
        """JᵀΩΩ_d⁻¹(Ω_dẍ_d + μ̂ẋ − Dẋ̃ − Kx̃) + g with Ω_d = Ω_d(q_ref), plus α(JᵀΩΩ_d⁻¹F_ext − τ_ext)."""
        Q = self._common(q, dq, x_d, dx_d)
        J, Om, Od = Q["J"], Q["Omega"], Omega_d_ref
        S = J.T @ Om @ np.linalg.inv(Od)
        mu_hat = Od @ (J @ Q["Minv"] @ Q["C"] - Q["Jdot"]) @ Q["Jinv"]
        return (alpha * (S @ F_ext - tau_ext) + Q["g"]
                + S @ (Od @ ddx_d + mu_hat @ Q["xdot"] - D @ Q["xdot_err"] - K @ Q["x_err"]))

    def pdplus(self, q, dq, x_d, dx_d, ddx_d, K, D):
        """Jᵀ(Ωẍ_d + μẋ_d − Dẋ̃ − Kx̃) + g (μ̂ with Ω_d = Ω is μ)."""
        Q = self._common(q, dq, x_d, dx_d)
        return Q["g"] + Q["J"].T @ (Q["Omega"] @ ddx_d + Q["mu"] @ dx_d - D @ Q["xdot_err"] - K @ Q["x_err"])

    # ------------------------------------------------------------------ nullspace, docs/nullspace.md
    def projectors(self, q):
        """N_1 = I, N_i = I − J̄ᵀ(J̄M⁻¹J̄ᵀ)⁻¹J̄M⁻¹ with J̄ = stacked J_1..J_{i−1}."""
        ref = self.ref
        M, _, _ = ref.dynamics(q, np.zeros(ref.n))
        _, J, _, _ = ref.tasks_full(q, np.zeros(ref.n))
        Minv = np.linalg.inv(M)
        Ns = []
        for s in ref.slices:
            if s.start == 0:
                Ns.append(np.eye(ref.n))
                continue
            Jb = J[:s.start]
            Ns.append(np.eye(ref.n) - Jb.T @ np.linalg.inv(Jb @ Minv @ Jb.T) @ Jb @ Minv)
        return Ns, J, M

    def hierarchical_jacobian(self, q):
        Ns, J, _ = self.projectors(q)
        return np.vstack([J[s] @ N.T for s, N in zip(self.ref.slices, Ns)])

    def hierarchical_jacobian_rate(self, q, dq, h=1e-3):
        """d/dt Ĵ along q̇ by Richardson-extrapolated central differences (O(h⁴))."""
        f = self.hierarchical_jacobian
        d = lambda k: (f(q + k * dq) - f(q - k * dq)) / (2 * k)  # noqa: E731
        return (4 * d(h / 2) - d(h)) / 3

    def scaling_nullspace(self, q):
        Ns, J, _ = self.projectors(q)
        return np.hstack([N @ J[s].T for s, N in zip(self.ref.slices, Ns)])

    def hierarchical(self, q, dq, dx_d, ddx_d):
        """Ĵ, dĴ/dt, Λ = (ĴM⁻¹Ĵᵀ)⁻¹, μ̂ = Λ(ĴM⁻¹C − dĴ/dt)Ĵ⁻¹, v = Ĵq̇, v_r = ĴJ⁻¹ẋ_d and v̇_r."""
        Q = self.ref.quantities(q, dq)
        Jh, Jh_dot = self.hierarchical_jacobian(q), self.hierarchical_jacobian_rate(q, dq)
        Minv, Jinv = np.linalg.inv(Q["M"]), np.linalg.inv(Q["J"])
        Lam = np.linalg.inv(Jh @ Minv @ Jh.T)
        return dict(Jh=Jh, Jh_dot=Jh_dot, Lam=Lam, mu_h=Lam @ (Jh @ Minv @ Q["C"] - Jh_dot) @ np.linalg.inv(Jh),
                    v=Jh @ dq, v_r=Jh @ Jinv @ dx_d,
                    vdot_r=Jh @ Jinv @ (ddx_d - Q["Jdot"] @ Jinv @ dx_d) + Jh_dot @ Jinv @ dx_d)

    def nullspace(self, q, dq, x_d, dx_d, ddx_d, K, D, F_ext=None, tau_ext=None, alpha=0):
        """Σ N_iJ_iᵀF_i + τ_μ + g + α(Σ N_iJ_iᵀF_ext,i − τ_ext) of docs/nullspace.md."""
        ref = self.ref
        Q = self._common(q, dq, x_d, dx_d)
        Ns, J, M = self.projectors(q)
        H = self.hierarchical(q, dq, dx_d, ddx_d)
        mu_h_d = ref.blockdiag(H["mu_h"])
        F = H["Lam"] @ H["vdot_r"] + mu_h_d @ H["v_r"] - D @ Q["xdot_err"] - K @ Q["x_err"]
        if alpha:
            F = F + F_ext
        tau_mu = H["Jh"].T @ (H["mu_h"] - mu_h_d) @ H["v"]
        tau = sum(N @ J[s].T @ F[s] for s, N in zip(ref.slices, Ns)) + tau_mu + Q["g"]
        return tau - tau_ext if alpha else tau
