#!/usr/bin/env python3
"""Write results.md from the analyzer JSON in results/ (no number is typed by hand).

results/ holds, per amplitude A (a2p1 = 2.1 d): eos-event-aA.csv (`granlog analyze
eos`, all densities), maxwell-event-aA.json (`granlog analyze maxwell` on the rows
with phi < 0.25, see README), and per finished long cell coexistence-N.json
(`granlog analyze coexistence --skip 10 --json`) with the task's manifest entry in
task-N.json. The soft engine's numbers come from ../standard/summary.json.

Usage: python3 tabulate.py   (from this folder, or give the folder as argument)
"""
import json
import math
import sys
from pathlib import Path

HERE = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent
RES = HERE / "results"
AMPS = {"a2p1": 2.1, "a2p4": 2.4, "a2p8": 2.8}


def pm(x, e, nd=3):
    if x is None:
        return "—"
    if e is None:
        return f"{x:.{nd}f}"
    return f"{x:.{nd}f} ± {e:.{nd}f}"


def wls(xs, ys, es):
    """Weighted straight line y = a + b x: (a, σ_a, χ²). Errors not rescaled."""
    w = [1 / e**2 for e in es]
    s, sx, sy = sum(w), sum(wi * x for wi, x in zip(w, xs)), sum(wi * y for wi, y in zip(w, ys))
    sxx = sum(wi * x * x for wi, x in zip(w, xs))
    sxy = sum(wi * x * y for wi, x, y in zip(w, xs, ys))
    det = s * sxx - sx * sx
    a, b = (sxx * sy - sx * sxy) / det, (s * sxy - sx * sy) / det
    chi2 = sum(wi * (y - a - b * x) ** 2 for wi, x, y in zip(w, xs, ys))
    return a, math.sqrt(sxx / det), chi2


