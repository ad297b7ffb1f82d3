"""Why error control refines the cases it refines, and what another rule would cost: replay.

    python benchmarks/refine_replay.py                # default grid + benchmark set
    python benchmarks/refine_replay.py --store FILE   # where the runs are kept (default /tmp)

Every single run error control can make (a case at one N, ``dp_tolerance`` 0) is made once
and kept in a store (a pickle, keyed on D_b, D_t, v_in, N); ``kernel.refine.controlled`` is
then replayed over the store with the real code, so the decisions are exactly those of a
sweep, and a changed rule in kernel/refine.py is judged without rerunning what is already
known (runs it needs and the store lacks are made and added).

The store is tied to the kernel's sources (their digest): after a kernel change it is
refused and must be removed (the runs are then made again, ~3-5 min on 2 cores).

Reports, for the default 1386-case grid, at the default options and under the default
before it (N_multi 161):

* per case, the estimate's terms at every level it passed through, and why it was not
  accepted there: ``e_pair`` (SAFETY x |d(N) - d(N/2)| / 3), ``e_prev`` (the quarter pair
  carried down), ``MULTI_FLOOR``, ``FLOOR``, an outcome change, ``MIN_STEPS`` or ``N_multi``
  (counts per trigger and level);
* the cost of the rule: the loops' node-steps (N x steps, summed over the runs a case made:
  a noise-free measure of the kernel work; runs error control cuts once the block has
  left count the steps they made) and the recorded time of the runs (each
  ``simulate_once`` call, Python around the loop included), against one run per case at
  N = 81 (error control off, the sweep of commit 605acad);

and, for every rule of ``RULES`` (the default with one change each), the grid's cost, the
benchmark set's (benchmarks/reference.nc) accuracy and estimator honesty as
``speed_vs_error.py`` computes them (its summary function), and every grid case against
a run at twice its segments (the only check outside the sample the constants were chosen
on).  Times in the
store were measured when the run was made (machine possibly loaded): the node-steps are
the figure to compare rules by; the sweep itself is timed side by side elsewhere.
"""
from __future__ import annotations

import argparse
import math
import os
import pickle
import sys
import time
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import _common as C  # noqa: E402

DEFAULT_STORE = Path("/tmp/stemsweep-refine-store.pkl")


@dataclass(frozen=True)
class Stored:
    """One single run: its result (no time series) and the seconds the call took."""
    result: object      # kernel.CaseResult
    seconds: float      # whole simulate_once call [s]


def _key(case, N: int, cut_at: int = 0) -> tuple:
    return (case.D_b, case.D_t, case.v_in, int(N), int(cut_at))


def _one(args):
    from kernel.run import simulate_once
    case, params, cut_at = args
    t = time.perf_counter()
    r = simulate_once(case, params, cut_at=cut_at)
    return _key(case, params.N, cut_at), Stored(r, time.perf_counter() - t)


class Store:
    """Single runs keyed on (D_b, D_t, v_in, N, cut_at), all with the same base options
    (cut_at: ``simulate_once``'s, the runs error control ends once the block has left)."""

    def __init__(self, path: Path, base):
        self.path, self.base = path, base
        self.runs: dict[tuple, Stored] = {}
        self.dirty = False
        if path.exists():
            with path.open("rb") as f:
                saved, runs = pickle.load(f)
            self.runs = {k: Stored(*v) for k, v in runs.items()}
            if saved != self.identity():
                raise SystemExit(f"{path}: made with other options or another kernel: "
                                 "remove it")

    def identity(self) -> tuple:
        """What the runs depend on: the base options and the kernel's sources."""
        return (self.base, C.kernel_digest())

    def save(self) -> None:
        if self.dirty:
            tmp = self.path.with_suffix(".tmp")
            with tmp.open("wb") as f:
                # plain tuples: the store must not depend on where this module is imported from
                pickle.dump((self.identity(), {k: (v.result, v.seconds) for k, v in
                                         self.runs.items()}), f)
            os.replace(tmp, self.path)
            self.dirty = False

    def fill(self, cases, levels, procs: int, cut_at: int = 0) -> None:
        """Make the runs of ``cases`` x ``levels`` the store lacks, on ``procs`` processes."""
        todo = [(c, self.base.replace(N=N, dp_tolerance=0.0), cut_at) for c in cases
                for N in levels if _key(c, N, cut_at) not in self.runs]
        if not todo:
            return
        print(f"  making {len(todo)} runs", file=sys.stderr, flush=True)
        import multiprocessing as mp
        # the expensive runs first, so the pool ends together
        todo.sort(key=lambda a: -a[1].N)
        with mp.get_context("fork").Pool(procs) as pool:
            for k, s in pool.imap_unordered(_one, todo, chunksize=4):
                self.runs[k] = s
        self.dirty = True
        self.save()

    def run_once(self, case, params, rule, series_dt, cut_at=0):
        s = self.runs.get(_key(case, params.N, cut_at))
        if s is None:
            raise Missing(case, params.N, cut_at)
        return s.result


