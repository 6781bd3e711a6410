//! The claims table of REPRODUCTION.md, rendered from summary.json: each
//! claim of the paper, what the protocol found, and the verdict.

use super::*;

/// Whether P* agrees with P_EA (within 2σ) at every ε ≠ 0.8 that has both.
fn eps_verdict(rows: &[Value]) -> String {
    let tested: Vec<(f64, f64)> = rows
        .iter()
        .filter(|e| e["restitution"].as_f64().is_some_and(|x| (x - 0.8).abs() > 1e-9))
        .filter_map(|e| {
            let (a, ae, b, be) = (e["p_star_pa"].as_f64()?, e["p_star_err_pa"].as_f64()?, e["p_ea_pa"].as_f64()?, e["p_ea_err_pa"].as_f64()?);
            Some((e["restitution"].as_f64()?, (a - b) / (ae * ae + be * be).sqrt()))
        })
        .collect();
    // A monotonic P(v) means no coexistence at that ε and drive at all.
    let no_loop: Vec<String> = rows
        .iter()
        .filter(|e| e["loop"] == Value::Bool(false))
        .map(|e| format!("ε {} (t_c {:e} s)", e["restitution"], e["contact_time_s"].as_f64().unwrap_or(f64::NAN)))
        .collect();
    let zs: Vec<String> = tested.iter().map(|(e, z)| format!("ε {e}: {z:+.1}σ")).collect();
    let mut parts = Vec::new();
    if !no_loop.is_empty() {
        parts.push(format!("refuted at {}: the small-cell P(v) is monotonic, no loop, so no phase separation at A = 2.1 d", no_loop.join(", ")));
    }
    if tested.is_empty() {
        if parts.is_empty() {
            return "not tested yet: no ε ≠ 0.8 has both an equal-areas pressure and a separated long cell".into();
        }
    } else if tested.iter().all(|(_, z)| z.abs() <= 2.0) {
        parts.push(format!("P* agrees with P_EA where tested ({})", zs.join(", ")));
    } else {
        parts.push(format!("P* differs from P_EA by more than 2σ ({})", zs.join(", ")));
    }
    parts.join("; ")
}

/// Flattening towards the tie line: at each φ̄ measured at two or more
/// lengths, |P − P_EA| at the longest cell against the shortest, a change
/// counted when it exceeds twice its error.
fn size_verdict(sizes: &[Value], p_ea: Option<f64>) -> String {
    let Some(p_ea) = p_ea else { return "not tested yet: no P_EA".into() };
    let (mut toward, mut away, mut flat, mut tested) = (0, 0, 0, 0);
    let mut notes = Vec::new();
    for (phi, at) in sizes_by_phi(sizes) {
        if at.len() < 2 {
            continue;
        }
        let (s, l) = (at[0], at[at.len() - 1]);
        let change = (l.1 - p_ea).abs() - (s.1 - p_ea).abs();
        let err = s.2.hypot(l.2);
        tested += 1;
        if change < -2.0 * err {
            toward += 1;
            notes.push(format!("φ̄ {phi:.3}: |P − P_EA| {:.2} → {:.2} Pa from L {:.0} to {:.0} d", (s.1 - p_ea).abs(), (l.1 - p_ea).abs(), s.0, l.0));
        } else if change > 2.0 * err {
            away += 1;
        } else {
            flat += 1;
        }
    }
    if tested == 0 {
        return "not tested yet: no density at two lengths".into();
    }
    let mut v = format!("towards the tie line at {toward} of {tested} densities, unchanged (within 2σ) at {flat}, away at {away}");
    if !notes.is_empty() {
        v.push_str(&format!(" ({})", notes.join("; ")));
    }
    v
}

/// "value ± error" of key `k` (its error `k_err`, or `p_err_pa` for `p_pa`).
fn pm(v: &Value, k: &str, digits: usize) -> String {
    let ek = match k.strip_suffix("_pa") {
        Some(base) => format!("{base}_err_pa"),
        None => format!("{k}_err"),
    };
    match (v[k].as_f64(), v[&ek].as_f64()) {
        (Some(x), Some(e)) => format!("{x:.digits$} ± {e:.digits$}"),
        (Some(x), None) => format!("{x:.digits$}"),
        _ => "—".into(),
    }
}

