"""Inverse dynamics #1 and #2 — Table I, rows 2 and 3 (full artificial decoupling, [35, p. 429]).

#1: τ = JᵀΩ(ẍ_d + μ̂ẋ − Dẋ̃ − Kx̃) + g with Ω_d = I in μ̂ (21).
#2: τ = JᵀΩΩ_d⁻¹(Ω_dẍ_d + μ̂ẋ − Dẋ̃ − Kx̃) + g with Ω_d = Ω_d(q_ref) constant (19).
Both with the external-force terms α(JᵀΩΩ_d⁻¹F_ext − τ_ext) of (25); closed loop
Ω_dẍ̃ + Dẋ̃ + Kx̃ = Ω_dΩ⁻¹F_ext (α = 0) or F_ext (α = 1), with constant Ω_d.
"""

from __future__ import annotations

import casadi as ca

from fndgen.laws.inputs import LawInputs
from fndgen.laws.task_space import TaskSpaceDynamics, block_diagonal, solve_block_diagonal


def _torque(ts: TaskSpaceDynamics, u: LawInputs, Omega_d_inv, inertia) -> ca.SX:
    """τ = g + Cq̇ − ατ_ext + MJ⁻¹(ẍ_d − J̇q̇ + Ω_d⁻¹(αF_ext − Dẋ̃ − Kx̃)); `inertia`: the blocks of the
    constant Ω_d, for damping by ratio."""
    feedback, _ = ts.pd_feedback(u, inertia)
    return ts.decoupled_torque(u, Omega_d_inv, feedback)


def torque_id1(ts: TaskSpaceDynamics, u: LawInputs) -> ca.SX:
    """Inverse dynamics #1, Ω_d = I."""
    return _torque(ts, u, lambda v: v, lambda s: None)


def torque_id2(ts: TaskSpaceDynamics, u: LawInputs, Omega_d_ref: ca.SX) -> ca.SX:
    """Inverse dynamics #2, Ω_d = Ω_d(q_ref) given as the runtime input `Omega_d_ref`."""
    return _torque(ts, u, lambda v: solve_block_diagonal(Omega_d_ref, ts.slices, v), lambda s: Omega_d_ref[s, s])


def scaling_id1(ts: TaskSpaceDynamics) -> ca.SX:
    """JᵀΩ = MJ⁻¹ (Table I)."""
    return ts.MJinv


def scaling_id2(ts: TaskSpaceDynamics, Omega_d_ref: ca.SX) -> ca.SX:
    """JᵀΩΩ_d(q_ref)⁻¹ = MJ⁻¹Ω_d(q_ref)⁻¹ (Table I)."""
    return solve_block_diagonal(block_diagonal(Omega_d_ref, ts.slices), ts.slices, ts.MJinv.T).T
