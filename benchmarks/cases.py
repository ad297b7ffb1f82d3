"""The benchmark case set, defined once; every benchmark script imports it.

    python benchmarks/cases.py            # list the set
    python benchmarks/cases.py --redraw   # redraw the 60-case grid sample (prints the literal)

Four parts (``BenchCase.kind``):

* ``reference``: the three reference cases at 5 m/s;
* ``hard``: cases chosen to stress the numerics (first-contact ruptures of thin stems, the
  stiffest contact, R_D = 4 exactly, the longest contacts);
* ``sample``: a fixed, seeded, stratified sample of 60 cases of the default 1386-case grid.

The hard cases with D_b/D_t > 4 are outside the study's (and the kernel's default) range, so
every benchmark runs with ``PARAMS`` (``ModelParams(max_R_D=7)``) as its base; ``max_R_D``
only gates which cases are accepted, it changes no number of an accepted case.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from kernel import Case, ModelParams  # noqa: E402

#: base options of every benchmark run (the hard cases need D_b/D_t up to 6.2)
PARAMS = ModelParams(max_R_D=7.0)


@dataclass(frozen=True)
class BenchCase:
    name: str           # short unique label
    kind: str           # reference | hard | sample
    D_b: float          # m
    D_t: float          # m
    v_in: float         # m/s
    note: str = ""      # why it is in the set (sample: stratum at the draw)

    @property
    def case(self) -> Case:
        return Case(D_b=self.D_b, D_t=self.D_t, v_in=self.v_in)

    @property
    def R_D(self) -> float:
        return self.D_b / self.D_t


REFERENCE = (
    BenchCase("ref1", "reference", 0.575, 0.75, 5.0, "reference case 1"),
    BenchCase("ref2", "reference", 0.915, 0.575, 5.0, "reference case 2"),
    BenchCase("ref3", "reference", 1.175, 0.60, 5.0, "reference case 3"),
)

D_B_LARGEST = (6.0 / math.pi) ** (1.0 / 3.0)     # 1.2407 m: block volume 1 m3

HARD = (
    BenchCase("rupt_t020", "hard", 1.24, 0.20, 30.0, "ruptures in the first contact, R_D 6.2"),
    BenchCase("rupt_t025", "hard", 1.24, 0.25, 30.0, "ruptures in the first contact, R_D 5.0"),
    BenchCase("rupt_t030", "hard", 1.24, 0.30, 30.0, "ruptures in the first contact, R_D 4.1"),
    BenchCase("rupt_t035", "hard", 1.24, 0.35, 30.0, "ruptures in the first contact, R_D 3.5"),
    BenchCase("stiffest", "hard", 0.576, 0.80, 30.0, "stiffest contact: small block, thick "
              "stem, fastest"),
    BenchCase("rd4", "hard", 0.8, 0.2, 10.0, "R_D = 4 exactly (the grid's boundary)"),
    BenchCase("longest", "hard", D_B_LARGEST, 0.80, 5.0, "longest contacts: largest block, "
              "thickest stem, slowest"),
)

# --- the 60-case sample of the default grid --------------------------------------------
# Drawn by `python benchmarks/cases.py --redraw` (function draw_sample below) on the code of
# git 16423f4: every kept case of sweep.grid.default_grid() was run at the default settings
# (kernel.ModelParams()); each case got a label = its group A/B/C, or for no group
# 'none-rupt' (broke in the first contact) / 'none-ok' (more than three contacts);
# strata = (v_in, label): 31 non-empty strata, one case from each, and the other 29
# allocated in proportion to the stratum sizes (largest remainders); the cases were drawn
# without replacement inside each stratum with numpy.random.default_rng(SAMPLE_SEED).
# Frozen here: do not redraw at every run (the reference file holds these exact cases).
# Columns: flat index in the default grid, D_b, D_t, v_in, label at the draw.
SAMPLE_SEED = 20240607
SAMPLE_SIZE = 60
SAMPLE_ROWS: tuple[tuple[int, float, float, float, str], ...] = (
    # SAMPLE-BEGIN
    (7, 0.5758823822969722, 0.55, 5.0, 'A'),
    (25, 0.7132662250107106, 0.8, 5.0, 'A'),
    (71, 1.0165327048428616, 0.5, 5.0, 'B'),
    (77, 1.0165327048428616, 0.8, 5.0, 'B'),
    (94, 1.1171412268726133, 0.35, 5.0, 'none-ok'),
    (95, 1.1171412268726133, 0.4, 5.0, 'none-ok'),
    (126, 1.2023039022357915, 0.65, 5.0, 'B'),
    (149, 0.5758823822969722, 0.5, 7.5, 'A'),
    (161, 0.7132662250107106, 0.45, 7.5, 'B'),
    (198, 0.9577520049188499, 0.35, 7.5, 'none-ok'),
    (229, 1.0692036940575806, 0.6, 7.5, 'B'),
    (269, 1.2023039022357915, 0.65, 7.5, 'B'),
    (289, 0.5758823822969722, 0.35, 10.0, 'C'),
    (322, 0.8116830365159924, 0.7, 10.0, 'A'),
    (367, 1.0692036940575806, 0.35, 10.0, 'B'),
    (375, 1.0692036940575806, 0.75, 10.0, 'B'),
    (400, 1.1612839133371415, 0.7, 10.0, 'B'),
    (461, 0.8116830365159924, 0.5, 12.5, 'B'),
    (487, 0.9577520049188499, 0.5, 12.5, 'B'),
    (493, 0.9577520049188499, 0.8, 12.5, 'A'),
    (498, 1.0165327048428616, 0.4, 12.5, 'B'),
    (549, 1.2023039022357915, 0.35, 12.5, 'none-rupt'),
    (563, 1.2407009817988, 0.4, 12.5, 'A'),
    (576, 0.5758823822969722, 0.4, 15.0, 'B'),
    (590, 0.7132662250107106, 0.45, 15.0, 'B'),
    (594, 0.7132662250107106, 0.65, 15.0, 'A'),
    (597, 0.7132662250107106, 0.8, 15.0, 'A'),
    (692, 1.2023039022357915, 0.35, 15.0, 'none-rupt'),
    (705, 1.2407009817988, 0.35, 15.0, 'none-rupt'),
    (733, 0.7132662250107106, 0.45, 17.5, 'B'),
    (751, 0.8116830365159924, 0.7, 17.5, 'A'),
    (756, 0.8907059782998111, 0.3, 17.5, 'none-rupt'),
    (778, 0.9577520049188499, 0.75, 17.5, 'A'),
    (829, 1.1612839133371415, 0.7, 17.5, 'B'),
    (850, 1.2407009817988, 0.45, 17.5, 'none-rupt'),
    (895, 0.8116830365159924, 0.75, 20.0, 'A'),
    (935, 1.0165327048428616, 0.8, 20.0, 'A'),
    (941, 1.0692036940575806, 0.45, 20.0, 'none-rupt'),
    (958, 1.1171412268726133, 0.65, 20.0, 'none-rupt'),
    (960, 1.1171412268726133, 0.75, 20.0, 'B'),
    (1006, 0.5758823822969722, 0.45, 22.5, 'A'),
    (1046, 0.8907059782998111, 0.5, 22.5, 'none-rupt'),
    (1048, 0.8907059782998111, 0.6, 22.5, 'B'),
    (1050, 0.8907059782998111, 0.7, 22.5, 'A'),
    (1109, 1.1612839133371415, 0.4, 22.5, 'none-rupt'),
    (1121, 1.2023039022357915, 0.35, 22.5, 'none-rupt'),
    (1165, 0.7132662250107106, 0.6, 25.0, 'A'),
    (1192, 0.8907059782998111, 0.65, 25.0, 'B'),
    (1205, 0.9577520049188499, 0.65, 25.0, 'none-rupt'),
    (1206, 0.9577520049188499, 0.7, 25.0, 'A'),
    (1215, 1.0165327048428616, 0.5, 25.0, 'none-rupt'),
    (1272, 1.2023039022357915, 0.75, 25.0, 'none-rupt'),
    (1322, 0.8116830365159924, 0.65, 27.5, 'A'),
    (1356, 1.0165327048428616, 0.4, 27.5, 'none-rupt'),
    (1357, 1.0165327048428616, 0.45, 27.5, 'none-rupt'),
    (1401, 1.1612839133371415, 0.7, 27.5, 'none-rupt'),
    (1446, 0.7132662250107106, 0.35, 30.0, 'none-rupt'),
    (1480, 0.8907059782998111, 0.75, 30.0, 'A'),
    (1533, 1.1171412268726133, 0.8, 30.0, 'none-rupt'),
    (1569, 1.2407009817988, 0.65, 30.0, 'none-rupt'),
    # SAMPLE-END
)

def _from_rows(rows, kind: str, name) -> tuple[BenchCase, ...]:
    """Cases from (flat index, D_b, D_t, v_in, label) rows of the default grid;
    ``name(k, label)`` names the k-th."""
    return tuple(BenchCase(name(k, label), kind, d_b, d_t, v, f"grid {flat}, {label}")
                 for k, (flat, d_b, d_t, v, label) in enumerate(rows))


SAMPLE = _from_rows(SAMPLE_ROWS, "sample", lambda k, _: f"s{k:02d}")


# --- the hard regimes of the default grid, on purpose --------------------------------
# The stratified sample above under-represents the regimes where the discretization error
# is largest.  Drawn by `python benchmarks/cases.py --redraw-regimes CUBE` (draw_regimes
# below) from a cube of the default grid at N = 81, error control off (commit 605acad's
# default): REGIME_SIZE cases of each regime, without the cases already in the set, seeded:
#   near_rupt   intact stems closest to rupture (M_max / M_Rupt >= 0.95), and stems
#               broken at the lowest v_in of their (D_b, D_t) column above an intact one,
#               REGIME_SIZE // 2 of each;
#   yield_multi intact, zone 2 (yielded), two or more contacts;
#   first_rupt  broken during the first contact.
# Columns: flat index in the default grid, D_b, D_t, v_in, regime.
REGIME_SEED = 20261215
REGIME_SIZE = 30
REGIME_ROWS: tuple[tuple[int, float, float, float, str], ...] = (
    # REGIMES-BEGIN
    (93, 1.1171412268726133, 0.3, 5.0, 'near_rupt'),
    (133, 1.2407009817988, 0.35, 5.0, 'near_rupt'),
    (280, 1.2407009817988, 0.55, 7.5, 'near_rupt'),
    (329, 0.8907059782998111, 0.4, 10.0, 'near_rupt'),
    (411, 1.2023039022357915, 0.6, 10.0, 'near_rupt'),
    (574, 0.5758823822969722, 0.3, 15.0, 'near_rupt'),
    (658, 1.0692036940575806, 0.6, 15.0, 'near_rupt'),
    (802, 1.0692036940575806, 0.65, 17.5, 'near_rupt'),
    (890, 0.8116830365159924, 0.5, 20.0, 'near_rupt'),
    (904, 0.8907059782998111, 0.55, 20.0, 'near_rupt'),
    (932, 1.0165327048428616, 0.65, 20.0, 'near_rupt'),
    (1091, 1.0692036940575806, 0.8, 22.5, 'near_rupt'),
    (1207, 0.9577520049188499, 0.75, 25.0, 'near_rupt'),
    (1292, 0.5758823822969722, 0.45, 27.5, 'near_rupt'),
    (1351, 0.9577520049188499, 0.8, 27.5, 'near_rupt'),
    (157, 0.7132662250107106, 0.25, 7.5, 'near_rupt'),
    (224, 1.0692036940575806, 0.35, 7.5, 'near_rupt'),
    (328, 0.8907059782998111, 0.35, 10.0, 'near_rupt'),
    (341, 0.9577520049188499, 0.35, 10.0, 'near_rupt'),
    (588, 0.7132662250107106, 0.35, 15.0, 'near_rupt'),
    (732, 0.7132662250107106, 0.4, 17.5, 'near_rupt'),
    (828, 1.1612839133371415, 0.65, 17.5, 'near_rupt'),
    (855, 1.2407009817988, 0.7, 17.5, 'near_rupt'),
    (959, 1.1171412268726133, 0.7, 20.0, 'near_rupt'),
    (986, 1.2023039022357915, 0.75, 20.0, 'near_rupt'),
    (1004, 0.5758823822969722, 0.35, 22.5, 'near_rupt'),
    (1075, 1.0165327048428616, 0.65, 22.5, 'near_rupt'),
    (1103, 1.1171412268726133, 0.75, 22.5, 'near_rupt'),
    (1163, 0.7132662250107106, 0.5, 25.0, 'near_rupt'),
    (1350, 0.9577520049188499, 0.75, 27.5, 'near_rupt'),
    (0, 0.5758823822969722, 0.2, 5.0, 'yield_multi'),
    (81, 1.0692036940575806, 0.35, 5.0, 'yield_multi'),
    (84, 1.0692036940575806, 0.5, 5.0, 'yield_multi'),
    (123, 1.2023039022357915, 0.5, 5.0, 'yield_multi'),
    (187, 0.8907059782998111, 0.45, 7.5, 'yield_multi'),
    (226, 1.0692036940575806, 0.45, 7.5, 'yield_multi'),
    (267, 1.2023039022357915, 0.55, 7.5, 'yield_multi'),
    (282, 1.2407009817988, 0.65, 7.5, 'yield_multi'),
    (319, 0.8116830365159924, 0.55, 10.0, 'yield_multi'),
    (333, 0.8907059782998111, 0.6, 10.0, 'yield_multi'),
    (359, 1.0165327048428616, 0.6, 10.0, 'yield_multi'),
    (371, 1.0692036940575806, 0.55, 10.0, 'yield_multi'),
    (399, 1.1612839133371415, 0.65, 10.0, 'yield_multi'),
    (401, 1.1612839133371415, 0.75, 10.0, 'yield_multi'),
    (425, 1.2407009817988, 0.65, 10.0, 'yield_multi'),
    (555, 1.2023039022357915, 0.65, 12.5, 'yield_multi'),
    (558, 1.2023039022357915, 0.8, 12.5, 'yield_multi'),
    (571, 1.2407009817988, 0.8, 12.5, 'yield_multi'),
    (575, 0.5758823822969722, 0.35, 15.0, 'yield_multi'),
    (659, 1.0692036940575806, 0.65, 15.0, 'yield_multi'),
    (686, 1.1612839133371415, 0.7, 15.0, 'yield_multi'),
    (701, 1.2023039022357915, 0.8, 15.0, 'yield_multi'),
    (774, 0.9577520049188499, 0.55, 17.5, 'yield_multi'),
    (775, 0.9577520049188499, 0.6, 17.5, 'yield_multi'),
    (789, 1.0165327048428616, 0.65, 17.5, 'yield_multi'),
    (843, 1.2023039022357915, 0.75, 17.5, 'yield_multi'),
    (876, 0.7132662250107106, 0.45, 20.0, 'yield_multi'),
    (947, 1.0692036940575806, 0.75, 20.0, 'yield_multi'),
    (1049, 0.8907059782998111, 0.65, 22.5, 'yield_multi'),
    (1063, 0.9577520049188499, 0.7, 22.5, 'yield_multi'),
    (509, 1.0692036940575806, 0.3, 12.5, 'first_rupt'),
    (680, 1.1612839133371415, 0.4, 15.0, 'first_rupt'),
    (742, 0.8116830365159924, 0.25, 17.5, 'first_rupt'),
    (938, 1.0692036940575806, 0.3, 20.0, 'first_rupt'),
    (968, 1.1612839133371415, 0.5, 20.0, 'first_rupt'),
    (1088, 1.0692036940575806, 0.65, 22.5, 'first_rupt'),
    (1097, 1.1171412268726133, 0.45, 22.5, 'first_rupt'),
    (1108, 1.1612839133371415, 0.35, 22.5, 'first_rupt'),
    (1113, 1.1612839133371415, 0.6, 22.5, 'first_rupt'),
    (1125, 1.2023039022357915, 0.55, 22.5, 'first_rupt'),
    (1136, 1.2407009817988, 0.45, 22.5, 'first_rupt'),
    (1145, 0.5758823822969722, 0.25, 25.0, 'first_rupt'),
    (1147, 0.5758823822969722, 0.35, 25.0, 'first_rupt'),
    (1177, 0.8116830365159924, 0.55, 25.0, 'first_rupt'),
    (1190, 0.8907059782998111, 0.55, 25.0, 'first_rupt'),
    (1198, 0.9577520049188499, 0.3, 25.0, 'first_rupt'),
    (1202, 0.9577520049188499, 0.5, 25.0, 'first_rupt'),
    (1301, 0.7132662250107106, 0.25, 27.5, 'first_rupt'),
    (1303, 0.7132662250107106, 0.35, 27.5, 'first_rupt'),
    (1342, 0.9577520049188499, 0.35, 27.5, 'first_rupt'),
    (1349, 0.9577520049188499, 0.7, 27.5, 'first_rupt'),
    (1384, 1.1171412268726133, 0.5, 27.5, 'first_rupt'),
    (1395, 1.1612839133371415, 0.4, 27.5, 'first_rupt'),
    (1426, 1.2407009817988, 0.65, 27.5, 'first_rupt'),
    (1432, 0.5758823822969722, 0.3, 30.0, 'first_rupt'),
    (1463, 0.8116830365159924, 0.55, 30.0, 'first_rupt'),
    (1471, 0.8907059782998111, 0.3, 30.0, 'first_rupt'),
    (1475, 0.8907059782998111, 0.5, 30.0, 'first_rupt'),
    (1523, 1.1171412268726133, 0.3, 30.0, 'first_rupt'),
    (1566, 1.2407009817988, 0.5, 30.0, 'first_rupt'),
    # REGIMES-END
)

REGIMES = _from_rows(REGIME_ROWS, "regime", lambda k, regime: f"{regime[:2]}{k:02d}")

# the two cases the issue names (converged dp_norm 1.3481 and 0.462 in an independent check)
NAMED = (
    BenchCase("named_yield", "named", 0.5758823822969722, 0.40, 12.5, "worst intact case at "
              "N = 81 in the issue: yielded, multi-contact; converged dp_norm 1.3481"),
    BenchCase("named_rupt", "named", 0.8116830365159924, 0.25, 12.5, "worst first-contact "
              "rupture at N = 81 in the issue: breaks at 6.9 ms; converged dp_norm 0.462"),
)


# --- a held-out sample of the default grid -----------------------------------------
# The tolerance's default was chosen on the set above, so its accuracy there is not an
# independent check.  These cases were drawn afterwards (``python benchmarks/cases.py
# --redraw-holdout CUBE``, draw_holdout below, from a cube of the default grid at N = 81,
# error control off), seeded, without any case of the set above, and no rule or default
# was tuned on them: HOLDOUT_QUOTA cases of each pool, each pool drawn from what is left:
#   intact_multi  intact, two or more contacts (zone 1 or 2): where the intact error is;
#   near_rupt     as in REGIMES (intact with M_max / M_Rupt >= 0.95, or the lowest broken
#                 v_in of a (D_b, D_t) column above an intact one), half of each;
#   first_rupt    broken during the first contact;
#   any           uniform over the rest of the grid.
# Their reference: ``make_reference.py --set holdout`` (holdout_reference.nc); the
# accuracy of every tolerance on them: ``speed_vs_error.py --set holdout``.
# At the draw, pools in the grid: intact_multi 380, near_rupt_intact 54, near_rupt_broken 108, first_rupt 574, any 1386.
HOLDOUT_SEED = 20261216
HOLDOUT_QUOTA = {"intact_multi": 40, "near_rupt": 20, "first_rupt": 20, "any": 20}
HOLDOUT_ROWS: tuple[tuple[int, float, float, float, str], ...] = (
    # HOLDOUT-BEGIN
    (18, 0.7132662250107106, 0.45, 5.0, 'intact_multi'),
    (28, 0.8116830365159924, 0.3, 5.0, 'intact_multi'),
    (30, 0.8116830365159924, 0.4, 5.0, 'intact_multi'),
    (54, 0.9577520049188499, 0.3, 5.0, 'intact_multi'),
    (56, 0.9577520049188499, 0.4, 5.0, 'intact_multi'),
    (62, 0.9577520049188499, 0.7, 5.0, 'intact_multi'),
    (73, 1.0165327048428616, 0.6, 5.0, 'intact_multi'),
    (86, 1.0692036940575806, 0.6, 5.0, 'intact_multi'),
    (96, 1.1171412268726133, 0.45, 5.0, 'intact_multi'),
    (101, 1.1171412268726133, 0.7, 5.0, 'intact_multi'),
    (124, 1.2023039022357915, 0.55, 5.0, 'intact_multi'),
    (136, 1.2407009817988, 0.5, 5.0, 'intact_multi'),
    (137, 1.2407009817988, 0.55, 5.0, 'intact_multi'),
    (138, 1.2407009817988, 0.6, 5.0, 'intact_multi'),
    (139, 1.2407009817988, 0.65, 5.0, 'intact_multi'),
    (146, 0.5758823822969722, 0.35, 7.5, 'intact_multi'),
    (190, 0.8907059782998111, 0.6, 7.5, 'intact_multi'),
    (205, 0.9577520049188499, 0.7, 7.5, 'intact_multi'),
    (220, 1.0165327048428616, 0.8, 7.5, 'intact_multi'),
    (253, 1.1612839133371415, 0.5, 7.5, 'intact_multi'),
    (258, 1.1612839133371415, 0.75, 7.5, 'intact_multi'),
    (271, 1.2023039022357915, 0.75, 7.5, 'intact_multi'),
    (302, 0.7132662250107106, 0.35, 10.0, 'intact_multi'),
    (315, 0.8116830365159924, 0.35, 10.0, 'intact_multi'),
    (362, 1.0165327048428616, 0.75, 10.0, 'intact_multi'),
    (374, 1.0692036940575806, 0.7, 10.0, 'intact_multi'),
    (385, 1.1171412268726133, 0.6, 10.0, 'intact_multi'),
    (446, 0.7132662250107106, 0.4, 12.5, 'intact_multi'),
    (447, 0.7132662250107106, 0.45, 12.5, 'intact_multi'),
    (633, 0.9577520049188499, 0.65, 15.0, 'intact_multi'),
    (647, 1.0165327048428616, 0.7, 15.0, 'intact_multi'),
    (661, 1.0692036940575806, 0.75, 15.0, 'intact_multi'),
    (699, 1.2023039022357915, 0.7, 15.0, 'intact_multi'),
    (748, 0.8116830365159924, 0.55, 17.5, 'intact_multi'),
    (763, 0.8907059782998111, 0.65, 17.5, 'intact_multi'),
    (790, 1.0165327048428616, 0.7, 17.5, 'intact_multi'),
    (804, 1.0692036940575806, 0.75, 17.5, 'intact_multi'),
    (906, 0.8907059782998111, 0.65, 20.0, 'intact_multi'),
    (920, 0.9577520049188499, 0.7, 20.0, 'intact_multi'),
    (1077, 1.0165327048428616, 0.75, 22.5, 'intact_multi'),
    (53, 0.9577520049188499, 0.25, 5.0, 'near_rupt'),
    (143, 0.5758823822969722, 0.2, 7.5, 'near_rupt'),
    (225, 1.0692036940575806, 0.4, 7.5, 'near_rupt'),
    (357, 1.0165327048428616, 0.5, 10.0, 'near_rupt'),
    (459, 0.8116830365159924, 0.4, 12.5, 'near_rupt'),
    (946, 1.0692036940575806, 0.7, 20.0, 'near_rupt'),
    (974, 1.1612839133371415, 0.8, 20.0, 'near_rupt'),
    (1034, 0.8116830365159924, 0.55, 22.5, 'near_rupt'),
    (1307, 0.7132662250107106, 0.55, 27.5, 'near_rupt'),
    (1336, 0.8907059782998111, 0.7, 27.5, 'near_rupt'),
    (236, 1.1171412268726133, 0.3, 7.5, 'near_rupt'),
    (276, 1.2407009817988, 0.35, 7.5, 'near_rupt'),
    (301, 0.7132662250107106, 0.3, 10.0, 'near_rupt'),
    (342, 0.9577520049188499, 0.4, 10.0, 'near_rupt'),
    (356, 1.0165327048428616, 0.45, 10.0, 'near_rupt'),
    (396, 1.1612839133371415, 0.5, 10.0, 'near_rupt'),
    (1062, 0.9577520049188499, 0.65, 22.5, 'near_rupt'),
    (1076, 1.0165327048428616, 0.7, 22.5, 'near_rupt'),
    (1117, 1.1612839133371415, 0.8, 22.5, 'near_rupt'),
    (1465, 0.8116830365159924, 0.65, 30.0, 'near_rupt'),
    (668, 1.1171412268726133, 0.45, 15.0, 'first_rupt'),
    (679, 1.1612839133371415, 0.35, 15.0, 'first_rupt'),
    (889, 0.8116830365159924, 0.45, 20.0, 'first_rupt'),
    (939, 1.0692036940575806, 0.35, 20.0, 'first_rupt'),
    (955, 1.1171412268726133, 0.5, 20.0, 'first_rupt'),
    (1086, 1.0692036940575806, 0.55, 22.5, 'first_rupt'),
    (1107, 1.1612839133371415, 0.3, 22.5, 'first_rupt'),
    (1134, 1.2407009817988, 0.35, 22.5, 'first_rupt'),
    (1228, 1.0692036940575806, 0.5, 25.0, 'first_rupt'),
    (1230, 1.0692036940575806, 0.6, 25.0, 'first_rupt'),
    (1233, 1.0692036940575806, 0.75, 25.0, 'first_rupt'),
    (1319, 0.8116830365159924, 0.5, 27.5, 'first_rupt'),
    (1361, 1.0165327048428616, 0.65, 27.5, 'first_rupt'),
    (1368, 1.0692036940575806, 0.35, 27.5, 'first_rupt'),
    (1381, 1.1171412268726133, 0.35, 27.5, 'first_rupt'),
    (1382, 1.1171412268726133, 0.4, 27.5, 'first_rupt'),
    (1396, 1.1612839133371415, 0.45, 27.5, 'first_rupt'),
    (1501, 1.0165327048428616, 0.5, 30.0, 'first_rupt'),
    (1542, 1.1612839133371415, 0.6, 30.0, 'first_rupt'),
    (1552, 1.2023039022357915, 0.45, 30.0, 'first_rupt'),
    (155, 0.5758823822969722, 0.8, 7.5, 'any'),
    (249, 1.1612839133371415, 0.3, 7.5, 'any'),
    (348, 0.9577520049188499, 0.7, 10.0, 'any'),
    (366, 1.0692036940575806, 0.3, 10.0, 'any'),
    (372, 1.0692036940575806, 0.6, 10.0, 'any'),
    (462, 0.8116830365159924, 0.55, 12.5, 'any'),
    (464, 0.8116830365159924, 0.65, 12.5, 'any'),
    (591, 0.7132662250107106, 0.5, 15.0, 'any'),
    (655, 1.0692036940575806, 0.45, 15.0, 'any'),
    (716, 0.5758823822969722, 0.25, 17.5, 'any'),
    (853, 1.2407009817988, 0.6, 17.5, 'any'),
    (885, 0.8116830365159924, 0.25, 20.0, 'any'),
    (915, 0.9577520049188499, 0.45, 20.0, 'any'),
    (994, 1.2407009817988, 0.5, 20.0, 'any'),
    (1012, 0.5758823822969722, 0.75, 22.5, 'any'),
    (1085, 1.0692036940575806, 0.5, 22.5, 'any'),
    (1293, 0.5758823822969722, 0.5, 27.5, 'any'),
    (1447, 0.7132662250107106, 0.4, 30.0, 'any'),
    (1448, 0.7132662250107106, 0.45, 30.0, 'any'),
    (1504, 1.0165327048428616, 0.65, 30.0, 'any'),
    # HOLDOUT-END
)

HOLDOUT = _from_rows(HOLDOUT_ROWS, "holdout", lambda k, _: f"h{k:03d}")


def holdout_cases() -> tuple[BenchCase, ...]:
    """The held-out sample (not used to choose any rule or default)."""
    return HOLDOUT


# --- a second held-out sample of the default grid ----------------------------------
# The discretization (the graded chain, the coarse free stem) was chosen on the set above
# and on HOLDOUT, so its accuracy there is not an independent check either.  These cases
# were drawn after the graded chain and the coarse free stem were chosen (``python
# benchmarks/cases.py --redraw-holdout2 CUBE``, draw_holdout2 below, from a cube of the
# default grid at N = 81, error control off, uniform chain: the same cube reproduces
# HOLDOUT's draw), exactly as HOLDOUT (the same pools and quotas, HOLDOUT_QUOTA, each pool
# drawn from what is left), with their own seed and without any case of the set above or
# of HOLDOUT; no rule or default was tuned on them.
# Their reference: ``make_reference.py --set holdout2`` (holdout2_reference.nc); the
# accuracy of every setting on them: ``speed_vs_error.py --set holdout2``.
# At the draw, pools in the grid: intact_multi 380, near_rupt_intact 54, near_rupt_broken 108,
# first_rupt 574, any 1386; left after the set and HOLDOUT: intact_multi 263,
# near_rupt_intact 15, near_rupt_broken 81, first_rupt 490, any 1133.
HOLDOUT2_SEED = 20261220
HOLDOUT2_ROWS: tuple[tuple[int, float, float, float, str], ...] = (
    # HOLDOUT2-BEGIN
    (14, 0.7132662250107106, 0.25, 5.0, 'intact_multi'),
    (27, 0.8116830365159924, 0.25, 5.0, 'intact_multi'),
    (29, 0.8116830365159924, 0.35, 5.0, 'intact_multi'),
    (43, 0.8907059782998111, 0.4, 5.0, 'intact_multi'),
    (45, 0.8907059782998111, 0.5, 5.0, 'intact_multi'),
    (61, 0.9577520049188499, 0.65, 5.0, 'intact_multi'),
    (76, 1.0165327048428616, 0.75, 5.0, 'intact_multi'),
    (99, 1.1171412268726133, 0.6, 5.0, 'intact_multi'),
    (102, 1.1171412268726133, 0.75, 5.0, 'intact_multi'),
    (127, 1.2023039022357915, 0.7, 5.0, 'intact_multi'),
    (141, 1.2407009817988, 0.75, 5.0, 'intact_multi'),
    (174, 0.8116830365159924, 0.45, 7.5, 'intact_multi'),
    (185, 0.8907059782998111, 0.35, 7.5, 'intact_multi'),
    (216, 1.0165327048428616, 0.6, 7.5, 'intact_multi'),
    (218, 1.0165327048428616, 0.7, 7.5, 'intact_multi'),
    (240, 1.1171412268726133, 0.5, 7.5, 'intact_multi'),
    (246, 1.1171412268726133, 0.8, 7.5, 'intact_multi'),
    (287, 0.5758823822969722, 0.25, 10.0, 'intact_multi'),
    (288, 0.5758823822969722, 0.3, 10.0, 'intact_multi'),
    (345, 0.9577520049188499, 0.55, 10.0, 'intact_multi'),
    (346, 0.9577520049188499, 0.6, 10.0, 'intact_multi'),
    (360, 1.0165327048428616, 0.65, 10.0, 'intact_multi'),
    (398, 1.1612839133371415, 0.6, 10.0, 'intact_multi'),
    (430, 0.5758823822969722, 0.25, 12.5, 'intact_multi'),
    (432, 0.5758823822969722, 0.35, 12.5, 'intact_multi'),
    (475, 0.8907059782998111, 0.55, 12.5, 'intact_multi'),
    (531, 1.1171412268726133, 0.75, 12.5, 'intact_multi'),
    (543, 1.1612839133371415, 0.7, 12.5, 'intact_multi'),
    (605, 0.8116830365159924, 0.55, 15.0, 'intact_multi'),
    (620, 0.8907059782998111, 0.65, 15.0, 'intact_multi'),
    (648, 1.0165327048428616, 0.75, 15.0, 'intact_multi'),
    (688, 1.1612839133371415, 0.8, 15.0, 'intact_multi'),
    (714, 1.2407009817988, 0.8, 15.0, 'intact_multi'),
    (719, 0.5758823822969722, 0.4, 17.5, 'intact_multi'),
    (817, 1.1171412268726133, 0.75, 17.5, 'intact_multi'),
    (844, 1.2023039022357915, 0.8, 17.5, 'intact_multi'),
    (861, 0.5758823822969722, 0.35, 20.0, 'intact_multi'),
    (918, 0.9577520049188499, 0.6, 20.0, 'intact_multi'),
    (933, 1.0165327048428616, 0.7, 20.0, 'intact_multi'),
    (1005, 0.5758823822969722, 0.4, 22.5, 'intact_multi'),
    (80, 1.0692036940575806, 0.3, 5.0, 'near_rupt'),
    (239, 1.1171412268726133, 0.45, 7.5, 'near_rupt'),
    (384, 1.1171412268726133, 0.55, 10.0, 'near_rupt'),
    (685, 1.1612839133371415, 0.65, 15.0, 'near_rupt'),
    (712, 1.2407009817988, 0.7, 15.0, 'near_rupt'),
    (788, 1.0165327048428616, 0.6, 17.5, 'near_rupt'),
    (816, 1.1171412268726133, 0.7, 17.5, 'near_rupt'),
    (857, 1.2407009817988, 0.8, 17.5, 'near_rupt'),
    (1178, 0.8116830365159924, 0.6, 25.0, 'near_rupt'),
    (1221, 1.0165327048428616, 0.8, 25.0, 'near_rupt'),
    (210, 1.0165327048428616, 0.3, 7.5, 'near_rupt'),
    (211, 1.0165327048428616, 0.35, 7.5, 'near_rupt'),
    (252, 1.1612839133371415, 0.45, 7.5, 'near_rupt'),
    (383, 1.1171412268726133, 0.5, 10.0, 'near_rupt'),
    (554, 1.2023039022357915, 0.6, 12.5, 'near_rupt'),
    (602, 0.8116830365159924, 0.4, 15.0, 'near_rupt'),
    (698, 1.2023039022357915, 0.65, 15.0, 'near_rupt'),
    (1033, 0.8116830365159924, 0.5, 22.5, 'near_rupt'),
    (1321, 0.8116830365159924, 0.6, 27.5, 'near_rupt'),
    (1479, 0.8907059782998111, 0.7, 30.0, 'near_rupt'),
    (562, 1.2407009817988, 0.35, 12.5, 'first_rupt'),
    (572, 0.5758823822969722, 0.2, 15.0, 'first_rupt'),
    (757, 0.8907059782998111, 0.35, 17.5, 'first_rupt'),
    (758, 0.8907059782998111, 0.4, 17.5, 'first_rupt'),
    (903, 0.8907059782998111, 0.5, 20.0, 'first_rupt'),
    (964, 1.1612839133371415, 0.3, 20.0, 'first_rupt'),
    (981, 1.2023039022357915, 0.5, 20.0, 'first_rupt'),
    (1070, 1.0165327048428616, 0.4, 22.5, 'first_rupt'),
    (1082, 1.0692036940575806, 0.35, 22.5, 'first_rupt'),
    (1084, 1.0692036940575806, 0.45, 22.5, 'first_rupt'),
    (1101, 1.1171412268726133, 0.65, 22.5, 'first_rupt'),
    (1188, 0.8907059782998111, 0.45, 25.0, 'first_rupt'),
    (1243, 1.1171412268726133, 0.6, 25.0, 'first_rupt'),
    (1288, 0.5758823822969722, 0.25, 27.5, 'first_rupt'),
    (1412, 1.2023039022357915, 0.6, 27.5, 'first_rupt'),
    (1416, 1.2023039022357915, 0.8, 27.5, 'first_rupt'),
    (1433, 0.5758823822969722, 0.35, 30.0, 'first_rupt'),
    (1457, 0.8116830365159924, 0.25, 30.0, 'first_rupt'),
    (1513, 1.0692036940575806, 0.45, 30.0, 'first_rupt'),
    (1554, 1.2023039022357915, 0.55, 30.0, 'first_rupt'),
    (1, 0.5758823822969722, 0.25, 5.0, 'any'),
    (168, 0.7132662250107106, 0.8, 7.5, 'any'),
    (233, 1.0692036940575806, 0.8, 7.5, 'any'),
    (272, 1.2023039022357915, 0.8, 7.5, 'any'),
    (451, 0.7132662250107106, 0.65, 12.5, 'any'),
    (525, 1.1171412268726133, 0.45, 12.5, 'any'),
    (529, 1.1171412268726133, 0.65, 12.5, 'any'),
    (628, 0.9577520049188499, 0.4, 15.0, 'any'),
    (711, 1.2407009817988, 0.65, 15.0, 'any'),
    (803, 1.0692036940575806, 0.7, 17.5, 'any'),
    (866, 0.5758823822969722, 0.6, 20.0, 'any'),
    (942, 1.0692036940575806, 0.5, 20.0, 'any'),
    (1014, 0.7132662250107106, 0.2, 22.5, 'any'),
    (1017, 0.7132662250107106, 0.35, 22.5, 'any'),
    (1047, 0.8907059782998111, 0.55, 22.5, 'any'),
    (1051, 0.8907059782998111, 0.75, 22.5, 'any'),
    (1090, 1.0692036940575806, 0.75, 22.5, 'any'),
    (1182, 0.8116830365159924, 0.8, 25.0, 'any'),
    (1213, 1.0165327048428616, 0.4, 25.0, 'any'),
    (1254, 1.1612839133371415, 0.5, 25.0, 'any'),
    # HOLDOUT2-END
)

HOLDOUT2 = _from_rows(HOLDOUT2_ROWS, "holdout2", lambda k, _: f"g{k:03d}")


def holdout2_cases() -> tuple[BenchCase, ...]:
    """The second held-out sample (drawn after the discretization was chosen)."""
    return HOLDOUT2


# --- a third held-out sample of the default grid ------------------------------------
# The implicit bending step (``stepping``) was chosen on the three samples above, so its
# accuracy there is not an independent check.  These cases were drawn after it was made
# the default, as HOLDOUT2 (``python benchmarks/cases.py --redraw-holdout3 CUBE``, the same
# cube, pools and quotas), with their own seed and without any case of the set above, of
# HOLDOUT or of HOLDOUT2; no rule or default was tuned on them.
# Their reference: ``make_reference.py --set holdout3`` (holdout3_reference.nc, the uniform
# explicit chain); the accuracy of every setting on them: ``speed_vs_error.py --set holdout3``.
# The whole stem implicit (``stepping = implicit``, step_factor 3) was then chosen on the
# three samples above; this one was first run with it after that choice.
# At the draw: 92 cases, intact_multi 40, near_rupt 12, first_rupt 20, any 20 (the near-rupture pools
# had fewer cases left than their quotas).
HOLDOUT3_SEED = 20261221
HOLDOUT3_ROWS: tuple[tuple[int, float, float, float, str], ...] = (
    # HOLDOUT3-BEGIN
    (32, 0.8116830365159924, 0.5, 5.0, 'intact_multi'),
    (40, 0.8907059782998111, 0.25, 5.0, 'intact_multi'),
    (41, 0.8907059782998111, 0.3, 5.0, 'intact_multi'),
    (44, 0.8907059782998111, 0.45, 5.0, 'intact_multi'),
    (46, 0.8907059782998111, 0.55, 5.0, 'intact_multi'),
    (58, 0.9577520049188499, 0.5, 5.0, 'intact_multi'),
    (82, 1.0692036940575806, 0.4, 5.0, 'intact_multi'),
    (87, 1.0692036940575806, 0.65, 5.0, 'intact_multi'),
    (97, 1.1171412268726133, 0.5, 5.0, 'intact_multi'),
    (98, 1.1171412268726133, 0.55, 5.0, 'intact_multi'),
    (107, 1.1612839133371415, 0.35, 5.0, 'intact_multi'),
    (145, 0.5758823822969722, 0.3, 7.5, 'intact_multi'),
    (159, 0.7132662250107106, 0.35, 7.5, 'intact_multi'),
    (162, 0.7132662250107106, 0.5, 7.5, 'intact_multi'),
    (188, 0.8907059782998111, 0.5, 7.5, 'intact_multi'),
    (199, 0.9577520049188499, 0.4, 7.5, 'intact_multi'),
    (204, 0.9577520049188499, 0.65, 7.5, 'intact_multi'),
    (214, 1.0165327048428616, 0.5, 7.5, 'intact_multi'),
    (231, 1.0692036940575806, 0.7, 7.5, 'intact_multi'),
    (256, 1.1612839133371415, 0.65, 7.5, 'intact_multi'),
    (257, 1.1612839133371415, 0.7, 7.5, 'intact_multi'),
    (284, 1.2407009817988, 0.75, 7.5, 'intact_multi'),
    (285, 1.2407009817988, 0.8, 7.5, 'intact_multi'),
    (331, 0.8907059782998111, 0.5, 10.0, 'intact_multi'),
    (358, 1.0165327048428616, 0.55, 10.0, 'intact_multi'),
    (431, 0.5758823822969722, 0.3, 12.5, 'intact_multi'),
    (463, 0.8116830365159924, 0.6, 12.5, 'intact_multi'),
    (474, 0.8907059782998111, 0.5, 12.5, 'intact_multi'),
    (488, 0.9577520049188499, 0.55, 12.5, 'intact_multi'),
    (502, 1.0165327048428616, 0.6, 12.5, 'intact_multi'),
    (506, 1.0165327048428616, 0.8, 12.5, 'intact_multi'),
    (532, 1.1171412268726133, 0.8, 12.5, 'intact_multi'),
    (589, 0.7132662250107106, 0.4, 15.0, 'intact_multi'),
    (619, 0.8907059782998111, 0.6, 15.0, 'intact_multi'),
    (645, 1.0165327048428616, 0.6, 15.0, 'intact_multi'),
    (646, 1.0165327048428616, 0.65, 15.0, 'intact_multi'),
    (662, 1.0692036940575806, 0.8, 15.0, 'intact_multi'),
    (673, 1.1171412268726133, 0.7, 15.0, 'intact_multi'),
    (700, 1.2023039022357915, 0.75, 15.0, 'intact_multi'),
    (934, 1.0165327048428616, 0.75, 20.0, 'intact_multi'),
    (120, 1.2023039022357915, 0.35, 5.0, 'near_rupt'),
    (603, 0.8116830365159924, 0.45, 15.0, 'near_rupt'),
    (156, 0.7132662250107106, 0.2, 7.5, 'near_rupt'),
    (250, 1.1612839133371415, 0.35, 7.5, 'near_rupt'),
    (266, 1.2023039022357915, 0.5, 7.5, 'near_rupt'),
    (278, 1.2407009817988, 0.45, 7.5, 'near_rupt'),
    (368, 1.0692036940575806, 0.4, 10.0, 'near_rupt'),
    (527, 1.1171412268726133, 0.55, 12.5, 'near_rupt'),
    (717, 0.5758823822969722, 0.3, 17.5, 'near_rupt'),
    (917, 0.9577520049188499, 0.55, 20.0, 'near_rupt'),
    (1148, 0.5758823822969722, 0.4, 25.0, 'near_rupt'),
    (1220, 1.0165327048428616, 0.75, 25.0, 'near_rupt'),
    (709, 1.2407009817988, 0.55, 15.0, 'first_rupt'),
    (795, 1.0692036940575806, 0.3, 17.5, 'first_rupt'),
    (838, 1.2023039022357915, 0.5, 17.5, 'first_rupt'),
    (873, 0.7132662250107106, 0.3, 20.0, 'first_rupt'),
    (886, 0.8116830365159924, 0.3, 20.0, 'first_rupt'),
    (991, 1.2407009817988, 0.35, 20.0, 'first_rupt'),
    (1045, 0.8907059782998111, 0.45, 22.5, 'first_rupt'),
    (1074, 1.0165327048428616, 0.6, 22.5, 'first_rupt'),
    (1171, 0.8116830365159924, 0.25, 25.0, 'first_rupt'),
    (1232, 1.0692036940575806, 0.7, 25.0, 'first_rupt'),
    (1246, 1.1171412268726133, 0.75, 25.0, 'first_rupt'),
    (1287, 0.5758823822969722, 0.2, 27.5, 'first_rupt'),
    (1335, 0.8907059782998111, 0.65, 27.5, 'first_rupt'),
    (1375, 1.0692036940575806, 0.7, 27.5, 'first_rupt'),
    (1444, 0.7132662250107106, 0.25, 30.0, 'first_rupt'),
    (1460, 0.8116830365159924, 0.4, 30.0, 'first_rupt'),
    (1492, 0.9577520049188499, 0.7, 30.0, 'first_rupt'),
    (1506, 1.0165327048428616, 0.75, 30.0, 'first_rupt'),
    (1515, 1.0692036940575806, 0.55, 30.0, 'first_rupt'),
    (1517, 1.0692036940575806, 0.65, 30.0, 'first_rupt'),
    (8, 0.5758823822969722, 0.6, 5.0, 'any'),
    (116, 1.1612839133371415, 0.8, 5.0, 'any'),
    (151, 0.5758823822969722, 0.6, 7.5, 'any'),
    (337, 0.8907059782998111, 0.8, 10.0, 'any'),
    (394, 1.1612839133371415, 0.4, 10.0, 'any'),
    (407, 1.2023039022357915, 0.4, 10.0, 'any'),
    (491, 0.9577520049188499, 0.7, 12.5, 'any'),
    (503, 1.0165327048428616, 0.65, 12.5, 'any'),
    (565, 1.2407009817988, 0.5, 12.5, 'any'),
    (695, 1.2023039022357915, 0.5, 15.0, 'any'),
    (721, 0.5758823822969722, 0.5, 17.5, 'any'),
    (725, 0.5758823822969722, 0.7, 17.5, 'any'),
    (869, 0.5758823822969722, 0.75, 20.0, 'any'),
    (982, 1.2023039022357915, 0.55, 20.0, 'any'),
    (1173, 0.8116830365159924, 0.35, 25.0, 'any'),
    (1176, 0.8116830365159924, 0.5, 25.0, 'any'),
    (1186, 0.8907059782998111, 0.35, 25.0, 'any'),
    (1218, 1.0165327048428616, 0.65, 25.0, 'any'),
    (1344, 0.9577520049188499, 0.45, 27.5, 'any'),
    (1437, 0.5758823822969722, 0.55, 30.0, 'any'),
    # HOLDOUT3-END
)

HOLDOUT3 = _from_rows(HOLDOUT3_ROWS, "holdout3", lambda k, _: f"k{k:03d}")


def holdout3_cases() -> tuple[BenchCase, ...]:
    """The third held-out sample (drawn after the implicit bending step was chosen)."""
    return HOLDOUT3


def all_cases() -> tuple[BenchCase, ...]:
    """The whole set: reference, hard, sample, regimes and the two named cases."""
    return REFERENCE + HARD + SAMPLE + REGIMES + NAMED


def grid_cases() -> tuple[BenchCase, ...]:
    """The cases of the default grid: sample, regimes, named (the accuracy targets)."""
    return SAMPLE + REGIMES + NAMED


def quick_cases() -> tuple[BenchCase, ...]:
    """10 cases for --quick runs: the 3 reference cases, 2 hard ones (a first-contact
    rupture and R_D = 4), and the first sample case of each label (A, B, C, none-rupt,
    none-ok)."""
    hard = tuple(c for c in HARD if c.name in ("rupt_t020", "rd4"))
    picked, seen = [], set()
    for c in SAMPLE:
        label = c.note.split(", ")[-1]
        if label not in seen:
            seen.add(label)
            picked.append(c)
    return REFERENCE + hard + tuple(picked[:5])


def by_name() -> dict[str, BenchCase]:
    return {c.name: c for c in all_cases() + HOLDOUT + HOLDOUT2 + HOLDOUT3}


# ----------------------------------------------------------------------------- redraw
def draw_sample(seed: int = SAMPLE_SEED, size: int = SAMPLE_SIZE):
    """Stratified draw from the default grid (see the comment above SAMPLE_ROWS)."""
    import numpy as np

    from kernel import simulate, warm_up
    from sweep.grid import default_grid

    warm_up()
    g = default_grid()
    strata: dict[tuple[float, str], list[int]] = {}
    for flat in g.kept_indices():
        c = g.case(int(flat))
        r = simulate(c, ModelParams())
        label = r.group or ("none-rupt" if r.status == "ruptured" else f"none-{r.status}")
        strata.setdefault((c.v_in, label), []).append(int(flat))
    keys = sorted(strata)
    if len(keys) > size:
        raise SystemExit(f"{len(keys)} strata > sample size {size}")
    n_total = sum(len(strata[k]) for k in keys)
    extra = size - len(keys)
    quota = {k: extra * len(strata[k]) / n_total for k in keys}
    alloc = {k: 1 + int(math.floor(quota[k])) for k in keys}
    rest = size - sum(alloc.values())
    for k in sorted(keys, key=lambda k: (-(quota[k] - math.floor(quota[k])), k))[:rest]:
        alloc[k] += 1
    for k in keys:                       # never more than the stratum holds
        alloc[k] = min(alloc[k], len(strata[k]))
    rng = np.random.default_rng(seed)
    rows = []
    for k in keys:
        chosen = rng.choice(np.asarray(strata[k]), size=alloc[k], replace=False)
        for flat in sorted(int(f) for f in chosen):
            c = g.case(flat)
            rows.append((flat, c.D_b, c.D_t, c.v_in, k[1]))
    rows.sort(key=lambda r: r[0])
    return rows, {k: (len(strata[k]), alloc[k]) for k in keys}


def _grid_pools(cube: str, taken_cases):
    """From a default-grid cube: the grid, the cube's pools of hard regimes (boolean masks
    over the flat grid) and the mask of kept cells not in ``taken_cases``."""
    import numpy as np
    import xarray as xr

    from sweep.grid import default_grid

    g = default_grid()
    with xr.open_dataset(cube) as ds:
        v = {k: ds[k].values.ravel() for k in ("status", "zone", "n_contacts",
                                                "rupture_contact", "M_max", "M_Rupt")}
        shape = ds["status"].shape
    if shape != g.shape:
        raise SystemExit(f"{cube}: not a cube of the default grid")
    taken = {(c.D_b, c.D_t, c.v_in) for c in taken_cases}
    kept = np.zeros(g.size, bool)
    kept[g.kept_indices()] = True
    free = np.array([kept[i] and (g.case(i).D_b, g.case(i).D_t, g.case(i).v_in) not in taken
                     for i in range(g.size)])
    intact = v["status"] == 0
    broken = v["status"] == 1
    # lowest broken v_in of each (D_b, D_t) column; v_in is the cube's first axis
    b3 = broken.reshape(shape)
    first_b = b3 & (np.cumsum(b3, axis=0) == 1)
    first_b[0] = False                   # at the lowest v_in there is no intact case below
    pools = {
        "near_rupt_intact": intact & (v["M_max"] / v["M_Rupt"] >= 0.95),
        "near_rupt_broken": first_b.ravel(),
        "yield_multi": intact & (v["zone"] == 2) & (v["n_contacts"] >= 2),
        "first_rupt": broken & (v["rupture_contact"] == 1),
        "intact_multi": intact & (v["n_contacts"] >= 2),
    }
    return g, pools, kept, free


def _draw(g, pools, kept, free, quota, seed):
    """Seeded draw of quota[name] flat indices from each pool in turn, without repeats."""
    import numpy as np

    rng = np.random.default_rng(seed)
    rows = []
    for name, n in quota.items():
        cand = np.flatnonzero(pools.get(name, kept) & free)
        pick = rng.choice(cand, size=min(n, len(cand)), replace=False)
        for flat in sorted(int(f) for f in pick):
            free[flat] = False
            c = g.case(flat)
            rows.append((flat, c.D_b, c.D_t, c.v_in, name.replace("_intact", "").replace(
                "_broken", "")))
    return rows, {k: int((pools.get(k, kept) & kept).sum()) for k in quota}


def draw_regimes(cube: str, seed: int = REGIME_SEED, size: int = REGIME_SIZE):
    """Rows of the hard regimes from a default-grid cube (see the comment above
    REGIME_ROWS)."""
    g, pools, kept, free = _grid_pools(cube, REFERENCE + HARD + SAMPLE + NAMED)
    quota = {"near_rupt_intact": size // 2, "near_rupt_broken": size - size // 2,
             "yield_multi": size, "first_rupt": size}
    return _draw(g, pools, kept, free, quota, seed)


def draw_holdout(cube: str, seed: int = HOLDOUT_SEED):
    """Rows of the held-out sample from a default-grid cube (see the comment above
    HOLDOUT_ROWS)."""
    g, pools, kept, free = _grid_pools(cube, all_cases())
    n = HOLDOUT_QUOTA["near_rupt"]
    quota = {"intact_multi": HOLDOUT_QUOTA["intact_multi"], "near_rupt_intact": n // 2,
             "near_rupt_broken": n - n // 2, "first_rupt": HOLDOUT_QUOTA["first_rupt"],
             "any": HOLDOUT_QUOTA["any"]}
    return _draw(g, pools, kept, free, quota, seed)


def draw_holdout2(cube: str, seed: int = HOLDOUT2_SEED, taken=()):
    """Rows of the second held-out sample from a default-grid cube (see the comment above
    HOLDOUT2_ROWS): as draw_holdout, without the cases of the set, of HOLDOUT and of
    ``taken`` (the third sample: HOLDOUT2, with its own seed)."""
    g, pools, kept, free = _grid_pools(cube, all_cases() + HOLDOUT + tuple(taken))
    n = HOLDOUT_QUOTA["near_rupt"]
    quota = {"intact_multi": HOLDOUT_QUOTA["intact_multi"], "near_rupt_intact": n // 2,
             "near_rupt_broken": n - n // 2, "first_rupt": HOLDOUT_QUOTA["first_rupt"],
             "any": HOLDOUT_QUOTA["any"]}
    return _draw(g, pools, kept, free, quota, seed)


def _main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--redraw", action="store_true", help="redraw the sample and print the "
                    "literal rows to paste between SAMPLE-BEGIN and SAMPLE-END")
    ap.add_argument("--seed", type=int, default=SAMPLE_SEED)
    ap.add_argument("--redraw-regimes", metavar="CUBE", help="redraw the hard regimes from "
                    "a default-grid cube (N = 81, error control off) and print the rows to "
                    "paste between REGIMES-BEGIN and REGIMES-END")
    ap.add_argument("--redraw-holdout", metavar="CUBE", help="draw the held-out sample from "
                    "a default-grid cube (N = 81, error control off) and print the rows to "
                    "paste between HOLDOUT-BEGIN and HOLDOUT-END")
    ap.add_argument("--redraw-holdout2", metavar="CUBE", help="draw the second held-out "
                    "sample from a default-grid cube (N = 81, error control off) and print the "
                    "rows to paste between HOLDOUT2-BEGIN and HOLDOUT2-END")
    ap.add_argument("--redraw-holdout3", metavar="CUBE", help="draw the third held-out "
                    "sample likewise (rows for HOLDOUT3-BEGIN .. HOLDOUT3-END)")
    args = ap.parse_args()
    if args.redraw_holdout2 or args.redraw_holdout3:
        if args.redraw_holdout3:
            rows, sizes = draw_holdout2(args.redraw_holdout3, HOLDOUT3_SEED, HOLDOUT2)
        else:
            rows, sizes = draw_holdout2(args.redraw_holdout2)
        print("# pools in the grid: " + ", ".join(f"{k} {n}" for k, n in sizes.items()))
        for flat, d_b, d_t, v, pool in rows:
            print(f"    ({flat}, {d_b!r}, {d_t!r}, {v!r}, {pool!r}),")
        return 0
    if args.redraw_holdout:
        rows, sizes = draw_holdout(args.redraw_holdout)
        print("# pools in the grid: " + ", ".join(f"{k} {n}" for k, n in sizes.items()))
        for flat, d_b, d_t, v, pool in rows:
            print(f"    ({flat}, {d_b!r}, {d_t!r}, {v!r}, {pool!r}),")
        return 0
    if args.redraw_regimes:
        rows, sizes = draw_regimes(args.redraw_regimes)
        print("# regime pools in the grid: " + ", ".join(f"{k} {n}" for k, n in sizes.items()))
        for flat, d_b, d_t, v, regime in rows:
            print(f"    ({flat}, {d_b!r}, {d_t!r}, {v!r}, {regime!r}),")
        return 0
    if args.redraw:
        rows, strata = draw_sample(args.seed)
        print(f"# {len(strata)} strata (v_in, label): size -> drawn")
        for k, (n, a) in strata.items():
            print(f"#   {k[0]:5g} {k[1]:10s} {n:4d} -> {a}")
        for flat, d_b, d_t, v, label in rows:
            print(f"    ({flat}, {d_b!r}, {d_t!r}, {v!r}, {label!r}),")
        return 0
    for c in all_cases():
        print(f"{c.name:10s} {c.kind:9s} D_b {c.D_b:.4f} D_t {c.D_t:.3f} v_in {c.v_in:5.1f} "
              f"R_D {c.R_D:.3f}  {c.note}")
    print(f"{len(all_cases())} cases ({len(REFERENCE)} reference, {len(HARD)} hard, "
          f"{len(SAMPLE)} sample, {len(REGIMES)} regime, {len(NAMED)} named); quick set: {', '.join(c.name for c in quick_cases())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
