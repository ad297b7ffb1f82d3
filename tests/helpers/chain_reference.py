"""The discrete stem of docs/model.md section 2 (the stem chain) assembled independently of the kernel (dense
stiffness and lumped masses), so tests can compare the kernel's dynamics with the
eigenvalues of the model it claims to integrate (fixture ``chain_reference``)."""
from __future__ import annotations

import math

import numpy as np


def _assemble(D_t, p, *, half, k_bend=None, contact=None):
    """Stiffness K and diagonal mass of the free dofs (w_i, theta_i per node) of the
    docs/model.md chain; ``contact=(k_t, m_b)`` adds the block as a dof joined to the mid-span
    node by a spring k_t (full-stem values: halved in the half model, like the kernel)."""
    N = p.N
    L = p.L
    l = L / (N - 1)
    A = math.pi * D_t ** 2 / 4.0
    I = math.pi * D_t ** 4 / 64.0
    G = p.MOE / (2.0 * (1.0 + p.nu))
    ks = p.kappa * G * A / l
    kb = p.MOE * I / l if k_bend is None else k_bend * I / l
    mid = (N - 1) // 2
    nn = mid + 1 if half else N
    nd = 2 * nn + (1 if contact else 0)
    K = np.zeros((nd, nd))
    for a in range(nn - 1):
        d = [2 * a, 2 * a + 1, 2 * a + 2, 2 * a + 3]
        g = np.array([-1.0, -0.5 * l, 1.0, -0.5 * l])
        h = np.array([0.0, -1.0, 0.0, 1.0])
        K[np.ix_(d, d)] += ks * np.outer(g, g) + kb * np.outer(h, h)
    share = np.full(nn, l)
    share[0] = 0.5 * l
    share[-1] = 0.5 * l                  # right support, or the mirror plane of the half model
    mass = np.empty(nd)
    mass[0:2 * nn:2] = p.rho_t * A * share
    mass[1:2 * nn:2] = p.rho_t * I * share
    free = np.ones(nd, dtype=bool)
    free[0] = False                      # left support: w held
    if half:
        free[2 * (nn - 1) + 1] = False   # mirror plane: mid-span rotation held
    else:
        free[2 * (nn - 1)] = False       # right support
    ic = 2 * (nn - 1) if half else 2 * mid
    if contact:
        k_t, m_b = contact
        s = 2.0 if half else 1.0
        kt = k_t / s
        K[ic, ic] += kt
        K[-1, -1] += kt
        K[ic, -1] -= kt
        K[-1, ic] -= kt
        mass[-1] = m_b / s
    return K[np.ix_(free, free)], mass[free], int(np.flatnonzero(np.flatnonzero(free) == ic)[0])


def _omegas(K, m):
    S = K / np.sqrt(np.outer(m, m))
    ev = np.linalg.eigvalsh(S)
    return np.sqrt(np.clip(ev, 0.0, None))


def symmetric_frequencies(D_t, p, n_modes=3):
    """Lowest ``n_modes`` angular frequencies [rad/s] of the chain's symmetric modes
    (n = 1, 3, 5, ...): those of the half chain with the mid-span rotation held."""
    K, m, _ = _assemble(D_t, p, half=True)
    return _omegas(K, m)[:n_modes]


def scheme_frequencies(D_t, p, dt, n_modes=3):
    """The angular frequencies [rad/s] at which the time loop shows the chain's lowest
    ``n_modes`` symmetric modes (elastic bending at MOE, undamped) with step ``dt`` [s].

    explicit: leapfrog on M x'' = -K x, seen at (2/dt) asin(omega dt/2);
    implicit_bending: the bending stiffness K_b (at the stiffest slope, max(MOE, E_Unld)) on
    the average-acceleration rule, (M + dt^2/4 K_b)(x_{n+1} - 2 x_n + x_{n-1}) = -dt^2 K x_n:
    the leapfrog map of the generalized eigenvalues of (K, M + dt^2/4 K_b);
    implicit: all of K that way, K_b and the shear (Newmark's average acceleration when
    the stiffest slope is MOE): the same map with M + dt^2/4 (K_s + K_b)."""
    K, m, _ = _assemble(D_t, p, half=True)
    M_eff = np.diag(m)
    if p.stepping != "explicit":
        K_s = _assemble(D_t, p, half=True, k_bend=0.0)[0]
        K_b = _assemble(D_t, p, half=True, k_bend=max(p.MOE, p.E_Unld))[0] - K_s
        K_i = K_b if p.stepping == "implicit_bending" else K_s + K_b
        M_eff = M_eff + dt * dt / 4.0 * K_i
    # symmetric generalized eigenproblem K v = Omega^2 M_eff v, by Cholesky of M_eff
    C = np.linalg.cholesky(M_eff)
    Ci = np.linalg.inv(C)
    ev = np.sort(np.linalg.eigvalsh(Ci @ K @ Ci.T))
    om = np.sqrt(np.clip(ev, 0.0, None))[:n_modes]
    return 2.0 / dt * np.arcsin(om * dt / 2.0)


def omega_max(D_t, p, *, half, k_bend=None, contact=None):
    """Highest angular frequency [rad/s] of the chain (and block, with ``contact``)."""
    K, m, _ = _assemble(D_t, p, half=half, k_bend=k_bend, contact=contact)
    return float(_omegas(K, m)[-1])
