"""Do the protocol's small cells bounce at f/2, and are they stationary by 1.5 s?

The `eos` and `eos-dense` tasks run 1.5 s and average 0.3-1.5 s. This
script reads small-cell logs of the same configs and seeds run for longer
(`granlog run --config ../base-eos.toml --set drive.amplitude_d=A --set
particles.volume_fraction=PHI --seed S --duration 8`; the first 1.5 s are
the protocol task's, bit for bit) and gives, per log:
- `p_protocol_span_pa` over the protocol's span and `p_stationary_pa` over
  --stationary-from-s to the end, each with an error from blocks of 10 drive periods;
- `alternation_pa` in 0.5 s blocks: |mean of (-1)^k (P_k - mean)| over the
  block's drive periods, the f/2 bounce's amplitude (a bed locked at f/2
  holds it; a steady bed gives a fraction of a pascal), and `bouncing`,
  whether the stationary part's mean alternation is above --bounce-pa.

With --eos A=TABLE (repeatable) it also redoes the equal areas
(`granlog analyze maxwell --phi-max 0.25`) on the protocol's table and on
the same table with the rows of every density these logs cover with all
the row's seeds (its `n_runs`) replaced by the logs' stationary means (mean
over seeds, error their standard error), and, where the logs at one density
split into bouncing and steady seeds, with each branch alone.

    python3 smallcells.py --out smallcells.json [--eos A=TABLE.csv ... [--plot smallcells.png]] A:PHI:SEED=RUN.mcap ...
"""
import argparse, csv, json, os, subprocess, sys, tempfile

import numpy as np

from bounce import pressure, refuse_overwrite

PROTOCOL_SPAN = (0.3, 1.5)
# Blocks of an even number of drive periods, so that an f/2 bounce cancels
# within each block instead of adding to the blocks' scatter.
BLOCK_PERIODS = 10
ALT_BLOCK_S = 0.5


def span(t, p, lo, hi, f_drive):
    x = p[(t > lo + 1e-9) & (t <= hi + 1e-9)]
    nb = BLOCK_PERIODS
    m = [x[i:i + nb].mean() for i in range(0, len(x) - nb + 1, nb)]
    return float(x.mean()), float(np.std(m, ddof=1) / np.sqrt(len(m)))


def alternation(t, p, f_drive):
    out = []
    for k in range(int(round(t[-1] / ALT_BLOCK_S))):
        x = p[(t > k * ALT_BLOCK_S + 1e-9) & (t <= (k + 1) * ALT_BLOCK_S + 1e-9)]
        sign = (-1.0) ** np.arange(len(x))
        out.append(float(abs(np.mean((x - x.mean()) * sign))))
    return out


def maxwell(granlog, table):
    done = subprocess.run([granlog, "analyze", "maxwell", table, "--phi-max", "0.25", "--json"],
                          capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["no message"])[-1]}
    d = json.loads(done.stdout)
    keys = ("p_ea_pa", "p_ea_err_pa", "phi_gas", "phi_gas_err", "phi_liquid", "phi_liquid_err", "fit_chi2_per_dof")
    return {k: d[k] for k in keys}