class Missing(Exception):
    """A run the store lacks (made in parallel, then the replay is repeated)."""

    def __init__(self, case, N: int, cut_at: int = 0):
        super().__init__(f"{case} at N = {N}" + (f", cut at {cut_at} contacts" if cut_at else ""))
        self.case, self.N, self.cut_at = case, N, cut_at


def replay_all(cases, params, store: Store, procs: int) -> list:
    """``replay`` of every case, the runs the store lacks made in parallel rounds."""
    while True:
        out, missing = [], defaultdict(list)
        for c in cases:
            try:
                out.append(replay(c, params, store))
            except Missing as m:
                missing[(m.N, m.cut_at)].append(m.case)
        if not missing:
            return out
        for (N, cut_at), cs in missing.items():
            store.fill(cs, (N,), procs, cut_at)


# ----------------------------------------------------------------------------- replay
@dataclass
class Replay:
    result: object               # the controlled CaseResult
    runs: list                   # the N of every run made, in order
    node_steps: float            # sum of N x steps over them
    seconds: float               # sum of their recorded call times
    trail: list                  # per level passed: (N, terms dict, reasons tuple)


def terms(fine, half, quarter) -> dict:
    """The parts of kernel.refine.estimate (dp_norm units, before the floors)."""
    from kernel import refine as R
    ratio = 2.0 ** R.ORDER - 1.0
    t = {"e_pair": R.SAFETY * abs(fine.dp_norm - half.dp_norm) / ratio, "e_prev": 0.0,
         "outcome": outcome_diff(fine, half)}
    if quarter is not None and math.isfinite(quarter.dp_norm):
        t["e_prev"] = R.SAFETY * abs(half.dp_norm - quarter.dp_norm) / ratio / 2.0 ** R.ORDER
    return t


def outcome_diff(a, b) -> float:
    from kernel import refine as R
    return abs(a.dp_norm - b.dp_norm) if R.outcome(a) != R.outcome(b) else 0.0


def reasons(fine, est: float, t: dict, params) -> tuple:
    """Why ``fine`` is not accepted (empty: accepted): every failing condition, and for
    an estimate above the tolerance the term that set it."""
    from kernel import refine as R
    out = []
    if est > params.dp_tolerance:
        floor = R.MULTI_FLOOR if fine.n_contacts >= 2 else R.FLOOR
        parts = {"e_pair": t["e_pair"], "e_prev": t["e_prev"], "outcome": t["outcome"],
                 ("MULTI_FLOOR" if fine.n_contacts >= 2 else "FLOOR"): floor}
        out.append(max(parts, key=parts.get))
    if fine.steps < R.MIN_STEPS:
        out.append("MIN_STEPS")
    if fine.n_contacts >= 2 and fine.N < params.N_multi:
        out.append("N_multi")
    return tuple(out)


def replay(case, params, store: Store) -> Replay:
    from kernel import GroupRule
    from kernel import refine as R
    made, cuts = [], {}

    def run_once(c, p, rule, series_dt, cut_at=0):
        made.append(p.N)
        cuts[p.N] = cut_at
        return store.run_once(c, p, rule, series_dt, cut_at)

    res = R.controlled(case, params, GroupRule(), 0.0, run_once)
    got = {N: store.runs[_key(case, N, cuts[N])] for N in made}
    trail = []
    # the levels the case passed through: each fine run with its two companions
    fines = [N for N in made if N >= params.N]
    for N in fines:
        f = got[N].result
        h = got.get(R.coarser(N))
        q = got.get(R.coarser(R.coarser(N)))
        if h is None:
            continue
        t = terms(f, h.result, q.result if q else None)
        est = R.estimate(f, h.result, q.result if q else None)
        trail.append((N, t, est, reasons(f, est, t, params)))
    return Replay(res, made, sum(N * got[N].result.steps for N in made),
                  sum(got[N].seconds for N in made), trail)


