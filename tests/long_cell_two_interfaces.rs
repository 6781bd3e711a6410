//! A real long cell from a random start separates with liquid at both
//! inelastic end walls (liquid–gas–liquid), and `analyze coexistence` calls
//! it separated with two interfaces. 100 d × 10 d × 16.4 d at φ̄ 0.06,
//! t_c 7e-5 s, 2.5 s (the last 1.5 s analysed): some 3.4e9 particle-steps
//! (softer contacts, t_c 1e-4 s, let overlaps pass the 0.2 d abort bound).

mod common;

#[test]
fn a_random_start_long_cell_is_l_g_l() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("lgl.mcap");
    let log_s = log.to_str().unwrap();
    let o = common::granlog(&[
        "run",
        "--preset",
        "long-cell",
        "--set",
        "cell.size_d=[100,10,16.4]",
        "--set",
        "particles.volume_fraction=0.06",
        "--set",
        "contact.contact_time_s=7e-5",
        "--set",
        "init.placement=random",
        "--seed",
        "5",
        "--duration",
        "2.5",
        "--viewer",
        "off",
        "--quiet",
        "-o",
        log_s,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = common::granlog(&["analyze", "coexistence", "--skip", "1", "--json", log_s]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let r = &v["runs"][0];
    eprintln!(
        "{} | n {} | windows by count {} | domains {}",
        r["classification_reason"], r["n_interfaces"], r["n_interfaces_windows"], r["domains"]
    );
    assert_eq!(r["separated"], true, "{}", r["classification_reason"]);
    assert_eq!(r["n_interfaces"], 2);
    assert_eq!(r["geometry"], "L-G-L");
    assert!(v["pooled"]["p_star_pa"].as_f64().is_some_and(|p| p > 0.0), "{}", v["pooled"]);
    // Both liquids sit at the walls and are denser than the gas between them.
    let d = r["domains"].as_array().unwrap();
    assert_eq!(d.len(), 3);
    assert!(d[0]["phase"] == "liquid" && d[1]["phase"] == "gas" && d[2]["phase"] == "liquid");
}
