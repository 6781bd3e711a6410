"""P* of the quick protocol's separated long cells against the new P_EA.

The quick logs are not in the repository, so `granlog analyze compare`
cannot be rerun on them here; this script applies the same classification
as `analyze coexistence` (single-interface fraction >= 0.7, plateau contrast
phi_l/phi_g >= 2.5) to the per-run values of coexistence-long.json, pools
the separated runs' P* by inverse variance, and compares with
maxwell-eos.json (the Gaussian-process equal areas on eos-eos.csv).
Writes compare-separated.json; run from this folder: python3 compare_separated.py
"""
import json, math

coex = json.load(open("coexistence-long.json"))["runs"]
mx = json.load(open("maxwell-eos.json"))
runs, sep = [], []
for r in coex:
    total = r["windows"] + r["windows_without_single_interface"]
    frac = r["windows"] / total
    contrast = r["phi_liquid_plateau"] / r["phi_gas_plateau"]
    ok = frac >= 0.7 and contrast >= 2.5
    runs.append({"path": r["path"].split("/")[-1], "phi_mean": r["phi_mean"], "single_interface_fraction": frac,
                 "plateau_contrast": contrast, "separated": ok, "p_star_pa": r["p_star"], "p_star_err_pa": r["p_star_err"]})
    if ok:
        sep.append((r["p_star"], r["p_star_err"]))
w = sum(1 / e**2 for _, e in sep)
p_star = sum(p / e**2 for p, e in sep) / w
p_star_err = math.sqrt(1 / w)
p_ea, p_ea_err = mx["p_coex"], mx["p_coex_err"]
rel = p_star / p_ea - 1
rel_err = math.hypot(p_star_err / p_ea, p_star * p_ea_err / p_ea**2)
out = {"runs": runs, "separated_runs": len(sep), "p_star_pa": p_star, "p_star_err_pa": p_star_err,
       "p_ea_pa": p_ea, "p_ea_err_pa": p_ea_err, "p_rel_dev": rel, "p_rel_dev_err": rel_err}
json.dump(out, open("compare-separated.json", "w"), indent=2)
print(json.dumps({k: out[k] for k in ["separated_runs", "p_star_pa", "p_star_err_pa", "p_ea_pa", "p_ea_err_pa", "p_rel_dev", "p_rel_dev_err"]}))