def variants(a, amplitude, eos, runs, tmp):
    rows = list(csv.DictReader(open(eos)))
    fields = list(rows[0].keys())
    mine = [r for r in runs if abs(r["amplitude_d"] - amplitude) < 1e-9]
    by_phi = {}
    for r in mine:
        by_phi.setdefault(round(r["phi"], 4), []).append(r)

    def pooled(rs):
        xs = [r["p_stationary_pa"] for r in rs]
        # One seed (a branch alone): its block error.
        err = float(np.std(xs, ddof=1) / np.sqrt(len(xs))) if len(xs) > 1 else rs[0]["p_stationary_err_pa"]
        return float(np.mean(xs)), err

    def table(name, repl):
        path = os.path.join(tmp, f"a{amplitude}-{name}.csv")
        found = set()
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            for row in rows:
                row = dict(row)
                phi = round(float(row["phi"]), 4)
                if phi in repl:
                    row["p_pa"], row["p_err_pa"] = repl[phi]
                    found.add(phi)
                w.writerow(row)
        if found != set(repl):
            sys.exit(f"smallcells.py: {eos} has no row at phi {sorted(set(repl) - found)}")
        return path

    # A row is replaced only where the logs hold as many seeds as it pools.
    n_runs = {round(float(r["phi"]), 4): int(r["n_runs"]) for r in rows}
    by_phi = {phi: rs for phi, rs in by_phi.items() if len(rs) >= n_runs.get(phi, 1 << 30)}
    stationary = {phi: pooled(rs) for phi, rs in by_phi.items()}
    out = [{"name": "protocol rows", "replaced": {}, **maxwell(a.granlog, eos)},
           {"name": "stationary rows", "replaced": {str(k): v for k, v in stationary.items()},
            **maxwell(a.granlog, table("stationary", stationary))}]
    for phi, rs in by_phi.items():
        branches = {b: [r for r in rs if r["bouncing"] == b] for b in (True, False)}
        if all(branches.values()):
            for b, sel in branches.items():
                repl = {**stationary, phi: pooled(sel)}
                name = f"stationary rows, phi {phi} {'bouncing' if b else 'steady'} seeds only"
                out.append({"name": name, "replaced": {str(k): v for k, v in repl.items()},
                            **maxwell(a.granlog, table(name.replace(" ", "_").replace(",", ""), repl))})
    return out


