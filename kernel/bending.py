"""Bending law of one connection (docs/model.md section 3 (the bending law)), as an incremental update.

State per connection: the elasto-plastic moment ``M`` [N m], the envelope point reached on
each side ``pk_pos``, ``pk_neg`` [N m] (both start at M_Elast: the elastic limit) and
``yielded`` (has the connection ever passed M_Elast).

* never yielded: elastic both ways, slope k_Elast;
* the positive envelope is the line of slope k_NL through the positive envelope point;
  monotonic loading from rest therefore gives |M| = M_Elast + k_NL (|phi| - phi_Elast);
* inside the envelope, after a first yield, unloading and reloading follow slope k_Unld;
  reloading meets the envelope again exactly where it was left (the stored point), and
  continues along it with slope k_NL;
* each side keeps its own memory: its largest excursion, stored as the moment of its
  envelope point.  After yielding in positive bending the negative side still yields at
  -M_Elast (the law is symmetric), then remembers its own excursion.

The damping moment is not part of this state (docs/model.md: M_max, the damage zone and the
rupture test use this elasto-plastic M).
"""
import numpy as np

from .jit import kernel_njit


@kernel_njit
def bending_step(M, dphi, k_e, k_nl, k_u, pk_pos, pk_neg, yielded):
    """Moment after a rotation increment ``dphi`` [rad] of a connection with slopes
    ``k_e``, ``k_nl``, ``k_u`` [N m/rad].

    Returns ``(M, pk_pos, pk_neg, yielded)``; a step that crosses an envelope point is
    split there, so the result does not depend on how the path is cut into steps.

    Written without branches (every expression is evaluated, the results selected), so
    that the loop can apply it to all connections at once in SIMD lanes: which
    connections yield changes from step to step, and mispredicted branches cost more
    than the lanes computed for nothing.
    """
    k_in = k_u if yielded else k_e
    trial = M + k_in * dphi
    up = trial > pk_pos                      # beyond the positive envelope point
    down = trial < -pk_neg                   # beyond the negative one (never both)
    target = pk_pos if up else -pk_neg
    # the part of the increment beyond the envelope point follows the envelope slope
    beyond = dphi - (target - M) / k_in
    m_env = target + k_nl * beyond
    out = up | down
    return (m_env if out else trial, m_env if up else pk_pos,
            -m_env if (down and not up) else pk_neg, yielded | out)


@kernel_njit
def stiffest_slopes(k_e, k_u):
    """The steepest slope [N m/rad] any branch of the law can take, per connection: k_Elast
    or k_Unld (k_NL is never steeper than either).  It bounds the explicit step
    (stepsize.py) and is the implicit bending term's coefficient (motion.py)."""
    out = np.empty(k_e.shape[0])
    for a in range(k_e.shape[0]):
        out[a] = k_e[a] if k_e[a] >= k_u[a] else k_u[a]
    return out
