"""Linear algebra on SX shared by the task-space quantities: J⁻¹ of a square task Jacobian by block substitution
on its block-triangular form (joint tasks and kinematic branches make J structurally sparse, and the inverse keeps
those structural zeros), and solves with symmetric positive definite matrices by Cholesky."""

from __future__ import annotations

import casadi as ca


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


def spd_solve(A: ca.SX, b: ca.SX) -> ca.SX:
    """A⁻¹b for a symmetric positive definite A: A = RᵀR (Cholesky, lower triangle read), then two triangular
    substitutions; a 1 x 1 A divides."""
    if A.size1() == 1:
        return b / A
    R = ca.chol(ca.tril(A) + ca.tril(A, False).T)
    return ca.solve(R, ca.solve(R.T, b))
