"""The time loop of one impact: the phases of a leapfrog step on the discrete chain, in
order, and what the run gives out.

A step from t_n to t_{n+1}, each phase in its own module:
  contact      the indentation at x_n, the force, a contact's start or end (contact.py)
  connections  the bending law, shear and end forces of every connection (connections.py)
  kick         v_{n-1/2} -> v_{n+1/2}: nodes, supported ends, rotations (motion.py,
               supports.py); the centred velocities at t_n for the kinetic energies.
               With stepping = implicit every node's translation and rotation in one
               solve instead (implicit_stem.py: LoopInputs.implicit_stem)
  energy       this step's works into their running sums, the residual (energy.py)
  peaks        the largest |M| and the rupture test (peaks.py)
  bookkeeping  extremes, the open contact's record, the series, all taken at the rupture
               instant when the stem broke inside the step (here)
  stop rule    unstable, ruptured, the block gone for good and the stem settled, or t_max
               (stop_rule.py)
  drift        x_n -> x_{n+1} (motion.py)
The phases are plain numba functions on arrays and scalars; numba inlines them, and each
keeps the floating-point operations of the loop in the same order
(tests/kernel/test_loop_bitwise.py holds the outputs to the last bit).

A new per-step law belongs in the phase it changes; a new scalar input in
``layout.LoopInputs`` (written by scene.py), read here as ``inp.<name>``; a new running
scalar in ``layout.Carry`` (its rest value in ``rest``).

A run starts from a running state (``layout.Carry`` and the arrays): a fresh one from rest
(``integrate``).  A run cut at the escape hands its state on after the step's drift
(``integrate_handing_on``), and another run may go on from a state (``integrate_from``): the
free stem on a coarser chain (free_stem.py).  Handed on to the same chain, the two runs
give the uncut run's outputs bit for bit (tests/kernel/test_free_stem.py).
"""
import math

import numpy as np

from . import layout as Y
from .connections import (bend_exact, bend_trial, damping_work, new_links, props,
                          recoverable_energy, shear_and_end_forces)
from .contact import close_record, contact_step, open_record
from .energy import Energies, add_step_terms, residual
from .bending import stiffest_slopes
from .implicit_stem import (N_FACTORS, block_solve, ends_dashpot, ends_rhs, held_energy,
                            stem_commit, stem_rhs, stem_system)
from .jit import kernel_njit, loop_njit, phase_njit
from .motion import (commit_rotations, drift, implicit_bending_energy, kick_rotations_centred,
                     kick_rotations_lagged, kick_translations, new_nodes, rotation_system)
from .peaks import (connection_peaks, lerp, load_point_moment, new_peak, no_rupture,
                    rupture_candidate, rupture_fraction)
from .stop_rule import CHECK_EVERY, block_gone
from .supports import KIND_PINNED, kick_ends


@phase_njit
def write_series_row(row, t, scale, F, alpha, y_b, vb, w_load, v_load, m_conn, W_ext,
                     W_bend, W_shear, W_cont, ke_stem, W_damp, resid, W_supp):
    """One row of the time series: the samples of the computation at t_n (at a rupture
    step too: only the scalar outputs are taken at the interpolated rupture instant)."""
    row[Y.S_T] = t
    row[Y.S_F] = scale * F
    row[Y.S_ALPHA] = alpha
    row[Y.S_YB] = y_b
    row[Y.S_VB] = vb
    row[Y.S_WMID] = w_load
    row[Y.S_VMID] = v_load
    row[Y.S_MMID] = m_conn
    row[Y.S_W_EXT] = scale * W_ext
    row[Y.S_W_BEND] = scale * W_bend
    row[Y.S_W_SHEAR] = scale * W_shear
    row[Y.S_W_CONT] = scale * W_cont
    row[Y.S_DEK_STEM] = scale * ke_stem
    row[Y.S_W_DAMP] = scale * W_damp
    row[Y.S_RESID] = resid
    row[Y.S_W_SUPP] = scale * W_supp


