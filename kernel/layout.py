"""Index layout of the plain arrays passed in and out of the numba loop.

The loop takes and returns float64 arrays only (no Python objects); these module-level
integers, constants to numba, name their rows and slots.  Each layout is used by exactly
one writer and one reader: ``scene.py`` packs the inputs, ``integrate.py`` fills the
outputs, ``result.py`` unpacks them.
"""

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

# --- scalar inputs: sc[slot]
IN_DT = 0            # time step [s]
IN_NSTEPS = 1        # steps allowed (t_max / dt)
IN_MB = 2            # block mass carried by the model [kg] (half of it in the half model)
IN_KC = 3            # contact stiffness carried by the model [N m^-1.5]
IN_VIN = 4           # impact velocity [m/s]
IN_CROOK = 5         # 1: Crook unloading, 0: elastic Hertz
IN_KEEP = 6          # 1: contact memory kept across contacts, 0: reset at each contact
IN_ELASTIC = 7       # 1: elastic bending (no threshold, no rupture)
IN_IMPLICIT = 8      # 1: centred (implicit) damping force, 0: lagged (explicit)
IN_HALF = 9          # 1: half model, the last node is mid-span with its rotation held
IN_EARLY = 10        # 1: stop once the block has left for good
IN_SETTLE = 11       # settle time after the last new maximum [s]
IN_FLEX = 12         # mid-span flexibility of the model with the softest bending slope [m/N]
IN_RESID = 13        # residual limit [1]
IN_SCALE = 14        # model -> full-stem factor for forces and energies (2 in the half model)
IN_REC_EVERY = 15    # record the series every this many steps (0: no series)
IN_IC = 16           # index of the contact node (mid-span; off-centre: the node left of the load)
IN_MID_EST = 17      # 1: include the extrapolated mid-span moment in M_max and the rupture test
IN_MW1 = 18          # M_mid = sum_k IN_MWk * M(k-th connection from the load), each side
IN_MW2 = 19
IN_MW3 = 20
IN_SUPP_KIND = 21    # supports.KIND_*: 0 pinned, 1 spring, 2 cable
IN_KSUP = 22         # k_support [N/m]
IN_CSUP = 23         # c_support [N s/m]
IN_SSUP = 24         # s_support [m]
IN_XI = 25           # load point between contact node ic and ic + 1: x = x_ic + xi l, xi in [0, 1)
IN_JR_OFF = 26       # the right-hand moment extrapolation starts at connection ic + this
IN_MWR1 = 27         # its weights (the centred hit: the left ones, IN_MW*)
IN_MWR2 = 28
IN_MWR3 = 29
IN_CUT = 30          # >= 1: end the run once the block has left for good after at least this
#                      many contacts, without following the free stem until it settles
#                      (error control's runs that are never reported); 0: never
N_IN = 31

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
