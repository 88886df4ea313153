"""Task-space dynamics (14)-(24): Ω, μ, Ω_d, μ_d, μ̂ from M, C and J.

J is square (Section II-B), so Ω = (J M⁻¹ Jᵀ)⁻¹ = J⁻ᵀ M J⁻¹ and Jᵀ Ω = M J⁻¹: no M⁻¹ is formed.
J⁻¹ is formed once, shared by every quantity and law below, by block substitution on the
block-triangular form of J (joint tasks and kinematic branches make J structurally sparse).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca

from fndgen.model.dynamics import SymbolicDynamics
from fndgen.laws import damping
from fndgen.model.spec import RobotSpec
from fndgen.model.tasks import SymbolicTasks


def block_diagonal(A: ca.SX, slices: list[slice]) -> ca.SX:
    """diag(A_11, ..., A_rr) as in (19), (23), (26), (27)."""
    return ca.diagcat(*[A[s, s] for s in slices])


def block_triangular_inverse(J: ca.SX) -> ca.SX:
    """J⁻¹ from the Dulmage-Mendelsohn block-triangular form P_r J P_c = A (lower block triangular):
    A⁻¹_kk = solve(A_kk, I), A⁻¹_kl = −A⁻¹_kk Σ_{l≤m<k} A_km A⁻¹_ml. Its diagonal blocks are diagonal
    blocks of A⁻¹, so none is worse conditioned than J; structural zeros of J⁻¹ stay zero."""
    n = J.size1()
    nb, rp, cp, rb, cb, _, _ = J.sparsity().btf()
    if list(rb) != list(cb):  # structurally singular: no square blocks; the q0 check reports the tasks
        return ca.solve(J, ca.SX.eye(n))
    A = J[rp, cp]
    blocks = [slice(rb[k], rb[k + 1]) for k in range(nb)]
    size = [b.stop - b.start for b in blocks]
    X = [[ca.SX(size[k], size[l]) for l in range(nb)] for k in range(nb)]
    for k, s in enumerate(blocks):
        X[k][k] = ca.solve(A[s, s], ca.SX.eye(size[k]))
        for l in range(k):
            coupling = sum((ca.mtimes(A[s, blocks[m]], X[m][l]) for m in range(l, k)), ca.SX(size[k], size[l]))
            X[k][l] = -ca.mtimes(X[k][k], coupling)
    Jinv = ca.SX(n, n)
    Jinv[cp, rp] = ca.blockcat(X)
    return Jinv


def solve_block_diagonal(A: ca.SX, slices: list[slice], b: ca.SX) -> ca.SX:
    """A_d⁻¹ b for A_d = diag(A_11, ..., A_rr), one small solve per block."""
    return ca.vertcat(*[ca.solve(A[s, s], b[s, :]) for s in slices])


def solve_spd_block_diagonal(A: ca.SX, slices: list[slice], b: ca.SX) -> ca.SX:
    """A_d⁻¹ b for a symmetric positive definite A_d = diag(A_11, ..., A_rr): per block A_ii = RᵀR
    (Cholesky, lower triangle read), then two triangular substitutions; a 1 x 1 block divides."""
    out = []
    for s in slices:
        if s.stop - s.start == 1:
            out.append(b[s, :] / A[s, s])
            continue
        R = ca.chol(ca.tril(A[s, s]) + ca.tril(A[s, s], False).T)
        out.append(ca.solve(R, ca.solve(R.T, b[s, :])))
    return ca.vertcat(*out)


@dataclass
class TaskSpaceDynamics:
    spec: RobotSpec
    dyn: SymbolicDynamics
    tasks: SymbolicTasks
    slices: list[slice] = field(init=False)

    def __post_init__(self):
        d, t = self.dyn, self.tasks
        self.slices = self.spec.task_slices()
        self.q, self.dq, self.M, self.C, self.g = d.q, d.dq, d.M, d.C, d.g
        self.x, self.J, self.Jdot, self.Jdot_dq = t.x, t.J, t.Jdot, t.Jdot_dq
        self.xdot = ca.mtimes(self.J, self.dq)                             # (3)
        self.Jinv = block_triangular_inverse(self.J)                       # one J⁻¹, shared
        self.MJinv = ca.mtimes(self.M, self.Jinv)                          # = Jᵀ Ω
        self.Omega = ca.mtimes(self.Jinv.T, self.MJinv)                    # (15)
        self.Omega_d = block_diagonal(self.Omega, self.slices)             # (19)
        self.mu = ca.mtimes(self.Jinv.T,                                   # (17)
                            ca.mtimes(self.C - ca.mtimes(self.MJinv, self.Jdot), self.Jinv))
        self.mu_d = block_diagonal(self.mu, self.slices)                   # (23)

    def mu_d_times(self, v: ca.SX) -> ca.SX:
        """μ_d v, block by block: μ_ii v_i = (J⁻ᵀ)_i (C y_i − M J⁻¹ J̇ y_i), y_i = (J⁻¹)_{:,i} v_i (17), (23)."""
        out = []
        for s in self.slices:
            y = ca.mtimes(self.Jinv[:, s], v[s])
            w = ca.mtimes(self.C, y) - ca.mtimes(self.MJinv, ca.mtimes(self.Jdot, y))
            out.append(ca.mtimes(self.Jinv[:, s].T, w))
        return ca.vertcat(*out)

    def errors(self, u) -> tuple[ca.SX, ca.SX]:
        """x̃ = x − x_d and its rate (5); angle-valued coordinates (orientation tasks, continuous joints)
        are compared on the circle, x̃ ∈ [−π, π), so a reference across ±π does not jump by 2π."""
        x_err = self.x - u.x_d
        angles = self.spec.angular_coordinates()
        if angles:
            wrapped = [x_err[i] - 2 * ca.pi * ca.floor((x_err[i] + ca.pi) / (2 * ca.pi)) if i in angles else x_err[i]
                       for i in range(x_err.numel())]
            x_err = ca.vertcat(*wrapped)
        return x_err, self.xdot - u.dx_d

    def damping(self, u, inertia) -> ca.SX:
        """Block-diagonal D of (27): the D input's blocks, and for a task with a damping ratio ζ
        D_ii = ζ(Λ_i^{1/2}K_ii^{1/2} + K_ii^{1/2}Λ_i^{1/2}) (damping.py) with the desired inertia
        Λ_i = inertia(slice) of the law's closed loop (None: Λ_i = I); that task's D input block is not read."""
        return ca.diagcat(*[u.D[s, s] if t.damping_ratio is None
                            else damping.damping_block(t.damping_ratio, inertia(s), u.K[s, s])
                            for t, s in zip(self.spec.tasks, self.slices)])

    def pd_feedback(self, u, inertia) -> tuple[ca.SX, ca.SX]:
        """(αF_ext − Dẋ̃ − Kx̃, ẋ̃) with the block-diagonal gains (26), (27) and the errors (5);
        `inertia` as in `damping`."""
        K, D = self.block(u.K), self.damping(u, inertia)
        x_err, xdot_err = self.errors(u)
        return u.alpha * u.F_ext - ca.mtimes(D, xdot_err) - ca.mtimes(K, x_err), xdot_err

    def decoupled_torque(self, u, Omega_d_inv, feedback: ca.SX) -> ca.SX:
        """τ = g + Cq̇ − ατ_ext + MJ⁻¹(ẍ_d − J̇q̇ + Ω_d⁻¹ feedback), the form shared by (25) and inverse
        dynamics: JᵀΩΩ_d⁻¹ = MJ⁻¹Ω_d⁻¹, JᵀΩΩ_d⁻¹Ω_dẍ_d = MJ⁻¹ẍ_d, JᵀΩΩ_d⁻¹μ̂ẋ = Cq̇ − MJ⁻¹J̇q̇ (no M⁻¹)."""
        task_acceleration = u.ddx_d - self.Jdot_dq + Omega_d_inv(feedback)  # ẍ of (28)/(29) minus J̇q̇
        return self.g + ca.mtimes(self.C, self.dq) - u.alpha * u.tau_ext + ca.mtimes(self.MJinv, task_acceleration)

    def Omega_d_solve(self, b: ca.SX) -> ca.SX:
        """Ω_d⁻¹ b (Ω_ii = (J⁻¹)_iᵀ M (J⁻¹)_i is positive definite)."""
        return solve_spd_block_diagonal(self.Omega, self.slices, b)

    def JT_Omega(self, v: ca.SX) -> ca.SX:
        """Jᵀ Ω v = M J⁻¹ v."""
        return ca.mtimes(self.MJinv, v)

    def JT_Omega_mu_hat_xdot(self) -> ca.SX:
        """Jᵀ Ω Ω_d⁻¹ μ̂ ẋ with μ̂ of (21): = Jᵀ Ω (J M⁻¹ C − J̇) q̇ = C q̇ − M J⁻¹ J̇ q̇."""
        return ca.mtimes(self.C, self.dq) - ca.mtimes(self.MJinv, self.Jdot_dq)

    def mu_hat(self) -> ca.SX:
        """μ̂ = Ω_d (J M⁻¹ C − J̇) J⁻¹ (21), with M⁻¹ C J⁻¹ as a linear solve (diagnostics only)."""
        inner = ca.mtimes(self.J, ca.solve(self.M, ca.mtimes(self.C, self.Jinv))) - ca.mtimes(self.Jdot, self.Jinv)
        return ca.mtimes(self.Omega_d, inner)

    def block(self, A: ca.SX) -> ca.SX:
        return block_diagonal(A, self.slices)
