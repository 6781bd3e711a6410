//! Every analyzer on small real logs made here, through the CLI, and bad
//! files (truncated, corrupt, empty, foreign, too new) giving clear errors.
//! Logs are small: 10 d small cells and a 60 d × 6 d long cell with a slab
//! start, soft contacts (t_c = 1e-4 s), 0.15 s each.

mod common;
use common::granlog;
use granlog::config;
use granlog::record::{McapSink, Sink};
use granlog::run::run_config;
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

const SMALL_PHI: [f64; 6] = [0.02, 0.05, 0.08, 0.11, 0.15, 0.2];
const LONG_PHI: [f64; 2] = [0.06, 0.09];
const SKIP: &str = "0.05";

struct Logs {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    small: Vec<PathBuf>,
    seed2: PathBuf,
    bigger: PathBuf,
    long: Vec<PathBuf>,
    chunked: PathBuf,
}

fn make(path: &Path, preset: &str, sets: &[String]) {
    let raw = config::load(Some(preset), None, sets).unwrap();
    let cfg = config::resolve(raw).unwrap();
    run_config(cfg, McapSink::create(path, true).unwrap()).unwrap();
}

fn small_sets(phi: f64, size: f64, seed: u64) -> Vec<String> {
    vec![
        format!("cell.size_d=[{size},{size},16.4]"),
        "contact.contact_time_s=1e-4".into(),
        format!("particles.volume_fraction={phi}"),
        "run.duration_s=0.15".into(),
        format!("run.seed={seed}"),
    ]
}

fn logs() -> &'static Logs {
    static LOGS: OnceLock<Logs> = OnceLock::new();
    LOGS.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().to_path_buf();
        let mut jobs: Vec<(PathBuf, &str, Vec<String>)> = Vec::new();
        let small: Vec<PathBuf> = SMALL_PHI.iter().map(|p| dir.join(format!("small_{p}.mcap"))).collect();
        for (p, path) in SMALL_PHI.iter().zip(&small) {
            jobs.push((path.clone(), "small-cell", small_sets(*p, 10.0, 1)));
        }
        let seed2 = dir.join("small_0.08_seed2.mcap");
        jobs.push((seed2.clone(), "small-cell", small_sets(0.08, 10.0, 2)));
        let bigger = dir.join("small_0.08_L14.mcap");
        jobs.push((bigger.clone(), "small-cell", small_sets(0.08, 14.0, 1)));
        let long: Vec<PathBuf> = LONG_PHI.iter().map(|p| dir.join(format!("long_{p}.mcap"))).collect();
        for (p, path) in LONG_PHI.iter().zip(&long) {
            jobs.push((
                path.clone(),
                "long-cell",
                vec![
                    "cell.size_d=[60,6,16.4]".into(),
                    "contact.contact_time_s=1e-4".into(),
                    "init.placement=\"slab\"".into(),
                    format!("particles.volume_fraction={p}"),
                    format!("run.duration_s={}", if *p > 0.07 { 0.3 } else { 0.15 }),
                    "sampling.snapshot_interval_s=0".into(),
                ],
            ));
        }
        // Many small chunks, so that a cut file keeps complete ones.
        let chunked = dir.join("chunked.mcap");
        let mut sets = small_sets(0.05, 10.0, 3);
        sets.push("sampling.flush_interval_s=1e-6".into());
        jobs.push((chunked.clone(), "small-cell", sets));
        jobs.par_iter().for_each(|(path, preset, sets)| make(path, preset, sets));
        Logs { _dir: tmp, dir, small, seed2, bigger, long, chunked }
    })
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "failed: {err}");
    assert!(!err.contains("panicked"), "{err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn fails(o: &Output, code: i32, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(code), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "stderr lacks '{n}': {err}");
    }
    err
}

fn is_png(p: &Path) -> bool {
    std::fs::read(p).map(|b| b.len() > 1000 && b.starts_with(b"\x89PNG")).unwrap_or(false)
}