/// Per run: the predicted slope and the regression on 20- and 60-window
/// means (docs/analysis.md, `work`: single windows are biased by the noise
/// of 𝒫, and 20-window means still a little).
fn work_found(s: &Value) -> String {
    let runs = s["work_slopes"].as_array().cloned().unwrap_or_default();
    if runs.is_empty() {
        return "no work result from a separated reference long cell".into();
    }
    runs.iter()
        .map(|w| {
            let at = |b: u64| {
                w["blocks"].as_array().into_iter().flatten().find(|x| x["windows"].as_u64() == Some(b)).map_or("—".to_string(), |x| {
                    format!("{:.0} ± {:.0}", x["slope"].as_f64().unwrap_or(f64::NAN), x["err"].as_f64().unwrap_or(f64::NAN))
                })
            };
            format!(
                "task {}: predicted {:.0}, measured {} (1-window means), {} (20), {} (60) particles/Pa",
                w["task"],
                w["predicted"].as_f64().unwrap_or(f64::NAN),
                at(1),
                at(20),
                at(60)
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// Consistent in a run when the prediction lies within 2σ of its 20- or
/// 60-window slope; refuted when every run is farther.
fn work_verdict(s: &Value) -> String {
    let runs = s["work_slopes"].as_array().cloned().unwrap_or_default();
    if runs.is_empty() {
        return "not tested yet".into();
    }
    let close = |w: &Value| {
        let a = w["predicted"].as_f64().unwrap_or(f64::NAN);
        w["blocks"].as_array().into_iter().flatten().filter(|x| matches!(x["windows"].as_u64(), Some(20) | Some(60))).any(|x| {
            let (b, e) = (x["slope"].as_f64().unwrap_or(f64::NAN), x["err"].as_f64().unwrap_or(f64::NAN));
            ((a - b) / e).abs() <= 2.0
        })
    };
    let k = runs.iter().filter(|w| close(w)).count();
    match k {
        0 => format!("refuted: the prediction is > 2σ from the measured slope in all {} runs", runs.len()),
        k if k == runs.len() => format!("consistent in all {k} runs (within 2σ at 20- or 60-window means)"),
        k => format!("consistent in {k} of {} runs (within 2σ at 20- or 60-window means), not in the others", runs.len()),
    }
}

/// Linear when χ²/dof ≤ 2 (the residuals are as large as the f_l errors);
/// its end points against the equal-areas binodals within 2σ.
fn lever_verdict(l: &Value, ea: Option<&Value>, separated: usize) -> String {
    if !l.is_object() {
        return if separated >= 3 { "not tested: the lever fit failed (REPORT.md)".into() } else { "not tested yet: needs ≥ 3 separated long cells".into() };
    }
    let chi = l["chi2_per_dof"].as_f64().unwrap_or(f64::NAN);
    let z = |k: &str| -> Option<f64> {
        let e = ea?;
        Some((l[k].as_f64()? - e[k].as_f64()?) / l[format!("{k}_err")].as_f64()?.hypot(e[format!("{k}_err")].as_f64()?))
    };
    let ends = match (z("phi_gas"), z("phi_liquid")) {
        (Some(g), Some(q)) => format!("; its end points against equal areas: φ_g {g:+.1} σ, φ_l {q:+.1} σ"),
        _ => String::new(),
    };
    let agree = [z("phi_gas"), z("phi_liquid")].iter().all(|v| v.is_some_and(|v| v.abs() <= 2.0));
    match (chi <= 2.0, agree) {
        (true, true) => format!("confirmed: linear (χ²/dof {chi:.2} ≤ 2){ends}"),
        (true, false) => format!("linear (χ²/dof {chi:.2} ≤ 2), but{}", ends.trim_start_matches(';')),
        _ => format!("refuted: not linear (χ²/dof {chi:.2} > 2){ends}"),
    }
}

/// `pm`, then the region systematic `K_sys` where there is one.
fn pm_sys(v: &Value, k: &str, digits: usize) -> String {
    match v[format!("{k}_sys")].as_f64() {
        Some(sy) => format!("{} ± {sy:.digits$} (region)", pm(v, k, digits)),
        None => pm(v, k, digits),
    }
}

fn pm_keys(v: &Value, k: &str, ek: &str, digits: usize) -> String {
    match (v[k].as_f64(), v[ek].as_f64()) {
        (Some(x), Some(e)) => format!("{x:.digits$} ± {e:.digits$}"),
        _ => "—".into(),
    }
}

/// The claims table of REPRODUCTION.md, from summary.json.
pub fn claims_markdown(s: &Value, protocol: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "| claim of the paper | found (`{protocol}` protocol) | verdict |\n|---|---|---|");
    let mut row = |claim: &str, found: String, verdict: String| {
        let _ = writeln!(out, "| {claim} | {found} | {verdict} |");
    };
    let pd = s["phase_diagram"].as_array().cloned().unwrap_or_default();
    let loops = pd.iter().filter(|p| p["p_ea_pa"].is_number()).count();
    row(
        "The small-cell P(v) is non-monotonic between two spinodals (Fig. 2)",
        pd.iter()
            .map(|p| format!("A = {} d: spinodals φ {} and {}", p["amplitude_d"], pm(p, "phi_spinodal_gas", 4), pm(p, "phi_spinodal_liquid", 3)))
            .collect::<Vec<_>>()
            .join("; "),
        if loops > 0 { format!("confirmed at {loops} amplitude(s)") } else { "not tested: no small-cell curve finished".into() },
    );
    let (ps, pe) = (s["p_star_pa"].as_f64(), s["p_ea_pa"].as_f64());
    let dev = match (ps, pe, s["p_star_err_pa"].as_f64(), s["p_ea_err_pa"].as_f64()) {
        (Some(a), Some(b), Some(ae), Some(be)) => Some((a / b - 1.0, ((ae / b).powi(2) + (a * be / (b * b)).powi(2)).sqrt())),
        _ => None,
    };
    row(
        "P_EA predicts the coexistence pressure P* to a few percent; P* deviates by < 3 % (Figs. 2, 3)",
        format!("P_EA = {} Pa, P* = {} Pa ({} separated {} runs){}", pm(s, "p_ea_pa", 3), pm(s, "p_star_pa", 3), s["p_star_runs"], s["p_star_length_d"].as_f64().map_or("long".into(), |l| format!("{l:.0} d")), dev.map_or(String::new(), |d| format!(", P*/P_EA − 1 = {:+.2} ± {:.2} %", 100.0 * d.0, 100.0 * d.1))),
        match dev {
            Some((d, e)) if d.abs() < 0.03 => format!("confirmed (|{:.1}| % < 3 %, {:.1} σ from 0)", 100.0 * d, d.abs() / e),
            Some((d, _)) => format!("refuted: {:+.1} %", 100.0 * d),
            None => "not tested yet: no separated long cell has finished (see `missing`)".into(),
        },
    );
    let runs = s["long_runs"].as_array().cloned().unwrap_or_default();
    let sep: Vec<&Value> = runs.iter().filter(|r| r["separated"] == true).collect();
    // Each separated reference run's plateaus against the equal-areas binodals.
    let ea = pd.iter().find(|p| p["amplitude_d"].as_f64().is_some_and(|a| (a - 2.1).abs() < 1e-9));
    let z = |r: &Value, k: &str| -> Option<f64> {
        let e = ea?;
        let (a, ae, b, be) = (r[k].as_f64()?, r[format!("{k}_err")].as_f64()?, e[k].as_f64()?, e[format!("{k}_err")].as_f64()?);
        // The plateau's region-choice systematic counts beside its statistics.
        let sys = r[format!("{k}_sys")].as_f64().unwrap_or(0.0);
        Some((a - b) / ae.hypot(be).hypot(sys))
    };
    // A phase too short for a flat temperature has not reached its bulk
    // density (a run without the flag predates the thermal rule: counted).
    let reached = |r: &Value, k: &str| {
        let flag = if k == "phi_gas" { "gas_thermal_plateau" } else { "liquid_thermal_plateau" };
        r[flag].as_bool().unwrap_or(true)
    };
    let ref_sep: Vec<&Value> = sep
        .iter()
        .copied()
        .filter(|r| r["restitution"].as_f64().is_some_and(|e| (e - 0.8).abs() < 1e-9) && r["amplitude_d"].as_f64().is_some_and(|a| (a - 2.1).abs() < 1e-9))
        .collect();
    let tested = |k: &str| ref_sep.iter().filter(|r| reached(r, k)).count();
    let agree = |k: &str| ref_sep.iter().filter(|r| reached(r, k) && z(r, k).is_some_and(|z| z.abs() <= 2.0)).count();
    row(
        "Binodals: equal areas predict φ_g and φ_l (Fig. 3 inset)",
        format!(
            "equal areas φ_g {}, φ_l {} (A = 2.1 d); long-cell plateaus, each read where its phase's kinetic temperature is flat (collect/interface-*.png), error ⊕ region systematic: {}",
            ea.map_or("—".into(), |p| pm(p, "phi_gas", 5)),
            ea.map_or("—".into(), |p| pm(p, "phi_liquid", 3)),
            if ref_sep.is_empty() {
                "none yet".into()
            } else {
                ref_sep
                    .iter()
                    .map(|r| {
                        let zs = |k| {
                            if !reached(r, k) {
                                return "no flat temperature: the phase is too short for its bulk, not compared".to_string();
                            }
                            z(r, k).map_or("—".into(), |z| format!("{z:+.1} σ"))
                        };
                        format!(
                            "φ̄ {:.3}: φ_g {} ({}), φ_l {} ({})",
                            r["phi_mean"].as_f64().unwrap_or(f64::NAN),
                            pm_sys(r, "phi_gas", 5),
                            zs("phi_gas"),
                            pm_sys(r, "phi_liquid", 3),
                            zs("phi_liquid")
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            }
        ),
        if ref_sep.is_empty() || ea.is_none() {
            "not tested yet".into()
        } else {
            let verdict = |k: &str, name: &str| {
                let (a, n) = (agree(k), tested(k));
                if n == 0 {
                    format!("{name} not tested: no run's phase reached a flat temperature")
                } else if a == n { format!("{name} confirmed (within 2σ in {a} of {n} runs)") } else { format!("{name} refuted in {} of {n} runs (> 2σ)", n - a) }
            };
            format!("{}; {}", verdict("phi_gas", "φ_g"), verdict("phi_liquid", "φ_l"))
        },
    );
    row(
        "Lever rule: f_l linear in φ̄ (Fig. 1 inset)",
        match s["lever"].as_object() {
            Some(_) => format!(
                "{} of {} long cells separated; fit over {} ({:.0} d, collect/lever-{}.png): χ²/dof {:.2}, φ_g(f_l = 0) {}, φ_l(f_l = 1) {}",
                sep.len(),
                runs.len(),
                s["lever"]["n_runs"],
                s["lever"]["length_d"].as_f64().unwrap_or(f64::NAN),
                s["lever"]["curve"].as_str().unwrap_or("?"),
                s["lever"]["chi2_per_dof"].as_f64().unwrap_or(f64::NAN),
                pm(&s["lever"], "phi_gas", 5),
                pm(&s["lever"], "phi_liquid", 3)
            ),
            None => format!("{} of {} long cells separated", sep.len(), runs.len()),
        },
        lever_verdict(&s["lever"], ea, sep.len()),
    );
    let sizes = s["sizes"].as_array().cloned().unwrap_or_default();
    row(
        "P(v) flattens towards the tie line as the cell grows (Fig. 2, open symbols)",
        if sizes.is_empty() { "no size runs finished".into() } else { sizes.iter().map(|p| format!("L {} d, φ̄ {:.3}: {} Pa", p["length_d"], p["phi_mean"].as_f64().unwrap_or(f64::NAN), pm(p, "p_pa", 2))).collect::<Vec<_>>().join("; ") },
        size_verdict(&sizes, s["p_ea_pa"].as_f64()),
    );
    let eps = s["restitution"].as_array().cloned().unwrap_or_default();
    row(
        "Similar results for 0.65 ≤ ε ≤ 0.95 (the equal-areas pressure is the coexistence pressure)",
        eps.iter()
            .map(|e| {
                let ratio = match (e["p_ea_over_eps_0p8"].as_f64(), e["p_ea_over_eps_0p8_err"].as_f64()) {
                    (Some(r), Some(re)) if e["restitution"].as_f64() != Some(0.8) => format!(", {r:.3} ± {re:.3} × ε 0.8's at that t_c"),
                    _ => String::new(),
                };
                let tc = e["contact_time_s"].as_f64().map_or(String::new(), |t| format!(" (t_c {t:e} s)"));
                if e["loop"] == Value::Bool(false) {
                    let c = e["eos_curve"].as_str().unwrap_or("?");
                    return format!("ε {}{tc}: P(v) monotonic, no loop (collect/eos-{c}.png)", e["restitution"]);
                }
                format!("ε {}{tc}: P_EA {} Pa{ratio}, P* {} Pa", e["restitution"], pm(e, "p_ea_pa", 3), pm(e, "p_star_pa", 3))
            })
            .collect::<Vec<_>>()
            .join("; "),
        eps_verdict(&eps),
    );
    row(
        "Pressure fluctuations are tightly correlated with interface displacement",
        format!("combined p-value {}", s["correlation_p_value"].as_f64().map_or("—".into(), |p| format!("{p:.3}"))),
        match s["correlation_p_value"].as_f64() {
            Some(p) if p < 0.01 => "confirmed (p < 0.01)".into(),
            Some(p) => format!("not shown (p = {p:.3})"),
            None => "not tested yet".into(),
        },
    );
    row(
        "Work model: δN_g = (g_l N_l + g_g N_g)/(v_g − v_l) δ𝒫",
        work_found(s),
        work_verdict(s),
    );
    row(
        "(granlog) soft contacts leave P_EA unchanged",
        format!(
            "P_EA at t_c = {}; t_c → 0: {} Pa (slope {} Pa/s)",
            s["contact_times"].as_array().into_iter().flatten().map(|c| format!("{:e} s: {} Pa", c["contact_time_s"].as_f64().unwrap_or(f64::NAN), pm(c, "p_ea_pa", 3))).collect::<Vec<_>>().join(", "),
            pm(s, "p_ea_tc0_pa", 3),
            pm_keys(s, "p_ea_tc_slope_pa_per_s", "p_ea_tc_slope_err_pa_per_s", 0)
        ),
        match (s["p_ea_tc_slope_pa_per_s"].as_f64(), s["p_ea_tc_slope_err_pa_per_s"].as_f64()) {
            (Some(b), Some(e)) if (b / e).abs() > 2.0 => format!("refuted: P_EA depends on t_c ({:.1} σ)", (b / e).abs()),
            (Some(_), Some(_)) => "no t_c dependence resolved".into(),
            _ => "not tested yet".into(),
        },
    );
    let refined = s["refinement"].as_array().cloned().unwrap_or_default();
    if !refined.is_empty() {
        row(
            "(granlog) runs at the densities `maxwell --suggest` names sharpen P_EA as predicted",
            refined
                .iter()
                .map(|r| {
                    format!(
                        "{}: σ(P_EA) {:.3} → {} Pa (predicted {}), P_EA {:.3} → {} Pa",
                        r["curve"].as_str().unwrap_or("?"),
                        r["p_ea_err_pa_before"].as_f64().unwrap_or(f64::NAN),
                        r["p_ea_err_pa_after"].as_f64().map_or("—".into(), |x| format!("{x:.3}")),
                        r["p_ea_err_pa_expected"].as_f64().map_or("—".into(), |x| format!("{x:.3}")),
                        r["p_ea_pa_before"].as_f64().unwrap_or(f64::NAN),
                        r["p_ea_pa_after"].as_f64().map_or("—".into(), |x| format!("{x:.3}")),
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
            {
                let shrunk = refined
                    .iter()
                    .filter(|r| matches!((r["p_ea_err_pa_after"].as_f64(), r["p_ea_err_pa_before"].as_f64()), (Some(a), Some(b)) if a < b))
                    .count();
                let finished = refined.iter().filter(|r| r["finished"] == true).count();
                if finished == 0 {
                    "not tested yet: the refinement runs have not finished".into()
                } else {
                    format!("σ(P_EA) smaller on {shrunk} of {finished} refined curve(s) whose runs have finished")
                }
            },
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restitution_verdict_compares_p_star_with_p_ea_away_from_eps_0p8() {
        let r = |e: f64, pea: Option<f64>, ps: Option<f64>| {
            json!({"restitution": e, "p_ea_pa": pea, "p_ea_err_pa": pea.map(|_| 0.1), "p_star_pa": ps, "p_star_err_pa": ps.map(|_| 0.1)})
        };
        // ε = 0.8 alone, or ε ≠ 0.8 without a long cell: nothing tested.
        assert!(eps_verdict(&[r(0.8, Some(17.0), Some(17.0)), r(0.65, Some(6.0), None)]).starts_with("not tested yet"));
        // Within 2σ (0.1 √2 each): confirmed, with the z of each ε.
        let v = eps_verdict(&[r(0.65, Some(6.0), Some(6.2)), r(0.95, Some(30.0), Some(29.9))]);
        assert!(v.starts_with("P* agrees") && v.contains("ε 0.65: +1.4σ") && v.contains("ε 0.95: -0.7σ"), "{v}");
        // One ε far off.
        assert!(eps_verdict(&[r(0.65, Some(6.0), Some(7.0))]).starts_with("P* differs"));
        // A curve without a loop refutes the claim at that ε.
        let mut flat = r(0.95, None, None);
        flat["loop"] = json!(false);
        flat["contact_time_s"] = json!(3.5e-5);
        let v = eps_verdict(&[r(0.65, Some(6.0), None), flat]);
        assert!(v.starts_with("refuted at ε 0.95 (t_c 3.5e-5 s)") && v.contains("monotonic"), "{v}");
    }

    fn row(l: f64, phi: f64, p: f64, e: f64) -> Value {
        json!({"length_d": l, "phi_mean": phi, "p_pa": p, "p_err_pa": e})
    }

    #[test]
    fn size_verdict_counts_only_changes_past_twice_their_error() {
        let sizes = [
            // Towards the tie line (17 Pa): 14 -> 16.9.
            row(40.0, 0.0501, 14.0, 0.1),
            row(160.0, 0.0499, 16.9, 0.1),
            // Unchanged within 2 sigma.
            row(40.0, 0.07, 12.6, 0.1),
            row(160.0, 0.07, 12.8, 0.1),
            // Away.
            row(40.0, 0.03, 18.0, 0.05),
            row(160.0, 0.03, 19.0, 0.05),
            // One length only: not tested.
            row(40.0, 0.09, 12.0, 0.1),
        ];
        let v = size_verdict(&sizes, Some(17.0));
        assert!(v.starts_with("towards the tie line at 1 of 3 densities, unchanged (within 2σ) at 1, away at 1"), "{v}");
        assert!(v.contains("φ̄ 0.050: |P − P_EA| 3.00 → 0.10 Pa from L 40 to 160 d"), "{v}");
        assert!(size_verdict(&sizes, None).contains("no P_EA"));
        assert!(size_verdict(&sizes[6..], Some(17.0)).contains("no density at two lengths"));
    }
}