def plot(result, tables, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    amps = [amp for amp, _ in tables]
    rows_n = (len(amps) + 2) // 2
    fig, axes = plt.subplots(rows_n, 2, figsize=(11, 4.4 * rows_n), squeeze=False)
    axes = list(axes.flat)
    for extra in axes[len(amps) + 1:]:
        extra.set_visible(False)
    axes = axes[:len(amps) + 1]
    for ax, (amp, table) in zip(axes, tables):
        rows = list(csv.DictReader(open(table)))
        phi = np.array([float(r["phi"]) for r in rows])
        p = np.array([float(r["p_pa"]) for r in rows])
        e = np.array([float(r["p_err_pa"]) for r in rows])
        m = phi <= 0.26
        ax.errorbar(phi[m], p[m], yerr=e[m], fmt="s", ms=4, color="0.5", mfc="none", capsize=2,
                    label="protocol rows (1.5 s, 0.3 s skipped)")
        mine = [r for r in result["runs"] if abs(r["amplitude_d"] - amp) < 1e-9]
        for bouncing, mk in ((True, "o"), (False, "D")):
            sel = [r for r in mine if r["bouncing"] == bouncing]
            ax.errorbar([r["phi"] for r in sel], [r["p_stationary_pa"] for r in sel],
                        yerr=[r["p_stationary_err_pa"] for r in sel], fmt=mk, ms=5, capsize=2,
                        color="C3" if bouncing else "C0",
                        label=f"8 s runs, {result['stationary_from_s']:g} s on: {'bed bouncing at f/2' if bouncing else 'steady'}")
        ea = next(e for e in result["equal_areas"] if abs(e["amplitude_d"] - amp) < 1e-9)
        ax.axhline(ea["variants"][0]["p_ea_pa"], color="k", lw=0.8, ls=":", label="P_EA of the protocol rows")
        ax.set_xlabel("φ")
        ax.set_ylabel("P (Pa)")
        ax.set_title(f"A = {amp:g} d, small cells")
        ax.legend(fontsize=7, loc="upper left")
    ax = axes[-1]
    t = (np.arange(len(result["runs"][0]["alternation_pa"])) + 0.5) * result["alternation_block_s"]
    for r in result["runs"]:
        if r["amplitude_d"] == amps[-1] and 0.185 < r["phi"] < 0.205:
            ax.plot(t[:len(r["alternation_pa"])], r["alternation_pa"], marker="o", ms=3,
                    label=f"A {r['amplitude_d']:g} d, φ {r['phi']:g}, seed {r['seed']}")
    ax.axvspan(*result["protocol_span_s"], color="0.9", label="the protocol's averaged span")
    ax.set_xlabel("t (s)")
    ax.set_ylabel(f"f/2 alternation of P in {result['alternation_block_s']:g} s blocks (Pa)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("logs", nargs="+", help="A:PHI:SEED=RUN.mcap")
    ap.add_argument("--frequency-hz", type=float, default=60.0)
    ap.add_argument("--stationary-from-s", type=float, default=2.0)
    ap.add_argument("--bounce-pa", type=float, default=3.0, help="mean alternation above which a bed bounces")
    ap.add_argument("--eos", action="append", default=[], help="A=TABLE: the protocol's EOS table at amplitude A d (collect/eos-eos-K.csv)")
    ap.add_argument("--granlog", default="granlog")
    ap.add_argument("--out", required=True)
    ap.add_argument("--plot", help="P against phi per --eos amplitude, and the onset of the bounce")
    ap.add_argument("--force", action="store_true", help="overwrite --out and --plot")
    a = ap.parse_args()
    refuse_overwrite("smallcells.py", (a.out, a.plot), a.force)
    if a.plot and not a.eos:
        sys.exit("smallcells.py: --plot draws the --eos amplitudes: give at least one")
    tables = []
    for spec in a.eos:
        amp, _, table = spec.partition("=")
        try:
            tables.append((float(amp), table))
        except ValueError:
            sys.exit(f"smallcells.py: --eos '{spec}' is not A=TABLE.csv")
        if not os.path.exists(table):
            sys.exit(f"smallcells.py: no EOS table {table}")
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in a.logs:
            label, _, log = spec.partition("=")
            try:
                amp, phi, seed = label.split(":")
                amp, phi, seed = float(amp), float(phi), int(seed)
            except ValueError:
                sys.exit(f"smallcells.py: '{spec}' is not A:PHI:SEED=RUN.mcap")
            t, p = pressure(a.granlog, log, tmp)
            if t[-1] < a.stationary_from_s + 2.0:
                sys.exit(f"smallcells.py: {log} ends at {t[-1]:.2f} s, too short for a stationary span")
            pp, pe = span(t, p, *PROTOCOL_SPAN, a.frequency_hz)
            sp, se = span(t, p, a.stationary_from_s, t[-1], a.frequency_hz)
            alt = alternation(t, p, a.frequency_hz)
            late = float(np.mean(alt[int(round(a.stationary_from_s / ALT_BLOCK_S)):]))
            runs.append({"amplitude_d": amp, "phi": phi, "seed": seed, "log": os.path.basename(log),
                         "end_time_s": float(t[-1]),
                         "p_protocol_span_pa": pp, "p_protocol_span_err_pa": pe,
                         "p_stationary_pa": sp, "p_stationary_err_pa": se,
                         "alternation_pa": alt, "alternation_stationary_pa": late,
                         "bouncing": late > a.bounce_pa})
            print(f"A {amp} d phi {phi} seed {seed}: P {pp:.2f} ± {pe:.2f} (0.3-1.5 s), {sp:.2f} ± {se:.2f} "
                  f"({a.stationary_from_s:g} s on), alternation {late:.2f} Pa", file=sys.stderr)
        result = {"protocol_span_s": PROTOCOL_SPAN, "stationary_from_s": a.stationary_from_s,
                  "block_periods": BLOCK_PERIODS, "alternation_block_s": ALT_BLOCK_S, "bounce_pa": a.bounce_pa, "runs": runs}
        result["equal_areas"] = [{"amplitude_d": amp, "eos_table": os.path.basename(table),
                                  "variants": variants(a, amp, table, runs, tmp)} for amp, table in tables]
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    if a.plot:
        plot(result, tables, a.plot)


if __name__ == "__main__":
    main()