fn eos_csv() -> PathBuf {
    static EOS: OnceLock<PathBuf> = OnceLock::new();
    EOS.get_or_init(|| {
        let l = logs();
        let out = l.dir.join("eos.csv");
        let mut args = vec!["analyze", "eos"];
        args.extend(l.small.iter().map(|p| s(p)));
        args.push(s(&l.seed2));
        let plot = l.dir.join("eos.png");
        args.extend(["--output", s(&out), "--skip", SKIP, "--plot", s(&plot)]);
        ok(&granlog(&args));
        assert!(is_png(&plot));
        out
    })
    .clone()
}

/// A van der Waals isotherm scaled onto the long cell's pressure and
/// density range, for analyzers that need an EOS with a loop.
fn loop_eos(dir: &Path, p_star: f64) -> PathBuf {
    let path = dir.join(format!("loop_{p_star}.csv"));
    let (pc, vc) = (p_star / 0.6470, 8.0);
    let mut t = String::from("v,P,P_err\n");
    for i in 0..60 {
        let vr = (0.5f64.ln() + (6.0f64.ln() - 0.5f64.ln()) * i as f64 / 59.0).exp();
        let p = pc * (8.0 * 0.9 / (3.0 * vr - 1.0) - 3.0 / (vr * vr));
        t.push_str(&format!("{},{},{}\n", vr * vc, p, 0.005 * p));
    }
    std::fs::write(&path, t).unwrap();
    path
}

#[test]
fn eos_pools_seeds_and_writes_the_contract_columns() {
    let l = logs();
    let text = std::fs::read_to_string(eos_csv()).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), "v,phi,p_pa,p_err_pa,temperature_j,n_runs,periods,p_err_seeds_pa,p_err_blocks_pa,tau_windows");
    let rows: Vec<Vec<f64>> = lines.map(|r| r.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect()).collect();
    assert_eq!(rows.len(), SMALL_PHI.len());
    assert!(rows.windows(2).all(|w| w[0][0] < w[1][0]), "sorted by v");
    // The pooled point equals the mean of the two seeds' run means.
    let a = granlog::analysis::eos::read_run(&l.small[2], Some(0.05)).unwrap();
    let b = granlog::analysis::eos::read_run(&l.seed2, Some(0.05)).unwrap();
    let row = rows.iter().find(|r| r[5] == 2.0).expect("the two-seed point");
    let want = 0.5 * (a.mean_p() + b.mean_p());
    assert!((row[2] - want).abs() < 1e-9 * want);
    assert!((row[7] - (a.mean_p() - b.mean_p()).abs() / 2.0).abs() < 1e-9 * want, "standard error over 2 seeds");
    assert_eq!(row[3], row[7].max(row[8]), "P_err is the larger of the seed and block errors");
    // 0.15 s − 0.05 s at 60 Hz: 6 whole periods per run.
    assert_eq!(row[6], 12.0);
    for r in &rows {
        assert!(r[2] > 0.0 && r[3] > 0.0 && r[4] > 0.0, "{r:?}");
        assert!((r[0] * r[1] - 1.0).abs() < 1e-12);
    }
    // Refuses to overwrite.
    let o = granlog(&["analyze", "eos", s(&l.small[0]), "--output", s(&eos_csv()), "--skip", SKIP]);
    fails(&o, 2, &["already exists"]);
}

