"""What the numba loop takes and gives: the layout of its plain arrays, and its scalar inputs.

The loop takes float64 arrays and one namedtuple of scalars (no other Python objects);
the module-level integers below, constants to numba, name the arrays' rows and slots.
Each layout has one writer and one reader: ``scene.py`` packs the inputs, ``integrate.py``
fills the outputs, ``result.py`` unpacks them.
"""
from collections import namedtuple

# --- connection properties: conn[row, a], a = 0 .. n_conn-1 (connection a joins nodes a, a+1)
C_L = 0        # length l between the two nodes [m]
C_KS = 1       # shear stiffness kappa G A / l [N/m]
C_KE = 2       # elastic bending stiffness MOE I / l [N m/rad]
C_KNL = 3      # envelope bending stiffness E_NL I / l [N m/rad]
C_KU = 4       # unloading bending stiffness E_Unld I / l [N m/rad]
C_ME = 5       # elastic-limit moment M_Elast [N m]
C_MR = 6       # rupture moment M_Rupt [N m]
C_CD = 7       # damping coefficient beta k_Elast [N m s/rad]
C_X = 8        # position of the connection's centre from the left support [m]
N_CONN_ROWS = 9

# --- node properties: node[row, i]
N_M = 0        # translational mass [kg] (the model's share: halved at ends and, in the half model, at mid-span)
N_INVM = 1     # 1 / mass, 0 where w is held (supports) [1/kg]
N_J = 2        # rotary inertia [kg m2]
N_X = 3        # position from the left support [m]
N_NODE_ROWS = 4

# --- scalar inputs: one LoopInputs (a namedtuple: numba reads its fields by name, each
# with its own type, so flags are booleans and counts integers)
LoopInputs = namedtuple("LoopInputs", (
    "dt",             # time step [s]
    "n_steps",        # steps allowed (t_max / dt) [int]
    "m_b",            # block mass carried by the model [kg] (half of it in the half model)
    "k_c",            # contact stiffness carried by the model [N m^-1.5]
    "v_in",           # impact velocity [m/s]
    "crook",          # Crook unloading (else elastic Hertz)
    "keep_memory",    # contact memory kept across contacts (else reset at each contact)
    "elastic",        # elastic bending (no threshold, no rupture)
    "centred_damping",  # centred (implicit) damping force (else lagged, explicit)
    "implicit_bending",  # the bending moments of the rotation kick on the trapezoidal rule
    #                      (motion.rotation_system; else explicit)
    "implicit_stem",  # the whole stem's kick as one solve (implicit_stem.py)
    "half",           # half model: the last node is mid-span with its rotation held
    "early_stop",     # stop once the block has left for good and the stem has settled
    "settle_time",    # settle time after the last new maximum [s]
    "flex_soft",      # load-point flexibility of the model with the softest bending slope [m/N]
    "residual_limit",  # largest accepted energy-balance residual [1]
    "scale",          # model -> full-stem factor for forces and energies (2 in the half model)
    "rec_every",      # record the series every this many steps (0: no series) [int]
    "ic",             # the contact node (mid-span; off-centre: the node left of the load) [int]
    "xi",             # load point between node ic and ic + 1: x = x_ic + xi l, xi in [0, 1)
    "mid_estimate",   # include the extrapolated load-point moment in M_max and the rupture test
    "mid_weights",    # (w1, w2, w3): M_load = sum_k w_k M(k-th connection left of the load)
    "right_offset",   # the right-hand extrapolation starts at connection ic + this [int]
    "right_weights",  # its weights (the centred hit: the left ones)
    "support_kind",   # supports.KIND_* [int]
    "k_support",      # [N/m]
    "c_support",      # [N s/m]
    "s_support",      # [m]
    "cut_at",         # >= 1: end the run once the block has left for good after at least
    #                   this many contacts, without following the free stem until it
    #                   settles (error control's runs that are never reported); 0: never [int]
))

