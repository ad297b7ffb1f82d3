"""The block-stem contact: Hertz loading with Crook unloading (docs/model.md section 4 (the contact)), the
contact's start and end within a step, and its per-contact record (layout.K_*)."""
import math

from . import layout as Y
from .jit import kernel_njit, phase_njit

#: t_c v_in / alpha_m of an elastic Hertz impact on a rigid body:
#: 2 int_0^1 dx / sqrt(1 - x^2.5) = 2 (2/5) Gamma(2/5) Gamma(1/2) / Gamma(9/10)
HERTZ_TIME = 2.0 * 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)


def hertz_contact_time(k_c: float, m_b: float, v_in: float) -> float:
    """Duration [s] of an elastic Hertz impact of a block of mass ``m_b`` [kg] at ``v_in``
    [m/s] on a rigid body, contact stiffness ``k_c`` [N m^-1.5]: HERTZ_TIME alpha_m / v_in,
    alpha_m = (5 m_b v_in^2 / (4 k_c))^(2/5).  A compliant stem only lengthens the
    contact, so this is a lower bound of it."""
    alpha_m = (1.25 * m_b * v_in * v_in / k_c) ** 0.4
    return HERTZ_TIME * alpha_m / v_in


@kernel_njit
def contact_force(alpha, alpha_m, F_m, k_c, crook):
    """Force [N] for indentation ``alpha`` [m] with loading stiffness ``k_c`` [N m^-1.5].

    ``alpha_m``, ``F_m`` are the largest indentation and its force so far (the memory);
    returns ``(F, alpha_m, F_m)``.  Loading (a new maximum) follows F = k_c alpha^1.5;
    below the maximum the force follows F_m (alpha/alpha_m)^2.5 (``crook``) or the
    loading curve again (elastic Hertz).  The contact never pulls.
    """
    if alpha <= 0.0:
        return 0.0, alpha_m, F_m
    if alpha >= alpha_m:
        F = k_c * alpha * math.sqrt(alpha)
        return F, alpha, F
    if crook:
        r = alpha / alpha_m
        return F_m * r * r * math.sqrt(r), alpha_m, F_m
    return k_c * alpha * math.sqrt(alpha), alpha_m, F_m


def contact_modulus(E_R1: float, nu_1: float, E_R2: float, nu_2: float) -> float:
    """E_R [Pa] of the contact law: 1/E_R = (1 - nu_1^2)/E_R1 + (1 - nu_2^2)/E_R2 (plain
    Python: used when building a scene, and by the analysis to read a cube's options)."""
    return 1.0 / ((1.0 - nu_1 ** 2) / E_R1 + (1.0 - nu_2 ** 2) / E_R2)


@phase_njit
def contact_step(n, t, h, alpha, alpha_prev, in_contact, alpha_m, F_m, k_c, crook, keep):
    """The contact at x_n from the indentation ``alpha`` [m] (``alpha_prev`` a step before).

    Returns (F, in_contact, started, ended, t_cross, alpha_m, F_m): the force [N], whether a
    contact is on, has just started or just ended at this step, the touch or release
    instant [s] by linear interpolation of alpha over the step, and the contact memory
    (reset at each new contact unless ``keep``)."""
    started = False
    ended = False
    t_cross = 0.0
    if alpha > 0.0:
        if not in_contact:
            in_contact = True
            started = True
            if not keep:
                alpha_m = 0.0
                F_m = 0.0
            t_cross = t - h * alpha / (alpha - alpha_prev) if n > 0 else t
        F, alpha_m, F_m = contact_force(alpha, alpha_m, F_m, k_c, crook)
    else:
        F = 0.0
        if in_contact:
            in_contact = False
            ended = True
            t_cross = t - h * alpha / (alpha - alpha_prev)
    return F, in_contact, started, ended, t_cross, alpha_m, F_m


@phase_njit
def open_record(contacts, k, t_start, W_damp_start):
    """Start the record of contact ``k`` (0-based; beyond the stored rows only counted)."""
    if k < contacts.shape[0]:
        contacts[k, Y.K_START] = t_start
        contacts[k, Y.K_END] = math.nan
        contacts[k, Y.K_WDAMP_START] = W_damp_start


@phase_njit
def close_record(contacts, k, t_end, impulse, f_peak, alpha_peak, v_b, v_mid, W_damp_end,
                 W_cont_end):
    """End the record of contact ``k``: at its release, or at the rupture during it.
    Forces and energies are full-stem values [N s, N, J]."""
    if k < contacts.shape[0]:
        contacts[k, Y.K_END] = t_end
        contacts[k, Y.K_IMPULSE] = impulse
        contacts[k, Y.K_F_PEAK] = f_peak
        contacts[k, Y.K_ALPHA_PEAK] = alpha_peak
        contacts[k, Y.K_VB_END] = v_b
        contacts[k, Y.K_VMID_END] = v_mid
        contacts[k, Y.K_WDAMP_END] = W_damp_end
        contacts[k, Y.K_WCONT_END] = W_cont_end
