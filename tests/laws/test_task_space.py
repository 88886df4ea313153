"""block_triangular_inverse (J⁻¹ by substitution on the block-triangular form) and
solve_spd_block_diagonal (Ω_d⁻¹ by Cholesky), against numpy."""

import casadi as ca
import numpy as np
import pytest

from fndgen.laws.task_space import solve_spd_block_diagonal
from fndgen.model.linear_algebra import block_triangular_inverse


def _two_arms_and_joint_rows() -> np.ndarray:
    """The sparsity of upper17's J: torso (3) + two 7-joint arms, a 6-D hand task per arm over torso and
    arm, and unit rows for the torso joints and one joint per arm."""
    n = 17
    S = np.zeros((n, n), bool)
    right, left = list(range(3, 10)), list(range(10, 17))
    S[0:6, [0, 1, 2] + right] = True
    S[6:12, [0, 1, 2] + left] = True
    for row, col in zip(range(12, 17), [0, 1, 2, 5, 12]):
        S[row, col] = True
    return S


PATTERNS = {
    "dense": np.ones((6, 6), bool),
    "lower_triangular_permuted": np.tril(np.ones((5, 5), bool))[[3, 0, 4, 1, 2]][:, [1, 4, 0, 2, 3]],
    "two_arms_and_joint_rows": _two_arms_and_joint_rows(),
}


def _inverse_function(pattern: np.ndarray, inverse=block_triangular_inverse) -> ca.Function:
    rows, cols = np.nonzero(pattern.T)  # column-major nonzero order
    sp = ca.Sparsity.triplet(pattern.shape[0], pattern.shape[1], cols.tolist(), rows.tolist())
    J = ca.SX.sym("J", sp)
    return ca.Function("Jinv", [J], [ca.densify(inverse(J))]), sp


def _evaluate(f: ca.Function, sp: ca.Sparsity, A: np.ndarray) -> np.ndarray:
    """f at the nonzeros (pattern `sp`) of the dense matrix A."""
    return np.array(f(ca.DM(A)[sp]))


def _reported_singular(Jinv: np.ndarray) -> bool:
    """What the C wrappers' guard 1/||J⁻¹||_F < SIGMA_MIN (default 1e-6) sees as SINGULAR."""
    return not np.all(np.isfinite(Jinv)) or 1.0 / np.linalg.norm(Jinv) < 1e-6


@pytest.mark.parametrize("name", sorted(PATTERNS))
def test_matches_numpy_inverse(name):
    pattern = PATTERNS[name]
    f, sp = _inverse_function(pattern)
    rng = np.random.default_rng(7)
    for _ in range(20):
        A = np.where(pattern, rng.normal(size=pattern.shape), 0.0)
        A[pattern & (np.eye(len(A)) > 0)] += 3.0 * np.sign(A[pattern & (np.eye(len(A)) > 0)])
        if np.linalg.cond(A) > 1e8:
            continue
        got = _evaluate(f, sp, A)
        want = np.linalg.inv(A)
        assert np.abs(got - want).max() <= 1e-10 * np.linalg.cond(A) * max(1.0, np.abs(want).max())


def test_structural_zeros_stay_zero():
    """Zeros of J⁻¹ that follow from the block structure (an arm's task does not move the other arm)
    are structural, so later products skip them."""
    pattern = PATTERNS["two_arms_and_joint_rows"]
    _, sp = _inverse_function(pattern)
    Jinv = block_triangular_inverse(ca.SX.sym("J", sp))
    assert Jinv.nnz() < pattern.size
    rng = np.random.default_rng(3)
    A = np.where(pattern, rng.normal(size=pattern.shape), 0.0)
    inv = np.linalg.inv(A)
    zero = np.abs(inv) < 1e-10 * np.abs(inv).max()  # numpy leaves rounding noise where the true value is 0
    structural = np.array(ca.DM(Jinv.sparsity(), 1)) == 0
    assert structural.sum() > 0 and np.all(zero[structural])


def test_singular_block_gives_nonfinite_or_huge():
    """A singular diagonal block (here a rank-deficient hand block) cannot pass as a regular inverse:
    the C wrappers' guard 1/||J⁻¹||_F then reports SINGULAR."""
    pattern = PATTERNS["two_arms_and_joint_rows"]
    f, sp = _inverse_function(pattern)
    rng = np.random.default_rng(5)
    A = np.where(pattern, rng.normal(size=pattern.shape), 0.0)
    A[1, :] = A[0, :]  # two equal rows in the right-hand block
    assert _reported_singular(_evaluate(f, sp, A))


def test_structurally_singular_falls_back_to_a_plain_solve():
    """A zero row (a task no joint moves) leaves no square block-triangular form; the inverse is then
    the plain solve, non-finite or huge, so the q0 check and the runtime guard both see the singularity."""
    pattern = PATTERNS["dense"].copy()
    pattern[2, :] = False
    f, sp = _inverse_function(pattern)
    A = np.where(pattern, np.random.default_rng(9).normal(size=pattern.shape), 0.0)
    got = _evaluate(f, sp, A)
    plain, _ = _inverse_function(pattern, lambda J: ca.solve(J, ca.SX.eye(J.size1())))
    np.testing.assert_array_equal(got, _evaluate(plain, sp, A))
    assert _reported_singular(got)


def test_spd_block_diagonal_solve_matches_numpy():
    """Ω_d⁻¹ B by one Cholesky per block (sizes 3, 1, 2) reads the diagonal blocks only: the off-diagonal
    entries of A are random, the blocks symmetric positive definite (one badly conditioned)."""
    sizes = [3, 1, 2]
    n = sum(sizes)
    slices = [slice(sum(sizes[:k]), sum(sizes[:k + 1])) for k in range(len(sizes))]
    A, B = ca.SX.sym("A", n, n), ca.SX.sym("B", n, 4)
    f = ca.Function("solve", [A, B], [solve_spd_block_diagonal(A, slices, B)])
    rng = np.random.default_rng(11)
    for scale in (1.0, 1e-6):
        a = rng.normal(size=(n, n))
        want = np.zeros((n, 4))
        b = rng.normal(size=(n, 4))
        for s in slices:
            L = rng.normal(size=(s.stop - s.start,) * 2)
            block = L @ L.T + 0.1 * np.eye(s.stop - s.start)
            block[0, 0] += scale
            a[s, s] = block
            want[s] = np.linalg.solve(block, b[s])
        got = np.array(f(a, b))
        cond = max(np.linalg.cond(a[s, s]) for s in slices)
        assert np.abs(got - want).max() <= 1e-13 * cond * np.abs(want).max()
