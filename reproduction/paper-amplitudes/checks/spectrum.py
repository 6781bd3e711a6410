"""What does "lag 2 above lag 1" mark: an f/2 bounce, or a slow swing of the pressure?

`by_bed` calls a bed bouncing where the lag-2 autocorrelation of the
whole-cell pressure's window values is above the lag-1 one. Two different
motions pass that test: a bed locked at half the drive frequency (lag 1
near -1, lag 2 near +1) and a slow oscillation that the analyzer's 41-period
running mean leaves partly in place (lag 1 and lag 2 both near +1). This
script separates them on the same series, one value per drive period:

    python3 spectrum.py --out spectrum.json [--plot spectrum.png [--plot-labels L1,L2]] [--force] LABEL=RUN.mcap[@T0] ...

Per log, over the windows after T0 (default --span-from-s, 10 s), mean
removed, from the periodogram normalised so that its sum is the series'
mean square (Parseval):
- `f_half_line_pa`: the RMS within `--line-hz` of f/2 (with one window per
  period, f/2 sits at the Nyquist frequency);
- `f_half_floor_pa`: what a flat spectrum at the 5-15 Hz level would put in
  that band (the noise floor), and `f_half_over_floor`;
- `alternation_pa`: |mean of (-1)^k x_k| in 1 s blocks, averaged: the
  coherent f/2 amplitude (a locked bounce keeps it); `alternation_noise_pa`
  is its size for white noise at the floor's level, sqrt(2/pi) s/sqrt(60);
- `slow_pa`: the RMS below 2 Hz, where the breathing mode lies, and
  `slow_peak_hz`, `slow_peak_pa`: its largest line.
It reads the logs through `granlog export` (as bounce.py does) and needs
numpy, and matplotlib for --plot.
"""
import argparse, json, os, sys, tempfile

import numpy as np

from bounce import pressure, refuse_overwrite

BLOCK_S = 1.0


def periodogram(x, dt):
    """One-sided power per bin whose sum over bins > 0 is mean(x**2) of the mean-free x."""
    n = len(x)
    p = np.abs(np.fft.rfft(x)) ** 2 / n ** 2
    p[1:] *= 2.0
    if n % 2 == 0:
        p[-1] /= 2.0  # the Nyquist bin has no mirror
    return np.fft.rfftfreq(n, d=dt), p


def measure(t, p, t0, f_drive, line_hz):
    sel = t > t0 + 1e-9
    x = p[sel] - p[sel].mean()
    dt = 1.0 / f_drive
    f, pw = periodogram(x, dt)
    band = lambda lo, hi: float(np.sqrt(pw[(f >= lo) & (f <= hi) & (f > 0)].sum()))
    half = f_drive / 2.0
    line = band(half - line_hz, half + 1e-9)
    mid = (f >= 5.0) & (f <= 15.0)
    per_bin = pw[mid].mean()
    n_line = int(((f >= half - line_hz) & (f <= half + 1e-9)).sum())
    floor = float(np.sqrt(per_bin * n_line))
    k = np.arange(len(x))
    alt = x * (-1.0) ** k
    nb = int(round(BLOCK_S * f_drive))
    blocks = [abs(alt[i:i + nb].mean()) for i in range(0, len(alt) - nb + 1, nb)]
    slow = (f > 0) & (f < 2.0)
    j = np.flatnonzero(slow)[np.argmax(pw[slow])]
    return {
        "t_from_s": t0, "windows": int(len(x)), "p_mean_pa": float(p[sel].mean()),
        "rms_pa": float(np.sqrt(np.mean(x * x))),
        "f_half_line_pa": line, "f_half_floor_pa": floor, "f_half_over_floor": line / floor,
        "alternation_pa": float(np.mean(blocks)),
        "alternation_noise_pa": float(np.sqrt(2.0 / np.pi) * np.sqrt(per_bin * (len(f) - 1)) / np.sqrt(nb)),
        "slow_pa": band(0.0, 2.0), "slow_peak_hz": float(f[j]), "slow_peak_pa": float(np.sqrt(pw[j])),
        "spectrum": {"f_hz": f.tolist(), "power_pa2": pw.tolist()},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("logs", nargs="+", help="LABEL=RUN.mcap[@T0]")
    ap.add_argument("--frequency-hz", type=float, default=60.0)
    ap.add_argument("--span-from-s", type=float, default=10.0)
    ap.add_argument("--line-hz", type=float, default=0.5, help="half-width of the f/2 band")
    ap.add_argument("--granlog", default="granlog")
    ap.add_argument("--out", required=True)
    ap.add_argument("--plot")
    ap.add_argument("--plot-labels", help="comma-separated labels to draw (default: every log)")
    ap.add_argument("--force", action="store_true", help="overwrite --out and --plot")
    a = ap.parse_args()
    refuse_overwrite("spectrum.py", (a.out, a.plot), a.force)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in a.logs:
            label, _, rest = spec.partition("=")
            log, _, t0 = rest.partition("@")
            if not log:
                sys.exit(f"spectrum.py: '{spec}' is not LABEL=RUN.mcap[@T0]")
            t, p = pressure(a.granlog, log, tmp)
            if np.any(np.abs(np.diff(t) * a.frequency_hz - 1.0) > 1e-6):
                sys.exit(f"spectrum.py: {log} does not hold one /pressure window per drive period")
            m = measure(t, p, float(t0) if t0 else a.span_from_s, a.frequency_hz, a.line_hz)
            runs.append({"label": label, "log": os.path.basename(log), **m})
            print(f"{label:>34}: f/2 line {m['f_half_line_pa']:.3f} Pa ({m['f_half_over_floor']:.1f}x floor), "
                  f"alternation {m['alternation_pa']:.3f} Pa, below 2 Hz {m['slow_pa']:.3f} Pa "
                  f"(peak {m['slow_peak_hz']:.2f} Hz)", file=sys.stderr)
    result = {"frequency_hz": a.frequency_hz, "line_hz": a.line_hz, "block_s": BLOCK_S, "runs": runs}
    if a.plot:
        keep = set(a.plot_labels.split(",")) if a.plot_labels else None
        if keep and not keep <= {r["label"] for r in runs}:
            sys.exit(f"spectrum.py: --plot-labels names no log: {sorted(keep - {r['label'] for r in runs})}")
        plot({**result, "runs": [r for r in runs if keep is None or r["label"] in keep]}, a.plot)
    for r in runs:
        del r["spectrum"]  # drawn, not stored: the logs hold the series
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)
        f.write("\n")


def plot(result, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(11, 4.8))
    for r in result["runs"]:
        f = np.array(r["spectrum"]["f_hz"])
        pw = np.array(r["spectrum"]["power_pa2"])
        # Bins of 0.25 Hz, as power per Hz, so that logs of other lengths compare.
        edges = np.arange(0.0, f[-1] + 0.25, 0.25)
        idx = np.digitize(f, edges, right=True)  # (lo, hi]: f/2, the last bin's right edge, is kept
        fc = [(edges[i - 1] + edges[i]) / 2 for i in range(1, len(edges)) if np.any(idx == i)]
        dens = [pw[idx == i].sum() / 0.25 for i in range(1, len(edges)) if np.any(idx == i)]
        small = r["label"].startswith("small")
        ax.semilogy(fc, dens, "--" if small else "-", lw=1.6 if small else 1.0, label=r["label"])
    ax.set_xlabel("frequency of the per-period pressure series (Hz; f/2 = 30 Hz at the right edge)")
    ax.set_ylabel("power density of P (Pa² / Hz, 0.25 Hz bins)")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