def main():
    std = json.loads((HERE.parent / "standard" / "summary.json").read_text())
    soft = {round(r["amplitude_d"], 1): r for r in std["phase_diagram"]}
    out = ["# paper-amplitudes: results so far", "",
           "Written by `tabulate.py` from results/*.json; do not edit by hand.", ""]
    ea = {}
    out += ["## Equal areas, event engine (3 seeds per density)", "",
            "| A (d) | P_EA event (Pa) | φ_g | φ_l | spinodals φ | P_EA soft, t_c 7e-5 s (Pa) |",
            "|---|---|---|---|---|---|"]
    for tag, a in AMPS.items():
        f = RES / f"maxwell-event-{tag}.json"
        if not f.exists():
            continue
        m = json.loads(f.read_text())
        ea[a] = m
        sp = f"{1 / m['v_spinodal_gas']:.4f}, {1 / m['v_spinodal_liquid']:.4f}"
        s = soft.get(a)
        out.append(f"| {a} | {pm(m['p_ea_pa'], m['p_ea_err_pa'])} | {pm(m['phi_gas'], m['phi_gas_err'], 5)} | "
                   f"{pm(m['phi_liquid'], m['phi_liquid_err'], 4)} | {sp} | {pm(s['p_ea_pa'], s['p_ea_err_pa']) if s else '—'} |")
    out.append("")
    tcs = list(std.get("contact_times", []))
    for f in sorted(RES.glob("maxwell-soft-tc*.json")):  # this protocol's own soft contact times (tc.toml)
        m = json.loads(f.read_text())
        tcs.append({"contact_time_s": float(f.stem.removeprefix("maxwell-soft-tc")), "p_ea_pa": m["p_ea_pa"], "p_ea_err_pa": m["p_ea_err_pa"], "here": True})
    tcs.sort(key=lambda r: r["contact_time_s"])
    if 2.1 in ea and len(tcs) >= 2:
        m = ea[2.1]
        out += ["## The soft engine's contact-time series against the event engine (A = 2.1 d)", "",
                "| t_c (s) | P_EA soft (Pa) | from |", "|---|---|---|"]
        out += [f"| {r['contact_time_s']:g} | {pm(r['p_ea_pa'], r['p_ea_err_pa'])} | {'tc.toml (results/maxwell-soft-tc*.json)' if r.get('here') else 'standard protocol'} |" for r in tcs]
        out += ["", f"Weighted straight lines through these {len(tcs)} P_EA, in each variable (errors not rescaled); "
                f"the event engine is t_c = 0: {pm(m['p_ea_pa'], m['p_ea_err_pa'])} Pa.", "",
                f"| form | P_EA(t_c → 0) (Pa) | χ² (dof {len(tcs) - 2}) | event − fit (σ) |", "|---|---|---|---|"]
        for name, k in [("t_c", 1.0), ("t_c^1.5", 1.5), ("t_c²", 2.0), ("√t_c", 0.5)]:
            a0, e0, chi2 = wls([r["contact_time_s"] ** k for r in tcs], [r["p_ea_pa"] for r in tcs], [r["p_ea_err_pa"] for r in tcs])
            z = (m["p_ea_pa"] - a0) / math.hypot(e0, m["p_ea_err_pa"])
            out.append(f"| {name} | {pm(a0, e0)} | {chi2:.2f} | {z:+.1f} |")
        out.append("")
    out += ["## 460 d long cells, event engine, 10 s relaxed, 20 s averaged", "",
            "| task | A (d) | φ̄ | start (seed) | separated | P* (Pa) | P*/P_EA − 1 | φ_g plateau | φ_l plateau | f_l |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for f in sorted(RES.glob("coexistence-*.json"), key=lambda p: int(p.stem.split("-")[1])):
        n = f.stem.split("-")[1]
        task = json.loads((RES / f"task-{n}.json").read_text())
        r = json.loads(f.read_text())["runs"][0]
        a = task["parameters"]["drive.amplitude_d"]
        start = task["group"].split("-")[1]
        if "log_ends_s" in task:  # an unfinished log, read to its last complete chunk
            start += f", log ends {task['log_ends_s']:g} s"
        m = ea.get(a)
        rel = "—"
        if m and r.get("p_star_pa") is not None:
            d = r["p_star_pa"] / m["p_ea_pa"] - 1
            e = math.hypot(r["p_star_err_pa"] / m["p_ea_pa"], r["p_star_pa"] * m["p_ea_err_pa"] / m["p_ea_pa"] ** 2)
            rel = f"{100 * d:+.2f} ± {100 * e:.2f} %"
        liq = pm(r.get("phi_liquid_plateau"), r.get("phi_liquid_plateau_err"), 4)
        if not r.get("liquid_thermal_plateau"):
            liq += " (no flat T_x)"
        out.append(f"| {n} | {a} | {r['phi_mean']:.4f} | {start} ({task['seed']}) | {r['separated']} | "
                   f"{pm(r.get('p_star_pa'), r.get('p_star_err_pa'))} | {rel} | "
                   f"{pm(r.get('phi_gas_plateau'), r.get('phi_gas_plateau_err'), 5)} | {liq} | {pm(r.get('f_liquid'), r.get('f_liquid_err'), 4)} |")
    out += ["", "## Fig. 4 and the fluctuations, per run", "",
            "`analyze phases`, `correlate` and `work` with `--skip 10` and the event EOS (φ ≤ 0.24) of the run's amplitude.", "",
            "| task | breathing period (s) | 4L/c (s) | P_l − P_g (Pa) | P* with blocks ≥ breathing (Pa) | C(0), 20-window blocks | one-sided p | work ratio (IV) |",
            "|---|---|---|---|---|---|---|---|"]
    for f in sorted(RES.glob("phases-*.json"), key=lambda p: int(p.stem.split("-")[1])):
        n = f.stem.split("-")[1]
        ph = json.loads(f.read_text())
        co = json.loads((RES / f"correlate-{n}.json").read_text()) if (RES / f"correlate-{n}.json").exists() else {}
        wk = json.loads((RES / f"work-{n}.json").read_text()) if (RES / f"work-{n}.json").exists() else {}
        out.append(f"| {n} | {pm(ph.get('breathing_period_s'), ph.get('breathing_period_err_s'), 2)} | {pm(ph.get('breathing_period_predicted_s'), None, 2)} | "
                   f"{pm(ph.get('p_liquid_minus_gas_pa'), ph.get('p_liquid_minus_gas_err_pa'))} | {pm(ph.get('p_star_pa'), ph.get('p_star_err_breathing_pa'))} | "
                   f"{pm(co.get('correlation_zero_lag'), None, 2)} | {pm(co.get('correlation_zero_lag_p_value'), None, 3)} | {pm(wk.get('work_ratio'), wk.get('work_ratio_err'), 2)} |")
    out += ["", "The breathing period's error is half a frequency bin (a bound); P_l − P_g's error comes from",
            "blocks no shorter than the breathing period; the work ratio's error covers the measured slope only."]
    out += ["", "P*'s error here is the analyzer's block error of one run, whose blocks are shorter than the",
            "liquid's breathing period; it does not yet cover seed-to-seed spread (see README, State)."]
    (HERE / "results.md").write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
