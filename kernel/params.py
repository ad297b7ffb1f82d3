"""Model parameters: one frozen, validated description of the physics and numerics.

Every field is a named option (``--set NAME=VALUE`` on the command line, the ``[model]``
table of a grid file) with the default of ``docs/model.md``; units are SI.  The instance is
built once, validated in ``__post_init__`` and passed down unchanged; nothing re-parses
options elsewhere.  ``option_table()`` describes the options for ``--help`` and for the
attributes written into every output.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .support_kinds import KINDS as SUPPORT_KINDS
from .support_kinds import OPTIONS as SUPPORT_OPTIONS
from .support_kinds import USES as SUPPORT_USES

DP_TOLERANCE_DEFAULT = 2e-3   # see docs/accuracy.md: the largest tolerance meeting
#                               the targets on both samples and, against runs at 2N, the grid
N_MAX_DEFAULT = 641
N_MULTI_DEFAULT = 321          # the held-out check (docs/accuracy.md): at 161
#                               yielded multi-contact impacts still move by 2e-3 a level
N_DEFAULT = 81                # the single run of dp_tolerance=off


class ParameterError(ValueError):
    """An option or input value that is unknown, malformed or out of physical range."""


def _opt(default: Any, unit: str, doc: str, choices: tuple[str, ...] = (),
         off: Any = None) -> Any:
    """``off``: the value the word 'off' stands for on the command line (None: no 'off')."""
    return field(default=default, metadata={"unit": unit, "doc": doc, "choices": choices,
                                            "off": off})


@dataclass(frozen=True)
class ModelParams:
    """Physics and numerics of one impact simulation (SI units)."""

    # --- stem material (docs/model.md section 5 (parameters), the study's calibration with explicit contact)
    MOE: float = _opt(9.2e9, "Pa", "longitudinal modulus of elasticity (elastic bending slope)")
    E_NL: float = _opt(2.377e9, "Pa", "modulus of the post-elastic bending envelope")
    E_Unld: float = _opt(6.984e9, "Pa", "modulus of bending unloading/reloading inside the envelope")
    sigma_Elast: float = _opt(46.1e6, "Pa", "elastic-limit bending stress")
    sigma_Rupt: float = _opt(72.7e6, "Pa", "rupture bending stress (modulus of rupture)")
    beta: float = _opt(4.1e-4, "s", "bending damping coefficient: M_damp = beta k_Elast dphi/dt")
    nu: float = _opt(0.3, "1", "Poisson's ratio of the stem (shear modulus G = MOE/(2(1+nu)))")
    kappa: float = _opt(0.9, "1", "shear coefficient of the section (large = shear-rigid chain)")
    rho_t: float = _opt(1200.0, "kg m-3", "stem density")
    L: float = _opt(10.0, "m", "stem length between the supports")
    # --- block and contact (docs/model.md section 4 (the contact))
    rho_b: float = _opt(2800.0, "kg m-3", "block density")
    E_R1: float = _opt(210e9, "Pa", "contact modulus of the block")
    nu_1: float = _opt(0.3, "1", "Poisson's ratio of the block")
    E_R2: float = _opt(160e6, "Pa", "radial contact modulus of fresh wood")
    nu_2: float = _opt(0.3, "1", "Poisson's ratio of wood in the contact law")
    contact_memory: str = _opt(
        "reset", "", "Crook memory across separate contacts: reset = alpha_m, F_m restart at "
        "each new contact (YADE re-creates the interaction); keep = memory for the whole impact",
        ("reset", "keep"))
    contact_unloading: str = _opt(
        "crook", "", "unloading law: crook = F_m (alpha/alpha_m)^2.5; hertz = elastic, along "
        "the loading curve (verification against elastic references)", ("crook", "hertz"))
    bending: str = _opt(
        "multilinear", "", "bending law: multilinear = docs/model.md section 3 (the bending law) with rupture; "
        "elastic = slope k_Elast, no threshold, no rupture", ("multilinear", "elastic"))
    # --- discretization and numerics (docs/model.md section 6 (time integration and stopping))
    N: int = _opt(N_DEFAULT, "1", "nodes of the full chain (odd: one node at mid-span); with "
                  "dp_tolerance > 0 the first resolution tried, with companion runs at half and "
                  "(when N - 1 is a multiple of 8) a quarter of the segments, so N - 1 must be "
                  "a multiple of 4; with dp_tolerance = 0 the only one")
    dp_tolerance: float = _opt(
        DP_TOLERANCE_DEFAULT, "1", "error control: largest accepted estimate of the absolute "
        "discretization error of dp_norm (dp_norm_error, from the runs at N and at half and "
        "a quarter of the segments: kernel/refine.py); a case above it is rerun with twice "
        "the segments until it meets it or N would exceed N_max; 0 or 'off' = one run at N, "
        "no estimate",
        off=0.0)
    N_max: int = _opt(N_MAX_DEFAULT, "1", "error control: most nodes a case may be refined "
                      "to (the levels are (N - 1) 2^k + 1 <= N_max)")
    N_multi: int = _opt(N_MULTI_DEFAULT, "1", "error control: least N at which the estimate "
                        "of a case with two or more contacts is accepted (below it their "
                        "later contacts are not yet in the asymptotic range: levels can agree "
                        "by accident, and at 161 yielded ones still swing by 2e-3 from level to level: "
                        "benchmarks/results/speed_vs_error_holdout.md); 0 = no such rule")
    symmetry: str = _opt(
        "auto", "", "auto = the symmetric half chain when the scene is symmetric (centred "
        "hit; both supports are always equal), else the full chain (recorded as given, with "
        "the chain run, half or full, beside it as 'chain'); half = half chain (tests show "
        "it equals the full chain; refused for an off-centre hit); full = the whole chain", ("auto", "half", "full"))
    damping: str = _opt(
        "implicit", "", "time treatment of the bending damping: implicit = centred "
        "(Crank-Nicolson) damping force, stable at the undamped step; explicit = lagged "
        "damping force, needs a step about 20x smaller at N = 81 (and stepping = explicit)",
        ("implicit", "explicit"))
    # the default: the time-against-error front on three samples
    # (benchmarks/results/discretization_front.md; docs/model.md section 12)
    stepping: str = _opt(
        "implicit", "", "time stepping of the stem: explicit = leapfrog on every force "
        "(docs/model.md section 6; the step bounded by the stiffest bending slope); "
        "implicit_bending = the bending moments in the rotation equations on the average-"
        "acceleration (trapezoidal) rule with each connection's stiffest slope, the rest "
        "leapfrog: the step is bounded by shear, contact and supports only; implicit = the "
        "stem's shear and bending on that rule, one block-tridiagonal solve per step "
        "(kernel/implicit_stem.py), the contact and the supports' springs explicit: the step "
        "is step_factor times the shear-bounded one, within the contact's and the springs' "
        "stability limit.  Both implicit choices need damping = implicit",
        ("explicit", "implicit_bending", "implicit"))
    step_factor: float = _opt(
        3.0, "1", "stepping = implicit: the step as a multiple of the stable step of the "
        "chain's shear alone (the explicit limit without bending; it scales with the segment "
        "length, so error control's levels coarsen the step with the chain and its estimate "
        "holds the time error too), capped by contact_steps and at the contact's and the "
        "supports' stability limit")
    contact_steps: float = _opt(
        40.0, "1", "stepping = implicit: least steps in the Hertz contact duration of the "
        "block on a rigid stem (a lower bound of the contact's) at N = 81, in proportion "
        "at other N (the step stays proportional to the segment length); it binds for "
        "light or fast blocks, whose short contact the shear-scaled step would not resolve")
    moment_estimate: str = _opt(
        "midspan", "", "where |M| is checked against M_Elast and M_Rupt: connections = at the "
        "connection centres only (half a segment from the load, so M_max converges at first "
        "order); midspan = also at the mid-span node, extrapolated (quadratic) from the three "
        "connections nearest the load on each side", ("midspan", "connections"))
    dt_safety: float = _opt(
        0.9, "1", "time step as a fraction of the stability limit derived from the stiffest "
        "connection, node and contact tangent stiffness")
    t_max: float = _opt(2.0, "s", "cap on simulated time; a case still undecided is 'unresolved'")
    early_stop: bool = _opt(
        True, "", "stop once the block has left for good (false: run to t_max, for checking "
        "that the stop rule changes no output)")
    settle_periods: float = _opt(
        1.0, "1", "after the last contact, keep following the free stem until no new maximum "
        "of |M| or w_mid has appeared for this many fundamental periods")
    free_stem: str = _opt(
        "settle", "", "once the block has left for good: settle = follow the free stem until "
        "it settles (settle_periods), so M_max, w_mid_max and the zone cover its free "
        "vibration too; escape = end the run then, as docs/model.md section 6 (time integration and stopping) reads (those outputs "
        "cover the impact only; on the default grid they are the same: docs/model.md)",
        ("settle", "escape"))
    spacing: str = _opt(
        "uniform", "", "where the chain's nodes go: uniform = N nodes at spacing L/(N-1); "
        "graded = that spacing in a band of grading_width around the load point, doubling "
        "from one band to the next up to grading_ratio times it (fewer nodes, the same "
        "resolution where the block acts; the levels of error control nest)",
        ("uniform", "graded"))
    # the best setting measured (benchmarks/results/discretization_front.md): coarser far
    # fields lose dp_norm accuracy that error control buys back with finer levels
    grading_width: float = _opt(
        1.0, "m", "graded chain: width of each band of equal spacing, from the load point out")
    grading_ratio: int = _opt(
        2, "1", "graded chain: largest segment length over the load point's (a power of 2)")
    free_stem_nodes: int = _opt(
        41, "1", "once the block has left for good, follow the free stem on the coarsest "
        "nested chain (the run's with half the segments, half again, ...) that keeps at "
        "least this many nodes: that phase then costs about (N / N_free)^2 less, and M_max, "
        "w_mid_max and the zone after the escape are that chain's; 0 or 'off' = the run's "
        "own chain to the end", off=0)
    residual_limit: float = _opt(
        1e-2, "1", "energy-balance residual (fraction of the impact energy) beyond which the "
        "case is declared 'unstable'")
    max_contacts: int = _opt(16, "1", "contacts stored per case (all are counted)")
    max_R_D: float = _opt(4.0, "1", "largest accepted D_b/D_t (the study drops D_b/D_t > 4)")
    # --- scenes beyond the study (docs/model.md section 10 (scenes beyond the study); the defaults are the study's scene)
    supports: str = _opt(
        "pinned", "", "how both ends are held in the impact direction: pinned = w = 0; "
        "spring = linear spring k_support and dashpot c_support; cable = tension-only tie "
        "k_support with slack s_support (free backwards and inside the slack)",
        SUPPORT_KINDS)
    k_support: float = _opt(0.0, "N m-1", "stiffness of each end's spring or tie (> 0 with "
                            "spring or cable; not given with pinned)")
    c_support: float = _opt(0.0, "N s m-1", "dashpot of each end (spring only; >= 0)")
    s_support: float = _opt(0.0, "m", "slack of each end's tie (cable only; >= 0)")
    x_impact: float = _opt(0.0, "m", "where the block hits, from the left support; 0 = "
                           "mid-span, L/2; else at least one segment (of the coarsest run "
                           "error control makes) from each support")
    # --- service life (docs/model.md section 13 (service life): a sound core inside a decayed shell; the
    #     defaults are the undecayed stem exactly)
    decay_depth: float = _opt(0.0, "m", "thickness of the decayed outer shell: bending and "
                              "shear are carried by the core D_core = D_t - 2 decay_depth "
                              "(must leave a core: refused for the case otherwise)")
    rho_decayed: float = _opt(0.0, "kg m-3", "density of the decayed shell (it keeps its "
                              "place in the mass and rotary inertia); 0 = 0.7 rho_t, an "
                              "assumption (30 % mass loss; docs/service-life.md)")
    E_R2_decayed: float = _opt(0.0, "Pa", "radial contact modulus of the decayed shell, "
                               "used in the contact law when the stem has a shell; 0 = "
                               "E_R2, an assumption (docs/service-life.md)")
    years: float = _opt(0.0, "year", "age of the structure: the shell is decay_rate x "
                        "max(0, years - decay_lag) thick (the grid's years axis sets it "
                        "per cell)")
    decay_rate: float = _opt(0.0, "m year-1", "radial decay rate, depth lost per year once "
                             "decay has started (docs/service-life.md for published values)")
    decay_lag: float = _opt(0.0, "year", "years before decay starts")

    def __post_init__(self) -> None:
        _validate(self)

    # ------------------------------------------------------------------ helpers
    def replace(self, **changes: Any) -> "ModelParams":
        """A copy with some options changed (validated again, once: error control and the
        free stem ask for the same few copies of every case's options, and validating
        them each time was a tenth of the default sweep's time)."""
        try:
            return _replaced(self, tuple(sorted(changes.items())))
        except TypeError:                       # an unhashable value: validate it anyway
            return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        """Option name -> value as given, in declaration order (``symmetry`` may be auto:
        the chain it ran is ``chain``)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @property
    def decay_d(self) -> float:
        """The decayed shell's thickness [m]: decay_depth, or decay_rate x max(0, years -
        decay_lag) (only one of the two may be given)."""
        if self.decay_depth > 0.0:
            return self.decay_depth
        return self.decay_rate * max(0.0, self.years - self.decay_lag)

    def core_diameter(self, D_t: float) -> float:
        """D_core = D_t - 2 d [m] (<= 0: no sound core left)."""
        return D_t - 2.0 * self.decay_d

    def check_core(self, D_t: float) -> None:
        """Refuse (one line) a stem of diameter ``D_t`` [m] whose decay leaves no core."""
        d = self.decay_d
        if d > 0.0 and not self.core_diameter(D_t) > 0.0:
            raise ParameterError(f"decay depth {d:.4g} m >= D_t/2 = {D_t / 2:.4g} m: no "
                                 "sound core is left (docs/model.md section 13 (service life))")

    @property
    def shell_density(self) -> float:
        """Density of the decayed shell [kg m-3] (rho_decayed; 0 means 0.7 rho_t)."""
        return self.rho_decayed if self.rho_decayed > 0.0 else 0.7 * self.rho_t

    @property
    def contact_E_R2(self) -> float:
        """The wood's radial modulus the block meets [Pa]: the shell's when decayed."""
        if self.decay_d > 0.0 and self.E_R2_decayed > 0.0:
            return self.E_R2_decayed
        return self.E_R2

    @property
    def x_load(self) -> float:
        """The load point [m] from the left support (x_impact, 0 meaning L/2)."""
        return self.x_impact if self.x_impact != 0.0 else 0.5 * self.L

    @property
    def centred(self) -> bool:
        """Whether the hit is at mid-span (the scene is then symmetric)."""
        return self.x_load == 0.5 * self.L

    @property
    def chain(self) -> str:
        """The chain run: ``half`` or ``full`` (``symmetry`` resolved for this hit)."""
        return resolve_symmetry(self.symmetry, self.x_impact, self.L)

    def free_chain_N(self, N: int) -> int:
        """Nodes of the chain the free stem of an N-node run goes on with (N itself when no
        coarser nested chain keeps ``free_stem_nodes`` nodes, or the option is off)."""
        n = N
        while self.free_stem_nodes and (n - 1) % 4 == 0 and (n - 1) // 2 + 1 >= \
                self.free_stem_nodes:
            n = (n - 1) // 2 + 1
        return n

    @property
    def half_chain(self) -> bool:
        """Whether the symmetric half chain is run."""
        return self.chain == "half"


def resolve_symmetry(symmetry: str, x_impact: float, L: float) -> str:
    """The chain (``half`` or ``full``) that option ``symmetry`` runs for a hit at
    ``x_impact`` [m] (0 meaning mid-span) on a stem of length ``L`` [m]: auto takes the
    half chain only for a centred hit (both supports are always equal)."""
    if symmetry == "auto":
        return "half" if x_impact in (0.0, 0.5 * L) else "full"
    return symmetry


@functools.lru_cache(maxsize=4096)
def _replaced(p: ModelParams, changes: tuple) -> ModelParams:
    return dataclasses.replace(p, **dict(changes))


def option_default(name: str, cls: type | None = None) -> Any:
    """The default value of option ``name`` of ``cls`` (``ModelParams`` when None): what a
    reader assumes for an option a file does not record."""
    for f in dataclasses.fields(ModelParams if cls is None else cls):
        if f.name == name:
            return f.default
    raise KeyError(name)


def _validate(p: ModelParams) -> None:
    for f in dataclasses.fields(p):
        v = getattr(p, f.name)
        choices = f.metadata["choices"]
        if choices:
            if v not in choices:
                raise ParameterError(f"{f.name}={v!r}: must be one of {', '.join(choices)}")
        elif f.type in ("float", float):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"{f.name}={v!r}: must be a finite number")
        elif f.type in ("int", int):
            if isinstance(v, bool) or not isinstance(v, int):
                raise ParameterError(f"{f.name}={v!r}: must be an integer")
        elif f.type in ("bool", bool) and not isinstance(v, bool):
            raise ParameterError(f"{f.name}={v!r}: must be true or false")

    positive = ("MOE", "E_NL", "E_Unld", "sigma_Elast", "sigma_Rupt", "rho_t", "rho_b", "L",
                "E_R1", "E_R2", "kappa", "t_max", "settle_periods", "residual_limit", "max_R_D")
    for name in positive:
        if getattr(p, name) <= 0:
            raise ParameterError(f"{name}={getattr(p, name)!r}: must be > 0")
    if p.beta < 0:
        raise ParameterError(f"beta={p.beta!r}: must be >= 0 (0 switches damping off)")
    for name in ("nu", "nu_1", "nu_2"):
        v = getattr(p, name)
        if not -1.0 < v < 0.5:
            raise ParameterError(f"{name}={v!r}: a Poisson's ratio must lie in (-1, 0.5)")
    if p.E_NL > p.MOE:
        raise ParameterError(f"E_NL={p.E_NL!r} > MOE={p.MOE!r}: the post-elastic slope cannot "
                             "exceed the elastic one")
    if p.E_NL > p.E_Unld:
        raise ParameterError(f"E_NL={p.E_NL!r} > E_Unld={p.E_Unld!r}: unloading inside the "
                             "envelope must be stiffer than the envelope")
    if p.sigma_Rupt <= p.sigma_Elast:
        raise ParameterError(f"sigma_Rupt={p.sigma_Rupt!r} <= sigma_Elast={p.sigma_Elast!r}: "
                             "rupture must lie beyond the elastic limit")
    if p.spacing == "graded":
        r = p.grading_ratio
        if r < 1 or r & (r - 1):
            raise ParameterError(f"grading_ratio={r!r}: must be a power of 2 (1, 2, 4, ...) so "
                                 "that every coarse segment holds whole fine ones")
        if not p.grading_width > 0:
            raise ParameterError(f"grading_width={p.grading_width!r}: must be > 0")
    if p.stepping != "explicit" and p.damping != "implicit":
        raise ParameterError(f"stepping={p.stepping} with damping=explicit: the implicit "
                             "terms are solved with the centred damping (use damping=implicit, "
                             "or stepping=explicit)")
    if not p.step_factor > 0:
        raise ParameterError(f"step_factor={p.step_factor!r}: must be > 0")
    if not p.contact_steps > 0:
        raise ParameterError(f"contact_steps={p.contact_steps!r}: must be > 0")
    for name in ("step_factor", "contact_steps"):
        if p.stepping != "implicit" and getattr(p, name) != option_default(name):
            raise ParameterError(f"{name}={getattr(p, name)!r} with stepping={p.stepping}: it "
                                 "sets the step of stepping=implicit only")
    if p.N < 3 or p.N % 2 == 0:
        raise ParameterError(f"N={p.N!r}: must be an odd integer >= 3 (a node at mid-span)")
    if p.free_stem_nodes and p.free_stem_nodes < 5:
        raise ParameterError(f"free_stem_nodes={p.free_stem_nodes!r}: must be >= 5 (four "
                             "segments), or 0 (off)")
    if p.N > 20001:
        raise ParameterError(f"N={p.N!r}: more than 20001 nodes is not supported")
    if p.dp_tolerance < 0:
        raise ParameterError(f"dp_tolerance={p.dp_tolerance!r}: must be >= 0 (0 = off)")
    if p.dp_tolerance > 0:
        if (p.N - 1) % 4 or p.N < 5:
            raise ParameterError(f"N={p.N!r}: with dp_tolerance > 0, N - 1 must be a multiple "
                                 "of 4 (the companion run has (N - 1)/2 + 1 nodes, with a node "
                                 "at mid-span)")
        if p.N_max < p.N:
            raise ParameterError(f"N_max={p.N_max!r} < N={p.N!r}: the refinement starts at N")
        if p.N_multi < 0:
            raise ParameterError(f"N_multi={p.N_multi!r}: must be >= 0 (0 = no rule)")
        if p.N_max > 20001:
            raise ParameterError(f"N_max={p.N_max!r}: more than 20001 nodes is not supported")
    if not 0.0 < p.dt_safety <= 1.0:
        raise ParameterError(f"dt_safety={p.dt_safety!r}: must lie in (0, 1]")
    if p.max_contacts < 1:
        raise ParameterError(f"max_contacts={p.max_contacts!r}: must be >= 1")
    _validate_supports(p)
    _validate_load_point(p)
    _validate_decay(p)


def _validate_decay(p: ModelParams) -> None:
    for name in ("decay_depth", "rho_decayed", "E_R2_decayed", "years", "decay_rate",
                 "decay_lag"):
        if getattr(p, name) < 0:
            raise ParameterError(f"{name}={getattr(p, name)!r}: must be >= 0")
    if p.decay_depth > 0 and p.decay_rate > 0:
        raise ParameterError("decay_depth and decay_rate both given: the shell is either "
                             "decay_depth or decay_rate x max(0, years - decay_lag), not both")


def _validate_load_point(p: ModelParams) -> None:
    # the coarsest chain a case runs on: error control's companions at half and (when
    # N - 1 is a multiple of 8) a quarter of the segments
    segments = p.N - 1
    if p.dp_tolerance > 0:
        segments //= 4 if (p.N - 1) % 8 == 0 else 2
    l = p.L / segments
    x = p.x_load
    if not l * (1.0 - 1e-12) <= x <= (p.L - l) * (1.0 + 1e-12):
        raise ParameterError(f"x_impact={p.x_impact!r}: must lie at least one segment "
                             f"({l:.4g} m) from each support, in [{l:.4g}, {p.L - l:.4g}] m "
                             "(0 = mid-span)")
    if p.symmetry == "half" and not p.centred:
        raise ParameterError(f"symmetry=half with x_impact={p.x_impact!r}: the half chain "
                             "needs a centred hit (use auto or full)")


def _validate_supports(p: ModelParams) -> None:
    if p.supports not in SUPPORT_USES:     # the choices check above already refuses it
        raise ParameterError(f"supports={p.supports!r}: must be one of "
                             f"{', '.join(SUPPORT_KINDS)}")
    for name in SUPPORT_OPTIONS:
        if getattr(p, name) < 0:
            raise ParameterError(f"{name}={getattr(p, name)!r}: must be >= 0")
    uses = SUPPORT_USES[p.supports]
    for name in SUPPORT_OPTIONS:
        if name not in uses and getattr(p, name) != 0:
            raise ParameterError(f"{name}={getattr(p, name)!r}: not used with "
                                 f"supports={p.supports} (leave it out)")
    if p.supports != "pinned" and not p.k_support > 0:
        raise ParameterError(f"k_support={p.k_support!r}: supports={p.supports} needs a "
                             "stiffness > 0")


def option_table(cls: type = ModelParams) -> dict[str, dict[str, Any]]:
    """name -> {default, unit, doc, choices, type} for a frozen options dataclass."""
    table = {}
    for f in dataclasses.fields(cls):
        t = f.type if isinstance(f.type, str) else f.type.__name__
        table[f.name] = {"default": f.default, "unit": f.metadata["unit"],
                         "doc": f.metadata["doc"], "choices": f.metadata["choices"], "type": t,
                         "off": f.metadata.get("off")}
    return table


def parse_value(cls: type, name: str, text: Any) -> Any:
    """Convert ``text`` (a string from the command line, or a TOML value) to the type of
    option ``name`` of ``cls``; raise ParameterError naming the value when it does not fit."""
    table = option_table(cls)
    if name not in table:
        raise ParameterError(f"unknown option {name!r}")
    kind = table[name]["type"]
    if not isinstance(text, str):
        value = text
        if kind == "float" and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        return value
    s = text.strip()
    if table[name]["off"] is not None and s.lower() == "off":
        return table[name]["off"]
    try:
        if kind == "float":
            return float(s)
        if kind == "int":
            f = float(s)
            if not f.is_integer():
                raise ValueError
            return int(f)
        if kind == "bool":
            low = s.lower()
            if low in ("true", "1", "yes", "on"):
                return True
            if low in ("false", "0", "no", "off"):
                return False
            raise ValueError
    except ValueError:
        raise ParameterError(f"{name}={text!r}: not a valid {kind}") from None
    return s


def build(cls: type, overrides: Mapping[str, Any], base: Any = None) -> Any:
    """A validated instance of ``cls`` from ``base`` (default instance when None) with the
    given overrides (strings are parsed with ``parse_value``)."""
    base = cls() if base is None else base
    changes = {k: parse_value(cls, k, v) for k, v in overrides.items()}
    return dataclasses.replace(base, **changes)
