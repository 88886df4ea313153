"""Task-space PD+ control [24] — Table I, row 4 (natural inertia kept, no decoupling).

τ = Jᵀ(Ωẍ_d + μ̂ẋ_d − Dẋ̃ − Kx̃) + g, where μ̂ (21) with the natural Ω_d = Ω is μ (17).
Closed loop: Ωẍ̃ + (μ + D)ẋ̃ + Kx̃ = F_ext; external forces need no feedback here.
"""

from __future__ import annotations

import casadi as ca

from fndgen.laws.inputs import LawInputs
from fndgen.laws.task_space import TaskSpaceDynamics


def torque(ts: TaskSpaceDynamics, u: LawInputs) -> ca.SX:
    """With JᵀΩ = MJ⁻¹ and Jᵀμ = (C − MJ⁻¹J̇)J⁻¹:
    τ = g + MJ⁻¹ẍ_d + (C − MJ⁻¹J̇)J⁻¹ẋ_d − Jᵀ(Dẋ̃ + Kx̃)."""
    D = ts.damping(u, lambda s: ts.Omega[s, s])  # damping by ratio: Ω_ii(q)
    x_err, xdot_err = ts.errors(u)
    y = ca.mtimes(ts.Jinv, u.dx_d)
    JT_mu_dx_d = ca.mtimes(ts.C, y) - ca.mtimes(ts.MJinv, ca.mtimes(ts.Jdot, y))
    return (ts.g + ca.mtimes(ts.MJinv, u.ddx_d) + JT_mu_dx_d
            - ca.mtimes(ts.J.T, ca.mtimes(D, xdot_err) + ts.stiffness_force(u, x_err)))


def scaling(ts: TaskSpaceDynamics) -> ca.SX:
    """Jᵀ (Table I)."""
    return ts.J.T
