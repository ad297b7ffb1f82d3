"""What a step of each time stepping costs, and how many steps a case needs.

    python benchmarks/stepping_cost.py [--repeats 7]

For two multi-contact impacts of the default grid (the cases that dominate the sweep) at
N = 81, 321 and 641, one run each to the escape (``cut_at`` = 2: the contact phase, where
the sweep spends its time; the free stem follows on a 41-node chain), per stepping:
the step, the steps, the loop's time (best of ``--repeats`` calls, in the same process,
settings interleaved), ns per node-step (half chain: (N + 1)/2 nodes) and node-steps per
second.  The ratio column is each run's time against the explicit step's at the same N:
the whole cost of a case once its step and its per-step price are combined.  Cost per
accurate case (error control on, against converged references): speed_vs_error.py.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import _common as C  # noqa: E402

CASES = ((0.7132662250107106, 0.4, 12.5), (0.5758823822969722, 0.3, 10.0))
STEPPINGS = (("explicit", {}), ("implicit_bending", {}), ("implicit", {"step_factor": 1.0}),
             ("implicit", {}))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    from kernel import Case, ModelParams, warm_up
    from kernel.run import simulate_once
    digest0 = C.kernel_digest()
    head = C.machine_block("Cost of a step, by time stepping")
    warm_up()
    rows = []
    for D_b, D_t, v_in in CASES:
        case = Case(D_b, D_t, v_in)
        for N in (81, 321, 641):
            base = None
            runs = {}
            for name, kw in STEPPINGS:
                p = ModelParams(N=N, dp_tolerance=0.0, stepping=name, **kw)
                runs[(name, kw.get("step_factor", 3.0))] = p
            best = {k: float("inf") for k in runs}
            res = {}
            for _ in range(args.repeats):
                for k, p in runs.items():
                    r = simulate_once(case, p, cut_at=2)
                    best[k] = min(best[k], r.wall_time)
                    res[k] = r
            nh = (N - 1) // 2 + 1
            base = best[("explicit", 3.0)]
            for (name, f), r in res.items():
                t = best[(name, f)]
                label = name if name != "implicit" else f"implicit, step_factor {f:g}"
                rows.append((f"{D_b:.3f}/{D_t}/{v_in}", N, label, f"{r.dt:.3g}", r.steps,
                             f"{t * 1e3:.2f}", f"{t / r.steps / nh * 1e9:.1f}",
                             f"{r.steps * nh / t / 1e6:.1f}", f"{t / base:.2f}",
                             f"{r.dp_norm:.6f}"))
    table = C.md_table(("case D_b/D_t/v_in", "N", "stepping", "dt s", "steps", "loop ms",
                        "ns per node-step", "M node-steps/s", "time / explicit",
                        "dp_norm"), rows)
    print(head)
    C.publish(head, ["", table], digest0, "stepping_cost")
    return 0


if __name__ == "__main__":
    sys.exit(main())
