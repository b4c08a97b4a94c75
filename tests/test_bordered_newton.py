"""The bordered solve (block elimination over the frame unknowns and multipliers) against a
dense solve of the same Newton system, for an FFR body and a floating-IBS body whose elastic
unknowns lambda reach the coordinates through G (Eq. 17: q_e = G lambda)."""
import numpy as np
import pytest

from stepper.solve.bordered_newton import bordered_resolve, bordered_solve, bordered_work_size, newton_blocks
from stepper.model.tables import BI_COLUMNS, BORDER, CONVOLUTION, O_INVERSE, SIZE, START


@pytest.mark.parametrize("symmetric", (True, False))
def test_bordered_solve_equals_the_dense_solve_in_unknowns_and_coordinates(symmetric):
    """Symmetric: the multipliers' columns are C_Q^T (the planar loop); otherwise G^T for
    another G (the spatial loop's velocity matrix beside its rows C_x) and a compliance on the
    multipliers' diagonal (its force elements' border rows). Then a second residual re-solved with
    the kept factors (bordered_resolve) against the dense solve and against a fresh bordered_solve."""
    rng = np.random.default_rng(7)
    sizes, convolution, m, scale = (3 + 6, 3 + 5), (False, True), 4, 2.5
    n = sum(sizes)
    BI = np.zeros((2, BI_COLUMNS), dtype=np.int64)
    F, blocks, T = [], [], []
    for b, (size, conv) in enumerate(zip(sizes, convolution)):
        ne = size - 3
        BI[b, START], BI[b, SIZE], BI[b, BORDER], BI[b, CONVOLUTION] = sum(sizes[:b]), size, 3, conv
        E = np.eye(ne) + 0.3 * rng.standard_normal((ne, ne))  # the frozen elastic block over the unknowns
        X = rng.standard_normal((ne, ne))
        G = X @ X.T + ne * np.eye(ne) if conv else np.eye(ne)  # unknowns -> coordinates
        BI[b, O_INVERSE] = sum(a.size for a in F)
        F += [np.linalg.inv(E), G @ np.linalg.inv(E)] if conv else [np.linalg.inv(E)]
        blocks.append((rng.standard_normal((3, 3)) + 4 * np.eye(3), rng.standard_normal((3, ne)),
                       rng.standard_normal((ne, 3)), E))
        T.append(G)
    F = np.concatenate([a.ravel() for a in F])
    C_Q = rng.standard_normal((m, n))  # over the coordinates
    columns = C_Q if symmetric else C_Q + 0.5 * rng.standard_normal((m, n))
    compliance = np.zeros(0) if symmetric else np.array([0.0, 0.0, 1.5, 0.7])
    r = rng.standard_normal(n + m)
    dx, dq = np.empty(n + m), np.empty(n)
    work = np.zeros(bordered_work_size(BI, m))
    for b, block in enumerate(blocks):  # the blocks where the bodies' terms write them
        for into, given in zip(newton_blocks(BI, m, work, b), block):
            into[:] = given
    # the whole matrix over the unknowns: J_be and C_Q reach lambda through G
    to_coordinates = np.eye(n)
    A = np.zeros((n + m, n + m))
    for b, (J_bb, J_be, J_eb, E) in enumerate(blocks):
        s, ne = BI[b, START], BI[b, SIZE] - 3
        f, e = slice(s, s + 3), slice(s + 3, s + 3 + ne)
        to_coordinates[e, e] = T[b]
        A[f, f], A[f, e], A[e, f], A[e, e] = J_bb, J_be @ T[b], J_eb, E
    A[:n, n:] = scale * columns.T
    A[n:, :n] = scale * C_Q @ to_coordinates
    A[n:n + compliance.size, n:n + compliance.size] = -np.diag(compliance)
    for again, residual in enumerate((r, rng.standard_normal(n + m))):
        if again:
            bordered_resolve(BI, F, residual, work, dx, dq)
            fresh_dx, fresh_dq = np.empty(n + m), np.empty(n)
            bordered_solve(BI, F, residual, C_Q, columns, compliance, scale, work.copy(), fresh_dx, fresh_dq)
            assert np.array_equal(dx, fresh_dx) and np.array_equal(dq, fresh_dq)
        else:
            bordered_solve(BI, F, residual, C_Q, columns, compliance, scale, work, dx, dq)
        expected = np.linalg.solve(A, -residual)
        tolerance = 1e3 * np.finfo(float).eps * np.linalg.cond(A) * np.abs(expected).max()
        assert np.abs(dx - expected).max() <= tolerance
        assert np.abs(dq - to_coordinates @ expected[:n]).max() <= tolerance * np.abs(to_coordinates).max()