#[test]
fn maxwell_on_real_and_on_known_curves() {
    let dir = tempfile::tempdir().unwrap();
    // The real 10 d EOS: short runs may or may not show the loop; either way a clear answer.
    let o = granlog(&["analyze", "maxwell", s(&eos_csv()), "--json", "--bootstrap", "20"]);
    if o.status.success() {
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["p_ea_pa"].as_f64().unwrap() > 0.0);
    } else {
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1));
        assert!(err.contains("no van der Waals loop") || err.contains("does not extend") || err.contains("equal areas"), "{err}");
    }
    // A scaled vdW isotherm: all contract keys, a plot.
    let eos = loop_eos(dir.path(), 10.0);
    let plot = dir.path().join("maxwell.png");
    let out = ok(&granlog(&["analyze", "maxwell", s(&eos), "--json", "--plot", s(&plot), "--bootstrap", "50"]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in granlog::analysis::maxwell::KEYS {
        assert!(v[k].as_f64().is_some(), "{k}");
        let e = granlog::analysis::maxwell::err_key(k);
        assert!(v[&e].as_f64().is_some(), "{e}");
    }
    assert!((v["p_ea_pa"].as_f64().unwrap() - 10.0).abs() < 0.01);
    assert!(is_png(&plot));
    // Monotonic: exit 1, "no van der Waals loop".
    let mono = dir.path().join("mono.csv");
    let mut t = String::from("v,P\n");
    for i in 1..20 {
        t.push_str(&format!("{},{}\n", i as f64 * 3.0, 50.0 / i as f64));
    }
    std::fs::write(&mono, t).unwrap();
    fails(&granlog(&["analyze", "maxwell", s(&mono)]), 1, &["no van der Waals loop"]);
    // Not an EOS table.
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "x,y\n1,2\n").unwrap();
    fails(&granlog(&["analyze", "maxwell", s(&bad)]), 1, &["bad.csv", "no column 'v'"]);
}