# ----------------------------------------------------------------------------- reports
def grid_cases():
    from sweep.grid import default_grid
    g = default_grid()
    return [g.case(f) for f in g.kept_indices()]


def cause_table(reps: list[Replay]) -> str:
    """Counts per level of the reason a case was refined past it."""
    by_level: dict[int, Counter] = defaultdict(Counter)
    single: dict[int, Counter] = defaultdict(Counter)
    for rp in reps:
        for N, t, est, why in rp.trail:
            if why and N != rp.result.N:         # refined past N
                for w in why:
                    by_level[N][w] += 1
                single[N]["+".join(why)] += 1
    names = ["e_pair", "e_prev", "outcome", "MULTI_FLOOR", "FLOOR", "MIN_STEPS", "N_multi"]
    rows = [[N, sum(single[N].values())] + [by_level[N][w] for w in names]
            for N in sorted(by_level)]
    out = [C.md_table(["refined past N", "cases"] + names, rows), "",
           "Combinations (every failing condition of a case at that level):", ""]
    for N in sorted(single):
        out.append(f"- N = {N}: " + ", ".join(f"{k} {v}" for k, v in single[N].most_common()))
    return "\n".join(out)


def cost_line(reps: list[Replay], store: Store, cases) -> str:
    off = [store.runs[_key(c, 81)] for c in cases]
    ns_off = sum(81 * s.result.steps for s in off)
    t_off = sum(s.seconds for s in off)
    ns = sum(r.node_steps for r in reps)
    t = sum(r.seconds for r in reps)
    fin = Counter(r.result.N for r in reps)
    return (f"node-steps {ns:.4g} = {ns / ns_off:.2f} x one run at N = 81; recorded time "
            f"{t:.1f} s = {t / t_off:.2f} x ({t_off:.1f} s); runs {sum(len(r.runs) for r in reps)}; "
            f"final N: " + ", ".join(f"{N}: {fin[N]}" for N in sorted(fin))
            + f"; not met: {sum(r.result.dp_converged == 0 for r in reps)}")


def bench_summary(store: Store, params) -> tuple[str, dict]:
    """speed_vs_error's summary of the default options on the benchmark set (replayed)."""
    import speed_vs_error as S
    refs, _ = S.load_reference(C.HERE / "reference.nc")
    rows = []
    for ref in refs:
        rp = replay(ref["bc"].case, params, store)
        rows.append({**S.row(ref, rp.result, rp.seconds, 1), "ns": rp.node_steps})
    kinds = {"sample", "regime", "named"}
    parts = {"grid, converged ref": [r for r in rows if r["ref"]["bc"].kind in kinds
                                     and r["ref"]["ref_converged"]],
             "grid, ref not converged": [r for r in rows if r["ref"]["bc"].kind in kinds
                                         and not r["ref"]["ref_converged"]],
             "all": rows}
    head = ["part", "cases", "node-steps", "intact p99 rel", "first-rupt p99 abs",
            "agree", "coverage", "max true/est", "final N", "targets"]
    table = []
    for name, rs in parts.items():
        s = S.summarize(rs)
        table.append([name, s["n"], f"{sum(r['ns'] for r in rs):.3g}", S.pct_s(s["intact_p99"]),
                      C.fmt(s["first_p99"], ".2e"), f"{s['agree']}/{s['n']}",
                      S.pct_s(s["coverage"]), C.fmt(s["ratio_max"], ".2f"), S.n_dist(s["N"]),
                      "pass" if s["pass"] else "fail"])
    return C.md_table(head, table), {r["ref"]["bc"].name: r for r in rows}


