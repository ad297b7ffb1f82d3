"""The constant tridiagonal solve of the centred damping, factored from both ends.

Each step solves (J + dt/2 C) omega = rhs on the free rotations 0 .. n-1 (integrate.py).
The matrix is constant for a case, so it is factored once.  The solve is a recurrence:
the classic Thomas algorithm runs one chain of n dependent (multiply, subtract, multiply)
steps down and one of n (multiply, subtract) steps back up, and at N = 81 that chain of
latencies, not the arithmetic, was what a step waited for.  Here the elimination runs from
both ends at once and meets at the middle row (a "twisted" factorization), and the
divisions are folded into the stored factors, so each of the two chains is half as long
and one operation shorter: the same exact solution, rounded differently (the loop's
outputs change at the 1e-14 level, see tests/kernel/test_kernel_equivalence.py).

Notation: diag[i] the diagonal, off[i] = A[i, i+1] = A[i+1, i] (off[n-1] = 0).
Top rows 0 .. k-1 and bottom rows k+1 .. n-1 are eliminated towards row k = n // 2.
"""
import numpy as np

from .jit import kernel_njit

#: an index as unsigned: numba indexes with it without the negative-index wraparound
_unsigned = np.uint64


@kernel_njit
def twisted_factors(diag, off):
    """Factors of the symmetric tridiagonal matrix with diagonal ``diag`` (n,) and
    off-diagonal ``off`` (n,): off[i] = A[i, i+1] (off[n-1] unused).  Returns (3, n):

    0 ``s``  1 / pivot of each row (scales its right-hand side);
    1 ``p``  off / pivot: the multiplier of the row's eliminated predecessor (towards the
             row's own end: i-1 for the top rows, i+1 for the bottom rows);
    2 ``c``  off / pivot: the back-substitution factor on the row's successor (towards
             the middle);
    Row k = n // 2 (the middle) has s only.
    """
    n = diag.shape[0]
    k = n // 2
    f = np.zeros((3, n))
    c_prev = 0.0
    for i in range(k):                       # top: 0 .. k-1
        sub = off[i - 1] if i > 0 else 0.0
        piv = diag[i] - sub * c_prev
        f[0, i] = 1.0 / piv
        f[1, i] = sub / piv
        c_prev = off[i] / piv
        f[2, i] = c_prev
    a_prev = 0.0
    for i in range(n - 1, k, -1):            # bottom: n-1 .. k+1
        sup = off[i] if i < n - 1 else 0.0
        piv = diag[i] - sup * a_prev
        f[0, i] = 1.0 / piv
        f[1, i] = sup / piv
        a_prev = off[i - 1] / piv
        f[2, i] = a_prev
    lo = off[k - 1] if k > 0 else 0.0        # A[k, k-1]
    hi = off[k] if k < n - 1 else 0.0        # A[k, k+1]
    f[0, k] = 1.0 / (diag[k] - lo * (c_prev if k > 0 else 0.0)
                     - hi * (a_prev if k < n - 1 else 0.0))
    return f


@kernel_njit
def twisted_solve(f, lo, hi, rhs, y, x):
    """Solve with the factors ``f`` of ``twisted_factors`` (``lo``, ``hi``: the middle
    row's couplings A[k, k-1], A[k, k+1]): ``x`` (n,) from ``rhs`` (n,); ``y`` (n,) is
    scratch (the eliminated right-hand side).

    Elimination y[i] = rhs[i] s[i] - p[i] y[prev]; back-substitution x[i] = y[i] -
    c[i] x[next]; each from both ends at once, the two chains interleaved in one loop so
    that their latencies overlap.
    """
    n = rhs.shape[0]
    k = n // 2
    s = f[0]
    p = f[1]
    c = f[2]
    nb = n - 1 - k                           # bottom rows; the top has k >= nb
    # Every index is cast to unsigned: numba then skips its negative-index wraparound, a
    # compare and select per access that LLVM cannot drop here (it cannot prove n - 1 - j
    # or k - j non-negative).  With it the solve ran twice the instructions, on its two
    # latency chains (callgrind, N = 81: 1430 a step, 617 without).
    yt = 0.0
    yb = 0.0
    for j in range(nb):
        i = _unsigned(j)
        yt = rhs[i] * s[i] - p[i] * yt
        y[i] = yt
        b = _unsigned(n - 1 - j)
        yb = rhs[b] * s[b] - p[b] * yb
        y[b] = yb
    for j in range(nb, k):
        i = _unsigned(j)
        yt = rhs[i] * s[i] - p[i] * yt
        y[i] = yt
    km = _unsigned(k)
    r = rhs[km]
    if k > 0:
        r -= lo * yt
    if k < n - 1:
        r -= hi * yb
    xk = r * s[km]
    x[km] = xk
    xt = xk
    xb = xk
    for j in range(1, nb + 1):
        i = _unsigned(k - j)
        xt = y[i] - c[i] * xt
        x[i] = xt
        b = _unsigned(k + j)
        xb = y[b] - c[b] * xb
        x[b] = xb
    for j in range(nb + 1, k + 1):
        i = _unsigned(k - j)
        xt = y[i] - c[i] * xt
        x[i] = xt