#[test]
fn sizes_groups_by_cell_length() {
    let l = logs();
    let out = ok(&granlog(&["analyze", "sizes", s(&l.small[2]), s(&l.seed2), s(&l.bigger), "--skip", SKIP, "--json"]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows = v.as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["l_d"].as_f64(), Some(10.0));
    assert_eq!(rows[1]["l_d"].as_f64(), Some(14.0));
    assert_eq!(rows[0]["point"]["n_runs"].as_u64(), Some(2));
    assert_eq!(rows[1]["rel_to_largest"].as_f64(), Some(0.0));
}

#[test]
fn long_cell_analyzers_on_real_logs() {
    let l = logs();
    let dir = tempfile::tempdir().unwrap();
    let profile = dir.path().join("profile.png");
    let out = ok(&granlog(&["analyze", "coexistence", s(&l.long[0]), s(&l.long[1]), "--skip", SKIP, "--json", "--plot", s(&profile)]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for r in runs {
        let pl = r["phi_liquid_plateau"].as_f64().unwrap();
        let pg = r["phi_gas_plateau"].as_f64().unwrap();
        assert!(pl > pg && pg > 0.0, "{r}");
        assert!(r["p_star_pa"].as_f64().unwrap() > 0.0);
        let f = r["f_liquid"].as_f64().unwrap();
        assert!(f > 0.0 && f < 1.0);
        assert!(r["interface_std_m"].as_f64().is_some());
        assert!(r["pxx_max_rel_dev"].as_f64().is_some());
    }
    assert!(is_png(&profile));
    for r in runs {
        assert!(r["separated"].as_bool().is_some() && r["classification_reason"].as_str().is_some(), "{r}");
    }
    // Two long cells are too few for the lever rule (it needs three separated runs).
    let lever_png = dir.path().join("lever.svg");
    fails(
        &granlog(&["analyze", "lever", s(&l.long[0]), s(&l.long[1]), "--skip", SKIP, "--json", "--plot", s(&lever_png)]),
        1,
        &["at least 3 separated runs"],
    );

    let phases = dir.path().join("phases.csv");
    let png = dir.path().join("phases.png");
    ok(&granlog(&[
        "analyze", "phases", s(&l.long[1]), "--output", s(&phases), "--eos", s(&eos_csv()), "--skip", SKIP, "--periods", "2",
        "--plot", s(&png),
    ]));
    let text = std::fs::read_to_string(&phases).unwrap();
    assert!(text.starts_with("t_s,v_l,p_l_pa,v_g,p_g_pa,p_eos_l_pa,p_eos_g_pa,dev_l,dev_g\n"), "{text}");
    let opts = granlog::analysis::long::LongOptions { skip: Some(0.05), block_windows: 2, ..Default::default() };
    let kept = granlog::analysis::long::read_long(&l.long[1], &opts).unwrap().windows.len();
    assert!(kept >= 2);
    assert_eq!(text.lines().count(), 1 + kept / 2, "{kept} windows in blocks of 2");
    assert!(is_png(&png));

    let corr = dir.path().join("corr.png");
    let out = ok(&granlog(&["analyze", "correlate", s(&l.long[1]), "--skip", "0.0", "--json", "--plot", s(&corr)]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let peak = v["peak"].as_f64().unwrap();
    assert!(peak.abs() <= 1.0 + 1e-9);
    assert!(v["tau_pressure_s"].as_f64().unwrap() > 0.0);
    assert!(is_png(&corr));

    // Work and compare need an EOS with a loop: a vdW curve scaled to this cell's P*.
    let p_star = runs[1]["p_star_pa"].as_f64().unwrap();
    let eos = loop_eos(dir.path(), p_star * 1.01);
    let wpng = dir.path().join("work.png");
    let out = ok(&granlog(&["analyze", "work", s(&l.long[1]), "--eos", s(&eos), "--skip", "0.0", "--json", "--plot", s(&wpng)]));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["g_liquid"].as_f64().unwrap() > 0.0 && v["g_gas"].as_f64().unwrap() > 0.0, "{v}");
    let n = v["n_liquid_star"].as_f64().unwrap() + v["n_gas_star"].as_f64().unwrap();
    let meta = granlog::replay::Log::open(&l.long[1]).unwrap().meta().n_particles as f64;
    assert!((n - meta).abs() < 1e-6 * meta);
    assert!(v["effective_temperature_j"].as_f64().unwrap() > 0.0);
    assert!(is_png(&wpng));

    // These 0.15–0.3 s, 60 d cells have barely separated (plateau contrast
    // ~1.2–2.5): by the default criterion nothing is pooled, so compare refuses;
    // with the criterion relaxed it runs end to end.
    let cmp = ["analyze", "compare", s(&eos), s(&l.long[0]), s(&l.long[1]), "--skip", SKIP, "--json", "--bootstrap", "20"];
    fails(&granlog(&cmp), 1, &["is separated", "long_0.09.mcap"]);
    let relaxed: Vec<&str> = cmp.iter().copied().chain(["--min-contrast", "1.0", "--min-interface-fraction", "0"]).collect();
    let out = ok(&granlog(&relaxed));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["p_ea_pa", "p_star_pa", "p_rel_dev", "p_rel_dev_err", "phi_liquid_ea", "phi_gas_ea"] {
        assert!(v[k].as_f64().is_some(), "{k}: {v}");
    }
    assert!(v["phi_gas_plateau_rel_dev"]["value"].as_f64().is_some());
    // Small-cell logs are refused by the long-cell analyzers.
    fails(&granlog(&["analyze", "coexistence", s(&l.small[0])]), 1, &["not a long-cell log"]);
}

#[test]
fn typed_api_reads_metadata_and_streams() {
    let l = logs();
    let log = granlog::replay::Log::open(&l.small[0]).unwrap();
    let m = log.meta().clone();
    use granlog::schema::meta::Boundary;
    assert_eq!(m.boundaries, [Boundary::Periodic, Boundary::Periodic, Boundary::Plates]);
    // The typed record reads back the map it was parsed from, byte for byte.
    assert_eq!(&m.run.to_map(), &log.metadata()["run"]);
    assert!((m.box_m[0] / m.diameter_m - 10.0).abs() < 1e-9);
    assert_eq!(m.frequency_hz, 60.0);
    let n = log.stream::<granlog::schema::v1::Pressure>().try_fold(0usize, |n, r| r.map(|_| n + 1)).unwrap();
    assert_eq!(n, 9, "0.15 s at 60 Hz");
}

fn bad_file_cases(dir: &Path) -> Vec<(PathBuf, &'static str)> {
    let l = logs();
    let good = std::fs::read(&l.small[0]).unwrap();
    let mut cases = Vec::new();
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    cases.push((empty, "empty file"));
    let text = dir.join("text.mcap");
    std::fs::write(&text, b"this is not an mcap file at all, just text\n").unwrap();
    cases.push((text, "not an MCAP"));
    let cut = dir.join("truncated.mcap");
    std::fs::write(&cut, &good[..100]).unwrap();
    cases.push((cut, "truncated"));
    // Flip bytes inside the first chunk: the CRC check catches it.
    let mut bad = good.clone();
    for b in &mut bad[good.len() / 3..good.len() / 3 + 64] {
        *b ^= 0x5a;
    }
    let corrupt = dir.join("corrupt.mcap");
    std::fs::write(&corrupt, &bad).unwrap();
    cases.push((corrupt, "corrupt"));
    // A valid MCAP that granlog did not write.
    let foreign = dir.join("foreign.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&foreign).unwrap())).unwrap();
        let ch = w.add_channel(0, "/chatter", "json", &Default::default()).unwrap();
        let h = mcap::records::MessageHeader { channel_id: ch, sequence: 0, log_time: 1, publish_time: 1 };
        w.write_to_known_channel(&h, b"{\"a\":1}").unwrap();
        w.finish().unwrap();
    }
    cases.push((foreign, "not a granlog log"));
    // A log from a newer granlog.
    let newer = dir.join("newer.mcap");
    {
        let mut sink = McapSink::create(&newer, true).unwrap();
        let mut meta = std::collections::BTreeMap::new();
        meta.insert("format_version".to_string(), "99".to_string());
        meta.insert("granlog_version".to_string(), "9.0.0".to_string());
        sink.metadata("run", &meta).unwrap();
        sink.finish().unwrap();
    }
    cases.push((newer, "newer"));
    cases
}

#[test]
fn bad_files_give_clear_errors_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    for (path, needle) in bad_file_cases(dir.path()) {
        let name = path.file_name().unwrap().to_str().unwrap().to_string();
        // Library: an error, never a panic.
        let e = granlog::analysis::eos::read_run(&path, Some(0.0)).err().unwrap_or_else(|| panic!("{name} read"));
        assert!(e.to_string().contains(&name), "{e}");
        assert!(e.to_string().contains(needle), "{name}: {e}");
        // CLI: exit 1 and the file's name.
        let out = dir.path().join(format!("{name}.csv"));
        let err = fails(&granlog(&["analyze", "eos", s(&path), "--output", s(&out)]), 1, &[&name, needle]);
        assert!(!out.exists(), "no output on failure: {err}");
        fails(&granlog(&["analyze", "coexistence", s(&path)]), 1, &[&name]);
    }
}

#[test]
fn unfinished_log_is_read_to_its_last_complete_chunk_with_a_warning() {
    let l = logs();
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read(&l.chunked).unwrap();
    let cut = dir.path().join("unfinished.mcap");
    // The second half of a many-chunk file is its summary: cut in the data.
    std::fs::write(&cut, &good[..good.len() / 5]).unwrap();
    let out = dir.path().join("eos.csv");
    let o = granlog(&["analyze", "eos", s(&cut), "--output", s(&out), "--skip", "0.0"]);
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("unfinished.mcap") && err.contains("unfinished log"), "{err}");
    let full = granlog::analysis::eos::read_run(&l.chunked, Some(0.0)).unwrap();
    let part = granlog::analysis::eos::read_run(&cut, Some(0.0)).unwrap();
    assert!(part.p_pa.len() < full.p_pa.len() && !part.p_pa.is_empty());
    assert_eq!(part.p_pa[..], full.p_pa[..part.p_pa.len()], "the readable part is identical");
}