# ----------------------------------------------------------------------------- what-if rules
@dataclass(frozen=True)
class Rule:
    """A variant of the error control, replayed with the real code: options changed
    (``params``), constants of kernel/refine.py changed (``consts``), the quarter companion
    left out below ``quarter_min`` nodes (no e_prev from it), and, with ``intact_multi``,
    an intact multi-contact case not held to ``N_multi``."""
    label: str
    params: tuple = ()
    consts: tuple = ()
    quarter_min: int = 0
    intact_multi: bool = False
    quarter_same_outcome: bool = False  # no e_prev where the quarter's outcome differs


RULES = (
    Rule("default (as committed)"),
    Rule("N_multi 161 (the default until the held-out check)", params=(("N_multi", 161),)),
    Rule("before: dp_tolerance 2e-3, no e_prev where the quarter's outcome differs",
         params=(("dp_tolerance", 2e-3),), quarter_same_outcome=True),
    Rule("no e_prev where the quarter's outcome differs", quarter_same_outcome=True),
    Rule("dp_tolerance 2e-3", params=(("dp_tolerance", 2e-3),)),
    Rule("dp_tolerance 3e-3", params=(("dp_tolerance", 3e-3),)),
    Rule("dp_tolerance 6e-3", params=(("dp_tolerance", 6e-3),)),
    Rule("no e_prev from a quarter below 81 nodes", quarter_min=81),
    Rule("no e_prev at all", quarter_min=10 ** 9),
    Rule("SAFETY 1.5", consts=(("SAFETY", 1.5),)),
    Rule("SAFETY 1.0", consts=(("SAFETY", 1.0),)),
    Rule("N_multi 81 (multi-contact cases not held)", params=(("N_multi", 81),)),
    Rule("intact multi-contact cases not held to N_multi", intact_multi=True),
    Rule("N_max 321", params=(("N_max", 321),)),
    Rule("levels 121, 241, 481 (N 121, N_multi 121, N_max 481)",
         params=(("N", 121), ("N_multi", 121), ("N_max", 481))),
    Rule("levels 61 .. 481 (N 61, N_multi 121, N_max 481)",
         params=(("N", 61), ("N_multi", 121), ("N_max", 481))),
    Rule("start at N_multi (N 161)", params=(("N", 161),)),
)


class applied:
    """Context: kernel.refine patched to follow ``rule`` (restored on exit)."""

    def __init__(self, rule: Rule):
        self.rule = rule

    def __enter__(self):
        from kernel import refine as R
        self.saved = {name: getattr(R, name) for name in ("estimate", "accepted")
                      + tuple(k for k, _ in self.rule.consts)}
        for k, v in self.rule.consts:
            setattr(R, k, v)
        est0, acc0, rule = self.saved["estimate"], self.saved["accepted"], self.rule
        if rule.quarter_min:
            R.estimate = lambda f, h, q: est0(f, h, q if q is None or q.N >= rule.quarter_min
                                              else None)
        if rule.quarter_same_outcome:
            R.estimate = lambda f, h, q: est0(f, h, q if q is None or R.outcome(q) ==
                                              R.outcome(h) else None)
        if rule.intact_multi:
            R.accepted = lambda f, est, p: acc0(
                f, est, p.replace(N_multi=min(p.N_multi, f.N)) if f.status == "ok" else p)
        return self

    def __exit__(self, *exc):
        from kernel import refine as R
        for k, v in self.saved.items():
            setattr(R, k, v)


def finer_check(cases, reps, store: Store, procs: int) -> dict:
    """The reported run against a run at twice its segments, over the grid (no reference
    exists there): |d(N) - d(2N)|, about 3/4 of d(N)'s error where the levels converge at
    order 2, more where d(2N) is itself off (multi-contact cases).  Intact: relative."""
    from kernel import refine as R
    import numpy as np
    need = defaultdict(list)
    for c, rp in zip(cases, reps):
        need[R.finer(rp.result.N)].append(c)
    for N, cs in need.items():
        store.fill(cs, (N,), procs)
    intact, first, within, ratio = [], [], [], []
    for c, rp in zip(cases, reps):
        r = rp.result
        f = store.runs[_key(c, R.finer(r.N))].result
        e = abs(r.dp_norm - f.dp_norm)
        if r.status == "ok":
            intact.append(e / abs(f.dp_norm))
        elif r.rupture_contact == 1:
            first.append(e)
        within.append(e <= r.dp_norm_error)
        ratio.append(e / r.dp_norm_error)
    return {"intact_p99": float(np.percentile(intact, 99)), "intact_max": max(intact),
            "first_p99": float(np.percentile(first, 99)), "first_max": max(first),
            "within": float(np.mean(within)), "ratio_max": max(ratio)}


