"""Full natural decoupling (FND) control, eq. (25) — Table I, row 1.

τ = α(JᵀΩΩ_d⁻¹F_ext − τ_ext) + g
    + JᵀΩΩ_d⁻¹(μ̂ẋ − μ_dẋ)
    + JᵀΩΩ_d⁻¹(Ω_d ẍ_d + μ_d ẋ_d − D ẋ̃ − K x̃)

Closed loop: (28) for α = 0, (29) for α = 1.
"""

from __future__ import annotations

import casadi as ca

from .inputs import LawInputs
from .task_space import TaskSpaceDynamics


def scaling(ts: TaskSpaceDynamics) -> ca.SX:
    """Feedback scaling matrix JᵀΩΩ_d⁻¹ = M J⁻¹ Ω_d⁻¹ (Table I, third column)."""
    return ts.Omega_d_solve(ts.MJinv.T).T  # Ω_d symmetric: (Ω_d⁻¹ (MJ⁻¹)ᵀ)ᵀ


def torque(ts: TaskSpaceDynamics, u: LawInputs) -> ca.SX:
    """τ of (25)."""
    K, D = ts.block(u.K), ts.block(u.D)
    x_err, xdot_err = ts.x - u.x_d, ts.xdot - u.dx_d                        # (5)
    JT_Omega_Omega_d_inv = lambda v: ts.JT_Omega(ts.Omega_d_solve(v))      # noqa: E731
    external = u.alpha * (JT_Omega_Omega_d_inv(u.F_ext) - u.tau_ext)
    modification = ts.JT_Omega_mu_hat_xdot() - JT_Omega_Omega_d_inv(ca.mtimes(ts.mu_d, ts.xdot))
    pd_plus = JT_Omega_Omega_d_inv(ca.mtimes(ts.Omega_d, u.ddx_d) + ca.mtimes(ts.mu_d, u.dx_d)
                                   - ca.mtimes(D, xdot_err) - ca.mtimes(K, x_err))
    return external + ts.g + modification + pd_plus


def storage(ts: TaskSpaceDynamics, u: LawInputs) -> ca.SX:
    """Per-task summands of V (30): ½ ẋ̃_iᵀ Ω_ii ẋ̃_i + ½ x̃_iᵀ K_ii x̃_i, i = 1..r."""
    x_err, xdot_err = ts.x - u.x_d, ts.xdot - u.dx_d
    return ca.vertcat(*[
        0.5 * ca.bilin(ts.Omega[s, s], xdot_err[s], xdot_err[s]) + 0.5 * ca.bilin(u.K[s, s], x_err[s], x_err[s])
        for s in ts.slices
    ])
