#!/usr/bin/python3
"""How the cost grows with the network: reads revreplay_bench's JSON output of the Scaling
benchmarks (tests/bench/bench_scaling.cpp) and prints a markdown table of CPU seconds per
simulated second, per engine and phase (and for the whole trace: the integration plus building
the engine and the transitions at the phase changes), against the place cells N (at A = 72) and the action
cells A (at N = 100), with the exponent b of cost ~ N^b (and ~ A^b) fitted by least squares on
log-log.

  build/tests/revreplay_bench --benchmark_filter=Scaling --benchmark_format=json > scaling.json
  /usr/bin/python3 scripts/scaling.py scaling.json
"""
import json
import math
import sys

PHASES = (("explore", "cpu_s_per_sim_s_explore"), ("reward", "cpu_s_per_sim_s_reward"),
          ("whole trace", "cpu_s_per_sim_s_whole"))


def fit_exponent(xs, ys):
    """b of y = a x^b, least squares on (log x, log y); None with fewer than two points."""
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None


def load(path):
    with open(path) as f:
        data = json.load(f)
    rows = {}
    for b in data.get("benchmarks", []):
        name = b.get("run_name", b["name"])
        if not name.startswith("BM_Scaling/") or b.get("run_type", "iteration") != "iteration":
            continue
        _, _series, engine, _n, _a = name.split("/")[:5]
        rows[(engine, int(b["N"]), int(b["A"]))] = b
    return rows


def main(argv):
    if len(argv) != 2:
        sys.stderr.write(__doc__)
        return 2
    rows = load(argv[1])
    if not rows:
        sys.stderr.write("%s: no BM_Scaling results\n" % argv[1])
        return 1
    engines = [e for e in ("published", "euler", "cvode") if any(k[0] == e for k in rows)]
    Ns = sorted({k[1] for k in rows if k[2] == 72})
    As = sorted({k[2] for k in rows if k[1] == 100})
    out = []
    head = (["engine", "phase"] + ["N = %d" % n for n in Ns] + ["b (N)", "b (last two N)"] +
            ["A = %d" % a for a in As if a != 72] + ["b (A)"])
    out.append("| " + " | ".join(head) + " |")
    out.append("|" + "---|" * len(head))
    for e in engines:
        for phase, key in PHASES:
            cn = [rows[(e, n, 72)][key] if (e, n, 72) in rows else None for n in Ns]
            ca = [rows[(e, 100, a)][key] if (e, 100, a) in rows else None for a in As]
            bn = fit_exponent([n for n, c in zip(Ns, cn) if c], [c for c in cn if c])
            ba = fit_exponent([a for a, c in zip(As, ca) if c], [c for c in ca if c])
            cell = lambda v: "%.3g" % v if v is not None else ""  # noqa: E731
            last = fit_exponent(Ns[-2:], cn[-2:]) if len(Ns) >= 2 and all(cn[-2:]) else None
            line = [e, phase] + [cell(c) for c in cn] + [("%.2f" % bn) if bn is not None else "",
                                                         ("%.2f" % last) if last is not None else ""]
            line += [cell(c) for a, c in zip(As, ca) if a != 72] + [("%.2f" % ba) if ba is not None else ""]
            out.append("| " + " | ".join(line) + " |")
    print("CPU s per simulated s (columns N: A = 72, constant field density; columns A: N = 100);"
          " b: the exponent of cost ~ N^b (A^b) fitted on all points, and between the last two N\n")
    print("\n".join(out))
    # The active set's size beside the full state (CVODE): what it integrates.
    if any(k[0] == "cvode" for k in rows):
        print("\nCVODE's mean integrated state against the full state:\n")
        print("| N | A | mean state | full state | steps per sim s |")
        print("|---|---|---|---|---|")
        for (e, n, a), b in sorted(rows.items(), key=lambda kv: (kv[0][2], kv[0][1])):
            if e == "cvode":
                print("| %d | %d | %.0f | %.0f | %.0f |" % (n, a, b["mean_state"], b["full_state"], b["steps_per_sim_s"]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