def class_cost(cases, reps, store: Store) -> str:
    """Node-steps per class of case (status, contact of the break, contacts) and final N."""
    ns_off = sum(81 * store.runs[_key(c, 81)].result.steps for c in cases)
    cost, count = defaultdict(float), Counter()
    for rp in reps:
        r = rp.result
        k = (r.status, r.rupture_contact if r.status == "ruptured" else "-",
             "1" if r.n_contacts < 2 else ">= 2", r.N)
        cost[k] += rp.node_steps / ns_off
        count[k] += 1
    rows = [[*k, count[k], f"{cost[k]:.2f}"] for k in sorted(cost, key=str)]
    return C.md_table(["status", "broke in contact", "contacts", "final N", "cases",
                       "node-steps / (one run at 81, all cases)"], rows)


def floor_line(cases, store: Store, procs: int) -> str:
    """The least any rule of this structure can cost: every case accepted at its first
    admissible level (any estimate accepted; MIN_STEPS and N_multi still hold), replayed."""
    from kernel import ModelParams
    p = ModelParams().replace(dp_tolerance=1e9)
    ns_off = sum(81 * store.runs[_key(c, 81)].result.steps for c in cases)
    ns = sum(rp.node_steps for rp in replay_all(cases, p, store, procs))
    return (f"Least cost of any rule with these companions and N_multi = {p.N_multi} (every "
            f"case accepted at its first admissible level): {ns / ns_off:.2f} x one run at "
            "N = 81.")


def verdict(s: dict) -> str:
    """The accuracy targets (speed_vs_error's pass) and the estimator's honesty: coverage
    >= 95 %, no error above 3x its estimate."""
    honest = s["coverage"] >= 0.95 and s["ratio_max"] <= 3.0
    if s["pass"] and honest:
        return "pass"
    return "**fail** (" + ", ".join((["accuracy"] if not s["pass"] else [])
                                    + (["honesty"] if not honest else [])) + ")"


