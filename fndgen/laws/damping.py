"""Damping by ratio (remark after (27)): D_ii = ζ(Λ^{1/2}K_ii^{1/2} + K_ii^{1/2}Λ^{1/2}), the
"factorization" design, with Λ the desired inertia of the task's own closed loop.

For K_ii = kI the closed loop Λẍ + Dẋ + kx = 0 has damping ratio ζ in every eigenmode of Λ; for
scalar tasks D = 2ζ√(Λk). Square roots of the SPD blocks (m ≤ 3) are closed-form SX expressions:

- m = 2: √A = (A + sI)/√(tr A + 2s), s = √det A;
- m = 3: with σ_i = √λ_i and the invariants I1 = Σσ_i, I2 = Σσ_iσ_j, I3 = σ1σ2σ3 of √A,
  Cayley–Hamilton for √A (√A³ − I1A + I2√A − I3 = 0 with √A² = A) gives √A = (I1A + I3I)(A + I2I)⁻¹.
  I3 = √det A; I1 and I2 = I1(adj A) are sums of square roots of eigenvalues from the trigonometric
  formula. Where that formula is ill-conditioned (a repeated pair) it moves the pair by ±δ and the
  sum of their roots by O(δ²), the largest λ sits where cos is flat, and a multiple of I (p = 0) is
  caught by a floor on p: no loss of accuracy at repeated eigenvalues (tested).
"""

from __future__ import annotations

import casadi as ca

#: Floor on p of the trigonometric eigenvalue formula: it only turns 0/0 at B = A − qI = 0 into 0
#: (any angle then gives λ = q).
_P_FLOOR = 1e-300


def _sum_sqrt_eigenvalues_3(A: ca.SX) -> ca.SX:
    """Σ √λ_i(A) for a symmetric positive definite 3×3 A (trigonometric eigenvalues)."""
    q = ca.trace(A) / 3
    B = A - q * ca.SX.eye(3)
    p = ca.sqrt(ca.sumsqr(B) / 6)
    r = ca.fmin(1, ca.fmax(-1, ca.det(B / ca.fmax(p, _P_FLOOR)) / 2))
    phi = ca.acos(r) / 3
    lam1 = q + 2 * p * ca.cos(phi)
    lam3 = q + 2 * p * ca.cos(phi + 2 * ca.pi / 3)
    lam2 = 3 * q - lam1 - lam3
    return ca.sqrt(lam1) + ca.sqrt(ca.fmax(lam2, 0)) + ca.sqrt(ca.fmax(lam3, 0))


def _adjugate_3(A: ca.SX) -> ca.SX:
    c = lambda i, j: A[(i + 1) % 3, (j + 1) % 3] * A[(i + 2) % 3, (j + 2) % 3] \
        - A[(i + 1) % 3, (j + 2) % 3] * A[(i + 2) % 3, (j + 1) % 3]  # noqa: E731
    return ca.vertcat(*[ca.horzcat(*[c(j, i) for j in range(3)]) for i in range(3)])


def sqrtm_spd(A: ca.SX) -> ca.SX:
    """The symmetric positive definite square root of an SPD block of size 1, 2 or 3."""
    m = A.size1()
    if m == 1:
        return ca.sqrt(A)
    A = 0.5 * (A + A.T)
    if m == 2:
        s = ca.sqrt(ca.det(A))
        return (A + s * ca.SX.eye(2)) / ca.sqrt(ca.trace(A) + 2 * s)
    if m == 3:
        I1, I2, I3 = _sum_sqrt_eigenvalues_3(A), _sum_sqrt_eigenvalues_3(_adjugate_3(A)), ca.sqrt(ca.det(A))
        S = ca.solve(A + I2 * ca.SX.eye(3), I1 * A + I3 * ca.SX.eye(3))  # (A + I2)⁻¹ commutes with A
        return 0.5 * (S + S.T)
    raise ValueError(f"closed-form square roots exist here for blocks of size 1 to 3, not {m}")


def damping_block(zeta: float, inertia: ca.SX | None, K: ca.SX) -> ca.SX:
    """ζ(Λ^{1/2}K^{1/2} + K^{1/2}Λ^{1/2}); `inertia` None means Λ = I (inverse dynamics #1)."""
    K_half = sqrtm_spd(K)
    if inertia is None:
        return 2 * zeta * K_half
    L_half = sqrtm_spd(inertia)
    return zeta * (ca.mtimes(L_half, K_half) + ca.mtimes(K_half, L_half))