# --- the loop's running state between two steps, scalars only (its arrays are the
# connections' ``Links`` and the nodes' ``Nodes``): what a run starts from (``rest`` in
# integrate.py: the stem at rest, the block arriving) and what it hands on when it stops,
# so that another run can go on from there (free_stem.py: the free stem on a coarser chain)
Carry = namedtuple("Carry", (
    "t_origin",       # t = t_origin + n dt [s]
    "n_first",        # the first step's n [int]
    "y_b",            # block displacement at t_n [m]
    "v_b",            # block velocity v_{n-1/2} [m/s]
    "vb_sync",        # ... centred at t_n
    "vb_sync_prev",   # ... a step before
    "vmid_sync",      # velocity under the block, centred [m/s]
    "alpha_prev",     # indentation a step before [m]
    "F_prev",         # contact force a step before [N]
    "in_contact",     # a contact is on
    "alpha_m",        # contact memory: largest indentation [m] and its force [N]
    "F_m",
    "m_mid_prev",     # load-point moment a step before [N m]
    "w_prev_ic",      # load-point displacement a step before [m]
    "W_bend",         # running sums of the works [J]
    "W_shear",
    "W_cont",
    "W_damp",
    "W_dashpot",
    "E_shift",        # energy the state lost or gained when handed to another chain [J]
    "ke_stem",        # stem kinetic energy at t_n [J]
    "resid_max",      # largest energy-balance residual so far [1]
    "n_c",            # contacts so far [int]
    "c_imp",          # the open contact's impulse [N s], peak force [N], indentation [m]
    "c_fpk",
    "c_apk",
    "t_last_end",     # end of the last contact [s]
    "F_max",          # extremes so far (out[O_*])
    "alpha_max",
    "M_max",
    "x_M_max",
    "w_max",
    "t_peak",
    "t_eb_min1",
    "eb_min1",
    "t_stop_rule",
    "prev",           # energy.Energies a step before
    "snap",           # energy.Energies at the end of the last contact
))

# --- scalar outputs: out[slot]; forces and energies are full-stem values
O_STATUS = 0         # status code (STATUS_*)
O_STEPS = 1          # steps taken
O_T_END = 2          # simulated time at the stop [s]
O_V_OUT = 3          # block velocity after the last contact, or at rupture [m/s]
O_F_MAX = 4          # largest contact force [N]
O_ALPHA_MAX = 5      # largest indentation [m]
O_M_MAX = 6          # largest |M| over connections and time [N m]
O_X_M_MAX = 7        # where it occurred, from the left support [m]
O_W_MAX = 8          # largest mid-span deflection in the impact direction [m]
O_T_C = 9            # end of the last contact (first touch is t = 0) [s]
O_N_CONTACTS = 10    # number of contacts
O_RESID_MAX = 11     # largest energy-balance residual over the run [1]
O_T_RUPT = 12        # rupture instant [s] (nan if none)
O_X_RUPT = 13        # ruptured connection's centre [m] (nan if none)
O_RUPT_CONTACT = 14  # 1-based contact during which the stem broke (0: between contacts, -1: no rupture)
O_E_IN = 15          # impact energy 1/2 m_b v_in^2 [J]
O_W_EXT = 16         # energies at the end of the last contact (or at rupture) [J]
O_W_BEND = 17
O_W_SHEAR = 18
O_W_CONT = 19
O_DEK_STEM = 20
O_W_DAMP = 21
O_E_REC = 22         # recoverable strain energy then (bending + shear) [J]
O_T_EB_MIN1 = 23     # instant of the block's least kinetic energy during the first contact [s]
O_EB_MIN1 = 24       # that kinetic energy / E_in [1]
O_T_STOP_RULE = 25   # instant the stop rule first held (nan if never) [s]
O_W_SUPP = 26        # work of the supports at the end of the last contact (stored + dissipated) [J]
O_CUT = 27           # 1: ended by IN_CUT before the free stem settled (M_max, w_mid_max, the
#                      zone are those of [0, t_end] only); 0: ended as usual
N_OUT = 28

# --- per-contact records: contacts[k, field]
K_START = 0          # start [s]
K_END = 1            # end [s] (nan while open at rupture or t_max)
K_IMPULSE = 2        # integral of F dt [N s]
K_F_PEAK = 3         # peak force [N]
K_ALPHA_PEAK = 4     # peak indentation [m]
K_VB_END = 5         # block velocity at the end [m/s]
K_VMID_END = 6       # mid-span velocity at the end [m/s]
K_WDAMP_START = 7    # W_Damp at the start [J] (damping between contacts: start k+1 - end k)
K_WDAMP_END = 8      # W_Damp at the end [J]
K_WCONT_END = 9      # W_Cont at the end [J] (what the contacts have dissipated so far)
N_CONTACT_FIELDS = 10

# --- time series columns: series[k, column]
S_T = 0              # time [s]
S_F = 1              # contact force [N]
S_ALPHA = 2          # indentation [m]
S_YB = 3             # block displacement [m]
S_VB = 4             # block velocity [m/s]
S_WMID = 5           # mid-span displacement [m]
S_VMID = 6           # mid-span velocity [m/s]
S_MMID = 7           # moment of the connection next to mid-span [N m]
S_W_EXT = 8          # energies [J]
S_W_BEND = 9
S_W_SHEAR = 10
S_W_CONT = 11
S_DEK_STEM = 12
S_W_DAMP = 13
S_RESID = 14         # energy-balance residual [1]
S_W_SUPP = 15        # work of the supports (stored + dissipated) [J]
N_SERIES = 16

# --- status codes of the kernel
STATUS_OK = 0
STATUS_RUPTURED = 1
STATUS_UNRESOLVED = 2
STATUS_UNSTABLE = 3
KERNEL_STATUSES = ("ok", "ruptured", "unresolved", "unstable")