def variants_table(rules, cases, store: Store, procs: int) -> str:
    import cases as K
    import speed_vs_error as S
    from kernel import ModelParams
    refs, _ = S.load_reference(C.HERE / "reference.nc")
    bench = [r["bc"].case for r in refs]
    ns_off = sum(81 * store.runs[_key(c, 81)].result.steps for c in cases)
    rows = []
    for rule in rules:
        with applied(rule):
            p = ModelParams().replace(**dict(rule.params))
            reps = replay_all(cases, p, store, procs)
            replay_all(bench, K.PARAMS.replace(**dict(rule.params)), store, procs)
            _, by = bench_summary(store, K.PARAMS.replace(**dict(rule.params)))
            fc = finer_check(cases, reps, store, procs)
        fin = Counter(r.result.N for r in reps)
        kinds = {"sample", "regime", "named"}
        conv = [by[r["bc"].name] for r in refs if r["bc"].kind in kinds and r["ref_converged"]]
        sc, sa = S.summarize(conv), S.summarize(list(by.values()))
        rows.append([rule.label, f"{sum(r.node_steps for r in reps) / ns_off:.2f}",
                     S.n_dist(fin), sum(r.result.dp_converged == 0 for r in reps),
                     S.pct_s(sc["intact_p99"]), C.fmt(sc["first_p99"], ".2e"),
                     f"{sc['agree']}/{sc['n']}", S.pct_s(sc["coverage"]),
                     C.fmt(sc["ratio_max"], ".2f"), verdict(sc),
                     S.pct_s(sa["coverage"]), C.fmt(sa["ratio_max"], ".2f"),
                     f"{sa['agree']}/{sa['n']}",
                     S.pct_s(fc["intact_p99"]), C.fmt(fc["first_p99"], ".2e"),
                     S.pct_s(fc["within"]), C.fmt(fc["ratio_max"], ".2f")])
    return C.md_table(["rule", "grid node-steps (x off, N=81)", "grid final N", "grid not met",
                       "conv.: intact p99 rel", "conv.: first-rupt p99 abs", "conv.: agree",
                       "conv.: coverage", "conv.: max true/est", "conv.: targets and honesty",
                       "all: coverage", "all: max true/est", "all: agree",
                       "grid vs 2N: intact p99 rel", "grid vs 2N: first-rupt p99 abs",
                       "grid vs 2N: within est", "grid vs 2N: max diff/est"], rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", type=Path, default=DEFAULT_STORE,
                    help="file of the single runs (default %(default)s)")
    ap.add_argument("--procs", type=int, default=2, help="processes making runs")
    ap.add_argument("--csv", type=Path, help="write the per-case trail of the grid cases")
    ap.add_argument("--no-variants", action="store_true", help="the default rule only")
    args = ap.parse_args(argv)
    from kernel import ModelParams, warm_up
    warm_up()
    digest0 = C.kernel_digest()
    head = C.machine_block("Error control replayed over the default grid: why cases are "
                           "refined, what other rules would cost")
    params = ModelParams()
    store = Store(args.store, ModelParams(max_R_D=7.0, dp_tolerance=0.0))
    cases = grid_cases()
    store.fill(cases, (21, 41, 81), args.procs)
    out = []
    for rule in (RULES[0], RULES[1]):       # the default, and the one before it
        with applied(rule):
            p = params.replace(**dict(rule.params))
            reps_rule = replay_all(cases, p, store, args.procs)
        out += [f"## Default grid ({len(cases)} cases), {rule.label}: dp_tolerance "
                f"{p.dp_tolerance:g}, N {p.N} .. {p.N_max}, N_multi {p.N_multi}", "",
                cost_line(reps_rule, store, cases), "",
                "Why a case was refined past a level (the term that set an estimate above "
                "the tolerance; MIN_STEPS, N_multi: the other conditions of acceptance):", "",
                cause_table(reps_rule), "", "Where the node-steps go:", "",
                class_cost(cases, reps_rule, store), ""]
        if rule is RULES[0]:
            reps = reps_rule
    out += [floor_line(cases, store, args.procs)]
    if args.csv:
        with args.csv.open("w") as f:
            f.write("D_b,D_t,v_in,n_contacts,final_N,N,e_pair,e_prev,outcome,estimate,why\n")
            for c, rp in zip(cases, reps):
                for N, t, est, why in rp.trail:
                    f.write(f"{c.D_b:.4f},{c.D_t},{c.v_in},{rp.result.n_contacts},"
                            f"{rp.result.N},{N},{t['e_pair']:.3g},{t['e_prev']:.3g},"
                            f"{t['outcome']:.3g},{est:.3g},{'+'.join(why)}\n")
    if not args.no_variants:
        import cases as K
        store.fill([b.case for b in K.all_cases()], (21, 41, 81), args.procs)
        out += ["", "## Rules replayed: grid cost, benchmark accuracy and honesty, grid "
                "self-consistency", "",
                "Grid node-steps: the loops' work over the 1386 cases against one run per "
                "case at N = 81.  Converged: the grid cases of the benchmark set with a "
                "converged reference (speed_vs_error.py's targets: intact p99 <= 0.1 %, first-contact "
                "ruptures p99 <= 0.002, status/group/zone identical, and the estimator: "
                "coverage >= 95 %, true/estimate <= 3); all: the whole set, references "
                "converged or not (coverage allows for the reference's own error).  Grid "
                "vs 2N: every grid case's reported dp_norm against a run at twice its "
                "segments (no reference exists on the grid: about 3/4 of the error where "
                "the levels converge, more where the finer run is itself off).  The "
                "benchmark's figures are those the constants were chosen on; the grid "
                "check is the only one on cases outside the sample.  Every rule is the "
                "committed default with the one change its label names.", "",
                variants_table(RULES, cases, store, args.procs)]
    store.save()
    C.publish(head, out, digest0, "refine_replay")
    return 0


if __name__ == "__main__":
    sys.exit(main())
