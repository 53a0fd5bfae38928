"""mtlc against RTAMT (discrete-time offline evaluation) on the four formulas of
benches/semantics.rs, from numpy arrays, in one run: samples/s of both, and where the two
robustness values agree.

Usage: python rtamt_vs_mtlc.py [--rtamt-max M] [N ...]   (default N: 1000000 10000000)
       python rtamt_vs_mtlc.py --table                    (the Markdown table of the JSON)

Writes rtamt_vs_mtlc.json beside: {"rtamt_max_samples": M, "rows": [...]}, one row per
formula and sample count. RTAMT runs only on counts N <= M (default 1000000: its until manages
about 5,000 samples/s, so 10^7 samples would take over half an hour); the other rows carry
mtlc alone and say why in "rtamt".

RTAMT evaluates a bounded window that runs past the end of the trace over the samples there are
(its truncation semantics); mtlc's strong and weak robustness put the missing samples at -inf
and +inf. Both coincide on every index whose windows lie inside the trace (j <= H - L(phi)), so
agreement is counted there; the unbounded G(...) reaches the end from every index, and is
compared against mtlc's weak robustness only where RTAMT's truncated inner F's are decided
inside the trace, which is again j <= H - L(inner).
"""

import json
import pathlib
import sys
import time

import numpy as np

import mtlc

FORMULAS = [
    ("G[0,10](x>0)", "G[0, 10] (x > 0)", "always[0,10](x > 0)", 10),
    ("F[0,100](x>0.5)", "F[0, 100] (x > 0.5)", "eventually[0,100](x > 0.5)", 100),
    ("G(F[0,20](x>0) & F[0,6](y<0))", "G (F[0, 20] (x > 0) & F[0, 6] (y < 0))",
     "always(eventually[0,20](x > 0) and eventually[0,6](y < 0))", None),
    ("(x>0) U[0,50] (y>0)", "(x > 0) U[0, 50] (y > 0)", "(x > 0) until[0,50] (y > 0)", 50),
]


def trace(n):
    state = np.uint64(0x2545F4914F6CDD1D)
    rng = np.random.default_rng(int(state))
    t = np.arange(n) * 0.01
    x = np.sin(0.7 * t) + 0.3 * (rng.random(n) - 0.5)
    y = np.cos(0.23 * t) + 0.3 * (rng.random(n) - 0.5)
    return x, y


def cpu(f):
    t0 = time.process_time()
    out = f()
    return out, time.process_time() - t0


def table(doc):
    lines = ["| formula | samples | mtlc M samples/s | RTAMT M samples/s | indices compared | agree |",
             "|---|---:|---:|---:|---:|---:|"]
    for r in doc["rows"]:
        if "rtamt_msps" in r:
            theirs = (f"{r['rtamt_msps']:.3f} | {r['compared']} | "
                      f"{100 * r['agree']:.2f} %")
        else:
            theirs = "not run | – | –"
        lines.append(f"| `{r['formula']}` | {r['samples']} | {r['mtlc_msps']:.2f} | {theirs} |")
    return "\n".join(lines)


def main():
    args = sys.argv[1:]
    out = pathlib.Path(__file__).with_name("rtamt_vs_mtlc.json")
    if args == ["--table"]:
        print(table(json.loads(out.read_text())))
        return
    rtamt_max = 1_000_000
    if args[:1] == ["--rtamt-max"]:
        rtamt_max = int(args[1])
        args = args[2:]
    sizes = [int(a) for a in args] or [1_000_000, 10_000_000]
    try:
        import rtamt
    except ImportError:
        rtamt = None
    rows = []
    for n in sizes:
        x, y = trace(n)
        steps = np.arange(n, dtype=float)
        for name, ours, theirs, length in FORMULAS:
            m = mtlc.compile(f"signal x, y;\nspec s = {ours};\n")
            r, c_m = cpu(lambda: m.check("s", {"x": x, "y": y}))
            row = {"formula": name, "samples": n, "mtlc_cpu_s": c_m, "mtlc_msps": n / c_m / 1e6}
            if rtamt is None:
                row["rtamt"] = "not installed"
            elif n > rtamt_max:
                row["rtamt"] = f"not run above {rtamt_max} samples (--rtamt-max)"
            else:
                spec = rtamt.StlDiscreteTimeSpecification()
                spec.declare_var("x", "float")
                spec.declare_var("y", "float")
                spec.spec = theirs
                spec.parse()
                data = {"time": steps.tolist(), "x": x.tolist(), "y": y.tolist()}
                out_r, c_r = cpu(lambda: spec.evaluate(data))
                theirs_rob = np.array([v for _, v in out_r], dtype=float)
                inside = n - (length if length is not None else 20)
                strong = r["robustness_strong"][:inside]
                weak = r["robustness_weak"][:inside]
                ours_rob = strong if length is not None else weak
                agree = float(np.mean(np.isclose(ours_rob, theirs_rob[:inside], atol=1e-9)))
                tail = theirs_rob[inside:]
                row.update({"rtamt_cpu_s": c_r, "rtamt_msps": n / c_r / 1e6,
                            "compared": int(inside), "agree": agree,
                            "tail_differs": int(np.sum(~np.isclose(
                                r["robustness_weak"][inside:], tail, atol=1e-9)))})
            print(json.dumps(row), flush=True)
            rows.append(row)
    doc = {"rtamt_max_samples": rtamt_max, "rows": rows}
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(table(doc))


if __name__ == "__main__":
    main()
