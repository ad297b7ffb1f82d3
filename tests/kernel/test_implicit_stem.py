"""The implicit stem's linear algebra (kernel/implicit_stem.py), against a dense assembly
of the same matrix written here from docs/model.md (sections 2, 12): the step's system
M + dt/2 C + dt^2/4 (K_shear + K_bend) with held dofs and the supports' dashpots, and the
right-hand side of the kick (M + dt^2/4 K - dt/2 C) u + dt f."""
from __future__ import annotations

import numpy as np
import pytest

from kernel import Case, ModelParams
from kernel import layout as Y
from kernel.bending import stiffest_slopes
from kernel.implicit_stem import block_solve, held_energy, stem_rhs, stem_system
from kernel.scene import build_scene


def _dense(conn, node, h, nr, ends, c_sup):
    """Dense matrices M, C, K (2 n_nodes, interleaved w_i, theta_i) and the held mask."""
    n = node.shape[1]
    M = np.diag(np.ravel(np.column_stack([node[Y.N_M], node[Y.N_J]])))
    C = np.zeros((2 * n, 2 * n))
    K = np.zeros((2 * n, 2 * n))
    kb = np.maximum(conn[Y.C_KE], conn[Y.C_KU])
    for a in range(n - 1):
        l = conn[Y.C_L, a]
        g = np.array([-1.0, -l / 2, 1.0, -l / 2])
        hv = np.array([0.0, -1.0, 0.0, 1.0])
        d = slice(2 * a, 2 * a + 4)
        K[d, d] += conn[Y.C_KS, a] * np.outer(g, g) + kb[a] * np.outer(hv, hv)
        C[d, d] += conn[Y.C_CD, a] * np.outer(hv, hv)
    for e in ends:
        C[2 * e, 2 * e] += c_sup
    free = np.ones(2 * n, bool)
    free[0::2] = node[Y.N_INVM] > 0
    free[2 * nr + 1::2] = False
    return M, C, K, free


SCENES = [
    (Case(0.7, 0.4, 12.5), {}),                                       # half chain, pinned
    (Case(0.7, 0.4, 12.5), {"x_impact": 3.3}),                        # full chain
    (Case(0.7, 0.4, 12.5), {"supports": "spring", "k_support": 2e6, "c_support": 3e4,
                            "symmetry": "full"}),                     # springs, dashpots
]


@pytest.mark.parametrize("N", [5, 7, 9, 41])       # half chains of 3, 4, 5 and 21 nodes
@pytest.mark.parametrize("case, opts", SCENES, ids=["half", "full", "springs"])
def test_solve_and_right_hand_side_match_the_dense_system(case, opts, N):
    if "x_impact" in opts and N < 41:
        opts = {**opts, "x_impact": 0.0, "symmetry": "full"}
    p = ModelParams(N=N, dp_tolerance=0.0, **opts)
    sc = build_scene(case, p)
    conn, node, h = sc.stem.conn, sc.stem.node, sc.dt
    n = node.shape[1]
    nr = n - 1 if sc.stem.half else n
    kind_ends = [] if p.supports == "pinned" else ([0] if sc.stem.half else [0, n - 1])
    ends = np.array([0, n - 1])
    fac, mask, a_s, a_b, e_s, e_b = stem_system(
        node[Y.N_M], node[Y.N_J], node[Y.N_INVM], conn[Y.C_L], conn[Y.C_KS],
        stiffest_slopes(conn[Y.C_KE], conn[Y.C_KU]), conn[Y.C_CD], h, nr, ends,
        len(kind_ends), p.c_support)
    M, C, K, free = _dense(conn, node, h, nr, kind_ends, p.c_support)
    assert np.array_equal(mask > 0, free)
    A = M + h / 2 * C + h * h / 4 * K
    rng = np.random.default_rng(7)
    # the solve: A x = b on the free dofs, x = 0 on the held ones
    b = rng.standard_normal(2 * n) * np.diag(A)
    b[~free] = 0.0
    u = np.zeros(2 * n + 6)
    u[3:-3] = b
    block_solve(fac, u, n)
    x = np.zeros(2 * n)
    x[free] = np.linalg.solve(A[np.ix_(free, free)], b[free])
    np.testing.assert_allclose(u[3:-3], x, rtol=1e-10, atol=1e-12 * np.abs(x).max())
    # the right-hand side of a kick without forces: (M + h^2/4 K - h/2 C) v on the free dofs
    # (the supports' dashpot half is added by ends_rhs, not here: leave it out of B)
    v = rng.standard_normal(2 * n)
    v[~free] = 0.0
    vw, vth = v[0::2].copy(), v[1::2].copy()
    zeros = np.zeros(n - 1 + 2)
    rhs = np.zeros(2 * n + 6)
    cs, cp, cq = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    stem_rhs(vw, vth, zeros, zeros, zeros, node[Y.N_M], node[Y.N_J], conn[Y.C_L], mask, a_s,
             a_b, rhs, cs, cp, cq, h, 0.0, 0.0, sc.stem.contact_node)
    C_bend = C.copy()
    for e in kind_ends:
        C_bend[2 * e, 2 * e] -= p.c_support
    B = M + h * h / 4 * K - h / 2 * C_bend
    want = (B @ v) * free
    np.testing.assert_allclose(rhs[3:-3], want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
    # the energy the implicit term holds: h^2/8 v'K v
    assert held_energy(vw, vth, conn[Y.C_L], e_s, e_b) == pytest.approx(
        h * h / 8 * v @ K @ v, rel=1e-10)
