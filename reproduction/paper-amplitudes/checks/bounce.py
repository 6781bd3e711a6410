"""When does a long cell's bed bounce at half the drive frequency, and does it stop?

`analyze coexistence` gives one pair of numbers per run, over its averaged
span: the lag-1 and lag-2 autocorrelation of the whole-cell pressure's
window values, each less a 41-period running mean (docs/analysis.md). This
script computes the same two numbers in consecutive blocks of a log, from
t = 0, so that the onset (and any end) of the bouncing shows.

    python3 bounce.py --out bounce.json --plot bounce.png [--force] LABEL=RUN.mcap ...

It reads each log through `granlog export --format csv --topic /pressure`
(granlog on PATH, or --granlog), so it needs only numpy (and matplotlib for
--plot). A block of 3 s holds 180 drive periods; its two numbers use the
running mean of the whole series, as the analyzer does, and only the
windows whose 41-period neighbourhood lies inside the log. `span_lag1` and
`span_lag2` are the pair over every window after --span-from-s (10 s, the
protocol's transient), to set beside `analyze coexistence`'s.
"""
import argparse, csv, json, os, subprocess, sys, tempfile

import numpy as np

HALF = 20  # periods each side: the analyzer's 41-period running mean


def pressure(granlog, log, tmp):
    out = os.path.join(tmp, "p.csv")
    try:
        done = subprocess.run([granlog, "export", "--format", "csv", "--topic", "/pressure", log,
                               "--output", out, "--force"], stderr=subprocess.PIPE, text=True)
    except FileNotFoundError:
        sys.exit(f"bounce.py: no '{granlog}' to run (put granlog on PATH, or give --granlog)")
    if done.returncode != 0:
        last = done.stderr.strip().splitlines()[-1:] or ["no message"]
        sys.exit(f"bounce.py: granlog export failed on {log}: {last[0]}")
    with open(out) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t_s"]) for r in rows])
    p = np.array([float(r["p_pa"]) for r in rows])
    return t, p


def residuals(at, p):
    """p less its running mean over +-HALF periods; NaN where that reaches past the log."""
    r = np.full(len(p), np.nan)
    for i, a in enumerate(at):
        if a - HALF < at[0] or a + HALF > at[-1]:
            continue
        m = (at >= a - HALF) & (at <= a + HALF)
        r[i] = p[i] - p[m].mean()
    return r


def lag_corr(at, r, sel, lag):
    """sum r_a r_{a+lag} / pairs over var, pairs only between windows lag periods apart."""
    idx = np.flatnonzero(sel & ~np.isnan(r))
    if len(idx) < 10:
        return None
    var = np.mean(r[idx] ** 2)
    pos = {a: i for i, a in enumerate(at)}
    prods = [r[i] * r[pos[at[i] + lag]] for i in idx
             if at[i] + lag in pos and not np.isnan(r[pos[at[i] + lag]])]
    return float(np.mean(prods) / var) if len(prods) >= 3 and var > 0 else None


def refuse_overwrite(prog, paths, force):
    """Exit with a named error if an output exists and --force was not given."""
    for path in paths:
        if path and os.path.exists(path) and not force:
            sys.exit(f"{prog}: {path} exists (--force to overwrite)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("logs", nargs="+", help="LABEL=RUN.mcap")
    ap.add_argument("--block-s", type=float, default=3.0)
    ap.add_argument("--frequency-hz", type=float, default=60.0)
    ap.add_argument("--span-from-s", type=float, default=10.0,
                    help="also one pair over every window after this time (the analyzer's --skip)")
    ap.add_argument("--granlog", default="granlog")
    ap.add_argument("--out", required=True)
    ap.add_argument("--plot")
    ap.add_argument("--force", action="store_true", help="overwrite --out and --plot")
    a = ap.parse_args()
    refuse_overwrite("bounce.py", (a.out, a.plot), a.force)
    result = {"block_s": a.block_s, "running_mean_periods": 2 * HALF + 1,
              "span_from_s": a.span_from_s, "runs": []}
    with tempfile.TemporaryDirectory() as tmp:
        for spec in a.logs:
            label, _, log = spec.partition("=")
            if not log:
                sys.exit(f"bounce.py: '{spec}' is not LABEL=RUN.mcap")
            t, p = pressure(a.granlog, log, tmp)
            at = np.rint(t * a.frequency_hz).astype(int)
            r = residuals(at, p)
            blocks = []
            for k in range(int(np.floor(t[-1] / a.block_s + 1e-9))):
                lo, hi = k * a.block_s, (k + 1) * a.block_s
                sel = (t > lo) & (t <= hi + 1e-9)
                blocks.append({"t_start_s": lo, "t_end_s": hi,
                               "lag1": lag_corr(at, r, sel, 1), "lag2": lag_corr(at, r, sel, 2),
                               "p_mean_pa": float(p[sel].mean())})
            span = t > a.span_from_s + 1e-9
            result["runs"].append({"label": label, "log": os.path.basename(log),
                                   "end_time_s": float(t[-1]),
                                   "span_lag1": lag_corr(at, r, span, 1),
                                   "span_lag2": lag_corr(at, r, span, 2), "blocks": blocks})
            print(f"{label:>10} lag2 by block: " + " ".join(
                "  nan" if b["lag2"] is None else f"{b['lag2']:+.2f}" for b in blocks), file=sys.stderr)
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    if a.plot:
        plot(result, a.plot)


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(11, 4.5))
    for run in result["runs"]:
        mid = [(b["t_start_s"] + b["t_end_s"]) / 2 for b in run["blocks"]]
        l2 = [np.nan if b["lag2"] is None else b["lag2"] for b in run["blocks"]]
        soft = run["label"].startswith("soft")
        ax.plot(mid, l2, "--" if soft else "-", marker="o", ms=3, label=run["label"],
                color="black" if soft else None, lw=2 if soft else 1)
    ax.axvline(10, color="0.6", lw=0.8)
    ax.text(10.2, -0.15, "averaging starts", color="0.4", fontsize=8)
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"lag-2 autocorrelation of P in {result['block_s']:g} s blocks")
    ax.set_ylim(-0.3, 1.05)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