def rest(v_in: float) -> Y.Carry:
    """The running state of a fresh run: the stem at rest, the block arriving at ``v_in``
    [m/s] (v_{-1/2}; F = 0 at t = 0), nothing counted yet."""
    v = float(v_in)
    e0 = Energies(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return Y.Carry(0.0, 0, 0.0, v, v, v, 0.0, 0.0, 0.0, False, 0.0, 0.0, 0.0, 0.0,
                   0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                   0.0, math.nan, 0.0, 0.0, math.nan, math.inf, math.nan, e0, e0)


def integrate(conn, node, inp, contacts, series, out):
    """Simulate one impact.

    conn (N_CONN_ROWS, n_conn), node (N_NODE_ROWS, n_nodes): the chain, see ``layout``;
    ``inp``: its ``LoopInputs``.  Fills ``contacts`` (max_contacts, N_CONTACT_FIELDS),
    ``series`` (n_rec, N_SERIES) when ``inp.rec_every`` > 0, and ``out`` (N_OUT,).  Returns
    the number of series rows written.  Forces and energies written out are full-stem values.
    """
    return integrate_handing_on(conn, node, inp, contacts, series, out)[0]


def integrate_handing_on(conn, node, inp, contacts, series, out):
    """``integrate``, also giving what a cut run hands on (free_stem.py): returns (rows
    written, the final ``layout.Carry``, the connections' ``Links``, the nodes' ``Nodes``).
    The work arrays are made here (numpy) for the whole run, and ``integrate_from`` runs it
    from rest: the one compiled entry point (each one links its own copy of the loop, which
    LLVM optimizes again: about 6 s of the cold compile apiece)."""
    nn = node.shape[1]
    nr = nn - 1 if inp.half else nn      # free rotations: 0 .. nr-1 (mid-span held in half)
    lk = new_links(conn, inp.elastic)
    nd = new_nodes(nn, nr)
    n_rec, carry = integrate_from(conn, node, inp, rest(inp.v_in), lk, nd, contacts, series,
                                  out)
    return n_rec, carry, lk, nd


@kernel_njit
def integrate_from(conn, node, inp, carry, lk, nd, contacts, series, out):
    """Go on from the running state ``carry`` and the arrays ``lk`` (Links) and ``nd``
    (Nodes), which the run updates; returns (rows written, the final Carry)."""
    nn = node.shape[1]
    nr = nn - 1 if inp.half else nn
    pr = props(conn)
    kb = stiffest_slopes(pr.ke, pr.ku)
    # the implicit stem solves its own system: the rotations' one is not factored then
    hc_pad, hr_pad, hb_pad, tri, tri_lo, tri_hi = rotation_system(
        node[Y.N_J], pr.cd, kb, nr, inp.dt, inp.centred_damping and not inp.implicit_stem,
        inp.implicit_bending)
    n_ends = 0 if inp.support_kind == KIND_PINNED else (1 if inp.half else 2)
    if inp.implicit_stem:
        fac, mask, a_s, a_b, e_s, e_b = stem_system(
            node[Y.N_M], node[Y.N_J], node[Y.N_INVM], pr.l, pr.ks, kb, pr.cd, inp.dt, nr,
            nd.ends, n_ends, inp.c_support)
    else:
        fac, mask = np.zeros((N_FACTORS, 1)), np.zeros(1)
        a_s, a_b, e_s, e_b = np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    na = pr.l.shape[0]
    return steps(conn, node, inp, pr, lk, nd, hr_pad, hb_pad, tri, tri_lo, tri_hi, fac, mask,
                 a_s, a_b, e_s, e_b, np.zeros(2 * nn + 6), np.zeros(na + 2),
                 np.zeros(na + 2), np.zeros(na + 2), carry, contacts, series, out)


@loop_njit
def steps(conn, node, inp, pr, lk, nd, hr_pad, hb_pad, tri, tri_lo, tri_hi, fac, mask, a_s,
          a_b, e_s, e_b, u_st, cs_st, cp_st, cq_st, c0, contacts, series, out):
    """The time loop of ``integrate`` on its arrays: ``pr`` the connections' properties,
    ``lk`` their state, ``nd`` the nodes' state, the factored rotation system, from the
    running state ``c0`` (layout.Carry).  Returns (rows written, the final Carry)."""
    h = inp.dt
    n_steps = inp.n_steps
    m_b = inp.m_b
    scale = inp.scale
    elastic = inp.elastic
    ic = inp.ic
    xi = inp.xi

    nn = node.shape[1]
    nr = nn - 1 if inp.half else nn
    max_rec = series.shape[0]
    L_total = node[Y.N_X, nn - 1]
    m = node[Y.N_M]
    invm = node[Y.N_INVM]
    J = node[Y.N_J]
    l, ks, ke, knl, ku, mr, cd, xc = pr.l, pr.ks, pr.ke, pr.knl, pr.ku, pr.mr, pr.cd, pr.xc
    phi_prev, dphi, s_prev, M, m_old, md_prev = (lk.phi_prev, lk.dphi, lk.s_prev, lk.M,
                                                 lk.m_old, lk.md_prev)
    pk_pos, pk_neg, yielded, k_next = lk.pk_pos, lk.pk_neg, lk.yielded, lk.k_next
    env_pos, env_neg, rupt_lim = lk.env_pos, lk.env_neg, lk.rupt_lim
    t_pad, mi_pad, mj_pad = lk.t_pad, lk.mi_pad, lk.mj_pad
    e_bend, e_shear, e_damp = lk.e_bend, lk.e_shear, lk.e_damp
    w, th, vw, vth, vth_new, vth_sync, vth_pad = (nd.w, nd.th, nd.vw, nd.vth, nd.vth_new,
                                                  nd.vth_sync, nd.vth_pad)
    th_rest, e_kin, e_rot, rhs, y_tri = nd.th_rest, nd.e_kin, nd.e_rot, nd.rhs, nd.y_tri
    ends, v_old_ends, fd_ends = nd.ends, nd.v_old_ends, nd.fd_ends
    k_soft = ke if elastic else knl
    icr = min(ic + 1, nn - 1)            # the node right of the load (unused when xi = 0)
    x_load = node[Y.N_X, ic] + xi * (node[Y.N_X, icr] - node[Y.N_X, ic])

    # the supported end nodes (their w is free unless pinned): the left end, and the right
    # one in the full model (the half model's last node is mid-span)
    n_ends = 0 if inp.support_kind == KIND_PINNED else (1 if inp.half else 2)

    E_in = 0.5 * m_b * inp.v_in * inp.v_in
    W_dashpot = c0.W_dashpot             # energy the dashpots dissipated
    E_stored = 0.0                       # energy stored in the springs or ties at t_n
    E_shift = c0.E_shift
    y_b = c0.y_b
    v_b = c0.v_b                         # v_{n-1/2}
    vb_sync = c0.vb_sync
    vmid_sync = c0.vmid_sync
    alpha_prev = c0.alpha_prev
    F_prev = c0.F_prev
    in_contact = c0.in_contact
    alpha_m = c0.alpha_m
    F_m = c0.F_m
    m_mid_prev = c0.m_mid_prev
    # the previous step's values, for interpolating to a rupture instant inside a step
    w_prev_ic = c0.w_prev_ic
    vb_sync_prev = c0.vb_sync_prev
    prev = c0.prev

    W_bend = c0.W_bend
    W_shear = c0.W_shear
    W_cont = c0.W_cont
    W_damp = c0.W_damp
    ke_stem = c0.ke_stem
    resid_max = c0.resid_max

    n_c = c0.n_c
    c_imp = c0.c_imp
    c_fpk = c0.c_fpk
    c_apk = c0.c_apk
    t_last_end = c0.t_last_end
    F_max = c0.F_max
    alpha_max = c0.alpha_max
    M_max = c0.M_max
    x_M_max = c0.x_M_max
    w_max = c0.w_max
    t_peak = c0.t_peak
    t_rupt = math.nan
    x_rupt = math.nan
    rupt_contact = -1
    t_eb_min1 = c0.t_eb_min1
    eb_min1 = c0.eb_min1
    t_stop_rule = c0.t_stop_rule
    cut = 0.0
    snap = c0.snap
    status = Y.STATUS_UNRESOLVED
    t = 0.0
    steps = 0
    n_rec = 0
    v_out = inp.v_in
    t_origin = c0.t_origin
    n = c0.n_first

    for n in range(c0.n_first, n_steps + 1):
        t = t_origin + n * h
        steps = n
        w_ic = w[ic] + xi * (w[icr] - w[ic])

        # ---- contact at x_n (reads only y_b and w_load; W_damp is still the last step's)
        alpha = y_b - w_ic
        F, in_contact, started, ended, t_cross, alpha_m, F_m = contact_step(
            n, t, h, alpha, alpha_prev, in_contact, alpha_m, F_m, inp.k_c, inp.crook,
            inp.keep_memory)
        if started:
            open_record(contacts, n_c, t_cross, scale * W_damp)
            n_c += 1
            c_imp = 0.0
            c_fpk = 0.0
            c_apk = 0.0
        W_cont += 0.5 * (F_prev + F) * (alpha - alpha_prev)

        # ---- connections at x_n
        if bend_trial(th, phi_prev, dphi, M, m_old, k_next, env_pos, env_neg) > 0:
            bend_exact(dphi, M, m_old, k_next, pk_pos, pk_neg, yielded, ke, knl, ku)
        n_chk = shear_and_end_forces(w, th, M, m_old, dphi, s_prev, rupt_lim, e_bend, e_shear,
                                     t_pad, mi_pad, mj_pad, l, ks, M_max)

        # ---- kick: v_{n-1/2} -> v_{n+1/2}; centred velocities at t_n
        v_old_ic = vw[ic]
        v_old_icr = vw[icr]
        if inp.implicit_stem:
            stem_rhs(vw, vth, t_pad, mi_pad, mj_pad, m, J, l, mask, a_s, a_b, u_st, cs_st,
                     cp_st, cq_st, h, F, xi, ic)
            E_stored = ends_rhs(w, vw, u_st, ends, n_ends, inp.support_kind, inp.k_support,
                                inp.c_support, inp.s_support, h)
            block_solve(fac, u_st, nn)
            W_dashpot = ends_dashpot(vw, u_st, ends, n_ends, inp.c_support, h, fd_ends,
                                     W_dashpot)
            stem_commit(vw, vth, vth_pad, vth_sync, e_kin, e_rot, m, J, u_st, nr)
            E_held = held_energy(vw, vth, l, e_s, e_b)
            vmid_sync = 0.5 * (v_old_ic + vw[ic])
            vmid_sync += xi * (0.5 * (v_old_icr + vw[icr]) - vmid_sync)
        else:
            for e in range(n_ends):
                v_old_ends[e] = vw[ends[e]]
            kick_translations(vw, e_kin, t_pad, m, invm, h, F, xi, ic)
            vmid_sync = 0.5 * (v_old_ic + vw[ic])
            vmid_sync += xi * (0.5 * (v_old_icr + vw[icr]) - vmid_sync)
            E_stored, W_dashpot = kick_ends(w, vw, v_old_ends, e_kin, t_pad, m, ends, n_ends,
                                            inp.support_kind, inp.k_support, inp.c_support,
                                            inp.s_support, h, fd_ends, W_dashpot)
            if inp.centred_damping:
                kick_rotations_centred(vth_pad, vth_new, mi_pad, mj_pad, J, hr_pad, tri,
                                       tri_lo, tri_hi, rhs, y_tri, h, nr)
            else:
                kick_rotations_lagged(vth, vth_new, mi_pad, mj_pad, J, cd, h, nr)
            commit_rotations(vth, vth_new, vth_pad, vth_sync, e_rot, J, nr)
            E_held = implicit_bending_energy(vth_pad, hb_pad) if inp.implicit_bending else 0.0
        W_supp = E_stored + W_dashpot

        # ---- energy: this step's works into the running sums
        damping_work(vth_sync, cd, dphi, md_prev, e_damp)
        ke_stem, W_bend, W_shear, W_damp = add_step_terms(e_kin, e_rot, e_bend, e_shear,
                                                          e_damp, W_bend, W_shear, W_damp)
        # with implicit terms the scheme's kinetic energy is that of M + h^2/4 K (the
        # energy the implicit term holds: implicit_stem.py, motion.implicit_bending_energy)
        ke_stem += E_held

        # ---- peaks: the largest |M| and the rupture test
        cand = no_rupture()
        if n_chk > 0:
            M_max, x_M_max, t_peak, cand = connection_peaks(
                M, m_old, mr, xc, elastic, t, M_max, x_M_max, t_peak, cand)
        if inp.mid_estimate:
            m_mid = load_point_moment(M, ic, inp.right_offset, inp.mid_weights,
                                      inp.right_weights, inp.half)
            am = abs(m_mid)
            M_max, x_M_max, t_peak = new_peak(am, x_load, t, M_max, x_M_max, t_peak)
            if not elastic:
                cand = rupture_candidate(cand, am, abs(m_mid_prev), mr[ic - 1], x_load)
            m_mid_prev = m_mid
        rupt = cand.found

        vb_new = v_b - h * F / m_b
        vb_sync = 0.5 * (v_b + vb_new)
        v_b = vb_new
        W_ext = E_in - 0.5 * m_b * vb_sync * vb_sync
        resid = residual(W_ext, W_bend, W_shear, W_cont, ke_stem, W_damp,
                         W_supp + E_shift, E_in)
        if resid > resid_max:
            resid_max = resid

        # ---- bookkeeping, up to the rupture instant when the stem broke in this step:
        # the state there is interpolated linearly over the step (fraction `frac`)
        frac = 1.0
        F_b = F
        alpha_b = alpha
        w_b = w_ic
        vb_b = vb_sync
        if rupt:
            frac = rupture_fraction(cand, n)
            F_b = lerp(F_prev, F, frac)
            alpha_b = lerp(alpha_prev, alpha, frac)
            w_b = lerp(w_prev_ic, w_ic, frac)
            vb_b = lerp(vb_sync_prev, vb_sync, frac)
        Ff = scale * F_b
        if Ff > F_max:
            F_max = Ff
        if alpha_b > alpha_max:
            alpha_max = alpha_b
        if w_b > w_max:
            w_max = w_b
            t_peak = t
        if in_contact or ended:
            c_imp += 0.5 * frac * h * (F_prev + F_b) * scale
            if Ff > c_fpk:
                c_fpk = Ff
            if alpha_b > c_apk:
                c_apk = alpha_b
            if n_c == 1:
                frac_e = 0.5 * m_b * vb_b * vb_b / E_in
                if frac_e < eb_min1:
                    eb_min1 = frac_e
                    t_eb_min1 = t - h + frac * h if rupt else t
        if ended:
            t_last_end = t_cross
            close_record(contacts, n_c - 1, t_cross, c_imp, c_fpk, c_apk, vb_sync, vmid_sync,
                         scale * W_damp, scale * W_cont)

        if inp.rec_every > 0 and n % inp.rec_every == 0 and n_rec < max_rec:
            write_series_row(series[n_rec], t, scale, F, alpha, y_b, vb_sync, w_ic, vmid_sync,
                             M[ic - 1] if ic > 0 else 0.0, W_ext, W_bend, W_shear, W_cont,
                             ke_stem, W_damp, resid, W_supp)
            n_rec += 1

        # ---- stop rule
        if not (math.isfinite(resid) and math.isfinite(y_b) and math.isfinite(w_ic)) \
                or resid > inp.residual_limit:
            status = Y.STATUS_UNSTABLE
            v_out = vb_sync
            break

        if ended or rupt or (n == n_steps and in_contact):
            e_rec = recoverable_energy(M, s_prev, yielded, ke, ku, ks, elastic)
            if rupt:
                snap = Energies(E_in - 0.5 * m_b * vb_b * vb_b, lerp(prev.W_bend, W_bend, frac),
                                lerp(prev.W_shear, W_shear, frac),
                                lerp(prev.W_cont, W_cont, frac),
                                lerp(prev.dEk_stem, ke_stem, frac),
                                lerp(prev.W_damp, W_damp, frac), e_rec,
                                lerp(prev.W_supp, W_supp, frac))
            else:
                snap = Energies(W_ext, W_bend, W_shear, W_cont, ke_stem, W_damp, e_rec, W_supp)

        if rupt:
            t_rupt = t - h + frac * h if n > 0 else t
            v_out = vb_b
            M_max = cand.mr
            x_M_max = cand.x
            x_rupt = cand.x
            status = Y.STATUS_RUPTURED
            rupt_contact = 0
            if in_contact:
                rupt_contact = n_c
                close_record(contacts, n_c - 1, t_rupt, c_imp, c_fpk, c_apk, v_out, vmid_sync,
                             snap.W_damp * scale, snap.W_cont * scale)
                t_last_end = t_rupt
            t = t_rupt
            break

        if (not in_contact) and n_c > 0 and vb_sync <= 0.0 and \
                (n % CHECK_EVERY == 0 or n == n_steps):
            holds, settled, cut_now = block_gone(inp, M, phi_prev, s_prev, l, ks, k_soft,
                                                 th_rest, n, t, y_b, ke_stem, E_stored, n_c,
                                                 t_peak, t_last_end, icr, x_load, L_total)
            if holds:
                if math.isnan(t_stop_rule) and settled:
                    t_stop_rule = t
                # at t_max the block's escape alone decides: the outputs are those of [0, t_max]
                if (inp.early_stop and settled) or n == n_steps or cut_now:
                    status = Y.STATUS_OK
                    v_out = vb_sync
                    cut = 1.0 if cut_now and n != n_steps else 0.0
                    if cut == 0.0:
                        break

        if n == n_steps:
            status = Y.STATUS_UNRESOLVED
            v_out = vb_sync
            break

        # ---- drift: x_{n+1} = x_n + h v_{n+1/2}
        drift(w, th, vw, vth, h, nr)
        y_b += h * v_b
        alpha_prev = alpha
        F_prev = F
        vb_sync_prev = vb_sync
        w_prev_ic = w_b
        prev = Energies(0.0, W_bend, W_shear, W_cont, ke_stem, W_damp, 0.0, W_supp)
        if cut > 0.0:
            # a cut run stops after its drift: the state it hands on (Carry) is that of
            # the start of step n + 1, from where another run may go on
            n += 1
            break

    if status != Y.STATUS_RUPTURED and in_contact:
        t_last_end = t

    out[Y.O_STATUS] = status
    out[Y.O_STEPS] = steps
    out[Y.O_T_END] = t
    out[Y.O_V_OUT] = v_out
    out[Y.O_F_MAX] = F_max
    out[Y.O_ALPHA_MAX] = alpha_max
    out[Y.O_M_MAX] = M_max
    out[Y.O_X_M_MAX] = x_M_max
    out[Y.O_W_MAX] = w_max
    out[Y.O_T_C] = t_last_end
    out[Y.O_N_CONTACTS] = n_c
    out[Y.O_RESID_MAX] = resid_max
    out[Y.O_T_RUPT] = t_rupt
    out[Y.O_X_RUPT] = x_rupt
    out[Y.O_RUPT_CONTACT] = rupt_contact
    out[Y.O_E_IN] = scale * E_in
    out[Y.O_W_EXT] = scale * snap.W_ext
    out[Y.O_W_BEND] = scale * snap.W_bend
    out[Y.O_W_SHEAR] = scale * snap.W_shear
    out[Y.O_W_CONT] = scale * snap.W_cont
    out[Y.O_DEK_STEM] = scale * snap.dEk_stem
    out[Y.O_W_DAMP] = scale * snap.W_damp
    out[Y.O_E_REC] = scale * snap.E_rec
    out[Y.O_T_EB_MIN1] = t_eb_min1
    out[Y.O_EB_MIN1] = eb_min1 if math.isfinite(eb_min1) else math.nan
    out[Y.O_T_STOP_RULE] = t_stop_rule
    out[Y.O_W_SUPP] = scale * snap.W_supp
    out[Y.O_CUT] = cut
    return n_rec, Y.Carry(t_origin, n, y_b, v_b, vb_sync, vb_sync_prev, vmid_sync,
                          alpha_prev, F_prev, in_contact, alpha_m, F_m, m_mid_prev, w_prev_ic,
                          W_bend, W_shear, W_cont, W_damp, W_dashpot, E_shift, ke_stem,
                          resid_max, n_c, c_imp, c_fpk, c_apk, t_last_end, F_max, alpha_max,
                          M_max, x_M_max, w_max, t_peak, t_eb_min1, eb_min1, t_stop_rule,
                          prev, snap)
